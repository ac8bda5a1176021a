"""Campaign manifests, their expansion into runs, the stage graph's nodes (per run: truth, sensing,
tracking, one node per metric family or study; per campaign: pooled families), the executors
(process pool, Dask) and the artifact store, which owns the run-directory layout and every
verified read."""

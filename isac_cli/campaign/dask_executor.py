"""Runs on a Dask cluster: ``isac run ... --scheduler tcp://host:8786`` or ``--scheduler local``.

Optional (``pip install 'isac[dask]'``). Same contract as :func:`executor.run_jobs`: each
task executes a chunk of jobs in turn (runs with their family nodes, or campaign pooled nodes;
guided chunks, large first and single runs last, so small runs do not each pay a scheduler
round trip and the workers finish a wave together), the first
run of each shared sensing key goes in a first wave, pooled nodes in the last, ``on_done(job, status)`` is called on the client as runs finish. The
workers must see ``--out`` at the same absolute path (a shared filesystem); the run and
cache-entry ``flock`` locks keep two workers (or a worker and a local ``isac run``) from
computing the same thing. A task that raises is retried twice (``retries=2``); a task whose
worker dies is rescheduled by the scheduler (``distributed.scheduler.allowed-failures``).
Same manifest and seed give the same bytes as the process pool: every node computes on one
BLAS/OpenMP thread whatever the worker's settings (:mod:`isac_cli.determinism`).
"""

from __future__ import annotations

import logging
import uuid

from ..process import tune_gc
from .executor import _keys_of, _sigint_blocked, batches

LOCAL = "local"


def _execute_on_worker(jobs: list, force: bool, fresh: frozenset) -> list:
    """Execute a chunk of jobs in turn on one worker: ``[(status, counts)]`` in the chunk's order
    (the worker's garbage collector tuned as in the console script, :mod:`isac_cli.process`)."""
    tune_gc()
    out = []
    for job in jobs:
        counts: dict = {}
        out.append((job.execute(force, fresh, counts), counts))
    return out


# Guided chunks: each takes 1/GUIDED_SHARE of the jobs left per worker (at least one), so a wave
# starts with large chunks (few scheduler round trips, ~0.1-0.3 s each on a LocalCluster) and
# ends with single runs that even out the workers' finishing times (runs differ in cost: one
# that computes a sensing node against one that reuses it).
GUIDED_SHARE = 2


def chunks(batch: list, num_workers: int, share: int = GUIDED_SHARE) -> list[list]:
    """Split one wave into contiguous chunks of non-increasing length (every job once, in order):
    each chunk holds ``ceil(left / (share * num_workers))`` of the jobs still left."""
    out, i, n = [], 0, len(batch)
    div = max(1, share * max(1, num_workers))
    while i < n:
        step = -(-(n - i) // div)
        out.append(batch[i:i + step])
        i += step
    return out


def connect(scheduler: str, n_workers: int = 2):
    """``(client, cluster)``: a client of the scheduler at ``scheduler``, or of a new
    ``LocalCluster`` (``n_workers`` processes of one thread each) when it is ``"local"``."""
    from distributed import Client, LocalCluster

    if scheduler != LOCAL:  # connect timeout: distributed.comm.timeouts.connect (30 s)
        return Client(scheduler), None
    import dask

    # workers (spawned by the cluster's event-loop thread, created here) inherit a blocked
    # SIGINT: Ctrl-C is handled by the client, not by a traceback in every worker.
    # Dask's nanny sets MALLOC_TRIM_THRESHOLD_=65536 in its workers; setting any malloc
    # threshold turns off glibc's dynamic mmap threshold, so every temporary above 128 KiB is
    # an mmap/munmap with fresh page faults: a flat-LOS run's channel stage took 1.35x as long
    # (and 2.4x the system time) as in the process pool. The local workers keep glibc's default.
    # The worker's statistical profiler (a stack sample of every thread each 10 ms, for Dask's
    # dashboard, which a local run does not open) is off.
    with _sigint_blocked(), dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
                                             "distributed.worker.profile.enabled": False}):
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster), cluster


def run_jobs(jobs: list, scheduler: str = LOCAL, force: bool = False, on_done=None, *, on_nodes=None,
             n_workers: int = 2, client=None):
    """Execute ``jobs`` on the cluster (``client`` if given, else one from :func:`connect`);
    returns ``[(job, status)]`` in completion order. Cancels what is left on any exception."""
    from distributed import as_completed

    own = client is None
    cluster = None
    if own:
        client, cluster = connect(scheduler, n_workers)
    results = []
    futs: dict = {}
    try:
        fresh: frozenset = frozenset()
        num_workers = len(client.scheduler_info().get("workers", {})) or n_workers
        for batch in batches(jobs):
            futs = {}
            for chunk in chunks(batch, num_workers):
                # workers have their own working directory: send absolute paths
                remote = [j.resolved() for j in chunk]
                f = client.submit(_execute_on_worker, remote, force, fresh, pure=False, retries=2,
                                  key=f"isac-run-{chunk[0].run_id}+{len(chunk) - 1}-{uuid.uuid4().hex[:8]}")
                futs[f] = chunk
            for f in as_completed(list(futs)):
                for j, (status, counts) in zip(futs[f], f.result()):
                    results.append((j, status))
                    if on_nodes:
                        on_nodes(counts)
                    if on_done:
                        on_done(j, status)
            fresh = frozenset().union(*(_keys_of(j) for j in batch)) if batch else fresh
    except BaseException:
        try:
            client.cancel(list(futs))
        except Exception:
            pass
        raise
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()
    return results

"""Runs on a Dask cluster: ``isac run ... --scheduler tcp://host:8786`` or ``--scheduler local``.

Optional (``pip install 'isac[dask]'``). Same contract as :func:`executor.run_jobs`: each
worker executes one job (a run with its family nodes, or a campaign's pooled node), the first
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

from .executor import _keys_of, _sigint_blocked, batches

LOCAL = "local"


def _execute_on_worker(job, force: bool, fresh: frozenset):
    counts: dict = {}
    return job.execute(force, fresh, counts), counts


def connect(scheduler: str, n_workers: int = 2):
    """``(client, cluster)``: a client of the scheduler at ``scheduler``, or of a new
    ``LocalCluster`` (``n_workers`` processes of one thread each) when it is ``"local"``."""
    from distributed import Client, LocalCluster

    if scheduler != LOCAL:  # connect timeout: distributed.comm.timeouts.connect (30 s)
        return Client(scheduler), None
    # workers (spawned by the cluster's event-loop thread, created here) inherit a blocked
    # SIGINT: Ctrl-C is handled by the client, not by a traceback in every worker
    with _sigint_blocked():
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
        for batch in batches(jobs):
            futs = {}
            for j in batch:
                # workers have their own working directory: send absolute paths
                remote = j.resolved()
                f = client.submit(_execute_on_worker, remote, force, fresh, pure=False, retries=2,
                                  key=f"isac-run-{j.run_id}-{uuid.uuid4().hex[:8]}")
                futs[f] = j
            for f in as_completed(list(futs)):
                j, (status, counts) = futs[f], f.result()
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

"""Expansion of a campaign into runs and their execution (process pool, cache, skip).

Nothing on disk is trusted unverified: a completed run is skipped only if every artifact
matches the sha256 its ``run.yaml`` records, and a cache entry is reused only if every file
matches its ``done`` marker; otherwise it is recomputed (one warning line naming the file).
A run, and each cache entry, is computed under an inter-process ``flock``, so two ``isac run``
on one ``--out`` (or two workers of a cluster) never compute the same thing twice.
"""

from __future__ import annotations

import contextlib
import dataclasses
import heapq
import multiprocessing
import os
import signal
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path

from .. import __version__
from ..process import tune_gc
from .manifest import Campaign, RunConfig
from ..plugins import METRICS_PREFIX
from .stages import (STAGES, TIMING_ARTIFACTS, channel_key, compute_sensing_variants, family_nodes, family_run_data,
                     node_keys, run_stage, stage_keys)
from .store import (INCOMPLETE, LEGACY_RECORD, RECORD_HASH, WALLCLOCK, IntegrityError, StageCache, bytes_hash,
                    cache_root, file_hash, file_lock, read_parquet_bytes, read_run_record, read_wallclock,
                    record_digest, run_dir, run_id, wallclock_record, warn, write_bytes, write_yaml)
from ..channel.scene import Scene


@dataclass(frozen=True)
class RunJob:
    campaign: str
    configuration: str
    seed: int
    cfg: RunConfig
    scene: Scene
    out_root: Path
    #: ``((sensing key, (ScenarioConfig, SensingConfig)), ...)`` of other runs' sensing over this
    #: run's channel, computed with this run's (:func:`batches`; the channel is emulated once for
    #: all, up to the output stage)
    sensing_siblings: tuple = ()

    @property
    def run_dir(self) -> Path:
        return run_dir(self.out_root, self.campaign, self.configuration, self.seed)

    @property
    def run_id(self) -> str:
        return run_id(self.campaign, self.configuration, self.seed)

    def node_keys(self) -> dict[str, str]:
        return node_keys(self.cfg, self.scene, self.seed)

    def resolved(self) -> "RunJob":
        """The same job with an absolute output root (a worker has its own working directory)."""
        return dataclasses.replace(self, out_root=Path(self.out_root).resolve())

    def execute(self, force: bool = False, fresh: frozenset = frozenset(), counts: dict | None = None) -> str:
        return execute(self, force, fresh, counts)


def plan(campaign: Campaign, out_root: Path) -> list[RunJob]:
    return [RunJob(campaign.name, c, s, campaign.configs[c], campaign.scene, Path(out_root))
            for c, s in campaign.runs()]


def _run_record(job: RunJob, keys: dict[str, str], hashes: dict[str, str], extra: dict | None = None) -> dict:
    rec = {
        "campaign": job.campaign, "configuration": job.configuration, "seed": job.seed,
        "isac_version": __version__, "stage_keys": keys, "artifacts": hashes,
        "config": job.cfg.model_dump(mode="json"), "scene": job.scene.model_dump(mode="json"),
        **(extra or {}),
    }
    # the digest goes first: a truncated file keeps it and fails the check
    return {RECORD_HASH: record_digest(rec), **rec}


INPUT_HASHES = "input_hashes"  # run.yaml: sha256 of the unhashed tables a family node is keyed on


def write_run(job: RunJob, keys: dict[str, str], blobs: dict[str, bytes], extra: dict | None = None,
              unhashed: frozenset = frozenset(), input_hashes: dict[str, str] | None = None) -> None:
    """The one run-record writer (batch and live): every artifact's bytes to the run directory
    (atomic, each), the sha256 of the wall-clock ones (``TIMING_ARTIFACTS`` and ``unhashed``) to
    ``wallclock.yaml``, then ``run.yaml`` last with the node keys and the sha256 of every other
    artifact; ``input_hashes``: those of the wall-clock tables a family node read (its key
    depends on them)."""
    if input_hashes:
        extra = {**(extra or {}), INPUT_HASHES: dict(sorted(input_hashes.items()))}
    for old in job.run_dir.glob(f"{METRICS_PREFIX}*.parquet"):  # a family the manifest no longer lists
        if old.name[:-len(".parquet")] not in blobs:
            with contextlib.suppress(OSError):
                old.unlink()
    hashes, wall = {}, {}
    for name in sorted(blobs):
        p = job.run_dir / f"{name}.parquet"
        h = bytes_hash(blobs[name])
        if not (p.exists() and file_hash(p) == h):  # a live process wrote it already
            write_bytes(blobs[name], p)
        (wall if name in TIMING_ARTIFACTS or name in unhashed else hashes)[name] = h
    rec = _run_record(job, keys, hashes, extra)
    write_yaml(wallclock_record(rec, wall), job.run_dir / WALLCLOCK)
    write_yaml(rec, job.run_dir / "run.yaml")


def count_node(counts: dict | None, kind: str, computed: bool) -> None:
    """Tally one node of ``kind`` (truth, sensing, tracking, metrics, study, pooled) as computed or reused."""
    if counts is not None:
        c = counts.setdefault(kind, [0, 0])
        c[0 if computed else 1] += 1


def compute_families(job: RunJob, keys: dict[str, str], blobs: dict[str, bytes], cache: StageCache,
                     force: bool = False, fresh: frozenset = frozenset(),
                     artifact_hashes: dict[str, str] | None = None, counts: dict | None = None) -> None:
    """Every family node the run's manifest lists, on the run's artifact bytes (parsed, as a
    reader of the run directory would see them), cached like the stages; their keys are added to
    ``keys`` and their outputs' bytes to ``blobs``."""
    nodes = family_nodes(job.cfg)
    if not nodes:
        return
    run = family_run_data(job.cfg, job.scene, job.seed, {})
    run.loaders = {name: (lambda data=data: read_parquet_bytes(data)) for name, data in blobs.items()
                   if not name.startswith(METRICS_PREFIX)}
    for node in nodes:
        key = node.key(job.cfg, job.scene, job.seed, keys, artifact_hashes or {})
        keys[node.name] = key
        with cache.lock(node.name, key):
            got = None
            if not force or (node.name, key) in fresh:
                got, problem = cache.load(node.name, key)
                if problem:
                    warn(f"{problem}; recomputing the {node.family.name} family")
            kind = "study" if node.family.study else "metrics"
            count_node(counts, kind, got is None)
            if got is not None:
                blobs.update({n: data for n, (_, data) in got.items()})
                continue
            _remove_stale_temps(cache.entry(node.name, key))
            blobs.update(cache.put(node.name, key, node.compute(run)))


def check_run(job: RunJob) -> tuple[bool, str | None]:
    """``(complete, problem)``: complete if ``run.yaml`` is an intact record (its own digest
    matches) of this run's current configuration and stage keys, and every artifact it lists
    has the recorded sha256. ``problem`` names the damaged file; it is None when there is no run
    yet or the manifest changed (a plain recompute)."""
    d = job.run_dir
    rec_path = d / "run.yaml"
    if not rec_path.exists():
        return False, None
    rec, problem = read_run_record(rec_path)
    if rec is None:
        return False, None if problem == LEGACY_RECORD else f"{rec_path}: {problem}"
    if (rec["campaign"], rec["configuration"], rec["seed"]) != (job.campaign, job.configuration, job.seed):
        return False, f"{rec_path}: the record of another run"
    why = (rec.get("live") or {}).get(INCOMPLETE) if isinstance(rec.get("live"), dict) else None
    if why:
        return False, f"{rec_path}: an incomplete live run ({why})"
    # artifacts no stage produces (a live run's latency) key the families that read them by their
    # sha256, recorded as the run's input hashes: the file must still be what was recorded
    inputs = rec.get(INPUT_HASHES) or {}
    for name, h in sorted(inputs.items()):
        p = d / f"{name}.parquet"
        if not p.exists() or file_hash(p) != h:
            return False, f"{p}: missing or altered since the run (hash mismatch)"
    if rec["stage_keys"] != node_keys(job.cfg, job.scene, job.seed, inputs) or \
            rec["config"] != job.cfg.model_dump(mode="json") or rec["scene"] != job.scene.model_dump(mode="json"):
        return False, None
    names = [n for st in STAGES for n in st.outputs]
    if not {n for n in names if n not in TIMING_ARTIFACTS} <= set(rec["artifacts"]) or \
            not {node.name for node in family_nodes(job.cfg)} <= set(rec["artifacts"]):
        return False, f"{rec_path}: artifact list does not match the run's nodes"
    try:
        wall = read_wallclock(d, rec, job.run_id)
    except IntegrityError:
        return False, f"{d / WALLCLOCK}: missing, or not the wall-clock record of this run.yaml"
    expected = {**wall, **rec["artifacts"]}
    for n in sorted(set(names) | set(expected)):
        p = d / f"{n}.parquet"
        if not p.exists():
            return False, f"{p}: missing"
        if n not in expected or file_hash(p) != expected[n]:
            return False, f"{p}: altered or truncated since the run (hash mismatch)"
    return True, None


def is_complete(job: RunJob) -> bool:
    return check_run(job)[0]


def _remove_stale_temps(d: Path) -> None:
    """Temporary files of a writer that died (called under the lock of ``d``)."""
    for p in d.glob(".*.tmp"):
        with contextlib.suppress(OSError):
            p.unlink()


def execute(job: RunJob, force: bool = False, fresh: frozenset = frozenset(), counts: dict | None = None) -> str:
    """Run one job: its stages, then its family nodes; returns "skipped" or "done". Artifacts
    land atomically; run.yaml last. ``counts`` (if given) tallies each node as computed or reused.

    ``force`` recomputes every node except those whose cache key is in ``fresh`` (computed
    earlier in the same invocation), so a forced campaign computes each shared stage once.
    A run another process is computing is waited for, then skipped.
    """
    if not force and is_complete(job):
        return "skipped"

    def waiting():
        print(f"run {job.run_id}: being computed by another process; waiting", file=sys.stderr, flush=True)

    with file_lock(job.run_dir / ".lock", on_wait=waiting) as waited:
        complete, problem = check_run(job)
        if complete and (waited or not force):
            return "skipped"
        if problem:
            warn(f"{problem}; recomputing run {job.run_id}")
        _remove_stale_temps(job.run_dir)
        (job.run_dir / "run.yaml").unlink(missing_ok=True)  # incomplete until the record is rewritten
        cache = StageCache(cache_root(job.out_root))
        keys = stage_keys(job.cfg, job.scene, job.seed)
        tables: dict[str, dict] = {}
        blobs: dict[str, bytes] = {}
        for st in STAGES:
            key = keys[st.name]
            with cache.lock(st.name, key):
                got = None
                if not force or (st.name, key) in fresh:
                    got, problem = cache.load(st.name, key, st.outputs)
                    if problem:
                        warn(f"{problem}; recomputing the {st.name} stage")
                count_node(counts, st.name, got is None)
                if got is not None:
                    tables[st.name] = {n: df for n, (df, _) in got.items()}
                    blobs.update({n: data for n, (_, data) in got.items()})
                    continue
                _remove_stale_temps(cache.entry(st.name, key))
                up = {st.upstream: tables[st.upstream]} if st.upstream else {}
                todo = [(k, v) for k, v in job.sensing_siblings if (k not in fresh if force else
                        not cache.has(st.name, k))] if st.name == "sensing" else []
                siblings = [v for _, v in todo]
                if siblings:  # one channel, every pending variant of it
                    out, *outs = compute_sensing_variants([(job.cfg.scenario(), job.cfg.sensing)] + siblings,
                                                          job.scene, job.seed)
                    pending = [(k, sib) for (k, _), sib in zip(todo, outs)]
                else:
                    out, pending = run_stage(st, job.cfg, job.scene, job.seed, up), []
                blobs.update(cache.put(st.name, key, out))
                tables[st.name] = out
            for k, sib in pending:
                with cache.lock(st.name, k):  # one lock at a time: no order to deadlock on
                    if force or not cache.has(st.name, k):
                        _remove_stale_temps(cache.entry(st.name, k))
                        cache.put(st.name, k, sib)
                        count_node(counts, st.name, True)
        compute_families(job, keys, blobs, cache, force, fresh, counts=counts)
        # the run's files are the verified (or just written) bytes of the cache entries
        write_run(job, keys, blobs)
    return "done"


# --- process pool ------------------------------------------------------------------------------

class _Terminated(SystemExit):
    """Raised in a worker by SIGTERM: unwinds (temporary files removed, locks released)."""


def _on_sigterm(signum, frame):
    raise _Terminated(128 + signal.SIGTERM)


def _defer_unraisable_termination(hook):
    """``sys.unraisablehook`` for a worker: a SIGTERM whose handler ran where an exception cannot
    propagate (a weakref callback such as the import system's module-lock one, a ``__del__``)
    would be printed as "Exception ignored ..." and lost. It is delivered again instead, from a
    thread a moment later, so that it unwinds the code the main thread is running."""
    def unraisable(u):
        if isinstance(u.exc_value, _Terminated):
            threading.Timer(0.01, os.kill, (os.getpid(), signal.SIGTERM)).start()
            return
        hook(u)

    return unraisable


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(0.2)
        if os.getppid() != parent:  # the parent died (we were re-parented)
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(3.0)  # the main thread did not unwind in time
            os._exit(1)


def _worker_init(parent: int) -> None:
    """Pool worker setup: Ctrl-C is the parent's business (it cancels and terminates the pool);
    SIGTERM unwinds; and the worker exits if its parent dies, even by SIGKILL. The garbage
    collector is tuned as in the console script (:mod:`isac_cli.process`) before the first job's
    imports."""
    tune_gc()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _on_sigterm)
    sys.unraisablehook = _defer_unraisable_termination(sys.unraisablehook)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True, name="isac-parent-watch").start()


@contextlib.contextmanager
def _sigint_blocked():
    """Block SIGINT while workers are spawned: a child inherits the mask, so a Ctrl-C before its
    initializer has run stays pending there (and is then ignored) instead of raising in its
    imports. The parent gets the signal as soon as it is unblocked."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _execute_star(args):
    job, force, fresh = args
    counts: dict = {}
    try:
        return job, job.execute(force, fresh, counts), counts
    except _Terminated:
        os._exit(128 + signal.SIGTERM)  # unwound; the parent is going away and wants no result


def _keys_of(job) -> set:
    """The nodes a job computes (a run's sensing siblings included)."""
    return {(name, key) for name, key in job.node_keys().items()} | \
        {("sensing", k) for k, _ in getattr(job, "sensing_siblings", ())}


def batches(jobs: list) -> list[list]:
    """Runs that share a sensing key must not race to compute it: the first of each group goes
    in the first batch, the rest in the second (run after the first); campaign-level (pooled)
    nodes, which read finished runs, go last (the Dask and one-process paths; the pool follows
    :func:`dependency_graph` itself).

    Runs of one channel (:func:`~isac_cli.campaign.stages.channel_key`) with different sensing
    keys (an output-stage, CFAR, deflation or keep-strongest variant) are folded into the first
    such run: it emulates the channel once and computes each variant's sensing node
    (``RunJob.sensing_siblings``); the others go in the second batch and find theirs cached."""
    graph, deps = dependency_graph(jobs)
    first = [j for j, d in zip(graph, deps) if isinstance(j, RunJob) and not d]
    rest = [j for j, d in zip(graph, deps) if isinstance(j, RunJob) and d]
    last = [j for j in graph if not isinstance(j, RunJob)]
    return [b for b in (first, rest, last) if b]


def dependency_graph(jobs: list) -> tuple[list, list[frozenset]]:
    """The jobs (runs, leaders carrying their sensing siblings, then pooled nodes) with, per job,
    the indices of the jobs it must wait for: a run whose sensing node another run computes waits
    for that run only, and a pooled node for the runs it reads; every other run is free.

    Returns ``(jobs, deps)``; ``deps[i]`` only names indices below ``i``. The pool starts each
    job as soon as its own dependencies are done (:func:`_run_jobs`), instead of waiting for a
    whole batch: a batch's slowest run no longer holds the other workers idle. Among ready jobs
    the earliest in the list goes first, so a campaign's seeds of one scenario still follow one
    another (each process keeps their shared noise-free echoes, ``channel.emulator._EchoShare``)."""
    out: list = []
    deps: list[frozenset] = []
    computed_by: dict[str, int] = {}  # sensing key -> index of the run that computes it
    leader: dict[str, int] = {}  # channel key -> index of the run that emulates it
    run_at: dict[str, int] = {}
    pooled = []
    for j in jobs:
        if not isinstance(j, RunJob):
            pooled.append(j)
            continue
        k = stage_keys(j.cfg, j.scene, j.seed)["sensing"]
        if k in computed_by:
            deps.append(frozenset({computed_by[k]}))
        else:
            ck = channel_key(j.cfg, j.scene, j.seed)
            if ck in leader:  # another sensing of a channel a free run emulates: it computes this one too
                i = leader[ck]
                out[i] = dataclasses.replace(out[i], sensing_siblings=(*out[i].sensing_siblings,
                                                                       (k, (j.cfg.scenario(), j.cfg.sensing))))
                computed_by[k] = i
                deps.append(frozenset({i}))
            else:
                leader[ck] = computed_by[k] = len(out)
                deps.append(frozenset())
        run_at[j.run_id] = len(out)
        out.append(j)
    for pj in pooled:
        deps.append(frozenset(run_at[r.run_id] for r in getattr(pj, "runs", ()) if r.run_id in run_at))
        out.append(pj)
    return out, deps


def _abort_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and terminate the workers (they unwind on SIGTERM)."""
    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None  # a second Ctrl-C waits
    try:
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            with contextlib.suppress(Exception):
                p.terminate()
        deadline = time.monotonic() + 10
        for p in procs:
            p.join(max(0.0, deadline - time.monotonic()))
            if p.is_alive():
                p.kill()
                p.join(1)
        # let the pool's manager thread finish closing its wake-up pipe now: at interpreter exit
        # CPython 3.11's concurrent.futures wakes every manager thread without a lock, and a pipe
        # closed in between prints an "Exception ignored ... Bad file descriptor" traceback
        manager = getattr(pool, "_executor_manager_thread", None)
        if manager is not None:
            manager.join(max(0.0, deadline - time.monotonic()) + 1)
    finally:
        if main:
            signal.signal(signal.SIGINT, old)


#: Below this many (CPI x pair) sensings per process, ``auto`` runs the OS-CFAR (and the waveform
#: quantiser) on numpy: loading the compiled kernels (numba's import and its cache, ~0.5 CPU-s per
#: process) costs more than the numpy path's ~3 ms more per CPI and pair (one flat-LOS seed, 64
#: CPIs: 0.19 CPU-s more on numpy, 0.53 CPU-s less without numba; break-even ~180). Same bits.
COMPILED_CFAR_MIN_SENSINGS = 160


def cfar_backend_for(jobs: list, num_processes: int) -> str | None:
    """``"numpy"`` when ``jobs`` hold too little sensing work per process for the compiled
    OS-CFAR to pay for its load (:data:`COMPILED_CFAR_MIN_SENSINGS`), else None (``auto``: the
    compiled kernel where numba is installed). None whenever ``$ISAC_CFAR_BACKEND`` is set: the
    user's choice stands."""
    from ..phy.cfar import BACKEND_ENV

    if os.environ.get(BACKEND_ENV):
        return None
    work = sum(int(j.cfg.resolved_num_cpi or 0) * len(j.cfg.bistatic_pairs) for j in jobs if isinstance(j, RunJob))
    return "numpy" if work < COMPILED_CFAR_MIN_SENSINGS * max(1, num_processes) else None


@contextlib.contextmanager
def _cfar_backend(name: str | None):
    """``$ISAC_CFAR_BACKEND`` set to ``name`` while the jobs run (pool workers inherit it), then
    restored; nothing when ``name`` is None."""
    from ..phy.cfar import BACKEND_ENV

    if name is None:
        yield
        return
    os.environ[BACKEND_ENV] = name
    try:
        yield
    finally:
        os.environ.pop(BACKEND_ENV, None)


def run_jobs(jobs: list, num_jobs: int | None = None, force: bool = False, on_done=None, on_nodes=None):
    """Execute ``jobs`` (runs, then campaign-level pooled nodes) in a process pool of
    ``num_jobs`` workers (default: all cores).

    Runs sharing a cached stage are ordered so the first one computes it (runs of one seed
    are grouped); ``on_done(job, status)`` is called as each finishes, ``on_nodes(counts)`` with
    its node tally (``{kind: [computed, reused]}``). On KeyboardInterrupt the pending runs are
    cancelled and the workers terminated before it propagates. A small amount of sensing work
    runs its OS-CFAR on numpy (:func:`cfar_backend_for`).
    """
    num_jobs = num_jobs or os.cpu_count() or 1
    in_process = num_jobs == 1 or len(jobs) == 1
    with _cfar_backend(cfar_backend_for(jobs, 1 if in_process else min(num_jobs, len(jobs)))):
        return _run_jobs(jobs, num_jobs, force, on_done, on_nodes, in_process)


def _run_jobs(jobs, num_jobs, force, on_done, on_nodes, in_process):
    results = []
    if in_process:
        fresh: set = set()
        for j in [j for b in batches(jobs) for j in b]:
            counts: dict = {}
            status = j.execute(force, frozenset(fresh), counts)
            fresh |= _keys_of(j)
            results.append((j, status))
            if on_nodes:
                on_nodes(counts)
            if on_done:
                on_done(j, status)
        return results
    # every node computes on one BLAS/OpenMP thread (isac_cli.determinism): the workers fill the cores
    ctx = multiprocessing.get_context("spawn")
    pool = None
    try:
        with _sigint_blocked():
            pool = ProcessPoolExecutor(max_workers=num_jobs, mp_context=ctx, initializer=_worker_init,
                                       initargs=(os.getpid(),))
        graph, deps = dependency_graph(jobs)
        waiting = [set(d) for d in deps]
        dependants: list[list[int]] = [[] for _ in graph]
        for i, d in enumerate(deps):
            for k in d:
                dependants[k].append(i)
        ready = [i for i, d in enumerate(waiting) if not d]  # a heap of indices: list order first
        heapq.heapify(ready)
        fresh: set = set()  # the nodes this invocation computed (a forced run does not redo them)
        running: dict = {}
        while ready or running:
            while ready and len(running) < num_jobs:  # one job per worker: the choice stays ours
                i = heapq.heappop(ready)
                with _sigint_blocked():  # submit() spawns the workers
                    running[pool.submit(_execute_star, (graph[i], force, frozenset(fresh)))] = i
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for f in finished:
                i = running.pop(f)
                j, status, counts = f.result()
                fresh |= _keys_of(graph[i])
                results.append((j, status))
                if on_nodes:
                    on_nodes(counts)
                if on_done:
                    on_done(j, status)
                for k in dependants[i]:
                    waiting[k].discard(i)
                    if not waiting[k]:
                        heapq.heappush(ready, k)
    except BaseException:
        if pool is not None:
            _abort_pool(pool)
        raise
    pool.shutdown(wait=True)
    return results

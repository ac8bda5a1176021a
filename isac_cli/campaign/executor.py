"""Expansion of a campaign into runs and their execution (process pool, cache, skip)."""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import yaml

from .. import __version__
from .manifest import Campaign, RunConfig
from .stages import STAGES, TIMING_ARTIFACTS, run_stage, stage_keys
from .store import StageCache, copy_atomic, file_hash, write_yaml
from ..channel.scene import Scene


@dataclass(frozen=True)
class RunJob:
    campaign: str
    configuration: str
    seed: int
    cfg: RunConfig
    scene: Scene
    out_root: Path

    @property
    def run_dir(self) -> Path:
        return self.out_root / "runs" / self.campaign / self.configuration / f"seed-{self.seed}"


def plan(campaign: Campaign, out_root: Path) -> list[RunJob]:
    return [RunJob(campaign.name, c, s, campaign.configs[c], campaign.scene, Path(out_root))
            for c, s in campaign.runs()]


def _run_record(job: RunJob, keys: dict[str, str], hashes: dict[str, str]) -> dict:
    return {
        "campaign": job.campaign, "configuration": job.configuration, "seed": job.seed,
        "isac_version": __version__, "stage_keys": keys, "artifacts": hashes,
        "config": job.cfg.model_dump(mode="json"), "scene": job.scene.model_dump(mode="json"),
    }


def is_complete(job: RunJob) -> bool:
    rec = job.run_dir / "run.yaml"
    if not rec.exists():
        return False
    try:
        old = yaml.safe_load(rec.read_text())
    except yaml.YAMLError:
        return False
    keys = stage_keys(job.cfg, job.scene, job.seed)
    return old.get("stage_keys") == keys and all((job.run_dir / f"{a}.parquet").exists() for a in old["artifacts"])


def execute(job: RunJob, force: bool = False, fresh: frozenset = frozenset()) -> str:
    """Run one job; returns "skipped" or "done". Artifacts land atomically; run.yaml last.

    ``force`` recomputes every stage except those whose cache key is in ``fresh`` (computed
    earlier in the same invocation), so a forced campaign computes each shared stage once.
    """
    if not force and is_complete(job):
        return "skipped"
    cache = StageCache(job.out_root / "cache")
    keys = stage_keys(job.cfg, job.scene, job.seed)
    tables: dict[str, dict] = {}
    for st in STAGES:
        key = keys[st.name]
        if (not force or (st.name, key) in fresh) and cache.has(st.name, key):
            tables[st.name] = cache.get(st.name, key, st.outputs)
            continue
        up = {st.upstream: tables[st.upstream]} if st.upstream else {}
        out = run_stage(st, job.cfg, job.scene, job.seed, up)
        cache.put(st.name, key, out)
        tables[st.name] = out
    hashes = {}
    for st in STAGES:
        for name in st.outputs:
            src = cache.entry(st.name, keys[st.name]) / f"{name}.parquet"
            dst = job.run_dir / f"{name}.parquet"
            copy_atomic(src, dst)
            if name not in TIMING_ARTIFACTS:
                hashes[name] = file_hash(dst)
    write_yaml(_run_record(job, keys, hashes), job.run_dir / "run.yaml")
    return "done"


def _execute_star(args):
    job, force, fresh = args
    return job, execute(job, force, fresh)


def _keys_of(job: RunJob) -> set:
    return {(name, key) for name, key in stage_keys(job.cfg, job.scene, job.seed).items()}


def run_jobs(jobs: list[RunJob], num_jobs: int | None = None, force: bool = False, on_done=None):
    """Execute ``jobs`` in a process pool of ``num_jobs`` workers (default: all cores).

    Runs sharing a cached stage are ordered so the first one computes it (runs of one seed
    are grouped); ``on_done(job, status)`` is called as each finishes.
    """
    num_jobs = num_jobs or os.cpu_count() or 1
    results = []
    if num_jobs == 1 or len(jobs) == 1:
        fresh: set = set()
        for j in jobs:
            status = execute(j, force, frozenset(fresh))
            fresh |= _keys_of(j)
            results.append((j, status))
            if on_done:
                on_done(j, status)
        return results
    # Jobs that share a sensing key must not race to compute it: run the first of each group
    # before the rest.
    first, rest, seen = [], [], set()
    for j in jobs:
        k = stage_keys(j.cfg, j.scene, j.seed)["sensing"]
        (rest if k in seen else first).append(j)
        seen.add(k)
    # One BLAS/OpenMP thread per worker: the workers already fill the cores, and oversubscribed
    # spinning BLAS threads made the per-CPI sensing ~8x slower. Spawned workers read these at
    # numpy import, so the parent's already-initialised thread pools are not inherited.
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=num_jobs, mp_context=ctx) as pool:
        fresh: frozenset = frozenset()
        for batch in (first, rest):
            futs = [pool.submit(_execute_star, (j, force, fresh)) for j in batch]
            for f in as_completed(futs):
                j, status = f.result()
                results.append((j, status))
                if on_done:
                    on_done(j, status)
            fresh = frozenset().union(*(_keys_of(j) for j in batch)) if batch else fresh
    return results

"""Bit-identical anywhere: the same manifest and seed give the same bytes whatever the BLAS /
OpenMP thread count of the process that computes them (isac_cli.determinism)."""

import hashlib
import os
import subprocess
import sys

import scipy.linalg  # noqa: F401  (its own OpenBLAS: listed before the pools are counted)
from threadpoolctl import threadpool_info, threadpool_limits

from conftest import ROOT
from isac_cli.campaign.executor import execute, plan
from isac_cli.campaign.manifest import load_campaign
from isac_cli.campaign.stages import TIMING_ARTIFACTS
from isac_cli.determinism import one_thread, thread_counts

MANIFEST = ROOT / "tests" / "data" / "threads.yaml"


def _artifacts(run_dir):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(run_dir.glob("*.parquet"))
            if p.stem not in TIMING_ARTIFACTS} | {"run.yaml": (run_dir / "run.yaml").read_bytes()}


def _blas_threads() -> list[int]:
    return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]


def test_one_thread_pins_every_blas_pool_and_restores_it():
    with threadpool_limits(2):
        before = _blas_threads()
        with one_thread():
            assert thread_counts() and set(thread_counts().values()) == {1}
            assert set(_blas_threads()) == {1}
            with one_thread():  # re-entrant
                pass
            assert set(_blas_threads()) == {1}
        assert _blas_threads() == before


def test_one_run_under_1_2_and_4_blas_threads_gives_the_same_bytes(tmp_path, monkeypatch):
    from isac_cli.phy.pipeline import SensingPipeline

    seen = []
    process = SensingPipeline.process

    def spy(self, *a, **k):  # the thread count the sensing arithmetic actually ran on
        seen.append(tuple(_blas_threads()))
        return process(self, *a, **k)

    monkeypatch.setattr(SensingPipeline, "process", spy)
    job0 = plan(load_campaign(MANIFEST), tmp_path)[0]
    digests = {}
    for n in (1, 2, 4):
        job = type(job0)(job0.campaign, job0.configuration, job0.seed, job0.cfg, job0.scene, tmp_path / f"t{n}")
        with threadpool_limits(n):
            assert execute(job) == "done"
        digests[n] = _artifacts(job.run_dir)
    assert digests[1] == digests[2] == digests[4]
    assert len(seen) == 3 * 4 and set(seen) == {(1,) * len(seen[0])}


def test_cli_ignores_the_users_blas_thread_variables(tmp_path):
    """`OPENBLAS_NUM_THREADS=2 isac run ...` (a common workstation setting) writes the bytes of the default."""
    digests = []
    for n in ("1", "2"):
        env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
        env.update(OPENBLAS_NUM_THREADS=n, OMP_NUM_THREADS=n)
        out = tmp_path / f"o{n}"
        r = subprocess.run([sys.executable, "-m", "isac_cli.cli", "run", str(MANIFEST), "--out", str(out), "-j", "1"],
                           env=env, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        digests.append(_artifacts(out / "runs" / "threads" / "testbed" / "seed-1001"))
    assert digests[0] == digests[1]

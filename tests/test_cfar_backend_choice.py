"""`auto` OS-CFAR backend sized to the work: a run too small for the compiled kernel to pay for
its load senses on numpy (numba never imported), with the bytes the compiled kernel gives."""

import hashlib
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT
from isac_cli.campaign.executor import COMPILED_CFAR_MIN_SENSINGS, cfar_backend_for, plan, run_jobs
from isac_cli.campaign.manifest import load_campaign
from isac_cli.campaign.stages import TIMING_ARTIFACTS
from isac_cli.phy.cfar import BACKEND_ENV

SMOKE = ROOT / "tests" / "data" / "smoke.yaml"


def test_the_choice_follows_the_sensing_work_per_process(monkeypatch):
    monkeypatch.delenv(BACKEND_ENV, raising=False)
    jobs = plan(load_campaign(ROOT / "campaigns" / "flat_los.yaml"), Path("unused"))
    work = sum(j.cfg.resolved_num_cpi * len(j.cfg.bistatic_pairs) for j in jobs)
    assert work == 75 * 64  # 75 runs of 64 CPIs, one pair each
    assert cfar_backend_for(jobs, 1) is None and cfar_backend_for(jobs, 2) is None  # auto: compiled
    assert cfar_backend_for(jobs[:1], 1) == "numpy"  # one seed: 64 sensings
    assert cfar_backend_for(jobs[:2], 1) == "numpy" and cfar_backend_for(jobs[:3], 1) is None  # 128 / 192
    assert cfar_backend_for(jobs, work // COMPILED_CFAR_MIN_SENSINGS + 1) == "numpy"  # spread over many workers
    monkeypatch.setenv(BACKEND_ENV, "numba")
    assert cfar_backend_for(jobs[:1], 1) is None  # the user's choice stands


def test_run_jobs_restores_the_environment(tmp_path, monkeypatch):
    monkeypatch.delenv(BACKEND_ENV, raising=False)
    seen = []
    camp = load_campaign(SMOKE)
    results = run_jobs(plan(camp, tmp_path), num_jobs=1, on_done=lambda j, s: seen.append(os.environ.get(BACKEND_ENV)))
    assert [s for _, s in results] == ["done"] and seen == ["numpy"]
    assert BACKEND_ENV not in os.environ


def _run(manifest: Path, out: Path, env: dict) -> str:
    code = ("import sys\nfrom isac_cli.cli import main\n"
            f"sys.argv = ['isac', 'run', {str(manifest)!r}, '--out', {str(out)!r}, '-j', '1', '--allow-outside']\n"
            "try:\n    main()\nexcept SystemExit as e:\n    assert not e.code, e.code\n"
            "print('numba' in sys.modules)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                       env={**env, "PYTHONPATH": str(ROOT)})
    assert p.returncode == 0, p.stderr
    return p.stdout.strip().splitlines()[-1]


def _artifacts(root: Path) -> dict:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted((root / "runs").rglob("*.parquet")) if p.stem not in TIMING_ARTIFACTS}


@pytest.mark.skipif(importlib.util.find_spec("numba") is None, reason="the fast extra (numba) is not installed")
@pytest.mark.parametrize("extra", ["", "channel: {fidelity: waveform, output_stage: {bits: 8}}\n"],
                         ids=["estimate", "waveform"])  # waveform: the output-stage quantiser's kernel too
def test_a_small_run_never_imports_numba_and_gives_the_compiled_kernels_bytes(tmp_path, extra):
    manifest = tmp_path / "small.yaml"
    manifest.write_text(f"extends: {SMOKE}\ncampaign: small\n{extra}")
    env = {k: v for k, v in os.environ.items() if k != BACKEND_ENV}
    assert _run(manifest, tmp_path / "auto", env) == "False"
    assert _run(manifest, tmp_path / "numba", {**env, BACKEND_ENV: "numba"}) == "True"
    got, ref = _artifacts(tmp_path / "auto"), _artifacts(tmp_path / "numba")
    assert len(got) >= 5 and got == ref

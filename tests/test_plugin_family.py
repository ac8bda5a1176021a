"""A campaign family from an installed distribution runs end to end, touching no file of isac.

tests/plugin/ is a distribution of its own (``isac-toy-family``, its own pyproject.toml) whose
entry point ``isac.families: toy`` declares a metric family, a macro family, a template, a
figure and a claim. It is installed into a directory of its own and put on the path of the
``isac`` processes the test starts, exactly as ``pip install`` beside isac would.
"""

import os
import re
import shutil
import subprocess
import sys

import pandas as pd
import pytest

from conftest import ROOT

PLUGIN = ROOT / "tests" / "plugin"


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    src = tmp_path_factory.mktemp("src") / "isac-toy-family"
    shutil.copytree(PLUGIN, src, ignore=shutil.ignore_patterns("__pycache__", "build", "*.egg-info"))
    target = tmp_path_factory.mktemp("site")
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                        "--no-index", "--target", str(target), str(src)], capture_output=True, text=True, timeout=300)
    if r.returncode != 0 and "setuptools" in r.stderr and "requirement" in r.stderr.lower():
        pytest.skip(f"setuptools>=70.1 (the dev extra) is needed to build the plug-in: {r.stderr.strip()[-200:]}")
    assert r.returncode == 0, r.stderr
    return target


def _isac(site, *args, cwd):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep))
    return subprocess.run([sys.executable, "-m", "isac_cli.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=300, env=env, cwd=cwd)


def test_an_installed_family_runs_its_campaign_aggregate_render_figure_and_claim(site, tmp_path):
    out, empty = tmp_path / "out", tmp_path / "no-templates"
    empty.mkdir()
    manifest = site / "isac_toy" / "campaigns" / "toy.yaml"
    r = _isac(site, "validate", manifest, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r = _isac(site, "run", manifest, "--out", out, "-j", "1", cwd=tmp_path)
    assert r.returncode == 0 and "1 run(s) computed" in r.stdout, r.stderr
    run = out / "runs" / "toy" / "baseline" / "seed-7"
    det = pd.read_parquet(run / "detections.parquet")
    stored = pd.read_parquet(run / "metrics.toy_peak.parquet").set_index("metric").value
    assert stored["max_snr_db"] == det.snr_db.max() and stored["num_detections"] == len(det) > 0
    assert _isac(site, "aggregate", "--out", out, cwd=tmp_path).returncode == 0
    r = _isac(site, "render-tex", "--out", out, "--templates", empty, cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    tex = (out / "tex" / "toy_numbers.tex").read_text()
    assert dict(re.findall(r"\\newcommand\{\\(\w+)\}\{([^}]*)\}", tex)) == {
        "TOYpeakSnr": f"{det.snr_db.max():.2f}", "TOYpeakN": f"{len(det)}"}
    r = _isac(site, "figures", "--out", out, cwd=tmp_path)
    assert r.returncode == 0 and (out / "figures" / "toy_snr.png").stat().st_size > 0, r.stderr
    r = _isac(site, "claims", "--out", out, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    row = next(ln for ln in r.stdout.splitlines() if "The toy transit is detected" in ln)
    assert f"strongest SNR {det.snr_db.max():.1f} dB" in row and ("**holds**" in row) == (det.snr_db.max() > 10)


def test_without_the_distribution_its_family_is_unknown(tmp_path):
    """The same manifest without the plug-in on the path: one line naming the unknown family."""
    manifest = PLUGIN / "isac_toy" / "campaigns" / "toy.yaml"
    r = subprocess.run([sys.executable, "-m", "isac_cli.cli", "validate", str(manifest)], capture_output=True,
                       text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == 2 and "metrics.families.1: got 'toy_peak'" in r.stderr

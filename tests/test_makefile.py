"""The Makefile's `make all` plan, read with `make -n` (nothing runs): the live runs alone before
the batch by default, beside the batch on their own core with LIVE=beside, and a bad LIVE refused."""

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.skipif(shutil.which("make") is None, reason="GNU make not installed")


def _plan(*args: str) -> subprocess.CompletedProcess:
    # -o: take the virtual environment as made, so the dry run plans no install
    return subprocess.run(["make", "-n", "--no-print-directory", "-o", ".venv/.installed", "all", *args],
                          cwd=ROOT, capture_output=True, text=True, timeout=60)


def test_default_all_runs_the_live_runs_alone_then_the_batch():
    p = _plan()
    assert p.returncode == 0, p.stderr
    out = p.stdout
    live, batch = out.index("isac live campaigns/latency.yaml"), out.index("isac run campaigns/flat_los.yaml")
    assert live < batch  # one after the other, live first
    assert "taskset" not in out and "outputs/live.log" not in out
    # the read steps: aggregate -> render-tex / claims beside figures, then the report last
    assert out.index("isac aggregate") < out.index("isac render-tex") < out.index("isac report")
    assert out.index("isac figures") < out.index("isac report")


def test_live_beside_gives_the_live_runs_and_the_batch_their_own_cores():
    out = _plan("LIVE=beside").stdout
    assert "taskset -c 0 sh -c '.venv/bin/isac live campaigns/latency.yaml --parallel 4'" in out
    assert "> outputs/live.log 2>&1 & lp=$!" in out and "wait $lp" in out
    line = next(ln for ln in out.splitlines() if "isac run campaigns/flat_los.yaml" in ln)
    assert "taskset -c 1-$((" in line  # the batch off CPU 0 while the live runs last ...
    # ... then the live runs' shell hands every process below make's shell every core
    live = out.index("isac live campaigns/latency.yaml")
    assert live < out.index("taskset -a -p -c 0-") < out.index("> outputs/live.log 2>&1 & lp=$!")
    assert "tree=$$; new=$$;" in out and line.rstrip().endswith("rc=$?; el $s run; \\")  # the batch in front
    assert out.index("isac live campaigns/latency.yaml") < out.index("isac run campaigns/flat_los.yaml")


def test_an_unknown_live_mode_is_one_error():
    p = _plan("LIVE=sometimes")
    assert p.returncode == 2
    assert "LIVE=sometimes: expected alone (the default) or beside" in p.stderr

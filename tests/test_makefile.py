"""The Makefile's `make all` plan, read with `make -n` (nothing runs): the live runs alone before
the batch by default, beside an idle-priority batch with LIVE=beside, and a bad LIVE refused."""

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
    assert "chrt -i 0" not in out and "nice -n 19" not in out and "outputs/live.log" not in out
    # the read steps: aggregate -> render-tex / claims beside figures, then the report last
    assert out.index("isac aggregate") < out.index("isac render-tex") < out.index("isac report")
    assert out.index("isac figures") < out.index("isac report")


def test_live_beside_puts_the_batch_at_idle_priority_and_the_live_runs_in_the_background():
    out = _plan("LIVE=beside").stdout
    line = next(ln for ln in out.splitlines() if "isac run campaigns/flat_los.yaml" in ln)
    assert line.lstrip().startswith(("chrt -i 0 ", "nice -n 19 "))
    assert "> outputs/live.log 2>&1 & lp=$!" in out and "wait $lp" in out
    assert out.index("isac live campaigns/latency.yaml") < out.index("isac run campaigns/flat_los.yaml")


def test_an_unknown_live_mode_is_one_error():
    p = _plan("LIVE=sometimes")
    assert p.returncode == 2
    assert "LIVE=sometimes: expected alone (the default) or beside" in p.stderr

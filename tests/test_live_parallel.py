"""``isac live --parallel``: concurrent live runs, each in its own slot of the CPI period.

No test asserts a duration on the shared host; the phase check below compares two host-clock
instants of one run with the slot they were scheduled for, at a tolerance of one slot.
"""

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

pytest.importorskip("asn1tools", reason="the live extra (asn1tools) is not installed")

from isac_cli.campaign.executor import execute, plan  # noqa: E402
from isac_cli.campaign.manifest import load_campaign  # noqa: E402
from isac_cli.live.proc import Spec  # noqa: E402
from isac_cli.live.supervisor import slot_busy_ms  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "tests" / "data" / "smoke.yaml"
ISAC = [sys.executable, "-m", "isac_cli.cli"]
HASHED = ["truth", "detections", "cpi", "margins", "rd_snapshot", "tracks", "tracker_cpi"]
PERIOD_S = 0.4


def _manifest(tmp_path) -> Path:
    p = tmp_path / "pair.yaml"
    p.write_text(f"extends: {SMOKE}\ncampaign: pair\nseeds: [7]\nconfigurations:\n  e2: {{}}\n  both: {{}}\n")
    return p


@pytest.fixture(scope="module")
def parallel(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("parallel")
    m = _manifest(tmp)
    out = tmp / "out"
    r = subprocess.run([*ISAC, "live", m, "--allow-outside", "--pace", str(PERIOD_S), "--parallel", "2", "--out", out],
                       capture_output=True, text=True, timeout=180, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    return m, out, r


def _record(d: Path) -> dict:
    return yaml.safe_load((d / "run.yaml").read_text())


def test_each_parallel_run_is_its_batch_run(parallel, tmp_path):
    m, out, _ = parallel
    camp = load_campaign(m, allow_outside=True)
    for job, live in zip(plan(camp, tmp_path), plan(camp, out)):
        assert execute(job) == "done"
        a, b = _record(job.run_dir), _record(live.run_dir)
        assert {k: b["artifacts"][k] for k in HASHED} == {k: a["artifacts"][k] for k in HASHED}
        assert execute(live) == "skipped"  # the batch executor takes the live run as complete and verified


def test_transport_auto_is_the_configuration_name(parallel):
    _, out, _ = parallel
    recs = {c: _record(out / "runs" / "pair" / c / "seed-7")["live"] for c in ("e2", "both")}
    assert recs["e2"]["transport"] == "e2" and recs["e2"]["queue_received"] == 0
    assert recs["both"]["transport"] == "both" and recs["both"]["queue_received"] == 3


def test_the_streams_start_in_their_slots(parallel):
    _, out, r = parallel
    recs = [_record(out / "runs" / "pair" / c / "seed-7")["live"] for c in ("e2", "both")]
    assert [x["slot"] for x in recs] == [0, 1] and {x["num_slots"] for x in recs} == {2}
    slot_ms = PERIOD_S / 2 * 1e3
    assert {x["slot_ms"] for x in recs} == {slot_ms}
    for x in recs:
        # CPI 0 ends one period after the common epoch, plus the slot's offset; the wake-up is late
        # by the scheduler's latency only, far less than a slot
        due = PERIOD_S * 1e3 + x["slot"] * slot_ms
        assert due <= x["first_cpi_after_epoch_ms"] < due + slot_ms / 2
    # the processes' lines carry their run's name
    assert "[e2/seed-7] gnb: stream starts" in r.stderr and "[both/seed-7] gnb: stream starts" in r.stderr
    assert "slot 2 of 2 (200 ms into each period)" in r.stderr
    # slot 1's last CPI is measured half a period after slot 0's: slot 0's xApp writes nothing
    # (its tables, its record) before that CPI has been sent
    err = r.stderr
    assert err.index("[both/seed-7] gnb: stream done") < err.index("[e2/seed-7] xapp: done:")


def test_slot_busy_is_the_stages_plus_the_next_channel(tmp_path):
    pd.DataFrame({"cpi": [0, 0, 0, 1, 1, 2], "ms": [5.0, 2.0, 1.0, 6.0, 3.0, 4.0]}).to_parquet(tmp_path / "latency.parquet")
    # two pairs: the CPI's one emulation is on both rows
    pd.DataFrame({"cpi": [0, 0, 1, 1, 2, 2], "channel_ms": [40.0, 40.0, 50.0, 50.0, 45.0, 45.0]}).to_parquet(
        tmp_path / "timing.parquet")
    assert slot_busy_ms(tmp_path) == {0: 8.0 + 50.0, 1: 9.0 + 45.0, 2: 4.0}


def test_slot_offsets():
    s = Spec("m", "c", 1, "d", pace="radio", slot=3, num_slots=4)
    assert s.slot_offset_s(0.64) == pytest.approx(0.48)
    assert Spec("m", "c", 1, "d", pace="0.2", slot=1, num_slots=2).slot_offset_s(0.64) == pytest.approx(0.1)
    assert Spec("m", "c", 1, "d").slot_offset_s(0.64) == 0.0


def _live(tmp_path, manifest, *args, timeout=60):
    return subprocess.run([*ISAC, "live", manifest, "--allow-outside", *map(str, args), "--out", tmp_path / "o"],
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT)


@pytest.mark.parametrize("pace", ["max", "0"])
def test_parallel_refuses_an_unpaced_stream(tmp_path, pace):
    r = _live(tmp_path, _manifest(tmp_path), "--pace", pace, "--parallel", "2")
    assert r.returncode == 2 and "--parallel needs a paced stream" in r.stderr and len(r.stderr.splitlines()) == 1
    assert not (tmp_path / "o").exists()
    # one run selected: nothing runs in parallel, so an unpaced stream is fine
    assert _live(tmp_path, _manifest(tmp_path), "--pace", pace, "--parallel", "2", "-c", "e2").returncode == 0


def test_parallel_refuses_one_sqlite_file_for_several_runs(tmp_path):
    r = _live(tmp_path, _manifest(tmp_path), "--pace", "0.4", "--parallel", "2", "--store",
              f"sqlite:///{tmp_path / 'one.sqlite'}")
    assert r.returncode == 2 and "one SQLite file holds one run's tracks" in r.stderr
    assert not (tmp_path / "o").exists()


def test_parallel_refuses_different_periods_before_anything_runs(tmp_path):
    p = tmp_path / "periods.yaml"
    p.write_text(f"extends: {SMOKE}\ncampaign: periods\nseeds: [7]\nconfigurations:\n  a: {{}}\n  b: {{}}\n"
                 "  c: {}\n  d: {srs: {num_occasions: 32}}\n")
    r = _live(tmp_path, p, "--parallel", "2")  # radio pace: rounds (a, b) and (c, d); (c, d) cannot share
    assert r.returncode == 2 and "the runs' CPI periods differ" in r.stderr
    assert not (tmp_path / "o").exists()


def test_rounds_are_balanced(tmp_path):
    p = tmp_path / "three.yaml"
    p.write_text(f"extends: {SMOKE}\ncampaign: three\nseeds: [7, 8, 9]\n")
    r = _live(tmp_path, p, "--pace", "0.3", "--parallel", "2", timeout=180)
    assert r.returncode == 0, r.stderr
    recs = [_record(tmp_path / "o" / "runs" / "three" / "baseline" / f"seed-{s}")["live"] for s in (7, 8, 9)]
    assert [(x["slot"], x["num_slots"]) for x in recs] == [(0, 2), (1, 2), (0, 1)]


def _node_pid(role: str, run_dir: Path) -> int | None:
    for d in Path("/proc").iterdir():
        try:
            cmd = (d / "cmdline").read_bytes().split(b"\0")
        except (OSError, ValueError):
            continue
        if b"isac_cli.live.node" in cmd and role.encode() in cmd and str(run_dir).encode() in b" ".join(cmd):
            return int(d.name)
    return None


def test_a_killed_process_names_its_run_and_stops_the_group(tmp_path):
    out = tmp_path / "o"
    p = subprocess.Popen([*ISAC, "live", _manifest(tmp_path), "--allow-outside", "--pace", "0.5", "--parallel", "2",
                          "--out", out], stderr=subprocess.PIPE, text=True, cwd=ROOT)
    lines = []
    for line in p.stderr:
        lines.append(line)
        if "[both/seed-7] gnb: stream starts" in line:
            break
    victim = _node_pid("gnb", out / "runs" / "pair" / "e2" / "seed-7")
    assert victim is not None
    import os
    import signal

    os.kill(victim, signal.SIGKILL)
    err = "".join(lines) + p.stderr.read()
    assert p.wait(timeout=60) == 1
    assert f"error: live: pair/e2/seed-7: gnb (pid {victim}) was killed by SIGKILL" in err
    assert "stopped the group's other runs: pair/both/seed-7 left incomplete (no run.yaml)" in err
    assert not (out / "runs" / "pair" / "both" / "seed-7" / "run.yaml").exists()
    assert _node_pid("", out) is None  # no process of the plane left


def test_a_failed_re_run_leaves_the_complete_run_whole(tmp_path):
    m = _manifest(tmp_path)
    out = tmp_path / "o"
    job = next(j for j in plan(load_campaign(m, allow_outside=True), out) if j.configuration == "e2")
    assert execute(job) == "done"
    before = {f.name: f.read_bytes() for f in job.run_dir.iterdir() if f.is_file() and f.name != ".lock"}
    p = subprocess.Popen([*ISAC, "live", m, "--allow-outside", "--pace", "0.5", "-c", "e2", "--out", out],
                         stderr=subprocess.PIPE, text=True, cwd=ROOT)
    lines = []
    for line in p.stderr:
        lines.append(line)
        if "gnb: stream starts" in line:
            break
    victim = _node_pid("gnb", job.run_dir)
    assert victim is not None
    # the live view stays where `isac dashboard --follow --run <run>` looks, the artifacts do not
    assert (job.run_dir / "live.sqlite").exists() and (job.run_dir / ".live-attempt").is_dir()
    import os
    import signal

    os.kill(victim, signal.SIGKILL)
    err = "".join(lines) + p.stderr.read()
    assert p.wait(timeout=60) == 1 and f"gnb (pid {victim}) was killed by SIGKILL" in err
    after = {f.name: f.read_bytes() for f in job.run_dir.iterdir() if f.is_file() and f.name != ".lock"}
    assert after == before  # the record and every artifact as the batch left them
    assert not (job.run_dir / ".live-attempt").exists()
    assert execute(job) == "skipped"  # still complete and verified

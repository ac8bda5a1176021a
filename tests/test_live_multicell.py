"""`isac live` with several cells: one gNB process (E2 node) per cell, one RIC, one xApp."""

import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml

pytest.importorskip("asn1tools", reason="the live extra (asn1tools) is not installed")
pytest.importorskip("pycrate_asn1dir", reason="the live extra (pycrate) is not installed")

from isac_cli.campaign.executor import execute, plan  # noqa: E402
from isac_cli.campaign.manifest import load_campaign  # noqa: E402
from isac_cli.live.ric import route_to, split_route  # noqa: E402
from isac_cli.live.sequence import CpiSequencer  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TWO = ROOT / "tests" / "data" / "smoke_2cells.yaml"
HASHED = ["truth", "detections", "cpi", "margins", "rd_snapshot", "tracks", "tracker_cpi"]


def test_sequencer_assembles_a_cpi_from_streams_out_of_step():
    """Cell 1 (pairs 1, 2) runs two CPIs ahead of cell 0 (pair 0): nothing is rejected, and each
    CPI goes out once, in order, when the slower cell delivers it."""
    seq = CpiSequencer(num_cpi=4, num_pairs=3, pair_streams=[0, 1, 1])
    out = []
    stream = [(0, 1), (0, 2), (1, 1), (1, 2), (2, 1), (2, 2), (0, 0), (1, 0), (3, 1), (3, 2), (2, 0), (3, 0)]
    for cpi, pair in stream:
        got = seq.offer(cpi, pair, 1 if pair == 0 else 2, (cpi, pair))
        if got is not None:
            out.append((cpi, [p for _, p in got]))
    assert out == [(c, [0, 1, 2]) for c in range(4)] and seq.num_rejected == 0


def test_sequencer_checks_each_stream_on_its_own():
    seq = CpiSequencer(num_cpi=8, num_pairs=2, pair_streams=[0, 1])
    assert seq.offer(0, 0, 1, "a") is None
    assert seq.offer(2, 0, 1, "b") is None and seq.last_reason == "a CPI ahead of the next one due"
    assert seq.offer(0, 1, 2, "c") is None and seq.last_reason == "a pair count or pair the run does not have"
    assert seq.offer(0, 1, 1, "d") == ["a", "d"]
    assert seq.offer(0, 1, 1, "e") is None and seq.last_reason == "a CPI already tracked (replayed or duplicated)"
    # a stream that starts late: the CPIs it never sends are passed over, later ones tracked
    late = CpiSequencer(num_cpi=8, num_pairs=2, pair_streams=[0, 1])
    for c in range(3):
        late.offer(c, 0, 1, c)
    assert late.offer(2, 1, 1, "x") == [2, "x"] and late.passed_over == [0, 1]


def test_routing_prefix_round_trip():
    assert split_route(route_to(0xE3, b"\x00\x08pdu")) == (0xE3, b"\x00\x08pdu")
    assert split_route(b"\x00\x08pdu") == (None, b"\x00\x08pdu")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    from isac_cli.live.c2.stub import C2Stub, read_log

    pytest.importorskip("sapient_msg", reason="the c2 extra is not installed")
    out = tmp_path_factory.mktemp("mc")
    jobs = {j.configuration: j for j in plan(load_campaign(TWO), out / "batch")}
    assert all(execute(j) == "done" for j in jobs.values())
    log = out / "c2.jsonl"
    with C2Stub(("127.0.0.1", 0), log) as stub:
        r = subprocess.run([sys.executable, "-m", "isac_cli.cli", "live", str(TWO), "--pace", "max", "--out",
                            str(out / "live"), "--c2", f"sapient://127.0.0.1:{stub.port}"],
                           capture_output=True, text=True, timeout=300, cwd=ROOT)
        assert r.returncode == 0, r.stderr
        deadline = time.monotonic() + 10
        while not any(m["event"] == "closed" for m in read_log(log)) and time.monotonic() < deadline:
            time.sleep(0.05)  # the sink's connection closed: every message it sent is logged
    live = out / "live" / "runs" / "smoke_2cells"
    return ({c: j.run_dir for c, j in jobs.items()}, {c: live / c / "seed-7" for c in jobs}, r.stderr, read_log(log))


def test_two_gnb_processes_two_e2_nodes_one_xapp(runs):
    _, lives, err, _ = runs
    live = lives["baseline"]
    rec = yaml.safe_load((live / "run.yaml").read_text())["live"]
    assert rec["e2_nodes"] == 2
    assert rec["cpis_tracked"] == 6 and rec["indications_received"] == 12  # 6 CPIs x (1 pair per cell) x 2 nodes
    lines = err.splitlines()
    assert any(ln.startswith("gnb: stream starts") and "cell 0" in ln for ln in lines)
    assert any(ln.startswith("gnb2: stream starts") and "cell 1" in ln for ln in lines)
    assert sum("E2 SETUP from node" in ln for ln in lines) == 4  # two runs, two nodes each
    assert any("at E2 node 0xe2 (cell 0)" in ln for ln in lines) and any("at E2 node 0xe3 (cell 1)" in ln for ln in lines)
    assert not (live / ".cells").exists()


@pytest.mark.parametrize("conf", ["baseline", "ci"])
def test_live_tables_equal_the_batch_run(runs, conf):
    """Measurement fusion (baseline) and per-cell trackers with covariance intersection (ci)."""
    batches, lives, _, _ = runs
    batch, live = batches[conf], lives[conf]
    for name in HASHED:
        assert (live / f"{name}.parquet").read_bytes() == (batch / f"{name}.parquet").read_bytes(), name
    det = pd.read_parquet(live / "detections.parquet")
    assert set(det.pair) == {0, 1}  # both cells' reports reached the xApp


def test_c2_stub_gets_one_valid_detection_report_per_track_update(runs):
    batches, _, _, log = runs
    per_run = [pd.read_parquet(batches[c] / "tracks.parquet") for c in ("baseline", "ci")]
    tracks = pd.concat(per_run)
    msgs = [m for m in log if m["event"] == "message"]
    dets = [m["message"]["detection_report"] for m in msgs if m["type"] == "detection_report"]
    assert len(tracks) > 0 and len(dets) == len(tracks)
    assert msgs[0]["type"] == "registration" and all(m["valid"] for m in msgs), [m["problems"] for m in msgs]
    # one object per track: the fused track keeps one identity through both cells' reports
    assert len({d["object_id"] for d in dets}) == sum(t.track.nunique() for t in per_run)  # object ids per run

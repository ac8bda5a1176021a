"""`isac export` and `isac c2-stub` through the CLI, on a small synthetic run directory."""

import os
import signal
import socket
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from conftest import ROOT
from isac_cli.campaign.store import RECORD_HASH, file_hash, record_digest, run_dir
from isac_cli.cli import app
from isac_cli.tracking.types import TRACK_COLUMNS

gen = pytest.importorskip("asterix.generated")
pytest.importorskip("sapient_msg.bsi_flex_335_v2_0.sapient_message_pb2")
from asterix.base import Bits, RawDatablock  # noqa: E402

from isac_cli.live.c2 import sapient as sp  # noqa: E402

runner = CliRunner()
SMOKE = ROOT / "tests" / "data" / "smoke.yaml"


def _tracks(num_cpi=3) -> pd.DataFrame:
    rows = []
    for c in range(num_cpi):
        for k, (dim, status) in enumerate([(3, "confirmed" if c else "tentative"), (2, "coasted")]):
            n = 6 if dim == 3 else 4
            P = np.eye(n) * (1.0 + k)
            rows.append(dict(cpi=c, t_s=0.64 * c, track=k + 1, status=status, x_m=10.0 * c + 100 * k, y_m=-5.0 * c,
                             z_m=50.0, vx_mps=15.6, vy_mps=-7.8, vz_mps=0.0, cov_xx=P[0, 0], cov_xy=0.0,
                             cov_yy=P[1, 1], cov=P.ravel().tolist(), nis=1.2 if status != "coasted" else np.nan,
                             detection=0, pair=0, bridged=False))
    return pd.DataFrame(rows, columns=TRACK_COLUMNS)


def _record(d, campaign, configuration, seed, c2=None):
    """An intact run record of ``d`` listing its tracks table with the sha256 it has now (what
    `isac run` writes, reduced to what export reads)."""
    rec = {"campaign": campaign, "configuration": configuration, "seed": seed, "stage_keys": {},
           "artifacts": {"tracks": file_hash(d / "tracks.parquet")}, "config": {"c2": c2 or {}}, "scene": {}}
    rec[RECORD_HASH] = record_digest(rec)
    (d / "run.yaml").write_text(yaml.safe_dump(rec))


def _run_dir(root, c2=None, record=True):
    d = root / "runs" / "camp" / "conf" / "seed-3"
    d.mkdir(parents=True)
    _tracks().to_parquet(d / "tracks.parquet", index=False)
    if record:
        _record(d, "camp", "conf", 3, c2)
    return d


def _cat062(data: bytes):
    dbs = RawDatablock.parse(Bits.from_bytes(data))
    assert not isinstance(dbs, ValueError)
    recs = []
    for db in dbs:
        r = gen.Cat_062_1_18.cv_uap.parse(db.get_raw_records())
        assert not isinstance(r, ValueError)
        recs.append(r)
    return recs


def test_export_asterix_uses_the_runs_c2_section(tmp_path):
    d = _run_dir(tmp_path, c2={"sac": 9, "sic": 42})
    out = tmp_path / "x" / "tracks.ast"
    res = runner.invoke(app, ["export", str(d), "--format", "asterix062", "--out", str(out)])
    assert res.exit_code == 0, res.output
    blocks = _cat062(out.read_bytes())
    assert [len(b) for b in blocks] == [2, 2, 2]                         # one block per CPI
    r = blocks[0][0]
    sac = r.get_item("010").variation
    assert (sac.get_item("SAC").as_uint(), sac.get_item("SIC").as_uint()) == (9, 42)
    assert [x.get_item("040").as_uint() for b in blocks for x in b] == [1, 2] * 3
    assert not [p for p in out.parent.iterdir() if p.name != "tracks.ast"]   # no temporary left


def test_export_sapient_from_a_manifest_run(tmp_path):
    d = run_dir(tmp_path, "smoke", "baseline", 7)
    d.mkdir(parents=True)
    _tracks().to_parquet(d / "tracks.parquet", index=False)
    _record(d, "smoke", "baseline", 7)
    out = tmp_path / "tracks.sapient"
    res = runner.invoke(app, ["export", str(SMOKE), "-c", "baseline", "-s", "7", "--runs", str(tmp_path),
                              "--format", "sapient", "--out", str(out)])
    assert res.exit_code == 0, res.output
    msgs = [sp.parse(p) for p in sp.split_frames(out.read_bytes())]
    kinds = [m.WhichOneof("content") for m in msgs]
    assert kinds == ["registration", "status_report"] + ["detection_report"] * 6 + ["status_report"]
    assert all(not sp.validate(m) for m in msgs)
    from isac_cli.config.c2 import default_node_id

    assert {m.node_id for m in msgs} == {default_node_id("smoke/baseline/seed-7")}
    assert [sp.ulid_payload(m.detection_report.object_id) for m in msgs[2:8]] == [1, 2] * 3


@pytest.mark.parametrize("args, needle", [
    (["{tmp}/nowhere", "--format", "sapient"], "no such run directory"),
    (["{run}", "--format", "kml"], "--format: got 'kml'"),
    (["{tmp}", "--format", "asterix062"], "run.yaml missing"),
    ([str(SMOKE), "-c", "nosuch", "--format", "asterix062"], "--config: got 'nosuch'; expected one of ['baseline']"),
    ([str(SMOKE), "-s", "8", "--format", "asterix062"], "--seed: got 8; expected one of [7]"),
    ([str(SMOKE), "-c", "baseline", "-s", "7", "--runs", "{tmp}/empty", "--format", "asterix062"], "run.yaml missing"),
])
def test_bad_export_input_is_one_line_exit_2(tmp_path, args, needle):
    d = _run_dir(tmp_path)
    args = [a.format(tmp=tmp_path, run=d) for a in args]
    res = runner.invoke(app, ["export", *args, "--out", str(tmp_path / "o.bin")])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.strip().splitlines() if ln]
    assert len(lines) == 1 and needle in lines[0] and lines[0].startswith("error:"), res.output
    assert not (tmp_path / "o.bin").exists()


def test_bad_c2_section_or_tracks_table(tmp_path):
    d = _run_dir(tmp_path, c2={"sac": 256})
    res = runner.invoke(app, ["export", str(d), "--format", "asterix062", "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "config.c2" in res.output and "sac" in res.output
    pd.DataFrame({"cpi": [0]}).to_parquet(d / "tracks.parquet")
    _record(d, "camp", "conf", 3)  # recorded as it is now: a table that is intact but not a tracks table
    res = runner.invoke(app, ["export", str(d), "--format", "sapient", "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "missing columns" in res.output


@pytest.mark.parametrize("damage, needle", [
    ("tracks", "tracks.parquet altered since the run"),    # +1000 m on x: a different stream otherwise
    ("record", "run.yaml truncated or edited"),            # the C2 section edited by hand
    ("no record", "run.yaml missing"),                     # default C2 site settings otherwise
])
def test_export_reads_only_what_the_run_recorded(tmp_path, damage, needle):
    d = _run_dir(tmp_path, c2={"sac": 9, "sic": 42})
    if damage == "tracks":
        t = pd.read_parquet(d / "tracks.parquet")
        t["x_m"] += 1000.0
        t.to_parquet(d / "tracks.parquet", index=False)
    elif damage == "record":
        (d / "run.yaml").write_text((d / "run.yaml").read_text().replace("sic: 42", "sic: 43"))
    else:
        (d / "run.yaml").unlink()
    out = tmp_path / "o.ast"
    res = runner.invoke(app, ["export", str(d), "--format", "asterix062", "--out", str(out)])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.strip().splitlines() if ln]
    assert len(lines) == 1 and needle in lines[0], res.output
    assert not out.exists()


def test_export_of_a_moved_run_directory(tmp_path):
    """A run directory copied away from runs/<campaign>/<configuration>/seed-N exports under the
    run id its record names."""
    d = _run_dir(tmp_path, c2={"sac": 9, "sic": 42})
    moved = tmp_path / "elsewhere"
    d.rename(moved)
    res = runner.invoke(app, ["export", str(moved), "--format", "asterix062", "--out", str(tmp_path / "o.ast")])
    assert res.exit_code == 0, res.output


def test_c2_stub_command(tmp_path):
    res = runner.invoke(app, ["c2-stub", "--listen", "nohost", "--log", str(tmp_path / "l")])
    assert res.exit_code == 2 and "expected HOST:PORT" in res.output
    log = tmp_path / "stub.jsonl"
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    p = subprocess.Popen([sys.executable, "-m", "isac_cli.cli", "c2-stub", "--listen", "127.0.0.1:0", "--log", str(log)],
                         stderr=subprocess.PIPE, text=True, cwd=ROOT, env=env)
    try:
        line = p.stderr.readline()
        assert "listening on 127.0.0.1:" in line, line
        port = int(line.split("listening on 127.0.0.1:")[1].split(",")[0])
        from isac_cli.config.c2 import C2Config

        enc = sp.SapientEncoder(C2Config(), "camp/conf/seed-0")
        with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
            s.sendall(sp.frame(enc.registration()))
            ack = sp.parse(sp.recv_frame(s))
        assert ack.registration_ack.acceptance and ack.destination_id == enc.node_id
    finally:
        p.send_signal(signal.SIGINT)
        assert p.wait(timeout=10) == 0
    from isac_cli.live.c2.stub import read_log

    assert [r.get("type") for r in read_log(log) if r["event"] == "message"] == ["registration"]


@pytest.mark.parametrize("log, needle", [
    ("{tmp}", "is a directory"),
    ("{tmp}/no/such/log.jsonl", "no such directory"),
])
def test_c2_stub_log_errors_name_the_log(tmp_path, log, needle):
    log = log.format(tmp=tmp_path)
    res = runner.invoke(app, ["c2-stub", "--listen", "127.0.0.1:0", "--log", log])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.strip().splitlines() if ln]
    assert len(lines) == 1 and lines[0].startswith(f"error: --log {log}: ") and needle in lines[0], res.output

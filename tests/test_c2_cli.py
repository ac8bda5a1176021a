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
from isac_cli.campaign.store import run_dir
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


def _run_dir(root, c2=None):
    d = root / "runs" / "camp" / "conf" / "seed-3"
    d.mkdir(parents=True)
    _tracks().to_parquet(d / "tracks.parquet", index=False)
    if c2 is not None:
        (d / "run.yaml").write_text(yaml.safe_dump({"campaign": "camp", "configuration": "conf", "seed": 3,
                                                    "config": {"c2": c2}}))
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
    (["{tmp}", "--format", "asterix062"], "no tracks table"),
    ([str(SMOKE), "-c", "nosuch", "--format", "asterix062"], "0 runs match"),
    ([str(SMOKE), "-c", "baseline", "-s", "7", "--runs", "{tmp}/empty", "--format", "asterix062"], "no tracks table"),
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
    (d / "run.yaml").unlink()
    res = runner.invoke(app, ["export", str(d), "--format", "sapient", "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "missing columns" in res.output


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

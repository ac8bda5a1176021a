"""The xApp's C2 hook (LiveTracker.sinks) and the C2 section of the run configuration."""

import socket

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from conftest import ROOT, run_config
from isac_cli.cli import app
from isac_cli.config.c2 import C2Config
from isac_cli.live.xapp import LiveTracker

SMOKE = ROOT / "tests" / "data" / "smoke.yaml"


def _row(cpi, track):
    P = np.eye(6)
    return dict(cpi=cpi, t_s=0.64 * cpi, track=track, status="confirmed", x_m=20.0 + cpi, y_m=-3.0, z_m=40.0,
                vx_mps=1.5, vy_mps=0.0, vz_mps=0.0, cov_xx=1.0, cov_xy=0.0, cov_yy=1.0, cov=P.ravel().tolist(),
                nis=0.7, detection=0, pair=0, bridged=False)


class _Tracker:
    """Stands in for the batch tracker: CPI c yields tracks 1..c+1."""
    tracks, last_step_ms = [], 0.0

    def step(self, cpi, t_s, reports):
        return [_row(cpi, k + 1) for k in range(cpi + 1)]


class _Store:
    def __init__(self):
        self.cpis = []

    def put_cpi(self, cpi, t_s, rows, n, detections=()):
        self.cpis.append(cpi)


class _Recorder:
    url = "test://recorder"

    def __init__(self):
        self.got = []

    def send_cpi(self, cpi, t_s, rows):
        self.got.append((cpi, t_s, [r["track"] for r in rows]))


class _Broken:
    url = "test://broken"

    def send_cpi(self, cpi, t_s, rows):
        raise ConnectionResetError(104, "Connection reset by peer")


def test_live_tracker_sends_each_cpi_to_its_sinks(tmp_path, capsys):
    pytest.importorskip("sapient_msg.bsi_flex_335_v2_0.sapient_message_pb2")
    from isac_cli.live.c2 import open_sinks
    from isac_cli.live.c2.stub import C2Stub, read_log

    lt = LiveTracker(run_config(), _Store(), 3)
    lt.tracker = _Tracker()
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(5.0)
    rec = _Recorder()
    with C2Stub(("127.0.0.1", 0), tmp_path / "c2.jsonl") as stub:
        lt.sinks = [rec, _Broken(), *open_sinks([f"sapient://127.0.0.1:{stub.port}",
                                                 f"asterix://127.0.0.1:{rx.getsockname()[1]}"], C2Config(), "s/c/seed-1")]
        for cpi in range(3):
            lt.step(cpi, 0.64 * cpi, [])
        for s in lt.sinks:
            if hasattr(s, "close"):
                s.close()
        assert stub.wait_for(2 + 1 + 1 + 6 + 1)   # connected, registration, status, 6 detections, goodbye
    datagrams = [rx.recv(65536) for _ in range(3)]
    rx.close()
    assert rec.got == [(0, 0.0, [1]), (1, 0.64, [1, 2]), (2, 1.28, [1, 2, 3])]
    assert "C2 sink test://broken dropped at CPI 0" in capsys.readouterr().err
    assert [s.url for s in lt.sinks][:1] == ["test://recorder"] and len(lt.sinks) == 3
    assert len(lt.rows) == 6 and lt.stepped == [0, 1, 2]         # tracking unaffected
    kinds = [r["type"] for r in read_log(tmp_path / "c2.jsonl") if r["event"] == "message"]
    assert kinds.count("detection_report") == 6 and all(r["valid"] for r in read_log(tmp_path / "c2.jsonl")
                                                         if r["event"] == "message")
    assert [d[0] for d in datagrams] == [62, 62, 62]


def _manifest(tmp_path, c2):
    data = yaml.safe_load(SMOKE.read_text())
    data["scene"] = str(ROOT / "scenes" / "flat_los.yaml")
    data["c2"] = c2
    p = tmp_path / "m.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


@pytest.mark.parametrize("c2, field", [
    ({"sac": 256}, "c2.sac: got 256"),
    ({"site_lat_deg": 91}, "c2.site_lat_deg"),
    ({"node_id": "node-1"}, "c2.node_id: got 'node-1'"),
    ({"sinks": ["sapient://127.0.0.1:5020", "http://x:1"]}, "c2.sinks.1: got 'http://x:1'"),
    ({"epoch_utc": "2025-01-01T00:00:00"}, "c2.epoch_utc"),
    ({"bogus": 1}, "c2.bogus"),
])
def test_c2_manifest_errors_name_the_field(tmp_path, c2, field):
    res = CliRunner().invoke(app, ["validate", str(_manifest(tmp_path, c2))])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.strip().splitlines() if ln]
    assert len(lines) == 1 and field in lines[0], res.output


def test_c2_config_defaults_and_resolution():
    c = C2Config(epoch_utc="2025-01-01T01:30:00+01:00", node_id="6BA7B810-9DAD-11D1-80B4-00C04FD430C8")
    assert c.epoch_tod_s == 1800.0 and c.epoch_utc.utcoffset().total_seconds() == 0
    assert c.node_id == "6ba7b810-9dad-11d1-80b4-00c04fd430c8" and c.resolved_node_id("x") == c.node_id
    assert run_config().c2 == C2Config()


def test_live_rejects_a_bad_c2_url_before_starting():
    pytest.importorskip("asn1tools")
    pytest.importorskip("pycrate_asn1dir")
    res = CliRunner().invoke(app, ["live", str(SMOKE), "--c2", "sapient://nohost"])
    assert res.exit_code == 2 and "--c2" in res.output and "sapient://HOST:PORT" in res.output, res.output

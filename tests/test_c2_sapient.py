"""SAPIENT (BSI Flex 335 v2.0): messages from known tracks, over loopback TCP to the C2 stub."""

import math
import socket
import struct
from datetime import datetime, timedelta, timezone

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("sapient_msg.bsi_flex_335_v2_0.sapient_message_pb2")

from isac_cli.config.c2 import C2Config, default_node_id  # noqa: E402
from isac_cli.live.c2 import open_sinks  # noqa: E402
from isac_cli.live.c2 import sapient as sp  # noqa: E402
from isac_cli.live.c2.geodesy import enu_to_geodetic, radii_m  # noqa: E402
from isac_cli.live.c2.stub import C2Stub, read_log  # noqa: E402

CFG = C2Config(site_lat_deg=-33.9, site_lon_deg=151.2, site_alt_m=20.0, status_interval_s=1.0,
               epoch_utc="2025-06-01T08:00:00+02:00")
RUN = "campaign/conf/seed-0"


def _row(cpi, t_s, track, status, x, y, z, vx, vy, vz, dim=3, nis=2.5):
    n = 6 if dim == 3 else 4
    P = np.diag(np.array([2.0, 3.0, 0.5, 0.6, 4.0, 1.0][:n]) ** 2)
    return dict(cpi=cpi, t_s=t_s, track=track, status=status, x_m=x, y_m=y, z_m=z, vx_mps=vx, vy_mps=vy, vz_mps=vz,
                cov_xx=P[0, 0], cov_xy=0.0, cov_yy=P[1, 1], cov=P.ravel().tolist(), nis=nis, detection=0, pair=0,
                bridged=False)


ROWS = {0: [_row(0, 0.0, 3, "tentative", 400.0, -250.0, 80.0, 5.0, 1.0, 0.2)],
        1: [_row(1, 0.64, 3, "confirmed", 403.2, -249.4, 80.1, 5.0, 1.0, 0.2),
            _row(1, 0.64, 9, "coasted", -100.0, 50.0, 30.0, -2.0, 0.5, 0.0, dim=2, nis=float("nan"))],
        2: [],
        3: [_row(3, 1.92, 3, "confirmed", 409.6, -248.1, 80.3, 5.0, 1.0, 0.2)]}


def test_ulid_round_trip_and_node_id():
    u = sp.ulid(1_700_000_000_123, (0xDEADBEEF << 48) | 4242)
    assert len(u) == 26 and sp.ulid_fields(u) == (1_700_000_000_123, (0xDEADBEEF << 48) | 4242)
    assert sp.ulid_payload(u) == 4242
    with pytest.raises(ValueError, match="not a ULID"):
        sp.ulid_fields("01ARZ3NDEKTSV4RRFFQ69G5FAI")   # I is not Crockford base 32
    assert CFG.resolved_node_id(RUN) == default_node_id(RUN) == default_node_id(RUN)
    assert default_node_id(RUN) != default_node_id("campaign/conf/seed-1")


def _check_detection(rec, row, when, node_id):
    m = rec["message"]
    assert rec["valid"], rec["problems"]
    assert m["node_id"] == node_id == rec["node_id"]
    assert datetime.fromisoformat(m["timestamp"].replace("Z", "+00:00")) == when
    d = m["detection_report"]
    assert sp.ulid_payload(d["object_id"]) == row["track"]
    assert sp.ulid_fields(d["report_id"])[0] == int(when.timestamp() * 1000)
    assert d["state"] == row["status"]
    assert d["detection_confidence"] == pytest.approx(sp.CONFIDENCE[row["status"]])
    lat, lon, h = (float(v) for v in enu_to_geodetic(row["x_m"], row["y_m"], row["z_m"], CFG.site_lat_deg,
                                                     CFG.site_lon_deg, CFG.site_alt_m))
    loc = d["location"]
    assert loc["coordinate_system"] == "LOCATION_COORDINATE_SYSTEM_LAT_LNG_DEG_M"
    assert loc["datum"] == "LOCATION_DATUM_WGS84_E"
    assert (loc["x"], loc["y"]) == (pytest.approx(lon, abs=1e-12), pytest.approx(lat, abs=1e-12))
    assert loc["z"] == pytest.approx(h, abs=1e-6)
    P = np.asarray(row["cov"]).reshape(int(math.isqrt(len(row["cov"]))), -1)
    m_r, n_r = radii_m(lat)
    assert loc["x_error"] == pytest.approx(math.degrees(math.sqrt(P[0, 0]) / ((n_r + h) * math.cos(math.radians(lat)))))
    assert loc["y_error"] == pytest.approx(math.degrees(math.sqrt(P[1, 1]) / (m_r + h)))
    v = d["enu_velocity"]
    assert (v["east_rate"], v["north_rate"], v["up_rate"]) == (row["vx_mps"], row["vy_mps"], row["vz_mps"])
    assert (v["east_rate_error"], v["north_rate_error"]) == (pytest.approx(math.sqrt(P[2, 2])), pytest.approx(math.sqrt(P[3, 3])))
    if P.shape[0] == 6:
        assert loc["z_error"] == pytest.approx(math.sqrt(P[4, 4])) and v["up_rate_error"] == pytest.approx(math.sqrt(P[5, 5]))
    else:
        assert "z_error" not in loc and "up_rate_error" not in v
    info = {i["type"]: i["value"] for i in d["track_info"]}
    assert info["track_id"] == str(row["track"]) and info["status"] == row["status"]
    assert ("nis" in info) == math.isfinite(row["nis"])
    if "nis" in info:
        assert float(info["nis"]) == row["nis"]


def test_sink_to_stub_over_loopback(tmp_path):
    log = tmp_path / "c2.jsonl"
    with C2Stub(("127.0.0.1", 0), log) as stub:
        (sink,) = open_sinks([f"sapient://127.0.0.1:{stub.port}"], CFG, run_id=RUN)
        for cpi, rows in ROWS.items():
            sink.send_cpi(cpi, 0.64 * cpi, rows)
        sink.close()
        # connected; registration; CPI 0 (t 0): status, det; CPI 1 (0.64 s, < 1 s since the status): det,
        # det; CPI 2 (1.28 s): status; CPI 3 (1.92 s): det; close: goodbye status; closed
        assert stub.wait_for(10)
    recs = [r for r in read_log(log) if r["event"] == "message"]
    node = default_node_id(RUN)
    assert [r["type"] for r in recs] == ["registration", "status_report", "detection_report", "detection_report",
                                         "detection_report", "status_report", "detection_report", "status_report"]
    assert all(r["valid"] for r in recs), [r["problems"] for r in recs]
    reg = recs[0]["message"]["registration"]
    assert reg["icd_version"] == "BSI Flex 335 v2.0"
    assert reg["node_definition"][0]["node_type"] == "NODE_TYPE_RADAR"
    assert reg["status_definition"]["location_definition"] == {"location_units": "LOCATION_COORDINATE_SYSTEM_LAT_LNG_DEG_M",
                                                               "location_datum": "LOCATION_DATUM_WGS84_E"}
    assert reg["mode_definition"][0]["tracking_type"] == "TRACKING_TYPE_TRACK"
    assert float(reg["status_definition"]["status_interval"]["value"]) == 1.0
    epoch = datetime(2025, 6, 1, 6, 0, 0, tzinfo=timezone.utc)
    st = [r["message"]["status_report"] for r in recs if r["type"] == "status_report"]
    assert [s["system"] for s in st] == ["SYSTEM_OK", "SYSTEM_OK", "SYSTEM_GOODBYE"]
    assert [s["info"] for s in st] == ["INFO_NEW", "INFO_UNCHANGED", "INFO_NEW"]
    assert st[0]["node_location"] == {"x": 151.2, "y": -33.9, "z": 20.0, "coordinate_system":
                                      "LOCATION_COORDINATE_SYSTEM_LAT_LNG_DEG_M", "datum": "LOCATION_DATUM_WGS84_E"}
    dets = [r for r in recs if r["type"] == "detection_report"]
    rows = [r for cpi in ROWS for r in ROWS[cpi]]
    for rec, row in zip(dets, rows, strict=True):
        _check_detection(rec, row, epoch + timedelta(seconds=row["t_s"]), node)
    # report ids unique, object ids per track
    assert len({r["message"]["detection_report"]["report_id"] for r in dets}) == 4
    assert len({r["message"]["detection_report"]["object_id"] for r in dets}) == 2


def _client(port):
    s = socket.create_connection(("127.0.0.1", port), timeout=5.0)
    return s


def test_malformed_frames_are_rejected_with_a_logged_error(tmp_path):
    log = tmp_path / "c2.jsonl"
    enc = sp.SapientEncoder(CFG, RUN)
    with C2Stub(("127.0.0.1", 0), log) as stub:
        s = _client(stub.port)
        try:
            s.sendall(sp.frame(enc.status(0.0)))                         # before registering
            garbage = b"\xff\xff\xff\xff\x0f"
            s.sendall(struct.pack("<I", len(garbage)) + garbage)          # not a protobuf message
            reply = sp.parse(sp.recv_frame(s))
            assert reply.WhichOneof("content") == "error" and reply.error.packet == garbage
            bad = enc.registration()
            bad.registration.ClearField("icd_version")
            bad.registration.mode_definition[0].ClearField("task")
            s.sendall(sp.frame(bad))
            ack = sp.parse(sp.recv_frame(s))
            assert ack.registration_ack.acceptance is False
            assert any("icd_version" in r for r in ack.registration_ack.ack_response_reason)
            s.sendall(struct.pack("<I", sp.MAX_FRAME_BYTES + 1))          # an absurd length: connection ends
            assert stub.wait_for(6)
        finally:
            s.close()
    lines = read_log(log)
    msgs = [r for r in lines if r["event"] in ("message", "rejected")]
    assert msgs[0]["type"] == "status_report" and not msgs[0]["valid"]
    assert "before an accepted Registration" in msgs[0]["problems"][0]
    assert msgs[1]["event"] == "rejected" and "not a SapientMessage" in msgs[1]["error"]
    assert msgs[2]["type"] == "registration" and not msgs[2]["valid"]
    assert "registration.icd_version: mandatory field missing" in msgs[2]["problems"]
    assert "registration.mode_definition.0.task: mandatory field missing" in msgs[2]["problems"]
    assert msgs[3]["event"] == "rejected" and msgs[3]["fatal"] and "exceeds" in msgs[3]["error"]


def test_refused_registration_fails_the_sink(tmp_path, monkeypatch):
    with C2Stub(("127.0.0.1", 0), tmp_path / "c2.jsonl") as stub:
        reg = sp.SapientEncoder.registration

        def without_icd(self, t_s=0.0):                  # a mandatory field missing: the stub refuses
            m = reg(self, t_s)
            m.registration.ClearField("icd_version")
            return m

        monkeypatch.setattr(sp.SapientEncoder, "registration", without_icd)
        with pytest.raises(ConnectionError, match="registration refused.*icd_version"):
            open_sinks([f"sapient://127.0.0.1:{stub.port}"], CFG, run_id=RUN)


def test_export_stream_frames():
    rows = [r for cpi in ROWS for r in ROWS[cpi]]
    data = sp.encode_tracks(pd.DataFrame(rows), CFG, RUN)
    msgs = [sp.parse(p) for p in sp.split_frames(data)]
    kinds = [m.WhichOneof("content") for m in msgs]
    assert kinds[0] == "registration" and kinds[-1] == "status_report" and kinds.count("detection_report") == 4
    assert all(not sp.validate(m) for m in msgs)
    assert sp.encode_tracks(pd.DataFrame(rows), CFG, RUN) == data         # deterministic
    with pytest.raises(sp.SapientError, match="declares"):
        list(sp.split_frames(data[:-3]))

"""ASTERIX CAT062 encoder: decoded by an independent decoder (libasterix), and a hand-built record."""

import math
import socket

import numpy as np
import pandas as pd
import pytest

gen = pytest.importorskip("asterix.generated")
from asterix.base import Bits, RawDatablock  # noqa: E402

from isac_cli.config.c2 import C2Config  # noqa: E402
from isac_cli.live.c2.asterix import (AsterixError, Cat062Encoder, encode_tracks, fspec, i010, i040, i070,  # noqa: E402
                                      record)
from isac_cli.live.c2.geodesy import enu_to_geodetic, radii_m  # noqa: E402

CAT = gen.Cat_062_1_18
FT = 0.3048
CFG = C2Config(site_lat_deg=48.85, site_lon_deg=2.35, site_alt_m=35.0, sac=25, sic=7, service_id=3,
               epoch_utc="2025-03-01T23:59:58Z")


def _row(cpi, t_s, track, status, x, y, z, vx, vy, vz, dim=3, sig=(2.0, 3.0, 0.5, 0.6, 4.0, 1.0), cxy=1.5):
    n = 6 if dim == 3 else 4
    P = np.diag(np.array(sig[:n]) ** 2)
    P[0, 1] = P[1, 0] = cxy
    return dict(cpi=cpi, t_s=t_s, track=track, status=status, x_m=x, y_m=y, z_m=z, vx_mps=vx, vy_mps=vy,
                vz_mps=vz, cov_xx=P[0, 0], cov_xy=P[0, 1], cov_yy=P[1, 1], cov=P.ravel().tolist(), nis=1.0,
                detection=0, pair=0, bridged=False)


def _decode(data: bytes):
    dbs = RawDatablock.parse(Bits.from_bytes(data))
    assert not isinstance(dbs, ValueError), dbs
    out = []
    for db in dbs:
        assert db.get_category() == 62
        recs = CAT.cv_uap.parse(db.get_raw_records())
        assert not isinstance(recs, ValueError), recs
        out.extend(recs)
    return dbs, out


def _q(rec, item, sub, unit):
    v = rec.get_item(item).variation
    return (v.get_item(sub).variation if sub else v).content.as_quantity(unit)


def _u(rec, item, sub=None):
    v = rec.get_item(item).variation
    return (v.get_item(sub) if sub else v).as_uint()


def test_hand_assembled_record():
    # FRN 1 (010), FRN 4 (070), FRN 12 (040): octet 1 = 1000 0001 (FRN1, FX) | 0001 0000 (FRN4)
    # = 0x91; octet 2 carries FRN 8..14: FRN 12 is its 5th bit -> 0000 1000 = 0x08, no FX
    assert fspec([1, 4, 12]) == bytes([0x91, 0x08])
    rec = record({"040": i040(5), "010": i010(1, 2), "070": i070(1.5)})   # any order in, UAP order out
    # 1.5 s = 192/128 s -> 0x0000C0
    assert rec == bytes.fromhex("9108" "0102" "0000c0" "0005")
    block = bytes.fromhex("3e000c") + rec                                 # CAT 62, LEN 12
    from isac_cli.live.c2.asterix import data_block

    assert data_block([rec]) == block
    _, (r,) = _decode(block)
    assert _u(r, "010", "SAC") == 1 and _u(r, "010", "SIC") == 2 and _u(r, "040") == 5
    assert _q(r, "070", None, "s") == 1.5
    assert r.get_item("105") is None


def _expected(cfg, row):
    lat, lon, h = enu_to_geodetic(row["x_m"], row["y_m"], row["z_m"], cfg.site_lat_deg, cfg.site_lon_deg, cfg.site_alt_m)
    return float(lat), float(lon), float(h)


def test_every_field_decodes_within_its_lsb():
    rows = [
        _row(0, 0.0, 1, "tentative", 1200.3, -850.7, 95.2, 12.3, -4.1, 0.1),
        _row(0, 0.0, 70000, "confirmed", -3000.0, 2500.25, 40.0, -0.3, 0.2, 0.0, dim=2, cxy=-2.0),
        _row(1, 0.64, 1, "confirmed", 1208.2, -853.3, 95.3, 12.3, -4.1, 2.0),        # same velocity, climbing
        _row(1, 0.64, 70000, "coasted", -3000.2, 2500.4, 40.0, -0.3, 0.2, 0.0, dim=2, cxy=-2.0),
        _row(2, 1.28, 1, "confirmed", 1216.0, -856.0, 95.0, 3.0, 11.0, -3.0),        # turns, slows, descends
    ]
    enc = Cat062Encoder(CFG)
    data = b"".join(enc.blocks(rows[:2])) + b"".join(enc.blocks(rows[2:4], last=[False, True])) + \
        b"".join(enc.blocks(rows[4:]))
    dbs, recs = _decode(data)
    assert len(dbs) == 3 and len(recs) == 5
    for j, (row, r) in enumerate(zip(rows, recs)):
        three_d = len(row["cov"]) == 36
        P = np.asarray(row["cov"]).reshape(6 if three_d else 4, -1)
        lat, lon, h = _expected(CFG, row)
        assert (_u(r, "010", "SAC"), _u(r, "010", "SIC"), _u(r, "015")) == (25, 7, 3)
        # epoch 23:59:58 UTC: the time of day wraps at midnight
        tod = (CFG.epoch_tod_s + row["t_s"]) % 86400
        assert tod == pytest.approx((86398 + row["t_s"]) % 86400)
        assert abs(_q(r, "070", None, "s") - tod) <= 1 / 256
        assert abs(_q(r, "105", "LAT", "°") - lat) <= 90 / 2 ** 25
        assert abs(_q(r, "105", "LON", "°") - lon) <= 90 / 2 ** 25
        assert abs(_q(r, "100", "X", "m") - row["x_m"]) <= 0.25
        assert abs(_q(r, "100", "Y", "m") - row["y_m"]) <= 0.25
        assert abs(_q(r, "185", "VX", "m/s") - row["vx_mps"]) <= 0.125
        assert abs(_q(r, "185", "VY", "m/s") - row["vy_mps"]) <= 0.125
        assert _u(r, "040") == row["track"] % 65536
        assert abs(_q(r, "130", None, "ft") - h / FT) <= 6.25 / 2
        st = r.get_item("080").variation
        g = {k: st.get_item(k).as_uint() for k in ("MON", "MRH", "SRC", "CNF", "TSB", "TSE", "CST", "PSR", "SDS")}
        assert g["MON"] == 1 and g["MRH"] == 1 and g["SDS"] == 2
        assert g["SRC"] == (2 if three_d else 6)
        assert g["CNF"] == (1 if row["status"] == "tentative" else 0)
        assert g["CST"] == g["PSR"] == (1 if row["status"] == "coasted" else 0)
        assert g["TSB"] == (1 if j in (0, 1) else 0)
        assert g["TSE"] == (1 if j == 3 else 0)
        acc = r.get_item("500").variation
        assert abs(_q(r, "500", "COV", "m") - math.copysign(math.sqrt(abs(P[0, 1])), P[0, 1])) <= 0.25
        apc = acc.get_item("APC").variation
        assert abs(apc.get_item("X").variation.content.as_quantity("m") - math.sqrt(P[0, 0])) <= 0.25
        assert abs(apc.get_item("Y").variation.content.as_quantity("m") - math.sqrt(P[1, 1])) <= 0.25
        atv = acc.get_item("ATV").variation
        assert abs(atv.get_item("X").variation.content.as_quantity("m/s") - math.sqrt(P[2, 2])) <= 0.125
        assert abs(atv.get_item("Y").variation.content.as_quantity("m/s") - math.sqrt(P[3, 3])) <= 0.125
        m_r, n_r = radii_m(lat)
        apw = acc.get_item("APW").variation
        assert abs(apw.get_item("LAT").variation.content.as_quantity("°")
                   - math.degrees(math.sqrt(P[1, 1]) / (m_r + h))) <= 90 / 2 ** 25
        assert abs(apw.get_item("LON").variation.content.as_quantity("°")
                   - math.degrees(math.sqrt(P[0, 0]) / ((n_r + h) * math.cos(math.radians(lat))))) <= 90 / 2 ** 25
        if three_d:
            assert abs(acc.get_item("AGA").variation.content.as_quantity("ft") - math.sqrt(P[4, 4]) / FT) <= 3.125
        else:
            assert acc.get_item("AGA") is None
    mom = [tuple(r.get_item("200").variation.get_item(k).as_uint() for k in ("TRANS", "LONG", "VERT")) for r in recs]
    assert mom[0] == (3, 3, 0)           # first update: course/speed change undetermined; |vz| < 0.5: level
    assert mom[1] == (3, 3, 3)           # 2-D track: vertical rate unknown
    assert mom[2] == (0, 0, 1)           # same velocity: constant course and speed; climbing
    assert mom[3] == (3, 0, 3)           # 0.36 m/s ground speed: no course to turn
    # course 108.4 deg -> 15.3 deg: left turn; 12.97 -> 11.40 m/s in 0.64 s: decreasing; descending
    assert mom[4] == (2, 2, 2)


def test_records_split_into_blocks_below_the_limit_and_table_export():
    cfg = CFG.model_copy(update={"max_block_bytes": 200})
    rows = [_row(c, 0.64 * c, k, "confirmed", 100.0 * k, 50.0 * c, 30.0, 1.0, 2.0, 0.0) for c in range(3) for k in range(6)]
    data = encode_tracks(pd.DataFrame(rows), cfg)
    dbs, recs = _decode(data)
    assert all(db.get_length() <= 200 for db in dbs) and len(dbs) > 3
    assert len(recs) == 18
    assert [_u(r, "040") for r in recs] == [k for _ in range(3) for k in range(6)]
    tse = [r.get_item("080").variation.get_item("TSE").as_uint() for r in recs]
    assert tse == [0] * 12 + [1] * 6
    assert encode_tracks(pd.DataFrame(rows[:0]), cfg) == b""


def test_values_out_of_range_raise_naming_the_item():
    enc = Cat062Encoder(CFG)
    with pytest.raises(AsterixError, match="I062/100"):
        enc.records([_row(0, 0.0, 1, "confirmed", 5e6, 0.0, 30.0, 0.0, 0.0, 0.0)])
    with pytest.raises(AsterixError, match="I062/185"):
        enc.records([_row(0, 0.0, 1, "confirmed", 0.0, 0.0, 30.0, 9000.0, 0.0, 0.0)])
    with pytest.raises(AsterixError, match="I062/080"):
        enc.records([_row(0, 0.0, 1, "deleted", 0.0, 0.0, 30.0, 0.0, 0.0, 0.0)])
    with pytest.raises(AsterixError, match="cov"):
        enc.records([{**_row(0, 0.0, 1, "confirmed", 0.0, 0.0, 30.0, 0.0, 0.0, 0.0), "cov": [1.0] * 9}])


def test_udp_sink_sends_one_block_per_cpi():
    from isac_cli.live.c2 import open_sinks

    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(5.0)
    try:
        (sink,) = open_sinks([f"asterix://127.0.0.1:{rx.getsockname()[1]}"], CFG, run_id="c/x/seed-0")
        sink.send_cpi(0, 0.0, [_row(0, 0.0, 4, "confirmed", 10.0, 20.0, 30.0, 1.0, 1.0, 0.0)])
        sink.send_cpi(1, 0.64, [])                        # nothing tracked: nothing sent
        sink.send_cpi(2, 1.28, [_row(2, 1.28, 4, "confirmed", 11.0, 21.0, 30.0, 1.0, 1.0, 0.0),
                                _row(2, 1.28, 5, "tentative", -5.0, 2.0, 30.0, 0.0, 1.0, 0.0)])
        sink.close()
        got = [rx.recv(65536), rx.recv(65536)]
    finally:
        rx.close()
    assert [len(_decode(g)[1]) for g in got] == [1, 2]
    assert _u(_decode(got[1])[1][1], "040") == 5

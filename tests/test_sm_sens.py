import math
import struct

import pytest
from hypothesis import given, settings, strategies as st

from isac_cli.phy.sm_sens import (HEADER, RECORD, Detection, DetectionReport, ReportError, decode, encode)

f32 = lambda lo, hi: st.floats(lo, hi, width=32, allow_nan=False)
det_st = st.builds(Detection, f32(0, 85), f32(-4.5, 4.5), f32(-90, 90),
                   st.one_of(f32(-90, 90), st.just(float("nan"))), f32(-50, 200), f32(-50, 200),
                   st.integers(0, 0xFFFF), st.integers(0, 0xFFFF))
report_st = st.builds(DetectionReport, st.integers(0, 2**64 - 1), st.integers(0, 255),
                      st.lists(det_st, max_size=16).map(tuple))


def _same(a: Detection, b: Detection):
    for x, y in zip(a.__dict__.values(), b.__dict__.values()):
        assert (math.isnan(x) and math.isnan(y)) if isinstance(x, float) and math.isnan(x) else x == y


@given(report_st)
def test_round_trip(rep):
    out = decode(encode(rep))
    assert out.cpi_timestamp_us == rep.cpi_timestamp_us and out.pair == rep.pair and len(out) == len(rep)
    for a, b in zip(rep.detections, out.detections):
        _same(a, b)


@given(report_st, st.data())
def test_truncated_or_extended_bytes_raise(rep, data):
    raw = encode(rep)
    cut = data.draw(st.integers(0, len(raw) - 1))
    with pytest.raises(ReportError):
        decode(raw[:cut])
    with pytest.raises(ReportError):
        decode(raw + b"\x00")


@settings(max_examples=500)
@given(st.binary(max_size=HEADER.size + 17 * RECORD.size))
def test_fuzz_decoder_never_returns_invalid(raw):
    try:
        rep = decode(raw)
    except ReportError:
        return
    assert len(raw) == HEADER.size + len(rep) * RECORD.size and len(rep) <= 16
    for d in rep.detections:
        assert 0 <= d.excess_range_m <= 85 and abs(d.range_rate_mps) <= 4.52 and abs(d.azimuth_deg) <= 90


@pytest.mark.parametrize("field, value", [("excess_range_m", 85.5), ("excess_range_m", -0.1),
                                          ("range_rate_mps", 4.6), ("azimuth_deg", 91.0),
                                          ("snr_db", float("nan")), ("elevation_deg", float("inf"))])
def test_encode_refuses_out_of_range(field, value):
    kw = dict(excess_range_m=40.0, range_rate_mps=1.0, azimuth_deg=10.0, elevation_deg=float("nan"), snr_db=30.0,
              cfar_margin_db=10.0, range_bin=33, doppler_bin=80)
    kw[field] = value
    with pytest.raises(ReportError):
        encode(DetectionReport(1, 0, (Detection(**kw),)))


def test_count_limit_and_bad_header():
    d = Detection(40.0, 1.0, 10.0, float("nan"), 30.0, 10.0, 33, 80)
    with pytest.raises(ReportError):
        encode(DetectionReport(1, 0, (d,) * 17))
    raw = bytearray(encode(DetectionReport(5, 1, (d,))))
    raw[2] = 9  # schema version
    with pytest.raises(ReportError, match="version"):
        decode(bytes(raw))
    bad = struct.pack("<2sBBBQ", b"SR", 1, 17, 0, 0) + b"\x00" * (17 * RECORD.size)
    with pytest.raises(ReportError, match="count"):
        decode(bad)

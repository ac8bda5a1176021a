"""SM-SENS detection-report codec: schema 2 (declared limits + CRC-32) and schema-1 compatibility."""

import math
import random
import struct
import zlib

import pytest
from hypothesis import given, settings, strategies as st

from isac_cli.phy.sm_sens import (HEADER_V1, HEADER_V2, MAX_DETECTIONS, RANGE_LIMITS_M, RANGE_RATE_LIMIT_MPS,
                                  RECORD, SCHEMA1_LIMITS, SCHEMA_VERSION, TRAILER, Detection, DetectionReport,
                                  ReportError, ReportLimits, decode, encode)

FAST = settings(database=None, deadline=None)
_decode = decode


def decode(data, **kw):
    """These tests read both schemas: schema 1 is opted into (the default refuses it, tested below)."""
    return _decode(data, allow_schema1=True, **kw)

L85 = ReportLimits(85.0, 4.52)
L200 = ReportLimits(200.0, 4.52)


def f32(lo, hi):
    return st.floats(lo, hi, width=32, allow_nan=False)


def det_st(lim: ReportLimits):
    r = lim.range_rate_max_mps
    return st.builds(Detection, f32(0, lim.range_max_m), f32(-r, r), f32(-90, 90),
                     st.one_of(f32(-90, 90), st.just(float("nan"))), f32(-50, 200), f32(-50, 200),
                     st.integers(0, 0xFFFF), st.integers(0, 0xFFFF))


limits_st = st.one_of(st.sampled_from([L85, L200, ReportLimits(200.0, 4.515)]),
                      st.builds(ReportLimits, st.floats(1.0, 10_000.0), st.floats(0.1, 1_000.0)))


def report_st(version: int, limits=None):
    lims = st.just(SCHEMA1_LIMITS) if version == 1 else (limits if limits is not None else limits_st)
    return lims.flatmap(lambda lim: st.builds(
        DetectionReport, st.integers(0, 2**64 - 1), st.integers(0, 255),
        st.lists(det_st(lim), max_size=MAX_DETECTIONS).map(tuple), st.just(version), st.just(lim)))


any_report_st = st.one_of(report_st(1), report_st(2))


def det(**kw):
    base = dict(excess_range_m=40.0, range_rate_mps=1.0, azimuth_deg=10.0, elevation_deg=float("nan"), snr_db=30.0,
                cfar_margin_db=10.0, range_bin=33, doppler_bin=80)
    base.update(kw)
    return Detection(**base)


def assert_same(a: DetectionReport, b: DetectionReport):
    assert (a.cpi_timestamp_us, a.pair, a.schema_version, a.limits, len(a)) == \
        (b.cpi_timestamp_us, b.pair, b.schema_version, b.limits, len(b))
    for x, y in zip(a.detections, b.detections):
        for u, v in zip(x.__dict__.values(), y.__dict__.values()):
            assert (math.isnan(u) and math.isnan(v)) if isinstance(u, float) and math.isnan(u) else u == v


def recrc(body_without_trailer: bytes) -> bytes:
    return body_without_trailer + struct.pack("<I", zlib.crc32(body_without_trailer))


# A few reports covering empty, single, full, edge values and both limit sets.
EDGE_REPORTS = [
    DetectionReport(0, 0, ()),
    DetectionReport(1_700_000_000_123_456, 7, (det(),)),
    DetectionReport(2**64 - 1, 255, tuple(det(excess_range_m=12.5 * i, range_rate_mps=-4.5 + 0.6 * i,
                                              elevation_deg=float(i) if i % 2 else float("nan"),
                                              range_bin=i, doppler_bin=0xFFFF - i)
                                          for i in range(16)), limits=L200),
    DetectionReport(42, 128, (det(excess_range_m=0.0, range_rate_mps=-4.52, azimuth_deg=-90.0, elevation_deg=90.0,
                                  snr_db=-50.0, cfar_margin_db=200.0, range_bin=0, doppler_bin=0xFFFF),
                              det(excess_range_m=85.0, range_rate_mps=4.52)), limits=L85),
]


# ---------------------------------------------------------------- layout, defaults, compatibility


def test_sizes_and_default_version():
    assert (HEADER_V1.size, HEADER_V2.size, RECORD.size, TRAILER.size) == (13, 21, 28, 4)
    assert SCHEMA_VERSION == 2 and DetectionReport(0, 0).schema_version == 2
    for n in (0, 1, 16):
        rep = DetectionReport(3, 1, (det(),) * n)
        raw = encode(rep)
        assert raw[2] == 2 and len(raw) == 25 + 28 * n
        assert len(encode(rep, schema_version=1)) == 13 + 28 * n
    # schema-1 names still importable by the sensing pipeline, with their old values
    assert RANGE_LIMITS_M == (0.0, 85.0) and RANGE_RATE_LIMIT_MPS == 4.52 and MAX_DETECTIONS == 16


def test_v2_golden_layout_by_hand():
    """The documented byte layout, packed independently of the codec's own Structs."""
    d = det(excess_range_m=150.25, range_rate_mps=-2.0, elevation_deg=-5.0)
    head = b"SR" + bytes([2, 1, 200]) + (123456789).to_bytes(8, "little") + struct.pack("<ff", 200.0, 4.52)
    rec = struct.pack("<6f", 150.25, -2.0, 10.0, -5.0, 30.0, 10.0) + (33).to_bytes(2, "little") + \
        (80).to_bytes(2, "little")
    expected = head + rec + zlib.crc32(head + rec).to_bytes(4, "little")
    raw = encode(DetectionReport(123456789, 200, (d,)), L200)
    assert raw == expected
    out = decode(expected)
    assert out.limits == L200 and out.pair == 200 and out.detections == (d,) and out.schema_version == 2


def test_schema1_bytes_still_decode():
    """Bytes as the old (schema-1 only) encoder wrote them: no limits in the header, no CRC."""
    recs = [(40.0, 1.0, 10.0, float("nan"), 30.0, 10.0, 33, 80), (84.5, -4.5, -3.0, 2.0, 12.0, 0.5, 70, 3)]
    legacy = struct.pack("<2sBBBQ", b"SR", 1, 2, 9, 987654321) + b"".join(struct.pack("<ffffffHH", *r) for r in recs)
    out = decode(legacy)
    assert out.schema_version == 1 and out.limits == SCHEMA1_LIMITS and out.pair == 9
    assert out.cpi_timestamp_us == 987654321 and len(out) == 2
    assert out.detections[1] == Detection(*recs[1]) and math.isnan(out.detections[0].elevation_deg)
    # the schema-1 encode path writes byte-identical legacy bytes, and refuses a schema-1 record > 85 m
    assert encode(out) == legacy and encode(out, schema_version=1) == legacy
    beyond = struct.pack("<2sBBBQ", b"SR", 1, 1, 0, 0) + struct.pack("<ffffffHH", 100.0, 0, 0, 0, 0, 0, 0, 0)
    with pytest.raises(ReportError, match="record 0: excess_range_m"):
        decode(beyond)


@FAST
@given(report_st(1))
def test_round_trip_v1(rep):
    raw = encode(rep, schema_version=1)
    assert raw[2] == 1 and len(raw) == 13 + 28 * len(rep)
    assert_same(decode(raw), rep)


# ---------------------------------------------------------------- schema 2 round trip


@FAST
@given(report_st(2))
def test_round_trip_v2(rep):
    raw = encode(rep)
    assert raw[2] == 2 and len(raw) == 25 + 28 * len(rep)
    out = decode(raw)
    assert_same(out, rep)
    assert encode(out) == raw  # canonical: decode -> encode reproduces the bytes


@FAST
@given(report_st(2, st.just(L200)))
def test_round_trip_200m_limits(rep):
    out = decode(encode(rep))
    assert out.limits.range_max_m == 200.0
    assert_same(out, rep)


def test_ranges_to_200m_and_every_pair_id():
    ranges = (0.0, 84.99, 85.5, 150.0, 199.99, 200.0)
    for pair in range(256):
        rep = DetectionReport(pair * 1000, pair, tuple(det(excess_range_m=r) for r in ranges), limits=L200)
        out = decode(encode(rep))
        assert out.pair == pair and out.cpi_timestamp_us == pair * 1000
        assert [d.excess_range_m for d in out.detections] == [struct.unpack("<f", struct.pack("<f", r))[0]
                                                              for r in ranges]
    # the same report under the default (85 m) configuration is refused, not clipped
    with pytest.raises(ReportError, match="detection 2: excess_range_m"):
        encode(DetectionReport(0, 0, tuple(det(excess_range_m=r) for r in ranges)))


def test_limits_argument_overrides_report_and_other_prf():
    rep = DetectionReport(1, 2, (det(range_rate_mps=-8.0),))
    fast = ReportLimits(85.0, 9.03)  # a 200 Hz PRF: lambda * PRF / 2 doubles
    out = decode(encode(rep, fast))
    assert out.limits == fast and out.detections[0].range_rate_mps == -8.0
    with pytest.raises(ReportError, match="range_rate_mps"):
        encode(rep)  # the report's own default limits: +-4.52 m/s
    assert encode(out) == encode(rep, fast)  # a decoded report re-encodes with the limits it carries


# ---------------------------------------------------------------- integrity


@pytest.mark.parametrize("rep", EDGE_REPORTS, ids=["empty", "one", "sixteen_200m", "edges_85m"])
def test_every_single_bit_flip_rejected(rep):
    raw = encode(rep)
    assert encode(decode(raw)) == raw  # the unflipped report is valid (values float32-rounded)
    accepted = []
    for bit in range(8 * len(raw)):
        flipped = bytearray(raw)
        flipped[bit // 8] ^= 1 << (bit % 8)
        try:
            decode(bytes(flipped))
        except ReportError:
            continue
        accepted.append(bit)
    assert accepted == [], f"{len(accepted)} of {8 * len(raw)} single-bit flips accepted"


@FAST
@given(report_st(2), st.data())
def test_random_single_bit_flip_rejected(rep, data):
    raw = bytearray(encode(rep))
    bit = data.draw(st.integers(0, 8 * len(raw) - 1))
    raw[bit // 8] ^= 1 << (bit % 8)
    with pytest.raises(ReportError):
        decode(bytes(raw))


def test_schema1_has_no_integrity_check():
    """Why schema 2 exists: a flipped SNR mantissa bit goes through schema 1 silently."""
    raw = bytearray(encode(EDGE_REPORTS[1], schema_version=1))
    raw[13 + 16] ^= 1  # lowest mantissa bit of the SNR
    assert decode(bytes(raw)).detections[0].snr_db != 30.0
    raw2 = bytearray(encode(EDGE_REPORTS[1]))
    raw2[21 + 16] ^= 1
    with pytest.raises(ReportError, match="CRC"):
        decode(bytes(raw2))


def test_random_records_behind_valid_header_never_accepted():
    rng = random.Random(20240517)
    accepted_v2, reasons, accepted_v1 = 0, set(), 0
    for _ in range(2000):
        n = rng.randint(0, MAX_DETECTIONS)
        lim = rng.choice([L85, L200])
        head = HEADER_V2.pack(b"SR", 2, n, rng.randrange(256), rng.getrandbits(64), lim.range_max_m,
                              lim.range_rate_max_mps)
        try:
            decode(head + rng.randbytes(28 * n + 4))
            accepted_v2 += 1
        except ReportError as exc:
            reasons.add(str(exc).split(":")[0])
        # the same experiment on schema 1 with one record: some garbage passes the range checks
        try:
            decode(HEADER_V1.pack(b"SR", 1, 1, 0, 0) + rng.randbytes(28))
            accepted_v1 += 1
        except ReportError:
            pass
    assert accepted_v2 == 0 and reasons == {"bad CRC"}
    assert accepted_v1 > 0


def test_crc_valid_record_checked_against_declared_limits():
    rec = struct.pack("<ffffffHH", 150.0, 1.0, 0.0, 0.0, 20.0, 5.0, 10, 10)
    for lim, ok in ((L85, False), (L200, True)):
        raw = recrc(HEADER_V2.pack(b"SR", 2, 1, 3, 77, lim.range_max_m, lim.range_rate_max_mps) + rec)
        if ok:
            assert decode(raw).detections[0].excess_range_m == 150.0
        else:
            with pytest.raises(ReportError, match=r"record 0: excess_range_m=150.0 outside \[0, 85\] m"):
                decode(raw)


@pytest.mark.parametrize("range_max, rate_max", [(float("nan"), 4.52), (float("inf"), 4.52), (0.0, 4.52),
                                                 (-85.0, 4.52), (20_000.0, 4.52), (85.0, 0.0), (85.0, -1.0),
                                                 (85.0, float("nan")), (85.0, 5_000.0)])
def test_header_declaring_invalid_limits_rejected(range_max, rate_max):
    raw = recrc(HEADER_V2.pack(b"SR", 2, 0, 0, 0, range_max, rate_max))
    with pytest.raises(ReportError, match="invalid limits"):
        decode(raw)
    with pytest.raises(ReportError):
        ReportLimits(range_max, rate_max)


# ---------------------------------------------------------------- framing errors


@FAST
@given(any_report_st, st.data())
def test_truncated_or_extended_bytes_raise(rep, data):
    raw = encode(rep)
    cut = data.draw(st.integers(0, len(raw) - 1))
    with pytest.raises(ReportError, match="truncated|count|trailing|CRC"):
        decode(raw[:cut])
    extra = data.draw(st.binary(min_size=1, max_size=40))
    with pytest.raises(ReportError, match="trailing"):
        decode(raw + extra)


def test_every_prefix_of_a_full_report_rejected():
    for version, raw in ((1, encode(EDGE_REPORTS[1], schema_version=1)), (2, encode(EDGE_REPORTS[2]))):
        assert decode(raw).schema_version == version
        rejected = 0
        for cut in range(len(raw)):
            with pytest.raises(ReportError):
                decode(raw[:cut])
            rejected += 1
        assert rejected == len(raw)


@pytest.mark.parametrize("version", [0, 3, 9, 255])
def test_unknown_version_named(version):
    raw = bytearray(encode(EDGE_REPORTS[1]))
    raw[2] = version
    with pytest.raises(ReportError, match=f"unsupported schema version {version} "):
        decode(bytes(raw))
    with pytest.raises(ReportError, match="schema version"):
        encode(EDGE_REPORTS[1], schema_version=version)


def test_bad_magic_count_and_type():
    raw = bytearray(encode(EDGE_REPORTS[1]))
    raw[0:2] = b"RS"
    with pytest.raises(ReportError, match="bad magic"):
        decode(bytes(raw))
    v1 = struct.pack("<2sBBBQ", b"SR", 1, 17, 0, 0) + b"\x00" * (17 * 28)
    v2 = recrc(HEADER_V2.pack(b"SR", 2, 17, 0, 0, 85.0, 4.52) + b"\x00" * (17 * 28))
    for bad in (v1, v2):
        with pytest.raises(ReportError, match="count 17"):
            decode(bad)
    # count says 2, length says 1 record
    short = recrc(HEADER_V2.pack(b"SR", 2, 2, 0, 0, 85.0, 4.52) + b"\x00" * 28)
    with pytest.raises(ReportError, match="count 2"):
        decode(short)
    for not_bytes in ("SR", None, 12, [0x53, 0x52]):
        with pytest.raises(ReportError, match="expected bytes"):
            decode(not_bytes)
    assert decode(bytearray(encode(EDGE_REPORTS[1]))).pair == 7
    assert decode(memoryview(encode(EDGE_REPORTS[1]))).pair == 7


# ---------------------------------------------------------------- encode refusals and limits


@pytest.mark.parametrize("field, value, lim", [
    ("excess_range_m", 85.5, L85), ("excess_range_m", 200.5, L200), ("excess_range_m", -0.1, L200),
    ("range_rate_mps", 4.6, L85), ("range_rate_mps", -4.6, L200), ("azimuth_deg", 91.0, L85),
    ("elevation_deg", float("inf"), L85), ("snr_db", float("nan"), L85), ("cfar_margin_db", -51.0, L200),
    ("range_bin", 70_000, L85), ("doppler_bin", -1, L85), ("range_bin", 3.5, L85),
    ("snr_db", 1e39, L85), ("azimuth_deg", "10", L85)])
def test_encode_refuses_out_of_limit_fields(field, value, lim):
    with pytest.raises(ReportError, match=f"detection 0: .*{field}|detection 0: field not representable"):
        encode(DetectionReport(1, 0, (det(**{field: value}),)), lim)
    assert decode(encode(DetectionReport(1, 0, (det(),)), lim)).limits == lim  # the unmodified record is fine


def test_encode_refuses_bad_header_fields():
    for kw in (dict(pair=256), dict(pair=-1), dict(cpi_timestamp_us=-1), dict(cpi_timestamp_us=2**64)):
        args = dict(cpi_timestamp_us=1, pair=0) | kw
        with pytest.raises(ReportError, match="pair|timestamp"):
            encode(DetectionReport(args["cpi_timestamp_us"], args["pair"], ()))
    with pytest.raises(ReportError, match="count 17"):
        encode(DetectionReport(1, 0, (det(),) * 17))
    with pytest.raises(ReportError, match="fixed limits"):
        encode(DetectionReport(1, 0, (det(),)), L200, schema_version=1)
    with pytest.raises(ReportError, match="limits must be ReportLimits"):
        encode(DetectionReport(1, 0, ()), (85.0, 4.52))
    assert encode(DetectionReport(1, 0, ()), schema_version=1)[2] == 1


def test_report_limits_validation_and_float32_canonical():
    lim = ReportLimits(200.0, 4.515)
    assert lim.range_max_m == 200.0 and lim.range_rate_max_mps == struct.unpack("<f", struct.pack("<f", 4.515))[0]
    assert lim == ReportLimits(200.0, lim.range_rate_max_mps) and ReportLimits() == L85 == SCHEMA1_LIMITS
    assert ReportLimits(10_000.0, 1_000.0).range_max_m == 10_000.0
    for bad in (dict(range_max_m=10_001.0), dict(range_max_m=1e-50), dict(range_rate_max_mps=1e39),
                dict(range_max_m=True), dict(range_max_m="85"), dict(range_rate_max_mps=None)):
        with pytest.raises(ReportError):
            ReportLimits(**bad)
    assert issubclass(ReportError, ValueError)


# ---------------------------------------------------------------- fuzz: only ReportError, only valid reports


def _check_valid(raw: bytes, rep: DetectionReport):
    lim = rep.limits
    head = HEADER_V1.size if rep.schema_version == 1 else HEADER_V2.size + TRAILER.size
    assert rep.schema_version in (1, 2) and len(raw) == head + 28 * len(rep) and len(rep) <= 16
    assert 0 < lim.range_max_m <= 10_000 and 0 < lim.range_rate_max_mps <= 1_000
    for d in rep.detections:
        assert 0 <= d.excess_range_m <= lim.range_max_m and abs(d.range_rate_mps) <= lim.range_rate_max_mps
        assert abs(d.azimuth_deg) <= 90 and -50 <= d.snr_db <= 200
    # whatever decode accepts, encode accepts and decodes back to the same report
    assert_same(decode(encode(rep)), rep)


@settings(FAST, max_examples=400)
@given(st.binary(max_size=HEADER_V2.size + 17 * RECORD.size + 8))
def test_fuzz_random_bytes(raw):
    try:
        rep = decode(raw)
    except ReportError:
        return
    _check_valid(raw, rep)


@st.composite
def framed_garbage(draw):
    """Plausible frames (right magic, either/any version, count and length that may or may not match,
    garbage or valid CRC) so the fuzzer gets past the first checks."""
    version = draw(st.sampled_from([1, 2, 2, 2, 0, 3]))
    n = draw(st.integers(0, 17))
    n_body = draw(st.one_of(st.just(n), st.integers(0, 17)))
    head = struct.pack("<2sBBBQ", b"SR", version, n, draw(st.integers(0, 255)), draw(st.integers(0, 2**64 - 1)))
    if version != 1:
        head += draw(st.one_of(st.binary(min_size=8, max_size=8),
                               st.builds(lambda a, b: struct.pack("<ff", a, b), f32(-1, 12_000), f32(-1, 1_200))))
    rng = random.Random(draw(st.integers(0, 2**32 - 1)))
    kinds = draw(st.lists(st.sampled_from("gv"), min_size=n_body, max_size=n_body))  # garbage / in-limits
    recs = b"".join(rng.randbytes(28) if k == "g" else
                    RECORD.pack(rng.uniform(0, 200), rng.uniform(-4.5, 4.5), rng.uniform(-90, 90),
                                rng.choice([float("nan"), rng.uniform(-90, 90)]), rng.uniform(-50, 200),
                                rng.uniform(-50, 200), rng.randrange(65536), rng.randrange(65536))
                    for k in kinds)
    body = head + recs
    if version != 1:
        body += draw(st.one_of(st.just(struct.pack("<I", zlib.crc32(body))), st.binary(min_size=0, max_size=4)))
    return body


@settings(FAST, max_examples=600)
@given(framed_garbage())
def test_fuzz_framed_both_versions(raw):
    try:
        rep = decode(raw)
    except ReportError:
        return
    _check_valid(raw, rep)


def test_schema1_is_refused_unless_asked_for():
    legacy = encode(EDGE_REPORTS[1], schema_version=1)
    with pytest.raises(ReportError, match="schema-1 report refused: it carries no integrity check"):
        _decode(legacy)
    assert _decode(legacy, allow_schema1=True).pair == EDGE_REPORTS[1].pair


def test_the_receiver_applies_its_own_limits():
    """A sender declaring wider limits than the receiver's cannot pass a detection the receiver's
    configuration could not produce (9000 m under declared limits of 10 km)."""
    mine = ReportLimits(85.0, 4.52)
    far = DetectionReport(5, 0, (Detection(9000.0, 0.5, 10.0, float("nan"), 20.0, 5.0, 1, 2),))
    raw = encode(far, ReportLimits(10_000.0, 4.52))
    assert _decode(raw).detections[0].excess_range_m == 9000.0  # no expectation: the header is taken
    with pytest.raises(ReportError, match="declares limits 10000 m / 4.52 m/s; this receiver's are 85 m / 4.52"):
        _decode(raw, expected_limits=mine)
    ok = encode(DetectionReport(5, 0, (Detection(40.0, 0.5, 10.0, float("nan"), 20.0, 5.0, 1, 2),)), mine)
    assert _decode(ok, expected_limits=mine).detections[0].excess_range_m == 40.0

"""The per-CPI detection report (paper Table report) and its versioned binary codec (SM-SENS).

All integers and floats are little-endian; ``f32`` is IEEE-754 binary32, ``u8/u16/u32/u64`` are
unsigned. ``decode`` reads byte 2 (the schema version) and dispatches; ``encode`` writes schema 2
unless asked for schema 1.

Schema version 2 (default; 25 + 28 * count bytes, 25..473)::

    offset size  field
    0      2     magic            b"SR"
    2      1     version  u8      2
    3      1     count    u8      number of records, 0..16
    4      1     pair     u8      Tx/Rx pair id, 0..255
    5      8     timestamp u64    CPI timestamp [us]
    13     4     range_max f32    declared excess-range limit [m]; records must lie in [0, range_max]
    17     4     rate_max  f32    declared range-rate limit [m/s]; records must lie in [-rate_max, +rate_max]
    21     28*n  records          n = count, layout below
    21+28n 4     crc32    u32     zlib.crc32 of bytes [0, 21 + 28n), i.e. header and records

Schema version 1 (legacy, decode-compatible; 13 + 28 * count bytes, no integrity check)::

    offset size  field
    0      2     magic            b"SR"
    2      1     version  u8      1
    3      1     count    u8      0..16
    4      1     pair     u8      0..255
    5      8     timestamp u64    CPI timestamp [us]
    13     28*n  records          limits fixed by the schema: range [0, 85] m, range rate +-4.52 m/s

Record (28 bytes, both versions)::

    offset size  field
    0      4     excess range  f32  [m]     0..range_max (schema 1: 0..85)
    4      4     range rate    f32  [m/s]   -rate_max..+rate_max (schema 1: +-4.52)
    8      4     azimuth       f32  [deg]   -90..90
    12     4     elevation     f32  [deg]   -90..90, or NaN when not estimated
    16     4     SNR           f32  [dB]    -50..200
    20     4     CFAR margin   f32  [dB]    -50..200
    24     2     range bin     u16
    26     2     Doppler bin   u16

The range-rate limit is the unambiguous Doppler interval +-lambda*PRF/2 of the radio
configuration (4.515 m/s at 3319.68 MHz and a 100 Hz SRS PRF; schema 1 rounds it up to 4.52),
and the excess-range limit is the sensing configuration's range field (85 m by default, 200 m for a
multistatic layout). Schema 2 puts both in the header, so the receiver validates every record
against the limits the sender declared instead of against constants compiled into both ends.

Limits are float32 numbers because that is what the header carries: :class:`ReportLimits`
rounds them to the nearest float32 on construction, so ``decode(encode(r, lim)).limits == lim``.
``encode`` validates the float32 values it writes with the same check ``decode`` applies, so
``encode`` succeeds exactly when the receiver would accept its output.

Every malformed input (wrong type, truncated, trailing bytes, bad magic, unknown version, count
over 16 or not matching the length, bad CRC, invalid declared limits, record out of limits) raises
:class:`ReportError`, never another exception type. CRC-32 detects every single-bit error (and every
burst up to 32 bits) in a schema-2 report.
"""

from __future__ import annotations

import math
import struct
import zlib
from dataclasses import dataclass, field

SCHEMA_VERSION = 2  # what encode() writes by default
SUPPORTED_VERSIONS = (1, 2)
MAGIC = b"SR"
MAX_DETECTIONS = 16

HEADER_V1 = struct.Struct("<2sBBBQ")      # 13 bytes
HEADER_V2 = struct.Struct("<2sBBBQff")    # 21 bytes
RECORD = struct.Struct("<ffffffHH")       # 28 bytes
TRAILER = struct.Struct("<I")             # 4 bytes, CRC-32
HEADER = HEADER_V1                        # schema-1 name, kept for old importers

# Schema-1 limits (also the defaults of ReportLimits); kept importable under their old names.
RANGE_LIMITS_M = (0.0, 85.0)
RANGE_RATE_LIMIT_MPS = 4.52  # lambda * PRF / 2 = 4.515 m/s at 3319.68 MHz and 100 Hz

# Sanity caps on declared limits: beyond any bistatic ISAC geometry / lambda*PRF/2 we configure.
RANGE_MAX_CAP_M = 10_000.0
RANGE_RATE_MAX_CAP_MPS = 1_000.0

ANGLE_LIMIT_DEG = 90.0
SNR_LIMITS_DB = (-50.0, 200.0)

_F32 = struct.Struct("<f")


class ReportError(ValueError):
    """A report that cannot be encoded or a byte string that is not a valid report."""


def _to_f32(x: float) -> float:
    return _F32.unpack(_F32.pack(x))[0]


@dataclass(frozen=True)
class ReportLimits:
    """Field limits of a report, from the configuration; the schema-2 header carries them.

    ``range_max_m``: excess range field is ``[0, range_max_m]``; ``range_rate_max_mps``: the
    unambiguous range rate ``lambda * PRF / 2``, the field is ``[-max, +max]``. Both are rounded to
    the nearest float32 (the wire precision) and must be finite, positive and at most
    ``RANGE_MAX_CAP_M`` / ``RANGE_RATE_MAX_CAP_MPS``; otherwise :class:`ReportError`.
    """

    range_max_m: float = RANGE_LIMITS_M[1]
    range_rate_max_mps: float = RANGE_RATE_LIMIT_MPS

    def __post_init__(self) -> None:
        for name, cap, unit in (("range_max_m", RANGE_MAX_CAP_M, "m"),
                                ("range_rate_max_mps", RANGE_RATE_MAX_CAP_MPS, "m/s")):
            v = getattr(self, name)
            if isinstance(v, bool) or not hasattr(v, "__float__"):
                raise ReportError(f"limit {name}={v!r} is not a number")
            try:
                v32 = _to_f32(float(v))
            except (OverflowError, TypeError, ValueError, struct.error):
                raise ReportError(f"limit {name}={v!r} is not a finite float32") from None
            if not (math.isfinite(v32) and 0.0 < v32 <= cap):
                raise ReportError(f"limit {name}={v!r} must be finite and in (0, {cap:g}] {unit}")
            object.__setattr__(self, name, v32)

    @property
    def range_min_m(self) -> float:
        return 0.0


SCHEMA1_LIMITS = ReportLimits(RANGE_LIMITS_M[1], RANGE_RATE_LIMIT_MPS)


def run_limits(range_gate_max_m: float, range_rate_nyquist_mps: float) -> ReportLimits:
    """The limits a run's reports carry, sender and receiver alike: the range gate and
    +-lambda PRF / 2, with 1 ppm headroom so the Nyquist bin's float32 value never rounds past it."""
    return ReportLimits(range_gate_max_m, range_rate_nyquist_mps * (1 + 1e-6))
DEFAULT_LIMITS = ReportLimits()


@dataclass(frozen=True)
class Detection:
    excess_range_m: float
    range_rate_mps: float
    azimuth_deg: float
    elevation_deg: float
    snr_db: float
    cfar_margin_db: float
    range_bin: int
    doppler_bin: int


@dataclass(frozen=True)
class DetectionReport:
    """One CPI of one pair. ``schema_version`` and ``limits`` say how it is (to be) encoded; a
    decoded report carries the version and the limits its sender declared."""

    cpi_timestamp_us: int
    pair: int
    detections: tuple[Detection, ...] = field(default_factory=tuple)
    schema_version: int = SCHEMA_VERSION
    limits: ReportLimits = field(default_factory=ReportLimits)

    def __len__(self) -> int:
        return len(self.detections)


def _check(d: Detection, lim: ReportLimits) -> None:
    """Validate the (float32) record values against ``lim``; raise ReportError naming the field."""

    def bad(name, v, what):
        raise ReportError(f"{name}={v!r} outside {what}")

    if not (0.0 <= d.excess_range_m <= lim.range_max_m):
        bad("excess_range_m", d.excess_range_m, f"[0, {lim.range_max_m:g}] m")
    if not abs(d.range_rate_mps) <= lim.range_rate_max_mps:
        bad("range_rate_mps", d.range_rate_mps, f"+-{lim.range_rate_max_mps:g} m/s")
    if not abs(d.azimuth_deg) <= ANGLE_LIMIT_DEG:
        bad("azimuth_deg", d.azimuth_deg, "[-90, 90] deg")
    if not (math.isnan(d.elevation_deg) or abs(d.elevation_deg) <= ANGLE_LIMIT_DEG):
        bad("elevation_deg", d.elevation_deg, "[-90, 90] deg or NaN")
    for name in ("snr_db", "cfar_margin_db"):
        v = getattr(d, name)
        if not (SNR_LIMITS_DB[0] <= v <= SNR_LIMITS_DB[1]):
            bad(name, v, f"[{SNR_LIMITS_DB[0]:g}, {SNR_LIMITS_DB[1]:g}] dB")


def _pack_record(i: int, d: Detection, lim: ReportLimits) -> bytes:
    if not isinstance(d, Detection):
        raise ReportError(f"detection {i}: expected Detection, got {type(d).__name__}")
    for name in ("range_bin", "doppler_bin"):
        v = getattr(d, name)
        if isinstance(v, bool) or not hasattr(v, "__index__") or not 0 <= v <= 0xFFFF:
            raise ReportError(f"detection {i}: {name}={v!r} is not a u16")
    try:
        rec = RECORD.pack(d.excess_range_m, d.range_rate_mps, d.azimuth_deg, d.elevation_deg, d.snr_db,
                          d.cfar_margin_db, d.range_bin, d.doppler_bin)
    except (struct.error, OverflowError, TypeError, ValueError) as exc:
        raise ReportError(f"detection {i}: field not representable on the wire ({exc})") from None
    try:
        # validate exactly what the receiver will see: the float32 values against the float32 limits
        _check(Detection(*RECORD.unpack(rec)), lim)
    except ReportError as exc:
        raise ReportError(f"detection {i}: {exc}") from None
    return rec


def encode(report: DetectionReport, limits: ReportLimits | None = None,
           schema_version: int | None = None) -> bytes:
    """Serialise a report; raises :class:`ReportError` for any field it cannot carry faithfully.

    ``limits`` defaults to ``report.limits`` (itself ``ReportLimits()`` by default) and
    ``schema_version`` to ``report.schema_version`` (2 by default). Schema 1 has fixed limits, so it
    refuses any ``limits`` other than :data:`SCHEMA1_LIMITS`.
    """
    if not isinstance(report, DetectionReport):
        raise ReportError(f"expected DetectionReport, got {type(report).__name__}")
    version = report.schema_version if schema_version is None else schema_version
    lim = report.limits if limits is None else limits
    if not isinstance(lim, ReportLimits):
        raise ReportError(f"limits must be ReportLimits, got {type(lim).__name__}")
    if isinstance(version, bool) or version not in SUPPORTED_VERSIONS:
        raise ReportError(f"cannot encode schema version {version!r} (supported: 1, 2)")
    if version == 1 and lim != SCHEMA1_LIMITS:
        raise ReportError(f"schema version 1 has fixed limits (85 m, 4.52 m/s); cannot carry {lim}")
    dets = report.detections
    n = len(dets)
    if not 0 <= n <= MAX_DETECTIONS:
        raise ReportError(f"detection count {n} outside 0..{MAX_DETECTIONS}")
    for name, v, hi, what in (("pair", report.pair, 255, "u8"),
                              ("timestamp", report.cpi_timestamp_us, 2**64 - 1, "u64")):
        if isinstance(v, bool) or not hasattr(v, "__index__") or not 0 <= v <= hi:
            raise ReportError(f"{name} {v!r} is not a {what} (0..{hi})")
    if version == 1:
        head = HEADER_V1.pack(MAGIC, 1, n, report.pair, report.cpi_timestamp_us)
    else:
        head = HEADER_V2.pack(MAGIC, 2, n, report.pair, report.cpi_timestamp_us,
                              lim.range_max_m, lim.range_rate_max_mps)
    body = head + b"".join(_pack_record(i, d, lim) for i, d in enumerate(dets))
    if version == 1:
        return body
    return body + TRAILER.pack(zlib.crc32(body) & 0xFFFFFFFF)


def _decode_records(data: bytes, offset: int, n: int, lim: ReportLimits) -> tuple[Detection, ...]:
    dets = []
    for i in range(n):
        d = Detection(*RECORD.unpack_from(data, offset + i * RECORD.size))
        try:
            _check(d, lim)
        except ReportError as exc:
            raise ReportError(f"record {i}: {exc} (declared limits)") from None
        dets.append(d)
    return tuple(dets)


def _check_length(data: bytes, version: int, n: int, expected: int) -> None:
    if n > MAX_DETECTIONS:
        raise ReportError(f"detection count {n} outside 0..{MAX_DETECTIONS}")
    if len(data) < expected:
        raise ReportError(f"truncated schema-{version} report: {len(data)} bytes, count {n} "
                          f"needs {expected}")
    if len(data) > expected:
        raise ReportError(f"{len(data) - expected} trailing bytes after a schema-{version} report "
                          f"of count {n} ({expected} bytes)")


def _decode_v1(data: bytes) -> DetectionReport:
    if len(data) < HEADER_V1.size:
        raise ReportError(f"truncated schema-1 header: {len(data)} < {HEADER_V1.size} bytes")
    _, _, n, pair, ts = HEADER_V1.unpack_from(data)
    _check_length(data, 1, n, HEADER_V1.size + n * RECORD.size)
    dets = _decode_records(data, HEADER_V1.size, n, SCHEMA1_LIMITS)
    return DetectionReport(ts, pair, dets, 1, SCHEMA1_LIMITS)


def _decode_v2(data: bytes) -> DetectionReport:
    if len(data) < HEADER_V2.size + TRAILER.size:
        raise ReportError(f"truncated schema-2 report: {len(data)} < {HEADER_V2.size + TRAILER.size} "
                          "bytes (header and CRC)")
    _, _, n, pair, ts, range_max, rate_max = HEADER_V2.unpack_from(data)
    body_len = HEADER_V2.size + n * RECORD.size
    _check_length(data, 2, n, body_len + TRAILER.size)
    (crc,) = TRAILER.unpack_from(data, body_len)
    computed = zlib.crc32(data[:body_len]) & 0xFFFFFFFF
    if crc != computed:
        raise ReportError(f"bad CRC: trailer 0x{crc:08x}, computed 0x{computed:08x}")
    try:
        lim = ReportLimits(range_max, rate_max)
    except ReportError as exc:
        raise ReportError(f"header declares invalid limits: {exc}") from None
    dets = _decode_records(data, HEADER_V2.size, n, lim)
    return DetectionReport(ts, pair, dets, 2, lim)


def decode(data: bytes, *, allow_schema1: bool = False, expected_limits: ReportLimits | None = None) -> DetectionReport:
    """Parse a report's bytes; raises :class:`ReportError` on anything malformed (and never any
    other exception for a bytes-like input).

    Schema 1 carries no integrity check (most single-bit flips decode to a plausible report), so
    it is read only with ``allow_schema1`` (legacy captures). ``expected_limits``: the
    receiver's own field limits (what its configuration lets the sender produce); a schema-2
    header declaring other limits is refused, so a sender cannot widen what the receiver accepts
    (a 9000 m detection under declared limits of 10 km).
    """
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise ReportError(f"expected bytes, got {type(data).__name__}")
    try:
        data = bytes(data)
    except (TypeError, ValueError, BufferError) as exc:
        raise ReportError(f"unreadable buffer: {exc}") from None
    if len(data) < 3:
        raise ReportError(f"truncated header: {len(data)} bytes, need at least 3 for magic and version")
    if data[:2] != MAGIC:
        raise ReportError(f"bad magic {data[:2]!r}, expected {MAGIC!r}")
    version = data[2]
    if version == 1:
        if not allow_schema1:
            raise ReportError("schema-1 report refused: it carries no integrity check (decode it with "
                              "allow_schema1=True to read a legacy capture)")
        rep = _decode_v1(data)
    elif version == 2:
        rep = _decode_v2(data)
    else:
        raise ReportError(f"unsupported schema version {version} (supported: 1, 2)")
    if expected_limits is not None and rep.limits != expected_limits:
        raise ReportError(f"the report declares limits {rep.limits.range_max_m:g} m / {rep.limits.range_rate_max_mps:g} "
                          f"m/s; this receiver's are {expected_limits.range_max_m:g} m / "
                          f"{expected_limits.range_rate_max_mps:g} m/s")
    return rep

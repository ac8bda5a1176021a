"""The per-CPI detection report (paper Table report) and its versioned binary codec.

Wire format, little-endian, schema version 1::

    header  : magic b"SR", version u8, count u8 (0..16), pair u8, CPI timestamp u64 [us]
    record  : excess range f32 [m] (0..85), range rate f32 [m/s] (+-4.52), azimuth f32 [deg]
              (-90..90), elevation f32 [deg] (-90..90 or NaN), SNR f32 [dB], CFAR margin f32
              [dB], range bin u16, Doppler bin u16
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field

SCHEMA_VERSION = 1
MAGIC = b"SR"
MAX_DETECTIONS = 16
HEADER = struct.Struct("<2sBBBQ")
RECORD = struct.Struct("<ffffffHH")
RANGE_LIMITS_M = (0.0, 85.0)
RANGE_RATE_LIMIT_MPS = 4.52  # lambda * PRF / 2 = 4.515 m/s at 3319.68 MHz and 100 Hz
ANGLE_LIMIT_DEG = 90.0
SNR_LIMITS_DB = (-50.0, 200.0)


class ReportError(ValueError):
    """A report that cannot be encoded or a byte string that is not a valid report."""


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
    cpi_timestamp_us: int
    pair: int
    detections: tuple[Detection, ...] = field(default_factory=tuple)
    schema_version: int = SCHEMA_VERSION

    def __len__(self) -> int:
        return len(self.detections)


def _check(d: Detection) -> None:
    def bad(name, v, what):
        raise ReportError(f"detection {name}={v!r} outside {what}")

    if not (RANGE_LIMITS_M[0] <= d.excess_range_m <= RANGE_LIMITS_M[1]):
        bad("excess_range_m", d.excess_range_m, f"{RANGE_LIMITS_M} m")
    if not abs(d.range_rate_mps) <= RANGE_RATE_LIMIT_MPS:
        bad("range_rate_mps", d.range_rate_mps, f"+-{RANGE_RATE_LIMIT_MPS} m/s")
    if not abs(d.azimuth_deg) <= ANGLE_LIMIT_DEG:
        bad("azimuth_deg", d.azimuth_deg, "[-90, 90] deg")
    if not (math.isnan(d.elevation_deg) or abs(d.elevation_deg) <= ANGLE_LIMIT_DEG):
        bad("elevation_deg", d.elevation_deg, "[-90, 90] deg or NaN")
    for name in ("snr_db", "cfar_margin_db"):
        v = getattr(d, name)
        if not (SNR_LIMITS_DB[0] <= v <= SNR_LIMITS_DB[1]):
            bad(name, v, f"{SNR_LIMITS_DB} dB")
    if not (0 <= d.range_bin <= 0xFFFF and 0 <= d.doppler_bin <= 0xFFFF):
        bad("bins", (d.range_bin, d.doppler_bin), "u16")


def encode(report: DetectionReport) -> bytes:
    """Serialise a report; raises :class:`ReportError` for any out-of-range field."""
    n = len(report.detections)
    if not 0 <= n <= MAX_DETECTIONS:
        raise ReportError(f"detection count {n} outside 0..{MAX_DETECTIONS}")
    if not 0 <= report.pair <= 255:
        raise ReportError(f"pair {report.pair} outside 0..255")
    if not 0 <= report.cpi_timestamp_us < 2**64:
        raise ReportError(f"timestamp {report.cpi_timestamp_us} outside u64")
    if report.schema_version != SCHEMA_VERSION:
        raise ReportError(f"cannot encode schema version {report.schema_version}")
    out = [HEADER.pack(MAGIC, SCHEMA_VERSION, n, report.pair, report.cpi_timestamp_us)]
    for d in report.detections:
        _check(d)
        rec = RECORD.pack(d.excess_range_m, d.range_rate_mps, d.azimuth_deg, d.elevation_deg, d.snr_db,
                          d.cfar_margin_db, d.range_bin, d.doppler_bin)
        # float32 rounding may push a value at a limit just outside it; refuse rather than lie
        _check(Detection(*RECORD.unpack(rec)))
        out.append(rec)
    return b"".join(out)


def decode(data: bytes) -> DetectionReport:
    """Parse bytes into a report; raises :class:`ReportError` on anything malformed."""
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise ReportError(f"expected bytes, got {type(data).__name__}")
    data = bytes(data)
    if len(data) < HEADER.size:
        raise ReportError(f"truncated header: {len(data)} < {HEADER.size} bytes")
    magic, version, n, pair, ts = HEADER.unpack_from(data)
    if magic != MAGIC:
        raise ReportError(f"bad magic {magic!r}")
    if version != SCHEMA_VERSION:
        raise ReportError(f"unsupported schema version {version}")
    if n > MAX_DETECTIONS:
        raise ReportError(f"detection count {n} outside 0..{MAX_DETECTIONS}")
    expected = HEADER.size + n * RECORD.size
    if len(data) != expected:
        raise ReportError(f"length {len(data)} bytes, expected {expected} for {n} detections")
    dets = []
    for i in range(n):
        d = Detection(*RECORD.unpack_from(data, HEADER.size + i * RECORD.size))
        try:
            _check(d)
        except ReportError as exc:
            raise ReportError(f"record {i}: {exc}") from None
        dets.append(d)
    return DetectionReport(ts, pair, tuple(dets), version)

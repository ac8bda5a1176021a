"""E2SM-SENS: the sensing service model's RAN function, event trigger, action and indication.

Two payload formats for the indication header and message, chosen per subscription by the
action definition (``e2sm_sens.asn`` beside this file):

* ``plain`` (the paper's): header = :data:`PLAIN_HEADER` (little-endian struct below), message
  = the SM-SENS detection report of :mod:`isac_cli.phy.sm_sens` (schema 2: pair id, declared
  limits, CRC-32 trailer), encoded and decoded by that codec;
* ``asn1`` (beyond the paper): header = ``E2SM-SENS-IndicationHeader``, message =
  ``E2SM-SENS-IndicationMessage`` (the same report fields, the pair id, a CRC-32 over the
  report's octets), aligned PER.

Both decode to the same :class:`~isac_cli.phy.sm_sens.DetectionReport`: the ASN.1 form carries
the float32 values of the plain report as REAL, and its fields are validated by the plain codec's
own checks (the decoded report must re-encode); the one difference is that asn1tools writes a
REAL -0.0 as 0.0 (equal as numbers). Every malformed input raises
:class:`~isac_cli.phy.sm_sens.ReportError` (one line).

Plain header (26 bytes)::

    offset size  field
    0      4     cpi           u32
    4      8     cpi_time_s    f64   CPI centre, radio time [s] (the tracker's clock)
    12     8     gnb_ns        u64   gNB CLOCK_MONOTONIC when the report was ready [ns]
    20     4     pipeline_ms   f32   this pair's sensing pipeline wall time [ms]
    24     1     pairs_in_cpi  u8    reports the gNB sends for this CPI (one per pair)
    25     1     flags         u8    bit 0: the CPI was lost whole (empty report)
"""

from __future__ import annotations

import math
import struct
import zlib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from ..phy import sm_sens
from ..phy.sm_sens import Detection, DetectionReport, ReportError, ReportLimits

ASN_FILE = Path(__file__).with_name("e2sm_sens.asn")
FORMATS = ("plain", "asn1")
RAN_FUNCTION_ID = 200
RAN_FUNCTION_REVISION = 1
# an OID in the experimental arc (1.3.6.1.3): not registered, names this model only
RAN_FUNCTION_OID = "1.3.6.1.3.53148.1.200"
SHORT_NAME = "ORAN-E2SM-SENS"
PLAIN_HEADER = struct.Struct("<IdQfBB")


@dataclass(frozen=True)
class IndicationHeader:
    cpi: int
    cpi_time_s: float
    gnb_ns: int
    pipeline_ms: float
    pairs_in_cpi: int
    dropped: bool = False


@lru_cache(maxsize=1)
def spec():
    import asn1tools

    return asn1tools.compile_files(str(ASN_FILE), "per")


def _enc(type_name: str, value) -> bytes:
    try:
        return spec().encode(type_name, value, check_constraints=True)
    except Exception as exc:
        raise ReportError(f"cannot encode {type_name}: {' '.join(str(exc).split())[:160]}") from None


def _dec(type_name: str, data: bytes):
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise ReportError(f"expected bytes, got {type(data).__name__}")
    try:
        return spec().decode(type_name, bytes(data), check_constraints=True)
    except Exception as exc:
        raise ReportError(f"not a valid {type_name} ({type(exc).__name__}: {' '.join(str(exc).split())[:160]})") \
            from None


def _check_format(fmt: str) -> None:
    if fmt not in FORMATS:
        raise ReportError(f"unknown payload format {fmt!r} (expected one of {', '.join(FORMATS)})")


# --- RAN function, event trigger, action ----------------------------------------------------

def ran_function_definition(num_pairs: int, cpi_period_s: float, num_cpi: int) -> bytes:
    return _enc("E2SM-SENS-RANfunction-Description", {
        "ranFunction-ShortName": SHORT_NAME,
        "ranFunction-Description": "UL-SRS bistatic sensing: one detection report per CPI and pair",
        "reportSchemaVersion": sm_sens.SCHEMA_VERSION, "numPairs": int(num_pairs),
        "cpiPeriod-us": int(round(cpi_period_s * 1e6)), "numCPI": int(num_cpi), "payloadFormats": list(FORMATS)})


def decode_ran_function_definition(data: bytes) -> dict:
    return _dec("E2SM-SENS-RANfunction-Description", data)


def event_trigger(cpi_periods: int = 1) -> bytes:
    return _enc("E2SM-SENS-EventTriggerDefinition", {"cpiPeriods": int(cpi_periods)})


def decode_event_trigger(data: bytes) -> int:
    return int(_dec("E2SM-SENS-EventTriggerDefinition", data)["cpiPeriods"])


def action_definition(fmt: str) -> bytes:
    _check_format(fmt)
    return _enc("E2SM-SENS-ActionDefinition", {"payloadFormat": fmt})


def decode_action_definition(data: bytes) -> str:
    return _dec("E2SM-SENS-ActionDefinition", data)["payloadFormat"]


# --- indication header ----------------------------------------------------------------------

def encode_header(h: IndicationHeader, fmt: str) -> bytes:
    _check_format(fmt)
    if fmt == "plain":
        try:
            return PLAIN_HEADER.pack(h.cpi, h.cpi_time_s, h.gnb_ns, h.pipeline_ms, h.pairs_in_cpi, int(bool(h.dropped)))
        except struct.error as exc:
            raise ReportError(f"cannot encode the plain indication header: {exc}") from None
    return _enc("E2SM-SENS-IndicationHeader", {
        "cpi": int(h.cpi), "cpiTime-s": float(h.cpi_time_s), "gnbTimestamp-ns": int(h.gnb_ns),
        "pipeline-ms": float(h.pipeline_ms), "pairsInCPI": int(h.pairs_in_cpi), "dropped": bool(h.dropped)})


def decode_header(data: bytes, fmt: str) -> IndicationHeader:
    _check_format(fmt)
    if fmt == "plain":
        if not isinstance(data, (bytes, bytearray, memoryview)) or len(data) != PLAIN_HEADER.size:
            n = len(data) if isinstance(data, (bytes, bytearray, memoryview)) else type(data).__name__
            raise ReportError(f"plain indication header of {n} bytes, expected {PLAIN_HEADER.size}")
        cpi, t, ns, pipe, pairs, flags = PLAIN_HEADER.unpack(bytes(data))
        if flags & ~1:
            raise ReportError(f"plain indication header: unknown flag bits 0x{flags:02x}")
        h = IndicationHeader(cpi, t, ns, pipe, pairs, bool(flags & 1))
    else:
        d = _dec("E2SM-SENS-IndicationHeader", data)
        h = IndicationHeader(d["cpi"], float(d["cpiTime-s"]), d["gnbTimestamp-ns"], float(d["pipeline-ms"]),
                             d["pairsInCPI"], d["dropped"])
    if not math.isfinite(h.cpi_time_s) or h.cpi_time_s < 0 or h.pairs_in_cpi < 1:
        raise ReportError(f"indication header out of range: CPI time {h.cpi_time_s!r} s, {h.pairs_in_cpi} pair(s)")
    return h


# --- indication message (the detection report) -----------------------------------------------

def encode_report(report: DetectionReport, limits: ReportLimits, fmt: str) -> bytes:
    """The report in ``fmt``. Both formats validate through the plain codec first, so they
    accept exactly the same reports and carry the same (float32) values."""
    _check_format(fmt)
    plain = sm_sens.encode(report, limits)
    if fmt == "plain":
        return plain
    r = sm_sens.decode(plain)  # the float32 values the wire carries
    body = _enc("SENS-Report", {
        "schemaVersion": r.schema_version, "pair": r.pair, "timestamp-us": r.cpi_timestamp_us,
        "limits": {"rangeMax-m": r.limits.range_max_m, "rangeRateMax-mps": r.limits.range_rate_max_mps},
        "detections": [_asn_detection(d) for d in r.detections]})
    return _enc("E2SM-SENS-IndicationMessage", {"report": body, "crc32": zlib.crc32(body) & 0xFFFFFFFF})


def _asn_detection(d: Detection) -> dict:
    out = {"excessRange-m": d.excess_range_m, "rangeRate-mps": d.range_rate_mps, "azimuth-deg": d.azimuth_deg,
           "snr-dB": d.snr_db, "cfarMargin-dB": d.cfar_margin_db, "rangeBin": d.range_bin, "dopplerBin": d.doppler_bin}
    if not math.isnan(d.elevation_deg):
        out["elevation-deg"] = d.elevation_deg
    return out


def decode_report(data: bytes, fmt: str, expected_limits: ReportLimits | None = None) -> DetectionReport:
    """A received report, in either payload format; ``expected_limits``: the receiver's own field
    limits (a report declaring others is refused, :func:`isac_cli.phy.sm_sens.decode`)."""
    _check_format(fmt)
    if fmt == "plain":
        return sm_sens.decode(data, expected_limits=expected_limits)
    msg = _dec("E2SM-SENS-IndicationMessage", data)
    body = msg["report"]
    crc = zlib.crc32(body) & 0xFFFFFFFF
    if crc != msg["crc32"]:
        raise ReportError(f"bad CRC: message 0x{msg['crc32']:08x}, computed 0x{crc:08x}")
    r = _dec("SENS-Report", body)
    if r["schemaVersion"] != sm_sens.SCHEMA_VERSION:
        raise ReportError(f"unsupported report schema version {r['schemaVersion']} in E2SM-SENS (supported: "
                          f"{sm_sens.SCHEMA_VERSION})")
    try:
        lim = ReportLimits(r["limits"]["rangeMax-m"], r["limits"]["rangeRateMax-mps"])
    except ReportError as exc:
        raise ReportError(f"report declares invalid limits: {exc}") from None
    dets = tuple(Detection(float(d["excessRange-m"]), float(d["rangeRate-mps"]), float(d["azimuth-deg"]),
                           float(d.get("elevation-deg", math.nan)), float(d["snr-dB"]), float(d["cfarMargin-dB"]),
                           int(d["rangeBin"]), int(d["dopplerBin"])) for d in r["detections"])
    if expected_limits is not None and lim != expected_limits:
        raise ReportError(f"the report declares limits {lim.range_max_m:g} m / {lim.range_rate_max_mps:g} m/s; this "
                          f"receiver's are {expected_limits.range_max_m:g} m / {expected_limits.range_rate_max_mps:g} m/s")
    rep = DetectionReport(r["timestamp-us"], r["pair"], dets, r["schemaVersion"], lim)
    # the plain codec's field checks, on exactly these values; a value float32 cannot hold
    # unchanged is not a report either format carries
    try:
        again = sm_sens.decode(sm_sens.encode(rep, lim))
    except ReportError as exc:
        raise ReportError(f"E2SM-SENS report rejected: {exc}") from None
    for i, (a, b) in enumerate(zip(dets, again.detections)):
        if any(x != y and not (math.isnan(x) and math.isnan(y)) for x, y in zip(_floats(a), _floats(b))):
            raise ReportError(f"E2SM-SENS report rejected: detection {i} has a field that is not a float32 value")
    return rep


def _floats(d: Detection) -> tuple[float, ...]:
    return (d.excess_range_m, d.range_rate_mps, d.azimuth_deg, d.elevation_deg, d.snr_db, d.cfar_margin_db)

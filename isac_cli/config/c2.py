"""Command-and-control (C2) output: where the site is on the Earth, who the sensor is, where tracks go.

The tracker works in a local ENU frame (metres, x east, y north, z up) whose origin is the site's
reference point; a C2 consumer needs geodetic positions and a source identity. This model holds
what :mod:`isac_cli.live.c2` needs to turn a track row into an ASTERIX CAT062 record or a SAPIENT
(BSI Flex 335 v2.0) DetectionReport, and the sinks the live xApp sends them to.
"""

from __future__ import annotations

import uuid
from datetime import datetime, timezone
from urllib.parse import urlsplit

from pydantic import Field, field_validator

from .base import FieldError, FiniteFloat, Strict

# The schemes :func:`isac_cli.live.c2.open_sinks` knows (kept here too, so a manifest with a typo
# fails at validation, before any process starts).
SINK_SCHEMES = ("sapient", "asterix")

# Namespace of the deterministic SAPIENT node ids (uuid5 of the run id), so the same run always
# registers as the same node and two runs never collide.
NODE_ID_NAMESPACE = uuid.UUID("5f0c2a1e-4b7d-5a36-9a52-1c0e3d5b7a90")


def default_node_id(run_id: str) -> str:
    """The SAPIENT node id of a run that states none: ``uuid5(NODE_ID_NAMESPACE, run_id)``."""
    return str(uuid.uuid5(NODE_ID_NAMESPACE, run_id))


def parse_sink_url(url: str) -> tuple[str, str, int]:
    """``scheme://host:port`` -> ``(scheme, host, port)``; raises ValueError naming the URL."""
    parts = urlsplit(url)
    try:
        port = parts.port
    except ValueError:
        port = None
    if parts.scheme not in SINK_SCHEMES or not parts.hostname or port is None or parts.path not in ("", "/"):
        raise ValueError(f"C2 sink {url!r}: expected {' or '.join(s + '://HOST:PORT' for s in SINK_SCHEMES)}")
    return parts.scheme, parts.hostname, port


class C2Config(Strict):
    """C2 output of the tracks (ASTERIX CAT062 and SAPIENT BSI Flex 335 v2.0).

    site_lat_deg, site_lon_deg, site_alt_m : WGS-84 geodetic latitude, longitude [deg] and
        ellipsoidal height [m] of the ENU origin. The default is a **placeholder** (a point on
        Salisbury Plain, UK, 100 m above the ellipsoid), not the study's site: a deployment states
        its own. It is also the ASTERIX system reference point (I062/100 is relative to it).
    epoch_utc : the UTC instant of track time ``t_s = 0`` (timezone-aware). ASTERIX time of day
        (I062/070) is its seconds since UTC midnight plus ``t_s``; SAPIENT timestamps are it plus ``t_s``.
        The default is a placeholder instant.
    sac, sic : ASTERIX Data Source Identifier (I062/010), 0..255 each.
    service_id : ASTERIX Service Identification (I062/015), 0..255.
    max_block_bytes : largest ASTERIX data block (records of one CPI beyond it start a new block);
        1400 keeps one block in one Ethernet-MTU UDP datagram.
    node_id : SAPIENT node UUID; None derives ``uuid5`` of the run id (:func:`default_node_id`).
    status_interval_s : SAPIENT StatusReport period in track time [s].
    level_rate_mps, turn_rate_dps, accel_mps2 : I062/200 mode-of-movement thresholds: |v_z| below
        ``level_rate_mps`` is level flight; a heading change above ``turn_rate_dps`` [deg/s] is a
        turn, a ground-speed change above ``accel_mps2`` [m/s^2] an acceleration (both between
        consecutive updates of a track).
    sinks : URLs the live xApp sends each CPI's track rows to: ``sapient://HOST:PORT`` (TCP
        client, length-prefixed SapientMessage frames) or ``asterix://HOST:PORT`` (UDP, one data
        block per CPI).
    """

    site_lat_deg: FiniteFloat = Field(51.2, ge=-90, le=90)
    site_lon_deg: FiniteFloat = Field(-1.8, ge=-180, le=180)
    site_alt_m: FiniteFloat = Field(100.0, ge=-1000, le=10000)
    epoch_utc: datetime = datetime(2025, 1, 1, 12, 0, 0, tzinfo=timezone.utc)
    sac: int = Field(0, ge=0, le=255)
    sic: int = Field(1, ge=0, le=255)
    service_id: int = Field(1, ge=0, le=255)
    max_block_bytes: int = Field(1400, ge=64, le=65535)
    node_id: str | None = None
    status_interval_s: FiniteFloat = Field(10.0, gt=0)
    level_rate_mps: FiniteFloat = Field(0.5, gt=0)
    turn_rate_dps: FiniteFloat = Field(2.0, gt=0)
    accel_mps2: FiniteFloat = Field(0.5, gt=0)
    sinks: list[str] = []

    @field_validator("epoch_utc")
    @classmethod
    def _utc(cls, v: datetime) -> datetime:
        if v.tzinfo is None or v.utcoffset() is None:
            raise FieldError("", v.isoformat(), "a timezone-aware instant, e.g. 2025-01-01T12:00:00Z")
        return v.astimezone(timezone.utc)

    @field_validator("node_id")
    @classmethod
    def _uuid(cls, v: str | None) -> str | None:
        # (field validators: the error's location already names the field; FieldError adds nothing)
        if v is None:
            return v
        try:
            return str(uuid.UUID(v))
        except ValueError:
            raise FieldError("", v, "a UUID string (SAPIENT node ids are UUIDs), or null to derive one") from None

    @field_validator("sinks")
    @classmethod
    def _sinks(cls, v: list[str]) -> list[str]:
        for j, url in enumerate(v):
            try:
                parse_sink_url(url)
            except ValueError as exc:
                raise FieldError(str(j), url, str(exc).split(": ", 1)[1]) from None
        return v

    def resolved_node_id(self, run_id: str) -> str:
        """``node_id``, else the run's deterministic one."""
        return self.node_id or default_node_id(run_id)

    @property
    def epoch_tod_s(self) -> float:
        """Seconds of ``epoch_utc`` since its UTC midnight (ASTERIX time of day of ``t_s = 0``)."""
        e = self.epoch_utc
        midnight = e.replace(hour=0, minute=0, second=0, microsecond=0)
        return (e - midnight).total_seconds()

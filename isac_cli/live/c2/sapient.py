"""SAPIENT (BSI Flex 335 v2.0) ASM side for the tracks: Registration, StatusReport, DetectionReport.

Messages are the official schema's, from the ``sapient_msg`` package (its
``sapient_msg.bsi_flex_335_v2_0`` protobuf modules; :data:`BINDING_VERSION` records the installed
version). The sensor registers as one Autonomous Sensor Module (ASM) of node type RADAR
(sub-type "UL-SRS bistatic passive radar") with one default mode that reports *tracks*
(TRACKING_TYPE_TRACK: ``object_id`` persists per track id).

Coordinate system (declared in the Registration and used in every message): locations in
LOCATION_COORDINATE_SYSTEM_LAT_LNG_DEG_M on datum LOCATION_DATUM_WGS84_E: ``x`` = longitude [deg],
``y`` = latitude [deg], ``z`` = height above the WGS-84 ellipsoid [m]; ``x_error``/``y_error`` are
the 1-sigma position errors east/north converted to degrees of longitude/latitude at the target,
``z_error`` the 1-sigma height [m] (3-D tracks only: a 2-D track's height is its prior).
Velocity is ENUVelocity in m/s (east, north, up and their 1-sigma errors), the site's ENU axes.

Identifiers: SAPIENT wants ULIDs for ``report_id`` and ``object_id``. They are built
deterministically (a ULID is a 48-bit millisecond time and 80 bits chosen by the sender): the
time is the report's (report_id) or the track time origin's (object_id), the 80 bits are 32 bits
of the node id followed by a 48-bit counter (report_id) or the track id (object_id), so the
track id is recoverable from ``object_id`` (:func:`ulid_payload`) and an export is byte-stable.

Framing over TCP (and in an exported file): each serialised ``SapientMessage`` is preceded by
its length as a 4-byte little-endian unsigned integer. That is the SAPIENT convention as
implemented by Dstl's reference middleware (Apex, ``sapient_apex_server/message_io.py``,
``encode_binary``: ``struct.pack("<I", len(as_bytes)) + as_bytes``); the .proto files of the
binding do not define framing.
"""

from __future__ import annotations

import math
import socket
import struct
import time
import uuid
from datetime import datetime, timedelta, timezone
from importlib.metadata import PackageNotFoundError, version
from typing import Iterator, Sequence

from google.protobuf.message import DecodeError, Message
from sapient_msg import proto_options_pb2 as po
from sapient_msg.bsi_flex_335_v2_0 import detection_report_pb2 as dr_pb
from sapient_msg.bsi_flex_335_v2_0 import error_pb2 as err_pb
from sapient_msg.bsi_flex_335_v2_0 import location_pb2 as loc_pb
from sapient_msg.bsi_flex_335_v2_0 import registration_ack_pb2 as ack_pb
from sapient_msg.bsi_flex_335_v2_0 import registration_pb2 as reg_pb
from sapient_msg.bsi_flex_335_v2_0 import sapient_message_pb2 as sm_pb
from sapient_msg.bsi_flex_335_v2_0 import status_report_pb2 as st_pb
from sapient_msg.bsi_flex_335_v2_0 import velocity_pb2 as vel_pb

from .asterix import covariance
from .geodesy import enu_to_geodetic, radii_m

try:
    BINDING_VERSION = version("sapient-msg")
except PackageNotFoundError:  # imported from a source tree
    BINDING_VERSION = "unknown"

ICD_VERSION = "BSI Flex 335 v2.0"
SapientMessage = sm_pb.SapientMessage
LEN = struct.Struct("<I")
MAX_FRAME_BYTES = 1 << 20       # a SapientMessage from this ASM is < 2 kB; a larger length is a broken stream
MODE = "default"
COORDS = loc_pb.LOCATION_COORDINATE_SYSTEM_LAT_LNG_DEG_M
DATUM = loc_pb.LOCATION_DATUM_WGS84_E
# detection_confidence by track status (the tracker's own standing of the track: a confirmed
# track passed M-of-N, a coasted one has no measurement this CPI, a tentative one has not passed)
CONFIDENCE = {"confirmed": 0.9, "coasted": 0.6, "tentative": 0.3}
TRACK_INFO = (("track_id", "integer track id of the tracker"), ("status", "tentative, confirmed, coasted"),
              ("nis", "normalised innovation squared of the update (absent when coasting)"))
_CROCKFORD = "0123456789ABCDEFGHJKMNPQRSTVWXYZ"


class SapientError(ValueError):
    """A frame or message that is not a valid SAPIENT message (the reason in the text)."""


# -- identifiers ------------------------------------------------------------------------------------

def ulid(time_ms: int, payload80: int) -> str:
    """ULID text (26 Crockford base-32 characters) of a 48-bit time [ms] and an 80-bit payload."""
    if not 0 <= time_ms < 1 << 48 or not 0 <= payload80 < 1 << 80:
        raise ValueError(f"ULID fields out of range: time {time_ms}, payload {payload80}")
    v = (time_ms << 80) | payload80
    return "".join(_CROCKFORD[(v >> (5 * (25 - k))) & 31] for k in range(26))


def ulid_fields(text: str) -> tuple[int, int]:
    """``(time_ms, payload80)`` of a ULID; raises ValueError for anything else."""
    if len(text) != 26 or any(c not in _CROCKFORD for c in text.upper()) or text[0] > "7":
        raise ValueError(f"{text!r} is not a ULID (26 Crockford base-32 characters)")
    v = 0
    for c in text.upper():
        v = (v << 5) | _CROCKFORD.index(c)
    return v >> 80, v & ((1 << 80) - 1)


def ulid_payload(text: str) -> int:
    """The low 48 bits of a ULID's payload (the track id of an ``object_id`` built here)."""
    return ulid_fields(text)[1] & ((1 << 48) - 1)


def _node_bits(node_id: str) -> int:
    return uuid.UUID(node_id).int >> 96


# -- messages ---------------------------------------------------------------------------------------

def _seconds(units_value: float) -> reg_pb.Registration.Duration:
    return reg_pb.Registration.Duration(units=reg_pb.Registration.TIME_UNITS_SECONDS, value=float(units_value))


def _location_type() -> reg_pb.Registration.LocationType:
    return reg_pb.Registration.LocationType(location_units=COORDS, location_datum=DATUM)


def envelope(node_id: str, when: datetime, **content) -> SapientMessage:
    msg = SapientMessage(node_id=node_id, **content)
    msg.timestamp.FromDatetime(when.astimezone(timezone.utc).replace(tzinfo=None))
    return msg


def registration(cfg, node_id: str, when: datetime) -> SapientMessage:
    """The ASM's Registration: node type RADAR, capabilities, status / detection definitions, the
    declared coordinate system (Registration.StatusDefinition.location_definition and the mode's
    DetectionDefinition.location_type / velocity_type)."""
    R = reg_pb.Registration
    det_def = R.DetectionDefinition(
        location_type=_location_type(),
        velocity_type=R.VelocityType(enu_velocity_units=vel_pb.ENUVelocityUnits(
            east_north_rate_units=vel_pb.SPEED_UNITS_MS, up_rate_units=vel_pb.SPEED_UNITS_MS), location_datum=DATUM),
        detection_report=[R.DetectionReport(category=R.DETECTION_REPORT_CATEGORY_TRACK, type=t, units=u)
                          for t, u in TRACK_INFO],
        geometric_error=R.GeometricError(type="Standard Deviation", units="degrees (x, y), metres (z)",
                                         variation_type="from the track covariance, per report"))
    mode = R.ModeDefinition(
        mode_name=MODE, mode_type=R.MODE_TYPE_DEFAULT, mode_description="UL-SRS bistatic tracks, one report per CPI",
        settle_time=_seconds(0.0), scan_type=R.SCAN_TYPE_FIXED, tracking_type=R.TRACKING_TYPE_TRACK,
        detection_definition=[det_def],
        task=R.TaskDefinition(concurrent_tasks=0, region_definition=R.RegionDefinition(
            region_type=[R.REGION_TYPE_AREA_OF_INTEREST], region_area=[_location_type()])))
    reg = R(
        node_definition=[R.NodeDefinition(node_type=R.NODE_TYPE_RADAR, node_sub_type=["UL-SRS bistatic passive radar"])],
        icd_version=ICD_VERSION, name="isac UL-SRS ISAC tracker", short_name="isac",
        capabilities=[R.Capability(category="Radar", type="Bistatic passive", value="5G NR UL-SRS"),
                      R.Capability(category="Tracking", type="Filter", value="bistatic EKF")],
        status_definition=R.StatusDefinition(status_interval=_seconds(cfg.status_interval_s),
                                             location_definition=_location_type()),
        mode_definition=[mode],
        config_data=[R.ConfigurationData(manufacturer="isac", model="UL-SRS ISAC xApp",
                                         software_version=f"sapient-msg {BINDING_VERSION}")])
    return envelope(node_id, when, registration=reg)


def status_report(cfg, node_id: str, when: datetime, report_id: str, new: bool,
                  system=st_pb.StatusReport.SYSTEM_OK) -> SapientMessage:
    """StatusReport: system state, NEW on the first (and after a change) else UNCHANGED, the mode,
    the node location (the site)."""
    S = st_pb.StatusReport
    rep = S(report_id=report_id, system=system, info=S.INFO_NEW if new else S.INFO_UNCHANGED, mode=MODE,
            node_location=loc_pb.Location(x=cfg.site_lon_deg, y=cfg.site_lat_deg, z=cfg.site_alt_m,
                                          coordinate_system=COORDS, datum=DATUM))
    return envelope(node_id, when, status_report=rep)


def detection_report(row: dict, geo: tuple[float, float, float], cfg, node_id: str, when: datetime,
                     report_id: str, object_id: str) -> SapientMessage:
    """DetectionReport of one track row; ``geo`` = the row's (lat_deg, lon_deg, h_m)."""
    lat, lon, h = geo
    P = covariance(row)
    three_d = P.shape[0] == 6
    m_r, n_r = radii_m(lat)
    sd = [math.sqrt(max(P[k, k], 0.0)) for k in range(P.shape[0])]
    loc = loc_pb.Location(x=lon, y=lat, z=h, x_error=math.degrees(sd[0] / ((float(n_r) + h) * math.cos(math.radians(lat)))),
                          y_error=math.degrees(sd[1] / (float(m_r) + h)), coordinate_system=COORDS, datum=DATUM)
    vel = vel_pb.ENUVelocity(east_rate=float(row["vx_mps"]), north_rate=float(row["vy_mps"]), up_rate=float(row["vz_mps"]),
                             east_rate_error=sd[2], north_rate_error=sd[3])
    if three_d:
        loc.z_error = sd[4]
        vel.up_rate_error = sd[5]
    status = str(row["status"])
    if status not in CONFIDENCE:
        raise SapientError(f"track {row.get('track')}: status {status!r}; expected one of {sorted(CONFIDENCE)}")
    info = [dr_pb.DetectionReport.TrackObjectInfo(type="track_id", value=str(int(row["track"]))),
            dr_pb.DetectionReport.TrackObjectInfo(type="status", value=status)]
    nis = row.get("nis")
    if nis is not None and math.isfinite(float(nis)):
        info.append(dr_pb.DetectionReport.TrackObjectInfo(type="nis", value=repr(float(nis))))
    rep = dr_pb.DetectionReport(report_id=report_id, object_id=object_id, state=status, location=loc,
                                detection_confidence=CONFIDENCE[status], track_info=info, enu_velocity=vel)
    return envelope(node_id, when, detection_report=rep)


class SapientEncoder:
    """Track rows -> SapientMessages for one node, keeping the report counter and status clock."""

    def __init__(self, cfg, run_id: str = ""):
        self.cfg = cfg
        self.node_id = cfg.resolved_node_id(run_id)
        self._node = _node_bits(self.node_id)
        self._reports = 0
        self._last_status_t: float | None = None

    def when(self, t_s: float) -> datetime:
        return self.cfg.epoch_utc + timedelta(seconds=float(t_s))

    def next_report_id(self, t_s: float) -> str:
        self._reports += 1
        ms = int(self.when(t_s).timestamp() * 1000)
        return ulid(ms, (self._node << 48) | (self._reports & ((1 << 48) - 1)))

    def object_id(self, track: int) -> str:
        return ulid(int(self.cfg.epoch_utc.timestamp() * 1000), (self._node << 48) | (int(track) & ((1 << 48) - 1)))

    def registration(self, t_s: float = 0.0) -> SapientMessage:
        return registration(self.cfg, self.node_id, self.when(t_s))

    def status(self, t_s: float, system=st_pb.StatusReport.SYSTEM_OK) -> SapientMessage:
        new = self._last_status_t is None or system != st_pb.StatusReport.SYSTEM_OK
        self._last_status_t = float(t_s)
        return status_report(self.cfg, self.node_id, self.when(t_s), self.next_report_id(t_s), new, system)

    def messages(self, cpi: int, t_s: float, rows: Sequence[dict]) -> list[SapientMessage]:
        """A StatusReport when one is due (first CPI, then every ``status_interval_s`` of track
        time), then one DetectionReport per row."""
        out = []
        if self._last_status_t is None or t_s - self._last_status_t >= self.cfg.status_interval_s - 1e-9:
            out.append(self.status(t_s))
        if rows:
            c = self.cfg
            lat, lon, h = enu_to_geodetic([r["x_m"] for r in rows], [r["y_m"] for r in rows], [r["z_m"] for r in rows],
                                          c.site_lat_deg, c.site_lon_deg, c.site_alt_m)
            for i, r in enumerate(rows):
                out.append(detection_report(r, (float(lat[i]), float(lon[i]), float(h[i])), c, self.node_id,
                                            self.when(r["t_s"]), self.next_report_id(r["t_s"]), self.object_id(r["track"])))
        return out


# -- framing ----------------------------------------------------------------------------------------

def frame(msg: Message) -> bytes:
    """``uint32 little-endian length | serialised message`` (the SAPIENT TCP framing)."""
    data = msg.SerializeToString()
    return LEN.pack(len(data)) + data


def parse(data: bytes) -> SapientMessage:
    """A SapientMessage from its serialised bytes; SapientError if they are not one."""
    msg = SapientMessage()
    try:
        msg.ParseFromString(bytes(data))
    except DecodeError as exc:
        raise SapientError(f"not a SapientMessage ({exc})") from None
    return msg


def split_frames(data: bytes) -> Iterator[bytes]:
    """The payloads of a concatenation of frames (an exported file); SapientError on a torn one."""
    off = 0
    while off < len(data):
        if off + 4 > len(data):
            raise SapientError(f"torn length prefix at byte {off}")
        (n,) = LEN.unpack_from(data, off)
        if n > MAX_FRAME_BYTES or off + 4 + n > len(data):
            raise SapientError(f"frame at byte {off} declares {n} bytes; {len(data) - off - 4} remain")
        yield data[off + 4:off + 4 + n]
        off += 4 + n


def recv_exact(sock: socket.socket, n: int) -> bytes | None:
    """``n`` bytes, or None at a clean end of stream before the first byte; ConnectionError mid-way."""
    buf = bytearray()
    while len(buf) < n:
        chunk = sock.recv(n - len(buf))
        if not chunk:
            if not buf:
                return None
            raise ConnectionError(f"stream ended {len(buf)} bytes into a {n}-byte read")
        buf += chunk
    return bytes(buf)


def recv_frame(sock: socket.socket) -> bytes | None:
    """One frame's payload (None at a clean end of stream); SapientError for an absurd length."""
    head = recv_exact(sock, 4)
    if head is None:
        return None
    (n,) = LEN.unpack(head)
    if n > MAX_FRAME_BYTES:
        raise SapientError(f"frame length {n} exceeds {MAX_FRAME_BYTES} bytes: not a SAPIENT stream")
    data = recv_exact(sock, n)
    if data is None and n:
        raise ConnectionError("stream ended after a length prefix")
    return data or b""


# -- validation (the schema's own is_mandatory / is_ulid / is_uuid options) -----------------------

def validate(msg: Message, path: str = "") -> list[str]:
    """Problems of ``msg`` against the BSI Flex 335 v2.0 field options carried by the schema:
    mandatory fields and oneofs present, ULID / UUID fields well formed. Empty when valid."""
    problems: list[str] = []
    d = msg.DESCRIPTOR
    for o in d.oneofs:
        if o.name.startswith("_"):  # proto3 'optional' presence, not a oneof of the standard
            continue
        if o.GetOptions().Extensions[po.oneof_options].is_mandatory and msg.WhichOneof(o.name) is None:
            problems.append(f"{path}{o.name}: mandatory oneof not set")
    for f in d.fields:
        opt = f.GetOptions().Extensions[po.field_options]
        name = f"{path}{f.name}"
        repeated = f.is_repeated if hasattr(type(f), "is_repeated") else f.label == f.LABEL_REPEATED
        if repeated:
            present = len(getattr(msg, f.name)) > 0
        elif f.has_presence:
            present = msg.HasField(f.name)
        else:
            present = getattr(msg, f.name) != f.default_value
        if opt.is_mandatory and not present:
            problems.append(f"{name}: mandatory field missing")
        if not present:
            continue
        values = list(getattr(msg, f.name)) if repeated else [getattr(msg, f.name)]
        for j, v in enumerate(values):
            where = f"{name}.{j}" if repeated else name
            if opt.is_ulid:
                try:
                    ulid_fields(v)
                except ValueError as exc:
                    problems.append(f"{where}: {exc}")
            if opt.is_uuid:
                try:
                    uuid.UUID(v)
                except ValueError:
                    problems.append(f"{where}: {v!r} is not a UUID")
            if f.type == f.TYPE_MESSAGE and not f.message_type.GetOptions().map_entry:
                problems.extend(validate(v, where + "."))
    return problems


# -- sinks ------------------------------------------------------------------------------------------

def encode_tracks(tracks, cfg, run_id: str = "") -> bytes:
    """A whole ``tracks`` table -> the framed stream an ASM would send: Registration, then per CPI
    (CPI order) a StatusReport when due and a DetectionReport per row, then a GOODBYE status."""
    enc = SapientEncoder(cfg, run_id)
    t0 = float(tracks["t_s"].min()) if len(tracks) else 0.0
    out = [frame(enc.registration(t0))]
    t = tracks.sort_values(["cpi", "track"], kind="stable")
    t_end = t0
    for cpi, g in t.groupby("cpi", sort=True):
        rows = g.to_dict("records")
        t_end = float(rows[0]["t_s"])
        out.extend(frame(m) for m in enc.messages(int(cpi), t_end, rows))
    out.append(frame(enc.status(t_end, st_pb.StatusReport.SYSTEM_GOODBYE)))
    return b"".join(out)


class SapientTcpSink:
    """``sapient://HOST:PORT``: a TCP client ASM. Connects once (no reconnection: a lost C2 link
    ends the sink with an error), registers and waits for the RegistrationAck, then sends each
    CPI's messages; ``close`` says GOODBYE."""

    def __init__(self, url: str, host: str, port: int, cfg, run_id: str = "", timeout_s: float = 10.0):
        self.url = url
        self.enc = SapientEncoder(cfg, run_id)
        self.sock = socket.create_connection((host, port), timeout=timeout_s)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.t_s = 0.0
        try:
            self.sock.sendall(frame(self.enc.registration(0.0)))
            deadline = time.monotonic() + timeout_s
            while True:
                data = recv_frame(self.sock)
                if data is None:
                    raise ConnectionError(f"{url}: the C2 node closed the connection before a RegistrationAck")
                msg = parse(data)
                if msg.WhichOneof("content") == "registration_ack":
                    break
                if time.monotonic() > deadline:
                    raise TimeoutError(f"{url}: no RegistrationAck within {timeout_s:g} s")
            if not msg.registration_ack.acceptance:
                raise ConnectionError(f"{url}: registration refused: {'; '.join(msg.registration_ack.ack_response_reason)}")
            self.sock.settimeout(None)
        except BaseException:
            self.sock.close()
            raise
        self.sent = 1

    def send_cpi(self, cpi: int, t_s: float, rows: Sequence[dict]) -> None:
        self.t_s = float(t_s)
        msgs = self.enc.messages(cpi, t_s, list(rows))
        self.sock.sendall(b"".join(frame(m) for m in msgs))
        self.sent += len(msgs)

    def close(self) -> None:
        try:
            self.sock.sendall(frame(self.enc.status(self.t_s, st_pb.StatusReport.SYSTEM_GOODBYE)))
        except OSError:
            pass
        finally:
            self.sock.close()


def error_message(node_id: str, packet: bytes, reasons: Sequence[str]) -> SapientMessage:
    """A SAPIENT Error message quoting (the start of) the offending packet."""
    return envelope(node_id, datetime.now(timezone.utc), error=err_pb.Error(packet=bytes(packet[:1024]),
                                                                           error_message=list(reasons)))


def registration_ack(node_id: str, destination_id: str, accepted: bool, reasons: Sequence[str] = ()) -> SapientMessage:
    """The C2 node's answer to a Registration (BSI Flex 335 v2.0 registration handshake)."""
    msg = envelope(node_id, datetime.now(timezone.utc),
                   registration_ack=ack_pb.RegistrationAck(acceptance=accepted, ack_response_reason=list(reasons)))
    msg.destination_id = destination_id
    return msg

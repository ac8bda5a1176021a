"""ASTERIX Category 062 (SDPS System Track Data) encoder for the tracker's rows.

Written from EUROCONTROL-SPEC-0149-9, *EUROCONTROL Specification for Surveillance Data Exchange
- ASTERIX Part 9: Category 062, SDPS Track Messages*, **edition 1.18** (the edition the tests decode
with, ``asterix.generated.Cat_062_1_18`` of libasterix; the items used here are unchanged in
1.19-1.21). Structure (Part 1, sec. 4): a data block is ``CAT (1 octet) | LEN (2 octets, the
whole block) | record ...``; a record is its FSPEC followed by the items whose FSPEC bit is set,
in User Application Profile (UAP) order. FSPEC octets carry 7 FRN bits each (bit 8 = lowest FRN)
and an FX bit (bit 1) that is set when another FSPEC octet follows.

Items written (one record per track update; clause numbers of the CAT062 specification):

====== ============================================== =====================================
item   what                                           from
====== ============================================== =====================================
010    Data Source Identifier SAC/SIC                 ``C2Config.sac``/``sic``
015    Service Identification                         ``C2Config.service_id``
070    Time of Track Information, 1/128 s             ``epoch_utc`` time of day + ``t_s``
105    Calculated Position WGS-84, 180/2^25 deg       ENU -> geodetic (:mod:`.geodesy`)
100    Calculated Track Position Cartesian, 0.5 m     ENU x/y relative to the site (the SRP)
185    Calculated Track Velocity Cartesian, 0.25 m/s  vx, vy
040    Track Number                                   track id mod 2^16
080    Track Status (5 octets)                        status, dimension, first/last update
200    Mode of Movement                               velocity change between updates, v_z
130    Calculated Track Geometric Altitude, 6.25 ft   ellipsoidal height of the track
500    Estimated Accuracies (APC, COV, APW, AGA, ATV) the track covariance
====== ============================================== =====================================

I062/100 is strictly a position in the SDPS's system plane (a stereographic projection about
the system reference point); here the system reference point is the site and the plane its ENU
tangent plane, which within the sensor's ~km coverage differ by far less than the 0.5 m LSB.
Sizes use two's complement big-endian fields as the specification's item layouts state.
"""

from __future__ import annotations

import math
import struct
from typing import Iterable, Mapping, Sequence

import numpy as np

from .geodesy import enu_to_geodetic, radii_m

CATEGORY = 62
EDITION = (1, 18)

# UAP of CAT062 ed. 1.18 (sec. 5.3, Table 2): FRN 1..35 -> item; None = spare FRN.
UAP: tuple[str | None, ...] = (
    "010", None, "015", "070", "105", "100", "185",
    "210", "060", "245", "380", "040", "080", "290",
    "200", "295", "136", "130", "135", "220", "390",
    "270", "300", "110", "120", "510", "500", "340",
    None, None, None, None, None, "RE", "SP",
)
FRN = {name: j + 1 for j, name in enumerate(UAP) if name is not None}

TOD_LSB_S = 1.0 / 128.0                   # I062/070
WGS_LSB_DEG = 180.0 / 2 ** 25             # I062/105, I062/500 APW
XY_LSB_M = 0.5                            # I062/100, I062/500 APC and COV
V_LSB_MPS = 0.25                          # I062/185, I062/500 ATV
ALT_LSB_FT = 6.25                         # I062/130, I062/500 AGA
FT_M = 0.3048
DAY_S = 86400.0

# I062/080 SRC (source of the calculated altitude, I062/130): a 3-D track's height is estimated
# from the measured elevation ("3D radar"); a 2-D track publishes its height prior ("default height")
SRC_3D_RADAR, SRC_DEFAULT_HEIGHT = 2, 6
SDS_NON_COOPERATIVE = 2                   # I062/080 SDS: a passive radar sees non-cooperative targets
# I062/200: below this ground speed the course (heading) is not defined, so neither is a turn
MIN_COURSE_SPEED_MPS = 0.5
UNDETERMINED = 3


class AsterixError(ValueError):
    """A track value that does not fit its CAT062 item (named in the message)."""


def _signed(value: float, lsb: float, bits: int, item: str) -> int:
    raw = int(round(value / lsb))
    lim = 1 << (bits - 1)
    if not -lim <= raw < lim:
        raise AsterixError(f"I062/{item}: {value!r} outside the item's range "
                           f"[{-lim * lsb:g}, {(lim - 1) * lsb:g}]")
    return raw & ((1 << bits) - 1)


def _unsigned_sat(value: float, lsb: float, bits: int) -> int:
    """Accuracies saturate at the field's largest value (a larger sigma is still 'at least this')."""
    if not math.isfinite(value):
        return (1 << bits) - 1
    return min(max(int(round(value / lsb)), 0), (1 << bits) - 1)


def fspec(frns: Iterable[int]) -> bytes:
    """FSPEC of the set FRNs (Part 1 sec. 4.3.3): 7 FRNs per octet, FX bit on all but the last."""
    frns = sorted(set(frns))
    if not frns:
        raise AsterixError("a record needs at least one item")
    n = (frns[-1] + 6) // 7
    out = bytearray(n)
    for f in frns:
        o, b = divmod(f - 1, 7)
        out[o] |= 0x80 >> b
    for o in range(n - 1):
        out[o] |= 0x01
    return bytes(out)


def record(items: Mapping[str, bytes]) -> bytes:
    """One record: FSPEC then the items' octets in UAP order (unknown item names raise)."""
    unknown = set(items) - set(FRN)
    if unknown:
        raise AsterixError(f"no CAT062 item {sorted(unknown)} in the ed. {EDITION[0]}.{EDITION[1]} UAP")
    order = sorted(items, key=FRN.__getitem__)
    return fspec(FRN[k] for k in order) + b"".join(items[k] for k in order)


def data_block(records: Sequence[bytes]) -> bytes:
    """``CAT | LEN | records`` (LEN counts the whole block, Part 1 sec. 4.3.1)."""
    n = 3 + sum(len(r) for r in records)
    if n > 0xFFFF:
        raise AsterixError(f"data block of {n} octets: LEN is 16 bits")
    return struct.pack(">BH", CATEGORY, n) + b"".join(records)


def blocks(records: Sequence[bytes], max_bytes: int) -> list[bytes]:
    """Pack records into as few data blocks of at most ``max_bytes`` as order allows."""
    out, cur, size = [], [], 3
    for r in records:
        if 3 + len(r) > max_bytes:
            raise AsterixError(f"one record of {len(r)} octets does not fit a {max_bytes}-octet data block")
        if size + len(r) > max_bytes:
            out.append(data_block(cur))
            cur, size = [], 3
        cur.append(r)
        size += len(r)
    if cur:
        out.append(data_block(cur))
    return out


# -- items ------------------------------------------------------------------------------------------

def i010(sac: int, sic: int) -> bytes:
    return bytes([sac, sic])


def i015(service_id: int) -> bytes:
    return bytes([service_id])


def i070(tod_s: float) -> bytes:
    """Time of day [s since UTC midnight], 24-bit unsigned, LSB 1/128 s (wraps at midnight)."""
    raw = int(round((tod_s % DAY_S) / TOD_LSB_S)) % int(DAY_S / TOD_LSB_S)
    return raw.to_bytes(3, "big")


def i105(lat_deg: float, lon_deg: float) -> bytes:
    """WGS-84 latitude, longitude: two 32-bit two's complement, LSB 180/2^25 deg; lon in [-180, 180)."""
    lon = (lon_deg + 180.0) % 360.0 - 180.0
    return (_signed(lat_deg, WGS_LSB_DEG, 32, "105").to_bytes(4, "big")
            + _signed(lon, WGS_LSB_DEG, 32, "105").to_bytes(4, "big"))


def i100(x_m: float, y_m: float) -> bytes:
    return _signed(x_m, XY_LSB_M, 24, "100").to_bytes(3, "big") + _signed(y_m, XY_LSB_M, 24, "100").to_bytes(3, "big")


def i185(vx_mps: float, vy_mps: float) -> bytes:
    return (_signed(vx_mps, V_LSB_MPS, 16, "185").to_bytes(2, "big")
            + _signed(vy_mps, V_LSB_MPS, 16, "185").to_bytes(2, "big"))


def i040(track: int) -> bytes:
    """Track number, 16 bits: ids beyond 65535 wrap (SDPS track numbers are recycled the same way)."""
    return (int(track) % 65536).to_bytes(2, "big")


def i080(status: str, three_d: bool, first: bool = False, last: bool = False) -> bytes:
    """Track Status, five octets (first part + 4 extensions, the fourth for CST, the fifth for SDS).

    Octet 1: MON=1 (monosensor: one ISAC receiver), SPI=0, MRH=1 (geometric altitude is the only
    one), SRC (3D radar / default height), CNF (0 confirmed, 1 tentative). Octet 2: SIM=0,
    TSE (last update of the track), TSB (first), FPC=AFF=STP=KOS=0. Octet 3: no Mode 4/5, no
    amalgamation. Octet 4: CST=1 and PSR=1 when coasting (no measurement this update: the
    track's only, primary-radar-like, sensor has not updated it). Octet 5: SDS = non-cooperative only.
    """
    if status not in ("tentative", "confirmed", "coasted"):
        raise AsterixError(f"I062/080: track status {status!r}; expected tentative, confirmed or coasted")
    src = SRC_3D_RADAR if three_d else SRC_DEFAULT_HEIGHT
    cnf = 1 if status == "tentative" else 0
    cst = 1 if status == "coasted" else 0
    o1 = (1 << 7) | (0 << 6) | (1 << 5) | (src << 2) | (cnf << 1) | 1
    o2 = (int(last) << 6) | (int(first) << 5) | 1
    o3 = 1
    o4 = (cst << 7) | (cst << 6) | 1
    o5 = SDS_NON_COOPERATIVE << 6
    return bytes([o1, o2, o3, o4, o5])


def i200(trans: int, long: int, vert: int, adf: int = 0) -> bytes:
    """Mode of Movement: TRANS(2) LONG(2) VERT(2) ADF(1) spare(1)."""
    return bytes([(trans << 6) | (long << 4) | (vert << 2) | (adf << 1)])


def i130(h_m: float) -> bytes:
    """Geometric altitude above the WGS-84 ellipsoid, 16-bit two's complement, LSB 6.25 ft."""
    return _signed(h_m / FT_M, ALT_LSB_FT, 16, "130").to_bytes(2, "big")


def i500(sx_m: float, sy_m: float, cxy_m2: float, slat_deg: float, slon_deg: float, sh_m: float | None,
         svx_mps: float, svy_mps: float) -> bytes:
    """Estimated Accuracies: APC (sigma x, y; 0.5 m), COV (sign(cxy) sqrt|cxy|; 0.5 m), APW (sigma
    lat, lon; 180/2^25 deg), AGA (sigma h; 6.25 ft; 3-D tracks only), ATV (sigma vx, vy; 0.25 m/s).
    Primary subfield bits: APC COV APW AGA ABA ATV AA FX."""
    bits = 0x80 | 0x40 | 0x20 | (0x10 if sh_m is not None else 0) | 0x04
    out = bytearray([bits])
    out += _unsigned_sat(sx_m, XY_LSB_M, 16).to_bytes(2, "big") + _unsigned_sat(sy_m, XY_LSB_M, 16).to_bytes(2, "big")
    c = math.copysign(math.sqrt(abs(cxy_m2)), cxy_m2) if math.isfinite(cxy_m2) else 0.0
    raw = min(max(int(round(c / XY_LSB_M)), -32768), 32767)
    out += (raw & 0xFFFF).to_bytes(2, "big")
    out += _unsigned_sat(slat_deg, WGS_LSB_DEG, 16).to_bytes(2, "big") + _unsigned_sat(slon_deg, WGS_LSB_DEG, 16).to_bytes(2, "big")
    if sh_m is not None:
        out += _unsigned_sat(sh_m / FT_M, ALT_LSB_FT, 8).to_bytes(1, "big")
    out += bytes([_unsigned_sat(svx_mps, V_LSB_MPS, 8), _unsigned_sat(svy_mps, V_LSB_MPS, 8)])
    return bytes(out)


# -- track rows -> records --------------------------------------------------------------------------

def covariance(row: Mapping) -> np.ndarray:
    """The row's ``cov`` as an n x n matrix (n = 4: [x, y, vx, vy]; n = 6: [x, y, vx, vy, z, vz])."""
    c = np.asarray(row["cov"], float)
    n = int(round(math.sqrt(c.size)))
    if n * n != c.size or n not in (4, 6):
        raise AsterixError(f"track {row.get('track')}: cov has {c.size} values; expected 16 (2-D) or 36 (3-D)")
    return c.reshape(n, n)


class Cat062Encoder:
    """Track rows -> CAT062 records and data blocks, keeping per-track state between updates.

    The state is what I062/200 and I062/080 TSB need from earlier updates: each track's last
    (t_s, vx, vy). Feed the rows in time order (the live xApp does, CPI by CPI).
    """

    def __init__(self, cfg):
        self.cfg = cfg
        self._prev: dict[int, tuple[float, float, float]] = {}

    def mode_of_movement(self, track: int, t_s: float, vx: float, vy: float, vz: float, three_d: bool) -> tuple[int, int, int]:
        """(TRANS, LONG, VERT) codes; updates the track's state."""
        c = self.cfg
        prev = self._prev.get(track)
        self._prev[track] = (t_s, vx, vy)
        vert = UNDETERMINED if not three_d else (0 if abs(vz) < c.level_rate_mps else (1 if vz > 0 else 2))
        if prev is None or t_s <= prev[0]:
            return UNDETERMINED, UNDETERMINED, vert
        dt = t_s - prev[0]
        s0, s1 = math.hypot(prev[1], prev[2]), math.hypot(vx, vy)
        acc = (s1 - s0) / dt
        long = 0 if abs(acc) < c.accel_mps2 else (1 if acc > 0 else 2)
        if min(s0, s1) < MIN_COURSE_SPEED_MPS:
            trans = UNDETERMINED
        else:
            # course clockwise from north; increasing course = right turn
            dh = math.degrees(math.atan2(vx, vy) - math.atan2(prev[1], prev[2]))
            rate = ((dh + 180.0) % 360.0 - 180.0) / dt
            trans = 0 if abs(rate) < c.turn_rate_dps else (1 if rate > 0 else 2)
        return trans, long, vert

    def records(self, rows: Sequence[Mapping], last: Sequence[bool] | None = None) -> list[bytes]:
        """One record per row (a dict with the :data:`~isac_cli.tracking.types.TRACK_COLUMNS`);
        ``last[i]`` marks the track's last update (I062/080 TSE)."""
        if not len(rows):
            return []
        c = self.cfg
        x = np.array([r["x_m"] for r in rows], float)
        y = np.array([r["y_m"] for r in rows], float)
        z = np.array([r["z_m"] for r in rows], float)
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y)) and np.all(np.isfinite(z))):
            raise AsterixError("a track row has a non-finite position")
        lat, lon, h = enu_to_geodetic(x, y, z, c.site_lat_deg, c.site_lon_deg, c.site_alt_m)
        m_r, n_r = radii_m(lat)
        out = []
        for i, r in enumerate(rows):
            P = covariance(r)
            three_d = P.shape[0] == 6
            tid, t_s = int(r["track"]), float(r["t_s"])
            vx, vy, vz = float(r["vx_mps"]), float(r["vy_mps"]), float(r["vz_mps"])
            first = tid not in self._prev
            mom = self.mode_of_movement(tid, t_s, vx, vy, vz, three_d)
            sx, sy = math.sqrt(max(P[0, 0], 0.0)), math.sqrt(max(P[1, 1], 0.0))
            # sigmas along the site's north/east axes as angles at the target's latitude
            slat = math.degrees(sy / (m_r[i] + h[i]))
            slon = math.degrees(sx / ((n_r[i] + h[i]) * math.cos(math.radians(lat[i]))))
            sh = math.sqrt(max(P[4, 4], 0.0)) if three_d else None
            items = {
                "010": i010(c.sac, c.sic),
                "015": i015(c.service_id),
                "070": i070(c.epoch_tod_s + t_s),
                "105": i105(float(lat[i]), float(lon[i])),
                "100": i100(float(x[i]), float(y[i])),
                "185": i185(vx, vy),
                "040": i040(tid),
                "080": i080(str(r["status"]), three_d, first, bool(last[i]) if last is not None else False),
                "200": i200(*mom),
                "130": i130(float(h[i])),
                "500": i500(sx, sy, float(P[0, 1]), slat, slon, sh, math.sqrt(max(P[2, 2], 0.0)),
                            math.sqrt(max(P[3, 3], 0.0))),
            }
            out.append(record(items))
        return out

    def blocks(self, rows: Sequence[Mapping], last: Sequence[bool] | None = None) -> list[bytes]:
        """The rows' records in data blocks of at most ``max_block_bytes``."""
        return blocks(self.records(rows, last), self.cfg.max_block_bytes)


def encode_tracks(tracks, cfg) -> bytes:
    """A whole ``tracks`` table -> concatenated CAT062 data blocks, one per CPI (more when a CPI's
    records exceed ``max_block_bytes``), in CPI order; each track's last row carries TSE."""
    if not len(tracks):
        return b""
    t = tracks.sort_values(["cpi", "track"], kind="stable").reset_index(drop=True)
    last = ~t.duplicated("track", keep="last")
    enc = Cat062Encoder(cfg)
    out = []
    for _, g in t.groupby("cpi", sort=True):
        out.extend(enc.blocks(g.to_dict("records"), last.loc[g.index].tolist()))
    return b"".join(out)

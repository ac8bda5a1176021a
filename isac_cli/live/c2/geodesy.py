"""WGS-84 geodesy for the C2 output: site ENU <-> ECEF <-> geodetic, exact and vectorised.

The tracker's frame is the local East-North-Up tangent plane at the site (metres). A C2 consumer
wants WGS-84 latitude, longitude and ellipsoidal height, so every position goes
ENU -> ECEF (a rotation and the site's ECEF offset) -> geodetic (Heikkinen's closed form, exact
to the floating-point round-off; no flat-earth approximation, which at 10 km is already ~8 m off
in height).

Constants: WGS-84 defining parameters a = 6 378 137 m, 1/f = 298.257 223 563 (NIMA TR8350.2,
3rd ed., Table 3.1).
"""

from __future__ import annotations

import numpy as np

A_M = 6378137.0
F = 1.0 / 298.257223563
B_M = A_M * (1.0 - F)
E2 = F * (2.0 - F)              # first eccentricity squared
EP2 = E2 / (1.0 - E2)           # second eccentricity squared


def _check_lat(lat_deg) -> np.ndarray:
    lat = np.asarray(lat_deg, float)
    if not np.all(np.isfinite(lat)) or np.any(np.abs(lat) > 90.0):
        raise ValueError(f"latitude must be finite and within [-90, 90] deg; got {lat_deg!r}")
    return lat


def geodetic_to_ecef(lat_deg, lon_deg, h_m) -> np.ndarray:
    """WGS-84 geodetic -> ECEF [m], shape ``broadcast(...) + (3,)``.

    ``X = (N + h) cos(phi) cos(lam)``, ``Y = (N + h) cos(phi) sin(lam)``, ``Z = (N (1 - e^2) + h) sin(phi)``
    with the prime-vertical radius ``N = a / sqrt(1 - e^2 sin^2 phi)`` (TR8350.2 eq. 4-14).
    """
    phi = np.radians(_check_lat(lat_deg))
    lam = np.radians(np.asarray(lon_deg, float))
    h = np.asarray(h_m, float)
    sp, cp = np.sin(phi), np.cos(phi)
    n = A_M / np.sqrt(1.0 - E2 * sp * sp)
    return np.stack(np.broadcast_arrays((n + h) * cp * np.cos(lam), (n + h) * cp * np.sin(lam),
                                        (n * (1.0 - E2) + h) * sp), axis=-1)


def ecef_to_geodetic(xyz_m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ECEF [m] ``(..., 3)`` -> WGS-84 ``(lat_deg, lon_deg, h_m)``.

    Heikkinen's closed form (M. Heikkinen, "Geschlossene Formeln zur Berechnung raeumlicher
    geodaetischer Koordinaten aus rechtwinkligen Koordinaten", Z. Vermess. 107, 1982; as given in
    J. Zhu, IEEE Trans. AES 30(3), 1994): exact, no iteration, valid everywhere except within
    ~43 km of the Earth's centre (not a place a track is).
    """
    xyz = np.asarray(xyz_m, float)
    if xyz.shape[-1:] != (3,):
        raise ValueError(f"ECEF coordinates need a last axis of 3; got shape {xyz.shape}")
    x, y, z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    r2 = x * x + y * y
    r = np.sqrt(r2)
    if np.any(np.hypot(r, z) < 50e3):
        raise ValueError("ECEF point within 50 km of the Earth's centre: not a position on or above the Earth")
    z2 = z * z
    ff = 54.0 * B_M * B_M * z2
    g = r2 + (1.0 - E2) * z2 - E2 * (A_M * A_M - B_M * B_M)
    c = E2 * E2 * ff * r2 / (g * g * g)
    s = np.cbrt(1.0 + c + np.sqrt(c * c + 2.0 * c))
    k = s + 1.0 + 1.0 / s
    p = ff / (3.0 * k * k * g * g)
    q = np.sqrt(1.0 + 2.0 * E2 * E2 * p)
    r0 = -(p * E2 * r) / (1.0 + q) + np.sqrt(np.maximum(
        0.5 * A_M * A_M * (1.0 + 1.0 / q) - p * (1.0 - E2) * z2 / (q * (1.0 + q)) - 0.5 * p * r2, 0.0))
    u = np.sqrt((r - E2 * r0) ** 2 + z2)
    v = np.sqrt((r - E2 * r0) ** 2 + (1.0 - E2) * z2)
    z0 = B_M * B_M * z / (A_M * v)
    h = u * (1.0 - B_M * B_M / (A_M * v))
    lat = np.degrees(np.arctan2(z + EP2 * z0, r))
    lon = np.degrees(np.arctan2(y, x))
    return lat, lon, h


def _enu_rotation(lat_deg: float, lon_deg: float) -> np.ndarray:
    """Rows: the site's east, north and up unit vectors in ECEF."""
    phi, lam = np.radians(lat_deg), np.radians(lon_deg)
    sp, cp, sl, cl = np.sin(phi), np.cos(phi), np.sin(lam), np.cos(lam)
    return np.array([[-sl, cl, 0.0], [-sp * cl, -sp * sl, cp], [cp * cl, cp * sl, sp]])


def enu_to_ecef(enu_m, site_lat_deg: float, site_lon_deg: float, site_h_m: float) -> np.ndarray:
    """Site ENU [m] ``(..., 3)`` -> ECEF [m]: ``ECEF = ECEF(site) + R^T enu``."""
    enu = np.asarray(enu_m, float)
    if enu.shape[-1:] != (3,):
        raise ValueError(f"ENU coordinates need a last axis of 3; got shape {enu.shape}")
    o = geodetic_to_ecef(site_lat_deg, site_lon_deg, site_h_m)
    return o + enu @ _enu_rotation(site_lat_deg, site_lon_deg)


def ecef_to_enu(xyz_m, site_lat_deg: float, site_lon_deg: float, site_h_m: float) -> np.ndarray:
    """ECEF [m] ``(..., 3)`` -> site ENU [m] (the inverse of :func:`enu_to_ecef`)."""
    o = geodetic_to_ecef(site_lat_deg, site_lon_deg, site_h_m)
    return (np.asarray(xyz_m, float) - o) @ _enu_rotation(site_lat_deg, site_lon_deg).T


def enu_to_geodetic(x_m, y_m, z_m, site_lat_deg: float, site_lon_deg: float,
                    site_h_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Site ENU [m] -> WGS-84 ``(lat_deg, lon_deg, h_m)`` (h above the ellipsoid), vectorised."""
    enu = np.stack(np.broadcast_arrays(np.asarray(x_m, float), np.asarray(y_m, float), np.asarray(z_m, float)), -1)
    return ecef_to_geodetic(enu_to_ecef(enu, site_lat_deg, site_lon_deg, site_h_m))


def geodetic_to_enu(lat_deg, lon_deg, h_m, site_lat_deg: float, site_lon_deg: float, site_h_m: float) -> np.ndarray:
    """WGS-84 geodetic -> site ENU [m] ``(..., 3)``."""
    return ecef_to_enu(geodetic_to_ecef(lat_deg, lon_deg, h_m), site_lat_deg, site_lon_deg, site_h_m)


def radii_m(lat_deg) -> tuple[np.ndarray, np.ndarray]:
    """Meridian ``M`` and prime-vertical ``N`` radii of curvature [m] at ``lat_deg``: a north
    displacement dn is ``dn / (M + h)`` rad of latitude, an east one ``de / ((N + h) cos phi)`` of longitude."""
    sp = np.sin(np.radians(_check_lat(lat_deg)))
    w = np.sqrt(1.0 - E2 * sp * sp)
    return A_M * (1.0 - E2) / w ** 3, A_M / w

"""Bistatic observables in the ENU frame.

All functions broadcast over leading axes: positions are ``[..., 3]`` arrays in metres,
velocities ``[..., 3]`` in m/s. Angles are returned in radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _norm(v: np.ndarray) -> np.ndarray:
    return np.linalg.norm(v, axis=-1)


def baseline(p_gnb: np.ndarray, p_ue: np.ndarray) -> np.ndarray:
    """Baseline ``L = |p_G - p_U|`` [m] (paper eq. excess)."""
    return _norm(np.asarray(p_gnb, float) - np.asarray(p_ue, float))


def bistatic_range(p_tgt, p_gnb, p_ue) -> np.ndarray:
    """Total echo path ``R_bi = |p_T - p_G| + |p_T - p_U|`` [m] (paper eq. rbi)."""
    p_tgt = np.asarray(p_tgt, float)
    return _norm(p_tgt - p_gnb) + _norm(p_tgt - p_ue)


def excess_range(p_tgt, p_gnb, p_ue) -> np.ndarray:
    """Excess bistatic range ``dR = R_T + R_R - L`` [m], what the gNB measures."""
    return bistatic_range(p_tgt, p_gnb, p_ue) - baseline(p_gnb, p_ue)


def range_rate(p_tgt, v_tgt, p_gnb, p_ue) -> np.ndarray:
    """Radar-sign bistatic range rate ``v_bi = -v . (u_G + u_U)`` [m/s], positive closing.

    ``u_G`` and ``u_U`` are unit vectors from the gNB and UE towards the target
    (paper eq. vbi). Doppler is ``f_D = v_bi / lambda``.
    """
    p_tgt = np.asarray(p_tgt, float)
    d_g = p_tgt - p_gnb
    d_u = p_tgt - p_ue
    u = d_g / _norm(d_g)[..., None] + d_u / _norm(d_u)[..., None]
    return -np.sum(np.asarray(v_tgt, float) * u, axis=-1)


def azimuth(p_tgt, p_ref, yaw_rad: float = 0.0) -> np.ndarray:
    """Azimuth ``atan2(dy, dx)`` at the array phase centre, from +x towards +y [rad]; with a
    boresight yaw, in the array's own frame: ``atan2(dy, dx) - yaw`` wrapped to (-pi, pi]."""
    d = np.asarray(p_tgt, float) - p_ref
    az = np.arctan2(d[..., 1], d[..., 0])
    if yaw_rad == 0.0:
        return az
    return np.angle(np.exp(1j * (az - yaw_rad)))


def elevation(p_tgt, p_ref) -> np.ndarray:
    """Elevation ``atan2(dz, hypot(dx, dy))`` at the array phase centre [rad]."""
    d = np.asarray(p_tgt, float) - p_ref
    return np.arctan2(d[..., 2], np.hypot(d[..., 0], d[..., 1]))


def bistatic_angle(p_tgt, p_gnb, p_ue) -> np.ndarray:
    """Bistatic angle ``beta`` subtended at the target between u_G and u_U [rad]."""
    p_tgt = np.asarray(p_tgt, float)
    d_g = p_gnb - p_tgt
    d_u = p_ue - p_tgt
    c = np.sum(d_g * d_u, axis=-1) / (_norm(d_g) * _norm(d_u))
    return np.arccos(np.clip(c, -1.0, 1.0))


@dataclass(frozen=True)
class BistaticPair:
    """One transmitter (UE) and the shared gNB receiver.

    Attributes
    ----------
    p_gnb_m, p_ue_m : array [3]
        Array phase centre of the gNB and UE antenna position [m].
    yaw_rad : float
        The gNB's boresight azimuth [rad]: azimuth is reported in its array frame.
    """

    p_gnb_m: np.ndarray
    p_ue_m: np.ndarray
    yaw_rad: float = 0.0

    @property
    def baseline_m(self) -> float:
        return float(baseline(self.p_gnb_m, self.p_ue_m))

    def observables(self, p_tgt, v_tgt) -> dict[str, np.ndarray]:
        """Excess range [m], range rate [m/s], azimuth/elevation/bistatic angle [rad]."""
        return {
            "excess_range_m": excess_range(p_tgt, self.p_gnb_m, self.p_ue_m),
            "range_rate_mps": range_rate(p_tgt, v_tgt, self.p_gnb_m, self.p_ue_m),
            "azimuth_rad": azimuth(p_tgt, self.p_gnb_m, self.yaw_rad),
            "elevation_rad": elevation(p_tgt, self.p_gnb_m),
            "bistatic_angle_rad": bistatic_angle(p_tgt, self.p_gnb_m, self.p_ue_m),
        }

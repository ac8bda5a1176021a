"""Angle of arrival from one range-Doppler cell across receive elements (paper Sec. AoA).

ULA along +y with spacing d: ``a_p = s exp(j 2 pi d/lambda p u_y)``, ``u_y = sin(az) cos(el)``;
the interferometric estimator (eq. aoa) returns ``asin(arg(sum a_{p+1} a_p^*) / (2 pi d/lambda))``,
the cone angle, which equals the azimuth only at zero elevation. A planar array with rows along
+z adds ``u_z = sin(el)`` from the row-to-row phase step; the separable dual phase-ramp estimator
returns ``el = asin(u_z)`` and ``az = asin(u_y / cos(el))``.
"""

from __future__ import annotations

import numpy as np


def interferometric_ula(a: np.ndarray, spacing_wavelengths: float = 0.5) -> np.ndarray:
    """Bearing [rad] from cells ``a : complex [..., element]`` of a ULA (eq. aoa)."""
    z = np.sum(a[..., 1:] * np.conj(a[..., :-1]), axis=-1)
    s = np.angle(z) / (2 * np.pi * spacing_wavelengths)
    return np.arcsin(np.clip(s, -1.0, 1.0))


def dual_phase_ramp_upa(a: np.ndarray, num_rows: int, num_cols: int,
                        spacing_wavelengths: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Azimuth and elevation [rad] from a UPA's cells ``a : complex [..., row * num_cols + col]``.

    With one row the elevation is NaN and the azimuth is exactly :func:`interferometric_ula`.
    """
    g = a.reshape(*a.shape[:-1], num_rows, num_cols)
    k = 2 * np.pi * spacing_wavelengths
    zy = np.sum(g[..., :, 1:] * np.conj(g[..., :, :-1]), axis=(-2, -1))
    u_y = np.angle(zy) / k
    if num_rows == 1:
        return np.arcsin(np.clip(u_y, -1, 1)), np.full(np.shape(u_y), np.nan)
    zz = np.sum(g[..., 1:, :] * np.conj(g[..., :-1, :]), axis=(-2, -1))
    el = np.arcsin(np.clip(np.angle(zz) / k, -1, 1))
    az = np.arcsin(np.clip(u_y / np.cos(el), -1, 1))
    return az, el

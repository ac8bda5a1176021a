"""Link budget: free-space loss, thermal noise and the bistatic radar equation.

All powers in dBm, gains in dB(i), RCS in dBsm, distances in metres, frequency in Hz.
"""

from __future__ import annotations

import numpy as np

from ..constants import KT0_DBM_PER_HZ, SPEED_OF_LIGHT


def wavelength_m(freq_hz: float) -> float:
    return SPEED_OF_LIGHT / freq_hz


def fspl_db(distance_m, freq_hz: float) -> np.ndarray:
    """Free-space path loss ``20 log10(4 pi d / lambda)`` [dB]."""
    return 20 * np.log10(4 * np.pi * np.asarray(distance_m, float) / wavelength_m(freq_hz))


def thermal_noise_dbm(bandwidth_hz: float, noise_figure_db: float) -> float:
    """Thermal noise ``k T0 B F`` [dBm]: -174 dBm/Hz + 10 log10 B + NF."""
    return KT0_DBM_PER_HZ + 10 * np.log10(bandwidth_hz) + noise_figure_db


def direct_power_dbm(tx_power_dbm: float, distance_m, freq_hz: float, gt_db=0.0, gr_db=0.0):
    """Friis received power [dBm]."""
    return tx_power_dbm + gt_db + gr_db - fspl_db(distance_m, freq_hz)


def bistatic_echo_power_dbm(tx_power_dbm, rcs_dbsm, r_tx_m, r_rx_m, freq_hz, gt_db=0.0, gr_db=0.0):
    """Bistatic radar equation ``Pr = Pt Gt Gr lambda^2 sigma / ((4 pi)^3 R_T^2 R_R^2)`` [dBm]."""
    lam = wavelength_m(freq_hz)
    return (
        tx_power_dbm + gt_db + gr_db + 20 * np.log10(lam) + rcs_dbsm
        - 30 * np.log10(4 * np.pi) - 20 * np.log10(np.asarray(r_tx_m) * np.asarray(r_rx_m))
    )


def rcs_for_echo_power_dbsm(echo_power_dbm, tx_power_dbm, r_tx_m, r_rx_m, freq_hz, gt_db=0.0, gr_db=0.0):
    """Inverse of :func:`bistatic_echo_power_dbm`: the RCS [dBsm] that yields ``echo_power_dbm``."""
    zero = bistatic_echo_power_dbm(tx_power_dbm, 0.0, r_tx_m, r_rx_m, freq_hz, gt_db, gr_db)
    return np.asarray(echo_power_dbm) - zero


def echo_amplitude(rcs_m2, r_tx_m, r_rx_m, freq_hz: float) -> np.ndarray:
    """Linear amplitude gain of a point-scatterer echo, ``lambda sqrt(sigma) / ((4 pi)^1.5 R_T R_R)``."""
    lam = wavelength_m(freq_hz)
    return lam * np.sqrt(rcs_m2) / ((4 * np.pi) ** 1.5 * np.asarray(r_tx_m) * np.asarray(r_rx_m))


def sphere_rcs_m2(radius_m: float, scattering_coefficient: float = 1.0) -> float:
    """Optical-region sphere RCS ``pi r^2`` scaled by the diffuse albedo ``S^2`` [m^2]."""
    return float(np.pi * radius_m**2 * scattering_coefficient**2)

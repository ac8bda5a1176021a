"""Offline harness: the tracker fed with measurements generated from truth (ideal channel)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..geometry import azimuth, elevation, excess_range, range_rate
from ..phy.pipeline import DETECTION_COLUMNS


def cv_truth(p0, v0, num_steps: int, dt: float, sigma_a: float = 0.0, rng=None):
    """Constant-velocity truth, optionally driven by white acceleration noise (the filter's model).

    Returns positions and velocities ``[num_steps, 3]``; the acceleration is held over each
    interval, which is exactly the discrete white-noise-acceleration model of the EKF.
    """
    p, v = np.array(p0, float), np.array(v0, float)
    P, V = [p.copy()], [v.copy()]
    for _ in range(num_steps - 1):
        a = rng.standard_normal(3) * sigma_a if sigma_a > 0 else np.zeros(3)
        p = p + v * dt + 0.5 * a * dt**2
        v = v + a * dt
        P.append(p.copy())
        V.append(v.copy())
    return np.array(P), np.array(V)


def measurements_from_truth(pos: np.ndarray, vel: np.ndarray, t_s: np.ndarray, pairs, rng,
                            sigma_range_m: float, sigma_range_rate_mps: float, sigma_azimuth_deg: float,
                            sigma_elevation_deg: float | None = None, snr_db: float = 30.0,
                            targets: np.ndarray | None = None) -> pd.DataFrame:
    """One detection per CPI, target and pair: truth plus Gaussian noise, in the report schema.

    pos, vel : [cpi, 3] (or [cpi, target, 3]); pairs : list of (p_gnb, p_ue).
    Elevation is NaN unless ``sigma_elevation_deg`` is given.
    """
    pos = pos[:, None, :] if pos.ndim == 2 else pos
    vel = vel[:, None, :] if vel.ndim == 2 else vel
    rows = []
    for c in range(pos.shape[0]):
        for k, (g, u) in enumerate(pairs):
            for it in range(pos.shape[1]):
                p, v = pos[c, it], vel[c, it]
                el = np.nan
                if sigma_elevation_deg is not None:
                    el = np.degrees(elevation(p, g)) + sigma_elevation_deg * rng.standard_normal()
                rows.append({"cpi": c, "t_s": t_s[c], "pair": k, "rank": it,
                             "excess_range_m": float(excess_range(p, g, u)) + sigma_range_m * rng.standard_normal(),
                             "range_rate_mps": float(range_rate(p, v, g, u)) + sigma_range_rate_mps * rng.standard_normal(),
                             "azimuth_deg": np.degrees(azimuth(p, g)) + sigma_azimuth_deg * rng.standard_normal(),
                             "elevation_deg": el, "snr_db": snr_db, "cfar_margin_db": 10.0, "range_bin": 0,
                             "doppler_bin": 0})
    return pd.DataFrame(rows, columns=DETECTION_COLUMNS)

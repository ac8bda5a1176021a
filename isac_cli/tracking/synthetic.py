"""Synthetic detections in a testbed-like regime, for the tracker's tests and studies.

Not a channel model: measurements are drawn around the truth of a transit in the report
schema (``detections`` table) with the signatures the paper's text describes, each a switch:

* the ULA's cone angle ``asin(sin az cos el)`` instead of the azimuth (``cone``);
* a constant excess-range bias and a per-CPI range error common to the CPI's detections
  (``range_bias_m``, ``range_cpi_sigma_m``: the timing-reference error and its jitter);
* whole-CPI dropouts (``drop_probability``, independent per CPI);
* a second return of the target in some CPIs (``duplicate_probability``: ``duplicate_range_m``
  further in excess range, ``duplicate_rate_sigma_mps`` off in range rate, ``duplicate_snr_db``
  weaker), the multi-detection CPI that re-spawns tracks under 1-of-1 initiation;
* clutter detections uniform over the range gate and bearing, near zero range rate
  (``clutter_rate``: expected count per CPI; a static residual survives deflation near zero
  Doppler).

Ranks follow descending SNR, as the gNB's report orders them. The truth table carries the
columns the metric families read.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..geometry import azimuth, bistatic_angle, elevation, excess_range, range_rate
from ..phy.pipeline import DETECTION_COLUMNS


@dataclass(frozen=True)
class Regime:
    sigma_range_m: float = 0.35
    sigma_range_rate_mps: float = 0.03
    sigma_azimuth_deg: float = 0.3
    cone: bool = True
    range_bias_m: float = 0.0
    range_cpi_sigma_m: float = 0.0
    drop_probability: float = 0.0
    duplicate_probability: float = 0.0
    duplicate_range_m: float = 6.0
    duplicate_rate_sigma_mps: float = 0.05
    duplicate_snr_db: float = -4.0
    clutter_rate: float = 0.0
    clutter_range_m: tuple[float, float] = (0.0, 85.0)
    clutter_azimuth_deg: float = 60.0
    snr_db: float = 30.0


def transit(start_m, end_m, speed_mps: float, dt_s: float):
    """Straight constant-speed transit: positions, velocities [n, 3] and CPI times [n]."""
    start, end = np.asarray(start_m, float), np.asarray(end_m, float)
    length = float(np.linalg.norm(end - start))
    n = int(np.floor(length / speed_mps / dt_s)) + 1
    t = np.arange(n) * dt_s
    v = (end - start) / length * speed_mps
    return start + t[:, None] * v, np.tile(v, (n, 1)), t


def truth_table(pos, vel, t_s, pair, target: str = "uav1") -> pd.DataFrame:
    """The truth rows of one target and one pair (the emulator's column names)."""
    g, u = (np.asarray(a, float) for a in pair)
    beta = np.degrees(bistatic_angle(pos, g, u))
    return pd.DataFrame({"cpi": np.arange(len(t_s)), "t_s": t_s, "target": target, "pair": 0,
                         "x_m": pos[:, 0], "y_m": pos[:, 1], "z_m": pos[:, 2],
                         "vx_mps": vel[:, 0], "vy_mps": vel[:, 1], "vz_mps": vel[:, 2],
                         "excess_range_m": excess_range(pos, g, u), "range_rate_mps": range_rate(pos, vel, g, u),
                         "azimuth_deg": np.degrees(azimuth(pos, g)), "elevation_deg": np.degrees(elevation(pos, g)),
                         "bistatic_angle_deg": beta, "visible": True, "blind_zone": beta >= 150.0,
                         "observable": beta < 150.0})


def regime_detections(pos, vel, t_s, pair, regime: Regime, rng: np.random.Generator) -> pd.DataFrame:
    """Detections of one pair in the regime ``regime`` (module docstring); pos, vel [n, 3]."""
    g, u = (np.asarray(a, float) for a in pair)
    rows = []
    for c in range(len(t_s)):
        # every draw is made whether used or not, so switching one signature leaves the others' draws
        drop = rng.random() < regime.drop_probability
        cpi_err = regime.range_cpi_sigma_m * rng.standard_normal()
        n = rng.standard_normal(3)
        dup = rng.random() < regime.duplicate_probability
        nd = rng.standard_normal(3)
        n_clutter = rng.poisson(regime.clutter_rate)
        cl = rng.random((n_clutter, 3))
        if drop:
            continue
        p, v = pos[c], vel[c]
        d = p - g
        r = np.linalg.norm(d)
        az = np.arcsin(d[1] / r) if regime.cone else np.arctan2(d[1], d[0])
        dr = float(excess_range(p, g, u)) + regime.range_bias_m + cpi_err
        rr = float(range_rate(p, v, g, u))
        dets = [(dr + regime.sigma_range_m * n[0], rr + regime.sigma_range_rate_mps * n[1],
                 np.degrees(az) + regime.sigma_azimuth_deg * n[2], regime.snr_db)]
        if dup:
            dets.append((dr + regime.duplicate_range_m + regime.sigma_range_m * nd[0],
                         rr + regime.duplicate_rate_sigma_mps * nd[1],
                         np.degrees(az) + regime.sigma_azimuth_deg * nd[2], regime.snr_db + regime.duplicate_snr_db))
        lo, hi = regime.clutter_range_m
        for k in range(n_clutter):
            dets.append((lo + (hi - lo) * cl[k, 0], 0.05 * (cl[k, 1] - 0.5),
                         regime.clutter_azimuth_deg * (2 * cl[k, 2] - 1), regime.snr_db - 12.0))
        dets.sort(key=lambda d: -d[3])
        for rank, (a, b, e, s) in enumerate(dets):
            rows.append({"cpi": c, "t_s": t_s[c], "pair": 0, "rank": rank, "excess_range_m": a, "range_rate_mps": b,
                         "azimuth_deg": e, "elevation_deg": np.nan, "snr_db": s, "cfar_margin_db": 10.0,
                         "range_bin": 0, "doppler_bin": 0})
    return pd.DataFrame(rows, columns=DETECTION_COLUMNS)


# -- generic truth-plus-noise helpers (the tracker's consistency tests) ------------------------------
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

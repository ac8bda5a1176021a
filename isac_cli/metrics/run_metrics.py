"""All metrics of one run from its truth, detections and tracks tables.

Conventions (stated once, used everywhere):

* The single-target rows score the first target on pair 0. Observable CPIs: the echo exists
  (no occlusion) and the bistatic angle is below the blind-zone limit of the manifest
  (``blind_zone_bistatic_angle_deg``, 150 deg by default: the near-baseline blind zone).
* Measurement accuracy: the strongest detection (rank 0) of each observable CPI against the
  truth at the CPI centre. Range-rate sign agreement counts CPIs whose true range rate exceeds
  one Doppler bin (0.07 m/s) in magnitude.
* A detection is *on target* when it lies within two range resolution cells (16 m) in excess
  range and four Doppler resolution cells (0.56 m/s) in range rate of the target's truth. A
  track state is *associated* with the target at a CPI when it is confirmed and was updated in
  that CPI by an on-target detection; the coasted variant adds the coasted states (coast limit
  or coast-bridging) of a track whose latest update was on target. The target is matched at a
  CPI when some state is associated; the one closest to the truth is scored (union of
  fragments). Association is decided in measurement space, so a biased tracker (a wrong
  height prior) is scored on its error, not dropped by a position gate.
* OSPA and GOSPA use the ground-plane positions of measured states against the observable
  targets; OSPA is averaged over CPIs, GOSPA is the RMS over CPIs with its decomposition as
  ``sqrt(mean term)`` so that ``GOSPA^2 = loc^2 + missed^2 + false^2``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.stats import pearsonr

from .multitarget import gospa, ospa
from .stats import chi2_verdict

DOPPLER_BIN_MPS = 0.0705


def _rmse(e) -> float:
    e = np.asarray(e, float)
    return float(np.sqrt(np.mean(e**2))) if len(e) else float("nan")


def measurement_metrics(truth: pd.DataFrame, det: pd.DataFrame) -> tuple[dict, pd.DataFrame]:
    t0 = truth[(truth.pair == 0) & (truth.target == truth.target.iloc[0])]
    obs = t0[t0.observable]
    d0 = det[(det.pair == 0) & (det["rank"] == 0)]
    m = obs.merge(d0, on="cpi", suffixes=("_true", ""))
    e_r = m.excess_range_m - m.excess_range_m_true
    e_v = m.range_rate_mps - m.range_rate_mps_true
    e_a = m.azimuth_deg - m.azimuth_deg_true
    sig = m.range_rate_mps_true.abs() > DOPPLER_BIN_MPS
    n_det = det[det.pair == 0].groupby("cpi").size().reindex(obs.cpi, fill_value=0)
    non_blind = t0[~t0.blind_zone] if "blind_zone" in t0 else t0[~(t0.visible & ~t0.observable)]
    out = {
        "num_cpi": float(len(t0)), "observable_cpi": float(len(obs)),
        "los_pct": 100.0 * float(t0.visible[non_blind.index].mean()) if len(non_blind) else float("nan"),
        "range_rmse_m": _rmse(e_r), "range_bias_m": float(e_r.mean()) if len(m) else float("nan"),
        "range_rate_rmse_mps": _rmse(e_v), "azimuth_rmse_deg": _rmse(e_a),
        "azimuth_bias_deg": float(e_a.mean()) if len(m) else float("nan"),
        "sign_agree_pct": 100.0 * float((np.sign(m.range_rate_mps[sig]) == np.sign(m.range_rate_mps_true[sig])).mean())
        if sig.any() else float("nan"),
        "cfar_margin_db": float(m.cfar_margin_db.median()) if len(m) else float("nan"),
        "snr_db": float(m.snr_db.median()) if len(m) else float("nan"),
        "coverage_pct": 100.0 * len(m) / len(obs) if len(obs) else float("nan"),
        "single_det_pct": 100.0 * float((n_det == 1).mean()) if len(obs) else float("nan"),
        "detections_per_cpi": float(len(det[det.pair == 0]) / max(len(t0), 1)),
    }
    det_t = np.sort(m.t_s.to_numpy())
    gaps = np.diff(det_t)
    out["det_gap_median_s"] = float(np.median(gaps)) if len(gaps) else float("nan")
    out["det_gap_max_s"] = float(np.max(gaps)) if len(gaps) else float("nan")
    errs = pd.DataFrame({"cpi": m.cpi, "y_m": m.y_m, "bistatic_angle_deg": m.bistatic_angle_deg,
                         "range_err_m": e_r, "range_rate_err_mps": e_v, "azimuth_err_deg": e_a,
                         "excess_range_m": m.excess_range_m, "excess_range_true_m": m.excess_range_m_true,
                         "range_rate_mps": m.range_rate_mps, "range_rate_true_mps": m.range_rate_mps_true,
                         "azimuth_deg": m.azimuth_deg, "azimuth_true_deg": m.azimuth_deg_true})
    out.update(angle_dependence(errs))
    return out, errs


def angle_dependence(errs: pd.DataFrame) -> dict:
    """|error| vs bistatic angle: lowest-tercile (endfire ends) over highest-tercile (broadside)
    mean ratio, and the Pearson correlation of |error| with beta."""
    out = {}
    if len(errs) < 6:
        return out
    b = errs.bistatic_angle_deg.to_numpy()
    lo, hi = np.quantile(b, [1 / 3, 2 / 3])
    for col, name in (("range_err_m", "range"), ("range_rate_err_mps", "range_rate"), ("azimuth_err_deg", "azimuth")):
        a = errs[col].abs().to_numpy()
        den = a[b >= hi].mean()
        out[f"{name}_endfire_broadside_ratio"] = float(a[b <= lo].mean() / den) if den > 0 else float("nan")
        out[f"{name}_beta_corr"] = float(pearsonr(b, a).statistic) if np.ptp(a) > 0 else float("nan")
    return out


ON_TARGET_RANGE_M = 16.0
ON_TARGET_RATE_MPS = 0.56


def on_target_states(truth0: pd.DataFrame, det: pd.DataFrame, tracks: pd.DataFrame, coasted: bool) -> pd.DataFrame:
    """Track rows associated with the target (see module docstring), with the truth joined."""
    if not len(tracks):
        return tracks.assign(on=[])
    d = det.merge(truth0[["cpi", "pair", "excess_range_m", "range_rate_mps"]], on=["cpi", "pair"],
                  suffixes=("", "_true"))
    d["on"] = ((d.excess_range_m - d.excess_range_m_true).abs() <= ON_TARGET_RANGE_M) & \
        ((d.range_rate_mps - d.range_rate_mps_true).abs() <= ON_TARGET_RATE_MPS)
    t = tracks.merge(d[["cpi", "pair", "rank", "on"]], left_on=["cpi", "pair", "detection"],
                     right_on=["cpi", "pair", "rank"], how="left")
    t["on"] = t["on"].fillna(False).astype(bool)
    measured = (t.status == "confirmed") & (t.detection >= 0) & ~t.bridged
    t["on"] &= measured
    if coasted:
        # a coasted state inherits the verdict of its track's latest measured update
        upd = t[measured].sort_values("cpi")[["cpi", "track", "on"]].rename(columns={"on": "last_on", "cpi": "cpi_u"})
        co = t[t.status == "coasted"].sort_values("cpi")
        co = pd.merge_asof(co, upd, left_on="cpi", right_on="cpi_u", by="track", allow_exact_matches=False)
        t.loc[t.status == "coasted", "on"] = False
        keep = co[co.last_on.fillna(False).astype(bool)]
        t = pd.concat([t[t.on], keep.drop(columns=["cpi_u", "last_on"]).assign(on=True)], ignore_index=True)
    else:
        t = t[t.on]
    obs = truth0[truth0.observable][["cpi", "x_m", "y_m", "vx_mps", "vy_mps"]]
    j = obs.merge(t, on="cpi", suffixes=("_true", ""))
    return j.assign(dx=j.x_m - j.x_m_true, dy=j.y_m - j.y_m_true)


def closest(states: pd.DataFrame) -> pd.DataFrame:
    """One row per CPI: the associated state closest to the truth."""
    if not len(states):
        return states.assign(d=[])
    s = states.assign(d=np.hypot(states.dx, states.dy)).sort_values(["cpi", "d", "track"], kind="stable")
    return s.groupby("cpi", as_index=False).first()


def tracking_metrics(truth: pd.DataFrame, det: pd.DataFrame, tracks: pd.DataFrame,
                     dim_z: int = 3) -> tuple[dict, pd.DataFrame]:
    t0 = truth[(truth.pair == 0) & (truth.target == truth.target.iloc[0])]
    n_obs = int(t0.observable.sum())
    out: dict = {}
    meas = tracks[(tracks.status == "confirmed") & (tracks.detection >= 0) & ~tracks.bridged] if len(tracks) else tracks
    m = closest(on_target_states(t0, det, tracks, coasted=False))
    out["dx_rmse_m"], out["dy_rmse_m"] = _rmse(m.dx), _rmse(m.dy)
    out["continuity_pct"] = 100.0 * len(m) / n_obs if n_obs else float("nan")
    mc = closest(on_target_states(t0, det, tracks, coasted=True))
    out["continuity_coasted_pct"] = 100.0 * len(mc) / n_obs if n_obs else float("nan")
    out["track_ids"] = float(meas.track.nunique()) if len(meas) else 0.0
    ids = m.track.to_numpy()
    sw = np.flatnonzero(ids[1:] != ids[:-1]) + 1 if len(ids) > 1 else np.array([], int)
    out["id_switches"] = float(len(sw))
    switches = m.iloc[sw][["cpi", "x_m_true", "y_m_true", "track"]].rename(columns={"x_m_true": "x_m", "y_m_true": "y_m"})
    if len(m):
        prim = m.track.value_counts().sort_index().idxmax()
        pm = m[m.track == prim]
        out["primary_rmse_m"] = _rmse(np.hypot(pm.dx, pm.dy))
        out["primary_share_pct"] = 100.0 * len(pm) / n_obs
    else:
        out["primary_rmse_m"] = out["primary_share_pct"] = float("nan")
    # OSPA / GOSPA over the CPIs of the run (observable targets vs measured states)
    truths = truth[(truth.pair == 0) & truth.observable]
    o, g = [], {"distance": [], "localisation": [], "missed": [], "false": []}
    for c in sorted(truth.cpi.unique()):
        tt = truths[truths.cpi == c][["x_m", "y_m"]].to_numpy()
        ee = meas[meas.cpi == c][["x_m", "y_m"]].to_numpy()
        if len(tt) == 0 and len(ee) == 0:
            continue
        o.append(ospa(ee, tt))
        gg = gospa(ee, tt)
        for k in g:
            g[k].append(gg[k] ** 2 if k == "distance" else gg[k])
    out["ospa_m"] = float(np.mean(o)) if o else float("nan")
    for k, v in g.items():
        out["gospa_m" if k == "distance" else f"gospa_{k}_m"] = float(np.sqrt(np.mean(v))) if v else float("nan")
    nis_mean, nis_verdict, _ = chi2_verdict(meas.nis.to_numpy() if len(meas) else [], dim_z)
    out["nis"], out["nis_verdict"] = nis_mean, nis_verdict
    out["nis_n"] = float(np.isfinite(meas.nis.to_numpy()).sum()) if len(meas) else 0.0
    out["nis_dof"] = float(dim_z)
    if len(m):
        e = np.column_stack([m.dx, m.dy, m.vx_mps - m.vx_mps_true, m.vy_mps - m.vy_mps_true])
        nees = [ei @ np.linalg.solve(np.asarray(P).reshape(int(np.sqrt(len(P))), -1)[:4, :4], ei)
                for ei, P in zip(e, m["cov"])]
    else:
        nees = []
    out["nees"], out["nees_verdict"] = chi2_verdict(np.array(nees), 4)[:2]
    out["nees_n"] = float(len(nees))
    return out, switches


def run_metrics(truth, detections, tracks, dim_z: int = 3) -> tuple[dict, dict]:
    """All scalar metrics of a run, plus per-CPI tables (errors, identity switches) for figures.

    A target-absent run (empty truth) reports only its detection and track counts.
    """
    if truth is None or not len(truth):
        out = {"detections": float(len(detections)),
               "track_ids": float(tracks.track.nunique()) if tracks is not None and len(tracks) else 0.0}
        return out, {"errors": pd.DataFrame(), "switches": pd.DataFrame()}
    meas, errs = measurement_metrics(truth, detections)
    trk, sw = tracking_metrics(truth, detections, tracks, dim_z) if tracks is not None else ({}, pd.DataFrame())
    return {**meas, **trk}, {"errors": errs, "switches": sw}

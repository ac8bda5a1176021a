"""Metric families of the transit campaigns (and of every campaign that tracks): measurement
accuracy and detection (per pair x target, pooled), tracking (per target, pooled, and the
run-level multi-target metrics). Paper Sec. Metric definitions, Filter Consistency."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ...plugins import POOLED_PAIR, POOLED_TARGET, FamilyResult, RunData, metric_family
from ...metrics.run_metrics import _rmse, excess_kurtosis, measurement_metrics, multitarget_metrics, target_tracking_metrics


def _pool_measurements(parts: list[tuple[dict, pd.DataFrame]]) -> dict:
    """Pooled measurement metrics from per-(pair, target) results: RMSEs over all samples,
    rates over all CPIs (counts are summed, never the percentages averaged)."""
    errs = pd.concat([e for _, e in parts], ignore_index=True)
    n_obs = sum(m["observable_cpi"] for m, _ in parts)
    n_cpi = sum(m["num_cpi"] for m, _ in parts)
    out = {"num_cpi": float(n_cpi), "observable_cpi": float(n_obs), "range_rmse_m": _rmse(errs.range_err_m),
           "range_rate_rmse_mps": _rmse(errs.range_rate_err_mps), "azimuth_rmse_deg": _rmse(errs.azimuth_err_deg),
           "azimuth_excess_kurtosis": excess_kurtosis(errs.azimuth_err_deg.to_numpy(float)),
           "coverage_pct": 100.0 * len(errs) / n_obs if n_obs else float("nan")}
    for key in ("single_det_pct", "los_pct"):
        w = [(m[key], m["observable_cpi"] if key == "single_det_pct" else m["num_cpi"]) for m, _ in parts]
        w = [(v, n) for v, n in w if np.isfinite(v) and n > 0]
        out[key] = float(sum(v * n for v, n in w) / sum(n for _, n in w)) if w else float("nan")
    return out


# 2: several targets, each by its nearest detection; 3: azimuth_excess_kurtosis
@metric_family("measurement", reads=("truth", "detections"), version=3)
def measurement_family(run: RunData) -> FamilyResult:
    """Strongest detection vs truth per CPI; coverage; single-detection rates; gaps."""
    truth, det = run.table("truth"), run.table("detections")
    res = FamilyResult()
    if not len(truth):
        res.add({"detections": float(len(det))})
        return res
    gates = run.config.gates
    parts = []
    for (pair, target), _ in truth.groupby(["pair", "target"], sort=True):
        m, errs = measurement_metrics(truth, det, gates, pair=int(pair), target=target)
        res.add(m, pair, target)
        parts.append((m, errs))
    if len(parts) == 1:
        res.add(parts[0][0])  # the pooled row of one pair and one target is that row
    else:
        res.add(_pool_measurements(parts))
    res.tables["errors"] = pd.concat([e for _, e in parts], ignore_index=True)
    return res


@metric_family("tracking", reads=("truth", "detections", "tracks"))
def tracking_family(run: RunData) -> FamilyResult:
    """Per target: position RMSE, continuity, identity, NEES; per run: identifiers, OSPA/GOSPA, NIS."""
    truth, det, tracks = run.table("truth"), run.table("detections"), run.table("tracks")
    res = FamilyResult()
    if not len(truth):
        res.add({"track_ids": float(tracks.track.nunique()) if len(tracks) else 0.0})
        return res
    cfg = run.config
    gates = cfg.gates
    use_el = cfg.tracker.kind == "3d" and cfg.tracker.use_elevation and bool(det.elevation_deg.notna().any())
    per, switches, scored = [], [], []
    for target in sorted(truth.target.unique()):
        m, sw, st = target_tracking_metrics(truth, det, tracks, gates, target)
        res.add(m, POOLED_PAIR, target)
        per.append(m)
        switches.append(sw)
        scored.append(st)
    run_level = multitarget_metrics(truth, tracks, 4 if use_el else 3, gates)
    if len(per) == 1:
        pooled = dict(per[0])
    else:
        sc = pd.concat(scored, ignore_index=True)
        n_obs = sum(m["observable_cpi"] for m in per)
        pooled = {"dx_rmse_m": _rmse(sc.dx), "dy_rmse_m": _rmse(sc.dy),
                  "continuity_pct": 100.0 * len(sc) / n_obs if n_obs else float("nan"),
                  "id_switches": float(sum(m["id_switches"] for m in per))}
    pooled.update(run_level)
    res.add(pooled, POOLED_PAIR, POOLED_TARGET)
    res.tables["switches"] = pd.concat(switches, ignore_index=True)
    res.tables["scored"] = pd.concat(scored, ignore_index=True)
    return res

"""Metric family ``multicell``: what several cells add to one target's transit."""

from __future__ import annotations

import numpy as np

from ...metrics.run_metrics import target_tracking_metrics
from ...plugins import POOLED_PAIR, POOLED_TARGET, FamilyResult, RunData, metric_family


@metric_family("multicell", reads=("truth", "detections", "tracks"))
def multicell_family(run: RunData) -> FamilyResult:
    """Per (pair, target): ``observable_pct``, the share of the transit's CPIs the pair observes.
    Per target (pooled over pairs): ``observable_pct`` (observed by any pair of any cell),
    ``continuity_transit_pct`` (CPIs with a track state associated with the target, over every
    CPI of the transit, occluded ones included), ``horizontal_rmse_m`` and ``height_rmse_m`` of
    the closest associated state (a 2-D track's height is its prior), ``identities`` (track ids
    that ever held the target) and ``num_cells``. The pooled row averages the targets' values."""
    truth, det, tracks = run.table("truth"), run.table("detections"), run.table("tracks")
    res = FamilyResult()
    if not len(truth):
        return res
    cfg = run.config
    num_cells = float(1 + len(cfg.cells))
    per_target = []
    for target, t in truth.groupby("target", sort=True):
        for pair, tp in t.groupby("pair", sort=True):
            res.add({"observable_pct": 100.0 * float(tp.observable.mean()),
                     "cell": float(cfg.pair_cells[int(pair)])}, int(pair), target)
        by_cpi = t.groupby("cpi")
        n = by_cpi.ngroups
        obs = by_cpi.observable.any()
        _, _, m = target_tracking_metrics(truth, det, tracks, cfg.gates, target)
        z_true = by_cpi.z_m.first()
        row = {"num_cells": num_cells, "observable_pct": 100.0 * float(obs.mean()),
               "continuity_transit_pct": 100.0 * len(m) / n if n else float("nan"),
               "identities": float(m.track.nunique()) if len(m) else 0.0}
        if len(m):
            dz = m.z_m.to_numpy() - z_true.reindex(m.cpi).to_numpy()
            row["horizontal_rmse_m"] = float(np.sqrt(np.mean(m.dx ** 2 + m.dy ** 2)))
            row["height_rmse_m"] = float(np.sqrt(np.mean(dz ** 2)))
        else:
            row["horizontal_rmse_m"] = row["height_rmse_m"] = float("nan")
        res.add(row, POOLED_PAIR, target)
        per_target.append(row)
    pooled = {k: float(np.nanmean([r[k] for r in per_target])) for k in per_target[0]}
    pooled["num_targets"] = float(len(per_target))
    res.add(pooled, POOLED_PAIR, POOLED_TARGET)
    return res

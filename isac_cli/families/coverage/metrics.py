"""Metric family ``coverage``: per target and pair, the share of CPIs in line of sight and the
detection probability, on observable CPIs and on all of them."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ...metrics.run_metrics import on_target
from ...plugins import POOLED_PAIR, FamilyResult, RunData, metric_family


@metric_family("coverage", reads=("truth", "detections"))
def coverage_family(run: RunData) -> FamilyResult:
    """``los_pct``: CPIs whose echo path is unblocked (truth ``visible``); ``observable_pct``:
    visible and outside the bistatic blind zone; ``pd_observable``: observable CPIs with an
    on-target detection (within the on-target window of excess range and range rate, any rank),
    over the observable CPIs; ``pd_all``: those detections over all CPIs (the share of the
    transit a user sees detected); ``blocked_on_target_pct``: CPIs without an echo (blocked) in
    which some detection still falls in the on-target window, i.e. clutter by coincidence, which
    neither P_D counts. Per target, pooled over pairs (a CPI counts when any pair sees / detects
    it)."""
    truth, det = run.table("truth"), run.table("detections")
    res = FamilyResult()
    if not len(truth):
        return res
    g = run.config.gates
    for target, t in truth.groupby("target", sort=True):
        j = t.merge(det, on=["cpi", "pair"], how="left", suffixes=("_true", ""))
        hit = pd.Series(on_target(j.excess_range_m, j.range_rate_mps, j.excess_range_m_true, j.range_rate_mps_true,
                                  g)).groupby(j.cpi.to_numpy()).any()
        per = t.groupby("cpi").agg(visible=("visible", "any"), observable=("observable", "any"))
        hit = hit.reindex(per.index, fill_value=False)
        n, n_obs = len(per), int(per.observable.sum())
        k = int((hit & per.observable).sum())
        blocked = ~per.visible
        res.add({"los_pct": 100.0 * float(per.visible.mean()), "observable_pct": 100.0 * n_obs / n,
                 "pd_observable": k / n_obs if n_obs else float("nan"), "pd_all": k / n,
                 "blocked_on_target_pct": 100.0 * float((hit & blocked).sum() / blocked.sum()) if blocked.any()
                 else float("nan"), "observable_cpi": float(n_obs), "num_cpi": float(n),
                 "altitude_m": float(np.median(t.z_m))}, POOLED_PAIR, target)
    return res

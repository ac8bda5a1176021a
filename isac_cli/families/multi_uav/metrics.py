"""Metric family ``multi_target``: the scores of :mod:`isac_cli.metrics.mot` and IDF1 per run,
one row set per target and one pooled over the run's targets."""

from __future__ import annotations

import numpy as np

from ...metrics.identity import IDF1_KEYS, clear_mot, identity_inputs, identity_scores
from ...metrics.mot import gospa_per_target, mota_motp, time_to_track_s, track_purity
from ...metrics.run_metrics import _measured, _xy_by_cpi
from ...plugins import POOLED_PAIR, POOLED_TARGET, FamilyResult, RunData, metric_family


@metric_family("multi_target", reads=("truth", "detections", "tracks"))
def multi_target_family(run: RunData) -> FamilyResult:
    """Per target: IDF1, identity switches, matched share, time to track. Pooled: the number of
    targets, MOTA, MOTP, IDF1, switches per target-transit, track purity, GOSPA per target."""
    truth, det, tracks = run.table("truth"), run.table("detections"), run.table("tracks")
    res = FamilyResult()
    if not len(truth):
        return res
    cfg = run.config
    objects, hyps, cand = identity_inputs(truth, det, tracks, cfg.tracker.id_policy, cfg.gates)
    matches = clear_mot(objects, cand)
    t_of_cpi = dict(zip(truth.cpi.to_numpy().tolist(), truth.t_s.to_numpy().tolist()))
    ttt = time_to_track_s(objects, matches, t_of_cpi)
    targets = sorted(truth.target.unique())
    per, ident = identity_scores(objects, hyps, cand, matches, targets)
    for target in targets:
        row = {k: per[target][k] for k in (*IDF1_KEYS, "id_switches", "matched_pct")}
        row["time_to_track_s"] = ttt.get(target, float("nan"))
        res.add(row, POOLED_PAIR, target)
    mot = mota_motp(objects, hyps, cand, matches)
    pooled = {k: mot[k] for k in ("mota", "motp_m", "fn", "fp", "gt")}
    pooled.update({k: ident[k] for k in IDF1_KEYS})
    n = len(targets)
    pooled["num_targets"] = float(n)
    pooled["id_switches"] = mot["id_switches"]
    pooled["id_switches_per_target"] = mot["id_switches"] / n
    pooled["track_purity"] = track_purity(matches)[0]
    pooled["track_lives"] = ident["track_lives"]
    t = np.array([v for v in ttt.values() if np.isfinite(v)])
    pooled["time_to_track_s"] = float(t.mean()) if len(t) else float("nan")
    pooled["tracked_targets"] = float(len(t))
    obs = truth[truth.observable].drop_duplicates(["cpi", "target"])
    pooled.update(gospa_per_target(_xy_by_cpi(obs), _xy_by_cpi(_measured(tracks)), sorted(truth.cpi.unique()),
                                   cfg.gates.ospa_cutoff_m))
    res.add(pooled, POOLED_PAIR, POOLED_TARGET)
    res.tables["matches"] = matches
    return res


RESOLVED_WITHIN_CELLS = 0.5  # a target is "its own peak" when a detection lies within half a cell of it


@metric_family("resolution", reads=("truth", "detections"))
def resolution_family(run: RunData) -> FamilyResult:
    """Two UAVs ``a`` and ``b`` (campaigns/resolution.yaml): per CPI, whether each has a detection of
    its own within half a cell (Chebyshev in range cells c/B and range-rate cells lambda/T_CPI,
    pair 0), the two distinct. Pooled over the run's CPIs: ``p_both`` and ``cpis``; the true
    separations in cells (median over the CPIs); ``p_merged`` the share of CPIs with exactly one
    detection within a cell of either."""
    truth, det = run.table("truth"), run.table("detections")
    res = FamilyResult()
    num = run.config.numerology()
    cr, cd = num.range_resolution_m, num.doppler_resolution_mps
    t = truth[truth.pair == 0]
    if set(t.target) != {"a", "b"}:
        return res
    a = t[t.target == "a"].set_index("cpi").sort_index()
    b = t[t.target == "b"].set_index("cpi").sort_index()
    d = det[det.pair == 0]
    both = merged = 0
    cpis = a.index.intersection(b.index)
    for c in cpis:
        dc = d[d.cpi == c]
        e, r = dc.excess_range_m.to_numpy(), dc.range_rate_mps.to_numpy()
        dist = np.array([np.maximum(np.abs(e - x.excess_range_m) / cr, np.abs(r - x.range_rate_mps) / cd)
                         for x in (a.loc[c], b.loc[c])]) if len(dc) else np.zeros((2, 0))
        ok = dist <= RESOLVED_WITHIN_CELLS
        # two distinct detections, one per target (two targets: a 2 x n check, no assignment solver needed)
        both += bool(any(ok[0, i] and ok[1, j] for i in range(dist.shape[1]) for j in range(dist.shape[1]) if i != j))
        merged += int((dist <= 1.0).any(axis=0).sum() == 1)
    n = len(cpis)
    res.add({"p_both": both / n if n else float("nan"), "both_cpi": float(both), "cpis": float(n),
             "p_merged": merged / n if n else float("nan"),
             "separation_range_cells": float(np.median(np.abs(a.excess_range_m - b.excess_range_m).loc[cpis]) / cr),
             "separation_rate_cells": float(np.median(np.abs(a.range_rate_mps - b.range_rate_mps).loc[cpis]) / cd)},
            POOLED_PAIR, POOLED_TARGET)
    return res

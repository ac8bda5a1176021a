"""Metric family ``multi_target``: the scores of :mod:`isac_cli.metrics.mot` and IDF1 per run,
one row set per target and one pooled over the run's targets."""

from __future__ import annotations

import numpy as np

from ...metrics.identity import clear_mot, identity_inputs, idf1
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
    for target in targets:
        g = matches[matches.target == target]
        mine = set(g.identity.dropna())
        row = idf1(objects[objects.target == target], hyps[hyps.identity.isin(mine)][["cpi", "identity"]],
                   cand[(cand.target == target) & cand.identity.isin(mine)])
        row.update({"id_switches": float(g.switch.sum()), "matched_pct": 100.0 * float(g.identity.notna().mean())
                    if len(g) else float("nan"), "time_to_track_s": ttt.get(target, float("nan"))})
        res.add(row, POOLED_PAIR, target)
    mot = mota_motp(objects, hyps, cand, matches)
    pooled = {k: mot[k] for k in ("mota", "motp_m", "fn", "fp", "gt")}
    pooled.update(idf1(objects, hyps[["cpi", "identity"]], cand))
    n = len(targets)
    pooled["num_targets"] = float(n)
    pooled["id_switches"] = mot["id_switches"]
    pooled["id_switches_per_target"] = mot["id_switches"] / n
    pooled["track_purity"] = track_purity(matches)[0]
    pooled["track_lives"] = float(hyps.identity.nunique()) if len(hyps) else 0.0
    t = np.array([v for v in ttt.values() if np.isfinite(v)])
    pooled["time_to_track_s"] = float(t.mean()) if len(t) else float("nan")
    pooled["tracked_targets"] = float(len(t))
    obs = truth[truth.observable].drop_duplicates(["cpi", "target"])
    pooled.update(gospa_per_target(_xy_by_cpi(obs), _xy_by_cpi(_measured(tracks)), sorted(truth.cpi.unique()),
                                   cfg.gates.ospa_cutoff_m))
    res.add(pooled, POOLED_PAIR, POOLED_TARGET)
    res.tables["matches"] = matches
    return res

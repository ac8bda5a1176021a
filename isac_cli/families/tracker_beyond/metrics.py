"""Metric family ``identity``: IDF1, CLEAR-MOT identity switches and identities per target,
invariant to relabelling (:mod:`isac_cli.metrics.identity`; paper Sec. Track fragmentation)."""

from __future__ import annotations

from ...metrics.identity import identity_metrics
from ...plugins import POOLED_PAIR, POOLED_TARGET, FamilyResult, RunData, metric_family


@metric_family("identity", reads=("truth", "detections", "tracks"))
def identity_family(run: RunData) -> FamilyResult:
    """IDF1, CLEAR-MOT identity switches and identities per target, invariant to relabelling."""
    truth, tracks = run.table("truth"), run.table("tracks")
    res = FamilyResult()
    if not len(truth):
        return res
    cfg = run.config
    per, pooled, matches = identity_metrics(truth, run.table("detections"), tracks, cfg.tracker.id_policy,
                                            cfg.gates)
    for target, m in per.items():
        res.add(m, POOLED_PAIR, target)
    res.add(pooled, POOLED_PAIR, POOLED_TARGET)
    res.tables["identity_matches"] = matches
    return res

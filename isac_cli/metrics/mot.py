"""Multi-target scores over a run (issue 21): CLEAR-MOT MOTA / MOTP, track purity, time to the
first confirmed track, GOSPA per target.

They read the objects, hypotheses, candidate pairs and CLEAR-MOT matches of
:mod:`isac_cli.metrics.identity` (its conventions: objects are targets at their observable
CPIs, hypotheses the published confirmed / coasted states, a pair can match by the continuity
rule), so every score here is invariant to identifier relabelling.

* **MOTA** (Bernardin & Stiefelhagen 2008): ``1 - (FN + FP + IDSW) / GT``; GT the object CPIs,
  FN the unmatched ones, FP the hypothesis CPIs matched to no object, IDSW the identity
  switches. **MOTP**: the mean ground-plane distance of the matched pairs [m] (motmetrics'
  ``motp`` on distances, not squared).
* **Track purity**: per hypothesis, the share of its matched CPIs on its most frequent target;
  pooled as ``sum(dominant) / sum(matched)`` over hypotheses (1 when no track ever follows two
  targets).
* **Time to track**: per target, the time from its first observable CPI to the first CPI it
  is matched to a hypothesis [s] (NaN if never).
* **GOSPA per target** (alpha = 2, p = 2, cut-off c; :func:`isac_cli.metrics.multitarget.gospa`
  over the measured states, as the tracking family's OSPA): per CPI ``d^2 / n`` with n the
  observable targets, averaged over CPIs with a target, square-rooted; its localisation /
  missed / false parts likewise, so their squares add up to the total's.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .multitarget import gospa_per_cpi


def mota_motp(objects: pd.DataFrame, hyps: pd.DataFrame, candidates: pd.DataFrame,
              matches: pd.DataFrame) -> dict[str, float]:
    """``mota``, ``motp_m`` and their counts (``gt``, ``fn``, ``fp``, ``id_switches``, ``matches``).

    objects : rows (cpi, target); hyps : rows (cpi, identity); candidates : rows (cpi, target,
    identity, d); matches : :func:`~isac_cli.metrics.identity.clear_mot` of them.
    """
    gt = len(objects)
    hit = matches[matches.identity.notna()] if len(matches) else matches
    n_match = len(hit)
    fn = gt - n_match
    fp = len(hyps) - n_match  # a hypothesis is matched to at most one object per CPI
    sw = int(matches.switch.sum()) if len(matches) else 0
    if n_match:
        d = hit.merge(candidates, on=["cpi", "target", "identity"], how="left").d.to_numpy(float)
        motp = float(np.mean(d))
    else:
        motp = float("nan")
    return {"mota": 1.0 - (fn + fp + sw) / gt if gt else float("nan"), "motp_m": motp, "gt": float(gt),
            "fn": float(fn), "fp": float(fp), "id_switches": float(sw), "matches": float(n_match)}


def track_purity(matches: pd.DataFrame) -> tuple[float, dict]:
    """``(pooled purity, {identity: purity})`` over the hypotheses matched at least once."""
    hit = matches[matches.identity.notna()] if len(matches) else matches
    if not len(hit):
        return float("nan"), {}
    counts = hit.groupby(["identity", "target"]).size()
    per = counts.groupby(level=0)
    dom, tot = per.max(), per.sum()
    return float(dom.sum() / tot.sum()), {k: float(dom[k] / tot[k]) for k in tot.index}


def time_to_track_s(objects: pd.DataFrame, matches: pd.DataFrame, t_of_cpi: dict) -> dict:
    """``{target: seconds}`` from the first observable CPI to the first matched one (NaN if never)."""
    out = {}
    for target, g in objects.groupby("target", sort=True):
        first = int(g.cpi.min())
        m = matches[(matches.target == target) & matches.identity.notna()] if len(matches) else matches
        out[target] = float(t_of_cpi[int(m.cpi.min())] - t_of_cpi[first]) if len(m) else float("nan")
    return out


def gospa_per_target(truth_xy: dict, est_xy: dict, cpis, cutoff_m: float) -> dict[str, float]:
    """GOSPA per target and its parts [m] (module docstring).

    truth_xy, est_xy : ``{cpi: positions [n, 2]}`` of the observable targets and the measured
    states; cpis : the run's CPIs.
    """
    parts = {"distance": [], "localisation": [], "missed": [], "false": []}
    for tt, _, g in gospa_per_cpi(truth_xy, est_xy, cpis, cutoff_m):
        if not len(tt):
            continue
        n = len(tt)
        parts["distance"].append(g["distance"] ** 2 / n)
        for k in ("localisation", "missed", "false"):
            parts[k].append(g[k] / n)
    if not parts["distance"]:
        return {"gospa_per_target_m": float("nan"), "gospa_localisation_per_target_m": float("nan"),
                "gospa_missed_per_target_m": float("nan"), "gospa_false_per_target_m": float("nan")}
    return {"gospa_per_target_m": float(np.sqrt(np.mean(parts["distance"]))),
            **{f"gospa_{k}_per_target_m": float(np.sqrt(np.mean(parts[k]))) for k in ("localisation", "missed",
                                                                                        "false")}}

"""The CFAR comparison (paper App. "Comparison of CFAR estimators"): per run, the realized P_FA
at the closed-form thresholds of nominal 1e-2, 1e-3, 1e-4 (target-absent) and P_D there
(target-present, from the exported top-N raw-margin candidates); the pooled family traces the
ROC (P_D against realized P_FA at every histogram edge, one vectorised pass) and reads P_D at
matched realized P_FA. The margin-histogram and candidate machinery is the detector family's."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ...plugins import POOLED_PAIR, POOLED_TARGET, FamilyResult, RunData, metric_family, pooled_family
from ..detector.metrics import (EDGES_DB, NOMINAL_PFAS, detector_of, edge_index, margin_counts, pd_at_edges, rate,
                                roc_table, tail_counts)


@metric_family("cfar_compare", reads=("truth", "cpi", "margins"))
def cfar_compare_family(run: RunData) -> FamilyResult:
    """Per run of the CFAR comparison: realized P_FA (target-absent) or P_D from the raw-margin
    candidates (target-present) at the closed-form thresholds of nominal 1e-2, 1e-3, 1e-4."""
    cfg, res = run.config, FamilyResult()
    det = detector_of(cfg)
    thr = {key: 10 * np.log10(det.alpha_closed_form(p)) for key, p in NOMINAL_PFAS.items()}
    m: dict[str, float] = {f"threshold_nominal_{key}_db": float(t) for key, t in thr.items()}
    if not cfg.targets:
        counts = margin_counts(run.table("margins"))
        n = int(counts.sum())
        if not n:
            return res
        tail = tail_counts(counts)
        m["cells"] = float(n)
        for key, t in thr.items():
            k = int(tail[edge_index(t)])
            r = rate(k, n)
            m.update({f"fa_nominal_{key}": float(k), f"pfa_nominal_{key}": r["p"], f"pfa_nominal_{key}_lo": r["lo"],
                      f"pfa_nominal_{key}_hi": r["hi"], f"pfa_ratio_nominal_{key}": r["p"] / NOMINAL_PFAS[key]})
        res.add(m)
        return res
    roc = roc_table(run.table("truth"), run.table("cpi"), cfg)
    n = len(roc)
    m["observable_cpi"] = float(n)
    idx = np.array([edge_index(t) for t in thr.values()])
    hits, cens = pd_at_edges(roc, idx)
    for key, k, c in zip(thr, hits, cens):
        r = rate(int(k), n)
        m.update({f"detected_nominal_{key}": float(k), f"pd_nominal_{key}": r["p"], f"pd_nominal_{key}_lo": r["lo"],
                  f"pd_nominal_{key}_hi": r["hi"], f"censored_nominal_{key}": float(c)})
    res.add(m)
    res.tables["roc_cpi"] = roc
    return res


def cfar_roc(runs: list[RunData]) -> tuple[dict[str, dict], pd.DataFrame]:
    """ROC of every CFAR kind among ``runs``: pooled target-absent histogram (realized P_FA per
    histogram edge) against the pooled on-target maxima of the target-present runs (P_D per
    edge), both evaluated for all edges at once.

    Returns ``(summary, curve)``: ``summary[kind]`` holds the realized-to-nominal ratio at each
    nominal P_FA and P_D (Wilson) at matched realized P_FA 1e-2, 1e-3, 1e-4 (the smallest edge
    whose pooled realized P_FA is at most the target); ``curve`` has columns kind, threshold_db,
    pfa, pd, censored over the edges with at least one false alarm.
    """
    kinds = sorted({r.config.sensing.cfar.kind for r in runs})
    summary, curves = {}, []
    for kind in kinds:
        absent = [r for r in runs if r.config.sensing.cfar.kind == kind and not r.config.targets]
        present = [r for r in runs if r.config.sensing.cfar.kind == kind and r.config.targets]
        if not absent or not present:
            continue
        counts = sum((margin_counts(r.table("margins")) for r in absent), np.zeros(len(EDGES_DB) - 1, np.int64))
        n_cells = int(counts.sum())
        roc = pd.concat([roc_table(r.table("truth"), r.table("cpi"), r.config) for r in present], ignore_index=True)
        n_cpi = len(roc)
        if not n_cells or not n_cpi:
            continue
        tail = tail_counts(counts)
        all_idx = np.arange(len(EDGES_DB))
        hits, cens = pd_at_edges(roc, all_idx)
        keep = tail > 0
        curves.append(pd.DataFrame({"kind": kind, "threshold_db": EDGES_DB[keep], "pfa": tail[keep] / n_cells,
                                    "pd": hits[keep] / n_cpi, "censored": cens[keep]}))
        det = detector_of(absent[0].config)
        s = {"cells": float(n_cells), "observable_cpi": float(n_cpi), "absent_runs": float(len(absent)),
             "present_runs": float(len(present))}
        for key, p in NOMINAL_PFAS.items():
            t = 10 * np.log10(det.alpha_closed_form(p))
            i = edge_index(t)
            r = rate(int(tail[i]), n_cells)
            s.update({f"pfa_nominal_{key}": r["p"], f"pfa_nominal_{key}_lo": r["lo"], f"pfa_nominal_{key}_hi": r["hi"],
                      f"pfa_ratio_nominal_{key}": r["p"] / p, f"pfa_ratio_nominal_{key}_lo": r["lo"] / p,
                      f"pfa_ratio_nominal_{key}_hi": r["hi"] / p, f"threshold_nominal_{key}_db": float(t),
                      f"pd_nominal_{key}": float(hits[i] / n_cpi)})
            j = int(np.argmax(tail <= p * n_cells))  # matched: smallest edge with realized P_FA <= p
            rd = rate(int(hits[j]), n_cpi)
            s.update({f"pd_matched_{key}": rd["p"], f"pd_matched_{key}_lo": rd["lo"], f"pd_matched_{key}_hi": rd["hi"],
                      f"threshold_matched_{key}_db": float(EDGES_DB[j]), f"pfa_matched_{key}": float(tail[j] / n_cells),
                      f"censored_matched_{key}": float(cens[j])})
        summary[kind] = s
    curve = pd.concat(curves, ignore_index=True) if curves else pd.DataFrame(
        columns=["kind", "threshold_db", "pfa", "pd", "censored"])
    return summary, curve


@pooled_family("cfar_compare")
def cfar_compare_pooled(runs: list[RunData]) -> FamilyResult:
    """Pooled CFAR comparison: per kind, the ratio at nominal and P_D at matched realized P_FA
    (metric names prefixed by the kind, e.g. ``os_pd_matched_em4``)."""
    res = FamilyResult()
    summary, curve = cfar_roc(runs)
    res.add({f"{kind}_{k}": v for kind, s in summary.items() for k, v in s.items()}, POOLED_PAIR, POOLED_TARGET)
    res.tables["roc"] = curve
    return res

"""The CFAR comparison's ROC figure (paper Fig. cfarroc), from the pooled ``cfar_compare`` node."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from ...plugins import FamilyResult, figure
from ...report.reading import COL_W, pooled_result
from ..detector import metrics as dm


def roc_summary(res: FamilyResult) -> tuple[dict[str, dict], pd.DataFrame]:
    """``(summary, curve)`` of :func:`~.metrics.cfar_roc` as the pooled ``cfar_compare`` node
    stored them (its kind-prefixed rows and its ``roc`` table)."""
    curve = res.tables.get("roc", pd.DataFrame(columns=["kind", "threshold_db", "pfa", "pd", "censored"]))
    summary: dict[str, dict] = {}
    for row in res.rows:
        kind, _, key = row["metric"].partition("_")
        summary.setdefault(kind, {})[key] = row["value"]
    return summary, curve


@figure("cfar_roc", "cfar_compare", "present_os")
def fig_cfar_roc(out: Path, plt):
    """ROC of CA / OS / GO: P_D vs realized P_FA over every histogram edge; triangles: the
    closed-form thresholds of nominal 1e-2, 1e-3, 1e-4 (at the axis floor when no false alarm
    was observed); circles: matched realized P_FA."""
    summary, curve = roc_summary(pooled_result(out, "cfar_compare", "cfar_compare"))
    fig, ax = plt.subplots(figsize=(COL_W, 2.6))
    colors = {"ca": "tab:blue", "os": "tab:orange", "go": "tab:green"}
    floor = 0.5 * curve.pfa[curve.pfa > 0].min() if len(curve) else 1e-7
    for kind, c in curve.groupby("kind"):
        s = summary[kind]
        ax.plot(c.pfa, c.pd, "-", color=colors.get(kind), label=f"{kind.upper()}")
        for key in dm.NOMINAL_PFAS:
            x = s[f"pfa_nominal_{key}"]
            ax.plot(max(x, floor), s[f"pd_nominal_{key}"], "<" if x == 0 else "^", color=colors.get(kind), ms=5)
            ax.plot(s[f"pfa_matched_{key}"], s[f"pd_matched_{key}"], "o", mfc="none", color=colors.get(kind), ms=5)
    ax.set_xscale("log")
    ax.set_xlim(floor * 0.8, 1.0)
    ax.set_ylim(min(0.0, float(curve.pd.min()) - 0.05) if len(curve) else 0.0, 1.05)
    ax.set_xlabel("realized $P_{FA}$ (target-absent cell tests)")
    ax.set_ylabel("$P_D$ (observable CPIs)")
    n_cpi = int(next(iter(summary.values()))["observable_cpi"]) if summary else 0
    ax.set_title(f"{n_cpi} CPIs; triangles: nominal $10^{{-2,-3,-4}}$; circles: matched", fontsize=7)
    ax.legend(loc="lower right")
    return fig

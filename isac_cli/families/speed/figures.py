"""P_D against crossing speed (paper Fig. detspeed), pooled over seeds with Wilson intervals."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...plugins import figure
from ...report.reading import COL_W
from ..detector.figures import pd_by_configuration, runs_of, wilson_bars


@figure("detector_speed", "detector_speed", "v2")
def fig_detector_speed(out: Path, plt):
    """P_D versus crossing speed v_y (pooled over seeds, Wilson intervals)."""
    t = pd_by_configuration(runs_of(out, "detector_speed")).sort_values("speed_mps")
    fig, ax = plt.subplots(figsize=(COL_W, 2.2))
    p, err = wilson_bars(t.k.to_numpy(), t.n.to_numpy())
    ax.errorbar(t.speed_mps, p, yerr=err, fmt="o-", ms=4, capsize=2)
    for v, n in zip(t.speed_mps, t.n):
        ax.annotate(f"{int(n)}", (v, 1.0), textcoords="offset points", xytext=(0, 6), ha="center", fontsize=6)
    ax.set_xlabel("crossing speed $v_y$ [m/s]")
    ax.set_ylabel("$P_D$ (observable CPIs)")
    ax.set_ylim(min(0.0, np.nanmin(p - err[0]) - 0.05), 1.08)
    ax.set_title("CPIs per speed (all seeds) above the points", fontsize=7)
    return fig

"""LOS visibility and P_D heat-maps over gNB height x UAV altitude (campaigns/coverage.yaml)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...plugins import figure
from ...report.reading import COL_W, family_result, seed_dirs
from .macros import GNB_HEIGHTS_M, UAV_ALTITUDES_M, configuration


def grid(out: Path, metric: str) -> np.ndarray:
    """Mean of ``metric`` (target uav1) over seeds: [gNB height, UAV altitude] (NaN where not run)."""
    g = np.full((len(GNB_HEIGHTS_M), len(UAV_ALTITUDES_M)), np.nan)
    for i, gh in enumerate(GNB_HEIGHTS_M):
        for k, ua in enumerate(UAV_ALTITUDES_M):
            v = [r["value"] for d in seed_dirs(out, "coverage", configuration(gh, ua))
                 for r in family_result(d, "coverage").rows if r["metric"] == metric and r["target"] == "uav1"]
            if v:
                g[i, k] = float(np.mean(v))
    return g


@figure("coverage_heatmap", "coverage", configuration(10, 30), extra=(("coverage", configuration(40, 120)),))
def fig_coverage(out: Path, plt):
    """Street canyon: share of the transit in LOS, and P_D over all CPIs, per gNB height and UAV altitude."""
    fig, axes = plt.subplots(1, 2, figsize=(2 * COL_W, 2.2), constrained_layout=True)
    for ax, (metric, scale, title) in zip(axes, (("los_pct", 1.0, "LOS share of the transit [%]"),
                                                 ("pd_all", 100.0, "$P_D$ over the transit [%]"))):
        g = grid(out, metric) * scale
        im = ax.imshow(g, origin="lower", vmin=0, vmax=100, cmap="viridis", aspect="auto")
        for i in range(g.shape[0]):
            for k in range(g.shape[1]):
                if np.isfinite(g[i, k]):
                    ax.text(k, i, f"{g[i, k]:.0f}", ha="center", va="center", fontsize=6,
                            color="w" if g[i, k] < 60 else "k")
        ax.set_xticks(range(len(UAV_ALTITUDES_M)), [str(a) for a in UAV_ALTITUDES_M])
        ax.set_yticks(range(len(GNB_HEIGHTS_M)), [str(h) for h in GNB_HEIGHTS_M])
        ax.set_xlabel("UAV altitude [m]")
        ax.set_ylabel("gNB height [m]")
        ax.set_title(title, fontsize=7)
    fig.colorbar(im, ax=axes, shrink=0.8)
    return fig


def random_transit_values(out: Path, campaign: str, metric: str) -> np.ndarray:
    """``metric`` of the tracking family (target uav1) of every run of ``campaign``."""
    from ...report.reading import campaign_run_dirs

    return np.array([r["value"] for d in campaign_run_dirs(out, campaign) for r in family_result(d, "tracking").rows
                     if r["metric"] == metric and r["target"] == "uav1"], float)


@figure("random_transits", "random_transits", "p00", extra=(("random_transits_canyon", "p00"),))
def fig_random_transits(out: Path, plt):
    """Distributions over 50 random paths x 3 seeds: dx / dy RMSE and continuity, flat and canyon."""
    fig, axes = plt.subplots(1, 2, figsize=(2 * COL_W, 2.2), constrained_layout=True)
    for camp, label, color in (("random_transits", "flat LOS", "C0"), ("random_transits_canyon", "street canyon", "C3")):
        for metric, style, sym in (("dx_rmse_m", "-", r"$\Delta x$"), ("dy_rmse_m", "--", r"$\Delta y$")):
            v = np.sort(random_transit_values(out, camp, metric))
            v = v[np.isfinite(v)]
            if len(v):
                axes[0].plot(v, np.arange(1, len(v) + 1) / len(v), style, color=color,
                             label=f"{label}, {sym}")
        c = np.sort(random_transit_values(out, camp, "continuity_pct"))
        c = c[np.isfinite(c)]
        if len(c):
            axes[1].plot(c, np.arange(1, len(c) + 1) / len(c), "-", color=color, label=label)
    axes[0].set_xscale("log")
    axes[0].set_xlabel("per-run RMSE [m]")
    axes[1].set_xlabel("continuity [% of observable CPIs]")
    for ax in axes:
        ax.set_ylabel("share of runs")
        ax.axhline(0.9, color="0.7", lw=0.5, ls=":")
        ax.legend(fontsize=6)
    return fig

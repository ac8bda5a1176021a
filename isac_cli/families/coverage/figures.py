"""LOS visibility and P_D heat-maps over gNB height x UAV altitude (campaigns/coverage.yaml)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...plugins import figure
from ...report.reading import COL_W, campaign_run_dirs, load_run, metric_values, seed_dirs
from .macros import (BISTATIC_UE_AZIMUTHS_DEG, GNB_HEIGHTS_M, UAV_ALTITUDES_M, bistatic_configuration,
                     configuration)


def grid(out: Path, metric: str) -> np.ndarray:
    """Mean of ``metric`` (target uav1) over seeds: [gNB height, UAV altitude] (NaN where not run)."""
    g = np.full((len(GNB_HEIGHTS_M), len(UAV_ALTITUDES_M)), np.nan)
    for i, gh in enumerate(GNB_HEIGHTS_M):
        for k, ua in enumerate(UAV_ALTITUDES_M):
            v = metric_values(seed_dirs(out, "coverage", configuration(gh, ua)), "coverage", "uav1").get(metric)
            if v is not None and len(v):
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
    return metric_values(campaign_run_dirs(out, campaign), "tracking", "uav1").get(metric, np.zeros(0))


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


def bistatic_rows(out: Path) -> list[dict]:
    """Per configuration of campaigns/bistatic_angle.yaml: median bistatic angle [deg], pooled
    on-target detections k / observable CPIs n, mean range / azimuth RMSE and detection SNR."""
    rows = []
    for az in BISTATIC_UE_AZIMUTHS_DEG:
        dirs = seed_dirs(out, "bistatic_angle", bistatic_configuration(az))
        if not dirs:
            continue
        beta = [float(t[t.target == "uav1"].bistatic_angle_deg.median()) for t in
                (load_run(d).table("truth") for d in dirs)]
        cv, me = metric_values(dirs, "coverage", "uav1"), metric_values(dirs, "measurement", "uav1")
        n = float(cv["observable_cpi"].sum())
        if n:
            rows.append({"beta_deg": float(np.mean(beta)), "k": float((cv["pd_observable"] * cv["observable_cpi"]).sum()),
                         "n": n, "range_rmse_m": float(np.mean(me["range_rmse_m"])),
                         "azimuth_rmse_deg": float(np.mean(me["azimuth_rmse_deg"])),
                         "snr_db": float(np.mean(me["snr_db"]))})
    return sorted(rows, key=lambda r: r["beta_deg"])


@figure("bistatic_angle", "bistatic_angle", bistatic_configuration(90),
        extra=(("bistatic_angle", bistatic_configuration(0)), ("bistatic_angle", bistatic_configuration(180))))
def fig_bistatic_angle(out: Path, plt):
    """P_D, range and azimuth RMSE against the bistatic angle at a fixed echo SNR and range rate."""
    from ..detector.figures import wilson_bars

    t = bistatic_rows(out)
    b = np.array([r["beta_deg"] for r in t])
    fig, axes = plt.subplots(1, 3, figsize=(2 * COL_W, 2.0), constrained_layout=True)
    p, err = wilson_bars(np.array([r["k"] for r in t]), np.array([r["n"] for r in t]))
    axes[0].errorbar(b, p, yerr=err, fmt="o-", ms=4, capsize=2)
    axes[0].set_ylim(0, 1.05)
    axes[0].set_ylabel("$P_D$ (observable CPIs)")
    axes[1].plot(b, [r["range_rmse_m"] for r in t], "o-", ms=4)
    axes[1].set_ylabel("excess-range RMSE [m]")
    axes[2].plot(b, [r["azimuth_rmse_deg"] for r in t], "o-", ms=4)
    axes[2].set_ylabel("azimuth RMSE [deg]")
    snr = [r["snr_db"] for r in t]
    for ax in axes:
        ax.set_xlabel("bistatic angle [deg]")
        ax.set_ylim(bottom=0)
    if snr:
        axes[0].set_title(f"detection SNR {min(snr):.1f}-{max(snr):.1f} dB", fontsize=7)
    return fig

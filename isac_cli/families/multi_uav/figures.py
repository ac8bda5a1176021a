"""GOSPA per target (with its parts) and IDF1 against the number of UAVs (campaigns/multi_uav.yaml)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...plugins import figure
from ...report.reading import COL_W, metric_values, seed_dirs
from .macros import NUM_UAVS

VARIANTS = (("", "GNN, ideal", "C0", "o-"), ("_jpda", "JPDA, ideal", "C1", "s-"),
            ("_testbed", "GNN, testbed", "C0", "o--"), ("_jpda_testbed", "JPDA, testbed", "C1", "s--"))


def _series(out: Path, suffix: str, metric: str):
    ns, m, s = [], [], []
    for n in NUM_UAVS.values():
        v = metric_values(seed_dirs(out, "multi_uav", f"n{n}{suffix}"), "multi_target").get(metric)
        if v is None or not np.isfinite(v).any():
            continue
        v = v[np.isfinite(v)]
        ns.append(n)
        m.append(v.mean())
        s.append(v.std(ddof=1) if len(v) > 1 else 0.0)
    return np.array(ns), np.array(m), np.array(s)


@figure("multi_uav_gospa", "multi_uav", "n1", extra=(("multi_uav", "n8"), ("multi_uav", "n8_jpda")))
def fig_gospa(out: Path, plt):
    """GOSPA per target against the number of UAVs, and its missed / false parts (ideal profile)."""
    fig, axes = plt.subplots(1, 2, figsize=(2 * COL_W, 2.4))
    for suffix, label, color, style in VARIANTS:
        n, m, s = _series(out, suffix, "gospa_per_target_m")
        if len(n):
            axes[0].errorbar(n, m, yerr=s, fmt=style, color=color, ms=4, capsize=2, label=label)
    axes[0].set_xscale("log", base=2)
    axes[0].set_xticks(list(NUM_UAVS.values()), [str(v) for v in NUM_UAVS.values()])
    axes[0].set_xlabel("UAVs in the scene")
    axes[0].set_ylabel("GOSPA per target [m]")
    axes[0].legend(fontsize=6)
    width = 0.18
    for k, (suffix, label, color, _) in enumerate(VARIANTS[:2]):
        for j, (part, hatch) in enumerate((("localisation", ""), ("missed", "//"), ("false", ".."))):
            n, m, _ = _series(out, suffix, f"gospa_{part}_per_target_m")
            x = np.arange(len(n)) + (k - 0.5) * 2.2 * width + (j - 1) * width * 0.7
            axes[1].bar(x, m ** 2, width * 0.7, color=color, hatch=hatch, edgecolor="k", lw=0.3,
                        label=f"{label.split(',')[0]}: {part}")
    n, _, _ = _series(out, "", "gospa_per_target_m")
    axes[1].set_xticks(np.arange(len(n)), [str(v) for v in n])
    axes[1].set_xlabel("UAVs in the scene")
    axes[1].set_ylabel("GOSPA$^2$ part per target [m$^2$]")
    axes[1].legend(fontsize=5, ncol=2)
    return fig


@figure("multi_uav_idf1", "multi_uav", "n1", extra=(("multi_uav", "n8"), ("multi_uav", "n8_jpda")))
def fig_idf1(out: Path, plt):
    """IDF1 and identity switches per target-transit against the number of UAVs."""
    fig, axes = plt.subplots(1, 2, figsize=(2 * COL_W, 2.2))
    for suffix, label, color, style in VARIANTS:
        for ax, metric in zip(axes, ("idf1", "id_switches_per_target")):
            n, m, s = _series(out, suffix, metric)
            if len(n):
                ax.errorbar(n, m, yerr=s, fmt=style, color=color, ms=4, capsize=2, label=label)
    for ax, lab in zip(axes, ("IDF1", "identity switches per target-transit")):
        ax.set_xscale("log", base=2)
        ax.set_xticks(list(NUM_UAVS.values()), [str(v) for v in NUM_UAVS.values()])
        ax.set_xlabel("UAVs in the scene")
        ax.set_ylabel(lab)
    axes[0].axhline(0.95, color="0.6", lw=0.6, ls=":")
    axes[0].legend(fontsize=6)
    return fig


def _resolution_curve(out: Path, dimension: str):
    """(separation in cells, CPIs with both separate, CPIs) per configuration of the dimension."""
    from .design import RESOLUTION_SEPARATIONS_CELLS, resolution_configuration

    rows = []
    for s in RESOLUTION_SEPARATIONS_CELLS:
        m = metric_values(seed_dirs(out, "resolution", resolution_configuration(dimension, s)), "resolution")
        if m and m["cpis"].sum():
            sep = m[f"separation_{'range' if dimension == 'range' else 'rate'}_cells"]
            rows.append((float(np.mean(sep)), m["both_cpi"].sum(), m["cpis"].sum()))
    return np.array(rows).reshape(-1, 3)


@figure("multi_uav_resolution", "resolution", "range_2p0", extra=(("resolution", "doppler_2p0"),))
def fig_resolution(out: Path, plt):
    """P(two UAVs give two separate detections) against their separation in range cells (c/B) and
    range-rate cells (lambda/T_CPI), pooled over seeds and CPIs, Wilson 95 % intervals."""
    from ..detector.figures import wilson_bars

    fig, ax = plt.subplots(figsize=(COL_W, 2.3))
    for dim, label, style in (("range", "excess range (cell c/B = 8.0 m)", "o-"),
                              ("doppler", "range rate (cell $\\lambda/T_{CPI}$ = 0.14 m/s)", "s--")):
        t = _resolution_curve(out, dim)
        if len(t):
            p, err = wilson_bars(t[:, 1], t[:, 2])
            ax.errorbar(t[:, 0], p, yerr=err, fmt=style, ms=4, capsize=2, label=label)
    ax.axvline(2.0, color="0.6", lw=0.6, ls=":")
    ax.set_xlabel("separation [cells]")
    ax.set_ylabel("P(two separate detections)")
    ax.set_ylim(-0.05, 1.05)
    ax.legend(fontsize=6, loc="lower right")
    ax.set_title("Hann windows: one main lobe = 2 cells (dotted), the NMS neighbourhood", fontsize=7)
    return fig

"""Figures of the multistatic geometry (paper App. "Multistatic geometry"): the final altitude per
seed of every cell, and the offline fusion proof's height error over the noise seeds."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...plugins import figure
from ...report.reading import COL_W, family_result, load_run, seed_dirs
from ..upa.figures import final_altitudes
from .metrics import CELLS


def _table(d: Path, family: str, table: str):
    return family_result(d, family).tables[table]


@figure("altitude_observability", "multistatic", "ula_1ue", extra=tuple(("multistatic", c) for _, c, _ in CELLS[1:]))
def fig_altitude_observability(out: Path, plt):
    """Final altitude of every seed by configuration, the cross-seed mean +- 1 sd, and the truth;
    each cell under the ideal profile (filled) and, where the campaign has it, its testbed twin
    (``<cell>_testbed``, open)."""
    run = load_run(seed_dirs(out, "multistatic", "ula_1ue")[0])
    z_true = float(run.table("truth").z_m.iloc[-1])
    fig, ax = plt.subplots(figsize=(COL_W, 2.7))
    labels = []
    for i, (_, conf, label) in enumerate(CELLS):
        for dx, suffix, mfc, colour, name in ((-0.17, "", None, "tab:blue", "ideal"),
                                              (0.17, "_testbed", "none", "tab:orange", "testbed")):
            if not seed_dirs(out, "multistatic", conf + suffix):
                continue
            z = final_altitudes(out, "multistatic", conf + suffix)
            jitter = np.linspace(-0.06, 0.06, len(z)) if len(z) > 1 else np.zeros(len(z))
            ax.plot(i + dx + jitter, z, "o", ms=3.2, color=colour, mfc=mfc, label=name if i == 0 else None)
            ok = z[np.isfinite(z)]
            if len(ok):
                ax.errorbar(i + dx + 0.1, ok.mean(), yerr=ok.std(ddof=1) if len(ok) > 1 else 0.0, fmt="_", ms=7,
                            capsize=2, color="k", lw=0.8)
        labels.append(label.replace(" (hybrid)", "\n(hybrid, beyond\nthe paper)"))
    ax.axhline(z_true, color="tab:green", ls="--", lw=1, label=f"truth {z_true:.0f} m")
    ax.set_xticks(range(len(CELLS)))
    ax.set_xticklabels(labels, fontsize=6)
    ax.set_ylabel("final altitude estimate [m]")
    ax.set_title("final altitude per seed; bar: mean $\\pm$ 1 sd", fontsize=7)
    ax.legend(loc="lower right", fontsize=6)
    return fig


FUSION_PANELS = (("single_pair", "one pair, no vertical aperture"), ("two_pair", "two pairs, strong GDOP"),
                 ("two_pair_colinear", "two pairs, near-colinear UE2"), ("hybrid", "hybrid: two pairs + UPA"))


@figure("fusion_height_error", "fusion", "single_pair", extra=tuple(("fusion", c) for c, _ in FUSION_PANELS[1:]))
def fig_fusion_height_error(out: Path, plt):
    """Offline fusion proof: height error along the transit over the noise seeds, per configuration.

    Median and 5-95 % band over seeds of the scored state's height error, and the filter's own
    mean +-1 sigma_z: where the band leaves the filter's sigma the height has diverged.
    """
    import pandas as pd

    fig, axes = plt.subplots(len(FUSION_PANELS), 1, figsize=(COL_W, 5.2), sharex=True)
    for ax, (conf, title) in zip(axes, FUSION_PANELS):
        st = pd.concat([_table(d, "fusion", "states") for d in seed_dirs(out, "fusion", conf)], ignore_index=True)
        g = st.groupby("t_s")
        t = np.array(sorted(st.t_s.unique()))
        q = g.dz.quantile([0.05, 0.5, 0.95]).unstack().reindex(t)
        sz = g.sigma_z_m.mean().reindex(t)
        ax.fill_between(t, q[0.05], q[0.95], color="tab:blue", alpha=0.25, lw=0, label="5-95 % of seeds")
        ax.plot(t, q[0.5], color="tab:blue", lw=1, label="median")
        ax.plot(t, sz, "k--", lw=0.7, label="filter $\\pm\\sigma_z$")
        ax.plot(t, -sz, "k--", lw=0.7)
        ax.axhline(0, color="0.6", lw=0.5)
        ax.set_title(f"{title} (N={st.seed.nunique()})", fontsize=7)
        ax.set_ylabel("height error [m]")
    axes[0].legend(loc="lower left", fontsize=6, ncol=3)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    return fig

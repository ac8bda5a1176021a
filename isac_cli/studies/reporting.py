"""Macro families and figures of the altitude studies (:mod:`.upa`, :mod:`.multistatic`).

Kept apart from the metric families because :mod:`isac_cli.report.macros` and
:mod:`isac_cli.report.figures` import :mod:`isac_cli.metrics.registry` before they define their
registries: the metric registry imports :mod:`.upa` / :mod:`.multistatic`, the two report
registries import this module at their end.

Macro families (templates/upa_numbers, multistatic_numbers, multistatic_campaign_numbers,
hybrid_numbers, multistatic_cells_table, hybrid_table):

* ``UPA`` upa/baseline (live 2x4 UPA), ``UPAula`` upa/ula (live 4-element ULA reference);
* ``UPAoff``, ``UPAoffT``, ``UPAclimb``: upa_offline/upa, transposed, climb (ideal channel);
* ``MSa`` .. ``MSd``: multistatic/ula_1ue, ula_2ue, upa_1ue, upa_2ue (the table's cells);
* ``MSfusSingle``, ``MSfusGood``, ``MSfusWeak``, ``MSfusHybrid``: fusion/... (offline proof).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..report.figures import COL_W, _run_dir, _seed_dirs, figure
from ..report.macros import macro_family
from .multistatic import CELLS
from .upa import ANGLE_SPLIT

macro_family("UPA", "upa", "baseline", doc="2x4 UPA live transit, 3-D EKF, 5 seeds")
macro_family("UPAula", "upa", "ula", doc="4-element ULA reference, same stack")
macro_family("UPAoff", "upa_offline", "upa", doc="ideal-channel 2x4 UPA, wrong-altitude start")
macro_family("UPAoffT", "upa_offline", "transposed", doc="ideal-channel 4x2 (transposed) UPA")
macro_family("UPAclimb", "upa_offline", "climb", doc="ideal-channel 2x4 UPA, climbing target")
for _fam, _conf, _label in CELLS:
    macro_family(_fam, "multistatic", _conf, doc=f"multistatic cell {_label}, 5 seeds")
macro_family("MSfusSingle", "fusion", "single_pair", doc="offline: one 3-D pair, no vertical aperture")
macro_family("MSfusGood", "fusion", "two_pair", doc="offline: two pairs, strong GDOP")
macro_family("MSfusWeak", "fusion", "two_pair_colinear", doc="offline: two pairs, near-colinear UE2")
macro_family("MSfusHybrid", "fusion", "hybrid", doc="offline: two pairs + UPA elevation")


def _family(d: Path, family: str):
    """One metric family of one run directory (only that family is computed)."""
    from ..metrics.registry import compute_family
    from ..report.aggregate import load_run

    return compute_family(family, load_run(d))


def _family_table(d: Path, family: str, table: str):
    return _family(d, family).tables[table]


@figure("upa_angle_vs_geometry", "upa")
def fig_upa_angle_vs_geometry(out: Path, plt):
    """Per-CPI azimuth and elevation error along the transit (first seed), segments shaded."""
    from ..metrics.registry import compute_family
    from ..report.aggregate import load_run

    run = load_run(_run_dir(out, "upa"))
    e = compute_family("upa_angles", run).tables["angles"]
    e = e[e.pair == 0]
    t = run.table("truth")
    t = t[t.pair == 0]
    seg = ANGLE_SPLIT.segment(t.azimuth_deg)
    fig, axes = plt.subplots(2, 1, figsize=(COL_W, 3.4), sharex=True)
    for ax, col, lab in ((axes[0], "azimuth_err_deg", "azimuth error [deg]"),
                         (axes[1], "elevation_err_deg", "elevation error [deg]")):
        lo, hi = float(np.nanmin(e[col])), float(np.nanmax(e[col]))
        pad = 0.1 * max(hi - lo, 1e-3)
        for name, colour in (("endfire", "tab:green"), ("broadside", "tab:red")):
            ax.fill_between(t.y_m, lo - pad, hi + pad, where=seg == name, color=colour, alpha=0.12, lw=0,
                            label=name if ax is axes[0] else None)
        ax.axhline(0, color="0.6", lw=0.6)
        ax.plot(e.y_m, e[col], "o", ms=2.5, color="tab:blue")
        ax.set_ylim(lo - pad, hi + pad)
        ax.set_ylabel(lab)
    axes[0].set_title(f"{run.record['campaign']}/{run.record['configuration']}, seed {run.record['seed']}")
    axes[0].legend(loc="upper right", ncol=2)
    axes[1].set_xlabel("UAV north coordinate y [m]")
    return fig


def _final_altitudes(out: Path, campaign: str, conf: str) -> np.ndarray:
    """Final altitude [m] of every run of one configuration (the ``altitude`` family)."""
    z = []
    for d in _seed_dirs(out, campaign, conf):
        rows = [r for r in _family(d, "altitude").rows
                if r["metric"] == "final_altitude_m" and r["target"] == "*"]
        z.append(rows[0]["value"] if rows else np.nan)
    return np.array(z, float)


@figure("altitude_observability", "multistatic", "ula_1ue", extra=tuple(("multistatic", c) for _, c, _ in CELLS[1:]))
def fig_altitude_observability(out: Path, plt):
    """Final altitude of every seed by configuration, the cross-seed mean +- 1 sd, and the truth."""
    from ..report.aggregate import load_run

    run = load_run(_seed_dirs(out, "multistatic", "ula_1ue")[0])
    z_true = float(run.table("truth").z_m.iloc[-1])
    fig, ax = plt.subplots(figsize=(COL_W, 2.6))
    labels = []
    for i, (_, conf, label) in enumerate(CELLS):
        z = _final_altitudes(out, "multistatic", conf)
        jitter = np.linspace(-0.15, 0.15, len(z)) if len(z) > 1 else np.zeros(len(z))
        ax.plot(i + jitter, z, "o", ms=3.5, color="tab:blue" if i < 3 else "tab:purple")
        ok = z[np.isfinite(z)]
        if len(ok):
            ax.errorbar(i + 0.3, ok.mean(), yerr=ok.std(ddof=1) if len(ok) > 1 else 0.0, fmt="_", ms=10, capsize=3,
                        color="k")
        labels.append(label.replace(" (hybrid)", "\n(hybrid, beyond\nthe paper)"))
    ax.axhline(z_true, color="tab:green", ls="--", lw=1, label=f"truth {z_true:.0f} m")
    ax.set_xticks(range(len(CELLS)))
    ax.set_xticklabels(labels, fontsize=6)
    ax.set_ylabel("final altitude estimate [m]")
    ax.set_title("final altitude per seed; bar: mean $\\pm$ 1 sd")
    ax.legend(loc="best")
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
        st = pd.concat([_family_table(d, "fusion", "states") for d in _seed_dirs(out, "fusion", conf)], ignore_index=True)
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


@figure("upa_ideal_observability", "upa_offline", "upa", extra=(("upa_offline", "transposed"), ("upa_offline", "climb")))
def fig_upa_ideal(out: Path, plt):
    """Ideal channel: height error of the 3-D EKF from the wrong start (2x4 and 4x2 arrays), and
    the climbing target's tracked elevation against the truth."""
    fig, axes = plt.subplots(2, 1, figsize=(COL_W, 3.6))
    for conf, style in (("upa", "-"), ("transposed", "--")):
        st = _family_table(_run_dir(out, "upa_offline", conf), "upa_ideal", "states")
        axes[0].plot(st.t_s, st.dz, style, lw=1, label={"upa": "2x4", "transposed": "4x2 (transposed)"}[conf])
    axes[0].axhline(0, color="0.6", lw=0.5)
    axes[0].set_xlabel("time [s]")
    axes[0].set_ylabel("height error [m]")
    axes[0].legend(loc="lower right")
    st = _family_table(_run_dir(out, "upa_offline", "climb"), "upa_ideal", "states")
    det = _family_table(_run_dir(out, "upa_offline", "climb"), "upa_ideal", "detections")
    axes[1].plot(st.t_s, st.elevation_true_deg, "-", color="tab:green", label="truth")
    axes[1].plot(det.t_s, det.elevation_deg, "o", ms=2, color="tab:orange", label="per-CPI estimate")
    axes[1].plot(st.t_s, st.elevation_track_deg, "-", color="tab:blue", lw=1, label="track")
    axes[1].set_xlabel("time [s]")
    axes[1].set_ylabel("elevation at the gNB [deg]")
    axes[1].legend(loc="lower right")
    fig.tight_layout()
    return fig

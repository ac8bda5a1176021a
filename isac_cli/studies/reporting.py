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
    """Final altitude of every seed by configuration, the cross-seed mean +- 1 sd, and the truth;
    each cell under the ideal profile (filled) and, where the campaign has it, its testbed twin
    (``<cell>_testbed``, open)."""
    from ..report.aggregate import load_run

    run = load_run(_seed_dirs(out, "multistatic", "ula_1ue")[0])
    z_true = float(run.table("truth").z_m.iloc[-1])
    fig, ax = plt.subplots(figsize=(COL_W, 2.7))
    labels = []
    for i, (_, conf, label) in enumerate(CELLS):
        for dx, suffix, mfc, colour, name in ((-0.17, "", None, "tab:blue", "ideal"),
                                              (0.17, "_testbed", "none", "tab:orange", "testbed")):
            if not _seed_dirs(out, "multistatic", conf + suffix):
                continue
            z = _final_altitudes(out, "multistatic", conf + suffix)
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


def _sweep_cells(out: Path, campaign: str = "placement_sweep"):
    """Per configuration of the sweep: array kind, UE2 (x, y), gate, the seeds' final altitudes and
    height RMSEs (``altitude`` family)."""
    import pandas as pd

    from ..report.aggregate import load_run

    rows = []
    for conf_dir in sorted((Path(out) / "runs" / campaign).glob("*")):
        for d in sorted(conf_dir.glob("seed-*")):
            run = load_run(d)
            m = {r["metric"]: r["value"] for r in _family(d, "altitude").rows if r["target"] == "*"}
            c = run.config
            rows.append({"configuration": conf_dir.name, "array": c.gnb.array.kind, "x_m": c.ues[1].position_m[0],
                         "y_m": c.ues[1].position_m[1], "gate_m": c.sensing.range_gate_m[1],
                         "final_altitude_m": m.get("final_altitude_m", np.nan),
                         "height_rmse_m": m.get("height_rmse_m", np.nan)})
    return pd.DataFrame(rows)


@figure("placement_heatmap", "placement_sweep", "ula_x-60_y-50")
def fig_placement_heatmap(out: Path, plt):
    """Where a second UE pins altitude: per UE2 placement, the mean height RMSE over seeds (colour,
    log scale, one scale for both panels) with the cross-seed std of the final altitude and the
    cell's range gate (text); ULA (range diversity alone) and UPA (the hybrid); gNB, UE1 and the
    transit drawn in."""
    from matplotlib.colors import LogNorm

    from ..report.aggregate import load_run

    cells = _sweep_cells(out)
    g = cells.groupby(["array", "x_m", "y_m"]).agg(sd=("final_altitude_m", lambda v: v.std(ddof=1)),
                                                    rmse=("height_rmse_m", "mean"), gate=("gate_m", "first"),
                                                    n=("final_altitude_m", "size")).reset_index()
    run = load_run(sorted((Path(out) / "runs" / "placement_sweep").glob("*/seed-*"))[0])
    c = run.config
    xs, ys = np.sort(g.x_m.unique()), np.sort(g.y_m.unique())
    ok = g.rmse[np.isfinite(g.rmse) & (g.rmse > 0)]
    norm = LogNorm(vmin=float(ok.min()), vmax=float(ok.max()))
    fig, axes = plt.subplots(1, 2, figsize=(2 * COL_W, 2.9), sharey=True)
    for ax, (kind, title) in zip(axes, (("ula", "ULA + 2 UEs (range diversity)"), ("upa", "UPA + 2 UEs (hybrid)"))):
        s = g[g.array == kind]
        grid = np.full((len(ys), len(xs)), np.nan)
        for r in s.itertuples():
            grid[np.searchsorted(ys, r.y_m), np.searchsorted(xs, r.x_m)] = r.rmse
        dx = np.diff(xs).min() if len(xs) > 1 else 40.0
        dy = np.diff(ys).min() if len(ys) > 1 else 40.0
        im = ax.imshow(grid, origin="lower", cmap="viridis", norm=norm, aspect="auto",
                       extent=[xs[0] - dx / 2, xs[-1] + dx / 2, ys[0] - dy / 2, ys[-1] + dy / 2])
        for r in s.itertuples():
            light = np.isfinite(r.rmse) and norm(r.rmse) < 0.6
            ax.text(r.x_m, r.y_m + 9, f"{r.rmse:.2f} m", ha="center", va="center", fontsize=6,
                    color="w" if light else "k", weight="bold")
            ax.text(r.x_m, r.y_m - 6, f"sd {r.sd:.2f}\ngate {r.gate:.0f}", ha="center", va="center", fontsize=5,
                    color="w" if light else "k")
        tr = c.targets[0].trajectory
        ax.plot([tr.start_m[0], tr.end_m[0]], [tr.start_m[1], tr.end_m[1]], "r-", lw=1.2, label="UAV transit")
        ax.plot(*c.gnb.position_m[:2], "k^", ms=6, label="gNB")
        ax.plot(*c.ues[0].position_m[:2], "ws", mec="k", ms=5, label="UE1")
        ax.set_title(f"{title}, N={int(s.n.max()) if len(s) else 0} seeds", fontsize=7)
        ax.set_xlabel("UE2 x (east) [m]")
        ax.set_xlim(min(xs[0] - dx / 2, c.gnb.position_m[0] - 5), xs[-1] + dx / 2)
    axes[0].set_ylabel("UE2 y (north) [m]")
    h, lab = axes[0].get_legend_handles_labels()
    fig.legend(h, lab, loc="lower center", ncol=3, fontsize=6, bbox_to_anchor=(0.42, -0.12), frameon=False)
    fig.colorbar(im, ax=list(axes), label="mean height RMSE [m]", pad=0.02)
    return fig


# the paper's text (App. UPA): "All five seeds settle between 48.9 and 49.3 m against a 55 m target".
# A reference band drawn in the altitude-bias figure, labelled as the paper's; never a fitted value.
PAPER_UPA_FINAL_ALTITUDE_M = (48.9, 49.3)

BIAS_LIVE = (("upa", "baseline", "UPA\nideal"), ("upa", "testbed", "UPA\ntestbed"),
             ("altitude_mechanisms", "upa_1ue_testbed_offset", "UPA\n-8 m bias\nonly"),
             ("altitude_mechanisms", "upa_1ue_testbed_spread", "UPA\n2.3 m spread\nonly"),
             ("altitude_mechanisms", "upa_1ue_testbed_jitter", "UPA\njitter\nonly"),
             ("multistatic", "upa_2ue_testbed", "hybrid\ntestbed"),
             ("altitude_mechanisms", "ula_2ue_cone", "ULA 2 UE\nstrongest,\ncone"))


@figure("altitude_bias", "altitude_bias", "baseline", extra=tuple((c, k) for c, k, _ in BIAS_LIVE))
def fig_altitude_bias(out: Path, plt):
    """(a) Live final altitude of every seed against the truth and the paper's UPA band; (b) on the
    ideal channel, the final height error each candidate mechanism produces: the elevation-scale
    error as a curve, the ground-reflected echo and the phase-centre reference as points."""
    from ..report.aggregate import load_run

    z_true = float(load_run(_run_dir(out, "upa")).table("truth").z_m.iloc[-1])
    fig, axes = plt.subplots(1, 2, figsize=(2 * COL_W, 2.6), gridspec_kw={"width_ratios": [1.1, 1]})
    ax = axes[0]
    lo, hi = PAPER_UPA_FINAL_ALTITUDE_M
    ax.axhspan(lo, hi, color="tab:red", alpha=0.2, lw=0, label="paper: UPA seeds (text)")
    ax.axhline(z_true, color="tab:green", ls="--", lw=1, label=f"truth {z_true:.0f} m")
    for i, (camp, conf, label) in enumerate(BIAS_LIVE):
        z = _final_altitudes(out, camp, conf)
        ax.plot(i + np.linspace(-0.15, 0.15, len(z)), z, "o", ms=3, color="tab:blue")
    ax.set_xticks(range(len(BIAS_LIVE)))
    ax.set_xticklabels([lab for _, _, lab in BIAS_LIVE], fontsize=5.5)
    ax.set_ylabel("final altitude, live runs [m]")
    ax.legend(loc="lower left", fontsize=6)
    v = _family_table(_run_dir(out, "altitude_bias"), "altitude_bias", "variants").set_index("variant")
    ax = axes[1]
    sc = v[v.index.str.startswith("scale_")]
    s = np.array([float(n.split("_")[1]) for n in sc.index])
    o = np.argsort(s)
    ax.plot(100 * (s[o] - 1), sc.final_height_error_m.to_numpy()[o], "o-", color="tab:blue", ms=3,
            label="elevation-scale error")
    marks = (("ground_tm_dry", "ground echo TM, dry", "v"), ("ground_te_dry", "ground echo TE, dry", "^"),
             ("ground_tm_concrete", "ground echo TM, concrete", "<"), ("ground_te_concrete", "ground echo TE, concrete", ">"),
             ("phase_centre_bottom_row", "reference at bottom row", "s"))
    for name, label, mk in marks:
        if name in v.index:
            ax.plot(0, v.loc[name, "final_height_error_m"], mk, ms=4, label=label)
    ax.axhspan(lo - z_true, hi - z_true, color="tab:red", alpha=0.2, lw=0)
    ax.axhline(0, color="0.6", lw=0.5)
    ax.set_xlabel("elevation-scale error [%]")
    ax.set_ylabel("final height error, ideal channel [m]")
    ax.legend(loc="upper left", fontsize=5.5)
    fig.tight_layout()
    return fig

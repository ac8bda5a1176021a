"""Figures of the planar-array studies (paper App. "Elevation sensing with a planar array"): the
per-CPI angle errors along the transit, the ideal-channel observability harness, and what could
bias the UPA's altitude. Each reads stored family tables only."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...plugins import figure
from ...report.reading import COL_W, family_result, load_run, run_dir, seed_dirs
from .metrics import ANGLE_SPLIT


def _table(d: Path, family: str, table: str):
    return family_result(d, family).tables[table]


@figure("upa_angle_vs_geometry", "upa")
def fig_upa_angle_vs_geometry(out: Path, plt):
    """Per-CPI azimuth and elevation error along the transit (first seed), segments shaded."""
    run = load_run(run_dir(out, "upa"))
    e = family_result(run_dir(out, "upa"), "upa_angles").tables["angles"]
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


def final_altitudes(out: Path, campaign: str, conf: str) -> np.ndarray:
    """Final altitude [m] of every run of one configuration (the ``altitude`` family)."""
    z = []
    for d in seed_dirs(out, campaign, conf):
        rows = [r for r in family_result(d, "altitude").rows
                if r["metric"] == "final_altitude_m" and r["target"] == "*"]
        z.append(rows[0]["value"] if rows else np.nan)
    return np.array(z, float)


@figure("upa_ideal_observability", "upa_offline", "upa", extra=(("upa_offline", "transposed"), ("upa_offline", "climb")))
def fig_upa_ideal(out: Path, plt):
    """Ideal channel: height error of the 3-D EKF from the wrong start (2x4 and 4x2 arrays), and
    the climbing target's tracked elevation against the truth."""
    fig, axes = plt.subplots(2, 1, figsize=(COL_W, 3.6))
    for conf, style in (("upa", "-"), ("transposed", "--")):
        st = _table(run_dir(out, "upa_offline", conf), "upa_ideal", "states")
        axes[0].plot(st.t_s, st.dz, style, lw=1, label={"upa": "2x4", "transposed": "4x2 (transposed)"}[conf])
    axes[0].axhline(0, color="0.6", lw=0.5)
    axes[0].set_xlabel("time [s]")
    axes[0].set_ylabel("height error [m]")
    axes[0].legend(loc="lower right")
    st = _table(run_dir(out, "upa_offline", "climb"), "upa_ideal", "states")
    det = _table(run_dir(out, "upa_offline", "climb"), "upa_ideal", "detections")
    axes[1].plot(st.t_s, st.elevation_true_deg, "-", color="tab:green", label="truth")
    axes[1].plot(det.t_s, det.elevation_deg, "o", ms=2, color="tab:orange", label="per-CPI estimate")
    axes[1].plot(st.t_s, st.elevation_track_deg, "-", color="tab:blue", lw=1, label="track")
    axes[1].set_xlabel("time [s]")
    axes[1].set_ylabel("elevation at the gNB [deg]")
    axes[1].legend(loc="lower right")
    fig.tight_layout()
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
    z_true = float(load_run(run_dir(out, "upa")).table("truth").z_m.iloc[-1])
    fig, axes = plt.subplots(1, 2, figsize=(2 * COL_W, 2.6), gridspec_kw={"width_ratios": [1.1, 1]})
    ax = axes[0]
    lo, hi = PAPER_UPA_FINAL_ALTITUDE_M
    ax.axhspan(lo, hi, color="tab:red", alpha=0.2, lw=0, label="paper: UPA seeds (text)")
    ax.axhline(z_true, color="tab:green", ls="--", lw=1, label=f"truth {z_true:.0f} m")
    for i, (camp, conf, label) in enumerate(BIAS_LIVE):
        z = final_altitudes(out, camp, conf)
        ax.plot(i + np.linspace(-0.15, 0.15, len(z)), z, "o", ms=3, color="tab:blue")
    ax.set_xticks(range(len(BIAS_LIVE)))
    ax.set_xticklabels([lab for _, _, lab in BIAS_LIVE], fontsize=5.5)
    ax.set_ylabel("final altitude, live runs [m]")
    ax.legend(loc="lower left", fontsize=6)
    v = _table(run_dir(out, "altitude_bias"), "altitude_bias", "variants").set_index("variant")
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

"""Figures of the paper's Appendix "Detector characterization", drawn from the runs' stored
tables and the pooled nodes of :mod:`.metrics` (nothing is recomputed here).

* ``detector_pd``: (a) P_D versus the rendered mean bistatic RCS, (b) P_D versus excess bistatic
  range at the operating point and pooled over the levels above it (Fig. detpd);
* ``detector_speed``: P_D versus crossing speed (Fig. detspeed);
* ``cfar_roc``: P_D versus realized P_FA for CA / OS / GO with the nominal and matched
  operating points (Fig. cfarroc);
* ``detector_margins``: the held-out raw-margin histogram with the empirical, closed-form and
  calibrated thresholds, and its survival function against the single-look and Gamma(L)
  theories.

Error bars are 95 % Wilson score intervals of the pooled counts.

``isac calibrate cfar [--out OUT]`` prints the offset learned on the pooled learning seeds of
``detector_pfa`` (step 1 of the two-step calibration, see ``campaigns/detector_pfa.yaml``) and
the pooled results of the four detector campaigns (:func:`learned_offset`, :func:`summary`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ...metrics.stats import wilson_interval
from ...plugins import figure, pooled_node_name
from ...report.reading import COL_W, campaign_run_dirs, load_run, pooled_result
from ..cfar.figures import roc_summary
from . import metrics as dm


def runs_of(out: Path, campaign: str) -> list:
    return [load_run(d) for d in campaign_run_dirs(out, campaign)]


def _db(v: float) -> str:
    """Signed whole-dB label (no "-0")."""
    s = f"{v:+.0f}"
    return "+0" if s == "-0" else s


def wilson_bars(k: np.ndarray, n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Point estimates and asymmetric (2, m) error bars of proportions k/n."""
    p = np.where(n > 0, k / np.maximum(n, 1), np.nan)
    ci = np.array([wilson_interval(int(a), int(b)) if b else (np.nan, np.nan) for a, b in zip(k, n)]).T
    return p, np.vstack([p - ci[0], ci[1] - p])


def pd_by_configuration(runs: list) -> pd.DataFrame:
    """Per configuration: pooled detected / observable CPIs, rendered RCS, speed, rank, and the
    per-CPI table of all its seeds (``cpi`` column of DataFrames)."""
    rows = []
    for r in runs:
        res = r.family_result("detector_pd")
        m = {x["metric"]: x["value"] for x in res.rows if x["pair"] == -1 and x["target"] == "*"}
        if not m:
            continue
        rows.append({"configuration": r.record["configuration"], "seed": r.record["seed"], **m,
                     "table": res.tables["pd_cpi"]})
    if not rows:
        return pd.DataFrame()
    df = pd.DataFrame(rows)
    g = df.groupby("configuration", sort=False)
    out = g.agg(k=("detected_cpi", "sum"), n=("observable_cpi", "sum"), rcs_dbsm=("rendered_rcs_dbsm", "mean"),
                speed_mps=("speed_mps", "mean"), clutter_rank=("clutter_rank", "first"),
                range_cell_m=("range_cell_m", "first")).reset_index()
    out["cpi"] = [pd.concat(list(g.get_group(c).table), ignore_index=True) for c in out.configuration]
    return out


@figure("detector_pd", "detector_pd", "rcs_0")
def fig_detector_pd(out: Path, plt):
    """(a) P_D vs rendered mean bistatic RCS; (b) P_D vs excess bistatic range (bins of one range
    resolution cell) at the operating point and pooled over the levels above it."""
    t = pd_by_configuration(runs_of(out, "detector_pd"))
    op = t[t.configuration == "rcs_0"].iloc[0]
    ladder = t[t.clutter_rank == op.clutter_rank].sort_values("rcs_dbsm")
    fig, axes = plt.subplots(1, 2, figsize=(2 * COL_W, 2.4))
    ax = axes[0]
    ax.axvspan(-20, -10, color="0.9", label="small-UAV regime")
    p, err = wilson_bars(ladder.k.to_numpy(), ladder.n.to_numpy())
    ax.errorbar(ladder.rcs_dbsm, p, yerr=err, fmt="o-", color="tab:blue", ms=4, capsize=2)
    ax.set_xlabel("rendered mean bistatic RCS [dBsm]")
    ax.set_ylabel("$P_D$ (observable CPIs)")
    ax.set_ylim(min(0.0, np.nanmin(p - err[0]) - 0.05), 1.05)
    ax.set_title(f"(a) {len(ladder)} levels, {int(op.n)} CPIs per level")
    ax.legend(loc="lower right")
    ax = axes[1]
    cell = float(op.range_cell_m)
    high = ladder[ladder.rcs_dbsm > op.rcs_dbsm]
    for lab, frames, style in ((f"{_db(op.rcs_dbsm)} dBsm (operating point)", [op.cpi], "o-"),
                               (f"pooled {', '.join(_db(v) for v in high.rcs_dbsm)} dBsm", list(high.cpi), "s--")):
        if not frames:
            continue
        c = pd.concat(frames, ignore_index=True)
        b = np.floor(c.excess_range_m / cell).astype(int)
        g = c.groupby(b).detected.agg(["sum", "count"])
        p, err = wilson_bars(g["sum"].to_numpy(), g["count"].to_numpy())
        ax.errorbar((g.index.to_numpy() + 0.5) * cell, p, yerr=err, fmt=style, ms=4, capsize=2, label=lab)
    ax.set_xlabel(f"true excess bistatic range [m] (bins of {cell:.1f} m)")
    ax.set_ylabel("$P_D$")
    ax.set_ylim(axes[0].get_ylim())
    ax.set_title("(b) versus range")
    ax.legend(loc="lower right")
    fig.subplots_adjust(wspace=0.3)
    return fig


@figure("detector_margins", "detector_pfa")
def fig_detector_margins(out: Path, plt):
    """Held-out target-absent raw-margin histogram with the three thresholds, and its survival
    function (realized P_FA vs threshold) against the single-look and Gamma(L) theories."""
    from ...phy import cfar as cf
    from ...phy.cfar_theory import pfa_os_gamma

    runs = [r for r in runs_of(out, "detector_pfa") if not r.config.targets]
    held = [r for r in runs if dm.calibration_role(r) == "heldout"] or runs
    counts = sum((dm.margin_counts(r.table("margins")) for r in held), np.zeros(len(dm.EDGES_DB) - 1, np.int64))
    cfg = held[0].config
    thr = dm.thresholds_db(cfg)
    det = dm.detector_of(cfg)
    n_ref, k = det.window.num_ref, cf.os_rank(det.window, det.percentile)
    looks = dm.num_looks(cfg)
    fig, axes = plt.subplots(1, 2, figsize=(2 * COL_W, 2.4))
    lo = dm.EDGES_DB[:-1]
    nz = np.flatnonzero(counts)
    sl = slice(max(nz[0] - 20, 0), min(nz[-1] + 40, len(counts)))
    axes[0].step(lo[sl], counts[sl], where="post", color="0.3", lw=0.8)
    axes[0].set_yscale("log")
    axes[0].set_xlabel("raw CFAR margin $10\\log_{10}(P/X_{(k)})$ [dB]")
    axes[0].set_ylabel(f"cells per 0.05 dB ({len(held)} seeds)")
    marks = (("empirical", "empirical $\\alpha=1$", "tab:red"), ("closed_form", "closed-form $\\alpha_{OS}$", "tab:blue"),
             ("calibrated", "calibrated", "tab:green"))
    for ax in axes:
        for key, lab, col in marks:
            ax.axvline(thr[key], color=col, lw=1, label=f"{lab}: {thr[key]:.2f} dB")
    axes[0].legend(loc="upper right", fontsize=6)
    tail = dm.tail_counts(counts) / counts.sum()
    e = dm.EDGES_DB
    keep = (tail > 0) & (e > lo[sl][0])
    axes[1].semilogy(e[keep], tail[keep], "-", color="0.2", label="realized (held out)")
    grid = np.linspace(max(lo[sl][0], -3.0), thr["closed_form"] + 1.0, 60)
    axes[1].semilogy(grid, [cf.pfa_os(10 ** (g / 10), n_ref, k) for g in grid], ":", color="tab:blue",
                     label="single-look theory")
    axes[1].semilogy(grid, [pfa_os_gamma(10 ** (g / 10), n_ref, k, looks) for g in grid], "--", color="tab:purple",
                     label=f"Gamma({looks}) i.i.d. theory")
    axes[1].axhline(cfg.sensing.cfar.pfa, color="0.6", lw=0.8)
    axes[1].set_ylim(max(0.3 / counts.sum(), 1e-9), 1.0)
    axes[1].set_xlim(grid[0], grid[-1])
    axes[1].set_xlabel("threshold $10\\log_{10}\\alpha$ [dB]")
    axes[1].set_ylabel("$P_{FA}$")
    axes[1].legend(loc="lower left", fontsize=6)
    fig.subplots_adjust(wspace=0.3)
    return fig


# -- isac calibrate cfar: the two-step calibration and a printed summary -------------------------

def learned_offset(out: Path, profile: str | None = None) -> dict:
    """Pooled learning / held-out result of ``detector_pfa`` under ``out`` (its pooled node; with
    ``profile``, the node pooling that profile's twins, ``detector_pfa@<profile>``, unless it is
    the campaign's main profile)."""
    try:  # detector_pfa's configurations are ideal: its main profile
        res = pooled_result(out, "detector_pfa", pooled_node_name("detector_pfa", None if profile in (None, "ideal")
                                                                  else profile))
    except FileNotFoundError:
        return {}
    return {r["metric"]: r["value"] for r in res.rows}


def summary(out: Path) -> str:
    """Pooled results of the four detector campaigns with Wilson intervals (text)."""
    lines = []
    m = learned_offset(out)
    if m:
        lines.append(f"detector_pfa: learned offset {m.get('learned_offset_db', float('nan')):+.3f} dB "
                     f"(manifest {m.get('manifest_offset_db', float('nan')):+.3f}); held-out cells "
                     f"{m.get('heldout_cells', 0):.0f} over {m.get('heldout_runs', 0):.0f} seeds")
        for name in ("empirical", "closed_form", "gamma_exact", "calibrated"):
            lines.append(f"  held-out P_FA {name:12s} {m.get(f'heldout_pfa_{name}', np.nan):.3e} "
                         f"[{m.get(f'heldout_pfa_{name}_lo', np.nan):.3e}, {m.get(f'heldout_pfa_{name}_hi', np.nan):.3e}]")
    for camp in ("detector_pd", "detector_speed"):
        t = pd_by_configuration(runs_of(out, camp))
        for _, r in t.iterrows():
            lo, hi = wilson_interval(int(r.k), int(r.n))
            lines.append(f"{camp}/{r.configuration}: P_D {r.k / r.n:.3f} [{lo:.3f}, {hi:.3f}] ({int(r.k)}/{int(r.n)}), "
                         f"RCS {r.rcs_dbsm:+.2f} dBsm, v {r.speed_mps:.1f} m/s, K_c {int(r.clutter_rank)}")
    try:
        s, _ = roc_summary(pooled_result(out, "cfar_compare", "cfar_compare"))
    except FileNotFoundError:
        s = {}
    for kind, v in s.items():
        lines.append(f"cfar_compare/{kind}: ratio at nominal 1e-4 {v['pfa_ratio_nominal_em4']:.3g} "
                     f"[{v['pfa_ratio_nominal_em4_lo']:.3g}, {v['pfa_ratio_nominal_em4_hi']:.3g}]; ratio at nominal 1e-2 "
                     f"{v['pfa_ratio_nominal_em2']:.3g}; P_D matched 1e-2/1e-3/1e-4 {v['pd_matched_em2']:.3f} / "
                     f"{v['pd_matched_em3']:.3f} / {v['pd_matched_em4']:.3f} (lower bound at 1e-4 "
                     f"{v['pd_matched_em4_lo']:.3f}), {int(v['observable_cpi'])} CPIs")
    return "\n".join(lines)

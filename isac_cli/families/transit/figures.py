"""Figures of the transit campaigns (flat LOS, street canyon): the range-Doppler map before and
after deflation, the measurement signature along the transit, error against bistatic angle, the
track overlay, identity switches, and flat LOS against the canyon (paper Sec. Detection and
Tracking Performance, App. Street-Canyon). Each reads stored tables only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ...plugins import figure
from ...report.reading import COL_W, family_result, load_run, run_dir, seed_dirs


def _errors(d: Path) -> pd.DataFrame:
    return family_result(d, "measurement").tables.get("errors", pd.DataFrame())


def _switches(d: Path) -> pd.DataFrame:
    return family_result(d, "tracking").tables.get("switches", pd.DataFrame())


@figure("rd_map_cpi0", "flat_los")
def fig_rd_map(out: Path, plt):
    """Range-Doppler power of the first stored snapshot CPI before and after deflation."""
    run = load_run(run_dir(out, "flat_los"))
    if not run.has("rd_snapshot") or not len(run.table("rd_snapshot")):
        raise FileNotFoundError("flat_los: no rd_snapshot artifact (set sensing.rd_snapshot_cpis)")
    snap = run.table("rd_snapshot")
    snap = snap[(snap.cpi == snap.cpi.min()) & (snap.pair == 0)]
    names = list(dict.fromkeys(snap.deflation))
    fig, axes = plt.subplots(1, len(names), figsize=(2 * COL_W, 2.4), sharey=True, squeeze=False)
    axes = axes[0]
    ref = None
    for ax, name in zip(axes, names):
        s = snap[snap.deflation == name]
        rng = np.sort(s.range_m.unique())
        rate = np.sort(s.range_rate_mps.unique())
        img = s.pivot(index="range_rate_mps", columns="range_m", values="power").to_numpy()
        ref = np.median(img) if ref is None else ref  # one reference: the deflation's effect shows
        db = 10 * np.log10(img / ref)
        im = ax.imshow(db, aspect="auto", origin="lower", extent=[rng[0], rng[-1], rate[0], rate[-1]],
                       cmap="viridis", vmin=float(np.percentile(db, 5)), vmax=float(db.max()))
        det = run.table("detections")
        d0 = det[(det.cpi == s.cpi.iloc[0]) & (det.pair == 0) & (det["rank"] == 0)]
        ax.plot(d0.excess_range_m, d0.range_rate_mps, "r+", ms=8, label="detection 0")
        ax.set_title(f"CPI {int(s.cpi.iloc[0])}: " + ("before deflation" if name == "none" else f"after {name} deflation"))
        ax.set_xlabel("excess bistatic range [m]")
    axes[0].set_ylabel("bistatic range rate [m/s]")
    fig.colorbar(im, ax=list(axes), label="power over raw-map median [dB]")
    axes[-1].legend(loc="upper right")
    return fig


@figure("measurement_signature", "flat_los")
def fig_signature(out: Path, plt):
    d = run_dir(out, "flat_los")
    e = _errors(d)
    t = load_run(d).table("truth")
    t = t[t.pair == 0]
    e = e[e.pair == 0]
    fig, axes = plt.subplots(3, 1, figsize=(COL_W, 4.2), sharex=True)
    for ax, col, lab in ((axes[0], "excess_range_m", "excess range [m]"),
                         (axes[1], "range_rate_mps", "range rate [m/s]"),
                         (axes[2], "azimuth_deg", "azimuth [deg]")):
        ax.plot(t.y_m, t[col], "-", color="tab:green", label="truth")
        ax.plot(e.y_m, e[col], "o", ms=2.5, color="tab:orange", label="detection 0")
        ax.set_ylabel(lab)
    axes[0].legend()
    axes[2].set_xlabel("UAV north coordinate y [m]")
    return fig


def _pooled_errors(out: Path, campaign: str, conf: str = "baseline") -> pd.DataFrame:
    frames = [_errors(d) for d in seed_dirs(out, campaign, conf)]
    if not frames:
        raise FileNotFoundError(f"{campaign}/{conf}: no runs (run `isac run campaigns/{campaign}.yaml` first)")
    return pd.concat(frames, ignore_index=True)


@figure("error_vs_bistatic_angle", "flat_los")
def fig_err_vs_beta(out: Path, plt):
    e = _pooled_errors(out, "flat_los")
    fig, axes = plt.subplots(3, 1, figsize=(COL_W, 4.2), sharex=True)
    bins = np.linspace(e.bistatic_angle_deg.min(), e.bistatic_angle_deg.max(), 7)
    mid = 0.5 * (bins[1:] + bins[:-1])
    for ax, col, lab in ((axes[0], "range_err_m", "|range error| [m]"), (axes[1], "range_rate_err_mps", "|rate error| [m/s]"),
                         (axes[2], "azimuth_err_deg", "|azimuth error| [deg]")):
        a = e[col].abs()
        ax.plot(e.bistatic_angle_deg, a, ".", ms=2, alpha=0.5, color="0.5")
        idx = np.digitize(e.bistatic_angle_deg, bins[1:-1])
        ax.plot(mid, [a[idx == i].mean() for i in range(len(mid))], "o-", color="tab:blue", ms=3, label="binned mean")
        ax.set_ylabel(lab)
    axes[0].legend()
    axes[2].set_xlabel("bistatic angle [deg]")
    return fig


def _scene_axes(ax, run):
    rec = run.record
    g = rec["config"]["gnb"]["position_m"]
    from matplotlib.patches import Rectangle

    for b in rec["scene"].get("buildings", []):
        ax.add_patch(Rectangle((b["x_m"][0], b["y_m"][0]), b["x_m"][1] - b["x_m"][0], b["y_m"][1] - b["y_m"][0],
                               color="0.85"))
    ax.plot(g[0], g[1], "k^", ms=6, label="gNB")
    for k, ue in enumerate(rec["config"]["ues"]):
        u = ue["position_m"]
        ax.plot(u[0], u[1], "ks", ms=5, label="UE" if k == 0 else None)
    ax.set_xlabel("x (east) [m]")
    ax.set_ylabel("y (north) [m]")
    ax.set_aspect("equal")


def _scene_limits(ax, run, *xy, pad=10.0):
    """Axis limits covering the nodes and the plotted data, with a margin [m]."""
    rec = run.record
    pts = [rec["config"]["gnb"]["position_m"][:2]] + [u["position_m"][:2] for u in rec["config"]["ues"]]
    xs = np.concatenate([np.array(pts)[:, 0]] + [np.asarray(x, float) for x in xy[0::2]])
    ys = np.concatenate([np.array(pts)[:, 1]] + [np.asarray(y, float) for y in xy[1::2]])
    ax.set_xlim(np.nanmin(xs) - pad, np.nanmax(xs) + pad)
    ax.set_ylim(np.nanmin(ys) - pad, np.nanmax(ys) + pad)


@figure("track_overlay", "flat_los")
def fig_track_overlay(out: Path, plt):
    run = load_run(run_dir(out, "flat_los"))
    t, tr = run.table("truth"), run.table("tracks")
    tr = tr[(tr.status == "confirmed") & (tr.detection >= 0) & ~tr.bridged]
    fig, ax = plt.subplots(figsize=(COL_W, 2.6))
    _scene_axes(ax, run)
    tt = t[t.pair == 0]
    ax.plot(tt.x_m, tt.y_m, "k--", lw=1, label="truth")
    for tid, g in tr.groupby("track"):
        ax.plot(g.x_m, g.y_m, "-", lw=1, label=f"track {tid}")
    _scene_limits(ax, run, tt.x_m, tt.y_m, tr.x_m, tr.y_m)
    ax.legend(loc="upper left", ncol=2)
    return fig


@figure("id_switches", "flat_los")
def fig_id_switches(out: Path, plt):
    d = run_dir(out, "flat_los")
    run = load_run(d)
    fig, axes = plt.subplots(1, 2, figsize=(2 * COL_W, 2.4))
    _scene_axes(axes[0], run)
    tt = run.table("truth")
    tt = tt[tt.pair == 0]
    axes[0].plot(tt.x_m, tt.y_m, "k--", lw=1)
    sw = _switches(d)
    axes[0].plot(sw.x_m, sw.y_m, "rx", label=f"switches ({len(sw)})")
    _scene_limits(axes[0], run, tt.x_m, tt.y_m)
    axes[0].legend(loc="upper left")
    ys = []
    for dd in seed_dirs(out, "flat_los", "baseline"):
        ys.extend(_switches(dd).y_m.tolist())
    axes[1].hist(ys, bins=np.linspace(tt.y_m.min(), tt.y_m.max(), 12), color="tab:red")
    if not ys:
        axes[1].set_ylim(0, 1)
        axes[1].text(0.5, 0.5, "no identity switches", ha="center", va="center", transform=axes[1].transAxes)
    axes[1].set_xlabel("UAV north coordinate y at the switch [m]")
    axes[1].set_ylabel(f"switches, all seeds (N={len(ys)})")
    fig.subplots_adjust(wspace=0.35)
    return fig


@figure("flat_vs_canyon", "flat_los", extra=(("nlos", "baseline"),))
def fig_flat_vs_canyon(out: Path, plt):
    fig, axes = plt.subplots(2, 1, figsize=(COL_W, 3.4), sharex=True)
    for ax, camp, title in ((axes[0], "flat_los", "flat LOS"), (axes[1], "nlos", "street canyon")):
        run = load_run(run_dir(out, camp))
        t = run.table("truth")
        t = t[t.pair == 0]
        det = run.table("detections")
        d0 = det[(det.pair == 0) & (det["rank"] == 0)].merge(t[["cpi", "y_m"]], on="cpi")
        top = float(run.config.sensing.range_gate_m[1])
        ax.fill_between(t.y_m, 0, top, where=~t.visible.to_numpy(), color="0.9", label="echo occluded")
        ax.plot(t.y_m, t.excess_range_m, "-", color="tab:green", label="truth")
        ax.plot(d0.y_m, d0.excess_range_m, "o", ms=2.5, color="tab:orange", label="detection 0")
        ax.set_ylabel("excess range [m]")
        ax.set_ylim(0, top)
        ax.set_title(title)
    axes[0].legend(loc="lower right")
    axes[1].set_xlabel("UAV north coordinate y [m]")
    return fig

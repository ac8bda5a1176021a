"""``isac figures``: the paper's figures from the runs (PDF and PNG, column width)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..campaign.store import _atomic
from .aggregate import load_run, metrics_of_run

COL_W = 3.5  # column width [in]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"font.size": 8, "axes.labelsize": 8, "legend.fontsize": 7, "figure.dpi": 150,
                         "savefig.bbox": "tight"})
    return plt


def _save(fig, out_dir: Path, name: str) -> list[Path]:
    files = []
    for ext in ("pdf", "png"):
        p = out_dir / f"{name}.{ext}"
        _atomic(p, lambda tmp, e=ext: fig.savefig(tmp, format=e))
        files.append(p)
    return files


def _run_dir(out: Path, campaign: str, conf: str = "baseline", seed: int | None = None) -> Path:
    base = out / "runs" / campaign / conf
    dirs = sorted(base.glob("seed-*"))
    if seed is not None:
        dirs = [d for d in dirs if d.name == f"seed-{seed}"]
    if not dirs:
        raise FileNotFoundError(f"{base}: no runs (run `isac run campaigns/{campaign}.yaml` first)")
    return dirs[0]


def fig_rd_map(out: Path, plt, fig_dir: Path) -> list[Path]:
    """Range-Doppler map of CPI 0 before and after rank-K_c deflation (seed of the first run)."""
    from ..campaign.manifest import RunConfig
    from ..channel.emulator import ChannelEmulator
    from ..channel.scene import Scene
    from ..phy.pipeline import SensingPipeline

    d = _run_dir(out, "flat_los")
    rec = load_run(d)["record"]
    cfg = RunConfig.model_validate(rec["config"])
    em = ChannelEmulator(cfg, Scene.model_validate(rec["scene"]))
    h = em.cpi(0, rec["seed"])[0][0]
    fig, axes = plt.subplots(1, 2, figsize=(2 * COL_W, 2.4), sharey=True)
    for ax, rank, title in ((axes[0], 0, "before deflation"), (axes[1], cfg.sensing.clutter_rank, f"after rank-{cfg.sensing.clutter_rank} deflation")):
        scfg = cfg.sensing.model_copy(update={"clutter_rank": rank})
        phy = SensingPipeline(scfg, cfg.radio.scs_hz * cfg.srs.comb, cfg.srs.period_s, em.lam,
                              cfg.gnb.array.num_rows, cfg.gnb.array.num_cols, cfg.gnb.array.spacing_wavelengths)
        rep, _, maps = phy.process(h, 0, 0, 0.0, keep_maps=True)
        p = maps["power"]
        nr = int(120 / phy.range_bin_m)
        img = 10 * np.log10(p[:nr].T / np.median(p[:nr]))
        ext = [0, nr * phy.range_bin_m, phy.doppler_mps[0], phy.doppler_mps[-1]]
        im = ax.imshow(img, aspect="auto", origin="lower", extent=ext, cmap="viridis", vmin=-5, vmax=max(30, img.max()))
        for det in rep.detections[:1]:
            ax.plot(det.excess_range_m, det.range_rate_mps, "r+", ms=8, label="detection 0")
        ax.set_title(title)
        ax.set_xlabel("excess bistatic range [m]")
    axes[0].set_ylabel("bistatic range rate [m/s]")
    fig.colorbar(im, ax=axes, label="power over median [dB]")
    axes[1].legend(loc="upper right")
    return _save(fig, fig_dir, "rd_map_cpi0")


def fig_signature(out: Path, plt, fig_dir: Path) -> list[Path]:
    d = _run_dir(out, "flat_los")
    _, _, per = metrics_of_run(d)
    e = per["errors"]
    run = load_run(d)
    t = run["truth"]
    t = t[(t.pair == 0)]
    fig, axes = plt.subplots(3, 1, figsize=(COL_W, 4.2), sharex=True)
    for ax, tc, mc, lab in ((axes[0], "excess_range_m", "excess_range_m", "excess range [m]"),
                            (axes[1], "range_rate_mps", "range_rate_mps", "range rate [m/s]"),
                            (axes[2], "azimuth_deg", "azimuth_deg", "azimuth [deg]")):
        ax.plot(t.y_m, t[tc], "-", color="tab:green", label="truth")
        ax.plot(e.y_m, e[mc], "o", ms=2.5, color="tab:orange", label="detection 0")
        ax.set_ylabel(lab)
    axes[0].legend()
    axes[2].set_xlabel("UAV north coordinate y [m]")
    return _save(fig, fig_dir, "measurement_signature")


def _pooled_errors(out: Path, campaign: str, conf: str = "baseline") -> pd.DataFrame:
    frames = []
    for d in sorted((out / "runs" / campaign / conf).glob("seed-*")):
        frames.append(metrics_of_run(d)[2]["errors"])
    if not frames:
        raise FileNotFoundError(f"{out / 'runs' / campaign / conf}: no runs")
    return pd.concat(frames, ignore_index=True)


def fig_err_vs_beta(out: Path, plt, fig_dir: Path) -> list[Path]:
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
    return _save(fig, fig_dir, "error_vs_bistatic_angle")


def _scene_axes(ax, rec):
    g, u = rec["config"]["gnb"]["position_m"], rec["config"]["ues"][0]["position_m"]
    for b in rec["scene"].get("buildings", []):
        ax.add_patch(__import__("matplotlib.patches", fromlist=["Rectangle"]).Rectangle(
            (b["x_m"][0], b["y_m"][0]), b["x_m"][1] - b["x_m"][0], b["y_m"][1] - b["y_m"][0], color="0.85"))
    ax.plot(g[0], g[1], "k^", ms=6, label="gNB")
    ax.plot(u[0], u[1], "ks", ms=5, label="UE")
    ax.set_xlabel("x (east) [m]")
    ax.set_ylabel("y (north) [m]")
    ax.set_aspect("equal")


def fig_track_overlay(out: Path, plt, fig_dir: Path) -> list[Path]:
    d = _run_dir(out, "flat_los")
    run = load_run(d)
    t, tr = run["truth"], run["tracks"]
    tr = tr[(tr.status == "confirmed") & (tr.detection >= 0) & ~tr.bridged]
    fig, ax = plt.subplots(figsize=(COL_W, 2.6))
    _scene_axes(ax, run["record"])
    tt = t[t.pair == 0]
    ax.plot(tt.x_m, tt.y_m, "k--", lw=1, label="truth")
    for tid, g in tr.groupby("track"):
        ax.plot(g.x_m, g.y_m, "-", lw=1, label=f"track {tid}")
    ax.legend(loc="upper left", ncol=2)
    ax.set_xlim(-85, 70)
    return _save(fig, fig_dir, "track_overlay")


def fig_id_switches(out: Path, plt, fig_dir: Path) -> list[Path]:
    d = _run_dir(out, "flat_los")
    run = load_run(d)
    fig, axes = plt.subplots(1, 2, figsize=(2 * COL_W, 2.4))
    _scene_axes(axes[0], run["record"])
    tt = run["truth"][run["truth"].pair == 0]
    axes[0].plot(tt.x_m, tt.y_m, "k--", lw=1)
    sw = metrics_of_run(d)[2]["switches"]
    axes[0].plot(sw.x_m, sw.y_m, "rx", label=f"switches ({len(sw)})")
    axes[0].legend(loc="upper left")
    ys = []
    for dd in sorted((out / "runs" / "flat_los" / "baseline").glob("seed-*")):
        ys.extend(metrics_of_run(dd)[2]["switches"].y_m.tolist())
    axes[1].hist(ys, bins=np.linspace(-40, 42, 12), color="tab:red")
    if not ys:
        axes[1].set_ylim(0, 1)
        axes[1].text(0.5, 0.5, "no identity switches", ha="center", va="center", transform=axes[1].transAxes)
    axes[1].set_xlabel("UAV north coordinate y at the switch [m]")
    axes[1].set_ylabel(f"switches, all seeds (N={len(ys)})")
    fig.subplots_adjust(wspace=0.35)
    return _save(fig, fig_dir, "id_switches")


def fig_flat_vs_canyon(out: Path, plt, fig_dir: Path) -> list[Path]:
    fig, axes = plt.subplots(2, 1, figsize=(COL_W, 3.4), sharex=True)
    for ax, camp, title in ((axes[0], "flat_los", "flat LOS"), (axes[1], "nlos", "street canyon")):
        d = _run_dir(out, camp)
        run = load_run(d)
        t = run["truth"][run["truth"].pair == 0]
        det = run["detections"]
        d0 = det[(det.pair == 0) & (det["rank"] == 0)].merge(t[["cpi", "y_m"]], on="cpi")
        ax.fill_between(t.y_m, 0, 90, where=~t.visible.to_numpy(), color="0.9", label="echo occluded")
        ax.plot(t.y_m, t.excess_range_m, "-", color="tab:green", label="truth")
        ax.plot(d0.y_m, d0.excess_range_m, "o", ms=2.5, color="tab:orange", label="detection 0")
        ax.set_ylabel("excess range [m]")
        ax.set_ylim(0, 90)
        ax.set_title(title)
    axes[0].legend(loc="lower right")
    axes[1].set_xlabel("UAV north coordinate y [m]")
    return _save(fig, fig_dir, "flat_vs_canyon")


FIGURES = [fig_rd_map, fig_signature, fig_err_vs_beta, fig_track_overlay, fig_id_switches, fig_flat_vs_canyon]


def make_figures(out: Path) -> list[Path]:
    plt = _plt()
    fig_dir = Path(out) / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    files = []
    for f in FIGURES:
        files.extend(f(Path(out), plt, fig_dir))
        plt.close("all")
    return files

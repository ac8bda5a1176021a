"""GDOP maps of the multicell geometries and continuity / RMSE against the number of cells."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...plugins import figure
from ...report.reading import COL_W, family_result, load_run, metric_values, run_dir, seed_dirs
from .macros import SCENES, configuration

NUM_CELLS = (1, 2, 3)


@figure("multicell_gdop", "multicell", configuration("canyon", 1),
        extra=tuple(("multicell", configuration("canyon", n)) for n in NUM_CELLS[1:])
        + tuple(("multicell_flat", configuration("flat", n)) for n in NUM_CELLS))
def fig_gdop(out: Path, plt):
    """Horizontal position bound [m] (range + azimuth of every pair that sees the point) at the
    UAV's altitude, per geometry: canyon (top) and flat (bottom), 1 / 2 / 3 cells; gNBs as
    triangles with their boresight, UEs as squares, buildings outlined, the transit dashed."""
    fig, axes = plt.subplots(2, 3, figsize=(2 * COL_W, 3.3), constrained_layout=True, sharex=True, sharey=True)
    im = None
    for row, (scene, camp) in enumerate(SCENES.items()):
        for col, n in enumerate(NUM_CELLS):
            ax = axes[row, col]
            d = run_dir(out, camp, configuration(scene, n))
            g = family_result(d, "gdop").tables["grid"]
            xs, ys = np.unique(g.x_m), np.unique(g.y_m)
            b = g.bound_m.to_numpy().reshape(len(ys), len(xs))
            im = ax.pcolormesh(xs, ys, np.where(np.isfinite(b), b, np.nan), vmin=0, vmax=30, cmap="viridis_r",
                               shading="nearest")
            run = load_run(d)
            for bld in run.record["scene"].get("buildings", []):
                (x0, x1), (y0, y1) = bld["x_m"], bld["y_m"]
                ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], "w-", lw=0.6)
            cfg = run.config
            for c in cfg.cell_list:
                gx, gy = c.gnb.position_m[:2]
                yaw = np.radians(c.gnb.yaw_deg)
                ax.plot(gx, gy, "r^", ms=4)
                ax.plot([gx, gx + 15 * np.cos(yaw)], [gy, gy + 15 * np.sin(yaw)], "r-", lw=0.7)
                for u in c.ues:
                    ax.plot(*u.position_m[:2], "s", color="orange", ms=3)
            for t in cfg.targets[:1]:
                tr = t.trajectory
                if tr.kind == "transit":
                    ax.plot([tr.start_m[0], tr.end_m[0]], [tr.start_m[1], tr.end_m[1]], "w--", lw=0.8)
            obs = metric_values(seed_dirs(out, camp, configuration(scene, n)), "multicell").get("observable_pct")
            extra = f", obs {np.mean(obs):.0f} %" if obs is not None and len(obs) else ""
            ax.set_title(f"{scene}, {n} cell{'s' if n > 1 else ''}{extra}", fontsize=6)
            ax.set_aspect("equal")
            if row == 1:
                ax.set_xlabel("x [m]")
            if col == 0:
                ax.set_ylabel("y [m]")
    fig.colorbar(im, ax=axes, shrink=0.8, label="horizontal bound [m]")
    return fig


@figure("multicell_cells", "multicell", configuration("canyon", 1, "_cf"),
        extra=tuple(("multicell", configuration("canyon", n, "_cf")) for n in NUM_CELLS[1:])
        + tuple(("multicell_flat", configuration("flat", n, "_cf")) for n in NUM_CELLS))
def fig_cells(out: Path, plt):
    """Per number of cells (closed-form CFAR, one UAV): the observed share and the continuity over
    the whole transit, and the horizontal RMSE; mean over seeds, bars the seeds' range."""
    fig, axes = plt.subplots(1, 2, figsize=(2 * COL_W, 2.0), constrained_layout=True)
    for (scene, camp), color in zip(SCENES.items(), ("C3", "C0")):
        vals = {k: [] for k in ("observable_pct", "continuity_transit_pct", "horizontal_rmse_m")}
        for n in NUM_CELLS:
            m = metric_values(seed_dirs(out, camp, configuration(scene, n, "_cf")), "multicell")
            for k in vals:
                v = m.get(k, np.zeros(0))
                vals[k].append((np.mean(v), np.min(v), np.max(v)) if len(v) else (np.nan,) * 3)
        for k, style in (("observable_pct", ":"), ("continuity_transit_pct", "-")):
            a = np.array(vals[k])
            axes[0].errorbar(NUM_CELLS, a[:, 0], yerr=[a[:, 0] - a[:, 1], a[:, 2] - a[:, 0]], fmt="o" + style,
                             color=color, ms=3, lw=0.8, capsize=2,
                             label=f"{scene}: {'observed' if k == 'observable_pct' else 'continuity'}")
        a = np.array(vals["horizontal_rmse_m"])
        axes[1].errorbar(NUM_CELLS, a[:, 0], yerr=[a[:, 0] - a[:, 1], a[:, 2] - a[:, 0]], fmt="o-", color=color,
                         ms=3, lw=0.8, capsize=2, label=scene)
    axes[0].set_ylabel("share of the transit [%]")
    axes[1].set_ylabel("horizontal RMSE [m]")
    for ax in axes:
        ax.set_xticks(NUM_CELLS)
        ax.set_xlabel("cells")
        ax.legend(fontsize=5)
    return fig

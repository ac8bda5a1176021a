"""Figure of the UE-placement and range-gate sweep (campaigns/placement_sweep.yaml, beyond the
paper): where a second UE pins altitude."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...plugins import figure
from ...report.reading import COL_W, campaign_run_dirs, family_result, load_run


def _sweep_cells(out: Path, campaign: str = "placement_sweep"):
    """Per configuration of the sweep: array kind, UE2 (x, y), gate, the seeds' final altitudes and
    height RMSEs (``altitude`` family)."""
    import pandas as pd

    rows = []
    for d in campaign_run_dirs(out, campaign):
        run = load_run(d)
        m = {r["metric"]: r["value"] for r in family_result(d, "altitude").rows if r["target"] == "*"}
        c = run.config
        rows.append({"configuration": d.parent.name, "array": c.gnb.array.kind, "x_m": c.ues[1].position_m[0],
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

    cells = _sweep_cells(out)
    g = cells.groupby(["array", "x_m", "y_m"]).agg(sd=("final_altitude_m", lambda v: v.std(ddof=1)),
                                                    rmse=("height_rmse_m", "mean"), gate=("gate_m", "first"),
                                                    n=("final_altitude_m", "size")).reset_index()
    run = load_run(campaign_run_dirs(out, "placement_sweep")[0])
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

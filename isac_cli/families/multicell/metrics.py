"""Metric family ``multicell``: what several cells add to one target's transit."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ...metrics.identity import clear_mot, identity_inputs
from ...metrics.run_metrics import target_tracking_metrics
from ...plugins import POOLED_PAIR, POOLED_TARGET, FamilyResult, RunData, metric_family, study


@metric_family("multicell", reads=("truth", "detections", "tracks"), version=2)
def multicell_family(run: RunData) -> FamilyResult:
    """Per (pair, target): ``observable_pct``, the share of the transit's CPIs the pair observes.
    Per target (pooled over pairs): ``observable_pct`` (observed by any pair of any cell),
    ``continuity_transit_pct`` (CPIs with a track state associated with the target, over every
    CPI of the transit, occluded ones included), ``horizontal_rmse_m`` and ``height_rmse_m`` of
    the closest associated state (a 2-D track's height is its prior), ``identities`` (track ids
    that ever held the target: the paper's count, where a clutter track that passes closer than
    the target's own in one CPI counts), ``identities_mot`` (the identities CLEAR-MOT matching
    gives the target, :func:`~isac_cli.metrics.identity.clear_mot`: an established match is kept
    while it can still match, so a passing clutter track does not count) and ``num_cells``. The pooled row averages the targets' values."""
    truth, det, tracks = run.table("truth"), run.table("detections"), run.table("tracks")
    res = FamilyResult()
    if not len(truth):
        return res
    cfg = run.config
    num_cells = float(1 + len(cfg.cells))
    objects, _, cand = identity_inputs(truth, det, tracks, cfg.tracker.id_policy, cfg.gates)
    matches = clear_mot(objects, cand)
    per_target = []
    for target, t in truth.groupby("target", sort=True):
        for pair, tp in t.groupby("pair", sort=True):
            res.add({"observable_pct": 100.0 * float(tp.observable.mean()),
                     "cell": float(cfg.pair_cells[int(pair)])}, int(pair), target)
        by_cpi = t.groupby("cpi")
        n = by_cpi.ngroups
        obs = by_cpi.observable.any()
        _, _, m = target_tracking_metrics(truth, det, tracks, cfg.gates, target)
        z_true = by_cpi.z_m.first()
        row = {"num_cells": num_cells, "observable_pct": 100.0 * float(obs.mean()),
               "continuity_transit_pct": 100.0 * len(m) / n if n else float("nan"),
               "identities": float(m.track.nunique()) if len(m) else 0.0,
               "identities_mot": float(matches[matches.target == target].identity.dropna().nunique())}
        if len(m):
            dz = m.z_m.to_numpy() - z_true.reindex(m.cpi).to_numpy()
            row["horizontal_rmse_m"] = float(np.sqrt(np.mean(m.dx ** 2 + m.dy ** 2)))
            row["height_rmse_m"] = float(np.sqrt(np.mean(dz ** 2)))
        else:
            row["horizontal_rmse_m"] = row["height_rmse_m"] = float("nan")
        res.add(row, POOLED_PAIR, target)
        per_target.append(row)
    pooled = {k: float(np.nanmean([r[k] for r in per_target])) for k in per_target[0]}
    pooled["num_targets"] = float(len(per_target))
    res.add(pooled, POOLED_PAIR, POOLED_TARGET)
    return res


GDOP_STEP_M = 5.0  # grid step of the GDOP map [m]


@study("gdop")
def gdop_study(run: RunData) -> FamilyResult:
    """The horizontal position bound of the run's pairs over the scene at the first target's
    median altitude (:func:`~.design.horizontal_bound_m`: range and azimuth of every pair that
    sees the point, the tracker's sigma_R and sigma_az), on a ``GDOP_STEP_M`` grid inside the
    scene's boundary, blocked points excluded pair by pair (the run's tracer). Table ``grid``:
    x_m, y_m, z_m, bound_m (inf where the pairs leave the position undetermined), num_pairs
    (pairs that see the point). Rows: the bound's median over the grid points some pair sees and
    the share of the grid seen by at least one / two pairs."""
    from ...channel.scene import Scene
    from ...channel.tracer import TRACERS
    from ...geometry import element_positions
    from .design import horizontal_bound_m, pair_models

    cfg = run.config
    scene = Scene.model_validate(run.record["scene"])
    res = FamilyResult()
    if not cfg.targets:
        return res
    from ...channel.kinematics import make_trajectories

    traj = make_trajectories(cfg.targets)[0]
    t = np.linspace(0.0, cfg.targets[0].trajectory.duration_s, 16)
    z = float(np.median(traj.state(t)[0][:, 2]))
    (x0, x1), (y0, y1) = scene.boundary_x_m, scene.boundary_y_m
    xs = np.arange(x0, x1 + 1e-9, GDOP_STEP_M)
    ys = np.arange(y0, y1 + 1e-9, GDOP_STEP_M)
    X, Y = np.meshgrid(xs, ys)
    pts = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, z)])
    tracer = TRACERS.get(cfg.channel.tracer)(scene, cfg.radio.carrier_hz)
    one = element_positions(1, 1, 0.0, "y")
    models = pair_models(cfg, cfg.tracker.azimuth_model)
    seen = np.column_stack([np.asarray(tracer.echo_paths(m.p_ue_m[None] + one, m.p_gnb_m[None] + one, m.p_ue_m,
                                                         m.p_gnb_m, pts, 1.0).visible, bool).reshape(len(pts))
                            for m in models])
    b = horizontal_bound_m(models, pts, seen, cfg.tracker.sigma_range_m, np.radians(cfg.tracker.sigma_azimuth_deg))
    n = seen.sum(axis=1)
    res.tables["grid"] = pd.DataFrame({"x_m": pts[:, 0], "y_m": pts[:, 1], "z_m": pts[:, 2], "bound_m": b,
                                       "num_pairs": n})
    fin = b[np.isfinite(b)]
    res.add({"bound_median_m": float(np.median(fin)) if len(fin) else float("nan"),
             "seen_pct": 100.0 * float((n >= 1).mean()), "seen_two_pct": 100.0 * float((n >= 2).mean())})
    return res

"""Altitude metrics of a 3-D track (paper Appendices "Elevation sensing with a planar array" and
"Multistatic geometry"): height RMSE, horizontal RMSE, final altitude, continuity, 6-state NEES.

Scoring follows :mod:`isac_cli.metrics.run_metrics`: a track state is associated with the target
at a CPI when it is confirmed and was updated in that CPI by an on-target detection (any pair);
per CPI the associated state closest to the truth in the ground plane is scored (union of
fragments). The height error is that state's ``z_m`` against the truth at the CPI centre.

* ``height_rmse_m``, ``height_bias_m``: RMS and mean of ``z - z_true`` over the scored CPIs
  (the whole transit, the initial convergence included: nothing is trimmed).
* ``horizontal_rmse_m``: ``sqrt(mean(dx^2 + dy^2))``; ``position_rmse_m`` adds ``dz^2``.
* ``final_altitude_m``: ``z`` of the scored state at the last scored CPI, the altitude the track
  settles on; ``final_height_error_m`` its error. The paper's observability signature is the
  cross-seed spread of this value (``summary.std``), its accuracy the mean minus the truth.
* ``altitude_continuity_pct``: scored CPIs over ``altitude_observable_cpi`` (paper eq.
  continuity; the ``tracking`` family's ``continuity_pct`` counts the same CPIs, the prefix keeps
  the names apart because templates select metrics by name).
* ``nees6``: mean of ``e^T P^-1 e`` over the scored CPIs with the full 3-D state error
  ``e = [dx, dy, dvx, dvy, dz, dvz]`` (6 dof; a 2-D track has no such state: NaN).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ...plugins import POOLED_PAIR, POOLED_TARGET, FamilyResult, RunData, metric_family
from ...metrics.run_metrics import Gates, _rmse, closest, on_target_states, target_observable


def scored_states(truth: pd.DataFrame, det: pd.DataFrame, tracks: pd.DataFrame, gates: Gates,
                  target: str) -> pd.DataFrame:
    """One scored state per matched CPI of ``target`` with the truth's ``z_m_true``, ``vz_mps_true``.

    Columns of :func:`isac_cli.metrics.run_metrics.closest` plus ``z_m_true``, ``vz_mps_true``,
    ``dz`` (``z_m - z_m_true``) and ``t_s`` of the CPI.
    """
    tt = truth[truth.target == target]
    m = closest(on_target_states(tt, det, tracks, coasted=False, gates=gates))
    tob = target_observable(tt)[["cpi", "z_m", "vz_mps"]].rename(columns={"z_m": "z_m_true", "vz_mps": "vz_mps_true"})
    if not len(m):
        return m.assign(z_m_true=[], vz_mps_true=[], dz=[])
    m = m.merge(tob, on="cpi").sort_values("cpi", kind="stable").reset_index(drop=True)
    return m.assign(dz=m.z_m - m.z_m_true)


def nees6(scored: pd.DataFrame) -> np.ndarray:
    """``e^T P^-1 e`` per scored 3-D state (``cov`` holds the 6 x 6 covariance row-major)."""
    if not len(scored):
        return np.zeros(0)
    P = np.stack([np.asarray(c, float) for c in scored["cov"]])
    if P.shape[1] != 36:
        return np.full(len(scored), np.nan)
    P = P.reshape(-1, 6, 6)
    e = np.column_stack([scored.dx, scored.dy, scored.vx_mps - scored.vx_mps_true, scored.vy_mps - scored.vy_mps_true,
                         scored.dz, scored.vz_mps - scored.vz_mps_true])
    return np.einsum("ni,ni->n", e, np.linalg.solve(P, e[..., None])[..., 0])


def altitude_metrics(scored: pd.DataFrame, observable_cpi: int) -> dict:
    """Altitude scalars of one target's scored states (module docstring)."""
    n = len(scored)
    out = {"altitude_observable_cpi": float(observable_cpi), "scored_cpi": float(n),
           "altitude_continuity_pct": 100.0 * n / observable_cpi if observable_cpi else float("nan")}
    if not n:
        return out | {k: float("nan") for k in ("height_rmse_m", "height_bias_m", "horizontal_rmse_m", "position_rmse_m",
                                                 "final_altitude_m", "final_height_error_m", "nees6")}
    out["height_rmse_m"] = _rmse(scored.dz)
    out["height_bias_m"] = float(scored.dz.mean())
    out["horizontal_rmse_m"] = float(np.sqrt(np.mean(scored.dx**2 + scored.dy**2)))
    out["position_rmse_m"] = float(np.sqrt(np.mean(scored.dx**2 + scored.dy**2 + scored.dz**2)))
    last = scored.iloc[-1]
    out["final_altitude_m"] = float(last.z_m)
    out["final_height_error_m"] = float(last.dz)
    v = nees6(scored)
    v = v[np.isfinite(v)]
    out["nees6"] = float(v.mean()) if len(v) else float("nan")
    return out


@metric_family("altitude", reads=("truth", "detections", "tracks"))
def altitude_family(run: RunData) -> FamilyResult:
    """Height RMSE, horizontal RMSE, final altitude, continuity and 6-state NEES per target."""
    truth, det, tracks = run.table("truth"), run.table("detections"), run.table("tracks")
    res = FamilyResult()
    if not len(truth):
        return res
    gates = run.config.gates
    frames = []
    for target in sorted(truth.target.unique()):
        s = scored_states(truth, det, tracks, gates, target)
        n_obs = int(target_observable(truth[truth.target == target]).observable.sum())
        m = altitude_metrics(s, n_obs)
        res.add(m, POOLED_PAIR, target)
        if truth.target.nunique() == 1:
            res.add(m, POOLED_PAIR, POOLED_TARGET)
        frames.append(s.assign(target=target))
    res.tables["scored"] = pd.concat(frames, ignore_index=True)
    return res


def harness_metrics(states: pd.DataFrame, num_cpi: int) -> dict:
    """Altitude scalars of the offline harness's scored states (:func:`isac_cli.tracking.harness.closest_states`).

    As :func:`altitude_metrics` (every CPI of the trajectory is observable: the harness has no
    occlusion, no CFAR miss, no false detection), plus ``initial_height_error_m`` (the first
    state's ``dz``: the deliberately wrong start), ``final_height_std_m`` (the filter's own
    ``sqrt(P_zz)`` at the last state, to set against ``final_height_error_m``) and
    ``num_tracks``.
    """
    s = states.sort_values("cpi", kind="stable").reset_index(drop=True)
    out = altitude_metrics(s, num_cpi)
    out["num_tracks"] = float(s.track.nunique()) if len(s) else 0.0
    if len(s):
        out["initial_height_error_m"] = float(s.dz.iloc[0])
        P = np.asarray(s["cov"].iloc[-1], float)
        out["final_height_std_m"] = float(np.sqrt(P.reshape(6, 6)[4, 4])) if P.size == 36 else float("nan")
    return out

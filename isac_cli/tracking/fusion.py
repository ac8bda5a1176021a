"""Track-to-track fusion across cells: one tracker per cell, covariance intersection on top.

The alternative to centralised measurement fusion (one :class:`~.xapp.Tracker` over every pair of
every cell) that a deployment with a tracker per gNB would use: each cell tracks with its own
pairs only, and a fusion centre combines the cells' confirmed tracks.

* **Covariance intersection** (Julier & Uhlmann 1997; Julier & Uhlmann, *Handbook of
  Multisensor Data Fusion*, ch. 12, 2001) fuses estimates whose cross-correlation is unknown,
  which per-cell tracks of one UAV are (common process noise, a shared prior after handover)::

      P^-1 = sum_i w_i P_i^-1,    x = P sum_i w_i P_i^-1 x_i,    w_i >= 0, sum_i w_i = 1,

  with ``w`` minimising ``det P`` (the fused uncertainty volume). The result is consistent for
  every cross-covariance, and never tighter than the tightest input along any direction.
* **Track association** (track to fused track): a cell's confirmed track keeps the fused track it
  was first given; a new one is assigned by the Hungarian algorithm
  (:func:`scipy.optimize.linear_sum_assignment`) to a fused track of another cell's within the
  position gate ``d2 = dp^T (P_l + P_f)^-1 dp <= gate`` (``dp`` the position difference), else it
  starts a fused track. So a UAV handed from one cell to another keeps its fused identity while
  the two cells' tracks overlap in time, or while the fused track coasts (``coast_s``: predicted
  by the CV model, no contributor) until the second cell's track appears.

The fused tracks are the published ones: ``status`` confirmed when a contributor was updated in
the CPI, else coasted; ``nis`` is the contributor's when there is one contributor, NaN when CI
combined several; ``detection`` / ``pair`` name the updated contributor with the lowest pair.
"""

from __future__ import annotations

import time
from typing import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment, minimize, minimize_scalar

from ..config import TrackerConfig
from ..determinism import compute_boundary
from ..phy.sm_sens import DetectionReport
from .ekf import ConstantVelocityPredictor
from .types import Track, track_row

# 99 % points of chi-square with 2 and 3 degrees of freedom (the position's dimension)
CHI2_99 = {2: 9.210340371976184, 3: 11.344866730144373}


def covariance_intersection(xs: np.ndarray, Ps: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fuse estimates of unknown cross-correlation by covariance intersection.

    Parameters
    ----------
    xs : float array [num_estimates, n]
    Ps : float array [num_estimates, n, n]
        Symmetric positive-definite covariances.

    Returns
    -------
    x : float array [n]
    P : float array [n, n]
    w : float array [num_estimates]
        The weights, minimising ``det P`` on the simplex (bounded scalar search for two
        estimates, SLSQP otherwise).
    """
    xs, Ps = np.asarray(xs, float), np.asarray(Ps, float)
    if xs.ndim != 2 or Ps.shape != (len(xs), xs.shape[1], xs.shape[1]):
        raise ValueError(f"xs [m, n] and Ps [m, n, n] expected, got {xs.shape} and {Ps.shape}")
    m = len(xs)
    if m == 0:
        raise ValueError("no estimate to fuse")
    if m == 1:
        return xs[0].copy(), Ps[0].copy(), np.ones(1)
    info = np.linalg.inv(Ps)
    info = 0.5 * (info + np.swapaxes(info, 1, 2))

    def neg_logdet_info(w):  # log det P = -log det(sum w_i P_i^-1)
        sign, ld = np.linalg.slogdet(np.tensordot(w, info, axes=1))
        return -ld if sign > 0 else np.inf

    if m == 2:
        r = minimize_scalar(lambda a: neg_logdet_info(np.array([a, 1.0 - a])), bounds=(0.0, 1.0), method="bounded",
                            options={"xatol": 1e-9})
        w = np.array([r.x, 1.0 - r.x])
    else:
        r = minimize(neg_logdet_info, np.full(m, 1.0 / m), method="SLSQP", bounds=[(0.0, 1.0)] * m,
                     constraints=[{"type": "eq", "fun": lambda w: w.sum() - 1.0}], options={"ftol": 1e-12})
        w = np.clip(r.x, 0.0, 1.0)
        w = w / w.sum()
    J = np.tensordot(w, info, axes=1)
    P = np.linalg.inv(J)
    P = 0.5 * (P + P.T)
    x = P @ np.einsum("i,ijk,ik->j", w, info, xs)
    return x, P, w


def pair_cells(pairs) -> list[int]:
    """The cell of each pair: pairs sharing a gNB (position and yaw) are one cell, numbered in
    order of first appearance. ``pairs``: (p_gnb_m [3], p_ue_m [3][, yaw_rad]) each."""
    keys: list = []
    out = []
    for p in pairs:
        key = (tuple(np.round(np.asarray(p[0], float), 9)), float(p[2]) if len(p) > 2 else 0.0)
        if key not in keys:
            keys.append(key)
        out.append(keys.index(key))
    return out


class FusedTrack:
    """One fused (published) track: its identity, last fused moments and contributors."""

    __slots__ = ("id", "x", "P", "t_s", "last_seen_s", "members")

    def __init__(self, tid: int, x: np.ndarray, P: np.ndarray, t_s: float):
        self.id, self.x, self.P, self.t_s, self.last_seen_s = tid, x, P, t_s, t_s
        self.members: dict[int, Track] = {}  # cell -> its track


class CellFusionTracker:
    """One :class:`~.xapp.Tracker` per cell and covariance-intersection track-to-track fusion.

    Parameters
    ----------
    cfg : TrackerConfig
        Every cell's tracker parameters; ``cfg.fusion`` gives the fusion gate and coast time.
    pairs : list of (p_gnb_m [3], p_ue_m [3], yaw_rad)
        Every pair of every cell, indexed like the reports' ``pair``; a cell is the set of pairs
        that share a gNB (position and yaw).
    has_elevation : bool
    local : the per-cell tracker class (:class:`~.xapp.Tracker`), ``local(cfg, pairs, has_elevation)``

    Same interface as :class:`~.xapp.Tracker`: :meth:`step`, :attr:`tracks` (the fused tracks),
    :attr:`last_step_ms`.
    """

    def __init__(self, cfg: TrackerConfig, pairs, has_elevation: bool, local):
        self.cfg = cfg
        self.dim = 2 if cfg.kind == "2d" else 3
        self.gate = cfg.fusion.gate if cfg.fusion.gate is not None else CHI2_99[self.dim]
        self.pair_cell = pair_cells(pairs)
        self.cell_pairs = [[k for k, c in enumerate(self.pair_cell) if c == i] for i in range(max(self.pair_cell) + 1)]
        self.local = [self.cell_pairs[c].index(k) for k, c in enumerate(self.pair_cell)]  # pair within its cell
        self.trackers = [local(cfg, [pairs[k] for k in ks], has_elevation) for ks in self.cell_pairs]
        self.predictor = ConstantVelocityPredictor(cfg.sigma_a_mps2, self.dim)
        self.pos = [0, 1] if self.dim == 2 else [0, 1, 4]
        self.tracks: list[FusedTrack] = []
        # id(local Track) -> (that track, its fused track); holding the track keeps its id unique
        self._of: dict[int, tuple[Track, FusedTrack]] = {}
        self._next_id = 0
        self.last_step_ms = np.nan

    @compute_boundary
    def step(self, cpi: int, t_s: float, reports: Sequence[DetectionReport]) -> list[dict]:
        """Each cell's tracker on its own reports, then fusion; returns the fused rows."""
        t0 = time.perf_counter()
        per_cell: list[list[DetectionReport]] = [[] for _ in self.trackers]
        for rep in reports:
            p = int(rep.pair)
            if not 0 <= p < len(self.pair_cell):
                raise ValueError(f"report for pair {p}, but the tracker has {len(self.pair_cell)} pair(s)")
            per_cell[self.pair_cell[p]].append(DetectionReport(rep.cpi_timestamp_us, self.local[p], rep.detections))
        for tr, reps in zip(self.trackers, per_cell):
            tr.step(cpi, t_s, reps)  # the local rows are not published: the fused ones are
        rows = self._fuse(cpi, t_s)
        self.last_step_ms = (time.perf_counter() - t0) * 1e3
        return rows

    def _associate(self, new: list[Track], cell: int, t_s: float) -> None:
        """Give each of ``cell``'s new confirmed tracks a fused track: the Hungarian assignment to
        the fused tracks without a track of this cell, in the position gate; else a new one."""
        free = [ft for ft in self.tracks if cell not in ft.members]
        taken: set[int] = set()
        if free:
            cost = np.full((len(new), len(free)), np.inf)
            ix = np.ix_(self.pos, self.pos)
            for i, t in enumerate(new):
                for j, ft in enumerate(free):
                    dp = t.ekf.x[self.pos] - ft.x[self.pos]
                    d2 = float(dp @ np.linalg.solve(t.ekf.P[ix] + ft.P[ix], dp))
                    if d2 <= self.gate:
                        cost[i, j] = d2
            for i, j in zip(*linear_sum_assignment(np.where(np.isfinite(cost), cost, 1e12))):
                if np.isfinite(cost[i, j]):
                    free[j].members[cell] = new[i]
                    self._of[id(new[i])] = (new[i], free[j])
                    taken.add(int(i))
        for i, t in enumerate(new):
            if i not in taken:
                ft = FusedTrack(self._next_id, t.ekf.x.copy(), t.ekf.P.copy(), t_s)
                self._next_id += 1
                ft.members[cell] = t
                self._of[id(t)] = (t, ft)
                self.tracks.append(ft)

    def _fuse(self, cpi: int, t_s: float) -> list[dict]:
        fc = self.cfg.fusion
        live_local = {id(t): (c, t) for c, tr in enumerate(self.trackers) for t in tr.tracks if t.confirmed}
        for ft in self.tracks:  # contributors that ended leave their fused track
            ft.members = {c: t for c, t in ft.members.items() if id(t) in live_local and live_local[id(t)][1] is t}
        self._of = {k: v for k, v in self._of.items() if k in live_local and live_local[k][1] is v[0]}
        for ft in self.tracks:  # predicted to now: the gate of a new contributor
            if t_s > ft.t_s:
                ft.x, ft.P = self.predictor.predict_moments(ft.x, ft.P, t_s - ft.t_s)
                ft.t_s = t_s
        new = [(c, t) for k, (c, t) in live_local.items() if k not in self._of]
        for cell in sorted({c for c, _ in new}):  # cell by cell: a track may join one an earlier cell just started
            self._associate(sorted((t for c, t in new if c == cell), key=lambda t: t.id), cell, t_s)
        self.tracks = [ft for ft in self.tracks if ft.members or t_s - ft.last_seen_s <= fc.coast_s]
        rows = []
        for ft in self.tracks:
            if ft.members:
                ms = [ft.members[c] for c in sorted(ft.members)]
                ft.x, ft.P, _ = covariance_intersection(np.array([t.ekf.x for t in ms]), np.array([t.ekf.P for t in ms]))
                ft.last_seen_s = t_s
                upd = [(self.cell_pairs[c][t.pair], t) for c, t in sorted(ft.members.items()) if t.updated_now]
                pair, det = (upd[0][0], upd[0][1].detection) if upd else (-1, -1)
                nis = ms[0].nis if len(ms) == 1 else np.nan
                status = "confirmed" if upd else "coasted"
            else:
                pair, det, nis, status = -1, -1, np.nan, "coasted"
            rows.append(track_row(cpi, t_s, ft.id, status, ft.x, ft.P, self.dim, self.cfg.height_prior_m, nis, det,
                                  pair, False))
        return rows

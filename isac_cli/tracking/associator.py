"""Associator role: which track each detection of one pair updates (paper Sec. Bistatic EKF Tracker).

Stone Soup layout: :class:`Associator` is the base, :class:`GatedHungarianAssociator` the
global-nearest-neighbour assignment of the paper's xApp (Stone Soup's ``GNNWith2DAssignment``
with a Mahalanobis gate). The optional intra-CPI clustering that runs before it is the
:class:`Clusterer` role (Stone Soup's ``clusterer``), kept beside it because it only serves
association.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..config import TrackerConfig
from .types import PairMeasurements, Track

# Cost of a (track, detection) pair outside the gate. Finite because linear_sum_assignment
# rejects an all-infinite row; any assignment at this cost is discarded afterwards.
NO_ASSOCIATION_COST = 1e9


class Clusterer(ABC):
    """Reduces one pair's detections of one CPI to one per physical return."""

    @abstractmethod
    def cluster(self, meas: PairMeasurements) -> np.ndarray:
        """Indices [k] of the detections kept, in the order they are to be associated."""


class NoClustering(Clusterer):
    """Keeps every detection in report order."""

    def cluster(self, meas: PairMeasurements) -> np.ndarray:
        return np.arange(len(meas))


class StrongestInCellClusterer(Clusterer):
    """Keeps the strongest detection of each range / range-rate cell (a split return's peak).

    Greedy in descending SNR: detection i is kept unless a kept detection j has
    ``|R_i - R_j| <= cluster_range_m`` and ``|v_i - v_j| <= cluster_range_rate_mps``. The kept
    indices are returned strongest first.

    Parameters
    ----------
    cluster_range_m : float
        Range half-width of a cell [m].
    cluster_range_rate_mps : float
        Range-rate half-width of a cell [m/s].
    """

    def __init__(self, cluster_range_m: float, cluster_range_rate_mps: float):
        self.cluster_range_m = cluster_range_m
        self.cluster_range_rate_mps = cluster_range_rate_mps

    def cluster(self, meas: PairMeasurements) -> np.ndarray:
        z, snr = meas.z, meas.snr_db
        # stable: equal-SNR detections keep report (rank) order
        order = np.argsort(-snr, kind="stable")
        keep = []
        for i in order:
            if all(abs(z[i, 0] - z[j, 0]) > self.cluster_range_m
                   or abs(z[i, 1] - z[j, 1]) > self.cluster_range_rate_mps for j in keep):
                keep.append(i)
        return np.array(sorted(keep, key=lambda i: -snr[i]), int)


class Associator(ABC):
    """Assigns one pair's detections to tracks (each track and detection used at most once)."""

    @abstractmethod
    def associate(self, tracks: Sequence[Track], meas: PairMeasurements, R: np.ndarray) -> list[tuple[int, int]]:
        """``(track index, detection index)`` pairs; unlisted detections are unassigned."""


class GatedHungarianAssociator(Associator):
    """Gated global-nearest-neighbour assignment solved by the Hungarian method.

    The cost of track i and detection j is

    ``c_ij = d2_ij + w_snr ((s_j - s_i) / sigma_snr)^2``  if ``d2_ij <= gamma``, else no pair,

    with ``d2_ij = y^T S^-1 y`` the squared Mahalanobis distance of the innovation
    ``y = z_j - h(x_i)``, ``S = H P H^T + R`` at the predicted state (the chi-square validation
    gate, Bar-Shalom, Willett & Tian, *Tracking and Data Fusion*, 2011), ``s_j`` the
    detection's SNR and ``s_i`` the track's smoothed SNR [dB] (no term while it is unknown). The
    2-D assignment minimising the total cost is solved with
    :func:`scipy.optimize.linear_sum_assignment` (Kuhn's Hungarian method; scipy implements
    Crouse's shortest-augmenting-path variant).

    Parameters
    ----------
    gate : float
        ``gamma``, the gate on ``d2`` (16 ~ the 99.9 % point of chi2 with 3 dof).
    snr_weight : float
        ``w_snr``, weight of the SNR-consistency term.
    snr_std_db : float
        ``sigma_snr`` [dB].
    """

    def __init__(self, gate: float, snr_weight: float, snr_std_db: float):
        self.gate = gate
        self.snr_weight = snr_weight
        self.snr_std_db = snr_std_db

    @classmethod
    def from_config(cls, cfg: TrackerConfig) -> "GatedHungarianAssociator":
        return cls(cfg.gate, cfg.snr_weight, cfg.snr_std_db)

    def cost_matrix(self, tracks: Sequence[Track], meas: PairMeasurements, R: np.ndarray) -> np.ndarray:
        """Cost ``c`` [num_tracks, num_detections]; :data:`NO_ASSOCIATION_COST` outside the gate."""
        z, snr, m = meas.z, meas.snr_db, meas.model
        cost = np.full((len(tracks), len(z)), NO_ASSOCIATION_COST)
        m.linearise([tr.ekf.x for tr in tracks])  # every track's h(x) and H in one stacked call
        for i, tr in enumerate(tracks):
            # H, S and h(x) depend on the track only: once per track, not per (track, detection)
            # (the same arithmetic as BistaticEKF.innovation, so the same bits)
            x = tr.ekf.x
            H = m.jacobian_numeric(x)
            S = H @ tr.ekf.P @ H.T + R
            Y = m.residual(z, m.hx_at(x))  # every detection's residual at once (element-wise: same bits)
            # d2 = y^T S^-1 y = max_w (w^T y)^2 / (w^T S w) >= y_k^2 / S_kk for every k (w = e_k): a
            # detection whose bound already clears the gate (by a margin far above rounding) is
            # outside it without its solve
            bound = np.max(Y * Y / np.diag(S), axis=1)
            idx = np.flatnonzero(bound <= self.gate * (1 + 1e-9))
            # one stacked solve, one single-RHS system per detection (a multi-RHS solve would
            # change the bits), and vecdot (ndarray.dot's kernel): the same d2 as one by one
            Yg = Y[idx]
            d2s = np.vecdot(Yg, np.linalg.solve(np.broadcast_to(S, (len(idx),) + S.shape), Yg[:, :, None])[:, :, 0])
            for j, d2 in zip(idx, d2s.tolist()):
                if d2 <= self.gate:
                    snr_term = 0.0 if np.isnan(tr.snr_db) else ((snr[j] - tr.snr_db) / self.snr_std_db) ** 2
                    cost[i, j] = d2 + self.snr_weight * snr_term
        return cost

    def associate(self, tracks: Sequence[Track], meas: PairMeasurements, R: np.ndarray) -> list[tuple[int, int]]:
        if not len(tracks) or not len(meas):
            return []
        cost = self.cost_matrix(tracks, meas, R)
        rows, cols = linear_sum_assignment(cost)
        return [(int(i), int(j)) for i, j in zip(rows, cols) if cost[i, j] < NO_ASSOCIATION_COST]

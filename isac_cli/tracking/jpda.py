"""Joint probabilistic data association (JPDA) for the bistatic xApp, and the PDA update.

The paper's future work (Sec. Track fragmentation): "joint probabilistic data association
(JPDA), or admitting more than one detection per track per CPI, would consolidate the
fragments directly". Here every detection inside a track's validation gate updates that track,
weighted by its association probability. Under ``jpda.initiation: absorb`` (the default) a
gated detection never starts a track: a CPI carrying a second return near the target is
absorbed instead of re-spawned. Under ``map`` the detections that the cluster's most probable
joint event leaves unassigned go to the initiator, so a second target inside a track's gate
gets a track of its own (a spurious second return can then start one too).

Per pair and CPI (Fortmann, Bar-Shalom & Scheffe, IEEE J. Oceanic Eng. 1983; Bar-Shalom, Daum
& Huang, "The probabilistic data association filter", IEEE Control Systems Magazine 2009):

* gate: ``d2_ij = nu_ij^T S_i^-1 nu_ij <= gamma`` with ``nu_ij = z_j - h(x_i)`` and
  ``S_i = H_i P_i H_i^T + R`` at the predicted state (the same chi-square gate as the Hungarian
  associator);
* tracks that share gated detections form a cluster; in each cluster every feasible joint
  event (each detection to at most one track, each track at most one detection) has the
  weight ``prod_{(i,j)} P_D N(nu_ij; 0, S_i) / lambda * prod_{i missed} (1 - P_D P_G)``,
  ``P_G = F_chi2(gamma; dim_z)``; ``lambda`` is the clutter density (parametric) or, when not
  configured, the cluster's gated detections over the sum of its tracks' gate volumes
  ``V_i = c_n gamma^(n/2) |S_i|^(1/2)``, ``c_n = pi^(n/2) / Gamma(n/2 + 1)`` (non-parametric);
* ``beta_ij`` is the normalised sum of the weights of the events pairing i with j, and
  ``beta_i0`` of those leaving i without a detection.

PDA update of track i (the EKF's Joseph form for the conditional covariance):
``x+ = x + K nu``, ``nu = sum_j beta_ij nu_ij``, ``K = P H^T S^-1``,
``P+ = beta_0 P + (1 - beta_0) P_c + K (sum_j beta_ij nu_ij nu_ij^T - nu nu^T) K^T``,
``P_c = (I - K H) P (I - K H)^T + K R K^T``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from math import gamma as gamma_fn
from typing import Sequence

import numpy as np

from ..chisquare import chi2_cdf
from ..config import TrackerConfig
from .associator import Associator
from .types import PairMeasurements, Track
from .updater import BistaticEKFUpdater

# Joint events enumerated per cluster before the per-track candidate lists are shortened.
MAX_EVENTS = 20000


@dataclass
class TrackHypotheses:
    """One track's association hypotheses for one pair's detections in one CPI.

    detections : [k] indices of the gated detections; weights : [k] their ``beta_ij``;
    miss : ``beta_i0``; innovations : [k, dim_z] ``nu_ij``; H : [dim_z, n] and S : [dim_z,
    dim_z] at the predicted state; d2 : [k] squared Mahalanobis distances.
    """

    detections: np.ndarray
    weights: np.ndarray
    miss: float
    innovations: np.ndarray
    H: np.ndarray
    S: np.ndarray
    d2: np.ndarray
    map_detection: int = -1  # the detection this track takes in its cluster's most probable joint event

    @property
    def best(self) -> int:
        """Index into ``detections`` of the most probable detection (-1 when none is gated)."""
        return int(np.argmax(self.weights)) if len(self.weights) else -1


def gate_volume(S: np.ndarray, gate: float) -> float:
    """Volume of the validation region ``{nu : nu^T S^-1 nu <= gate}``: ``c_n gate^(n/2) |S|^(1/2)``."""
    n = S.shape[0]
    return float(np.pi ** (n / 2) / gamma_fn(n / 2 + 1) * gate ** (n / 2) * np.sqrt(np.linalg.det(S)))


@lru_cache(maxsize=None)
def gate_probability(gate: float, dim_z: int) -> float:
    """``P_G = F_chi2(gate; dim_z)``: the probability a detected target's measurement falls inside
    the gate, once per gate and dimension rather than once per CPI (:mod:`isac_cli.chisquare`)."""
    return chi2_cdf(gate, dim_z)


class JPDAAssociator(Associator):
    """JPDA association probabilities per track (see the module docstring).

    Parameters
    ----------
    gate : float
        ``gamma`` on ``d2``.
    detection_probability : float
        ``P_D``.
    clutter_density : float or None
        ``lambda`` [1 / measurement volume]; None for the non-parametric estimate.
    """

    def __init__(self, gate: float, detection_probability: float, clutter_density: float | None = None):
        self.gate = gate
        self.pd = detection_probability
        self.clutter_density = clutter_density

    @classmethod
    def from_config(cls, cfg: TrackerConfig) -> "JPDAAssociator":
        return cls(cfg.gate, cfg.jpda.detection_probability, cfg.jpda.clutter_density)

    def _gated(self, tracks: Sequence[Track], meas: PairMeasurements, R: np.ndarray):
        m = meas.model
        out = []
        m.linearise([tr.ekf.x for tr in tracks])  # every track's h(x) and H in one stacked call
        for tr in tracks:
            x, P = tr.ekf.x, tr.ekf.P
            H = m.jacobian_numeric(x)
            S = H @ P @ H.T + R
            hx = m.hx_at(x)
            nu = m.residual(np.asarray(meas.z, float).reshape(len(meas), -1), hx)  # element-wise: same bits
            d2 = np.einsum("ij,ij->i", nu, np.linalg.solve(S, nu.T).T) if len(meas) else np.zeros(0)
            out.append((H, S, nu, d2))
        return out

    def hypotheses(self, tracks: Sequence[Track], meas: PairMeasurements, R: np.ndarray) -> list[TrackHypotheses]:
        """One :class:`TrackHypotheses` per track (in ``tracks`` order)."""
        g = self._gated(tracks, meas, R)
        n_t = len(tracks)
        gated = [np.flatnonzero(d2 <= self.gate) for (_, _, _, d2) in g]
        dim_z = R.shape[0]
        p_g = gate_probability(self.gate, dim_z)
        beta = [dict() for _ in range(n_t)]
        beta0 = [1.0] * n_t
        best: dict[int, dict] = {}  # cluster (by its first track) -> most probable joint event
        for cluster in _clusters(gated):
            dets = sorted({int(j) for i in cluster for j in gated[i]})
            if not dets:
                continue
            lam = self.clutter_density
            if lam is None:
                lam = len(dets) / sum(gate_volume(g[i][1], self.gate) for i in cluster)
            # likelihood ratio of each gated (track, detection) pair
            ratio = {}
            for i in cluster:
                S = g[i][1]
                norm = 1.0 / np.sqrt(np.linalg.det(2 * np.pi * S))
                for j in gated[i]:
                    ratio[i, int(j)] = self.pd * norm * np.exp(-0.5 * g[i][3][j]) / lam
            cands = {i: sorted((int(j) for j in gated[i]), key=lambda j: -ratio[i, j]) for i in cluster}
            while np.prod([len(cands[i]) + 1 for i in cluster], dtype=float) > MAX_EVENTS:
                k = max(cluster, key=lambda i: len(cands[i]))
                cands[k] = cands[k][:-1]  # drop that track's least likely candidate
            miss_w = 1.0 - self.pd * p_g
            acc = {i: {} for i in cluster}
            acc0 = {i: 0.0 for i in cluster}
            total = 0.0
            best_w = -1.0
            for event, w in _events(cluster, cands, ratio, miss_w):
                total += w
                if w > best_w:  # the first of equal weights (depth-first order) is kept
                    best_w, best[cluster[0]] = w, event
                for i, j in event.items():
                    if j < 0:
                        acc0[i] += w
                    else:
                        acc[i][j] = acc[i].get(j, 0.0) + w
            for i in cluster:
                beta[i] = {j: v / total for j, v in acc[i].items()}
                beta0[i] = acc0[i] / total
        map_det = {i: j for event in best.values() for i, j in event.items()}
        out = []
        for i in range(n_t):
            H, S, nu, d2 = g[i]
            js = np.array(sorted(beta[i]), int)
            w = np.array([beta[i][j] for j in js], float)
            out.append(TrackHypotheses(js, w, float(beta0[i]), nu[js] if len(js) else np.zeros((0, dim_z)), H, S,
                                       d2[js] if len(js) else np.zeros(0), int(map_det.get(i, -1))))
        return out

    def absorbed(self, hyps: Sequence[TrackHypotheses], initiation: str = "absorb") -> set[int]:
        """Detections that start no track: under ``absorb`` every detection some track gated;
        under ``map`` those assigned in their cluster's most probable joint event."""
        if initiation == "map":
            return {h.map_detection for h in hyps if h.map_detection >= 0}
        return {int(j) for h in hyps for j in h.detections}

    def associate(self, tracks: Sequence[Track], meas: PairMeasurements, R: np.ndarray) -> list[tuple[int, int]]:
        """The most probable detection of each track with one gated (a detection may serve
        several tracks: this is the hard-decision view of :meth:`hypotheses`)."""
        return [(i, int(h.detections[h.best])) for i, h in enumerate(self.hypotheses(tracks, meas, R))
                if h.best >= 0]


def _clusters(gated: list[np.ndarray]) -> list[list[int]]:
    """Connected components of tracks that share a gated detection (tracks with none are left out)."""
    parent = list(range(len(gated)))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    owner: dict[int, int] = {}
    for i, js in enumerate(gated):
        for j in js:
            j = int(j)
            if j in owner:
                parent[find(i)] = find(owner[j])
            else:
                owner[j] = i
    groups: dict[int, list[int]] = {}
    for i, js in enumerate(gated):
        if len(js):
            groups.setdefault(find(i), []).append(i)
    return list(groups.values())


def _events(cluster: list[int], cands: dict[int, list[int]], ratio: dict, miss_w: float):
    """Every feasible joint event of the cluster with its (unnormalised) weight.

    Yields ``({track: detection or -1}, weight)``; depth-first over the cluster's tracks.
    """
    event: dict[int, int] = {}
    used: set[int] = set()

    def rec(k: int, w: float):
        if k == len(cluster):
            yield dict(event), w
            return
        i = cluster[k]
        event[i] = -1
        yield from rec(k + 1, w * miss_w)
        for j in cands[i]:
            if j in used:
                continue
            used.add(j)
            event[i] = j
            yield from rec(k + 1, w * ratio[i, j])
            used.discard(j)
        del event[i]

    yield from rec(0, 1.0)


class PDAUpdater(BistaticEKFUpdater):
    """The PDA update of one track from its :class:`TrackHypotheses` (module docstring).

    The track's bookkeeping (detection rank, NIS, SNR, update time and count) follows the most
    probable detection, so the ``tracks`` table reads as for a hard assignment; the NIS is
    that detection's ``nu^T S^-1 nu``.
    """

    def update_hypotheses(self, track: Track, meas: PairMeasurements, hyp: TrackHypotheses, R: np.ndarray,
                          t_s: float) -> float:
        if hyp.best < 0:
            return np.nan
        f = track.ekf.f
        P, H, S = f.P, hyp.H, hyp.S
        K = P @ H.T @ np.linalg.inv(S)
        w = hyp.weights
        nu = w @ hyp.innovations
        I_KH = np.eye(len(f.x)) - K @ H
        Pc = I_KH @ P @ I_KH.T + K @ R @ K.T
        spread = (hyp.innovations.T * w) @ hyp.innovations - np.outer(nu, nu)
        x_new = f.x + K @ nu
        P_new = hyp.miss * P + (1.0 - hyp.miss) * Pc + K @ spread @ K.T
        P_new = 0.5 * (P_new + P_new.T)
        f.x, f.P = x_new, P_new
        f.x_post, f.P_post = x_new.copy(), P_new.copy()
        b = hyp.best
        nb = hyp.innovations[b]
        track.ekf.last_nis = float(nb @ np.linalg.solve(S, nb))
        track.nis = track.ekf.last_nis
        return self.record(track, meas, int(hyp.detections[b]), t_s)


class SpawnSuppressor:
    """Detections inside a live track's predicted validation gate start no track.

    A detection j is blocked when ``d2_ij = nu_ij^T S_i^-1 nu_ij <= gate`` for some live track i
    at its predicted state (the gate informed by the predicted track: a coasting track's gate
    grows with its covariance).
    """

    def __init__(self, gate: float):
        self.gate = gate

    def blocked(self, tracks: Sequence[Track], meas: PairMeasurements, R: np.ndarray) -> set[int]:
        out: set[int] = set()
        for tr in tracks:
            for j in range(len(meas)):
                if j in out:
                    continue
                y, S = tr.ekf.innovation(meas.z[j], meas.model, R)
                if float(y @ np.linalg.solve(S, y)) <= self.gate:
                    out.add(j)
        return out

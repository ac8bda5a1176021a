"""Fragment stitching: the fragment that re-confirms after a gap continues the old identity.

The paper (Sec. Track fragmentation): "a republished coasted track is not merged with the
fragment that later re-confirms, so continuity and identity move independently".
:class:`StitchingTrackManager` is the :class:`~.manager.TrackManager` that does merge them:

* every confirmed track the deleter ends is kept, with its last state ``(x, P)`` at the time
  ``t_d`` of deletion, for ``horizon_s`` seconds (the identity stays available);
* when a track becomes confirmed, it is compared with every *older* confirmed track that was
  not updated in this CPI (coasting, still live) and every kept deleted track, predicted to
  now by the CV model (``x_o = F(a) x``, ``P_o = F(a) P F(a)^T + Q(a)``, ``a = t - t_d``):
  ``d2 = (x_n - x_o)^T (P_n + P_o)^-1 (x_n - x_o)`` over the full state;
* the candidate with the smallest ``d2 <= gate`` gives the fragment its identifier, birth CPI
  and update count, and is removed (a coasting track ends there). When the old track's last
  update precedes the fragment's birth the two estimates are independent and are fused,
  ``P = (P_n^-1 + P_o^-1)^-1``, ``x = P (P_n^-1 x_n + P_o^-1 x_o)`` (the old track's velocity
  is what a fresh fragment lacks); otherwise the fragment keeps its own state.

Identifiers must be unique (``id_policy: unique``): a reused pool slot is not an identity.
"""

from __future__ import annotations

from dataclasses import dataclass
from weakref import WeakKeyDictionary

import numpy as np
from ..chisquare import chi2_ppf
from ..config import TrackerConfig
from .deleter import CoastLimitDeleter, CompositeDeleter, FailedConfirmationDeleter
from .ekf import ConstantVelocityPredictor
from .manager import MahalanobisMerger, MofNConfirmer, TrackManager, UniqueIdPolicy
from .types import Track


@dataclass
class DeletedTrack:
    """A deleted confirmed track's identity and last state (time ``t_s`` [s])."""

    id: int
    born_cpi: int
    num_updates: int
    last_update_t: float
    t_s: float
    x: np.ndarray
    P: np.ndarray


class StitchingTrackManager(TrackManager):
    """:class:`TrackManager` plus fragment stitching (module docstring).

    Parameters
    ----------
    gate : float
        Threshold on ``d2`` (full state).
    horizon_s : float
        Lifetime of a deleted track's identity [s].
    predictor : ConstantVelocityPredictor
        The tracker's CV model.
    """

    def __init__(self, confirmer, deleter, ids, merger, gate: float, horizon_s: float,
                 predictor: ConstantVelocityPredictor):
        super().__init__(confirmer, deleter, ids, merger)
        self.gate = gate
        self.horizon_s = horizon_s
        self.predictor = predictor
        self.deleted: list[DeletedTrack] = []
        self.stitches: list[tuple[int, int]] = []  # (fragment's own id, identity it took)
        self._born_t: WeakKeyDictionary = WeakKeyDictionary()  # track -> time of its first CPI [s]

    @classmethod
    def from_config(cls, cfg: TrackerConfig) -> "StitchingTrackManager":
        dim = 2 if cfg.kind == "2d" else 3
        deleter = CompositeDeleter([FailedConfirmationDeleter(cfg.confirm_n),
                                    CoastLimitDeleter(cfg.coast_limit, cfg.adaptive_coast)])
        gate = cfg.stitching.gate if cfg.stitching.gate is not None else chi2_ppf(0.99, 2 * dim)
        return cls(MofNConfirmer(cfg.confirm_m, cfg.confirm_n), deleter, UniqueIdPolicy(),
                   MahalanobisMerger(cfg.merge_gate) if cfg.merge else None, gate, cfg.stitching.horizon_s,
                   ConstantVelocityPredictor(cfg.sigma_a_mps2, dim))

    def manage_at(self, tracks: list[Track], t_s: float) -> list[Track]:
        """Confirm, stitch the newly confirmed, delete (keeping the deleted identities), merge."""
        was = {id(tr): tr.confirmed for tr in tracks}
        for tr in tracks:
            if not tr.hits:
                self._born_t[tr] = t_s
        for tr in tracks:
            self.confirmer.record(tr)
        self.deleted = [d for d in self.deleted if t_s - d.t_s <= self.horizon_s]
        ended: set[int] = set()
        for tr in tracks:
            if tr.confirmed and not was[id(tr)]:
                ended |= self._stitch(tr, tracks, ended, t_s)
        tracks = [tr for tr in tracks if id(tr) not in ended]
        dead = self.deleter.delete_tracks(tracks)
        for tr in tracks:
            if tr in dead and tr.confirmed:
                self.deleted.append(DeletedTrack(tr.id, tr.born_cpi, tr.num_updates, tr.last_update_t, t_s,
                                                 tr.ekf.x.copy(), tr.ekf.P.copy()))
        survivors = [tr for tr in tracks if tr not in dead]
        return self.merger.merge(survivors) if self.merger is not None else survivors

    def _stitch(self, new: Track, tracks: list[Track], ended: set[int], t_s: float) -> set[int]:
        """Give ``new`` the identity of its best match; returns the live tracks it ends."""
        best, best_d2 = None, self.gate
        for tr in tracks:
            if tr is new or id(tr) in ended or not tr.confirmed or tr.updated_now or tr.born_cpi > new.born_cpi:
                continue
            d2 = _d2(new.ekf.x, new.ekf.P, tr.ekf.x, tr.ekf.P)
            if d2 <= best_d2:
                best, best_d2 = tr, d2
        for d in self.deleted:
            x, P = self.predictor.predict_moments(d.x, d.P, t_s - d.t_s) if t_s > d.t_s else (d.x, d.P)
            d2 = _d2(new.ekf.x, new.ekf.P, x, P)
            if d2 <= best_d2:
                best, best_d2 = (d, x, P), d2
        if best is None:
            return set()
        if isinstance(best, Track):
            old_id, born, n_upd, t_u, x, P = best.id, best.born_cpi, best.num_updates, best.last_update_t, \
                best.ekf.x, best.ekf.P
            out = {id(best)}
        else:
            d, x, P = best
            old_id, born, n_upd, t_u = d.id, d.born_cpi, d.num_updates, d.last_update_t
            self.deleted.remove(d)
            out = set()
        if t_u < self._born_t.get(new, -np.inf):
            # independent estimates: the old track's last update precedes the fragment's birth
            Pn_inv, Po_inv = np.linalg.inv(new.ekf.P), np.linalg.inv(P)
            Pf = np.linalg.inv(Pn_inv + Po_inv)
            xf = Pf @ (Pn_inv @ new.ekf.x + Po_inv @ x)
            new.ekf.f.x, new.ekf.f.P = xf, 0.5 * (Pf + Pf.T)
        self.stitches.append((new.id, old_id))
        new.id, new.born_cpi, new.num_updates = old_id, born, new.num_updates + n_upd
        return out


def _d2(xa, Pa, xb, Pb) -> float:
    d = xa - xb
    return float(d @ np.linalg.solve(Pa + Pb, d))

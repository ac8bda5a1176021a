"""Bridging role: time-driven republication of confirmed tracks across detection gaps.

The xApp is event-driven (it runs when reports arrive); a consumer that polls at a fixed
period still wants a position for a confirmed track during a fade. The bridge keeps each
confirmed track's last measured posterior and, at every tick of radio time, publishes its
open-loop CV prediction (flagged ``bridged``) until a measurement returns or the horizon
passes. It only reads tracker state, so the tracker's own rows are unchanged by it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Iterable

import numpy as np

from ..config import TrackerConfig
from ..config.tracker import BridgingConfig
from .ekf import ConstantVelocityPredictor, Predictor
from .types import Track, track_row


class Bridger(ABC):
    """Produces the extra (bridged) rows of one CPI."""

    @abstractmethod
    def bridge(self, cpi: int, t_s: float, tracks: Iterable[Track]) -> list[dict]:
        """Rows to publish after the tracker's own at CPI ``cpi``, time ``t_s`` [s]."""


class NoBridging(Bridger):
    def bridge(self, cpi: int, t_s: float, tracks: Iterable[Track]) -> list[dict]:
        return []


class TimeDrivenBridger(Bridger):
    """Coast-bridging on a fixed tick grid ``k * period_s`` of radio time.

    At every tick ``t_k <= t_s`` not yet served, each stored track not measured in this CPI
    with age ``a = t_s - t_u`` in ``(0, horizon_s]`` since its last confirmed update
    ``(t_u, x_u, P_u)`` is republished with the CV prediction (paper eq. kf_pred)

    ``x = F(a) x_u``,  ``P = F(a) P_u F(a)^T + Q(a)``

    with Q the DWNA process noise of the tracker's ``sigma_a`` (Bar-Shalom, Li & Kirubarajan
    2001, Sec. 6.3.2): the prediction is as uncertain as the filter's own would be after ``a``
    seconds without a measurement. A track older than the horizon is forgotten. Stored
    posteriors outlive the tracker's deletion of the track (the bridge reads state only).

    Parameters
    ----------
    period_s, horizon_s : float
        Tick period and maximum age of a bridged prediction [s].
    predictor : Predictor
        The CV predictor (the tracker's model).
    dim : int
        2 or 3 (state dimension 4 or 6).
    height_m : float
        Height published by a 2-D track [m].
    """

    def __init__(self, period_s: float, horizon_s: float, predictor: Predictor, dim: int, height_m: float):
        self.period_s = period_s
        self.horizon_s = horizon_s
        self.predictor = predictor
        self.dim = dim
        self.height_m = height_m
        self.next_tick_s = period_s
        # track id -> (t_u [s], x_u [n], P_u [n, n]) of its last confirmed, measured update;
        # insertion order is the publication order
        self.last_post: dict[int, tuple[float, np.ndarray, np.ndarray]] = {}

    @classmethod
    def from_config(cls, bridging: BridgingConfig, tcfg: TrackerConfig, dim: int) -> "TimeDrivenBridger":
        return cls(bridging.period_s, bridging.horizon_s, ConstantVelocityPredictor(tcfg.sigma_a_mps2, dim), dim,
                   tcfg.height_prior_m)

    def bridge(self, cpi: int, t_s: float, tracks: Iterable[Track]) -> list[dict]:
        measured = set()
        for tr in tracks:
            if tr.confirmed and tr.updated_now:
                self.last_post[tr.id] = (t_s, tr.ekf.x.copy(), tr.ekf.P.copy())
                measured.add(tr.id)
        rows = []
        while self.next_tick_s <= t_s:
            for tid, (t_u, x, P) in list(self.last_post.items()):
                age = t_s - t_u
                if tid in measured or age <= 0:
                    continue
                if age > self.horizon_s:
                    del self.last_post[tid]
                    continue
                xb, Pb = self.predictor.predict_moments(x, P, age)
                rows.append(track_row(cpi, t_s, tid, "coasted", xb, Pb, self.dim, self.height_m, np.nan, -1, -1,
                                      True))
            self.next_tick_s += self.period_s
        return rows

"""Track-manager role: hit history, M-of-N confirmation, deletion, merging and identifiers
(paper Sec. EKF xApp Integration: 1-of-1 initiation, coast limit 5, three reusable slots).

Stone Soup splits these over its initiators (M-of-N via ``MultiMeasurementInitiator``),
deleters and trackers; here :class:`TrackManager` composes the small parts:
:class:`MofNConfirmer`, a :class:`~.deleter.Deleter`, an optional :class:`Merger`
(:class:`MahalanobisMerger`) and an :class:`IdPolicy` (:class:`PoolIdPolicy` or
:class:`UniqueIdPolicy`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Iterable

import numpy as np

from ..config import TrackerConfig
from .deleter import CoastLimitDeleter, CompositeDeleter, Deleter, FailedConfirmationDeleter
from .types import Track


class IdPolicy(ABC):
    """Hands out track identifiers."""

    @abstractmethod
    def new_id(self, active_ids: Iterable[int]) -> int | None:
        """An identifier not in ``active_ids``, or None when none is available."""


class PoolIdPolicy(IdPolicy):
    """A fixed pool ``0 .. size-1``: the lowest free slot, None when all are held.

    What an xApp with a fixed number of published track slots does; a deleted track's slot is
    reused by the next birth.
    """

    def __init__(self, size: int):
        self.size = size

    def new_id(self, active_ids: Iterable[int]) -> int | None:
        used = set(active_ids)
        free = [i for i in range(self.size) if i not in used]
        return free[0] if free else None


class UniqueIdPolicy(IdPolicy):
    """0, 1, 2, ... never reused (what identity metrics need)."""

    def __init__(self):
        self.next_id = 0

    def new_id(self, active_ids: Iterable[int]) -> int | None:
        self.next_id += 1
        return self.next_id - 1


class MofNConfirmer:
    """Hit history and M-of-N confirmation (Blackman & Popoli, *Design and Analysis of Modern
    Tracking Systems*, 1999, sequential M-of-N track confirmation).

    Each CPI appends ``1`` (updated) or ``0`` to the track's hits and counts consecutive misses;
    a tentative track is confirmed once its last ``N`` entries hold at least ``M`` hits.
    Confirmation is permanent.
    """

    def __init__(self, confirm_m: int, confirm_n: int):
        self.confirm_m = confirm_m
        self.confirm_n = confirm_n

    def record(self, track: Track) -> None:
        track.hits.append(1 if track.updated_now else 0)
        track.misses = 0 if track.updated_now else track.misses + 1
        if not track.confirmed and sum(track.hits[-self.confirm_n:]) >= self.confirm_m:
            track.confirmed = True


class Merger(ABC):
    """Removes duplicate tracks of one target."""

    @abstractmethod
    def merge(self, tracks: list[Track]) -> list[Track]:
        """The tracks kept, in their input order."""


class MahalanobisMerger(Merger):
    """Drops the younger of two tracks whose horizontal positions are statistically equal.

    Tracks a, b are duplicates when ``d^T (P_a + P_b)^-1 d < gate`` with ``d = p_a - p_b`` the
    x-y position difference [m] and ``P`` the x-y covariance blocks [m^2] (the track-to-track
    test that ignores the cross-covariance). Of a duplicate pair the track with more updates
    (then the earlier birth) is kept. Pairs are scanned in list order and a dropped track is not
    compared again.

    Parameters
    ----------
    gate : float
        Threshold on the squared Mahalanobis distance (2 dof).
    """

    def __init__(self, gate: float):
        self.gate = gate

    def merge(self, tracks: list[Track]) -> list[Track]:
        drop = set()
        for a in range(len(tracks)):
            for b in range(a + 1, len(tracks)):
                ta, tb = tracks[a], tracks[b]
                if ta.id in drop or tb.id in drop:
                    continue
                d = ta.ekf.x[:2] - tb.ekf.x[:2]
                S = ta.ekf.P[:2, :2] + tb.ekf.P[:2, :2]
                if d @ np.linalg.solve(S, d) < self.gate:
                    a_older = (ta.num_updates, -ta.born_cpi) >= (tb.num_updates, -tb.born_cpi)
                    drop.add(tb.id if a_older else ta.id)
        return [t for t in tracks if t.id not in drop]


class TrackManager:
    """The end-of-CPI management pass and the identifier source.

    ``manage``: record each track's hit and confirm (M-of-N), delete what the deleter proposes,
    then merge duplicates. ``new_id``: the identifier for a birth.
    """

    def __init__(self, confirmer: MofNConfirmer, deleter: Deleter, ids: IdPolicy, merger: Merger | None = None):
        self.confirmer = confirmer
        self.deleter = deleter
        self.ids = ids
        self.merger = merger

    @classmethod
    def from_config(cls, cfg: TrackerConfig) -> "TrackManager":
        deleter = CompositeDeleter([FailedConfirmationDeleter(cfg.confirm_n),
                                    CoastLimitDeleter(cfg.coast_limit, cfg.adaptive_coast)])
        ids = UniqueIdPolicy() if cfg.id_policy == "unique" else PoolIdPolicy(cfg.id_pool_size)
        return cls(MofNConfirmer(cfg.confirm_m, cfg.confirm_n), deleter, ids,
                   MahalanobisMerger(cfg.merge_gate) if cfg.merge else None)

    def new_id(self, tracks: Iterable[Track]) -> int | None:
        return self.ids.new_id(t.id for t in tracks)

    def manage(self, tracks: list[Track]) -> list[Track]:
        """Survivors of this CPI, in their input order."""
        for tr in tracks:
            self.confirmer.record(tr)
        dead = self.deleter.delete_tracks(tracks)
        survivors = [tr for tr in tracks if tr not in dead]
        return self.merger.merge(survivors) if self.merger is not None else survivors

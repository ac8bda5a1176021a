"""Deleter role: which tracks end after this CPI's management pass (paper Sec. EKF xApp Integration).

Stone Soup layout: :class:`Deleter` is the base (``check_for_deletion`` per track,
``delete_tracks`` over a set), :class:`CoastLimitDeleter` ends a track after too many
consecutive misses (Stone Soup's ``UpdateTimeStepsDeleter``, here with the adaptive limit),
:class:`FailedConfirmationDeleter` ends a tentative track whose M-of-N window has closed, and
:class:`CompositeDeleter` combines them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Iterable, Sequence

from .types import Track


class Deleter(ABC):
    """Proposes tracks for deletion."""

    @abstractmethod
    def check_for_deletion(self, track: Track) -> bool:
        """True when ``track`` should be deleted (its hit history already holds this CPI)."""

    def delete_tracks(self, tracks: Iterable[Track]) -> set[Track]:
        """The subset of ``tracks`` to delete."""
        return {tr for tr in tracks if self.check_for_deletion(tr)}


class CoastLimitDeleter(Deleter):
    """Deletes a track after more than ``limit`` consecutive CPIs without an update.

    ``limit = coast_limit``; with ``adaptive`` a confirmed track earns one more CPI per ten
    updates, ``limit = min(2 L, L + floor(num_updates / 10))``, so a long-held track survives
    a longer fade than a fresh one without coasting clutter longer.

    Parameters
    ----------
    coast_limit : int
        ``L``, the misses tolerated [CPIs]; the track is deleted at miss ``L + 1``.
    adaptive : bool
        Whether confirmed tracks get the update-count extension.
    """

    def __init__(self, coast_limit: int, adaptive: bool = False):
        self.coast_limit = coast_limit
        self.adaptive = adaptive

    def limit(self, track: Track) -> int:
        """Misses tolerated for ``track`` [CPIs]."""
        if self.adaptive and track.confirmed:
            return min(2 * self.coast_limit, self.coast_limit + track.num_updates // 10)
        return self.coast_limit

    def check_for_deletion(self, track: Track) -> bool:
        return track.misses > self.limit(track)


class FailedConfirmationDeleter(Deleter):
    """Deletes a tentative track once its first ``confirm_n`` CPIs passed without confirmation.

    Parameters
    ----------
    confirm_n : int
        ``N`` of the M-of-N rule: the length of the confirmation window [CPIs].
    """

    def __init__(self, confirm_n: int):
        self.confirm_n = confirm_n

    def check_for_deletion(self, track: Track) -> bool:
        return not track.confirmed and len(track.hits) >= self.confirm_n


class CompositeDeleter(Deleter):
    """Deletes when any (``intersect=False``) or every (``intersect=True``) deleter agrees."""

    def __init__(self, deleters: Sequence[Deleter], intersect: bool = False):
        self.deleters = list(deleters)
        self.intersect = intersect

    def check_for_deletion(self, track: Track) -> bool:
        votes = (d.check_for_deletion(track) for d in self.deleters)
        return all(votes) if self.intersect else any(votes)

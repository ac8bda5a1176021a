"""Updater role: a track's posterior from its assigned detection (paper eq. kf_upd).

Stone Soup layout: :class:`Updater` is the base, :class:`BistaticEKFUpdater` the EKF update
with the detection's own pair model (sequential per-pair updates, paper Sec. Bistatic EKF
Tracker); the predictor sits with the filter in :mod:`.ekf`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from .types import PairMeasurements, Track


class Updater(ABC):
    """Updates a track with one detection and records the hit."""

    @abstractmethod
    def update(self, track: Track, meas: PairMeasurements, j: int, R: np.ndarray, t_s: float) -> float:
        """Update ``track`` with detection ``j`` of ``meas`` at time ``t_s`` [s]; returns the NIS."""


class BistaticEKFUpdater(Updater):
    """EKF update ``x+ = x + K y``, ``P+ = (I - K H) P`` with ``K = P H^T S^-1`` (Bar-Shalom,
    Li & Kirubarajan 2001, Sec. 10.3), ``H`` the numerical Jacobian of the pair's ``h``.

    Besides the state it updates the track's SNR estimate, an exponential average
    ``s <- 0.7 s + 0.3 s_j`` [dB] (the first detection sets it), which the associator's
    SNR-consistency term compares against; and the per-CPI bookkeeping (NIS, detection rank,
    pair, update time and count).
    """

    # Weights of the SNR average. Two literals, not (1 - a, a): 1 - 0.3 != 0.7 in binary64.
    SNR_MEMORY = 0.7
    SNR_GAIN = 0.3

    def update(self, track: Track, meas: PairMeasurements, j: int, R: np.ndarray, t_s: float) -> float:
        track.nis = track.ekf.update(meas.z[j], meas.model, R)
        return self.record(track, meas, j, t_s)

    def record(self, track: Track, meas: PairMeasurements, j: int, t_s: float) -> float:
        """Per-CPI bookkeeping of an update by detection ``j``: rank, pair, SNR average, counts."""
        snr = meas.snr_db[j]
        track.updated_now, track.detection, track.pair = True, int(meas.rank[j]), meas.pair
        track.snr_db = snr if np.isnan(track.snr_db) else self.SNR_MEMORY * track.snr_db + self.SNR_GAIN * snr
        track.last_update_t = t_s
        track.num_updates += 1
        return track.nis

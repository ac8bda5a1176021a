"""Single-peak non-maximum suppression over detected range-Doppler cells."""

from __future__ import annotations

import numpy as np


def single_peak_nms(r: np.ndarray, d: np.ndarray, power: np.ndarray, range_radius: int,
                    doppler_radius: int | None, num_doppler: int, max_peaks: int) -> np.ndarray:
    """Greedy NMS: keep the strongest cell, drop weaker cells within the radius, repeat.

    Range distance is linear (the gated range axis does not wrap); Doppler distance is
    circular. ``doppler_radius=None`` suppresses across all Doppler bins. Returns indices into
    the inputs of the kept peaks, strongest first (at most ``max_peaks``).
    """
    order = np.argsort(-power, kind="stable")
    r, d = r[order], d[order]
    alive = np.ones(len(order), bool)
    keep = []
    while len(keep) < max_peaks:
        idx = np.flatnonzero(alive)
        if idx.size == 0:
            break
        i = idx[0]
        keep.append(order[i])
        near = np.abs(r - r[i]) <= range_radius
        if doppler_radius is not None:
            dd = np.abs(d - d[i])
            near &= np.minimum(dd, num_doppler - dd) <= doppler_radius
        alive &= ~near
    return np.array(keep, dtype=int)

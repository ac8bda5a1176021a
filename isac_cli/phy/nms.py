"""Single-peak non-maximum suppression over detected range-Doppler cells."""

from __future__ import annotations

import numpy as np


def single_peak_nms(r: np.ndarray, d: np.ndarray, power: np.ndarray, range_radius: int,
                    doppler_radius: int | None, num_doppler: int, max_peaks: int,
                    image_band: tuple[int, int] | None = None) -> np.ndarray:
    """Greedy NMS: keep the strongest cell, drop weaker cells within the radius, repeat.

    Range distance is linear (the gated range axis does not wrap); Doppler distance is
    circular. ``doppler_radius=None`` suppresses across all Doppler bins. ``image_band``
    ``(centre_bin, radius)``: a kept peak also drops the weaker cells of its range neighbourhood
    whose Doppler bin is within ``radius`` of ``centre_bin`` (the clutter canceller's image of the
    peak, :func:`canceller_image_band`). Returns indices into the inputs of the kept peaks,
    strongest first (at most ``max_peaks``).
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
            in_range = near
            dd = np.abs(d - d[i])
            near = in_range & (np.minimum(dd, num_doppler - dd) <= doppler_radius)
            if image_band is not None:
                db = np.abs(d - image_band[0])
                near |= in_range & (np.minimum(db, num_doppler - db) <= image_band[1])
        alive &= ~near
    return np.array(keep, dtype=int)


def canceller_image_band(num_occasions: int, num_doppler: int, doppler_window: str | None) -> tuple[int, int]:
    """``(zero-Doppler bin, radius)`` of the clutter canceller's image of a target [Doppler bins].

    Deflation (paper eq. defl_H) removes from every return its projection on the clutter vector
    ``u``: a target ``x`` leaves ``x - u (u^H x)``, and its windowed Doppler spectrum is
    ``X_w(f) - (u^H x) U_w(f)``. With the static subspace at zero Doppler (after CFO
    compensation, ``u`` constant over the CPI) the second term is a replica of the target, at its
    range and direction, shaped like the Doppler window's main lobe around zero Doppler, of
    relative amplitude the rectangular-window Dirichlet kernel at the target's Doppler (about
    -18 dB 2.5 native bins out). A target crossing zero Doppler is split into two lobes around the
    notch the same way. The band is that main lobe: ``floor(f_null * num_doppler)`` bins either
    side of bin ``num_doppler // 2`` (:func:`~.rdmap.mainlobe_halfwidth_cycles`).
    """
    from .rdmap import mainlobe_halfwidth_cycles

    f_null = mainlobe_halfwidth_cycles(doppler_window, num_occasions)
    return num_doppler // 2, int(np.floor(f_null * num_doppler + 1e-9))

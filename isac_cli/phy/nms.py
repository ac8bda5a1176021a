"""Single-peak non-maximum suppression over detected range-Doppler cells."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def single_peak_nms(r: np.ndarray, d: np.ndarray, power: np.ndarray, range_radius: int,
                    doppler_radius: int | None, num_doppler: int, max_peaks: int,
                    image_band: "ImageBand | None" = None, signature: np.ndarray | None = None) -> np.ndarray:
    """Greedy NMS: keep the strongest cell, drop weaker cells within the radius, repeat.

    Range distance is linear (the gated range axis does not wrap); Doppler distance is
    circular. ``doppler_radius=None`` suppresses across all Doppler bins. ``image_band``
    (:class:`ImageBand`): a kept peak in one of its ``source`` bins also drops the weaker cells of
    its range neighbourhood whose Doppler bin is within ``radius`` of ``centre`` (the clutter
    canceller's image of the peak, :func:`canceller_image_band`) and, with ``signature`` (complex
    [cell, port], each cell's array snapshot), whose direction is within the array's half-power
    beam of the peak's: ``|a_i^H a_c|^2 >= |a_i|^2 |a_c|^2 / 2`` (an image has its source's
    direction; a target in another beam is resolved by the array). Returns indices into the
    inputs of the kept peaks, strongest first (at most ``max_peaks``).
    """
    order = np.argsort(-power, kind="stable")
    r, d = r[order], d[order]
    if signature is not None:
        a = signature[order]
        a2 = np.sum(np.abs(a) ** 2, axis=1)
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
            if image_band is not None and image_band.source[d[i]]:
                db = np.abs(d - image_band.centre)
                image = in_range & (np.minimum(db, num_doppler - db) <= image_band.radius)
                if signature is not None:
                    image &= 2 * np.abs(a @ a[i].conj()) ** 2 >= a2 * a2[i]
                near |= image
        alive &= ~near
    return np.array(keep, dtype=int)


@dataclass(frozen=True)
class ImageBand:
    """Where the clutter canceller puts a target's image, and which targets' images can be seen.

    centre, radius : the band, Doppler bins within ``radius`` of ``centre`` (zero Doppler)
    source : bool array [doppler bin]; a peak in that bin can have an image above the keep window
    """

    centre: int
    radius: int
    source: np.ndarray


def canceller_image_band(num_occasions: int, num_doppler: int, doppler_window: str | None,
                         keep_within_db: float | None = None) -> ImageBand:
    """The clutter canceller's zero-Doppler image of a target (:class:`ImageBand`).

    Deflation (paper eq. defl_H) removes from every return its projection on the clutter vector
    ``u``: a target ``x`` leaves ``x - u (u^H x)``. With the static subspace at zero Doppler (after
    CFO compensation, ``u`` constant over the CPI) ``u (u^H x)`` is the target's CPI mean, so its
    windowed Doppler spectrum is ``X_w(f) - xbar W(f)``: a replica of the target at its range and
    direction, shaped like the Doppler window's main lobe around zero Doppler. Relative to the
    target's peak ``A W(0)`` its amplitude at zero Doppler is at most ``|D_N(f)| + |W(f)| / W(0)``,
    with ``D_N`` the N-point rectangular Dirichlet kernel at the target's Doppler ``f`` (about
    -18 dB 2.5 native bins out); a target crossing zero Doppler is split into two lobes the same
    way.

    The band is the window's main lobe, ``floor(f_null * num_doppler)`` bins either side of bin
    ``num_doppler // 2`` (:func:`~.rdmap.mainlobe_halfwidth_cycles`). A peak is a ``source``
    where that bound, squared and over the peak's own scalloping (the worst target frequency in
    its bin), reaches the keep-strongest window (``keep_within_db`` below the peak: a fainter
    image is dropped by that window anyway); every bin with ``keep_within_db`` None.
    """
    from .rdmap import mainlobe_halfwidth_cycles, window_values

    f_null = mainlobe_halfwidth_cycles(doppler_window, num_occasions)
    centre, radius = num_doppler // 2, int(np.floor(f_null * num_doppler + 1e-9))
    if keep_within_db is None:
        return ImageBand(centre, radius, np.ones(num_doppler, bool))
    w = window_values(doppler_window, num_occasions)
    l = np.arange(num_occasions)

    def spectrum(f):  # |W(f)| / W(0)
        return np.abs(np.exp(-2j * np.pi * np.asarray(f)[..., None] * l) @ w) / w.sum()

    def dirichlet(f):  # |sin(pi f N) / (N sin(pi f))|, 1 at f = 0
        den = num_occasions * np.sin(np.pi * f)
        at_zero = np.abs(den) < 1e-12
        return np.where(at_zero, 1.0, np.abs(np.sin(np.pi * f * num_occasions) / np.where(at_zero, 1.0, den)))

    f_bin = (np.arange(num_doppler) - centre) / num_doppler
    off = np.linspace(-0.5, 0.5, 17) / num_doppler  # target frequencies across a bin
    f = f_bin[:, None] + off[None, :]
    bound = np.max(((dirichlet(f) + spectrum(f)) / spectrum(off)[None, :]) ** 2, axis=1)
    return ImageBand(centre, radius, bound >= 10 ** (-keep_within_db / 10))

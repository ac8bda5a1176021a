"""Range-Doppler map (paper eqs. rd_map and nc_combine)."""

from __future__ import annotations

import numpy as np
import scipy.fft as sfft
from scipy.signal import get_window


def _window(kind: str | None, n: int, dtype) -> np.ndarray | None:
    if kind in (None, "none", "rect"):
        return None
    return get_window(kind, n, fftbins=False).astype(dtype)


def range_doppler(h: np.ndarray, num_range: int = 4096, num_doppler: int = 128,
                  range_window: str | None = None, doppler_window: str | None = None,
                  workers: int = 1, range_bins: np.ndarray | None = None) -> np.ndarray:
    """Complex range-Doppler cells per port.

    ``range_bins`` (optional int array) restricts the Doppler transform to those range bins of
    the zero-padded profile; the result then has ``len(range_bins)`` range rows.

    ``X[p, m, n] = sum_l w_l (sum_k w_k H[p, l, k] e^{+j 2 pi m k / K}) e^{-j 2 pi (n - N/2) l / N}``:
    range by a zero-padded inverse DFT over tones, Doppler by a zero-padded DFT over occasions,
    zero Doppler at index N/2 (the shift is applied as the slow-time modulation ``(-1)^l``-type
    factor ``e^{j pi l}`` for even N, so no copy of the map is needed).

    h : complex [port, occasion, tone]; returns complex64 [port, range_bin, doppler_bin].
    """
    n_occ = h.shape[1]
    mod = np.exp(1j * np.pi * np.arange(n_occ) * (2 * (num_doppler // 2) / num_doppler)).astype(np.complex64)
    wd = _window(doppler_window, n_occ, np.float32)
    if wd is not None:
        mod = mod * wd
    wr = _window(range_window, h.shape[2], np.float32)
    h = h.astype(np.complex64, copy=False) * mod[None, :, None]
    if wr is not None:
        h = h * wr[None, None, :]
    # Inverse DFT without the 1/K factor (norm="forward" scales only the forward transform).
    r = sfft.ifft(h, n=num_range, axis=2, norm="forward", workers=workers)  # [p, occ, range]
    if range_bins is not None:
        r = r[:, :, range_bins]
    x = sfft.fft(r, n=num_doppler, axis=1, workers=workers, overwrite_x=True)  # [p, doppler, range]
    return x.transpose(0, 2, 1)  # a view: [p, range, doppler]


def noncoherent_sum(x: np.ndarray) -> np.ndarray:
    """``sum_p |X_p|^2`` over ports: float32 [range, doppler]."""
    xt = x.transpose(0, 2, 1)  # contiguous when x came from range_doppler
    p = np.einsum("pdr,pdr->dr", xt.real, xt.real)
    p += np.einsum("pdr,pdr->dr", xt.imag, xt.imag)
    return p.T

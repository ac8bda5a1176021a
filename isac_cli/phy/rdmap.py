"""Range-Doppler map (paper eqs. rd_map and nc_combine)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

# scipy.fft / scipy.signal are imported where used: importing scipy.signal pulls in most of scipy
# (stats, optimize, ...), and this module is reachable from start-up paths such as validation.


def _window(kind: str | None, n: int, dtype) -> np.ndarray | None:
    """Symmetric window ``kind`` of ``n`` points (None for none/rect), cached read-only: a
    ``get_window`` call costs far more than the multiply it feeds."""
    if kind in (None, "none", "rect"):
        return None
    return _window_cached(kind, n, np.dtype(dtype).str)


# Symmetric general-cosine windows ``w = sum_k a_k cos(k x)``, x = linspace(-pi, pi, n), with
# scipy.signal.windows' coefficients and its order of operations (so the same bits; checked in
# tests/test_phy.py): the common windows without importing scipy.signal (~0.7 s, most of scipy).
_COSINE_WINDOWS = {"hann": (0.5, 0.5), "hamming": (0.54, 1.0 - 0.54), "blackman": (0.42, 0.50, 0.08)}


def _general_cosine(n: int, a: tuple[float, ...]) -> np.ndarray:
    if n <= 1:
        return np.ones(n)
    fac = np.linspace(-np.pi, np.pi, n, dtype=np.float64)
    w = np.zeros(n, dtype=np.float64)
    for k, ak in enumerate(np.asarray(a, np.float64)):
        w += ak * np.cos(k * fac)
    return w


@lru_cache(maxsize=32)
def _window_cached(kind: str, n: int, dtype: str) -> np.ndarray:
    if kind in _COSINE_WINDOWS:
        w = _general_cosine(n, _COSINE_WINDOWS[kind]).astype(dtype)
    else:
        from scipy.signal import get_window

        w = get_window(kind, n, fftbins=False).astype(dtype)
    w.flags.writeable = False
    return w


def window_values(kind: str | None, n: int) -> np.ndarray:
    """The ``n``-point window ``kind`` as float64 values, ones for none/rect."""
    w = _window(kind, n, np.float64)
    return np.ones(n) if w is None else np.asarray(w, np.float64)


@lru_cache(maxsize=None)
def mainlobe_halfwidth_cycles(kind: str | None, n: int) -> float:
    """First null of the ``n``-point window's spectrum |W(f)|, f in cycles per sample (the main
    lobe's half-width; rect: 1 / n, symmetric Hann: 2 / (n - 1)).

    Found as the first local minimum of |W| on a 64x zero-padded DFT (float64).
    """
    w = window_values(kind, n)
    pad = 64 * n
    mag = np.abs(np.fft.rfft(w, pad))
    rising = np.flatnonzero(np.diff(mag) > 0)
    if rising.size == 0:
        raise ValueError(f"window {kind!r} of {n} points has no spectral null below Nyquist")
    return float(rising[0]) / pad


def range_dft_matrix(num_tones: int, num_range: int, range_bins: np.ndarray, dtype=np.complex64,
                     window: str | None = None) -> np.ndarray:
    """Pruned inverse DFT matrix ``F[k, m] = w_k e^{+j 2 pi k b_m / K}`` [tone, len(range_bins)].

    ``h @ F`` are the bins ``range_bins`` of the ``K``-point zero-padded inverse DFT over tones
    (without 1/K), i.e. of ``ifft(h, n=K, norm="forward")``. The phase ``k b_m mod K`` is reduced
    in integers and evaluated in float64 before the cast, so each entry is accurate to the
    rounding of ``dtype``; ``window`` (a tone window, :func:`_window`) multiplies row k. Cached
    per (tones, K, bins, dtype, window), read-only.
    """
    key = (num_tones, num_range, np.dtype(dtype).str, np.asarray(range_bins, np.int64).tobytes(), window)
    f = _DFT_CACHE.get(key)
    if f is None:
        b = np.asarray(range_bins, np.int64) % num_range
        f = np.exp(2j * np.pi * ((np.arange(num_tones, dtype=np.int64)[:, None] * b[None, :]) % num_range)
                   / num_range).astype(dtype)
        wr = _window(window, num_tones, np.float32)
        if wr is not None:
            f *= wr[:, None]
        f.flags.writeable = False
        if len(_DFT_CACHE) >= 16:
            _DFT_CACHE.pop(next(iter(_DFT_CACHE)))
        _DFT_CACHE[key] = f
    return f


_DFT_CACHE: dict[tuple, np.ndarray] = {}


def slow_time_factor(num_occasions: int, num_doppler: int, doppler_window: str | None = None,
                     phase_step_rad: float = 0.0) -> np.ndarray:
    """Per-occasion factor applied before the Doppler DFT: complex64 [occasion].

    ``w_l e^{j pi l 2 (N/2) / N} e^{-j phi l}``: the Doppler window, the shift that puts zero
    Doppler at index N/2 (so no copy of the map is needed) and the removal of a CFO phase ramp
    of ``phi`` per occasion (:func:`~isac_cli.phy.preprocess.compensate_cfo`).
    """
    l = np.arange(num_occasions)
    f = np.exp(1j * np.pi * l * (2 * (num_doppler // 2) / num_doppler))
    if phase_step_rad:
        f = f * np.exp(-1j * phase_step_rad * l)
    f = f.astype(np.complex64)
    wd = _window(doppler_window, num_occasions, np.float32)
    return f if wd is None else f * wd


#: Relative cut of the factored range DFT (:func:`range_dft_factors`): singular values of ``F``
#: below this fraction of the largest are dropped. 2^-24, the unit roundoff of float32, the
#: precision the map is computed and kept in.
RANGE_DFT_RTOL = 2.0 ** -24


def range_dft_factors(num_tones: int, num_range: int, range_bins: np.ndarray,
                      window: str | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """``F ~ A @ B``, the truncated SVD of the pruned DFT matrix (:func:`range_dft_matrix`), or
    None where it saves less than half the multiplies of ``h @ F``.

    The columns of ``F`` sample ``e^{+j 2 pi k b / K}`` at ``len(range_bins)`` consecutive bins
    ``b``, spaced ``1/K`` in the tone-domain frequency: over ``num_tones`` tones the block is
    band-limited with time-bandwidth product ``num_tones * len(range_bins) / K`` (19.2 for 624
    tones and 126 of 4096 bins), so ``F``'s singular values fall below :data:`RANGE_DFT_RTOL`
    after about that many plus a logarithmic tail (33 there, against 126 columns; Slepian 1978,
    the discrete prolate spheroidal sequences). The SVD is taken in float64 on one BLAS thread
    (the same factors under any thread count), singular values folded into ``B``.

    Returns A : complex64 [tone, rank] and B : complex64 [rank, len(range_bins)], read-only and
    cached per (tones, K, bins, window).
    """
    bins = np.asarray(range_bins, np.int64)
    if min(num_tones, len(bins)) > 512:  # a long block (the full profile): no gain worth an SVD
        return None
    return _range_dft_factors(num_tones, num_range, bins.tobytes(), window)


@lru_cache(maxsize=16)
def _range_dft_factors(num_tones: int, num_range: int, bins_bytes: bytes,
                       window: str | None) -> tuple[np.ndarray, np.ndarray] | None:
    from ..determinism import one_thread

    f = range_dft_matrix(num_tones, num_range, np.frombuffer(bins_bytes, np.int64), np.complex128, window)
    with one_thread():
        u, sv, vh = np.linalg.svd(f, full_matrices=False)
    rank = int(np.count_nonzero(sv > RANGE_DFT_RTOL * sv[0]))
    if 2 * rank * (f.shape[0] + f.shape[1]) > f.shape[0] * f.shape[1]:
        return None
    a = np.ascontiguousarray(u[:, :rank]).astype(np.complex64)
    b = (sv[:rank, None] * vh[:rank]).astype(np.complex64)
    a.flags.writeable = b.flags.writeable = False
    return a, b


def pruned_range_profiles(h: np.ndarray, num_range: int, range_bins: np.ndarray,
                          range_window: str | None = None) -> np.ndarray:
    """Bins ``range_bins`` of the zero-padded range profiles, ``h @ F``.

    ``F`` is :func:`range_dft_matrix` ``[tone, len(range_bins)]`` with the tone window folded in.
    Computed as ``(h @ A) @ B`` with :func:`range_dft_factors` where that is cheaper (126 of
    4096 consecutive bins: rank 33, 3.2x fewer multiplies, 2.7x faster measured), else as
    ``h @ F``. Either way equal to the zero-padded IFFT's bins to float32 rounding (largest error
    against a float64 ``h @ F``, relative to the largest output: 3.6e-7 factored, 4.2e-7 by one
    float32 matmul, measured on white ``h``), not bit for bit.
    h : complex [port, occasion, tone]; returns complex64 [port, occasion, len(range_bins)].
    """
    h = h.astype(np.complex64, copy=False)
    ab = range_dft_factors(h.shape[2], num_range, range_bins, range_window)
    if ab is not None:
        return np.matmul(np.matmul(h, ab[0]), ab[1])
    return np.matmul(h, range_dft_matrix(h.shape[2], num_range, range_bins, window=range_window))


def doppler_cells(r: np.ndarray, num_doppler: int, doppler_window: str | None = None,
                  phase_step_rad: float = 0.0, workers: int = 1) -> np.ndarray:
    """Doppler DFT over occasions of range profiles ``r`` [port, occasion, range]
    (:func:`slow_time_factor` applied first; ``r`` is overwritten). Returns complex64
    [port, range, doppler] (a transposed view), zero Doppler at index N/2."""
    import scipy.fft as sfft

    r *= slow_time_factor(r.shape[1], num_doppler, doppler_window, phase_step_rad)[None, :, None]
    x = sfft.fft(r, n=num_doppler, axis=1, workers=workers, overwrite_x=True)  # [p, doppler, range]
    return x.transpose(0, 2, 1)


def range_doppler(h: np.ndarray, num_range: int = 4096, num_doppler: int = 128,
                  range_window: str | None = None, doppler_window: str | None = None,
                  workers: int = 1, range_bins: np.ndarray | None = None) -> np.ndarray:
    """Complex range-Doppler cells per port.

    ``range_bins`` (optional int array) restricts the map to those range bins of the
    zero-padded profile, computed by :func:`pruned_range_profiles`; the result then has
    ``len(range_bins)`` range rows.

    ``X[p, m, n] = sum_l w_l (sum_k w_k H[p, l, k] e^{+j 2 pi m k / K}) e^{-j 2 pi (n - N/2) l / N}``:
    range by a zero-padded inverse DFT over tones, Doppler by a zero-padded DFT over occasions,
    zero Doppler at index N/2 (see :func:`slow_time_factor`).

    h : complex [port, occasion, tone]; returns complex64 [port, range_bin, doppler_bin].
    """
    import scipy.fft as sfft

    if range_bins is not None:
        # the slow-time factor (per occasion) commutes with the range DFT, so it is applied to
        # the len(range_bins) outputs
        r = pruned_range_profiles(h, num_range, range_bins, range_window)
        return doppler_cells(r, num_doppler, doppler_window, workers=workers)
    mod = slow_time_factor(h.shape[1], num_doppler, doppler_window)
    h = h.astype(np.complex64, copy=False) * mod[None, :, None]
    wr = _window(range_window, h.shape[2], np.float32)
    if wr is not None:
        h *= wr[None, None, :]
    # Inverse DFT without the 1/K factor (norm="forward" scales only the forward transform).
    r = sfft.ifft(h, n=num_range, axis=2, norm="forward", workers=workers)  # [p, occ, range]
    x = sfft.fft(r, n=num_doppler, axis=1, workers=workers, overwrite_x=True)  # [p, doppler, range]
    return x.transpose(0, 2, 1)  # a view: [p, range, doppler]


def noncoherent_sum(x: np.ndarray) -> np.ndarray:
    """``sum_p |X_p|^2`` over ports: float32 [range, doppler].

    One einsum over the interleaved real and imaginary parts (a float32 view when ``x`` came
    from :func:`range_doppler`, whose transposed layout is contiguous), then real^2 + imag^2.
    """
    xt = x.transpose(0, 2, 1)  # [p, doppler, range]
    if not (xt.flags.c_contiguous and xt.dtype == np.complex64):
        xt = np.ascontiguousarray(xt, np.complex64)
    f = xt.view(np.float32)  # [p, doppler, 2 range]: re, im interleaved
    q = np.einsum("pdr,pdr->dr", f, f)
    return (q[:, 0::2] + q[:, 1::2]).T

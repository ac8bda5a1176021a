"""Comb least-squares packing, CFO phase-ramp compensation and clutter-subspace deflation."""

from __future__ import annotations

import math

import numpy as np


def comb_ls(y_grid: np.ndarray, sequence: np.ndarray, bins: np.ndarray) -> np.ndarray:
    """Comb least-squares extraction: ``H[..., m] = Y[..., bins[m]] / s[m]``, packed gap-free.

    y_grid : complex [..., num_subcarriers] demodulated resource grid
    sequence : complex [tone] transmitted SRS symbols; bins : int [tone] their grid indices
    Returns complex [..., tone].
    """
    return y_grid[..., bins] / sequence


def srs_estimate(received) -> np.ndarray:
    """The gNB's SRS channel estimate ``H : complex64 [port, occasion, tone]`` of what the channel
    stage delivered for one pair.

    At waveform fidelity that is the demodulated resource grid
    (:class:`~isac_cli.channel.srs.SrsGrid`: ``grid``, ``bins``, ``reference``), estimated here by
    :func:`comb_ls` (one SRS port per UE: port = rx element). At estimate fidelity the channel
    emulates the LS estimate's statistics directly and delivers ``H`` itself, returned as is.
    """
    if isinstance(received, np.ndarray):
        return received
    return comb_ls(received.grid, received.reference, received.bins)[:, None].astype(np.complex64)


def estimate_cfo_phase_step(h: np.ndarray) -> float:
    """Phase advance per SRS occasion of the dominant static return [rad].

    ``phi = arg sum_{port,tone,l} H[.., l, k] conj(H[.., l-1, k])``: the lag-one slow-time
    correlation is dominated by the strongest (static) return, so its argument is the
    common CFO phase ramp. h : complex [port, occasion, tone].

    One BLAS dot per port over its contiguous block (no copy of the lagged slices). The sums are
    accumulated in the data's precision: for complex64 data the estimate is within ~1e-3 of
    its value, i.e. ~1e-7 rad per occasion for the steps met here, far below a Doppler bin
    (2 pi / N per occasion); a test bounds it against a double-precision sum.
    """
    h = np.ascontiguousarray(h)
    acc = sum(complex(np.vdot(h[p, :-1].ravel(), h[p, 1:].ravel())) for p in range(h.shape[0]))
    return float(np.angle(acc))


def compensate_cfo(h: np.ndarray, phase_step_rad: float) -> np.ndarray:
    """Remove a phase ramp ``exp(j phi l)`` over the occasion axis. h : [port, occasion, tone]."""
    l = np.arange(h.shape[1])
    return h * np.exp(-1j * phase_step_rad * l).astype(h.dtype)[None, :, None]


def _power_iteration(h: np.ndarray, num_iter: int, tol: float | None) -> np.ndarray:
    """:func:`dominant_left_vector`, in the precision of ``h`` (complex64 data, complex64 work)."""
    n_occ, n_tone = h.shape[1:]
    if tol is None:  # the error left after an update of norm e is about e (sigma_2/sigma_1)^2
        tol = 1e-12 if np.finfo(h.dtype).dtype == np.float64 else 1e-4
    # Start from the slow-time profile summed over tones (the static subspace) plus a fixed
    # perturbation, so the start is never orthogonal to the dominant vector.
    u = np.matmul(h, np.ones((n_tone, 1), h.dtype))[:, :, 0]  # [port, occ]
    norm = np.linalg.norm(u, axis=1, keepdims=True)
    u = u / np.where(norm > 0, norm, 1) + 1e-3 / math.sqrt(n_occ)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    for _ in range(num_iter):
        v = np.matmul(u.conj()[:, None, :], h)  # u^H H -> [port, 1, tone]
        u_new = np.matmul(h, v.conj().transpose(0, 2, 1))[:, :, 0]  # H (H^H u) -> [port, occ]
        u_new /= np.linalg.norm(u_new, axis=1, keepdims=True)
        # Fix the phase ambiguity so convergence is measured on the subspace.
        ph = np.sum(u_new * u.conj(), axis=1)
        u_new *= (np.abs(ph) / np.where(ph == 0, 1, ph))[:, None]
        done = np.max(np.linalg.norm(u_new - u, axis=1)) < tol
        u = u_new
        if done:
            break
    return u


def dominant_left_vector(h: np.ndarray, num_iter: int = 100, tol: float | None = None) -> np.ndarray:
    """Dominant left singular vector of each ``H[p]`` ``[occ, tone]`` by power iteration.

    Iterates ``u <- H (H^H u) / ||.||`` without forming ``H H^H`` (paper eq. defl_u), in the
    precision of ``h``, until the update is below ``tol`` (default 1e-12 for complex128 data,
    1e-4 for complex64). The error left after an update of norm ``e`` is about
    ``e (sigma_2 / sigma_1)^2``: behind a strong static return (sigma_2/sigma_1 ~ 0.01) two
    iterations reach float32 resolution. h : complex [port, occasion, tone]; returns the same
    dtype [port, occasion], unit norm.
    """
    return _power_iteration(h, num_iter, tol)


def clutter_vectors(h: np.ndarray, rank: int, num_iter: int = 100) -> list[np.ndarray]:
    """The K_c deflation vectors of eq. defl_H: ``u_1`` of ``H``, ``u_2`` of ``H - u_1 (u_1^H H)``, ...

    h : complex [port, occasion, tone]; returns ``rank`` arrays [port, occasion] of unit norm.
    Only ranks after the first need the deflated full-tone data, so rank 1 costs one power
    iteration.
    """
    out, y = [], h
    for i in range(rank):
        u = _power_iteration(y, num_iter, None)
        out.append(u)
        if i < rank - 1:
            y = project_out(y, [u])
    return out


def project_out(x: np.ndarray, vectors: list[np.ndarray], overwrite_x: bool = False) -> np.ndarray:
    """``x <- x - u (u^H x)`` for each vector in turn, on the occasion axis (a new array, or
    ``x`` itself with ``overwrite_x``).

    x : complex [port, occasion, n] (tones, or range bins: the projection acts on the left, so it
    commutes with any transform over the last axis); vectors : complex [port, occasion].
    """
    out = x if overwrite_x else x.copy()
    for u in vectors:
        u = u.astype(out.dtype, copy=False)
        # numpy's own loop, not BLAS: a threaded gemv splits the outputs over threads and
        # computes edge blocks by another kernel, so its bits would depend on the thread count
        coef = np.einsum("po,pon->pn", u.conj(), out)  # u^H x: [port, n]
        out -= u[:, :, None] * coef[:, None, :]
    return out


def deflate(h: np.ndarray, rank: int, num_iter: int = 100) -> np.ndarray:
    """Rank-K_c clutter-subspace deflation ``H <- H - u (u^H H)``, K_c times (eq. defl_H).

    Current CPI only; h : complex [port, occasion, tone], returned with the same shape and dtype.
    """
    if rank == 0:
        return h.copy()
    return project_out(h, clutter_vectors(h, rank, num_iter))

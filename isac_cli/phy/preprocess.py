"""Comb least-squares packing, CFO phase-ramp compensation and clutter-subspace deflation."""

from __future__ import annotations

import numpy as np


def comb_ls(y_grid: np.ndarray, sequence: np.ndarray, bins: np.ndarray) -> np.ndarray:
    """Comb least-squares extraction: ``H[..., m] = Y[..., bins[m]] / s[m]``, packed gap-free.

    y_grid : complex [..., num_subcarriers] demodulated resource grid
    sequence : complex [tone] transmitted SRS symbols; bins : int [tone] their grid indices
    Returns complex [..., tone].
    """
    return y_grid[..., bins] / sequence


def estimate_cfo_phase_step(h: np.ndarray) -> float:
    """Phase advance per SRS occasion of the dominant static return [rad].

    ``phi = arg sum_{port,tone,l} H[.., l, k] conj(H[.., l-1, k])``: the lag-one slow-time
    correlation is dominated by the strongest (static) return, so its argument is the
    common CFO phase ramp. h : complex [port, occasion, tone].
    """
    return float(np.angle(np.vdot(h[:, :-1, :], h[:, 1:, :])))


def compensate_cfo(h: np.ndarray, phase_step_rad: float) -> np.ndarray:
    """Remove a phase ramp ``exp(j phi l)`` over the occasion axis. h : [port, occasion, tone]."""
    l = np.arange(h.shape[1])
    return h * np.exp(-1j * phase_step_rad * l).astype(h.dtype)[None, :, None]


def dominant_left_vector(h: np.ndarray, num_iter: int = 100, tol: float = 1e-12) -> np.ndarray:
    """Dominant left singular vector of each ``H[p]`` ``[occ, tone]`` by power iteration.

    Iterates ``u <- H (H^H u) / ||.||`` without forming ``H H^H`` (paper eq. defl_u).
    h : complex [port, occasion, tone]; returns complex [port, occasion] with unit norm.
    """
    # Start from the slow-time mean direction (the static subspace) plus a fixed perturbation,
    # so the start is never orthogonal to the dominant vector.
    u = h.sum(axis=2) + 1e-3 * np.linalg.norm(h, axis=(1, 2))[:, None] / np.sqrt(h.shape[1])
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


def deflate(h: np.ndarray, rank: int, num_iter: int = 100) -> np.ndarray:
    """Rank-K_c clutter-subspace deflation ``H <- H - u (u^H H)``, K_c times (eq. defl_H).

    Current CPI only; h : complex [port, occasion, tone], returned with the same shape.
    """
    out = h.copy()
    for _ in range(rank):
        u = dominant_left_vector(out, num_iter)
        proj = np.matmul(u.conj()[:, None, :], out)  # [port, 1, tone]
        out -= u[:, :, None] * proj
    return out

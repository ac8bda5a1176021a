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


def _power_iteration(h: np.ndarray, num_iter: int, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`dominant_left_vector` and ``h`` in the working precision (the dtype ``u`` and
    ``h`` promote to, cast once here instead of inside every product): (u, h_work)."""
    # Start from the slow-time mean direction (the static subspace) plus a fixed perturbation,
    # so the start is never orthogonal to the dominant vector.
    u = h.sum(axis=2) + 1e-3 * np.linalg.norm(h, axis=(1, 2))[:, None] / np.sqrt(h.shape[1])
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    hw = h.astype(np.result_type(u.dtype, h.dtype), copy=False)
    for _ in range(num_iter):
        v = np.matmul(u.conj()[:, None, :], hw)  # u^H H -> [port, 1, tone]
        u_new = np.matmul(hw, v.conj().transpose(0, 2, 1))[:, :, 0]  # H (H^H u) -> [port, occ]
        u_new /= np.linalg.norm(u_new, axis=1, keepdims=True)
        # Fix the phase ambiguity so convergence is measured on the subspace.
        ph = np.sum(u_new * u.conj(), axis=1)
        u_new *= (np.abs(ph) / np.where(ph == 0, 1, ph))[:, None]
        done = np.max(np.linalg.norm(u_new - u, axis=1)) < tol
        u = u_new
        if done:
            break
    return u, hw


def dominant_left_vector(h: np.ndarray, num_iter: int = 100, tol: float = 1e-12) -> np.ndarray:
    """Dominant left singular vector of each ``H[p]`` ``[occ, tone]`` by power iteration.

    Iterates ``u <- H (H^H u) / ||.||`` without forming ``H H^H`` (paper eq. defl_u).
    h : complex [port, occasion, tone]; returns complex [port, occasion] with unit norm.
    """
    return _power_iteration(h, num_iter, tol)[0]


def deflate(h: np.ndarray, rank: int, num_iter: int = 100) -> np.ndarray:
    """Rank-K_c clutter-subspace deflation ``H <- H - u (u^H H)``, K_c times (eq. defl_H).

    Current CPI only; h : complex [port, occasion, tone], returned with the same shape.
    """
    out = h.copy()
    for _ in range(rank):
        u, hw = _power_iteration(out, num_iter, 1e-12)
        proj = np.matmul(u.conj()[:, None, :], hw)  # [port, 1, tone]
        # the rank-one update u proj is formed in the working precision (into hw's buffer
        # when hw is a private cast copy) and subtracted in place
        out -= np.multiply(u[:, :, None], proj, out=hw if hw is not out and hw.dtype == proj.dtype else None)
    return out

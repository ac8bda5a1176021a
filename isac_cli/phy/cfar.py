"""CFAR detectors on a power map ``P : float [range, doppler]`` with circular edges.

The training region of a cell is the ring between a guard rectangle of half-sizes
``(g_r, g_d)`` and a training rectangle ``(t_r, t_d)``; ``N_ref = (2t_r+1)(2t_d+1) -
(2g_r+1)(2g_d+1)`` cells (paper eq. cfar).

* CA: ``eta = alpha_CA mean(ring)``, ``alpha_CA = N (Pfa^{-1/N} - 1)``.
* OS (Rohling): ``eta = alpha_OS X_(k)``, k-th smallest of the ring; ``alpha_OS`` solves
  ``Pfa = prod_{i=0}^{k-1} (N - i) / (N - i + alpha)``.
* GO: ``eta = alpha_GO max(mean(lead), mean(lag))`` over the ring cells before/after the cell
  in range (``n`` cells each); ``Pfa = 2(1+T)^{-n} - 2 sum_{i<n} C(n-1+i, i)(2+T)^{-(n+i)}``
  with ``T = alpha/n`` (Hansen & Sawyers 1980).

Only cells in ``rows`` (the range gate) are tested. The OS detector decides each cell exactly
by counting ring cells below ``P/alpha`` — a cell is detected iff at least k of them are —
using a log-power histogram to settle almost every cell with summed-area tables and an exact
count for the few left undecided; it never sorts a window.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numpy as np

from ..registry import Registry

# scipy.optimize / scipy.special are imported inside the functions that need them: this module
# is pulled in by manifest validation (the detector registry), which must start fast.

CfarKind = str  # a name in DETECTORS
ThresholdMode = Literal["empirical", "closed_form", "calibrated"]


@dataclass(frozen=True)
class CfarWindow:
    guard_r: int = 14
    guard_d: int = 5
    train_r: int = 28
    train_d: int = 8

    def __post_init__(self):
        if self.train_r < self.guard_r or self.train_d < self.guard_d or min(self.guard_r, self.guard_d) < 0:
            raise ValueError(f"training window {self.train_r, self.train_d} must enclose guard {self.guard_r, self.guard_d}")

    @property
    def num_ref(self) -> int:
        return (2 * self.train_r + 1) * (2 * self.train_d + 1) - (2 * self.guard_r + 1) * (2 * self.guard_d + 1)

    @property
    def num_half(self) -> int:
        """Ring cells strictly before (or after) the cell in range, for GO-CFAR."""
        return self.train_r * (2 * self.train_d + 1) - self.guard_r * (2 * self.guard_d + 1)

    def ring(self) -> np.ndarray:
        """Boolean footprint ``[2t_r+1, 2t_d+1]`` of the training ring."""
        fp = np.ones((2 * self.train_r + 1, 2 * self.train_d + 1), bool)
        fp[self.train_r - self.guard_r:self.train_r + self.guard_r + 1,
           self.train_d - self.guard_d:self.train_d + self.guard_d + 1] = False
        return fp


def os_rank(window: CfarWindow, percentile: float = 75.0) -> int:
    """1-based order k of the OS statistic, ``round(percentile/100 N_ref)`` clipped to [1, N]."""
    return int(np.clip(round(percentile / 100.0 * window.num_ref), 1, window.num_ref))


def alpha_ca(pfa: float, n: int) -> float:
    return float(n * (pfa ** (-1.0 / n) - 1.0))


def log_pfa_os(alpha: float, n: int, k: int) -> float:
    i = np.arange(k)
    return float(np.sum(np.log(n - i) - np.log(n - i + alpha)))


def pfa_os(alpha: float, n: int, k: int) -> float:
    return float(np.exp(log_pfa_os(alpha, n, k)))


def alpha_os(pfa: float, n: int, k: int) -> float:
    from scipy.optimize import brentq

    return float(brentq(lambda a: log_pfa_os(a, n, k) - np.log(pfa), 1e-9, 1e9, xtol=1e-12, rtol=1e-12))


def pfa_go(alpha: float, n: int) -> float:
    from scipy.special import gammaln

    t = alpha / n
    i = np.arange(n)
    logc = gammaln(n + i) - gammaln(i + 1) - gammaln(n)
    s = np.sum(np.exp(logc - (n + i) * np.log(2 + t)))
    return float(2 * (1 + t) ** (-n) - 2 * s)


def alpha_go(pfa: float, n: int) -> float:
    from scipy.optimize import brentq

    return float(brentq(lambda a: np.log(max(pfa_go(a, n), 1e-300)) - np.log(pfa), 1e-6, 1e7, xtol=1e-10))


def _slab(p: np.ndarray, rows: np.ndarray, w: CfarWindow) -> np.ndarray:
    """Circular slab of ``p`` covering ``rows`` padded by the training half-sizes."""
    nr, nd = p.shape
    r_idx = np.arange(rows[0] - w.train_r, rows[-1] + w.train_r + 1) % nr
    d_idx = np.arange(-w.train_d, nd + w.train_d) % nd
    return p[np.ix_(r_idx, d_idx)]


def _box_sums(sat: np.ndarray, hr: int, hd: int, n_rows: int, n_cols: int, off_r: int, off_d: int,
              r_lo: int | None = None, r_hi: int | None = None) -> np.ndarray:
    """Sums of ``[r-hr, r+hr] x [d-hd, d+hd]`` boxes (or rows ``r+r_lo .. r+r_hi``) from a SAT.

    ``sat : [..., R+1, D+1]`` has a leading zero row/column; output cell (i, j) is centred at
    slab cell (off_r + i, off_d + j). Returns [..., n_rows, n_cols].
    """
    lo_r = -hr if r_lo is None else r_lo
    hi_r = hr if r_hi is None else r_hi
    r0, r1 = off_r + lo_r, off_r + hi_r + 1
    c0, c1 = off_d - hd, off_d + hd + 1
    return (sat[..., r1:r1 + n_rows, c1:c1 + n_cols] - sat[..., r0:r0 + n_rows, c1:c1 + n_cols]
            - sat[..., r1:r1 + n_rows, c0:c0 + n_cols] + sat[..., r0:r0 + n_rows, c0:c0 + n_cols])


def _sat(a: np.ndarray, dtype=np.float64) -> np.ndarray:
    """Summed-area table over the last two axes with a zero border: [..., R+1, D+1]."""
    s = np.zeros((*a.shape[:-2], a.shape[-2] + 1, a.shape[-1] + 1), dtype)
    s[..., 1:, 1:] = a.cumsum(-2, dtype=dtype).cumsum(-1, dtype=dtype)
    return s


def ring_sums(p: np.ndarray, rows: np.ndarray, w: CfarWindow, slab: np.ndarray | None = None) -> np.ndarray:
    """Sum of the training ring for each cell in ``rows`` (all Doppler bins): [len(rows), nd]."""
    slab = _slab(p, rows, w) if slab is None else slab
    sat = _sat(slab)
    n, nd = len(rows), p.shape[1]
    outer = _box_sums(sat, w.train_r, w.train_d, n, nd, w.train_r, w.train_d)
    inner = _box_sums(sat, w.guard_r, w.guard_d, n, nd, w.train_r, w.train_d)
    return outer - inner


def ca_statistic(p, rows, w: CfarWindow) -> np.ndarray:
    """Ring mean [len(rows), nd]."""
    return ring_sums(p, rows, w) / w.num_ref


def go_statistic(p, rows, w: CfarWindow) -> np.ndarray:
    """max(mean of ring cells before, mean after) in range [len(rows), nd]."""
    slab = _slab(p, rows, w)
    sat = _sat(slab)
    n, nd = len(rows), p.shape[1]
    halves = []
    for lo, hi, glo, ghi in ((-w.train_r, -1, -w.guard_r, -1), (1, w.train_r, 1, w.guard_r)):
        outer = _box_sums(sat, 0, w.train_d, n, nd, w.train_r, w.train_d, lo, hi)
        inner = _box_sums(sat, 0, w.guard_d, n, nd, w.train_r, w.train_d, glo, ghi) if w.guard_r else 0.0
        halves.append((outer - inner) / w.num_half)
    return np.maximum(*halves)


@lru_cache(maxsize=64)
def _ring_offsets(w: CfarWindow, width: int) -> np.ndarray:
    """Flat offsets of the ring cells from a window's top-left corner in a C-ordered array of
    row length ``width``, in the order of ``np.nonzero(w.ring())`` (read-only int [N_ref])."""
    dr, dd = np.nonzero(w.ring())
    off = (dr * width + dd).astype(np.intp)
    off.flags.writeable = False
    return off


def _gather_ring(slab: np.ndarray, top: np.ndarray, left: np.ndarray, w: CfarWindow) -> np.ndarray:
    """Ring values of the windows whose top-left corners are ``(top, left)`` in ``slab``.

    ``slab`` is C-contiguous and already padded (no wrapping here); one flat gather with the
    precomputed offsets of :func:`_ring_offsets`. Returns ``slab.dtype`` [num_cells, N_ref].
    """
    off = _ring_offsets(w, slab.shape[1])
    base = np.asarray(top, np.intp) * slab.shape[1] + np.asarray(left, np.intp)
    return slab.reshape(-1)[base[:, None] + off[None, :]]


def _ring_values_2d(p: np.ndarray, r: np.ndarray, d: np.ndarray, w: CfarWindow) -> np.ndarray:
    """Reference ring gather by 2-D fancy indexing (circular): float64 [num_cells, N_ref]."""
    dr, dd = np.nonzero(w.ring())
    dr = dr - w.train_r
    dd = dd - w.train_d
    nr, nd = p.shape
    return p[(r[:, None] + dr[None]) % nr, (d[:, None] + dd[None]) % nd].astype(np.float64)


def _ring_values(p: np.ndarray, r: np.ndarray, d: np.ndarray, w: CfarWindow) -> np.ndarray:
    """Ring values of cells (r, d): float64 [num_cells, N_ref] (circular), in ring order.

    Copies the circular slab of rows ``min(r) - t_r .. max(r) + t_r`` (all Doppler bins plus
    ``t_d`` each side) once and gathers every cell's ring with flat offsets; falls back to the
    2-D gather when that slab would be much larger than the values gathered.
    """
    r = np.asarray(r)
    d = np.asarray(d)
    nr, nd = p.shape
    if r.size == 0:
        return np.empty((0, w.num_ref))
    r = r % nr
    lo, hi = int(r.min()), int(r.max())
    width = nd + 2 * w.train_d
    if (hi - lo + 2 * w.train_r + 1) * width > 4 * r.size * w.num_ref:
        return _ring_values_2d(p, r, d, w)
    slab = p[np.ix_(np.arange(lo - w.train_r, hi + w.train_r + 1) % nr, np.arange(-w.train_d, nd + w.train_d) % nd)]
    return _gather_ring(slab, r - lo, d % nd, w).astype(np.float64)


def statistic_at(p: np.ndarray, r: np.ndarray, d: np.ndarray, w: CfarWindow, kind: CfarKind, k: int) -> np.ndarray:
    """The CFAR statistic (before alpha) at arbitrary listed cells (r, d): float64 [num_cells].

    CA: ring mean; OS: k-th smallest ring value; GO: the larger of the means of the ring cells
    before and after the cell in range (ring cells level with it in range belong to neither).
    """
    vals = _ring_values(p, np.asarray(r), np.asarray(d), w)
    return DETECTORS.get(kind).reduce_ring(vals, w, k)


def os_statistic_exact(p: np.ndarray, r: np.ndarray, d: np.ndarray, w: CfarWindow, k: int) -> np.ndarray:
    """k-th smallest ring value of each listed cell (exact, by partition): float64 [num_cells]."""
    vals = _ring_values(p, np.asarray(r), np.asarray(d), w)
    return np.partition(vals, k - 1, axis=1)[:, k - 1]


def _level_counts(slab: np.ndarray, levels: np.ndarray, w: CfarWindow, n: int, nd: int) -> np.ndarray:
    """Ring counts ``#(ring < L_j)`` of the ``n x nd`` cells of a padded slab: [n, nd, L].

    One summed-area table of the indicators ``slab < L_j`` with the level axis last (so every
    step of the running sums is one contiguous add over ``[Doppler, L]`` or ``[range, L]``)
    in uint16: counts are exact even if the table wraps modulo 2^16, since every box holds at
    most ``(2t_r+1)(2t_d+1) < 2^16`` cells (int64 otherwise).
    """
    big = (2 * w.train_r + 1) * (2 * w.train_d + 1) >= 2 ** 16
    rr, dd = slab.shape
    s = np.zeros((rr + 1, dd + 1, len(levels)), np.int64 if big else np.uint16)
    s[1:, 1:] = slab[:, :, None] < levels.astype(slab.dtype)
    for i in range(2, rr + 1):  # running sum over range
        np.add(s[i], s[i - 1], out=s[i])
    for j in range(2, dd + 1):  # then over Doppler
        np.add(s[:, j], s[:, j - 1], out=s[:, j])

    def box(hr, hd):  # cell (i, j) is centred at slab cell (t_r + i, t_d + j)
        r0, r1 = w.train_r - hr, w.train_r + hr + 1
        c0, c1 = w.train_d - hd, w.train_d + hd + 1
        return (s[r1:r1 + n, c1:c1 + nd] - s[r0:r0 + n, c1:c1 + nd]
                - s[r1:r1 + n, c0:c0 + nd] + s[r0:r0 + n, c0:c0 + nd])

    return box(w.train_r, w.train_d) - box(w.guard_r, w.guard_d)


def os_detect(p: np.ndarray, rows: np.ndarray, w: CfarWindow, k: int, alpha: float,
              num_levels: int = 32, step_db: float = 0.5) -> np.ndarray:
    """Exact OS-CFAR decisions ``P > alpha X_(k)`` for cells in ``rows``: bool [len(rows), nd].

    ``rows`` is a run of consecutive range bins. ``P > alpha X_(k)`` iff at least ``k`` ring
    cells lie below ``t = P / alpha``. For a ladder of global levels ``L_j`` the ring count
    ``n_j = #(ring < L_j)`` of every cell comes from one batched summed-area table
    (:func:`_level_counts`); counts grow with ``L``, so the largest level with ``n_j < k``
    bounds ``X_(k)`` from below and the smallest with ``n_j >= k`` from above. A cell with ``t``
    at or below the first is not detected, at or above the second it is; only cells between
    two adjacent levels are counted exactly (flat-offset ring gathers from the same slab).
    The ladder only decides how much work is exact counting: decisions never depend on it.
    """
    rows = np.asarray(rows)
    slab = _slab(p, rows, w)
    n, nd = len(rows), p.shape[1]
    t = p[rows].astype(np.float64) / alpha
    pos = slab[slab > 0]
    if pos.size == 0:
        return t > 0
    lo_db = 10 * np.log10(np.percentile(pos, 40.0))
    levels = 10 ** ((lo_db + step_db * np.arange(num_levels)) / 10)  # [L]
    counts = _level_counts(slab, levels, w, n, nd)  # [n, nd, L]
    idx = np.count_nonzero(counts < k, axis=2)  # levels strictly below X_(k)
    ext = np.concatenate([[-np.inf], levels, [np.inf]])
    lower = ext[idx]  # X_(k) >= lower
    upper = ext[idx + 1]  # X_(k) < upper
    det = t >= upper
    und = (t > lower) & ~det
    if np.any(und):
        ri, di = np.nonzero(und)
        vals = _gather_ring(slab, ri, di, w)  # slab row ri is the window top of rows[ri]
        det[ri, di] = np.count_nonzero(vals < t[ri, di][:, None], axis=1) >= k
    return det


def os_statistic_ndimage(p: np.ndarray, w: CfarWindow, k: int) -> np.ndarray:
    """Reference: scipy.ndimage rank filter over the ring footprint, circular edges."""
    from scipy import ndimage

    return ndimage.rank_filter(p, rank=k - 1, footprint=w.ring(), mode="wrap")


# -- detectors: one small class per CFAR kind, picked by ``sensing.cfar.kind`` ------------------

DETECTORS: Registry = Registry("CFAR detector")


class CfarDetector:
    """A CFAR detector over a ring window (the protocol every registered kind implements).

    ``statistic(p, rows)`` is the noise-level estimate before the multiplier for every cell of
    ``rows`` ``[len(rows), nd]``; ``statistic_at(p, r, d)`` the same at listed cells ``[n]``;
    ``alpha_closed_form(pfa)`` the multiplier giving ``pfa`` on single-look exponential
    cells; ``detect(p, rows, alpha)`` the decisions ``P > alpha * statistic``.
    """

    kind = "?"

    def __init__(self, window: CfarWindow, percentile: float = 75.0):
        self.window = window
        self.percentile = percentile

    def statistic(self, p: np.ndarray, rows: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    @staticmethod
    def reduce_ring(vals: np.ndarray, w: CfarWindow, k: int) -> np.ndarray:
        """Statistic from ring values ``[num_cells, N_ref]`` (ring order of :meth:`CfarWindow.ring`)."""
        raise NotImplementedError

    def statistic_at(self, p: np.ndarray, r: np.ndarray, d: np.ndarray) -> np.ndarray:
        return statistic_at(p, r, d, self.window, self.kind, os_rank(self.window, self.percentile))

    def alpha_closed_form(self, pfa: float) -> float:
        raise NotImplementedError

    def detect(self, p: np.ndarray, rows: np.ndarray, alpha: float) -> np.ndarray:
        return p[rows] > alpha * self.statistic(p, rows)

    def scale_factor(self, mode: ThresholdMode, pfa: float = 1e-4, offset_db: float = 0.0) -> float:
        """Multiplier applied to the statistic.

        empirical: ``10^(offset/10)`` alone (the paper's tracking operating point); closed_form:
        the analytic alpha for ``pfa``; calibrated: the analytic alpha times ``10^(offset/10)``.
        """
        off = 10 ** (offset_db / 10)
        if mode == "empirical":
            return off
        if mode == "closed_form":
            return self.alpha_closed_form(pfa)
        if mode == "calibrated":
            return self.alpha_closed_form(pfa) * off
        raise ValueError(f"unknown threshold mode {mode!r}; expected empirical, closed_form or calibrated")


@DETECTORS.register("ca")
class CaCfar(CfarDetector):
    """Cell averaging: ring mean; ``alpha_CA = N (Pfa^{-1/N} - 1)``."""

    kind = "ca"

    @staticmethod
    def reduce_ring(vals, w, k):
        return vals.mean(axis=1)

    def statistic(self, p, rows):
        return ca_statistic(p, rows, self.window)

    def alpha_closed_form(self, pfa):
        return alpha_ca(pfa, self.window.num_ref)


@DETECTORS.register("os")
class OsCfar(CfarDetector):
    """Ordered statistic (Rohling): k-th smallest ring cell, k = round(percentile/100 N_ref).

    Decisions by exact ring counting (:func:`os_detect`) without sorting any window.
    """

    kind = "os"

    @staticmethod
    def reduce_ring(vals, w, k):
        return np.partition(vals, k - 1, axis=1)[:, k - 1]

    @property
    def k(self) -> int:
        return os_rank(self.window, self.percentile)

    def statistic(self, p, rows):
        nd = p.shape[1]
        r = np.repeat(rows, nd)
        d = np.tile(np.arange(nd), len(rows))
        return os_statistic_exact(p, r, d, self.window, self.k).reshape(len(rows), nd)

    def alpha_closed_form(self, pfa):
        return alpha_os(pfa, self.window.num_ref, self.k)

    def detect(self, p, rows, alpha):
        return os_detect(p, rows, self.window, self.k, alpha)


@DETECTORS.register("go")
class GoCfar(CfarDetector):
    """Greatest-of: the larger of the leading and lagging half-ring means (Hansen & Sawyers)."""

    kind = "go"

    @staticmethod
    def reduce_ring(vals, w, k):
        dr = np.nonzero(w.ring())[0] - w.train_r
        return np.maximum(vals[:, dr < 0].mean(axis=1), vals[:, dr > 0].mean(axis=1))

    def statistic(self, p, rows):
        return go_statistic(p, rows, self.window)

    def alpha_closed_form(self, pfa):
        return alpha_go(pfa, self.window.num_half)


def make_detector(kind: str, window: CfarWindow, percentile: float = 75.0) -> CfarDetector:
    return DETECTORS.get(kind)(window, percentile)


def scale_factor(kind: str, mode: ThresholdMode, window: CfarWindow, pfa: float = 1e-4,
                 percentile: float = 75.0, offset_db: float = 0.0) -> float:
    """:meth:`CfarDetector.scale_factor` of the registered detector ``kind``."""
    return make_detector(kind, window, percentile).scale_factor(mode, pfa, offset_db)

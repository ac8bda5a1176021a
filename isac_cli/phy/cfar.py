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
using ring counts at a ladder of global levels (box sums of packed indicator words, several
levels per uint64) to settle almost every cell, and an exact count for the few left between
two levels; it never sorts a window.
"""

from __future__ import annotations

import importlib.util
import os
import threading
from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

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
    r0, r1 = rows[0] - w.train_r, rows[-1] + w.train_r + 1
    if 0 <= r0 and r1 <= nr and w.train_d <= nd:  # no range wrap: slices (the usual gate)
        b = p[r0:r1]
        return np.concatenate([b[:, nd - w.train_d:], b, b[:, :w.train_d]], axis=1)
    r_idx = np.arange(r0, r1) % nr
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


def _running_sums(a: np.ndarray, dtype) -> np.ndarray:
    """Prefix sums along axis 0 with a leading zero row: [len(a) + 1, ...] in ``dtype``.

    One vectorised add per row over the contiguous rest of the array (numpy's ``cumsum`` is a
    scalar loop and several times slower for small integers); wraps modulo the dtype's width.
    """
    out = np.empty((a.shape[0] + 1, *a.shape[1:]), dtype)
    out[0] = 0
    for i in range(a.shape[0]):
        np.add(out[i], a[i], out=out[i + 1])
    return out


def _lane_bits(w: CfarWindow) -> int:
    """Bits per packed ring count: a count reaches N_ref, and the rank test adds 2^(b-1) - k."""
    return 16 if w.num_ref < 2 ** 15 else 32


def _packed_level_counts(slab: np.ndarray, levels: np.ndarray, w: CfarWindow, n: int, nd: int) -> np.ndarray:
    """Ring counts ``#(ring < L_j)`` of the ``n x nd`` cells of a padded slab, ``64/b`` levels
    packed per uint64 word (level j in bits ``b (j mod lanes)`` of word ``j // lanes``):
    uint64 [Doppler nd, n, ceil(L / lanes)]. Cell (i, c) is centred at slab cell (t_r + i, t_d + c).

    Each slab cell's level index ``q = L - #(v < L_j)`` picks its packed indicator word
    ``[q <= j]`` per lane (``v < L_j``; a NaN is below no level, as in the exact count) from a
    table; the ring count is a box sum of those words
    (outer rectangle minus guard rectangle), all lanes at once: running sums over range, then
    over Doppler, each one vectorised add per row. The sums wrap modulo 2^64, but the packing
    is linear and every final lane value lies in [0, 2^b), so the counts are exact whatever
    the slab size. Padding lanes (beyond L) behave as levels at +inf.
    """
    b = _lane_bits(w)
    lanes = 64 // b
    L = len(levels)
    nw = -(-L // lanes)
    lv = np.asarray(levels, slab.dtype)
    below = (slab[None] < lv[:, None, None]).sum(axis=0, dtype=np.int32)  # #(v < L_j): [R, D]
    q = L - below
    j = np.arange(nw * lanes).reshape(nw, lanes)
    bit = (np.arange(L + 1)[:, None, None] <= j[None]).astype(np.uint64)  # [q, word, lane]
    lut = (bit << (np.arange(lanes, dtype=np.uint64) * np.uint64(b))).sum(axis=2, dtype=np.uint64)  # [q, W]
    cum = _running_sums(np.take(lut, q, axis=0), np.uint64)  # [R + 1, D, W]
    tr, td, gr, gd = w.train_r, w.train_d, w.guard_r, w.guard_d
    boxes = np.empty((slab.shape[1], 2, n, nw), np.uint64)  # Doppler leading for the second pass
    boxes[:, 0] = (cum[2 * tr + 1:2 * tr + 1 + n] - cum[:n]).transpose(1, 0, 2)  # rows i .. i + 2 t_r
    boxes[:, 1] = (cum[tr + gr + 1:tr + gr + 1 + n] - cum[tr - gr:tr - gr + n]).transpose(1, 0, 2)
    cols = _running_sums(boxes, np.uint64)  # [D + 1, 2, n, W]
    return ((cols[2 * td + 1:2 * td + 1 + nd, 0] - cols[:nd, 0])  # columns c .. c + 2 t_d
            - (cols[td + gd + 1:td + gd + 1 + nd, 1] - cols[td - gd:td - gd + nd, 1]))


def _levels_below_rank(words: np.ndarray, k: int, w: CfarWindow) -> np.ndarray:
    """Number of packed levels whose ring count is below ``k``: int64 [...] (last axis summed).

    SWAR: with ``c + 2^(b-1) - k`` in each lane (no carry, as c <= N_ref < 2^(b-1)), bit b-1 is
    set iff ``c >= k``; those bits, shifted to bit 0, are summed over the words lane by lane and
    the lanes then added by one multiply. Counts grow with the level, so the result indexes the
    bracket of X_(k).
    """
    if words.shape[-1] == 0:  # no levels: every cell's bracket is (-inf, inf)
        return np.zeros(words.shape[:-1], np.int64)
    b = _lane_bits(w)
    lanes = 64 // b
    ones = np.uint64(sum(1 << (b * i) for i in range(lanes)))
    hi = (words + np.uint64(((1 << (b - 1)) - k) * int(ones))) >> np.uint64(b - 1)
    hi &= ones  # 1 in each lane whose count is >= k
    acc = hi[..., 0].copy()
    for i in range(1, hi.shape[-1]):  # a handful of words: one add each (numpy reduces a short last axis slowly)
        acc += hi[..., i]
    at_or_above = (acc * ones) >> np.uint64(b * (lanes - 1))  # lane sum, in the top lane
    return lanes * words.shape[-1] - at_or_above.astype(np.int64)


def _level_counts(slab: np.ndarray, levels: np.ndarray, w: CfarWindow, n: int, nd: int) -> np.ndarray:
    """The counts of :func:`_packed_level_counts` unpacked: int64 [n, L, nd] (for tests)."""
    b = _lane_bits(w)
    words = _packed_level_counts(slab, levels, w, n, nd)  # [nd, n, W]
    c = (words[..., None] >> (np.arange(64 // b, dtype=np.uint64) * np.uint64(b))) & np.uint64(2 ** b - 1)
    return c.reshape(nd, n, -1)[..., :len(levels)].astype(np.int64).transpose(1, 2, 0)


def os_statistic_slab(slab: np.ndarray, w: CfarWindow, k: int, n: int, nd: int,
                      backend: CfarBackend | None = None) -> np.ndarray:
    """Exact k-th smallest ring value of the ``n x nd`` cells of a padded slab: [n, nd], slab dtype.

    Cell (i, c) is centred at slab cell (t_r + i, t_d + c), as in :func:`_packed_level_counts`.
    Bracket first, select inside it: the slab's values sorted once give a ladder of ``L ~
    1.5 sqrt(M)`` levels at equal-rank steps (M slab cells); packed ring counts at those levels
    give each cell the bracket ``[L_j, L_j+1)`` holding ``X_(k)`` and the count ``c_j`` of ring
    values below ``L_j``; ``X_(k)`` is then the ``(k - c_j)``-th of the ring's values inside the
    bracket, found by walking the bracket's ~M/L sorted slab cells with a ring-membership table
    (no window is gathered or partitioned). The value is a slab element, so it is the one
    ``np.partition`` of the ring gives, bit for bit. L only balances the two costs (counts grow
    with L, the walk with M/L). A slab with a non-finite value falls back to the partition.
    ``backend`` (see :func:`os_backend`): the compiled kernel
    (:func:`~isac_cli.phy.cfar_kernels.os_select`, same ladder, same walk, same values) or numpy.
    """
    R, D = slab.shape
    if not np.isfinite(slab).all():
        vals = sliding_window_view(slab, (2 * w.train_r + 1, 2 * w.train_d + 1))[:n, :nd][:, :, w.ring()]
        return np.partition(vals, k - 1, axis=-1)[..., k - 1]
    flat = slab.ravel()
    order = np.argsort(flat, kind="stable")
    sv = flat[order]
    M = flat.size
    num_levels = max(1, int(1.5 * np.sqrt(M)))
    lv = np.unique(sv[(np.arange(num_levels) * M) // num_levels])  # equal-rank steps; ties merge
    starts = np.searchsorted(sv, lv, side="left")  # sorted index of each bracket's first cell
    kernel = os_kernel(backend, "os_select") if w.num_ref < 2 ** 16 else None
    if kernel is not None:
        pr, pc = np.divmod(order.astype(np.int32), np.int32(D))
        return kernel(slab, sv, pr, pc, starts.astype(np.int64), k, n, nd, w.train_r, w.train_d,
                      w.guard_r, w.guard_d, _workspace((R + 1, D + 1, len(lv))))
    ends = np.append(starts[1:], M)
    pr, pd = np.divmod(order, D)
    key = (pr * (2 * D) + pd).astype(np.int32)  # sorted slab cell -> (row, col) flat in a [., 2D] table
    words = _packed_level_counts(slab, lv, w, n, nd)  # [nd, n, W]
    j = _levels_below_rank(words, k, w) - 1  # bracket index (L_0 = min, whose count is 0 < k)
    b = _lane_bits(w)
    lanes = 64 // b
    wj = np.take_along_axis(words, (j // lanes)[..., None], axis=2)[..., 0]
    below = (wj >> ((j % lanes).astype(np.uint64) * np.uint64(b))) & np.uint64(2 ** b - 1)
    j = j.T.ravel()
    need = (k - below.T.astype(np.int32)).ravel()  # rank of X_(k) among the ring's bracket values
    # ring membership of slab cell (r, d) for the cell whose window corner is (i, c): table at
    # (r - i + R, d - c + D), the footprint at offsets 0 .. 2t
    fp = w.ring()
    lut = np.zeros((2 * R + 1, 2 * D), bool)
    lut[R:R + fp.shape[0], D:D + fp.shape[1]] = fp
    lut = lut.ravel()
    ci, cc = np.divmod(np.arange(n * nd, dtype=np.int32), nd)
    base = (R - ci) * (2 * D) + (D - cc)
    out = np.empty(n * nd, slab.dtype)
    size = ends - starts
    step = max(1, (1 << 20) // max(1, int(size.max())))  # cells per chunk: ~1 M table lookups
    for lo in range(0, n * nd, step):
        hi = min(lo + step, n * nd)
        jc = j[lo:hi]
        width = int(size[jc].max())
        sidx = starts[jc].astype(np.int32)[:, None] + np.arange(width, dtype=np.int32)
        inside = sidx < ends[jc].astype(np.int32)[:, None]
        np.minimum(sidx, M - 1, out=sidx)
        kk = key[sidx]
        kk += base[lo:hi, None]
        ring = lut[kk]
        ring &= inside
        cs = np.cumsum(ring, axis=1, dtype=np.int32)
        sel = np.argmax(cs >= need[lo:hi, None], axis=1)
        out[lo:hi] = sv[sidx[np.arange(hi - lo), sel]]
    return out.reshape(n, nd)


# Level ladder of os_detect [dB] about the slab's k/N_ref quantile: fine where the ring's
# k-th value of most cells lies (noise-like rings), coarse towards clutter ridges and targets.
# It only decides how many cells are counted exactly; decisions never depend on it.
OS_LADDER_DB = np.concatenate([[-4.0, -2.5], np.arange(-1.5, 1.51, 0.25), [2.5, 4.0, 6.0, 9.0, 13.0, 18.0, 24.0]])
_OS_LADDER_GAINS = 10 ** (OS_LADDER_DB / 10)


CfarBackend = Literal["auto", "numpy", "numba"]
BACKEND_ENV = "ISAC_CFAR_BACKEND"


def os_backend(backend: CfarBackend | None = None) -> str:
    """The OS-CFAR implementation used: ``"numba"`` (the compiled kernel of the ``fast`` extra)
    or ``"numpy"``. ``backend`` None reads ``$ISAC_CFAR_BACKEND`` (default ``auto``: numba when
    installed). Both give the same decisions (exact); only their speed differs."""
    choice = backend or os.environ.get(BACKEND_ENV, "auto")
    if choice not in ("auto", "numpy", "numba"):
        raise ValueError(f"{BACKEND_ENV}={choice!r}: expected auto, numpy or numba")
    if choice == "numpy":
        return "numpy"
    if importlib.util.find_spec("numba") is None:
        if choice == "numba":
            raise RuntimeError(f"{BACKEND_ENV}=numba but numba is not installed (pip install 'isac[fast]')")
        return "numpy"
    return "numba"


_KERNEL_FAILED: list[str] = []  # why the compiled kernel could not be loaded (once per process)
_WORKSPACES = threading.local()  # per thread: the compiled kernel's summed-area table, reused


def _workspace(shape: tuple[int, int, int]) -> np.ndarray:
    """A uint16 array of ``shape`` kept for this thread (the kernel overwrites all of it)."""
    ws = getattr(_WORKSPACES, "sat", None)
    if ws is None or ws.shape != shape:
        ws = _WORKSPACES.sat = np.empty(shape, np.uint16)
    return ws


def os_kernel(backend: CfarBackend | None, name: str = "os_decide"):
    """The compiled kernel ``name`` of :mod:`~isac_cli.phy.cfar_kernels` (the decisions
    ``os_decide`` or the exact statistic ``os_select``) when the backend is numba and it loads,
    else None (numpy).

    ``auto`` falls back to numpy, with one warning, if numba is installed but cannot be
    imported (e.g. built for another numpy); an explicit ``numba`` raises instead."""
    if os_backend(backend) != "numba":
        return None
    try:
        from .cfar_kernels import os_decide, os_select
    except Exception as exc:  # an installed but broken numba
        reason = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
        if (backend or os.environ.get(BACKEND_ENV, "auto")) == "numba":
            raise RuntimeError(f"{BACKEND_ENV}=numba but numba does not load ({reason})") from None
        if not _KERNEL_FAILED:
            import warnings

            warnings.warn(f"numba does not load ({reason}); OS-CFAR uses the numpy path (same decisions)")
            _KERNEL_FAILED.append(reason)
        return None
    return {"os_decide": os_decide, "os_select": os_select}[name]


def os_detect(p: np.ndarray, rows: np.ndarray, w: CfarWindow, k: int, alpha: float,
              ladder_db: np.ndarray | None = None, backend: CfarBackend | None = None) -> np.ndarray:
    """Exact OS-CFAR decisions ``P > alpha X_(k)`` for cells in ``rows``: bool [len(rows), nd].

    ``rows`` is a run of consecutive range bins. ``P > alpha X_(k)`` iff at least ``k`` ring
    cells lie below ``t = P / alpha``. For a ladder of global levels ``L_j`` the ring count
    ``n_j = #(ring < L_j)`` of every cell comes from packed box sums
    (:func:`_packed_level_counts`); counts grow with ``L``, so the largest level with ``n_j < k``
    bounds ``X_(k)`` from below and the smallest with ``n_j >= k`` from above. A cell with ``t``
    at or below the first is not detected, at or above the second it is; only cells between
    two adjacent levels are counted exactly (ring windows gathered from the same slab).
    ``ladder_db`` (default :data:`OS_LADDER_DB`) places the levels about the slab's ``k/N_ref``
    quantile; it only decides how much work is exact counting: decisions never depend on it.
    ``backend`` (see :func:`os_backend`): the compiled kernel
    (:func:`~isac_cli.phy.cfar_kernels.os_decide`, same algorithm, same decisions) or numpy.

    The decision is ``#(ring < t) >= k`` with ``t = P / alpha`` in float64, i.e. ``X_(k) < P / alpha``
    (a float32 product ``alpha X_(k)`` can round the other way on a cell exactly at threshold).
    NaN ring cells are below no threshold; an inf ring cell is below every finite one.
    """
    if not alpha > 0:
        raise ValueError(f"OS-CFAR multiplier alpha must be > 0, got {alpha}")
    rows = np.asarray(rows)
    n, nd = len(rows), p.shape[1]
    if n == 0:
        return np.zeros((0, nd), bool)
    if np.any(np.diff(rows) != 1):
        raise ValueError("os_detect: rows must be a run of consecutive range bins")
    slab = _slab(p, rows, w)
    # t = P / alpha of each tested cell (float64: the ring values are compared with it exactly)
    t = slab[w.train_r:w.train_r + n, w.train_d:w.train_d + nd].astype(np.float64)  # = p[rows] (consecutive)
    if alpha != 1.0:
        t /= alpha
    # the ladder's reference: the k/N_ref quantile of the positive finite cells (a subsample
    # places it well enough; it only decides the work, never the decisions)
    sub = slab.ravel()[::3]
    sub = sub[(sub > 0) & np.isfinite(sub)]
    if sub.size == 0:
        sub = slab[(slab > 0) & np.isfinite(slab)]
    if sub.size:
        i_ref = int((sub.size - 1) * k / w.num_ref)
        ref = np.partition(sub, i_ref)[i_ref]
        gains = _OS_LADDER_GAINS if ladder_db is None else 10 ** (np.sort(np.asarray(ladder_db, float)) / 10)
        with np.errstate(over="ignore"):  # levels past the dtype's range become inf and are dropped
            levels = (ref * gains).astype(slab.dtype)
        levels = np.unique(levels[np.isfinite(levels)])
    else:  # no positive finite cell: no ladder, every cell is counted exactly
        levels = np.zeros(0, slab.dtype)
    kernel = os_kernel(backend) if w.num_ref < 2 ** 16 else None
    if kernel is not None:
        sat = _workspace((slab.shape[0] + 1, slab.shape[1] + 1, len(levels)))
        return kernel(slab, levels, t, k, w.train_r, w.train_d, w.guard_r, w.guard_d, sat)
    idx = _levels_below_rank(_packed_level_counts(slab, levels, w, n, nd), k, w).T  # levels below X_(k)
    ext = np.concatenate([[-np.inf], levels.astype(np.float64), [np.inf]])
    lower = ext[idx]  # X_(k) >= lower
    upper = ext[idx + 1]  # X_(k) < upper
    det = (t >= upper) & (upper < np.inf)  # above every level X_(k) may still be inf: count those
    und = (t > lower) & ~det
    if np.any(und):
        ri, di = np.nonzero(und)
        det[ri, di] = _ring_count_below(slab, ri, di, t[ri, di], w) >= k
    return det


def _ring_count_below(slab: np.ndarray, top: np.ndarray, left: np.ndarray, t: np.ndarray, w: CfarWindow,
                      chunk: int = 512) -> np.ndarray:
    """``#(ring < t)`` of the windows whose top-left corners are ``(top, left)`` in a padded slab:
    int [num_cells]. Whole windows are copied (contiguous Doppler runs, cheaper than a flat
    gather of the ring), the window's count less the guard rectangle's; in chunks to bound memory."""
    from numpy.lib.stride_tricks import sliding_window_view

    hr, hd = 2 * w.train_r + 1, 2 * w.train_d + 1
    view = sliding_window_view(slab, (hr, hd))
    g0r, g0d = w.train_r - w.guard_r, w.train_d - w.guard_d
    out = np.empty(len(top), np.int64)
    for s in range(0, len(top), chunk):
        sl = slice(s, s + chunk)
        m = len(top[sl])
        lt = (view[top[sl], left[sl]].reshape(m, hr * hd) < t[sl, None]).view(np.uint8)
        guard = lt.reshape(m, hr, hd)[:, g0r:g0r + 2 * w.guard_r + 1, g0d:g0d + 2 * w.guard_d + 1]
        out[sl] = lt.sum(axis=1, dtype=np.int64) - guard.sum(axis=(1, 2), dtype=np.int64)
    return out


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

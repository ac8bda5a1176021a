"""Compiled OS-CFAR decisions (numba, the optional ``fast`` extra).

The same exact algorithm as :func:`isac_cli.phy.cfar.os_detect` (ladder brackets from ring
counts at global levels, exact ring counts for the cells left between two levels), without the
intermediate arrays numpy needs: one summed-area table of the level indicators with the level
axis innermost, a binary search of each cell's bracket over it, and an in-place count for the
undecided cells. The decisions are exact (``#(ring < P/alpha) >= k``, NaN below nothing), so
they equal the numpy path's bit for bit, on adversarial maps too (tests compare both with
direct counting); only the time differs. Imported only when a detector runs (numba's import and
the cached compiled code cost ~0.3 s, kept off ``isac --help`` and ``isac validate``).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, boundscheck=False)
def _count_below(row, c0, c1, th):
    cnt = 0
    for cc in range(c0, c1):
        cnt += row[cc] < th
    return cnt


@njit(cache=True, nogil=True, boundscheck=False)
def _ring_count_below(slab, i, c, th, hr, hd, e0, e1, f0, f1):
    """#(ring < th) of the window with top-left corner (i, c): rows outside the guard rows
    count all ``hd`` columns, guard rows only the columns beside the guard rectangle. ``th`` is
    in the slab's dtype (rounded up to it by the caller), so the loops compare like with like."""
    cnt = 0
    for r in range(i, e0):
        cnt += _count_below(slab[r], c, c + hd, th)
    for r in range(e0, e1):
        row = slab[r]
        cnt += _count_below(row, c, f0, th) + _count_below(row, f1, c + hd, th)
    for r in range(e1, i + hr):
        cnt += _count_below(slab[r], c, c + hd, th)
    return cnt


@njit(cache=True, nogil=True, boundscheck=False)
def _level_sat(slab, levels, S):
    """Summed-area table of ``#(v < L_j)`` modulo 2^16 into S [R + 1, D + 1, L] (level axis
    innermost; every entry written)."""
    R, Dp = slab.shape
    L = levels.shape[0]
    S[0, :, :] = 0
    S[:, 0, :] = 0
    run = np.zeros(L, np.uint16)
    for r in range(R):
        run[:] = 0
        for c in range(Dp):
            v = slab[r, c]
            for j in range(L):
                run[j] += v < levels[j]
                S[r + 1, c + 1, j] = S[r, c + 1, j] + run[j]


@njit(cache=True, nogil=True, boundscheck=False, inline="always")
def _sat_ring_count(S, i, c, j, hr, hd, e0, e1, f0, f1):
    """#(ring < L_j) of the window with top-left corner (i, c) from the summed-area table S:
    the outer box less the guard box, modulo 2^16 (exact: a ring count is below 2^16)."""
    outer = np.int64(S[i + hr, c + hd, j]) - S[i, c + hd, j] - S[i + hr, c, j] + S[i, c, j]
    inner = np.int64(S[e1, f1, j]) - S[e0, f1, j] - S[e1, f0, j] + S[e0, f0, j]
    return (outer - inner) & 0xFFFF


@njit(cache=True, nogil=True, boundscheck=False, inline="always")
def _levels_below_k(S, i, c, hr, hd, e0, e1, f0, f1, k, L):
    """The number of levels whose ring count is below ``k`` (counts grow with the level), by
    binary search over the table's L levels."""
    lo = 0
    hi = L
    while lo < hi:
        j = (lo + hi) // 2
        if _sat_ring_count(S, i, c, j, hr, hd, e0, e1, f0, f1) < k:
            lo = j + 1
        else:
            hi = j
    return lo


@njit(cache=True, nogil=True, boundscheck=False)
def os_decide(slab, levels, t, k, train_r, train_d, guard_r, guard_d, S):
    """Exact OS-CFAR decisions ``#(ring < t) >= k``: bool [n, nd].

    slab : float [n + 2 t_r, nd + 2 t_d], the padded (circular) power slab; cell (i, c) is centred
    at slab cell (t_r + i, t_d + c). levels : sorted, slab dtype [L]. t : float64 [n, nd], the
    cells' thresholds ``P / alpha``. S : uint16 [R + 1, D' + 1, L], a workspace for the
    summed-area table of ``#(v < L_j)`` modulo 2^16 (a ring count is below 2^16, so box
    differences taken modulo 2^16 are exact); every entry is written here (no allocation of
    ~1 MB per call: its page faults cost as much as the table).
    """
    n, nd = t.shape
    L = levels.shape[0]
    _level_sat(slab, levels, S)
    hr = 2 * train_r + 1
    hd = 2 * train_d + 1
    g0r = train_r - guard_r
    g0d = train_d - guard_d
    det = np.zeros((n, nd), np.bool_)
    for i in range(n):
        e0 = i + g0r
        e1 = e0 + 2 * guard_r + 1
        for c in range(nd):
            f0 = c + g0d
            f1 = f0 + 2 * guard_d + 1
            lo = _levels_below_k(S, i, c, hr, hd, e0, e1, f0, f1, k, L)
            th = t[i, c]
            if lo < L and th >= levels[lo]:
                det[i, c] = True  # X_(k) < L_lo <= t
            elif lo == 0 or th > levels[lo - 1]:  # t between the levels bracketing X_(k)
                # v < th  <=>  v < th_s for a slab-dtype v, th_s the smallest slab-dtype value >= th
                th_s = slab.dtype.type(th)
                if th_s < th:
                    th_s = np.nextafter(th_s, slab.dtype.type(np.inf))
                det[i, c] = _ring_count_below(slab, i, c, th_s, hr, hd, e0, e1, f0, f1) >= k
    return det


@njit(cache=True, nogil=True, boundscheck=False)
def os_select(slab, sv, pos_r, pos_c, starts, k, n, nd, train_r, train_d, guard_r, guard_d, S):
    """Exact k-th smallest ring value of the ``n x nd`` cells of a padded slab: [n, nd], slab dtype.

    The compiled form of :func:`isac_cli.phy.cfar.os_statistic_slab` (bracket, then select):
    ``sv`` [M] the slab's values sorted ascending, ``pos_r``/``pos_c`` int32 [M] the slab row
    and column of each; ``starts`` int64 [L] the sorted index of each level's first value
    (``L_j = sv[starts[j]]``, ``starts[0] = 0``, increasing, so ``v < L_j`` iff v sorts before
    ``starts[j]``). The ring counts at the levels (summed-area table S, uint16 [R + 1, D + 1, L],
    as in :func:`os_decide`) give each cell its bracket ``[L_j, L_j+1)`` and the count ``c_j``
    below it by binary search; ``X_(k)`` is the ``(k - c_j)``-th sorted bracket value that lies
    in the cell's ring. The slab must be finite (the caller falls back otherwise). Returned
    values are slab elements, so they equal ``np.partition`` of the ring bit for bit.
    """
    M = sv.shape[0]
    L = starts.shape[0]
    levels = np.empty(L, slab.dtype)
    for j in range(L):
        levels[j] = sv[starts[j]]
    _level_sat(slab, levels, S)
    hr = 2 * train_r + 1
    hd = 2 * train_d + 1
    g0r = train_r - guard_r
    g0d = train_d - guard_d
    out = np.empty((n, nd), slab.dtype)
    for i in range(n):
        e0 = i + g0r
        e1 = e0 + 2 * guard_r + 1
        for c in range(nd):
            f0 = c + g0d
            f1 = f0 + 2 * guard_d + 1
            # level 0 is the slab's minimum (count 0 < k), so the bracket index jb is >= 0
            jb = _levels_below_k(S, i, c, hr, hd, e0, e1, f0, f1, k, L) - 1
            need = k - _sat_ring_count(S, i, c, jb, hr, hd, e0, e1, f0, f1)
            stop = starts[jb + 1] if jb + 1 < L else M
            cnt = 0
            for s in range(starts[jb], stop):
                r = pos_r[s]
                d = pos_c[s]
                if i <= r < i + hr and c <= d < c + hd and not (e0 <= r < e1 and f0 <= d < f1):
                    cnt += 1
                    if cnt == need:
                        out[i, c] = sv[s]
                        break
    return out

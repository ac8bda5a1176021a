"""Compiled fixed-point output stage (numba, the optional ``fast`` extra).

One pass over the samples of :func:`isac_cli.channel.srs.output_stage_detail` after its gain:
scale, round half to even, count and clip to the word, keep the rounding + clipping error, rescale.
The operations are the numpy path's, element by element (IEEE products, quotients and ``rint``;
no fast-math, so no fused multiply-add), so the samples, the clip count and the error arrays are
the same bits; the error's per-occasion sum stays with numpy's einsum on the same contiguous
arrays (its summation order is numpy's). The caller falls back to numpy when numba does not load.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, boundscheck=False)
def quantise(xf, g, lim, y, er, ei):
    """xf : float64 [rx, occ, 2 sample] (re, im interleaved); g : float64 [occ] gain [LSB per
    sqrt(mW)]; lim : full scale [LSB]. Writes y (same shape as xf: the rescaled words) and
    er, ei [rx, occ, sample] (in-phase and quadrature error [LSB]); returns the number of
    components with ``|round(x g)| > lim`` (before clipping to ``[-lim - 1, lim]``)."""
    n_rx, n_occ, n2 = xf.shape
    lo = -lim - 1.0
    clipped = 0
    for r in range(n_rx):
        for o in range(n_occ):
            go = g[o]
            for s in range(n2 // 2):
                for c in range(2):
                    v = xf[r, o, 2 * s + c] * go
                    q = np.rint(v)
                    if abs(q) > lim:
                        clipped += 1
                    if q > lim:
                        q = lim
                    elif q < lo:
                        q = lo
                    if c == 0:
                        er[r, o, s] = v - q
                    else:
                        ei[r, o, s] = v - q
                    y[r, o, 2 * s + c] = q / go
    return clipped

"""The bracket-then-select OS statistic is the partition's k-th ring value, bit for bit, by both
implementations (numpy and the compiled kernel of the fast extra)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.lib.stride_tricks import sliding_window_view

from isac_cli.phy import cfar as cf


def _reference(slab, w, k, n, nd):
    """k-th smallest of every cell's ring by gathering the window and partitioning it."""
    vals = sliding_window_view(slab, (2 * w.train_r + 1, 2 * w.train_d + 1))[:n, :nd][:, :, w.ring()]
    return np.partition(vals, k - 1, axis=-1)[..., k - 1]


@settings(max_examples=60, deadline=None)
@given(gr=st.integers(0, 3), gd=st.integers(0, 3), er=st.integers(0, 4), ed=st.integers(0, 4),
       n=st.integers(1, 12), nd=st.integers(1, 20), pct=st.floats(1.0, 100.0), seed=st.integers(0, 2 ** 32 - 1),
       kind=st.sampled_from(["gamma", "ties", "constant", "target"]), backend=st.sampled_from(["numpy", "numba"]))
def test_bracket_select_equals_partition(gr, gd, er, ed, n, nd, pct, seed, kind, backend):
    w = cf.CfarWindow(gr, gd, gr + 1 + er, gd + 1 + ed)
    k = cf.os_rank(w, pct)
    rng = np.random.default_rng(seed)
    shape = (n + 2 * w.train_r, nd + 2 * w.train_d)
    if kind == "gamma":
        slab = rng.gamma(2.0, size=shape)
    elif kind == "ties":  # few distinct values: brackets merge, the walk crosses equal runs
        slab = rng.integers(0, 4, size=shape).astype(float)
    elif kind == "constant":
        slab = np.full(shape, 3.5)
    else:  # clutter ridge and a strong target on exponential noise
        slab = rng.exponential(size=shape)
        slab[shape[0] // 2] *= 1e4
        slab[rng.integers(shape[0]), rng.integers(shape[1])] = 1e9
    slab = slab.astype(np.float32)
    if backend == "numba" and cf.os_backend("auto") != "numba":
        backend = "numpy"  # no fast extra: the numpy path is the only one
    got = cf.os_statistic_slab(slab, w, k, n, nd, backend=backend)
    assert got.dtype == slab.dtype
    assert np.array_equal(got, _reference(slab, w, k, n, nd))


def test_bracket_select_on_the_gated_map_size(cfar_backend):
    """The pipeline's window (650-cell ring, k = 488) over a 70 x 128 gated map."""
    w = cf.CfarWindow()
    k = cf.os_rank(w, 75.0)
    rng = np.random.default_rng(7)
    slab = rng.exponential(size=(70 + 2 * w.train_r, 128 + 2 * w.train_d)).astype(np.float32)
    slab[60:66] *= 300.0  # a clutter ridge raising the statistic of the rows near it
    assert np.array_equal(cf.os_statistic_slab(slab, w, k, 70, 128, backend=cfar_backend),
                          _reference(slab, w, k, 70, 128))


def test_bracket_select_exact_when_the_uint16_count_table_wraps(cfar_backend):
    """More than 2^16 slab cells: the compiled kernel's summed-area table wraps modulo 2^16, the
    ring counts taken from it do not."""
    w = cf.CfarWindow()
    k = cf.os_rank(w, 75.0)
    slab = np.random.default_rng(3).gamma(4.0, size=(500 + 2 * w.train_r, 128 + 2 * w.train_d)).astype(np.float32)
    assert slab.size > 2 ** 16
    got = cf.os_statistic_slab(slab, w, k, 500, 128, backend=cfar_backend)
    assert np.array_equal(got, _reference(slab, w, k, 500, 128))


def test_non_finite_falls_back_to_the_partition(cfar_backend):
    w = cf.CfarWindow(1, 1, 2, 2)
    k = cf.os_rank(w, 75.0)
    slab = np.random.default_rng(0).exponential(size=(10, 12)).astype(np.float32)
    slab[3, 4] = np.nan
    got, ref = cf.os_statistic_slab(slab, w, k, 6, 8, backend=cfar_backend), _reference(slab, w, k, 6, 8)
    assert np.array_equal(got, ref, equal_nan=True)

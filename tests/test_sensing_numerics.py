"""Known answers for the rewritten sensing numerics (issue 9): pruned range DFT, flat-offset ring
gathers, the levels-last ring-count table of OS-CFAR, and the single-cast power iteration.
No timing here: timing lives in ``isac bench`` and benchmarks/."""

import numpy as np
import pytest
import scipy.fft as sfft

from isac_cli.phy import cfar as cf
from isac_cli.phy.preprocess import deflate, dominant_left_vector
from isac_cli.phy.rdmap import (RANGE_DFT_RTOL, pruned_range_profiles, range_dft_factors, range_dft_matrix,
                                range_doppler)


def _cplx(rng, shape, dtype=np.complex64):
    return (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)).astype(dtype)


# -- pruned range DFT -------------------------------------------------------------------------

def test_range_dft_matrix_known_entries():
    b = np.array([0, 1, 1024, 4095, 4096 + 7, -1])
    f = range_dft_matrix(624, 4096, b, np.complex128)
    k = np.arange(624)
    assert np.array_equal(f[:, 0], np.ones(624))  # bin 0: all ones
    assert np.allclose(f[:, 2], 1j ** k, atol=1e-12)  # bin K/4: e^{j pi k / 2}
    assert np.allclose(f[:, 1], np.exp(2j * np.pi * k / 4096), atol=1e-12)
    assert np.allclose(f[:, 3], np.exp(-2j * np.pi * k / 4096), atol=1e-12)  # bin K-1 = bin -1
    assert np.array_equal(f[:, 4], range_dft_matrix(624, 4096, [7], np.complex128)[:, 0])  # wraps mod K
    assert np.array_equal(f[:, 5], f[:, 3])


def test_pruned_range_dft_puts_a_tone_ramp_in_its_bin():
    """H_k = e^{-j 2 pi k m0 / K} (a scatterer on bin m0): the pruned DFT gives 624 on m0."""
    k = np.arange(624)
    for m0 in (0, 37, 4090):
        h = np.exp(-2j * np.pi * k * m0 / 4096)[None, None, :]
        r = h @ range_dft_matrix(624, 4096, [m0], np.complex128)
        assert r[0, 0, 0] == pytest.approx(624.0, abs=1e-9)


@pytest.mark.parametrize("range_window,doppler_window", [(None, "hann"), ("hann", None), ("hamming", "hann")])
def test_pruned_range_dft_equals_the_fft_bins(range_window, doppler_window):
    rng = np.random.default_rng(5)
    h = _cplx(rng, (4, 64, 624))
    h += 30 * np.exp(-2j * np.pi * np.arange(624) * 40 / 4096).astype(np.complex64)  # a strong bin
    bins = np.arange(4068, 4068 + 126) % 4096  # the gate wraps through bin 0, as in the pipeline
    full = range_doppler(h, 4096, 128, range_window, doppler_window)
    pruned = range_doppler(h, 4096, 128, range_window, doppler_window, range_bins=bins)
    ref = full[:, bins]
    assert pruned.shape == ref.shape == (4, 126, 128) and pruned.dtype == np.complex64
    assert np.max(np.abs(pruned - ref)) <= 1e-5 * np.max(np.abs(ref))
    # the range transform alone, against the zero-padded IFFT bin by bin
    r_fft = sfft.ifft(h, n=4096, axis=2, norm="forward")[:, :, bins]
    r_dft = h @ range_dft_matrix(624, 4096, bins)
    assert np.max(np.abs(r_dft - r_fft)) <= 1e-5 * np.max(np.abs(r_fft))


def test_factored_range_dft_rank_is_the_time_bandwidth_product_plus_a_log_tail():
    """126 consecutive of 4096 bins over 624 tones: time-bandwidth product 624 * 126 / 4096 =
    19.2; the discrete prolate spheroidal eigenvalues fall from ~1 to the float32 roundoff
    within a tail logarithmic in 1/rtol, so the rank lies in [19, 19 + 24]. Two disjoint blocks
    of 40 bins each carry their own product (6.1) and tail."""
    for bins, window in [(np.arange(126), None), (np.arange(4068, 4068 + 126) % 4096, None), (np.arange(126), "hann")]:
        a, b = range_dft_factors(624, 4096, bins, window)
        assert a.shape[0] == 624 and b.shape == (a.shape[1], 126) and a.dtype == b.dtype == np.complex64
        assert 19 <= a.shape[1] <= 19 + 24
        sv = np.linalg.svd(range_dft_matrix(624, 4096, bins, np.complex128, window), compute_uv=False)
        assert sv[a.shape[1] - 1] > RANGE_DFT_RTOL * sv[0] >= sv[a.shape[1]]  # cut exactly at rtol
    a, _ = range_dft_factors(624, 4096, np.r_[0:40, 2000:2040])
    assert 2 * 6 <= a.shape[1] <= 2 * (6 + 24)
    assert range_dft_factors(624, 4096, np.arange(4096)) is None  # the full profile: no gain
    assert range_dft_factors(624, 4096, np.arange(0, 4096, 32)) is None  # 128 spread bins: full rank


def test_factored_range_dft_is_as_accurate_as_one_float32_product():
    """Against the float64 product, the factored complex64 product's largest error is no more
    than twice that of the dense complex64 product (both are float32 roundoff, ~4e-7 of the
    largest output; the dropped singular values are below 2^-24 of the largest)."""
    rng = np.random.default_rng(11)
    for bins in (np.arange(126), np.arange(4068, 4068 + 126) % 4096):
        h = _cplx(rng, (4, 64, 624))
        h += 30 * np.exp(-2j * np.pi * np.arange(624) * 40 / 4096).astype(np.complex64)
        ref = h.astype(np.complex128) @ range_dft_matrix(624, 4096, bins, np.complex128)
        dense = h @ range_dft_matrix(624, 4096, bins)
        got = pruned_range_profiles(h, 4096, bins)
        assert got.dtype == np.complex64 and got.shape == ref.shape
        scale = np.max(np.abs(ref))
        err_dense, err_got = np.max(np.abs(dense - ref)) / scale, np.max(np.abs(got - ref)) / scale
        assert err_got <= 2 * err_dense and err_got < 2e-6
        assert not np.array_equal(got, dense)  # the factored path ran (the dense one is not bit-equal)
    full = np.arange(4096)  # unfactored: the dense product itself
    h = _cplx(rng, (1, 2, 624))
    assert np.array_equal(pruned_range_profiles(h, 4096, full), h @ range_dft_matrix(624, 4096, full))


# -- ring gathers ---------------------------------------------------------------------------------

@pytest.mark.parametrize("window", [cf.CfarWindow(), cf.CfarWindow(3, 2, 7, 4), cf.CfarWindow(0, 0, 1, 1)])
def test_flat_offset_ring_gather_equals_the_2d_gather(window):
    rng = np.random.default_rng(2)
    p = rng.exponential(size=(300, 128)).astype(np.float32)
    for r, d in [(rng.integers(0, 300, 500), rng.integers(0, 128, 500)),  # scattered cells
                 (rng.integers(100, 170, 400), rng.integers(0, 128, 400)),  # a gate-like band
                 (np.array([0, 299, 1, 298]), np.array([0, 127, 127, 0])),  # edges: both wraps
                 (np.array([-3, 305, 150]), np.array([-1, 130, 64])),  # out of range: circular
                 (np.array([42]), np.array([7]))]:  # one cell (the 2-D fallback)
        ref = cf._ring_values_2d(p, r, d, window)
        got = cf._ring_values(p, r, d, window)
        assert got.dtype == np.float64 and np.array_equal(got, ref)
        assert ref.shape == (len(r), window.num_ref)
    # from a padded slab directly (what os_detect uses)
    rows = np.arange(120, 190)
    slab = cf._slab(p, rows, window)
    ri, di = rng.integers(0, len(rows), 300), rng.integers(0, 128, 300)
    assert np.array_equal(cf._gather_ring(slab, ri, di, window).astype(np.float64),
                          cf._ring_values_2d(p, rows[ri], di, window))
    assert cf._ring_values(p, np.array([], int), np.array([], int), window).shape == (0, window.num_ref)


# -- OS-CFAR ring counts --------------------------------------------------------------------------

def test_level_counts_equal_brute_force_counts():
    w = cf.CfarWindow(3, 2, 7, 4)
    rng = np.random.default_rng(4)
    p = rng.exponential(size=(60, 32)).astype(np.float32)
    rows = np.arange(10, 40)
    slab = cf._slab(p, rows, w)
    levels = np.array([0.1, 0.5, 1.0, 2.0, 5.0])
    counts = cf._level_counts(slab, levels, w, len(rows), 32)
    vals = cf._ring_values_2d(p, np.repeat(rows, 32), np.tile(np.arange(32), len(rows)), w)
    ref = (vals[:, :, None] < levels.astype(np.float32)).sum(axis=1).reshape(len(rows), 32, len(levels))
    ref = ref.transpose(0, 2, 1)  # [cell row, level, Doppler]
    assert counts.shape == ref.shape and np.array_equal(counts.astype(np.int64), ref)


@pytest.mark.parametrize("ladder_db", [None, np.arange(32) * 0.5 - 4, np.array([-20.0, 0, 3, 30]), np.array([0.0]),
                                       np.arange(64) * 0.1 - 3, np.array([40.0, 50.0]), np.array([-60.0]),
                                       np.array([])])
def test_os_detect_is_exact_whatever_the_level_ladder(ladder_db, cfar_backend):
    w = cf.CfarWindow(14, 5, 28, 8)
    k = cf.os_rank(w)
    rng = np.random.default_rng(0 if ladder_db is None else len(ladder_db) + 1)
    p = rng.exponential(size=(300, 128)).astype(np.float32)
    p[100:103, 40] *= 1e3
    p[5, 3] *= 50
    ref_stat = cf.os_statistic_ndimage(p, w, k)
    for rows in (np.arange(0, 70), np.arange(200, 300), np.arange(0, 300)):
        for alpha in (1.0, 2.5):
            got = cf.os_detect(p, rows, w, k, alpha, ladder_db, backend=cfar_backend)
            # the reference in float64 (a float32 product alpha X_(k) can round either way)
            assert np.array_equal(got, p[rows].astype(np.float64) > alpha * ref_stat[rows].astype(np.float64))


def _os_brute(p, rows, w, k, alpha):
    """#(ring < P / alpha) >= k by direct counting in float64 (NaN below nothing)."""
    nd = p.shape[1]
    r, d = np.repeat(rows, nd), np.tile(np.arange(nd), len(rows))
    vals = cf._ring_values_2d(p, r, d, w)
    t = p[r, d].astype(np.float64) / alpha
    return (np.count_nonzero(vals < t[:, None], axis=1) >= k).reshape(len(rows), nd)


@pytest.mark.parametrize("case", ["nan", "inf", "zeros", "sparse", "integer_ties", "constant", "huge"])
def test_os_detect_exact_on_adversarial_maps(case, cfar_backend):
    """Both backends equal direct counting on maps with NaN, inf, zeros, exact ties and a sparse
    pattern a subsampled ladder misses, and values near the dtype's range."""
    w = cf.CfarWindow(2, 1, 5, 3)
    k = cf.os_rank(w)
    rng = np.random.default_rng(len(case))
    p = rng.exponential(size=(60, 24)).astype(np.float32)
    if case == "nan":
        p[rng.random(p.shape) < 0.3] = np.nan
    elif case == "inf":
        p[:, 12:] = np.inf
    elif case == "zeros":
        p[rng.random(p.shape) < 0.6] = 0
    elif case == "sparse":  # positive only off the 1-in-3 subsample
        p = np.zeros((60, 24), np.float32)
        p[:, (np.arange(24) % 3) != 0] = 10.0
    elif case == "integer_ties":
        p = rng.integers(0, 4, p.shape).astype(np.float32)
    elif case == "constant":
        p[:] = 2.0
    elif case == "huge":
        p *= np.float32(1e37)
    for rows in (np.arange(0, 20), np.arange(20, 60)):
        for alpha in (1.0, 1.7, 2.0):
            assert np.array_equal(cf.os_detect(p, rows, w, k, alpha, backend=cfar_backend),
                                  _os_brute(p, rows, w, k, alpha)), (rows[0], alpha)


def test_os_detect_checks_its_rows():
    p = np.ones((40, 8), np.float32)
    w = cf.CfarWindow(1, 1, 2, 2)
    assert cf.os_detect(p, np.arange(0), w, 5, 1.0).shape == (0, 8)
    with pytest.raises(ValueError, match="consecutive"):
        cf.os_detect(p, np.array([5, 20, 30]), w, 5, 1.0)


def test_a_numba_that_does_not_load_falls_back_to_numpy_or_fails_if_asked_for(monkeypatch):
    import importlib.machinery
    import importlib.util
    import sys

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: importlib.machinery.ModuleSpec("numba", None) if name == "numba" else real(name, *a))
    monkeypatch.setitem(sys.modules, "isac_cli.phy.cfar_kernels", None)  # its import raises ImportError
    monkeypatch.setattr(cf, "_KERNEL_FAILED", [])
    p = np.random.default_rng(0).exponential(size=(40, 16)).astype(np.float32)
    w, rows = cf.CfarWindow(2, 1, 4, 2), np.arange(10, 30)
    k = cf.os_rank(w)
    with pytest.warns(UserWarning, match="numpy path"):
        got = cf.os_detect(p, rows, w, k, 1.0, backend="auto")
    assert np.array_equal(got, _os_brute(p, rows, w, k, 1.0))
    with pytest.raises(RuntimeError, match="numba does not load"):
        cf.os_detect(p, rows, w, k, 1.0, backend="numba")
    slab = cf._slab(p, rows, w)  # the exact statistic falls back the same way
    assert np.array_equal(cf.os_statistic_slab(slab, w, k, len(rows), 16, backend="auto"),
                          cf.os_statistic_slab(slab, w, k, len(rows), 16, backend="numpy"))
    with pytest.raises(RuntimeError, match="numba does not load"):
        cf.os_statistic_slab(slab, w, k, len(rows), 16, backend="numba")


def test_os_detect_exact_when_the_uint16_count_table_wraps(cfar_backend):
    """A slab of more than 2^16 cells: the running sums wrap modulo 2^16, the box counts do not."""
    w = cf.CfarWindow(14, 5, 28, 8)
    k = cf.os_rank(w)
    rng = np.random.default_rng(13)
    p = rng.exponential(size=(600, 128)).astype(np.float32)
    rows = np.arange(600)
    assert cf._slab(p, rows, w).size > 2 ** 16
    assert np.array_equal(cf.os_detect(p, rows, w, k, 1.5, backend=cfar_backend),
                          p.astype(np.float64) > 1.5 * cf.os_statistic_ndimage(p, w, k).astype(np.float64))


# -- power iteration / deflation ------------------------------------------------------------------

@pytest.mark.parametrize("dtype", [np.complex64, np.complex128])
def test_power_iteration_and_deflation_in_the_data_precision_match_a_double_svd(dtype):
    """The power iteration works in the data's precision; the vectors and the rank-2 deflation
    agree with a float64 SVD to that precision's rounding."""
    rng = np.random.default_rng(8)
    h = _cplx(rng, (4, 64, 624), dtype)
    h += (20 * np.exp(1j * rng.uniform(0, 6, (4, 1, 624))) * np.exp(0.02j * np.arange(64))[None, :, None]).astype(dtype)
    h += (6 * np.exp(1j * rng.uniform(0, 6, (4, 1, 624))) * np.exp(-0.4j * np.arange(64))[None, :, None]).astype(dtype)
    tol = 1e-5 if dtype == np.complex64 else 1e-11
    u = dominant_left_vector(h)
    assert u.dtype == dtype
    ref = h.astype(np.complex128)
    for p in range(4):
        U = np.linalg.svd(ref[p], full_matrices=False)[0]
        assert abs(abs(np.vdot(U[:, 0], u[p])) - 1) < tol
    out = ref.copy()
    for _ in range(2):  # sequential rank-one deflations by the exact dominant vector
        for p in range(4):
            U = np.linalg.svd(out[p], full_matrices=False)[0][:, :1]
            out[p] -= U @ (U.conj().T @ out[p])
    got = deflate(h, 2)
    assert got.dtype == h.dtype
    assert np.max(np.abs(got - out)) < tol * np.max(np.abs(h))
    assert np.array_equal(deflate(h, 0), h)


@pytest.mark.parametrize("noise,slope", [(0.01, 0.0), (0.003, 0.0), (0.003, 0.002), (0.3, 0.01)])
def test_cfo_estimate_on_single_precision_data_is_within_a_hair_of_a_double_sum(noise, slope):
    """Near-coherent static return (the hard case for float32 accumulation): the step estimate
    is within 1e-6 rad of a double-precision sum, 4 orders below a 128-point Doppler bin."""
    from isac_cli.phy.preprocess import estimate_cfo_phase_step

    rng = np.random.default_rng(21)
    static = np.exp(1j * (-2.25 + slope * np.arange(624)))[None, None, :] * np.ones((4, 1, 1))
    h = (static * np.exp(1.5e-4j * np.arange(64))[None, :, None] + noise * _cplx(rng, (4, 64, 624), np.complex128))
    h = h.astype(np.complex64)
    ref = float(np.angle(np.vdot(h[:, :-1].astype(np.complex128), h[:, 1:].astype(np.complex128))))
    assert abs(estimate_cfo_phase_step(h) - ref) < 1e-6
    assert abs(ref - 1.5e-4) < 5 * noise / np.sqrt(4 * 63 * 624)  # and it is the step (noise-limited)


# -- the bench's bookkeeping (no timing assertions) ------------------------------------------------

def test_bench_compares_each_stage_with_its_own_floor():
    from isac_cli.bench import TARGET_RATIO, sensing_bench

    r = sensing_bench(repeat=1)
    for k in ("full_floor", "full_stage", "gated_floor", "gated_stage", "gated_fft", "os_cfar", "ndimage_os"):
        assert set(r[k]) == {"min_ms", "median_ms"} and 0 < r[k]["min_ms"] <= r[k]["median_ms"]
    assert r["gated_ratio"]["median"] == pytest.approx(r["gated_stage"]["median_ms"] / r["gated_floor"]["median_ms"])
    assert r["full_ratio"]["min"] == pytest.approx(r["full_stage"]["min_ms"] / r["full_floor"]["min_ms"])
    assert r["target_met"] == (r["gated_ratio"]["median"] <= TARGET_RATIO)
    assert r["gated_bins"] == 126 and r["num_range_bins"] == 4096
    assert r["gated_same_cells_as_full"] and r["identical_detections"]
    assert r["os_backend"] == cf.os_backend()
    assert r["warm_ratio"]["median"] == pytest.approx(r["warm_stage"]["median_ms"] / r["warm_floor"]["median_ms"])
    assert (r["numpy_stage"] is None) == (r["os_backend"] == "numpy")


def test_bench_timing_order_flips_every_round():
    """Stage and floor (and the sensing bench's functions) swap places each round, so neither
    always runs second on caches the other warmed."""
    from isac_cli.bench import _timings
    from isac_cli.bench.stages import Pair, alternate

    calls = []
    alternate([Pair("x", lambda: calls.append("s"), lambda: calls.append("f"), "-")], repeat=4)
    assert "".join(calls) == "sf" + "sf" "fs" "sf" "fs"  # warm-up, then ABBA rounds
    calls.clear()
    _timings({"a": lambda: calls.append("a"), "b": lambda: calls.append("b"), "c": lambda: calls.append("c")}, 3)
    assert "".join(calls) == "abc" + "abc" "cba" "abc"


def test_stage_bench_puts_every_stage_beside_a_floor():
    """`isac bench` covers the channel at both fidelities, the codec and the tracker (GNN, JPDA):
    each row's ratio statistics are of the per-round ratios, and MET follows its median."""
    from isac_cli.bench.stages import ABS_TARGETS_MS, TARGETS, stage_bench

    r = stage_bench(repeat=2)
    rows = {row["name"]: row for row in r["rows"]}
    assert list(rows) == list(TARGETS)
    for name, row in rows.items():
        assert 0 < row["ratio_min"] <= row["ratio_median"] <= row["ratio_max"]
        assert row["stage_ms"] > 0 and row["floor_ms"] > 0 and row["floor_def"]
        if name in ABS_TARGETS_MS:  # an absolute target on the per-CPI time
            assert row["per_unit_ms"] == pytest.approx(row["stage_ms"] / row["num_units"])
            # judged on the median step (steps are timed inside the stage, so below the whole of it)
            assert 0 < row["unit_median_ms"] < row["stage_ms"]
            assert row["met"] is (row["unit_median_ms"] <= ABS_TARGETS_MS[name])
        else:
            assert row["met"] is (None if TARGETS[name] is None else row["ratio_median"] <= TARGETS[name])


def test_alternate_ratios_are_per_round_on_a_fake_clock(monkeypatch):
    """On a clock the functions advance by known amounts, `alternate` reports the medians of each
    side and the min / median / max of the per-round ratio (not the ratio of the medians), and
    MET follows the median ratio against the stage's target."""
    from isac_cli.bench import stages

    now = [0.0]
    monkeypatch.setattr(stages.time, "perf_counter", lambda: now[0])
    stage_s, floor_s = [2.0, 3.0, 8.0, 1.0], [1.0, 3.0, 2.0, 1.0]  # rounds 1..4 [s]
    seqs = {"s": iter([9.0, *stage_s]), "f": iter([9.0, *floor_s])}  # each after one untimed warm-up

    def tick(k):
        now[0] += next(seqs[k])

    name = next(n for n, t in stages.TARGETS.items() if t is not None and n not in stages.ABS_TARGETS_MS)
    [row] = stages.alternate([stages.Pair(name, lambda: tick("s"), lambda: tick("f"), "fake")], repeat=4)
    ratios = np.array(stage_s) / np.array(floor_s)                  # 2, 1, 4, 1
    assert row["ratio_min"] == pytest.approx(1.0) and row["ratio_max"] == pytest.approx(4.0)
    assert row["ratio_median"] == pytest.approx(1.5)                # the medians' ratio would be 2.5 / 1.5
    assert row["stage_ms"] == pytest.approx(2500.0) and row["floor_ms"] == pytest.approx(1500.0)
    assert row["met"] is bool(np.median(ratios) <= stages.TARGETS[name])

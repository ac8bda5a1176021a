"""The tracker's EKF steps are filterpy's to the last bit; the chi-square helpers are scipy.stats'."""

import numpy as np
import pytest
from filterpy.kalman import ExtendedKalmanFilter as FilterpyEKF
from scipy.stats import chi2

from isac_cli.tracking.jpda import gate_probability
from isac_cli.tracking.kalman import ExtendedKalmanFilter
from isac_cli.chisquare import chi2_cdf, chi2_ppf
from isac_cli.metrics.stats import chi2_mean_verdict


def _random_spd(rng, n):
    a = rng.standard_normal((n, n))
    return a @ a.T + n * np.eye(n)


@pytest.mark.parametrize("seed", range(6))
def test_predict_update_sequence_matches_filterpy_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    n, m = (4, 3) if seed % 2 else (6, 3)
    W = rng.standard_normal((m, n))

    def hx(x):  # a nonlinear measurement: the Jacobian changes with the state
        return np.tanh(W @ x) + 0.1 * (W @ x) ** 2

    def jac(x):
        u = W @ x
        return ((1 - np.tanh(u) ** 2) + 0.2 * u)[:, None] * W

    def residual(a, b):
        return np.arctan2(np.sin(a - b), np.cos(a - b))

    ours, ref = ExtendedKalmanFilter(n, m), FilterpyEKF(dim_x=n, dim_z=m)
    x0, P0 = rng.standard_normal(n), _random_spd(rng, n)
    for f in (ours, ref):
        f.x, f.P = x0.copy(), P0.copy()
    for step in range(25):
        F = np.eye(n) + 0.1 * rng.standard_normal((n, n))
        Q = 0.01 * _random_spd(rng, n)
        R = 0.1 * _random_spd(rng, m)
        z = rng.standard_normal(m)
        for f in (ours, ref):
            f.F, f.Q = F, Q
            f.predict()
        assert ours.x.tobytes() == ref.x.tobytes() and ours.P.tobytes() == ref.P.tobytes()
        r = R if step % 3 else 0.5  # a scalar R is R I, as in filterpy
        for f in (ours, ref):
            f.update(z, jac, hx, R=r, residual=residual)
        for name in ("x", "P", "y", "S", "SI", "K", "x_post", "P_post", "x_prior", "P_prior"):
            assert getattr(ours, name).tobytes() == getattr(ref, name).tobytes(), (step, name)
    assert np.abs(ours.x).max() > 0  # the sequence moved the state (not a trivial comparison)


def test_update_without_a_measurement_keeps_the_prior_as_posterior():
    f = ExtendedKalmanFilter(2, 1)
    f.x, f.P = np.array([1.0, 2.0]), 3 * np.eye(2)
    f.update(None, lambda x: np.ones((1, 2)), lambda x: x[:1])
    assert np.array_equal(f.x_post, [1.0, 2.0]) and np.array_equal(f.P_post, 3 * np.eye(2))


def test_bad_dimensions_are_refused():
    with pytest.raises(ValueError, match="dim_x"):
        ExtendedKalmanFilter(0, 3)


@pytest.mark.parametrize("dof", [1, 2, 3, 4, 6])
def test_chi_square_helpers_are_scipy_stats_values(dof):
    for q in (0.5, 0.9, 0.99, 0.999):
        assert chi2_ppf(q, dof) == float(chi2.ppf(q, dof))
    for gate in (1.0, 9.21, 16.0, 30.0):
        assert gate_probability(gate, dof) == float(chi2.cdf(gate, dof)) == chi2_cdf(gate, dof)
    q = np.array([0.025, 0.975])
    for n in (1, 7.0, 368):  # the NIS / NEES bounds of a mean of n samples
        assert np.array_equal(chi2_ppf(q, n * dof), chi2.ppf(q, n * dof))


def test_consistency_verdict_bounds_are_the_chi_square_interval_of_the_mean():
    verdict, (lo, hi) = chi2_mean_verdict(3.05, 100, 3)  # 100 NIS samples of 3 dof (mean 3)
    assert (lo, hi) == (float(chi2.ppf(0.025, 300) / 100), float(chi2.ppf(0.975, 300) / 100))
    assert verdict == "consistent" and lo < 3 < hi
    assert chi2_mean_verdict(3 * hi, 100, 3)[0] == "over-confident"
    assert chi2_mean_verdict(lo / 2, 100, 3)[0] == "conservative"

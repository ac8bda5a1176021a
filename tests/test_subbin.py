import numpy as np
import pytest

from isac_cli.phy.pipeline import parabolic_offsets


def test_parabolic_offsets_recover_a_gaussian_peak_exactly():
    """ln P of a Gaussian peak is a parabola: three samples give its vertex exactly."""
    r0, d0 = 20.3, 7.8  # true peak in bins
    r = np.arange(40)[:, None]
    d = np.arange(16)[None, :]
    p = np.exp(-((r - r0) ** 2) / 8.0 - ((d - d0) ** 2) / 3.0)
    dr, dd = parabolic_offsets(p, np.array([20]), np.array([8]))
    assert dr[0] == pytest.approx(0.3, abs=1e-9) and dd[0] == pytest.approx(-0.2, abs=1e-9)


def test_parabolic_offsets_stay_within_half_a_bin_and_zero_off_peak():
    p = np.ones((10, 8))
    p[5, 3] = 2.0
    p[5, 4] = 2.0  # plateau: the vertex is half-way, clipped to +0.5
    dr, dd = parabolic_offsets(p, np.array([5, 2]), np.array([3, 0]))
    assert dd[0] == pytest.approx(0.5) and dr[0] == 0.0
    assert dr[1] == 0.0 and dd[1] == 0.0  # flat: no curvature, no offset

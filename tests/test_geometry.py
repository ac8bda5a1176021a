import numpy as np
import pytest

from isac_cli.geometry import azimuth, baseline, bistatic_angle, element_positions, elevation, excess_range, range_rate
from conftest import P_GNB, P_UE


def test_baseline():
    assert baseline(P_GNB, P_UE) == pytest.approx(130.278, abs=1e-3)


def test_paper_cpi0_truth():
    p = np.array([27.0, -39.0, 55.0])
    v = np.array([0.0, 2.0, 0.0])
    assert excess_range(p, P_GNB, P_UE) == pytest.approx(59.716, abs=1e-3)
    assert range_rate(p, v, P_GNB, P_UE) == pytest.approx(1.7455, abs=1e-4)
    assert np.degrees(azimuth(p, P_GNB)) == pytest.approx(-20.925, abs=1e-3)
    assert np.degrees(elevation(p, P_GNB)) == pytest.approx(22.396, abs=1e-3)


def test_broadside_crossing():
    p = np.array([27.0, 0.0, 55.0])
    assert excess_range(p, P_GNB, P_UE) == pytest.approx(41.592, abs=1e-3)
    assert range_rate(p, np.array([0, 2.0, 0]), P_GNB, P_UE) == pytest.approx(0.0, abs=1e-12)


def test_range_rate_sign_and_numeric_derivative():
    """Radar sign: v_bi = -d R_bi / dt; approaching (y<0 moving +y) is positive."""
    p = np.array([27.0, -20.0, 55.0])
    v = np.array([0.3, 2.0, -0.1])
    dt = 1e-5
    deriv = (excess_range(p + v * dt, P_GNB, P_UE) - excess_range(p - v * dt, P_GNB, P_UE)) / (2 * dt)
    assert range_rate(p, v, P_GNB, P_UE) == pytest.approx(-deriv, rel=1e-7)
    assert range_rate(p, v, P_GNB, P_UE) > 0


def test_bistatic_angle_over_transit():
    y = np.linspace(-40, 42, 200)
    p = np.stack([np.full_like(y, 27.0), y, np.full_like(y, 55.0)], -1)
    beta = np.degrees(bistatic_angle(p, P_GNB, P_UE))
    assert beta.min() > 81 and beta.max() < 94


def test_element_positions_ula_and_upa():
    lam = 0.0903
    ula = element_positions(1, 4, lam / 2, "y")
    assert np.allclose(ula[:, 0], 0) and np.allclose(ula[:, 2], 0)
    assert np.allclose(np.diff(ula[:, 1]), lam / 2) and np.allclose(ula.mean(0), 0)
    upa = element_positions(2, 4, lam / 2, "y")
    assert np.allclose(upa[4:, 2] - upa[:4, 2], lam / 2)  # rows stacked along +z
    assert np.allclose(upa[4:, 1], upa[:4, 1])

import numpy as np
import pytest

from isac_cli.channel.link_budget import (bistatic_echo_power_dbm, direct_power_dbm, echo_amplitude, fspl_db,
                                          rcs_for_echo_power_dbsm, sphere_rcs_m2, thermal_noise_dbm)


def test_fspl_130m():
    assert fspl_db(130.0, 3.32e9) == pytest.approx(85.1, abs=0.05)


def test_noise_floor():
    assert thermal_noise_dbm(38.16e6, 5.0) == pytest.approx(-93.2, abs=0.05)


def test_direct_received_level():
    assert direct_power_dbm(23.0, 130.278, 3319.68e6) == pytest.approx(-62.1, abs=0.1)


def test_radar_equation_and_inverse():
    f = 3319.68e6
    p = bistatic_echo_power_dbm(23.0, 13.9, 110.0, 60.0, f)
    lam = 299792458.0 / f
    lin = 10 ** 2.3 * lam**2 * 10 ** 1.39 / ((4 * np.pi) ** 3 * 110.0**2 * 60.0**2)
    assert p == pytest.approx(10 * np.log10(lin), abs=1e-9)
    assert rcs_for_echo_power_dbsm(p, 23.0, 110.0, 60.0, f) == pytest.approx(13.9, abs=1e-9)
    # amplitude squared equals the power ratio
    assert 20 * np.log10(echo_amplitude(10 ** 1.39, 110.0, 60.0, f)) == pytest.approx(p - 23.0, abs=1e-9)


def test_sphere_rcs_optical_limit():
    assert 10 * np.log10(sphere_rcs_m2(3.0)) == pytest.approx(14.5, abs=0.05)

"""WGS-84 geodesy of the C2 output: known points, round trips, ENU offsets."""

import numpy as np
import pytest

from isac_cli.live.c2.geodesy import (A_M, B_M, E2, ecef_to_enu, ecef_to_geodetic, enu_to_ecef, enu_to_geodetic,
                                      geodetic_to_ecef, geodetic_to_enu)


def test_constants_are_wgs84():
    assert A_M == 6378137.0
    assert B_M == pytest.approx(6356752.314245, abs=1e-6)      # TR8350.2 Table 3.3
    assert E2 == pytest.approx(6.69437999014e-3, rel=1e-11)


def test_hand_computed_point_45n():
    # phi = 45 deg, lam = 0, h = 0: N = a / sqrt(1 - e^2 / 2); X = N cos 45; Z = N (1 - e^2) sin 45
    # (evaluated with 40-digit decimals: N = 6388838.2901211480, X = 4517590.8788489310,
    # Z = 4487348.4088659198)
    xyz = geodetic_to_ecef(45.0, 0.0, 0.0)
    np.testing.assert_allclose(xyz, [4517590.878848931, 0.0, 4487348.408865920], atol=1e-6)
    lat, lon, h = ecef_to_geodetic(xyz)
    assert lat == pytest.approx(45.0, abs=1e-12) and lon == pytest.approx(0.0, abs=1e-12) and h == pytest.approx(0.0, abs=1e-6)


def test_axis_points():
    np.testing.assert_allclose(geodetic_to_ecef(0.0, 0.0, 0.0), [A_M, 0, 0], atol=1e-9)
    np.testing.assert_allclose(geodetic_to_ecef(0.0, 90.0, 100.0), [0, A_M + 100, 0], atol=1e-6)
    np.testing.assert_allclose(geodetic_to_ecef(90.0, 0.0, 0.0), [0, 0, B_M], atol=1e-6)
    lat, lon, h = ecef_to_geodetic(np.array([[0.0, 0.0, B_M + 50.0], [0.0, 0.0, -B_M]]))
    np.testing.assert_allclose(lat, [90.0, -90.0], atol=1e-12)
    np.testing.assert_allclose(h, [50.0, 0.0], atol=1e-6)


def test_round_trip_geodetic_ecef_geodetic():
    rng = np.random.default_rng(3)
    lat = rng.uniform(-89.999, 89.999, 20000)
    lon = rng.uniform(-180.0, 180.0, 20000)
    h = rng.uniform(-400.0, 30000.0, 20000)
    la, lo, hh = ecef_to_geodetic(geodetic_to_ecef(lat, lon, h))
    assert np.max(np.abs(la - lat)) < 1e-9
    assert np.max(np.abs((lo - lon + 180.0) % 360.0 - 180.0)) < 1e-9
    assert np.max(np.abs(hh - h)) < 1e-6


def test_enu_offsets():
    site = (51.2, -1.8, 100.0)
    # straight up: same latitude/longitude, height + 1000 m
    lat, lon, h = enu_to_geodetic(0.0, 0.0, 1000.0, *site)
    assert lat == pytest.approx(51.2, abs=1e-12) and lon == pytest.approx(-1.8, abs=1e-12)
    assert h == pytest.approx(1100.0, abs=1e-6)
    # 1 km east on the equator: the Earth curves away (h = sqrt(a^2 + d^2) - a) and lon = atan(d / a)
    lat, lon, h = enu_to_geodetic(1000.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert lat == pytest.approx(0.0, abs=1e-12)
    assert lon == pytest.approx(np.degrees(np.arctan(1000.0 / A_M)), abs=1e-12)
    assert h == pytest.approx(np.hypot(A_M, 1000.0) - A_M, abs=1e-6)   # 7.8 cm: no flat earth
    # round trip ENU -> ECEF -> ENU and geodetic -> ENU
    rng = np.random.default_rng(4)
    enu = rng.uniform(-20e3, 20e3, (500, 3))
    np.testing.assert_allclose(ecef_to_enu(enu_to_ecef(enu, *site), *site), enu, atol=1e-6)
    np.testing.assert_allclose(geodetic_to_enu(*enu_to_geodetic(enu[:, 0], enu[:, 1], enu[:, 2], *site), *site), enu,
                               atol=1e-6)


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="latitude"):
        geodetic_to_ecef(91.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="last axis of 3"):
        ecef_to_geodetic(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="centre"):
        ecef_to_geodetic([1.0, 0.0, 0.0])

"""Waypoint paths, climbs and seeded random paths (issue 21): analytic positions, the random
draw's bounds, its own seed stream, and the minimum-separation redraw."""

import numpy as np
import pytest

from isac_cli.channel.kinematics import Transit, make_trajectories, make_trajectory, min_separation_m
from isac_cli.config.scenario import RandomPathConfig, TargetConfig, WaypointsConfig
from conftest import run_config

RCS = {"kind": "explicit", "rcs_dbsm": 10.0}


def test_waypoints_by_hand():
    """An L-shaped climb: 30 m east, then 40 m north while climbing 30 m (a 50 m leg), at 5 m/s."""
    w = make_trajectory(WaypointsConfig(points_m=[(0, 0, 50), (30, 0, 50), (30, 40, 80)], speed_mps=5.0))
    assert w.duration_s == pytest.approx(80.0 / 5.0)
    t = np.array([0.0, 3.0, 6.0, 11.0, 16.0, 18.0])
    pos, vel = w.state(t)
    expect = np.array([[0, 0, 50], [15, 0, 50], [30, 0, 50], [30, 20, 65], [30, 40, 80], [30, 48, 86]], float)
    np.testing.assert_allclose(pos, expect, atol=1e-12)  # the last: the last leg continues past the end
    np.testing.assert_allclose(np.linalg.norm(vel, axis=1), 5.0)
    np.testing.assert_allclose(vel[3], [0, 4.0, 3.0])  # 5 m/s along (0, 0.8, 0.6)
    np.testing.assert_allclose(vel[0], [5.0, 0, 0])


def test_two_point_waypoints_equal_a_transit():
    a, b = (27.0, -40.0, 55.0), (27.0, 42.0, 70.0)
    w = make_trajectory(WaypointsConfig(points_m=[a, b], speed_mps=2.0))
    tr = Transit(np.array(a), np.array(b), 2.0)
    t = np.linspace(0, 40, 17)
    np.testing.assert_allclose(w.state(t)[0], tr.state(t)[0], atol=1e-12)
    np.testing.assert_allclose(w.state(t)[1], tr.state(t)[1], atol=1e-12)


def _random(**kw):
    base = dict(duration_s=30.0, area_m=((-40.0, 40.0), (-30.0, 50.0)), altitude_m=(30.0, 90.0),
                speed_mps=(2.0, 8.0), num_turns=2, min_leg_m=15.0)
    base.update(kw)
    return RandomPathConfig(**base)


def test_random_paths_are_reproducible_bounded_and_distinct():
    draws = [make_trajectory(_random(seed=s)) for s in range(50)]
    again = [make_trajectory(_random(seed=s)) for s in range(50)]
    for a, b in zip(draws, again):
        assert np.array_equal(a.points_m, b.points_m) and a.speed_mps == b.speed_mps
    pts = np.stack([d.points_m for d in draws])  # [50, 4, 3]
    assert pts.shape == (50, 4, 3)
    assert (pts[..., 0] >= -40).all() and (pts[..., 0] <= 40).all()
    assert (pts[..., 1] >= -30).all() and (pts[..., 1] <= 50).all()
    assert (pts[..., 2] >= 30).all() and (pts[..., 2] <= 90).all()
    legs = np.linalg.norm(np.diff(pts, axis=1), axis=-1)
    assert legs.min() >= 15.0
    speeds = np.array([d.speed_mps for d in draws])
    assert ((speeds >= 2.0) & (speeds <= 8.0)).all()
    np.testing.assert_allclose([d.duration_s for d in draws], 30.0)  # fixed duration: the same CPIs
    assert len({d.points_m.tobytes() for d in draws}) == 50
    # uniform in the box: the mean start x of 50 draws within 4 standard errors of the centre
    assert abs(pts[:, 0, 0].mean()) < 4 * 80 / np.sqrt(12) / np.sqrt(50)


def test_random_path_does_not_depend_on_the_run_seed(flat_scene):
    """Its stream is its own: two runs with different noise seeds see the same UAV positions."""
    from isac_cli.channel.emulator import ChannelEmulator

    cfg = run_config(targets=[{"name": "r", "trajectory": dict(kind="random", **_random(seed=5).model_dump(
        exclude={"kind"})), "rcs": RCS}], num_cpi=2)
    em = ChannelEmulator(cfg.scenario(), flat_scene)
    t = em.occasion_times(1)
    p = em.trajectories[0].state(t)[0]
    np.testing.assert_array_equal(p, make_trajectory(_random(seed=5)).state(t)[0])


def test_min_separation_redraws_a_path_that_comes_too_close():
    """Two targets with the same random config: the second's first draw is the first's path
    (separation 0), so it is drawn again until it keeps 25 m at every 0.1 s step."""
    cfg = _random(seed=11, min_separation_m=25.0)
    targets = [TargetConfig(name="a", trajectory=cfg, rcs=RCS), TargetConfig(name="b", trajectory=cfg, rcs=RCS)]
    a, b = make_trajectories(targets)
    assert np.array_equal(a.points_m, make_trajectory(cfg).points_m)
    assert not np.array_equal(b.points_m, a.points_m)
    assert min_separation_m(a, b, 30.0) >= 25.0
    # without the rule the second is the first
    free = _random(seed=11)
    a0, b0 = make_trajectories([TargetConfig(name="a", trajectory=free, rcs=RCS),
                                TargetConfig(name="b", trajectory=free, rcs=RCS)])
    assert min_separation_m(a0, b0, 30.0) == 0.0


def test_impossible_separation_is_an_error():
    cfg = _random(seed=1, area_m=((0.0, 20.0), (0.0, 20.0)), altitude_m=(50.0, 52.0), speed_mps=(0.5, 3.0),
                  min_leg_m=5.0, duration_s=10.0, min_separation_m=500.0)
    with pytest.raises(ValueError, match="no random path in 1000 draws keeps 500 m"):
        make_trajectories([TargetConfig(name="a", trajectory=cfg, rcs=RCS), TargetConfig(name="b", trajectory=cfg,
                                                                                        rcs=RCS)])

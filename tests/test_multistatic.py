"""Multistatic geometry (paper Appendix "Multistatic geometry") and the offline harness: the 3-D
bistatic Jacobian, the two-pair fix, the schema-2 report through a two-UE sensing stage, the
harness's detections, initiator and scoring, and the manifests. Known answers only."""

import numpy as np
import pytest

from isac_cli.campaign.manifest import load_campaign
from isac_cli.config import rng_for
from isac_cli.geometry import excess_range
from isac_cli.phy.sm_sens import Detection, DetectionReport, ReportLimits, decode, encode
from isac_cli.families.upa.harness import (AltitudeInitiator, analytic_detections, closest_states, harness_truth,
                                       ideal_channel_detections, run_tracker, two_pair_intersection)
from isac_cli.tracking.models import BistaticModel
from conftest import P_GNB, P_UE, ROOT, run_config

UE2 = np.array([-50.0, 0.0, 1.5])


def _fd_jacobian(m: BistaticModel, x: np.ndarray, h: float = 1e-5) -> np.ndarray:
    """Independent central differences of ``m.hx`` (angles wrapped), step ``h`` per state."""
    J = np.zeros((m.dim_z, len(x)))
    for i in range(len(x)):
        e = np.zeros(len(x))
        e[i] = h
        d = m.hx(x + e) - m.hx(x - e)
        d[2:] = (d[2:] + np.pi) % (2 * np.pi) - np.pi
        J[:, i] = d / (2 * h)
    return J


@pytest.mark.parametrize("ue", [P_UE, UE2], ids=["ue1", "ue2"])
@pytest.mark.parametrize("use_el", [False, True], ids=["no_el", "el"])
def test_3d_bistatic_jacobian_matches_finite_differences(ue, use_el):
    """h = [R_bi, v_bi, az(, el)] of a 3-D pair: the closed form and the filter's numerical
    Jacobian against independent finite differences, over the transit's states."""
    rng = np.random.default_rng(5)
    m = BistaticModel(P_GNB, ue, 3, 55.0, use_el)
    for y in np.linspace(-40, 42, 7):
        x = np.array([27.0, y, 0.1, 2.0, 55.0, 0.0]) + rng.normal(0, [2, 2, 0.3, 0.3, 5, 0.3])
        fd = _fd_jacobian(m, x)
        assert np.allclose(m.jacobian_analytic(x), fd, rtol=1e-6, atol=1e-8)
        # the filter's own central differences take a step 1e-6 max(1, |x_i|): coarser
        assert np.allclose(m.jacobian_numeric(x), fd, rtol=1e-5, atol=1e-7)
    # without elevation the altitude enters only through range and range rate
    assert np.all(m.jacobian_analytic(x)[2, [4, 5]] == 0.0)


def test_two_pair_least_squares_intersection_recovers_a_known_point():
    rng = np.random.default_rng(7)
    pairs = [(P_GNB, P_UE), (P_GNB, UE2)]
    for _ in range(10):
        p = np.array([27.0, 0.0, 55.0]) + rng.uniform([-10, -40, -20], [10, 40, 20])
        R = [np.linalg.norm(p - P_GNB) + np.linalg.norm(p - u) for _, u in pairs]
        az = np.arctan2(p[1] - P_GNB[1], p[0] - P_GNB[0])
        x0 = p + rng.uniform(-8, 8, 3)
        assert np.allclose(two_pair_intersection(R, pairs, az, x0), p, atol=1e-8)
    # one pair and a bearing leave a curve: the 2 x 3 Jacobian of (R_bi, az) has rank 2
    m = BistaticModel(P_GNB, P_UE, 3, 55.0, False)
    J = m.jacobian_analytic(np.array([27.0, -10.0, 0.0, 2.0, 55.0, 0.0]))[[0, 2]][:, [0, 1, 4]]
    assert np.linalg.matrix_rank(J) == 2


def test_schema2_round_trips_200m_ranges_and_pair_ids():
    lim = ReportLimits(200.0, 4.515 * (1 + 1e-6))
    for pair in (0, 1, 7, 255):
        dets = tuple(Detection(r, -4.5 + 0.9 * i, -20.0 + i, 22.0 - i, 30.0, 20.0, 163 - i, 64 + i)
                     for i, r in enumerate((0.0, 84.99, 85.01, 150.0, 199.99, 200.0)))
        rep = decode(encode(DetectionReport(1_234_567, pair, dets), lim))
        assert rep.pair == pair and rep.schema_version == 2 and rep.limits == lim
        assert [d.excess_range_m for d in rep.detections] == pytest.approx([0.0, 84.99, 85.01, 150.0, 199.99, 200.0])
    with pytest.raises(Exception, match="excess_range_m"):
        encode(DetectionReport(0, 1, dets), ReportLimits(85.0, 4.52))  # 200 m does not fit the old gate


def test_two_ue_sensing_carries_ue2_beyond_85m_with_its_pair_id(flat_scene):
    """UE2's echo (excess range ~180 m) goes through the 200 m schema-2 report with pair id 1,
    and the 3-D tracker fuses both pairs' decoded reports."""
    from isac_cli.campaign.stages import compute_sensing
    from isac_cli.tracking.xapp import track_detections

    cfg = run_config(ues=[dict(name="ue1", position_m=[55.0, 0.0, 1.5], comb_offset=0),
                          dict(name="ue2", position_m=list(UE2), comb_offset=1, cyclic_shift=4)],
                     num_cpi=3, sensing={"range_gate_m": [0.0, 200.0]}, tracker={"kind": "3d"})
    sens = compute_sensing(cfg.scenario(), cfg.sensing, flat_scene, 3, None)
    det, cpi = sens["detections"], sens["cpi"]
    d0 = det[det["rank"] == 0]
    true2 = excess_range(np.array([27.0, -40.0 + 2 * 0.315, 55.0]), P_GNB, UE2)
    assert sorted(d0.pair.unique()) == [0, 1] and (d0[d0.pair == 1].excess_range_m - true2).abs().min() < 3.0
    assert d0[d0.pair == 1].excess_range_m.min() > 85.0 and cpi.report_bytes.min() >= 25 + 28
    pairs = [(P_GNB, P_UE), (P_GNB, UE2)]
    tr = track_detections(cfg.tracker, pairs, False, det, cpi[["cpi", "t_s"]].drop_duplicates("cpi"))["tracks"]
    assert set(tr.pair.unique()) <= {-1, 0, 1} and (tr.pair == 1).any()


def _short(cfg_over=None, **over):
    """A 6 m (3-CPI) stretch of the transit, for the harness tests."""
    targets = [dict(name="uav1", trajectory=dict(kind="transit", start_m=[27, -40, 55], end_m=[27, -34, 55],
                                                   speed_mps=2.0), rcs=dict(kind="explicit", rcs_dbsm=0.0))]
    return run_config(targets=targets, **over)


def test_ideal_channel_detections_are_the_noiseless_floor(flat_scene):
    cfg = _short(gnb={"array": {"kind": "upa", "num_rows": 2, "num_cols": 4}}, num_cpi=1)
    det = ideal_channel_detections(cfg, flat_scene)
    truth = harness_truth(cfg, flat_scene)
    assert len(det) == truth.cpi.nunique() == 4  # num_cpi ignored: the whole (short) trajectory
    m = det.merge(truth, on=["cpi", "pair"], suffixes=("", "_true"))
    num = cfg.numerology()
    assert np.all(np.abs(m.excess_range_m - m.excess_range_m_true) <= num.range_bin_m / 2 + 0.05)
    assert np.all(np.abs(m.range_rate_mps - m.range_rate_mps_true) <= num.doppler_bin_mps / 2 + 0.01)
    assert np.max(np.abs(m.azimuth_deg - m.azimuth_deg_true)) < 0.01
    assert np.max(np.abs(m.elevation_deg - m.elevation_deg_true)) < 0.01


def test_analytic_detections_noise_has_the_stated_stds(flat_scene):
    cfg = run_config(ues=[dict(name="ue1", position_m=[55.0, 0.0, 1.5]),
                          dict(name="ue2", position_m=list(UE2), comb_offset=1)])
    truth = harness_truth(cfg, flat_scene)
    pairs = [(P_GNB, P_UE), (P_GNB, UE2)]
    det = analytic_detections(truth, pairs, rng_for(1, "harness", "noise"), 8.0, 0.89, 9.0, 9.0)
    m = det.merge(truth, on=["cpi", "pair"], suffixes=("", "_true"))
    n = len(m)
    assert n == 128 and set(m.pair) == {0, 1}
    for col, sd in (("excess_range_m", 8.0), ("range_rate_mps", 0.89), ("azimuth_deg", 9.0), ("elevation_deg", 9.0)):
        e = m[col] - m[f"{col}_true"]
        # sample std of n normals: within 4 standard errors sd / sqrt(2 n)
        assert abs(e.std(ddof=1) - sd) < 4 * sd / np.sqrt(2 * n) and abs(e.mean()) < 4 * sd / np.sqrt(n)
    none = analytic_detections(truth, pairs, rng_for(1, "harness", "noise"), 8.0, 0.89, 9.0, None)
    assert none.elevation_deg.isna().all() and np.allclose(none.excess_range_m, det.excess_range_m)


def test_altitude_initiator_starts_at_the_stated_altitude():
    from isac_cli.config import TrackerConfig

    tc = TrackerConfig(kind="3d")
    m = BistaticModel(P_GNB, P_UE, 3, 55.0, True)
    z = m.hx(np.array([27.0, -20.0, 0.0, 2.0, 55.0, 0.0]))
    R = np.diag([64.0, 0.89**2, np.radians(9) ** 2, np.radians(9) ** 2])
    x0, P0 = AltitudeInitiator(R, 3, 40.0, 20.0, 3.0).initiate(z, m)
    assert x0[4] == pytest.approx(40.0) and np.sqrt(P0[4, 4]) > 15.0  # the altitude's 20 m std, propagated
    p = BistaticModel(P_GNB, P_UE, 3, 55.0, False).invert(z[:3], 40.0)
    assert np.allclose(x0[[0, 1, 4]], p) and tc.init_height_m is None


def test_harness_two_pairs_pin_the_height_one_pair_does_not(flat_scene):
    """Near-noiseless analytic detections (1e-3 of the filter's stds), tracks started 15 m low:
    with two pairs the height converges onto the truth, with one pair it stays where it started
    (unobservable: no information pulls it)."""
    out = {}
    for name, ues in (("one", [dict(name="ue1", position_m=[55.0, 0.0, 1.5])]),
                      ("two", [dict(name="ue1", position_m=[55.0, 0.0, 1.5]),
                               dict(name="ue2", position_m=list(UE2), comb_offset=1)])):
        cfg = run_config(ues=ues, tracker={"kind": "3d"})
        truth = harness_truth(cfg, flat_scene)
        pairs = [(P_GNB, np.array(u["position_m"])) for u in ues]
        det = analytic_detections(truth, pairs, rng_for(2, "harness", "noise"), 8e-3, 8.9e-4, 9e-3, None)
        st = closest_states(truth, run_tracker(cfg.tracker, pairs, det, truth.drop_duplicates("cpi")[["cpi", "t_s"]],
                                               40.0))
        out[name] = st.dz.to_numpy()
    # started 15 m low; the second pair's report already updates the new track in its first CPI
    assert out["one"][0] == pytest.approx(-15.0, abs=0.5) and -15.0 < out["two"][0] < 0.0
    assert abs(out["two"][-1]) < 0.5 and abs(out["one"][-1]) > 5.0


def test_manifests_geometry():
    ms = load_campaign(ROOT / "campaigns" / "multistatic.yaml")
    fus = load_campaign(ROOT / "campaigns" / "fusion.yaml")
    cfg = ms.configs["ula_2ue"]
    truth = harness_truth(cfg, ms.scene)
    lo, hi = cfg.sensing.range_gate_m
    assert truth.excess_range_m.between(lo, hi).all()  # the gate admits UE2's echo on the whole transit
    assert truth[truth.pair == 1].excess_range_m.min() > 85.0  # ... which the canonical gate would not
    assert len({u.comb_offset for u in cfg.ues}) == 2
    weak = harness_truth(fus.configs["two_pair_colinear"], fus.scene)
    assert weak.excess_range_m.max() < 85.0  # the near-colinear UE2 is gate-compatible
    assert len(fus.header.seeds) == 30 and fus.header.seeds[0] not in ms.header.seeds
    assert all(fus.configs[c].tracker.init_height_m == 40.0 for c in fus.configs)


def test_sweep_gates_are_the_stated_rule():
    """Every placement-sweep cell's gate is ceil((max UE2 excess range over the transit + 5 m) / 10 m)
    * 10 m, at least 85 m, and each UE2 placement is run with both arrays."""
    sw = load_campaign(ROOT / "campaigns" / "placement_sweep.yaml")
    cells = {}
    for name, cfg in sw.configs.items():
        ue2 = np.array(cfg.ues[1].position_m)
        tr = cfg.targets[0].trajectory  # the whole straight transit, both ends included
        path = np.array(tr.start_m) + np.linspace(0, 1, 2001)[:, None] * (np.array(tr.end_m) - np.array(tr.start_m))
        top = excess_range(path, P_GNB, ue2).max()
        assert cfg.sensing.range_gate_m[1] == max(85.0, np.ceil((top + 5.0) / 10.0) * 10.0), name
        assert cfg.sensing.max_detections == 1 and cfg.ues[0].position_m == (55.0, 0.0, 1.5)
        cells.setdefault(tuple(ue2), set()).add(cfg.gnb.array.kind)
    assert len(cells) == 12 and all(k == {"ula", "upa"} for k in cells.values())
    assert len(sw.header.seeds) >= 10


def test_ground_echo_arrives_from_the_image_direction(flat_scene):
    """The ground-reflected copy on the gNB leg, alone: its separable angles are the image's
    (elevation -atan((z_T + z_G - 2 z_g) / rho)), its delay the unfolded path's."""
    from isac_cli.channel.emulator import ChannelEmulator
    from isac_cli.phy.aoa import dual_phase_ramp_upa
    from isac_cli.families.upa.harness import ground_echo_channel, harness_scenario

    cfg = _short(gnb={"array": {"kind": "upa", "num_rows": 2, "num_cols": 4}})
    em = ChannelEmulator(harness_scenario(cfg, num_static_taps=0), flat_scene)
    h = ground_echo_channel(em, 0, 0, "te")  # [rx, tx, occ, tone]
    t = em.occasion_times(0)
    pos, _ = em.trajectories[0].state(t)
    # one occasion, the tone at the carrier: the element phases are the image path's carrier term
    k0 = int(np.argmin(np.abs(em.pairs[0].tone_hz)))  # the tone at the carrier: no tone-offset term
    az, el = dual_phase_ramp_upa(h[:, 0, 0, k0], 2, 4)
    d = pos[0] - P_GNB
    assert np.degrees(el) == pytest.approx(-np.degrees(np.arctan2(pos[0, 2] + P_GNB[2], np.hypot(d[0], d[1]))), abs=0.05)
    assert np.degrees(az) == pytest.approx(np.degrees(np.arctan2(d[1], d[0])), abs=0.05)
    direct = em.true_channel(0)[0]
    # the known answer: |Gamma_TE| at the specular incidence times the gNB leg's spreading ratio
    # d_direct / d_image (the UE leg is common), Gamma_TE = (cos - sqrt(eps - sin^2)) / (cos + sqrt(eps - sin^2))
    from isac_cli.channel.materials import complex_permittivity

    g, zg = em.rx.centre_m, flat_scene.ground.z_m
    g_img = np.array([g[0], g[1], 2 * zg - g[2]])
    d_dir, d_img = np.linalg.norm(pos[0] - g), np.linalg.norm(pos[0] - g_img)
    cos_i = (pos[0, 2] + g[2] - 2 * zg) / d_img
    root = np.sqrt(complex_permittivity(flat_scene.ground.material, em.carrier_hz) - (1 - cos_i**2))
    gamma_te = abs((cos_i - root) / (cos_i + root))
    assert np.abs(h).mean() / np.abs(direct).mean() == pytest.approx(gamma_te * d_dir / d_img, rel=0.01)


def test_rescale_elevation_is_a_mis_stated_row_spacing():
    from isac_cli.families.upa.harness import rescale_elevation

    az, el = np.array([-20.0, 5.0, 18.0]), np.array([22.0, 23.0, 30.0])
    a1, e1 = rescale_elevation(az, el, 1.0)
    assert np.allclose(a1, az) and np.allclose(e1, el)
    a2, e2 = rescale_elevation(az, el, 0.9)
    assert np.allclose(np.sin(np.radians(e2)), 0.9 * np.sin(np.radians(el)))
    u_y = np.sin(np.radians(az)) * np.cos(np.radians(el))
    assert np.allclose(np.sin(np.radians(a2)) * np.cos(np.radians(e2)), u_y)  # the column ramp is unchanged


def test_snapshot_fixes_of_noiseless_detections_recover_the_height(flat_scene):
    from isac_cli.families.multistatic.metrics import snapshot_fix_errors

    cfg = run_config(ues=[dict(name="ue1", position_m=[55.0, 0.0, 1.5]),
                          dict(name="ue2", position_m=list(UE2), comb_offset=1)])
    truth = harness_truth(cfg, flat_scene)
    pairs = [(P_GNB, P_UE), (P_GNB, UE2)]
    det = analytic_detections(truth, pairs, rng_for(1, "harness", "noise"), 0.0, 0.0, 0.0, None)
    # one pair only at three CPIs (no fix there), and the rows out of order
    lone = det.cpi.unique()[[3, 10, 40]]
    det = det[~((det.pair == 1) & det.cpi.isin(lone))].sample(frac=1.0, random_state=0)
    e = snapshot_fix_errors(truth, det, pairs)
    assert len(e) == det.cpi.nunique() - 3
    assert np.max(np.abs(e)) < 1e-6

"""Tracker beyond the paper's (issue 14 part 3): cone-angle bearing model, JPDA / PDA, spawn
suppression, fragment stitching, identity metrics (IDF1, CLEAR-MOT switches)."""

import numpy as np
import pandas as pd
import pytest
from scipy.stats import chi2

from isac_cli.config import TrackerConfig
from isac_cli.metrics.identity import (candidates_by_distance, clear_mot, identity_metrics, idf1, track_lives)
from isac_cli.plugins import RunData, compute_family
from isac_cli.tracking.associator import GatedHungarianAssociator
from isac_cli.tracking.ekf import BistaticEKF
from isac_cli.tracking.jpda import JPDAAssociator, PDAUpdater, gate_volume
from isac_cli.tracking.manager import TrackManager
from isac_cli.tracking.models import BistaticModel
from isac_cli.tracking.stitching import StitchingTrackManager
from isac_cli.tracking.synthetic import Regime, regime_detections, transit, truth_table
from isac_cli.tracking.types import TRACK_COLUMNS, PairMeasurements, Track
from isac_cli.tracking.updater import BistaticEKFUpdater
from isac_cli.tracking.xapp import Tracker, track_detections
from conftest import P_GNB, P_UE, mot_scenario, run_config

PAIR = (P_GNB, P_UE)
POS, VEL, T = transit([27.0, -40.0, 55.0], [27.0, 42.0, 55.0], 2.0, 0.64)
CPIS = pd.DataFrame({"cpi": np.arange(len(T)), "t_s": T})
TRUTH = truth_table(POS, VEL, T, PAIR)
# the tracker beyond the paper's (campaigns/tracker_testbed.yaml, configuration "plus")
PLUS = dict(id_policy="unique", azimuth_model="cone", associator="jpda", spawn_suppression=True, merge=True,
            stitching={"enabled": True})


def _track(det, **cfg):
    return track_detections(TrackerConfig(**cfg), [PAIR], False, det, CPIS)["tracks"]


# ---------------------------------------------------------------- cone-angle bearing model

def test_cone_model_is_the_ula_cone_angle_and_its_jacobian_is_right():
    rng = np.random.default_rng(0)
    for dim in (2, 3):
        m = BistaticModel(P_GNB, P_UE, dim, 55.0, False, "cone")
        for _ in range(6):
            x = np.array([27, -30, 0.3, 2.0] + ([50.0, 0.2] if dim == 3 else [])) + rng.normal(0, 8, 2 * dim)
            p = np.array([x[0], x[1], 55.0 if dim == 2 else x[4]])
            d = p - P_GNB
            az, el = np.arctan2(d[1], d[0]), np.arctan2(d[2], np.hypot(d[0], d[1]))
            assert m.hx(x)[2] == pytest.approx(np.arcsin(np.sin(az) * np.cos(el)), abs=1e-12)
            # closed form against central differences of h itself (own step, not the model's helper)
            J = m.jacobian_analytic(x)
            for i in range(len(x)):
                e = np.zeros(len(x))
                e[i] = 1e-5
                fd = (m.hx(x + e) - m.hx(x - e)) / 2e-5
                assert np.allclose(J[:, i], fd, rtol=1e-6, atol=1e-9)
            # the cone row differs from the azimuth row (at 22-40 deg elevation by far more than the tolerance)
            Ja = BistaticModel(P_GNB, P_UE, dim, 55.0, False, "azimuth").jacobian_analytic(x)
            assert np.abs(J[2, :2] - Ja[2, :2]).max() > 1e-4


def test_cone_inversion_recovers_the_point_at_the_prior_height():
    m = BistaticModel(P_GNB, P_UE, 2, 55.0, False, "cone")
    for y in (-40.0, -10.0, 0.0, 25.0, 42.0):
        z = m.hx(np.array([27.0, y, 0.0, 2.0]))
        assert np.allclose(m.invert(z), [27.0, y, 55.0], atol=1e-6)
    # the azimuth model's inversion of the same cone angle lands elsewhere (the bias the model removes)
    z = m.hx(np.array([27.0, 40.0, 0.0, 2.0]))
    off = BistaticModel(P_GNB, P_UE, 2, 55.0, False, "azimuth").invert(z)
    assert off[0] - 27.0 > 2.0


def _end_bias(model, seed=1):
    det = regime_detections(POS, VEL, T, PAIR, Regime(sigma_range_m=0.0, sigma_range_rate_mps=0.0,
                                                      sigma_azimuth_deg=0.0, cone=True), np.random.default_rng(seed))
    tr = _track(det, azimuth_model=model, id_policy="unique")
    assert tr.track.nunique() == 1
    dx = tr.x_m.to_numpy() - POS[tr.cpi, 0]
    y = POS[tr.cpi, 1]
    return dx[np.abs(y) >= 30].mean(), dx[np.abs(y) <= 10].mean(), np.sqrt(np.mean(dx**2))


def test_cone_model_removes_the_outward_dx_bias_at_the_transit_ends():
    """55 m transit seen by a ULA (cone-angle bearings, no noise): the atan2 model reads the
    cone angle's |az| underestimate as a bearing towards broadside, i.e. outward along the
    bistatic ellipse at both ends; the cone model does not."""
    ends_a, mid_a, rms_a = _end_bias("azimuth")
    ends_c, mid_c, rms_c = _end_bias("cone")
    # the known answer: the static offset of the cone angle read as an azimuth, i.e. the azimuth
    # model's inversion of each noise-free cone measurement minus the truth, averaged over the
    # same end CPIs; the filter's own lag is common to both models and cancels in the difference
    cone, azim = (BistaticModel(P_GNB, P_UE, 2, 55.0, False, k) for k in ("cone", "azimuth"))
    ends = np.abs(POS[:, 1]) >= 30
    static = np.mean([azim.invert(cone.hx(np.r_[p[:2], v[:2]]))[0] - p[0] for p, v in zip(POS[ends], VEL[ends])])
    assert static > 2.0                                       # outward: ~3.2 m at this geometry
    assert ends_a - ends_c == pytest.approx(static, abs=0.3)  # 3.16 m tracked against 3.24 m static
    assert abs(mid_a) < 0.3 and abs(mid_c) < 0.3  # broadside: cone angle ~ azimuth
    assert rms_c < 0.5 * rms_a  # the cone model removes most of the whole-transit dx error


def test_cone_model_refuses_elevation_reports():
    with pytest.raises(ValueError, match="cone"):
        Tracker(TrackerConfig(kind="3d", azimuth_model="cone"), [PAIR], has_elevation=True)


# ---------------------------------------------------------------- JPDA / PDA

def _meas(model, zs, snr=30.0):
    z = np.array(zs, float)
    return PairMeasurements(0, model, z, np.full(len(z), snr), np.arange(len(z)))


def _R():
    return np.diag([8.0**2, 0.89**2, np.radians(9.0) ** 2])


def _tr(tid, x, P=np.diag([25.0, 25.0, 1.0, 1.0])):
    return Track(tid, BistaticEKF(np.array(x, float), P, 0.5, 2), 0)


def test_jpda_single_track_probabilities_are_the_pda_closed_form():
    m = BistaticModel(P_GNB, P_UE, 2, 55.0, False)
    tr = _tr(0, [27.0, -20.0, 0.0, 2.0])
    z0 = m.hx(tr.ekf.x)
    meas = _meas(m, [z0 + [3.0, 0.2, 0.02], z0 + [-6.0, -0.5, -0.05], z0 + [300.0, 0, 0]])
    R, pd_, gate = _R(), 0.9, 16.0
    h = JPDAAssociator(gate, pd_).hypotheses([tr], meas, R)[0]
    assert list(h.detections) == [0, 1]  # the third is outside the gate
    H = m.jacobian_numeric(tr.ekf.x)
    S = H @ tr.ekf.P @ H.T + R
    d2 = [float(y @ np.linalg.solve(S, y)) for y in (meas.z[0] - z0, meas.z[1] - z0)]
    lam = 2 / gate_volume(S, gate)  # non-parametric: gated detections over the gate volume
    L = [pd_ * np.exp(-v / 2) / np.sqrt(np.linalg.det(2 * np.pi * S)) / lam for v in d2]
    b = 1 - pd_ * chi2.cdf(gate, 3)
    assert np.allclose(h.weights, np.array(L) / (b + sum(L)), rtol=1e-10)
    assert h.miss == pytest.approx(b / (b + sum(L)), rel=1e-10)
    assert h.weights.sum() + h.miss == pytest.approx(1.0)


def test_jpda_joint_events_share_one_detection_between_two_tracks():
    m = BistaticModel(P_GNB, P_UE, 2, 55.0, False)
    a, b = _tr(0, [27.0, -20.0, 0.0, 2.0]), _tr(1, [27.0, -14.0, 0.0, 2.0])
    z = m.hx(np.array([27.0, -18.0, 0.0, 2.0]))
    lam, pd_, R = 1e-3, 0.9, _R()
    ha, hb = JPDAAssociator(16.0, pd_, lam).hypotheses([a, b], _meas(m, [z]), R)
    La, Lb = [pd_ * np.exp(-h.d2[0] / 2) / np.sqrt(np.linalg.det(2 * np.pi * h.S)) / lam for h in (ha, hb)]
    q = 1 - pd_ * chi2.cdf(16.0, 3)
    tot = q * q + La * q + Lb * q  # events: neither, a takes it, b takes it
    assert ha.weights[0] == pytest.approx(La * q / tot, rel=1e-10)
    assert hb.weights[0] == pytest.approx(Lb * q / tot, rel=1e-10)
    assert ha.miss == pytest.approx((q * q + Lb * q) / tot, rel=1e-10)
    # the detection is a's, b's or clutter: the three probabilities add up to one
    assert ha.weights[0] + hb.weights[0] + q * q / tot == pytest.approx(1.0, rel=1e-12)
    assert (ha.weights[0] > hb.weights[0]) == (La > Lb)


def test_pda_update_with_one_certain_detection_is_the_ekf_update():
    m = BistaticModel(P_GNB, P_UE, 2, 55.0, False)
    a, b = _tr(0, [27.0, -20.0, 0.3, 2.0]), _tr(0, [27.0, -20.0, 0.3, 2.0])
    R = _R()
    meas = _meas(m, [m.hx(np.array([28.0, -19.0, 0.0, 2.0])) + [1.0, 0.1, 0.01]])
    h = JPDAAssociator(16.0, 0.9).hypotheses([a], meas, R)[0]
    h.weights, h.miss = np.array([1.0]), 0.0
    PDAUpdater().update_hypotheses(a, meas, h, R, 1.0)
    BistaticEKFUpdater().update(b, meas, 0, R, 1.0)
    assert np.allclose(a.ekf.x, b.ekf.x, atol=1e-10) and np.allclose(a.ekf.P, b.ekf.P, atol=1e-8)
    assert a.nis == pytest.approx(b.nis, rel=1e-9) and a.detection == b.detection == 0


def test_pda_update_spreads_the_covariance_with_the_association_uncertainty():
    m = BistaticModel(P_GNB, P_UE, 2, 55.0, False)
    R = _R()
    z0 = m.hx(np.array([27.0, -20.0, 0.0, 2.0]))
    meas = _meas(m, [z0 + [4.0, 0.3, 0.0], z0 - [4.0, 0.3, 0.0]])
    a = _tr(0, [27.0, -20.0, 0.0, 2.0])
    h = JPDAAssociator(16.0, 0.9).hypotheses([a], meas, R)[0]
    P0 = a.ekf.P.copy()
    K = P0 @ h.H.T @ np.linalg.inv(h.S)
    PDAUpdater().update_hypotheses(a, meas, h, R, 1.0)
    nu = h.weights @ h.innovations
    I_KH = np.eye(4) - K @ h.H
    Pc = I_KH @ P0 @ I_KH.T + K @ R @ K.T
    spread = sum(w * np.outer(v, v) for w, v in zip(h.weights, h.innovations)) - np.outer(nu, nu)
    assert np.allclose(a.ekf.P, h.miss * P0 + (1 - h.miss) * Pc + K @ spread @ K.T, atol=1e-9)
    # two symmetric returns: the combined innovation nearly cancels, the spread term is positive
    assert np.trace(K @ spread @ K.T) > 0.1 and np.trace(a.ekf.P) > np.trace(Pc)


def _duplicates(seed=3, p=0.5):
    return regime_detections(POS, VEL, T, PAIR, Regime(duplicate_probability=p, range_cpi_sigma_m=1.0),
                             np.random.default_rng(seed))


def test_jpda_absorbs_a_multi_detection_cpi_without_respawning():
    det = _duplicates()
    assert (det.groupby("cpi").size() == 2).mean() > 0.35  # the regime: many two-return CPIs
    hung = _track(det, id_policy="unique")
    jpda = _track(det, id_policy="unique", associator="jpda")
    # 1-of-1 with one detection per track: the second return starts a parallel track that
    # lives on the duplicates
    assert hung.track.nunique() >= 2 and (hung[hung.status == "confirmed"].groupby("cpi").size() == 2).sum() > 10
    assert jpda.track.nunique() == 1
    # the second returns were used, not ignored: without them the JPDA state is not the same
    alone = _track(det[det["rank"] == 0], id_policy="unique", associator="jpda")
    assert len(jpda) == len(alone) == len(CPIS)
    assert np.abs(jpda.x_m.to_numpy() - alone.x_m.to_numpy()).max() > 0.5  # [m]


def test_spawn_suppression_gates_new_tracks_on_the_predicted_track():
    det = _duplicates()
    supp = _track(det, id_policy="unique", spawn_suppression=True)
    assert supp.track.nunique() == 1
    # a return far outside every gate still starts a track
    far = det[det.cpi == 30].iloc[[0]].assign(rank=int(det[det.cpi == 30]["rank"].max()) + 1,
                                             excess_range_m=80.0, azimuth_deg=-40.0, range_rate_mps=0.0)
    more = pd.concat([det, far]).sort_values(["cpi", "rank"]).reset_index(drop=True)
    assert _track(more, id_policy="unique", spawn_suppression=True).track.nunique() == 2


def test_default_configuration_selects_the_papers_components():
    tr = Tracker(TrackerConfig(), [PAIR], False)
    assert type(tr.associator) is GatedHungarianAssociator and type(tr.updater) is BistaticEKFUpdater
    assert type(tr.manager) is TrackManager and tr.spawn_suppressor is None
    plus = Tracker(TrackerConfig(**PLUS), [PAIR], False)
    assert isinstance(plus.associator, JPDAAssociator) and isinstance(plus.updater, PDAUpdater)
    assert isinstance(plus.manager, StitchingTrackManager) and plus.spawn_suppressor is not None


# ---------------------------------------------------------------- stitching

def _gap(lo=20, hi=31, seed=4):
    det = regime_detections(POS, VEL, T, PAIR, Regime(), np.random.default_rng(seed))
    return det[(det.cpi < lo) | (det.cpi >= hi)]  # 11 CPIs (7 s) without detections: past the coast limit


# measurement noise near the emulated receiver's (the paper's 8 m / 9 deg make every gate wide)
TIGHT = dict(id_policy="unique", sigma_range_m=2.0, sigma_range_rate_mps=0.3, sigma_azimuth_deg=2.0)


def test_stitching_continues_the_identity_across_a_gap_past_the_coast_limit():
    det = _gap()
    plain = _track(det, **TIGHT)
    assert plain.track.nunique() == 2
    st = _track(det, stitching={"enabled": True}, **TIGHT)
    assert st.track.nunique() == 1
    # the re-confirmed fragment inherits the old track's velocity (fusion), a fresh one has none
    first_plain = plain[(plain.cpi == 31) & (plain.track == plain.track.max())].iloc[0]
    first_st = st[st.cpi == 31].iloc[0]
    assert first_plain.vy_mps == 0.0 and abs(first_st.vy_mps - 2.0) < 0.6


def test_stitching_rejects_a_fragment_elsewhere_and_needs_unique_ids():
    det = _gap()
    late = det.cpi >= 31
    det.loc[late, "azimuth_deg"] = det.loc[late, "azimuth_deg"] - 20.0  # a different target after the gap
    assert _track(det, stitching={"enabled": True}, **TIGHT).track.nunique() == 2
    with pytest.raises(ValueError, match="unique"):
        TrackerConfig(stitching={"enabled": True})


# ---------------------------------------------------------------- identity metrics

def _objects(n=10):
    return pd.DataFrame({"cpi": np.arange(n), "target": "a", "x_m": 0.0, "y_m": np.arange(n, dtype=float)})


def test_idf1_and_switches_of_a_hand_computed_case():
    """One target over 10 CPIs; hypothesis 1 holds CPIs 0-4 but misses CPI 3, hypothesis 2
    CPIs 5-9. IDTP = 5 (target <-> 2), IDFN = 10 - 5, IDFP = 9 - 5: IDF1 = 10 / 19; one switch."""
    o = _objects()
    h = pd.DataFrame({"cpi": [0, 1, 2, 4, 5, 6, 7, 8, 9], "identity": [1, 1, 1, 1, 2, 2, 2, 2, 2]})
    h = h.assign(x_m=0.5, y_m=h.cpi.astype(float))
    cand = candidates_by_distance(o, h, 2.0)
    r = idf1(o, h, cand)
    assert (r["idtp"], r["idfp"], r["idfn"]) == (5, 4, 5) and r["idf1"] == pytest.approx(10 / 19)
    m = clear_mot(o, cand)
    assert int(m.switch.sum()) == 1 and m.identity.isna().sum() == 1 and m[m.switch].cpi.tolist() == [5]
    # relabelling the hypotheses changes nothing
    h2 = h.assign(identity=h.identity.map({1: "zz", 2: "aa"}))
    c2 = candidates_by_distance(o, h2, 2.0)
    assert idf1(o, h2, c2) == r and int(clear_mot(o, c2).switch.sum()) == 1


def test_clear_mot_keeps_an_established_match_over_a_closer_newcomer():
    o = _objects(4)
    h = pd.DataFrame({"cpi": [0, 1, 2, 3, 2, 3], "identity": [7, 7, 7, 7, 8, 8],
                      "x_m": [1.0, 1.0, 1.5, 1.5, 0.1, 0.1]}).assign(y_m=lambda d: d.cpi.astype(float))
    m = clear_mot(o, candidates_by_distance(o, h, 2.0))
    assert m.identity.tolist() == [7, 7, 7, 7] and not m.switch.any()


def test_identity_metrics_agree_with_motmetrics():
    mm = pytest.importorskip("motmetrics")
    rng = np.random.default_rng(0)
    for _ in range(20):
        o, h = mot_scenario(rng, num_targets=2, frames=25, spacing_m=10.0, sigma_m=5.0, new_identity_p=0.12)
        acc = mm.MOTAccumulator(auto_id=False)
        for f in range(25):
            og, hg = o[o.cpi == f], h[h.cpi == f]
            d = np.hypot(og.x_m.to_numpy()[:, None] - hg.x_m.to_numpy()[None], og.y_m.to_numpy()[:, None] -
                         hg.y_m.to_numpy()[None])
            d[d > 9.0] = np.nan
            acc.update(og.target.to_numpy(), hg.identity.to_numpy(), d, frameid=f)
        ref = mm.metrics.create().compute(acc, metrics=["idf1", "idtp", "num_switches"], name="x")
        cand = candidates_by_distance(o, h, 9.0)
        assert int(clear_mot(o, cand).switch.sum()) == int(ref.num_switches.iloc[0])
        r = idf1(o, h, cand)
        assert r["idtp"] == ref.idtp.iloc[0] and r["idf1"] == pytest.approx(float(ref.idf1.iloc[0]), abs=1e-12)


def _rows(cpis, tid, status="confirmed"):
    return [dict(zip(TRACK_COLUMNS, [c, 0.64 * c, tid, status, 27.0, -40.0 + 1.28 * c, 55.0, 0.0, 2.0, 0.0, 1.0,
                                     0.0, 1.0, [], 0.1, 0, 0, False])) for c in cpis]


def test_a_reused_pool_slot_is_a_new_identity():
    tr = pd.DataFrame(_rows(range(0, 10), 0) + _rows(range(11, 20), 0), columns=TRACK_COLUMNS)
    assert track_lives(tr, "pool").identity.nunique() == 2
    assert track_lives(tr, "unique").identity.nunique() == 1


def test_identity_family_matches_in_measurement_space_and_registers():
    """A -8 m range bias puts the 2-D track ~20 m off in x: a position gate would call the
    target lost, the continuity rule (on-target detections) keeps it."""
    det = regime_detections(POS, VEL, T, PAIR, Regime(range_bias_m=-8.0), np.random.default_rng(2))
    tr = _track(det)
    assert np.abs(tr.x_m.to_numpy() - POS[tr.cpi, 0]).mean() > 15.0
    per, pooled, _ = identity_metrics(TRUTH, det, tr, "pool")
    assert per["uav1"]["matched_pct"] == 100.0 and per["uav1"]["target_identities"] == 1.0
    assert pooled["idf1"] == pytest.approx(1.0)
    by_dist, _, _ = identity_metrics(TRUTH, det, tr, "pool", max_distance_m=10.0)
    assert by_dist["uav1"]["matched_pct"] < 30.0
    cfg = run_config()
    run = RunData({}, cfg, {"truth": lambda: TRUTH, "detections": lambda: det, "tracks": lambda: tr})
    rows = {r["metric"]: r["value"] for r in compute_family("identity", run).rows if r["target"] == "*"}
    assert rows["idf1"] == pytest.approx(1.0) and rows["target_identities"] == 1.0


# ---------------------------------------------------------------- the regime

def test_plus_tracker_holds_one_identity_where_the_baseline_fragments():
    """Synthetic testbed-like regime (30 % two-return CPIs, 0.3 clutter detections per CPI,
    10 % dropped CPIs, 2.3 m per-CPI range error), 6 seeds, same detections for both."""
    reg = Regime(range_cpi_sigma_m=2.3, drop_probability=0.1, duplicate_probability=0.3, clutter_rate=0.3,
                 sigma_azimuth_deg=0.5)
    base_ids, plus_ids, base_dx, plus_dx = [], [], [], []
    for seed in range(6):
        det = regime_detections(POS, VEL, T, PAIR, reg, np.random.default_rng(seed))
        for cfg, ids, dx in (({}, base_ids, base_dx), (PLUS, plus_ids, plus_dx)):
            c = TrackerConfig(**cfg)
            tr = track_detections(c, [PAIR], False, det, CPIS)["tracks"]
            per, _, _ = identity_metrics(TRUTH, det, tr, c.id_policy)
            ids.append(per["uav1"]["target_identities"])
            m = tr[(tr.status == "confirmed") & (tr.detection >= 0)]
            dx.append(np.sqrt(np.mean((m.groupby("cpi").x_m.first() - POS[m.groupby("cpi").x_m.first().index, 0]) ** 2)))
    assert np.mean(base_ids) > 1.5 and np.mean(plus_ids) <= 1.2
    assert np.mean(plus_dx) < np.mean(base_dx)


def test_tracker_testbed_campaign_pairs_the_trackers_on_the_same_detections():
    from conftest import ROOT
    from isac_cli.campaign.manifest import load_campaign
    from isac_cli.campaign.stages import stage_keys

    camp = load_campaign(ROOT / "campaigns" / "tracker_testbed.yaml")
    assert len(camp.header.seeds) >= 20 and "identity" in camp.configs["plus"].metrics.families
    keys = {c: stage_keys(cfg, camp.scene, 1001) for c, cfg in camp.configs.items()}
    testbed = [c for c, cfg in camp.configs.items() if cfg.impairments.profile == "testbed"]
    assert {"baseline", "plus"} <= set(testbed)
    # one sensing stage per profile: every tracker of a profile reads the same detections
    assert len({keys[c]["sensing"] for c in testbed}) == 1
    assert keys["baseline_ideal"]["sensing"] != keys["baseline"]["sensing"]
    assert len({keys[c]["tracking"] for c in testbed}) == len(testbed)
    assert camp.configs["baseline"].tracker == TrackerConfig(**camp.raw["tracker"])  # the paper's, as flat_los states it
    plus = camp.configs["plus"].tracker
    assert (plus.associator, plus.azimuth_model, plus.stitching.enabled) == ("jpda", "cone", True)


def test_jpda_map_initiation_gives_a_second_target_inside_a_gate_its_own_track():
    """A second UAV appears at CPI 20 inside the first one's gate (12 m further in x, the same
    heading): under jpda.initiation: absorb its detections only update the first track; under
    map the most probable joint event leaves them unassigned, so they start a track that then
    follows the second UAV (and the first track keeps the first)."""
    pos_b, vel_b, _ = transit([39.0, -40.0, 55.0], [39.0, 42.0, 55.0], 2.0, 0.64)
    a = regime_detections(POS, VEL, T, PAIR, Regime(), np.random.default_rng(5))
    b = regime_detections(pos_b, vel_b, T, PAIR, Regime(), np.random.default_rng(6))
    b = b[b.cpi >= 20]
    det = pd.concat([a, b.assign(rank=b["rank"] + 1)]).sort_values(["cpi", "rank"]).reset_index(drop=True)
    # the newcomer is inside the first track's gate when it appears
    absorb = _track(det, id_policy="unique", associator="jpda")
    mapped = _track(det, id_policy="unique", associator="jpda", jpda={"initiation": "map"})
    assert absorb.track.nunique() == 1
    assert mapped.track.nunique() == 2
    # the newcomer's track starts where it appears (not before), the first track spans the transit
    first = mapped.groupby("track").cpi.min().sort_values()
    assert first.iloc[0] == 0 and first.iloc[1] == 20
    conf = mapped[(mapped.status == "confirmed") & (mapped.cpi >= 20)]
    assert (conf.groupby("cpi").track.nunique() == 2).mean() > 0.9  # two UAVs, two tracks
    # JPDA's known coalescence: both tracks take both detections softly, so with the targets
    # 12 m apart (inside one gate) the two tracks settle between them, not one on each
    x = conf[conf.cpi >= 40].groupby("track").x_m.mean()
    assert ((x > 27.0) & (x < 39.0)).all()

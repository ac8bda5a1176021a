from dataclasses import astuple

import numpy as np
import pandas as pd
import pytest
from scipy.stats import chi2

from isac_cli.phy.pipeline import detections_frame
from isac_cli.phy.sm_sens import Detection, DetectionReport, ReportLimits, decode, encode
from isac_cli.tracking.associator import NO_ASSOCIATION_COST, GatedHungarianAssociator, StrongestInCellClusterer
from isac_cli.tracking.bridging import TimeDrivenBridger
from isac_cli.tracking.deleter import CoastLimitDeleter, FailedConfirmationDeleter
from isac_cli.tracking.ekf import BistaticEKF, ConstantVelocityPredictor, cv_process_noise, cv_transition
from isac_cli.tracking.synthetic import cv_truth, measurements_from_truth
from isac_cli.tracking.initiator import MeasurementInversionInitiator
from isac_cli.tracking.manager import MahalanobisMerger, MofNConfirmer, PoolIdPolicy, TrackManager, UniqueIdPolicy
from isac_cli.tracking.models import BistaticModel
from isac_cli.tracking.types import PairMeasurements, Track
from isac_cli.tracking.updater import BistaticEKFUpdater
from isac_cli.tracking.xapp import Tracker, TrackerConfig, reports_from_detections, track_detections
from conftest import P_GNB, P_UE

DT = 0.64
UE2 = np.array([-20.0, 60.0, 1.5])


def test_jacobians_agree():
    rng = np.random.default_rng(0)
    for dim, el in ((2, False), (3, False), (3, True)):
        m = BistaticModel(P_GNB, P_UE, dim, 55.0, el)
        for _ in range(5):
            x = np.array([27, -30, 0.3, 2.0] + ([50.0, 0.2] if dim == 3 else [])) + rng.normal(0, 3, 4 if dim == 2 else 6)
            assert np.allclose(m.jacobian_numeric(x), m.jacobian_analytic(x), rtol=1e-5, atol=1e-7)


def test_model_matches_geometry_and_inverts():
    m = BistaticModel(P_GNB, P_UE, 3, 55.0, True)
    x = np.array([27.0, -39.0, 0.0, 2.0, 55.0, 0.0])
    z = m.hx(x)
    assert z[0] - m.baseline_m == pytest.approx(59.716, abs=1e-3) and z[1] == pytest.approx(1.7455, abs=1e-4)
    assert np.allclose(m.invert(z), [27.0, -39.0, 55.0], atol=1e-9)
    m2 = BistaticModel(P_GNB, P_UE, 2, 55.0, False)
    assert np.allclose(m2.invert(z[:3]), [27.0, -39.0, 55.0], atol=1e-6)
    assert m.residual([0, 0, np.pi - 0.01, 0], np.array([0, 0, -np.pi + 0.01, 0]))[2] == pytest.approx(-0.02)


def test_ekf_update_equals_textbook():
    m = BistaticModel(P_GNB, P_UE, 2, 55.0, False)
    R = np.diag([64.0, 0.89**2, np.radians(9) ** 2])
    x0 = np.array([25.0, -35.0, 0.5, 1.5])
    P0 = np.diag([100.0, 80.0, 4.0, 4.0])
    f = BistaticEKF(x0, P0, 0.5, 2)
    f.predict(DT)
    z = m.hx(np.array([27.0, -38.0, 0.0, 2.0])) + np.array([2.0, 0.1, 0.02])
    f.update(z, m, R)
    # textbook, written out independently
    F, Q = cv_transition(DT, 2), cv_process_noise(DT, 0.5, 2)
    xp, Pp = F @ x0, F @ P0 @ F.T + Q
    H = m.jacobian_numeric(xp)
    S = H @ Pp @ H.T + R
    K = Pp @ H.T @ np.linalg.inv(S)
    y = z - m.hx(xp)
    x_ref = xp + K @ y
    P_ref = (np.eye(4) - K @ H) @ Pp
    assert np.allclose(f.x, x_ref, atol=1e-10, rtol=0)
    assert np.allclose(f.P, P_ref, atol=1e-8, rtol=1e-10)
    assert f.last_nis == pytest.approx(y @ np.linalg.solve(S, y), rel=1e-10)


@pytest.mark.parametrize("dim", [2, 3])
def test_nees_nis_consistent_when_model_is_right(dim):
    """100 Monte Carlo runs, truth and measurements drawn from the filter's own model.

    Bar-Shalom's test: at each step the 100-run average NEES (NIS) should lie in
    ``chi2_{0.025, 0.975}(N n) / N``; a consistent filter does so at ~95 % of steps, and we
    require 85 %. The pooled means must also be within 8 % of n (a mis-sized Q or R gives
    far more: sigma_a doubled in the truth alone moves the mean NEES by > 25 %).
    """
    rng = np.random.default_rng(42 + dim)
    n_x, n_z = (4, 3) if dim == 2 else (6, 4)
    runs, steps, burn = 100, 30, 5
    R = np.diag([4.0, 0.89**2, np.radians(2) ** 2] + ([np.radians(2) ** 2] if dim == 3 else []))
    P0 = np.diag([25.0, 25.0, 1.0, 1.0] + ([25.0, 1.0] if dim == 3 else []))
    nees, nis = np.zeros((runs, steps - burn)), np.zeros((runs, steps - burn))
    m = BistaticModel(P_GNB, P_UE, dim, 55.0, dim == 3)
    for r in range(runs):
        pos, vel = cv_truth([27.0, -30.0, 55.0], [0.0, 2.0, 0.0], steps, DT, 0.5, rng)
        if dim == 2:
            pos[:, 2], vel[:, 2] = 55.0, 0.0  # 2-D truth lives on the height prior
        xt = (lambda i: np.r_[pos[i, :2], vel[i, :2]]) if dim == 2 else \
            (lambda i: np.r_[pos[i, :2], vel[i, :2], pos[i, 2], vel[i, 2]])
        f = BistaticEKF(xt(0) + rng.multivariate_normal(np.zeros(n_x), P0), P0, 0.5, dim)
        for i in range(1, steps):
            f.predict(DT)
            v = f.update(m.hx(xt(i)) + rng.multivariate_normal(np.zeros(n_z), R), m, R)
            e = xt(i) - f.x
            if i >= burn:
                nis[r, i - burn] = v
                nees[r, i - burn] = e @ np.linalg.solve(f.P, e)
    for stat, n in ((nees, n_x), (nis, n_z)):
        lo, hi = chi2.ppf([0.025, 0.975], runs * n) / runs
        avg = stat.mean(axis=0)
        assert np.mean((avg > lo) & (avg < hi)) >= 0.85
        assert stat.mean() == pytest.approx(n, rel=0.08)


def _altitude_error(pairs, with_el, seed=3):
    rng = np.random.default_rng(seed)
    pos, vel = cv_truth([27.0, -35.0, 55.0], [0.0, 2.0, 0.0], 60, DT)
    t = np.arange(60) * DT
    det = measurements_from_truth(pos, vel, t, pairs, rng, 2.0, 0.1, 2.0, 1.0 if with_el else None)
    cfg = TrackerConfig(kind="3d", sigma_range_m=2.0, sigma_range_rate_mps=0.1, sigma_azimuth_deg=2.0,
                        sigma_elevation_deg=1.0, init_height_m=25.0, init_height_std_m=30.0, id_policy="unique")
    out = track_detections(cfg, pairs, with_el, det, pd.DataFrame({"cpi": np.arange(60), "t_s": t}))["tracks"]
    main = out[out.track == out.track.value_counts().idxmax()]
    return np.abs(main.z_m.to_numpy()[-10:] - 55.0).mean()


def test_3d_altitude_observability():
    one = [(P_GNB, P_UE)]
    two = [(P_GNB, P_UE), (P_GNB, UE2)]
    assert _altitude_error(one, with_el=True) < 3.0   # UPA elevation: converges from 25 m
    assert _altitude_error(two, with_el=False) < 5.0  # two pairs: geometry fixes altitude
    assert _altitude_error(one, with_el=False) > 10.0  # one pair, no elevation: not observable


def _run(det, n, cfg):
    return track_detections(cfg, [(P_GNB, P_UE)], False, det,
                            pd.DataFrame({"cpi": np.arange(n), "t_s": np.arange(n) * DT}))["tracks"]


def test_crossing_targets_keep_identities():
    rng = np.random.default_rng(5)
    n = 50
    pa, va = cv_truth([27.0, -30.0, 55.0], [0.0, 2.0, 0.0], n, DT)
    pb, vb = cv_truth([27.0, 30.0, 55.0], [0.0, -2.0, 0.0], n, DT)
    pos, vel = np.stack([pa, pb], 1), np.stack([va, vb], 1)
    det = measurements_from_truth(pos, vel, np.arange(n) * DT, [(P_GNB, P_UE)], rng, 1.0, 0.1, 2.0)
    tr = _run(det, n, TrackerConfig(sigma_range_m=2.0, sigma_range_rate_mps=0.3, sigma_azimuth_deg=3.0,
                                    id_policy="unique"))
    assert tr.track.nunique() == 2
    first, last = tr[tr.cpi == 0].sort_values("y_m"), tr[tr.cpi == n - 1].sort_values("y_m")
    # A starts south and ends north; its identifier must follow it
    assert first.track.iloc[0] == last.track.iloc[1] and first.track.iloc[1] == last.track.iloc[0]


def test_outlier_starts_no_confirmed_track_under_m_of_n():
    rng = np.random.default_rng(6)
    n = 20
    pos, vel = cv_truth([27.0, -20.0, 55.0], [0.0, 2.0, 0.0], n, DT)
    det = measurements_from_truth(pos, vel, np.arange(n) * DT, [(P_GNB, P_UE)], rng, 1.0, 0.1, 2.0)
    outlier = det.iloc[[10]].copy()
    outlier[["excess_range_m", "range_rate_mps", "azimuth_deg", "rank"]] = [75.0, -3.0, 40.0, 1]
    det = pd.concat([det, outlier]).sort_values(["cpi", "rank"]).reset_index(drop=True)
    base = dict(sigma_range_m=2.0, sigma_range_rate_mps=0.3, sigma_azimuth_deg=3.0, id_policy="unique")
    m_of_n = _run(det, n, TrackerConfig(confirm_m=2, confirm_n=3, **base))
    assert m_of_n[m_of_n.status != "tentative"].track.nunique() == 1
    one_of_one = _run(det, n, TrackerConfig(**base))
    assert one_of_one[one_of_one.status != "tentative"].track.nunique() == 2


def test_coast_bridging_reads_state_only():
    rng = np.random.default_rng(7)
    n = 40
    pos, vel = cv_truth([27.0, -25.0, 55.0], [0.0, 2.0, 0.0], n, DT)
    det = measurements_from_truth(pos, vel, np.arange(n) * DT, [(P_GNB, P_UE)], rng, 1.0, 0.1, 2.0)
    det = det[(det.cpi < 15) | (det.cpi > 27)]  # a 7.7 s detection gap
    base = dict(sigma_range_m=2.0, sigma_range_rate_mps=0.3, sigma_azimuth_deg=3.0, id_policy="unique")
    off = _run(det, n, TrackerConfig(**base))
    on = _run(det, n, TrackerConfig(bridging={"enabled": True}, **base))
    filt = on[~on.bridged].reset_index(drop=True)
    pd.testing.assert_frame_equal(filt, off.reset_index(drop=True), check_exact=True)
    br = on[on.bridged]
    assert len(br) > 0 and (br.status == "coasted").all()
    # one republication per second of radio time, within the 8 s horizon after the last update
    gap_cpis = set(range(15, 28))
    assert set(br.cpi) <= gap_cpis and len(br) == len({int(c * DT) for c in gap_cpis if (c * DT) - 14 * DT <= 8})


def test_intra_cpi_clustering_and_duplicate_merging():
    rng = np.random.default_rng(9)
    n = 12
    pos, vel = cv_truth([27.0, -20.0, 55.0], [0.0, 2.0, 0.0], n, DT)
    det = measurements_from_truth(pos, vel, np.arange(n) * DT, [(P_GNB, P_UE)], rng, 0.5, 0.05, 1.0)
    # a split return: a second detection of the same target 3 m / 0.1 m/s away, 6 dB weaker
    twin = det.copy()
    twin["rank"] = 1
    twin["excess_range_m"] += 3.0
    twin["range_rate_mps"] += 0.1
    twin["snr_db"] -= 6.0
    both = pd.concat([det, twin]).sort_values(["cpi", "rank"]).reset_index(drop=True)
    base = dict(sigma_range_m=2.0, sigma_range_rate_mps=0.3, sigma_azimuth_deg=3.0, id_policy="unique")
    plain = _run(both, n, TrackerConfig(**base))
    assert plain.track.nunique() == 2  # 1-of-1 spawns a duplicate from the split return
    clustered = _run(both, n, TrackerConfig(cluster=True, **base))
    assert clustered.track.nunique() == 1 and (clustered.detection.isin([0])).all()
    merged = _run(both, n, TrackerConfig(merge=True, merge_gate=9.0, **base))
    assert merged.groupby("cpi").track.nunique().iloc[2:].max() == 1


def test_id_pool_is_bounded_and_reuses_slots():
    rng = np.random.default_rng(10)
    n = 30
    pos, vel = cv_truth([27.0, -20.0, 55.0], [0.0, 2.0, 0.0], n, DT)
    det = measurements_from_truth(pos, vel, np.arange(n) * DT, [(P_GNB, P_UE)], rng, 0.5, 0.05, 1.0)
    # clutter bursts at varying positions: many short-lived tracks
    clutter = det[det.cpi % 3 == 0].copy()
    clutter["rank"] = 1
    clutter["excess_range_m"] = 20.0 + (clutter.cpi % 7) * 9.0
    clutter["azimuth_deg"] = -40.0 + (clutter.cpi % 5) * 20.0
    both = pd.concat([det, clutter]).sort_values(["cpi", "rank"]).reset_index(drop=True)
    pool = _run(both, n, TrackerConfig(coast_limit=1, id_pool_size=3))
    unique = _run(both, n, TrackerConfig(coast_limit=1, id_policy="unique"))
    assert pool.track.max() <= 2 and pool.groupby("cpi").track.nunique().max() <= 3
    assert unique.track.nunique() > pool.track.nunique()


# -- role components ------------------------------------------------------------------------
R3 = np.diag([4.0, 0.3**2, np.radians(3.0) ** 2])
M2 = BistaticModel(P_GNB, P_UE, 2, 55.0, False)


def _track(tid, x, P, **kw):
    return Track(tid, BistaticEKF(np.array(x, float), np.array(P, float), 0.5, 2 if len(x) == 4 else 3),
                 kw.pop("born_cpi", 0), **kw)


def _meas(zs, snr=None):
    zs = np.array(zs, float)
    snr = np.full(len(zs), 20.0) if snr is None else np.array(snr, float)
    return PairMeasurements(0, M2, zs, snr, np.arange(len(zs)))


def test_associator_takes_nearest_gated_detection_and_leaves_the_rest():
    x = np.array([27.0, -30.0, 0.0, 2.0])
    P = np.diag([4.0, 4.0, 0.25, 0.25])
    near, mid, far = (M2.hx(x) + np.array(o) for o in ([1.0, 0.05, 0.01], [4.0, 0.4, 0.04], [40.0, 3.0, 0.5]))
    meas = _meas([far, near, mid])
    a, b = _track(0, x, P), _track(1, [27.0, 40.0, 0.0, -2.0], P)  # b: nothing within its gate
    assoc = GatedHungarianAssociator(gate=16.0, snr_weight=0.0, snr_std_db=6.0)
    cost = assoc.cost_matrix([a, b], meas, R3)
    # in-gate cost is y^T S^-1 y with S = H P H^T + R, written out
    H = M2.jacobian_numeric(x)
    y = near - M2.hx(x)
    assert cost[0, 1] == pytest.approx(y @ np.linalg.solve(H @ P @ H.T + R3, y), rel=1e-12)
    assert cost[0, 1] < cost[0, 2] < 16.0
    assert cost[0, 0] == NO_ASSOCIATION_COST and (cost[1] == NO_ASSOCIATION_COST).all()
    assert assoc.associate([a, b], meas, R3) == [(0, 1)]


def test_cost_matrix_pre_gate_is_exact_against_every_solve():
    """The bound y_k^2 / S_kk <= y^T S^-1 y skips solves only outside the gate: over random tracks
    and detections scattered across the gate's edge the cost matrix equals the one that solves
    every (track, detection) pair, bit for bit, in-gate entries included."""
    rng = np.random.default_rng(7)
    assoc = GatedHungarianAssociator(gate=16.0, snr_weight=0.0, snr_std_db=6.0)
    n_in = 0
    for _ in range(40):
        tracks = [_track(i, [27.0 + rng.normal(0, 5), rng.uniform(-40, 40), rng.normal(0, 2), rng.normal(0, 2)],
                         np.diag(rng.uniform(0.5, 30.0, 4))) for i in range(3)]
        x = tracks[0].ekf.x
        zs = M2.hx(x) + rng.normal(0, 1, (12, 3)) * [6.0, 1.0, 0.1]
        meas = _meas(zs)
        got = assoc.cost_matrix(tracks, meas, R3)
        want = np.full_like(got, NO_ASSOCIATION_COST)
        for i, tr in enumerate(tracks):
            H = M2.jacobian_numeric(tr.ekf.x)
            S = H @ tr.ekf.P @ H.T + R3
            for j, z in enumerate(zs):
                y = M2.residual(z, M2.hx(tr.ekf.x))
                d2 = float(y @ np.linalg.solve(S, y))
                want[i, j] = d2 if d2 <= 16.0 else NO_ASSOCIATION_COST
        assert np.array_equal(got, want)
        n_in += int(np.sum(got < NO_ASSOCIATION_COST))
    assert 50 < n_in < 40 * 3 * 12 - 50  # both sides of the gate were exercised


def test_linearisation_is_memoised_per_state_and_read_only():
    """H(x) and h(x) are computed once per state: the same object for the same state, a new one for
    a changed state, equal to a fresh computation, and not writable (callers share it)."""
    m = BistaticModel(P_GNB, P_UE, 2, 55.0, False)
    x = np.array([27.0, -30.0, 0.0, 2.0])
    H = m.jacobian_numeric(x)
    assert m.jacobian_numeric(x.copy()) is H and not H.flags.writeable
    assert np.array_equal(H, m._jacobian_numeric(x, 1e-6)) and np.array_equal(m.hx_at(x), m.hx(x))
    x2 = x + [0.0, 1.0, 0.0, 0.0]
    assert m.jacobian_numeric(x2) is not H and not np.array_equal(m.jacobian_numeric(x2), H)
    with pytest.raises(ValueError):
        H[0, 0] = 1.0
    import pickle
    assert pickle.loads(pickle.dumps(m))._memo == {}  # the cache does not travel


def test_cv_transition_and_noise_are_cached_read_only_and_exact():
    """F(dt) and Q(dt) are built once per interval (every CPI repeats it): equal to a fresh build,
    the same object on the next call, and read-only, so no filter can change another's."""
    from isac_cli.tracking.ekf import ConstantVelocityPredictor, cv_process_noise, cv_transition

    p = ConstantVelocityPredictor(0.7, 3)
    Q = p.process_noise(0.1)
    assert p.process_noise(0.1) is Q and not Q.flags.writeable
    assert np.array_equal(Q, cv_process_noise(0.1, 0.7, 3)) and np.array_equal(p.transition(0.1), cv_transition(0.1, 3))
    assert not np.array_equal(p.process_noise(0.2), Q) and Q[0, 0] == 0.7**2 * 0.1**4 / 4


def test_associator_snr_term_breaks_a_near_tie():
    x = np.array([27.0, -30.0, 0.0, 2.0])
    P = np.diag([4.0, 4.0, 0.25, 0.25])
    z_a, z_b = M2.hx(x) + [1.0, 0.05, 0.0], M2.hx(x) + [1.5, 0.05, 0.0]
    meas = _meas([z_a, z_b], snr=[8.0, 30.0])
    tr = _track(0, x, P, snr_db=30.0)
    geometric = GatedHungarianAssociator(16.0, 0.0, 6.0)
    with_snr = GatedHungarianAssociator(16.0, 1.0, 6.0)
    assert geometric.associate([tr], meas, R3) == [(0, 0)]  # A is closer in Mahalanobis distance
    c = with_snr.cost_matrix([tr], meas, R3)
    g = geometric.cost_matrix([tr], meas, R3)
    assert c[0, 0] == pytest.approx(g[0, 0] + (22.0 / 6.0) ** 2) and c[0, 1] == pytest.approx(g[0, 1])
    assert with_snr.associate([tr], meas, R3) == [(0, 1)]  # B matches the track's 30 dB


def test_clusterer_keeps_the_strongest_of_each_cell():
    base = M2.hx(np.array([27.0, -30.0, 0.0, 2.0]))
    zs = [base, base + [3.0, 0.1, 0.0], base + [30.0, 0.0, 0.0], base + [2.0, 1.0, 0.0]]
    meas = _meas(zs, snr=[20.0, 26.0, 10.0, 15.0])
    # 0 lies within (8 m, 0.5 m/s) of the stronger 1; 2 is 27 m away; 3 differs by 0.9 m/s
    assert StrongestInCellClusterer(8.0, 0.5).cluster(meas).tolist() == [1, 3, 2]


def test_initiator_inverts_the_measurement():
    x = np.array([27.0, -30.0, 0.0, 0.0])
    init = MeasurementInversionInitiator(R3, 2, 55.0, 20.0, 3.0)
    x0, P0 = init.initiate(M2.hx(x), M2)
    assert np.allclose(x0, x, atol=1e-6)
    assert P0[2, 2] == P0[3, 3] == 9.0 and (P0[:2, 2:] == 0).all()
    # position covariance ~ J R J^T: std along the bistatic ellipse (azimuth 3 deg at ~102 m
    # from the gNB) of several metres, and positive definite
    assert np.all(np.linalg.eigvalsh(P0[:2, :2]) > 0) and 1.0 < np.sqrt(np.trace(P0[:2, :2])) < 20.0
    # dR = 0 puts the target on the gNB-UE segment, which never reaches the 55 m height prior
    assert init.initiate(np.array([M2.baseline_m, 0.0, 0.0]), M2) is None


def test_updater_is_the_ekf_update_plus_bookkeeping():
    x = np.array([27.0, -30.0, 0.0, 2.0])
    P = np.diag([4.0, 4.0, 0.25, 0.25])
    z = M2.hx(x) + [1.0, 0.05, 0.01]
    tr, ref = _track(3, x, P, snr_db=20.0), BistaticEKF(x, P, 0.5, 2)
    nis = BistaticEKFUpdater().update(tr, PairMeasurements(1, M2, z[None], np.array([30.0]), np.array([0])), 0, R3,
                                      7.5)
    assert nis == ref.update(z, M2, R3) and np.array_equal(tr.ekf.x, ref.x) and np.array_equal(tr.ekf.P, ref.P)
    assert tr.snr_db == pytest.approx(23.0) and tr.updated_now and (tr.pair, tr.detection) == (1, 0)
    assert (tr.num_updates, tr.last_update_t) == (1, 7.5)


def test_coast_limit_deletes_at_the_limit_plus_one_miss():
    x, P = [27.0, -30.0, 0.0, 2.0], np.eye(4)
    mgr = TrackManager(MofNConfirmer(1, 1), CoastLimitDeleter(2), PoolIdPolicy(3))
    tr = _track(0, x, P, updated_now=True)
    tracks = mgr.manage([tr])
    assert tr.confirmed
    alive = []
    for _ in range(4):
        tr.updated_now = False
        tracks = mgr.manage(tracks)
        alive.append(len(tracks))
    assert alive == [1, 1, 0, 0]  # misses 1 and 2 coast, miss 3 deletes
    adaptive = CoastLimitDeleter(2, adaptive=True)
    assert adaptive.limit(_track(0, x, P, confirmed=True, num_updates=25)) == 4
    assert adaptive.limit(_track(0, x, P, confirmed=True, num_updates=90)) == 4  # capped at 2 L
    assert adaptive.limit(_track(0, x, P, confirmed=False, num_updates=25)) == 2


def test_m_of_n_confirms_or_deletes_when_the_window_closes():
    conf, dele = MofNConfirmer(2, 3), FailedConfirmationDeleter(3)
    for hits, confirmed, deleted in (([1, 0, 1], True, False), ([1, 0, 0], False, True), ([1, 1], True, False),
                                     ([1, 0], False, False)):
        tr = _track(0, [0.0, 0.0, 0.0, 0.0], np.eye(4))
        for h in hits:
            tr.updated_now = bool(h)
            conf.record(tr)
        assert (tr.confirmed, dele.check_for_deletion(tr)) == (confirmed, deleted), hits
    assert tr.misses == 1


def test_id_pool_returns_the_lowest_free_slot():
    pool = PoolIdPolicy(3)
    assert pool.new_id([]) == 0 and pool.new_id([0, 2]) == 1 and pool.new_id([1, 2]) == 0
    assert pool.new_id([2, 0, 1]) is None
    unique = UniqueIdPolicy()
    assert [unique.new_id([]), unique.new_id([0]), unique.new_id([])] == [0, 1, 2]


def test_merger_drops_the_younger_duplicate():
    P = np.diag([4.0, 4.0, 1.0, 1.0])
    old = _track(0, [27.0, -30.0, 0.0, 2.0], P, num_updates=10)
    dup = _track(1, [28.0, -30.5, 0.0, 2.0], P, num_updates=2, born_cpi=8)  # d2 = 1.25 / 8
    other = _track(2, [27.0, 10.0, 0.0, 2.0], P, num_updates=1)
    assert [t.id for t in MahalanobisMerger(4.0).merge([dup, old, other])] == [0, 2]


def test_bridged_prediction_has_process_noise():
    """Bridged P = F(a) P_u F(a)^T + Q(a), Q the DWNA noise (here a = 1.5 s, sigma_a = 0.5 m/s^2)."""
    P_u = np.diag([4.0, 9.0, 1.0, 0.25])
    x_u = np.array([27.0, -30.0, 0.5, 2.0])
    tr = _track(4, x_u, P_u, confirmed=True, updated_now=True)
    bridge = TimeDrivenBridger(1.0, 8.0, ConstantVelocityPredictor(0.5, 2), 2, 55.0)
    assert bridge.bridge(0, 0.0, [tr]) == []  # stores the posterior; no tick yet
    rows = bridge.bridge(1, 1.5, [])
    assert len(rows) == 1 and rows[0]["track"] == 4 and rows[0]["bridged"]
    Pb = np.array(rows[0]["cov"]).reshape(4, 4)
    # per axis [[p + a^2 v, a v], [a v, v]] + 0.25 [[a^4/4, a^3/2], [a^3/2, a^2]], written out
    expect = np.array([[6.25 + 0.31640625, 0, 1.5 + 0.421875, 0],
                       [0, 9.5625 + 0.31640625, 0, 0.375 + 0.421875],
                       [1.5 + 0.421875, 0, 1.0 + 0.5625, 0],
                       [0, 0.375 + 0.421875, 0, 0.25 + 0.5625]])
    assert np.allclose(Pb, expect, rtol=1e-14, atol=0)
    F = cv_transition(1.5, 2)
    assert np.all(np.diag(Pb) > np.diag(F @ P_u @ F.T))
    assert np.allclose([rows[0]["x_m"], rows[0]["y_m"]], [27.75, -27.0])
    assert bridge.bridge(2, 9.6, []) == []  # beyond the 8 s horizon: forgotten


def test_bridged_rows_carry_process_noise_in_the_tracks_table():
    rng = np.random.default_rng(7)
    n = 40
    pos, vel = cv_truth([27.0, -25.0, 55.0], [0.0, 2.0, 0.0], n, DT)
    det = measurements_from_truth(pos, vel, np.arange(n) * DT, [(P_GNB, P_UE)], rng, 1.0, 0.1, 2.0)
    det = det[(det.cpi < 15) | (det.cpi > 27)]
    cfg = TrackerConfig(sigma_range_m=2.0, sigma_range_rate_mps=0.3, sigma_azimuth_deg=3.0, id_policy="unique",
                        bridging={"enabled": True})
    out = _run(det, n, cfg)
    br = out[out.bridged]
    assert len(br) > 0
    for _, row in br.iterrows():
        src = out[(out.track == row.track) & (out.status == "confirmed") & (out.t_s < row.t_s)].iloc[-1]
        age = row.t_s - src.t_s
        F = cv_transition(age, 2)
        FPF = F @ np.array(src["cov"]).reshape(4, 4) @ F.T
        Pb = np.array(row["cov"]).reshape(4, 4)
        assert np.allclose(Pb, FPF + cv_process_noise(age, cfg.sigma_a_mps2, 2), rtol=1e-12, atol=1e-12)
        assert np.all(np.diag(Pb) > np.diag(FPF))


def _reports_from_truth(n, pairs, seed):
    """Per CPI, one SM-SENS report per pair (two targets), through encode/decode as on E2."""
    rng = np.random.default_rng(seed)
    pa, va = cv_truth([27.0, -30.0, 55.0], [0.0, 2.0, 0.0], n, DT)
    pb, vb = cv_truth([27.0, 25.0, 55.0], [0.0, -2.0, 0.0], n, DT)
    out = []
    for c in range(n):
        reps = []
        for k, (g, u) in enumerate(pairs):
            m = BistaticModel(g, u, 2, 55.0, False)
            dets = []
            for it, (p, v) in enumerate(((pa[c], va[c]), (pb[c], vb[c]))):
                if c in (9, 10) and it == 1:
                    continue  # a fade of target B
                z = m.hx(np.r_[p[:2], v[:2]]) + rng.normal(0, [1.0, 0.1, np.radians(2.0)])
                dets.append(Detection(z[0] - m.baseline_m, z[1], np.degrees(z[2]), np.nan, 25.0 - k, 10.0, 3, 4))
            rep = DetectionReport(int(round(c * DT * 1e6)), k, tuple(dets), limits=ReportLimits(200.0, 4.52))
            reps.append(decode(encode(rep)))
        out.append(reps)
    return out


def test_step_on_reports_equals_track_detections_on_the_table():
    pairs = [(P_GNB, P_UE), (P_GNB, UE2)]
    n = 25
    per_cpi = _reports_from_truth(n, pairs, 11)
    cfg = TrackerConfig(sigma_range_m=2.0, sigma_range_rate_mps=0.3, sigma_azimuth_deg=3.0, id_policy="unique",
                        bridging={"enabled": True, "period_s": 0.5})
    live = Tracker(cfg, pairs, False)
    rows = []
    for c, reps in enumerate(per_cpi):
        rows.extend(live.step(c, c * DT, reps[::-1]))  # pair order on the wire does not matter
    table = detections_frame((c, r) for c, reps in enumerate(per_cpi) for r in reps)
    batch = track_detections(cfg, pairs, False, table, pd.DataFrame({"cpi": np.arange(n), "t_s": np.arange(n) * DT}))
    tracks = batch["tracks"]
    pd.testing.assert_frame_equal(pd.DataFrame(rows, columns=tracks.columns), tracks, check_exact=True)
    assert tracks.track.nunique() == 2 and tracks.bridged.sum() == 2 and (tracks.status == "coasted").sum() == 4
    assert batch["tracker_cpi"].num_tracks.tolist() == [2] * n
    # the table round-trips to the reports the live plane decoded (fields and order; the table
    # carries no declared limits)
    back, sent = reports_from_detections(table[table.cpi == 9]), per_cpi[9]
    assert [(r.cpi_timestamp_us, r.pair, len(r)) for r in back] == [(5760000, 0, 1), (5760000, 1, 1)]
    for a, b in zip(back, sent):
        assert np.array_equal([astuple(d) for d in a.detections], [astuple(d) for d in b.detections], equal_nan=True)


def test_step_rejects_malformed_input():
    tr = Tracker(TrackerConfig(), [(P_GNB, P_UE)], False)
    rep = DetectionReport(0, 0, (Detection(60.0, 1.0, 10.0, np.nan, 20.0, 10.0, 0, 0),))
    with pytest.raises(ValueError, match="two reports for pair 0"):
        tr.step(0, 0.0, [rep, rep])
    with pytest.raises(ValueError, match="pair 1"):
        tr.step(0, 0.0, [DetectionReport(0, 1, ())])
    gap = detections_frame([(0, DetectionReport(0, 0, rep.detections * 2))]).assign(rank=[0, 2])
    with pytest.raises(ValueError, match="not 0..1"):
        reports_from_detections(gap)


def test_jpda_gate_probability_is_the_chi2_cdf():
    """P_G = F_chi2(gate; dim_z): for two degrees of freedom 1 - exp(-gate / 2), and for three
    erf(sqrt(g/2)) - sqrt(2 g / pi) exp(-g / 2) (the closed forms of the chi-square cdf)."""
    import math

    from isac_cli.tracking.jpda import gate_probability

    assert gate_probability(16.0, 2) == pytest.approx(1 - math.exp(-8.0), rel=1e-12)
    g = 9.0
    want3 = math.erf(math.sqrt(g / 2)) - math.sqrt(2 * g / math.pi) * math.exp(-g / 2)
    assert gate_probability(g, 3) == pytest.approx(want3, rel=1e-12)


@pytest.mark.parametrize("dim, elevation, azimuth_model, yaw", [(2, False, "azimuth", 0.0), (2, False, "cone", 0.0),
                                                               (3, True, "azimuth", 0.3), (3, True, "cone", -1.1)])
def test_batched_measurement_function_and_jacobian_are_bit_identical(dim, elevation, azimuth_model, yaw):
    """hx_rows(X)[i] == hx(X[i]) and the numeric Jacobian (2n perturbed states in one call) equals the
    column-by-column central difference, bit for bit, over random states: the tracker's artifacts
    do not depend on which form computed them."""
    m = BistaticModel(P_GNB, P_UE, dim, 55.0, elevation, azimuth_model, yaw)
    rng = np.random.default_rng(11)
    n = 4 if dim == 2 else 6
    X = rng.normal(size=(400, n)) * rng.lognormal(2, 1, size=n)
    Z = m.hx_rows(X)
    assert all(np.array_equal(Z[i], m.hx(x)) for i, x in enumerate(X))
    for x in X[:100]:
        ref = np.zeros((m.dim_z, n))
        for i in range(n):
            e = np.zeros(n)
            e[i] = 1e-6 * max(1.0, abs(x[i]))
            ref[:, i] = m.residual(m.hx(x + e), m.hx(x - e)) / (2 * e[i])
        assert np.array_equal(m._jacobian_numeric(x, 1e-6), ref)
    assert np.allclose(m._jacobian_numeric(X[0], 1e-6), m.jacobian_analytic(X[0]), rtol=1e-5, atol=1e-8)
    # several states' h(x) and H from one stacked call (the associators' linearise) carry the bits
    # of one call per state, and are what hx_at / jacobian_numeric then return
    fresh = BistaticModel(P_GNB, P_UE, dim, 55.0, elevation, azimuth_model, yaw)
    fresh.linearise(list(X[:30]))
    for x in X[:30]:
        assert np.array_equal(fresh.hx_at(x), m.hx(x)) and not fresh.hx_at(x).flags.writeable
        assert np.array_equal(fresh.jacobian_numeric(x), m._jacobian_numeric(x, 1e-6))
    assert len(fresh._memo) == 60

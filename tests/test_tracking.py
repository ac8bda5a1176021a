import numpy as np
import pandas as pd
import pytest
from scipy.stats import chi2

from isac_cli.tracking.ekf import BistaticEKF, cv_process_noise, cv_transition
from isac_cli.tracking.harness import cv_truth, measurements_from_truth
from isac_cli.tracking.models import BistaticModel
from isac_cli.tracking.xapp import TrackerConfig, track_detections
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

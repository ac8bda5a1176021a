"""Track-to-track fusion across cells (isac_cli.tracking.fusion): covariance intersection against
its analytic properties, and the per-cell trackers' fusion on known geometry."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from isac_cli.phy.sm_sens import Detection, DetectionReport
from isac_cli.tracking.fusion import CellFusionTracker, covariance_intersection, pair_cells
from isac_cli.tracking.models import BistaticModel
from isac_cli.tracking.xapp import Tracker, make_tracker
from conftest import run_config


def test_ci_of_mirror_covariances_is_the_analytic_midpoint():
    """P1 = diag(1, 4), P2 = diag(4, 1): by symmetry w = 1/2 and P = inv((P1^-1 + P2^-1) / 2) = 1.6 I."""
    x, P, w = covariance_intersection(np.array([[0.0, 0.0], [1.0, 1.0]]), np.array([np.diag([1.0, 4.0]),
                                                                                   np.diag([4.0, 1.0])]))
    assert w == pytest.approx([0.5, 0.5], abs=1e-6)
    assert P == pytest.approx(1.6 * np.eye(2), abs=1e-6)
    assert x == pytest.approx([0.2, 0.8], abs=1e-6)  # P (w1 P1^-1 x1 + w2 P2^-1 x2)


def test_ci_takes_the_tighter_estimate_whole_when_it_is_tighter_everywhere():
    """P1 < P2 in every direction: det is smallest at w = (1, 0), and CI returns estimate 1."""
    x, P, w = covariance_intersection(np.array([[1.0, 2.0], [5.0, -3.0]]), np.array([np.eye(2), 9 * np.eye(2)]))
    assert w[0] == pytest.approx(1.0, abs=1e-6) and x == pytest.approx([1.0, 2.0], abs=1e-5)


def _spd(rng, n):
    a = rng.normal(size=(n, n))
    return a @ a.T + 0.3 * np.eye(n)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), rho=st.floats(-0.95, 0.95))
def test_ci_is_consistent_for_any_cross_correlation(seed, rho):
    """Two unbiased estimates with cross-covariance rho * sqrt(P1) sqrt(P2)^T: the error
    covariance of the CI estimate (its weights fixed) never exceeds P: P - E[e e^T] is PSD."""
    rng = np.random.default_rng(seed)
    P1, P2 = _spd(rng, 3), _spd(rng, 3)
    L1, L2 = np.linalg.cholesky(P1), np.linalg.cholesky(P2)
    P12 = rho * L1 @ L2.T
    _, P, w = covariance_intersection(np.zeros((2, 3)), np.array([P1, P2]))
    K1, K2 = P @ (w[0] * np.linalg.inv(P1)), P @ (w[1] * np.linalg.inv(P2))
    actual = K1 @ P1 @ K1.T + K2 @ P2 @ K2.T + K1 @ P12 @ K2.T + K2 @ P12.T @ K1.T
    assert np.linalg.eigvalsh(P - actual).min() > -1e-9


def test_ci_weights_of_three_estimates_minimise_the_determinant():
    """SLSQP's weights against a grid over the simplex (step 0.01)."""
    rng = np.random.default_rng(3)
    Ps = np.array([_spd(rng, 2) for _ in range(3)])
    _, P, w = covariance_intersection(np.zeros((3, 2)), Ps)
    info = np.linalg.inv(Ps)
    best = min(-np.linalg.slogdet(a * info[0] + b * info[1] + (1 - a - b) * info[2])[1]
               for a in np.arange(0, 1.001, 0.01) for b in np.arange(0, 1.001 - a, 0.01))
    assert np.linalg.slogdet(P)[1] <= best + 1e-9 and w.sum() == pytest.approx(1.0)


def test_pair_cells_group_pairs_by_their_gnb():
    g1, g2 = [0.0, 0.0, 10.0], [50.0, 0.0, 10.0]
    pairs = [(g1, [1, 0, 0], 0.0), (g2, [2, 0, 0], 1.0), (g1, [3, 0, 0], 0.0), (g2, [4, 0, 0], 1.0)]
    assert pair_cells(pairs) == [0, 1, 0, 1]


G1, U1 = np.array([-75.0, 0.0, 10.0]), np.array([55.0, 0.0, 1.5])
G2, U2, YAW2 = np.array([75.0, 20.0, 10.0]), np.array([-40.0, 30.0, 1.5]), np.radians(160.0)
MODELS = [BistaticModel(G1, U1), BistaticModel(G2, U2, yaw_rad=YAW2)]


def _run(tracker, seen, num_cpi=40):
    """Noise-free reports of a y-transit; ``seen(k, c)``: whether pair k reports in CPI c."""
    out = []
    for c in range(num_cpi):
        t = 0.64 * c
        x = np.array([27.0, -20.0 + 2.0 * t, 0.0, 2.0])
        reps = []
        for k, m in enumerate(MODELS):
            if not seen(k, c):
                continue
            z = m.hx(x)
            reps.append(DetectionReport(int(t * 1e6), k, (Detection(z[0] - m.baseline_m, z[1], np.degrees(z[2]),
                                                                    np.nan, 30.0, 10.0, 0, 0),)))
        out.append((x, tracker.step(c, t, reps)))
    return out


def _ci_cfg():
    return run_config(tracker={"id_policy": "unique", "fusion": {"kind": "covariance_intersection"}}).tracker


def test_make_tracker_picks_fusion_only_with_several_cells():
    cfg = _ci_cfg()
    assert isinstance(make_tracker(cfg, [(G1, U1), (G2, U2, YAW2)], False), CellFusionTracker)
    assert isinstance(make_tracker(cfg, [(G1, U1), (G1, U2)], False), Tracker)  # one gNB: one cell


def test_fused_tracks_follow_the_truth_and_keep_one_identity_through_a_handover():
    """Cell 1 sees CPIs 0-24, cell 2 CPIs 15-39 (ten CPIs of overlap): one fused identity for the
    whole transit; before the overlap the fused track is cell 1's track exactly; by the end (cell 2
    alone, converged) within 0.3 m of the truth."""
    seen = lambda k, c: c <= 24 if k == 0 else c >= 15  # noqa: E731
    tr = CellFusionTracker(_ci_cfg(), [(G1, U1), (G2, U2, YAW2)], False, Tracker)
    out = _run(tr, seen)
    assert {r["track"] for _, rows in out for r in rows} == {0} and all(len(rows) == 1 for _, rows in out)
    alone = _run(Tracker(_ci_cfg(), [(G1, U1)], False), lambda k, c: k == 0 and c <= 24, num_cpi=15)
    for (_, fused), (_, own) in zip(out[:15], alone):
        assert fused[0]["x_m"] == own[0]["x_m"] and fused[0]["y_m"] == own[0]["y_m"]
    err = [np.hypot(rows[0]["x_m"] - x[0], rows[0]["y_m"] - x[1]) for x, rows in out]
    assert max(err) < 2.0 and max(err[35:]) < 0.3
    assert [len(cell.tracks) for cell in tr.trackers] == [0, 1]  # cell 1's track deleted, cell 2's carries the id


def test_fused_track_ends_after_coast_when_no_cell_sees_the_target():
    cfg = _ci_cfg()
    tr = CellFusionTracker(cfg, [(G1, U1), (G2, U2, YAW2)], False, Tracker)
    out = _run(tr, lambda k, c: c <= 10, num_cpi=30)
    last = max(c for c, (_, rows) in enumerate(out) if rows)
    # cell 1's track coasts coast_limit (5) CPIs, then the fused track coast_s = 3 s (4 CPIs of 0.64 s)
    assert last == 10 + cfg.coast_limit + int(cfg.fusion.coast_s // 0.64)

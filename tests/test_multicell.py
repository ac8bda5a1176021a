"""Several cells (issue 22): a rotated gNB's array and measurement frame, pairs numbered through
the cells, the cells' own noise streams, the fused tracker, the position bound, and the
manifest's errors. Known answers only."""

import numpy as np
import pytest

from isac_cli.campaign.stages import cell_seed, compute_sensing, compute_truth
from isac_cli.families.multicell.design import horizontal_bound_m
from isac_cli.geometry import BistaticPair, element_positions, rotate_yaw
from isac_cli.phy.sm_sens import Detection, DetectionReport
from isac_cli.tracking.models import BistaticModel
from isac_cli.tracking.xapp import Tracker
from conftest import run_config


def _rot(yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


CELL2 = dict(gnb=dict(name="gnb2", position_m=[75.0, 20.0, 10.0], yaw_deg=160.0),
             ues=[dict(name="ue2", position_m=[-40.0, 30.0, 1.5])])


def test_rotate_yaw_turns_the_ula_axis_with_the_boresight():
    off = element_positions(1, 4, 0.05, "y")
    r = rotate_yaw(off, np.pi / 2)  # boresight +y: the axis along -x
    assert np.allclose(r[:, 0], -off[:, 1], atol=1e-15) and np.allclose(r[:, 1], 0.0, atol=1e-15)
    assert rotate_yaw(off, 0.0) is off


@pytest.mark.parametrize("model", ["azimuth", "cone"])
@pytest.mark.parametrize("dim", [2, 3])
def test_rotated_model_equals_the_unrotated_one_on_the_rotated_scene(model, dim):
    """Rotating gNB, UE, target and velocity about the gNB by yaw, with the model's yaw = yaw,
    leaves every measurement as it was (the array frame turns with the scene); the analytic
    Jacobian matches central differences; inversion returns the point."""
    yaw = np.radians(127.0)
    g, u = np.array([-75.0, 0.0, 10.0]), np.array([55.0, 0.0, 1.5])
    p, v = np.array([27.0, 13.0, 55.0]), np.array([0.3, 2.0, 0.0])
    R = _rot(yaw)
    x0 = np.r_[p[:2], v[:2]] if dim == 2 else np.r_[p[:2], v[:2], p[2], v[2]]
    pr, vr = g + R @ (p - g), R @ v
    xr = np.r_[pr[:2], vr[:2]] if dim == 2 else np.r_[pr[:2], vr[:2], pr[2], vr[2]]
    m0 = BistaticModel(g, u, dim, 55.0, False, model)
    m1 = BistaticModel(g, g + R @ (u - g), dim, 55.0, False, model, yaw)
    assert np.allclose(m1.hx(xr), m0.hx(x0), rtol=0, atol=1e-9)
    assert np.allclose(m1.jacobian_analytic(xr), m1.jacobian_numeric(xr), rtol=1e-5, atol=1e-7)
    back = m1.invert(m1.hx(xr))
    assert back is not None and np.allclose(back, pr, atol=1e-5)


def test_bistatic_pair_reports_azimuth_in_the_array_frame():
    g, u, p = np.zeros(3), np.array([50.0, 0.0, 0.0]), np.array([10.0, 10.0, 5.0])
    yaw = np.radians(170.0)
    az = BistaticPair(g, u, yaw).observables(p, np.zeros(3))["azimuth_rad"]
    assert np.isclose(az, np.angle(np.exp(1j * (np.pi / 4 - yaw))))  # 45 - 170 = -125 deg


def test_cells_number_their_pairs_after_the_first_and_keep_it_bit_identical(flat_scene):
    """Pair 0 of a two-cell run is the single-cell run bit for bit (cell 0 keeps the run's seed);
    pair 1 is cell 2's UE, its strongest detection at its own truth in excess range and in the
    rotated array's azimuth; the cell's noise stream is its own."""
    one = run_config(num_cpi=3)
    two = run_config(num_cpi=3, cells=[CELL2])
    assert two.pair_cells == [0, 1] and len(two.bistatic_pairs) == 2 and cell_seed(7, 0) == 7 != cell_seed(7, 1)
    s1 = compute_sensing(one.scenario(), one.sensing, flat_scene, 7, None)
    s2 = compute_sensing(two.scenario(), two.sensing, flat_scene, 7, None)
    d1, d2 = s1["detections"], s2["detections"]
    assert d2[d2.pair == 0].reset_index(drop=True).equals(d1.reset_index(drop=True))
    assert sorted(s2["cpi"].cell.unique()) == [0, 1] and "cell" not in s1["cpi"]
    truth = compute_truth(two.scenario(), flat_scene, 7, None)["truth"]
    assert sorted(truth.pair.unique()) == [0, 1] and (truth.groupby("pair").cell.first() == [0, 1]).all()
    top = d2[(d2.pair == 1) & (d2["rank"] == 0)].merge(truth[truth.pair == 1], on=["cpi", "pair"],
                                                         suffixes=("", "_true"))
    assert len(top) == 3
    assert (top.excess_range_m - top.excess_range_m_true).abs().max() < 8.0  # one range cell c/B
    # a ULA measures the cone angle asin(u_y) of the direction in its own (rotated) frame; a
    # 4-element ULA's angle error at this SNR is well under 3 deg, a frame error would be tens
    d = top[["x_m", "y_m", "z_m"]].to_numpy() - np.array(CELL2["gnb"]["position_m"])
    local = d @ _rot(np.radians(CELL2["gnb"]["yaw_deg"]))  # rows: R(-yaw) d
    cone_deg = np.degrees(np.arcsin(local[:, 1] / np.linalg.norm(d, axis=1)))
    assert np.abs(top.azimuth_deg - cone_deg).max() < 3.0


def test_one_tracker_fuses_two_cells_to_the_truth():
    """Noise-free measurements of two cells (one rotated): the fused 2-D EKF holds the target
    within a metre once both pairs have updated it."""
    g1, u1 = np.array([-75.0, 0.0, 10.0]), np.array([55.0, 0.0, 1.5])
    g2, u2, yaw2 = np.array([75.0, 20.0, 10.0]), np.array([-40.0, 30.0, 1.5]), np.radians(160.0)
    cfg = run_config(tracker={"id_policy": "unique"}).tracker
    models = [BistaticModel(g1, u1), BistaticModel(g2, u2, yaw_rad=yaw2)]
    tr = Tracker(cfg, [(g1, u1), (g2, u2, yaw2)], False)
    err = []
    for c in range(20):
        t = 0.64 * c
        x = np.array([27.0, -20.0 + 2.0 * t, 0.0, 2.0])
        reps = []
        for k, m in enumerate(models):
            z = m.hx(x)
            dr = z[0] - m.baseline_m
            reps.append(DetectionReport(int(t * 1e6), k, (Detection(dr, z[1], np.degrees(z[2]), np.nan, 30.0, 10.0,
                                                                    0, 0),)))
        rows = tr.step(c, t, reps)
        conf = [r for r in rows if r["status"] == "confirmed"]
        err.append(min(np.hypot(r["x_m"] - x[0], r["y_m"] - x[1]) for r in conf) if conf else np.inf)
    assert max(err[5:]) < 1.0


def test_bound_of_two_identical_pairs_is_one_over_root_two_and_a_pair_never_hurts():
    g, u = np.array([-75.0, 0.0, 10.0]), np.array([55.0, 0.0, 1.5])
    m = BistaticModel(g, u)
    m2 = BistaticModel(np.array([24.0, 45.0, 10.0]), np.array([24.0, -45.0, 1.5]), yaw_rad=np.radians(-86.2))
    pts = np.array([[27.0, y, 55.0] for y in (-30.0, 0.0, 25.0)])
    one = horizontal_bound_m([m], pts, np.ones((3, 1), bool), 8.0, np.radians(9.0))
    same = horizontal_bound_m([m, m], pts, np.ones((3, 2), bool), 8.0, np.radians(9.0))
    both = horizontal_bound_m([m, m2], pts, np.ones((3, 2), bool), 8.0, np.radians(9.0))
    assert np.allclose(same, one / np.sqrt(2), rtol=1e-9)
    assert np.all(both <= one + 1e-12)
    blind = horizontal_bound_m([m, m2], pts, np.zeros((3, 2), bool), 8.0, np.radians(9.0))
    assert np.all(np.isinf(blind))


@pytest.mark.parametrize("cells, field", [
    ([dict(CELL2, gnb=dict(CELL2["gnb"], name="gnb1"))], "cells.0.gnb.name"),
    ([dict(CELL2, ues=[dict(name="ue1", position_m=[0.0, 40.0, 1.5])])], "cells.0.ues.0.name"),
    ([dict(CELL2, gnb=dict(CELL2["gnb"], array=dict(kind="upa", num_rows=2, num_cols=2)))], "cells.0.gnb.array"),
    ([dict(CELL2, ues=[dict(name="a", position_m=[0.0, 40.0, 1.5]), dict(name="b", position_m=[0.0, -40.0, 1.5])])],
     "cells.0.ues.1.comb_offset"),
])
def test_inconsistent_cells_are_refused_by_field(cells, field):
    with pytest.raises(Exception) as e:
        run_config(cells=cells)
    assert field in str(e.value)


def test_a_further_cell_inside_a_building_is_named_by_validate(canyon_scene):
    from isac_cli.campaign.checks import config_issues

    bad = dict(gnb=dict(CELL2["gnb"], position_m=[0.0, 20.0, 10.0]),  # inside b4
               ues=[dict(name="ue2", position_m=[24.0, -45.0, 1.5])])
    issues = config_issues(run_config(cells=[bad]), canyon_scene, 0)
    assert [i.field for i in issues] == ["cells.0.gnb.position_m"] and "b4" in issues[0].expected


def test_live_refuses_the_queue_transport_for_a_multicell_configuration():
    """Several cells stream over E2 only (one node per cell): the one direct queue is refused in one line."""
    from typer.testing import CliRunner

    from isac_cli.cli import app
    from conftest import ROOT

    r = CliRunner().invoke(app, ["live", str(ROOT / "campaigns" / "multicell.yaml"), "-c", "canyon_2cells", "-s", "1001",
                                 "--transport", "queue"])
    assert r.exit_code == 2 and "2 cells" in r.output and "E2 only" in r.output

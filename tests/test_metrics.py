import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from isac_cli.cli import app
from isac_cli.metrics import chi2_verdict, gospa, ospa, wilson_interval
from isac_cli.metrics.run_metrics import measurement_metrics, tracking_metrics
from isac_cli.phy.pipeline import DETECTION_COLUMNS
from isac_cli.report.render import MISSING, Stat, fmt_num, fmt_pm
from conftest import ROOT


def _truth(n=10):
    return pd.DataFrame({"cpi": np.arange(n), "t_s": np.arange(n) * 0.64, "target": "uav", "pair": 0,
                         "x_m": 27.0, "y_m": np.linspace(-10, 10, n), "z_m": 55.0, "vx_mps": 0.0, "vy_mps": 2.0,
                         "vz_mps": 0.0, "excess_range_m": 45.0, "range_rate_mps": 1.0, "azimuth_deg": 5.0,
                         "elevation_deg": 20.0, "bistatic_angle_deg": np.linspace(85, 93, n), "visible": True,
                         "blind_zone": False, "observable": True, "rcs_dbsm": 13.9})


def _dets(truth, dr=0.0, cpis=None):
    cpis = truth.cpi if cpis is None else cpis
    t = truth.set_index("cpi").loc[cpis]
    return pd.DataFrame({"cpi": list(cpis), "t_s": t.t_s.values, "pair": 0, "rank": 0,
                         "excess_range_m": t.excess_range_m.values + dr, "range_rate_mps": t.range_rate_mps.values,
                         "azimuth_deg": t.azimuth_deg.values, "elevation_deg": np.nan, "snr_db": 30.0,
                         "cfar_margin_db": 10.0, "range_bin": 0, "doppler_bin": 0})[DETECTION_COLUMNS]


def _tracks(truth, cpis, dx=1.0, tid=0):
    t = truth.set_index("cpi").loc[cpis]
    P = np.eye(4).ravel().tolist()
    return pd.DataFrame({"cpi": list(cpis), "t_s": t.t_s.values, "track": tid, "status": "confirmed",
                         "x_m": t.x_m.values + dx, "y_m": t.y_m.values, "z_m": 55.0, "vx_mps": 0.0, "vy_mps": 2.0,
                         "vz_mps": 0.0, "cov_xx": 1.0, "cov_xy": 0.0, "cov_yy": 1.0, "cov": [P] * len(cpis),
                         "nis": 3.0, "detection": 0, "pair": 0, "bridged": False})


def test_continuity_70_percent_and_position_rmse():
    truth = _truth(10)
    det = _dets(truth)
    tracks = _tracks(truth, [0, 1, 2, 4, 5, 7, 9], dx=2.0)
    m, _ = tracking_metrics(truth, det, tracks)
    assert m["continuity_pct"] == pytest.approx(70.0)
    assert m["dx_rmse_m"] == pytest.approx(2.0) and m["dy_rmse_m"] == pytest.approx(0.0)
    assert m["track_ids"] == 1 and m["id_switches"] == 0


def test_a_run_without_any_track_scores_zero_continuity_not_an_error():
    truth = _truth(10)
    tracks = _tracks(truth, [0]).iloc[:0]  # the tracker never confirmed anything
    m, sw = tracking_metrics(truth, _dets(truth), tracks)
    assert m["continuity_pct"] == 0.0 and m["target_track_ids"] == 0.0 and len(sw) == 0
    assert np.isnan(m["dx_rmse_m"]) and np.isnan(m["primary_rmse_m"]) and m["nees_n"] == 0.0


def test_identity_switch_and_primary_track():
    truth = _truth(10)
    det = _dets(truth)
    tracks = pd.concat([_tracks(truth, range(0, 6), dx=1.0, tid=0), _tracks(truth, range(6, 10), dx=3.0, tid=1)])
    m, sw = tracking_metrics(truth, det, tracks)
    assert m["id_switches"] == 1 and sw.cpi.tolist() == [6] and m["track_ids"] == 2
    assert m["primary_rmse_m"] == pytest.approx(1.0) and m["primary_share_pct"] == pytest.approx(60.0)
    assert m["dx_rmse_m"] == pytest.approx(np.sqrt((6 * 1 + 4 * 9) / 10))


def test_off_target_updates_do_not_count():
    truth = _truth(10)
    det = _dets(truth, dr=30.0)  # every detection 30 m off in excess range: not the target
    m, _ = tracking_metrics(truth, det, _tracks(truth, range(10)))
    assert m["continuity_pct"] == 0.0


def test_los_visibility_excludes_the_blind_zone():
    truth = _truth(10)
    truth.loc[[0, 1], ["blind_zone", "observable"]] = [True, False]  # near-baseline: excluded
    truth.loc[[2, 3, 4], ["visible", "observable"]] = [False, False]  # occluded: counts against LOS
    m, _ = measurement_metrics(truth, _dets(truth))
    assert m["los_pct"] == pytest.approx(100 * 5 / 8) and m["observable_cpi"] == 5


def test_measurement_metrics_known_offsets():
    truth = _truth(10)
    det = pd.concat([_dets(truth, dr=2.0), _dets(truth, dr=40.0, cpis=[3]).assign(rank=1)])
    m, _ = measurement_metrics(truth, det)
    assert m["range_rmse_m"] == pytest.approx(2.0) and m["range_bias_m"] == pytest.approx(2.0)
    assert m["coverage_pct"] == 100.0 and m["single_det_pct"] == pytest.approx(90.0)
    det = _dets(truth, cpis=[0, 1, 2, 3, 4, 5, 9])
    m, _ = measurement_metrics(truth, det)
    assert m["coverage_pct"] == pytest.approx(70.0)
    assert m["det_gap_max_s"] == pytest.approx(4 * 0.64) and m["det_gap_median_s"] == pytest.approx(0.64)


def test_gospa_by_hand_and_stone_soup():
    est = np.array([[0.0, 0.0], [10.0, 0.0], [100.0, 100.0]])
    truth = np.array([[1.0, 0.0], [10.0, 3.0], [-50.0, 0.0]])
    g = gospa(est, truth, c=20.0, p=2)
    # assigned: d = 1 and 3; one false (100,100) and one missed (-50, 0), each c^2/2 = 200
    assert g["localisation"] == pytest.approx(10.0) and g["false"] == 200.0 and g["missed"] == 200.0
    assert g["distance"] == pytest.approx(np.sqrt(410.0))
    pytest.importorskip("stonesoup")
    from datetime import datetime

    from stonesoup.measures import Euclidean
    from stonesoup.metricgenerator.ospametric import GOSPAMetric
    from stonesoup.types.state import State

    now = datetime(2026, 1, 1)
    metric = GOSPAMetric(p=2, c=20.0, measure=Euclidean())
    single, _ = metric.compute_gospa_metric([State(e.reshape(2, 1), timestamp=now) for e in est],
                                         [State(t.reshape(2, 1), timestamp=now) for t in truth])
    res = single.value
    assert res["distance"] == pytest.approx(g["distance"])
    assert res["localisation"] == pytest.approx(g["localisation"])
    assert res["missed"] == pytest.approx(g["missed"]) and res["false"] == pytest.approx(g["false"])


def test_ospa_by_hand():
    assert ospa(np.array([[0.0, 0.0]]), np.array([[3.0, 4.0], [100.0, 0.0]])) == pytest.approx(np.sqrt(425 / 2))
    assert ospa(np.zeros((0, 2)), np.zeros((0, 2))) == 0.0 and ospa(np.zeros((0, 2)), np.ones((1, 2))) == 20.0


def test_chi2_verdicts_and_wilson():
    rng = np.random.default_rng(0)
    x = rng.chisquare(3, 2000)
    assert chi2_verdict(x, 3)[1] == "consistent"
    assert chi2_verdict(0.5 * x, 3)[1] == "conservative" and chi2_verdict(2 * x, 3)[1] == "over-confident"
    lo, hi = wilson_interval(5, 10)
    z = 1.959963984540054
    c = (0.5 + z**2 / 20) / (1 + z**2 / 10)
    h = z / (1 + z**2 / 10) * np.sqrt(0.25 / 10 + z**2 / 400)
    assert (lo, hi) == pytest.approx((c - h, c + h))


def test_tex_filters():
    assert fmt_pm(Stat(8.6612, 0.0432, 5), 2) == "8.66 $\\pm$ 0.04"
    assert fmt_num(-0.001, 2) == "0.00" and fmt_num(float("nan")) is MISSING and fmt_pm(MISSING) is MISSING
    assert fmt_num(Stat(97.54, 1.0, 5), 1) == "97.5"


runner = CliRunner()


def _mini_campaign(tmp_path):
    data = yaml.safe_load((ROOT / "campaigns" / "flat_los.yaml").read_text())
    data["scene"] = str(ROOT / "scenes" / "flat_los.yaml")
    data["seeds"] = [1001]
    data["num_cpi"] = 6
    data["configurations"] = {"baseline": {}, "hlow": {"tracker": {"height_prior_m": 15.0}}}
    p = tmp_path / "flat_los.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def _macro(path, name):
    for line in path.read_text().splitlines():
        if line.startswith(f"\\newcommand{{\\{name}}}"):
            return line[len(f"\\newcommand{{\\{name}}}{{"):line.rindex("}")]
    raise KeyError(name)


def test_render_numbers_come_from_the_runs_and_ablations_are_paired(tmp_path):
    out = tmp_path / "out"
    assert runner.invoke(app, ["run", str(_mini_campaign(tmp_path)), "--out", str(out), "--jobs", "1"]).exit_code == 0
    base, hlow = (out / "runs" / "flat_los" / c / "seed-1001" for c in ("baseline", "hlow"))
    # paired by construction: the tracker-only ablation reuses the same detections
    assert (base / "detections.parquet").read_bytes() == (hlow / "detections.parquet").read_bytes()
    tb, th = pd.read_parquet(base / "tracks.parquet"), pd.read_parquet(hlow / "tracks.parquet")
    assert not np.allclose(tb.x_m.to_numpy()[:3], th.x_m.to_numpy()[:3])

    assert runner.invoke(app, ["aggregate", "--out", str(out)]).exit_code == 0
    tpl = str(ROOT / "templates")
    res = runner.invoke(app, ["render-tex", "--out", str(out), "--templates", tpl])
    assert res.exit_code == 1 and "CAMPnlosLos" in res.output  # no NLOS run: missing, listed
    hint = next(ln for ln in res.output.splitlines() if "campaign(s) with no runs" in ln)
    absent = hint.split(": ", 1)[1].split(" (")[0].split(", ")
    assert "nlos" in absent and "multi_uav" in absent and "flat_los" not in absent  # what would fill them
    res = runner.invoke(app, ["render-tex", "--out", str(out), "--templates", tpl, "--allow-missing"])
    assert res.exit_code == 0
    tex = out / "tex" / "campaign_numbers.tex"
    assert _macro(tex, "CAMPnlosLos") == "\\textbf{??}"
    truth = pd.read_parquet(base / "truth.parquet")
    det = pd.read_parquet(base / "detections.parquet")
    m, _ = measurement_metrics(truth, det)
    assert _macro(tex, "CAMPflatRangeR") == f"{m['range_rmse_m']:.2f}"
    # the measurement family's stored rows altered behind run.yaml's hash are refused, not gathered
    rows_file = base / "metrics.measurement.parquet"
    rows = pd.read_parquet(rows_file)
    rows.loc[rows.metric == "range_rmse_m", "value"] += 5.0
    rows.to_parquet(rows_file, index=False)
    res = runner.invoke(app, ["aggregate", "--out", str(out)])
    assert res.exit_code == 2 and "metrics.measurement.parquet altered since the run" in res.output
    # an altered stage artifact is one `isac run` sees too: it recomputes the run from there
    det.loc[det["rank"] == 0, "excess_range_m"] += 5.0
    det.to_parquet(base / "detections.parquet", index=False)
    m2, _ = measurement_metrics(truth, det)
    assert abs(m2["range_rmse_m"] - m["range_rmse_m"]) > 1.0
    # `isac run` sees the mismatch and recomputes the run; the numbers come back from the runs
    assert runner.invoke(app, ["run", str(_mini_campaign(tmp_path)), "--out", str(out), "--jobs", "1"]).exit_code == 0
    assert runner.invoke(app, ["aggregate", "--out", str(out)]).exit_code == 0
    runner.invoke(app, ["render-tex", "--out", str(out), "--templates", tpl, "--allow-missing"])
    assert _macro(tex, "CAMPflatRangeR") == f"{m['range_rmse_m']:.2f}"
    assert _macro(out / "tex" / "primary_accuracy.tex", "CAMPFlatPrimaryRmse") != "\\textbf{??}"


def test_ospa_matches_stone_soup():
    pytest.importorskip("stonesoup")
    from datetime import datetime

    from stonesoup.measures import Euclidean
    from stonesoup.metricgenerator.ospametric import OSPAMetric
    from stonesoup.types.state import State

    now = datetime(2026, 1, 1)
    rng = np.random.default_rng(3)
    metric = OSPAMetric(c=20.0, p=2, measure=Euclidean())
    for m, n in ((1, 2), (3, 3), (4, 1)):
        est, truth = rng.uniform(-30, 30, (m, 2)), rng.uniform(-30, 30, (n, 2))
        ref = metric.compute_OSPA_distance([State(e.reshape(2, 1), timestamp=now) for e in est],
                                           [State(t.reshape(2, 1), timestamp=now) for t in truth])
        assert ospa(est, truth) == pytest.approx(ref.value)


def test_excess_kurtosis_against_the_analytic_values():
    from isac_cli.metrics.run_metrics import excess_kurtosis

    rng = np.random.default_rng(5)
    n = 40_000
    # Gaussian 0 (estimator sd sqrt(24 / n) = 0.024), uniform -1.2, Laplace +3 (its sd ~ 0.1 at this n)
    assert abs(excess_kurtosis(rng.standard_normal(n))) < 5 * np.sqrt(24 / n)
    assert excess_kurtosis(rng.uniform(-1, 1, n)) == pytest.approx(-1.2, abs=0.05)
    assert excess_kurtosis(rng.laplace(0, 1, n)) == pytest.approx(3.0, abs=0.5)
    assert np.isnan(excess_kurtosis(np.ones(20))) and np.isnan(excess_kurtosis(rng.standard_normal(5)))

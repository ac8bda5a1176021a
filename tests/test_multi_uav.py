"""Several UAVs (issue 21): MOTA / MOTP / purity / time to track / GOSPA per target against
motmetrics and hand-computed cases, the declared geometry of the multi-UAV campaigns, and two
UAVs through the whole pipeline."""

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from isac_cli.campaign.manifest import load_campaign
from isac_cli.cli import app
from isac_cli.families.multi_uav.design import profile, unresolved_fraction, worst_pairs
from isac_cli.metrics.identity import candidates_by_distance, clear_mot
from isac_cli.metrics.mot import gospa_per_target, mota_motp, time_to_track_s, track_purity
from conftest import ROOT, mot_scenario

runner = CliRunner()


def test_mota_motp_agree_with_motmetrics():
    mm = pytest.importorskip("motmetrics")
    rng = np.random.default_rng(4)
    for _ in range(15):
        o, h = mot_scenario(rng, num_targets=3, frames=30, spacing_m=12.0, sigma_m=4.0, new_identity_p=0.1,
                            clutter_p=0.45)
        acc = mm.MOTAccumulator(auto_id=False)
        for f in range(30):
            og, hg = o[o.cpi == f], h[h.cpi == f]
            d = np.hypot(og.x_m.to_numpy()[:, None] - hg.x_m.to_numpy()[None],
                         og.y_m.to_numpy()[:, None] - hg.y_m.to_numpy()[None])
            d[d > 9.0] = np.nan
            acc.update(og.target.to_numpy(), hg.identity.to_numpy(), d, frameid=f)
        ref = mm.metrics.create().compute(acc, metrics=["mota", "motp", "num_misses", "num_false_positives",
                                                        "num_switches", "num_objects"], name="x")
        cand = candidates_by_distance(o, h, 9.0)
        got = mota_motp(o, h[["cpi", "identity"]], cand, clear_mot(o, cand))
        assert got["gt"] == ref.num_objects.iloc[0] and got["fn"] == ref.num_misses.iloc[0]
        assert got["fp"] == ref.num_false_positives.iloc[0] and got["id_switches"] == ref.num_switches.iloc[0]
        assert got["mota"] == pytest.approx(float(ref.mota.iloc[0]), abs=1e-12)
        assert got["motp_m"] == pytest.approx(float(ref.motp.iloc[0]), abs=1e-9)


def test_purity_and_time_to_track_by_hand():
    # track 7 follows a for 6 CPIs, then b for 2; track 8 follows b for 4; a is first observable at CPI 0,
    # b at CPI 1 and first matched at CPI 3
    m = pd.DataFrame([(c, "a", 7) for c in range(6)] + [(c, "b", 7) for c in (6, 7)] + [(c, "b", 8) for c in (3, 4, 5)]
                     + [(1, "b", None), (2, "b", None)], columns=["cpi", "target", "identity"])
    m["switch"] = False
    pooled, per = track_purity(m)
    assert per == {7: 6 / 8, 8: 1.0}
    assert pooled == pytest.approx((6 + 3) / (8 + 3))
    objects = m[["cpi", "target"]]
    t = time_to_track_s(objects, m, {c: 0.64 * c for c in range(8)})
    assert t["a"] == 0.0 and t["b"] == pytest.approx(0.64 * 2)


def test_gospa_per_target_by_hand():
    """CPI 0: two targets, one estimate 3 m from the first (localisation 9, one missed c^2/2 = 200);
    CPI 1: one target, no estimate (missed 200), one false estimate far away (false 200)."""
    truth = {0: np.array([[0.0, 0.0], [50.0, 0.0]]), 1: np.array([[0.0, 0.0]])}
    est = {0: np.array([[3.0, 0.0]]), 1: np.array([[90.0, 90.0]])}
    g = gospa_per_target(truth, est, [0, 1], 20.0)
    per_cpi = [(9 + 200) / 2, (200 + 200) / 1]
    assert g["gospa_per_target_m"] == pytest.approx(np.sqrt(np.mean(per_cpi)))
    assert g["gospa_localisation_per_target_m"] == pytest.approx(np.sqrt(np.mean([9 / 2, 0])))
    assert g["gospa_missed_per_target_m"] == pytest.approx(np.sqrt(np.mean([200 / 2, 200])))
    assert g["gospa_false_per_target_m"] == pytest.approx(np.sqrt(np.mean([0, 200])))
    parts = sum(g[f"gospa_{k}_per_target_m"] ** 2 for k in ("localisation", "missed", "false"))
    assert parts == pytest.approx(g["gospa_per_target_m"] ** 2)


def _paths(campaign, configuration):
    cfg = load_campaign(ROOT / "campaigns" / f"{campaign}.yaml").configs[configuration]
    return [(t.trajectory.start_m, t.trajectory.end_m) for t in cfg.targets], cfg


def test_multi_uav_scenes_are_nested_and_resolved_as_declared():
    """The k-UAV scenes are prefixes of the eight; no pair of the 2- and 4-UAV scenes ever shares
    an NMS cell; the 8-UAV scene's worst pair does in 22 % of the CPIs (the manifest's notes);
    the h55 twins keep the ground tracks at the 55 m height prior."""
    eight, cfg = _paths("multi_uav", "n8")
    for k in (1, 2, 4):
        assert _paths("multi_uav", f"n{k}")[0] == eight[:k]
    w = worst_pairs(eight)
    assert w[2] == 0.0 and w[4] == 0.0 and 0.2 < w[8] < 0.23
    h55, _ = _paths("multi_uav", "n8_h55")
    assert [(a[:2], b[:2]) for a, b in h55] == [(a[:2], b[:2]) for a, b in eight]
    assert {a[2] for a, _ in h55} == {55.0}
    # the NMS cell of the design is the manifest's: 13 range bins, 4 Doppler bins
    s = cfg.sensing
    assert (s.nms_range_radius_bins, s.nms_doppler_radius_bins, s.range_window) == (13, 4, "hann")
    assert cfg.tracker.id_policy == "unique"


def test_crossing_pair_is_separated_in_doppler_and_the_mirror_pair_never():
    (a, b), _ = _paths("crossing", "gnn")
    pa, pb = profile(np.array(a[0]), np.array(a[1])), profile(np.array(b[0]), np.array(b[1]))
    assert unresolved_fraction(pa, pb) == 0.0
    (m1, m2), _ = _paths("crossing", "mirror")
    qa, qb = profile(np.array(m1[0]), np.array(m1[1])), profile(np.array(m2[0]), np.array(m2[1]))
    assert unresolved_fraction(qa, qb) == 1.0  # one NMS cell at every CPI
    assert np.abs(qa[0] - qb[0]).max() < 5.2 and np.abs(qa[1] - qb[1]).max() < 0.12  # the notes' figures


def test_two_uavs_through_the_pipeline_get_two_pure_tracks(tmp_path):
    """Two echoes, two detections per CPI, two tracks that each stay on their UAV (ideal profile)."""
    base = yaml.safe_load((ROOT / "campaigns" / "multi_uav.yaml").read_text())
    m = {"extends": str(ROOT / "campaigns" / "multi_uav.yaml"), "campaign": "two", "seeds": [3], "num_cpi": 24,
         "metrics": {"families": ["multi_target"]},
         "configurations": {"n2": {"targets": base["configurations"]["n2"]["targets"]}}}
    p = tmp_path / "two.yaml"
    p.write_text(yaml.safe_dump(m))
    res = runner.invoke(app, ["run", str(p), "--out", str(tmp_path / "o"), "--jobs", "1", "--allow-outside"])
    assert res.exit_code == 0, res.output
    d = tmp_path / "o" / "runs" / "two" / "n2" / "seed-3"
    det = pd.read_parquet(d / "detections.parquet")
    assert det.groupby("cpi").size().median() == 2
    rows = pd.read_parquet(d / "metrics.multi_target.parquet")
    pooled = rows[rows.target == "*"].set_index("metric").value
    per = rows[rows.target != "*"].pivot(index="target", columns="metric", values="value")
    assert pooled["num_targets"] == 2 and pooled["track_purity"] == 1.0
    assert (per.matched_pct >= 90).all() and (per.id_switches == 0).all()
    assert pooled["tracked_targets"] == 2


def test_resolution_campaign_is_its_generator_and_pairs_are_apart_in_one_coordinate():
    from isac_cli.families.multi_uav.design import resolution_configurations, resolution_pair
    from isac_cli.geometry import excess_range, range_rate

    camp = load_campaign(ROOT / "campaigns" / "resolution.yaml")
    num = next(iter(camp.configs.values())).numerology()
    cr, cd = num.range_resolution_m, num.doppler_resolution_mps
    raw = yaml.safe_load((ROOT / "campaigns" / "resolution.yaml").read_text())["configurations"]
    assert raw == resolution_configurations(cr, cd)
    g, u = np.array([-75.0, 0.0, 10.0]), np.array([55.0, 0.0, 1.5])
    for s in (1.0, 3.0):
        a, b, vb = resolution_pair("range", s, cr, cd)
        va = np.array([0.0, 2.0, 0.0])
        de = float(excess_range(b, g, u) - excess_range(a, g, u)) / cr
        dr = float(range_rate(b, vb, g, u) - range_rate(a, va, g, u)) / cd
        assert de == pytest.approx(s, rel=0.08) and abs(dr) < 1e-9  # first order: 3.16 cells at 3
        a, b, vb = resolution_pair("doppler", s, cr, cd)
        de = float(excess_range(b, g, u) - excess_range(a, g, u)) / cr
        dr = float(range_rate(b, vb, g, u) - range_rate(a, va, g, u)) / cd
        assert abs(dr) == pytest.approx(s, rel=0.05) and abs(de) < 0.1  # b is 0.5 m higher: its gradient differs


def test_resolution_family_by_hand():
    """Three CPIs: two detections each on its target; one detection 0.9 cells from a (one peak for
    the pair); two
    detections, one of them more than half a cell off its target."""
    from isac_cli.families.multi_uav.metrics import resolution_family
    from isac_cli.plugins import RunData
    from conftest import run_config

    cfg = run_config()
    num = cfg.numerology()
    cr, cd = num.range_resolution_m, num.doppler_resolution_mps
    truth = pd.DataFrame([(c, 0, k, 40.0 + 3 * cr * (k == "b"), -1.0) for c in range(3) for k in ("a", "b")],
                         columns=["cpi", "pair", "target", "excess_range_m", "range_rate_mps"])
    det = pd.DataFrame([(0, 0, 40.0 + 0.2 * cr, -1.0), (0, 0, 40.0 + 3 * cr, -1.0 + 0.3 * cd),
                        (1, 0, 40.0 + 0.9 * cr, -1.0),
                        (2, 0, 40.0, -1.0), (2, 0, 40.0 + 3 * cr, -1.0 + 0.8 * cd)],
                       columns=["cpi", "pair", "excess_range_m", "range_rate_mps"])

    run = RunData({}, cfg, {"truth": lambda: truth, "detections": lambda: det})
    rows = {r["metric"]: r["value"] for r in resolution_family(run).rows}
    assert rows["p_both"] == pytest.approx(1 / 3) and rows["cpis"] == 3 and rows["both_cpi"] == 1
    assert rows["separation_range_cells"] == pytest.approx(3.0) and rows["separation_rate_cells"] == 0.0
    assert rows["p_merged"] == pytest.approx(1 / 3)  # CPI 1: one detection within a cell of either


def test_measurement_metrics_score_each_target_by_its_own_detection():
    """Two targets, the stronger (rank 0) always the other one's: each target is scored by the
    detection nearest it, so both range errors are the small ones; with one target, rank 0."""
    from isac_cli.metrics.run_metrics import measurement_metrics

    rows = []
    for c in range(5):
        for k, (e, r) in enumerate(((40.0, 1.0), (70.0, -0.5))):
            rows.append(dict(cpi=c, t_s=0.64 * c, pair=0, target=f"t{k}", excess_range_m=e, range_rate_mps=r,
                             azimuth_deg=0.0, y_m=0.0, bistatic_angle_deg=60.0, visible=True, observable=True,
                             blind_zone=False))
    truth = pd.DataFrame(rows)
    det = pd.DataFrame([dict(cpi=c, pair=0, rank=rank, excess_range_m=e, range_rate_mps=r, azimuth_deg=0.0,
                             snr_db=20.0, cfar_margin_db=3.0, t_s=0.64 * c)
                        for c in range(5) for rank, (e, r) in enumerate(((70.4, -0.5), (40.3, 1.0)))])
    m0, _ = measurement_metrics(truth, det, target="t0")
    m1, _ = measurement_metrics(truth, det, target="t1")
    assert m0["range_rmse_m"] == pytest.approx(0.3) and m1["range_rmse_m"] == pytest.approx(0.4)
    one, _ = measurement_metrics(truth[truth.target == "t0"], det, target="t0")
    assert one["range_rmse_m"] == pytest.approx(30.4)  # one target: the strongest detection, as the paper scores

"""Detector characterization (paper Appendix Detector characterization and its CFAR comparison):
known answers for the Gamma(L) CFAR theory, the realized-P_FA / ROC arithmetic, the echo-scale
solver, Wilson intervals, the candidate export and the numbers-file templates."""

import re

import numpy as np
import pandas as pd
import pytest
from scipy.stats import binomtest

from isac_cli.campaign.manifest import load_campaign
from isac_cli.channel.emulator import ChannelEmulator
from isac_cli.config import CfarConfig, Numerology, RadioConfig, SensingConfig, SrsConfig
from isac_cli.families.detector import metrics as dm
from isac_cli.plugins import RunData
from isac_cli.metrics.stats import wilson_interval
from isac_cli.phy import cfar as cf
from isac_cli.phy.cfar_theory import (alpha_ca_gamma, alpha_os_gamma, monte_carlo_pfa_os, pfa_ca_gamma,
                                      pfa_os_gamma)
from isac_cli.phy.pipeline import SensingPipeline, calibration_offset_db
from conftest import ROOT, run_config

W = cf.CfarWindow()  # the paper's window: N_ref = 650, k = 488
K = cf.os_rank(W)


def _binomial_tol(p: float, n: int, sigmas: float = 4.5) -> float:
    return sigmas * np.sqrt(p * (1 - p) / n)


# -- Gamma(L) theory ---------------------------------------------------------------------------

def test_os_gamma_single_look_is_rohlings_product():
    for a in (1.0, 3.0, 6.71):
        assert pfa_os_gamma(a, W.num_ref, K, 1) == pytest.approx(cf.pfa_os(a, W.num_ref, K), rel=1e-8)
    # alpha = 1 is distribution-free: P(Y > X_(k)) = (N - k + 1) / (N + 1) for any i.i.d. cells
    for looks in (1, 4):
        assert pfa_os_gamma(1.0, W.num_ref, K, looks) == pytest.approx((W.num_ref - K + 1) / (W.num_ref + 1), rel=1e-7)


@pytest.mark.parametrize("n, k, trials", [(64, 48, 200_000), (650, 488, 40_000)])
def test_os_gamma_pfa_against_monte_carlo(n, k, trials):
    """Exact OS P_FA of 4-look cells against a Monte Carlo of synthetic Gamma(4) noise, at the
    threshold the theory puts at 1e-2 (tolerance: 4.5 binomial sigmas of the trial count)."""
    rng = np.random.default_rng(20240610 + n)
    alpha = alpha_os_gamma(1e-2, n, k, 4)
    assert pfa_os_gamma(alpha, n, k, 4) == pytest.approx(1e-2, rel=1e-6)
    mc = monte_carlo_pfa_os(alpha, n, k, 4, trials, rng)
    assert abs(mc - 1e-2) <= _binomial_tol(1e-2, trials)
    # the single-look closed form at the same nominal is a much larger multiplier (lighter Gamma(4) tails)
    assert cf.alpha_os(1e-2, n, k) > 1.5 * alpha


def test_ca_gamma_closed_form():
    n = W.num_ref
    for a in (2.0, 9.0):
        assert pfa_ca_gamma(a, n, 1) == pytest.approx((1 + a / n) ** -n, rel=1e-10)
    assert alpha_ca_gamma(1e-4, n, 1) == pytest.approx(cf.alpha_ca(1e-4, n), rel=1e-8)
    rng = np.random.default_rng(7)
    a, m = alpha_ca_gamma(1e-2, 64, 3), 200_000
    y = rng.gamma(3, size=m)
    s = rng.gamma(3 * 64, size=m)  # the sum of 64 i.i.d. Gamma(3) ring cells
    assert abs(np.mean(y > a * s / 64) - 1e-2) <= _binomial_tol(1e-2, m)


# -- ROC of CA-CFAR on synthetic exponential noise through the pipeline's own code --------------

def test_ca_cfar_roc_on_synthetic_exponential_noise():
    """P_FA: the pipeline's margin histogram of CA-CFAR on single-look exponential maps, read at
    a sweep of thresholds, against ``(1 + alpha/N)^-N``. P_D: Swerling-I cells of SNR s in the
    same ring statistic against ``(1 + alpha/(N (1 + s)))^-N``."""
    phy = SensingPipeline(SensingConfig(cfar=CfarConfig(kind="ca")), Numerology(RadioConfig(), SrsConfig()))
    rng = np.random.default_rng(11)
    rows = phy.local_rows
    counts = np.zeros(len(dm.EDGES_DB) - 1, np.int64)
    for _ in range(24):
        p = rng.exponential(size=(len(phy.map_bins), 128)).astype(np.float32)
        counts += phy.margin_histogram(p, rows)
    n = int(counts.sum())
    tail = dm.tail_counts(counts)
    for t_db in (3.0, 5.0, 7.0, 8.0):
        a = 10 ** (dm.EDGES_DB[dm.edge_index(t_db)] / 10)
        want = (1 + a / W.num_ref) ** -W.num_ref
        got = tail[dm.edge_index(t_db)] / n
        assert abs(got - want) <= _binomial_tol(want, n) + 1e-12, (t_db, got, want)
    # detection axis: the registered CA reduction of ring values with a Swerling-I test cell
    m, snr = 50_000, 10.0
    ring = rng.exponential(size=(m, W.num_ref))
    cell = rng.exponential(1 + snr, size=m)
    stat = cf.DETECTORS.get("ca").reduce_ring(ring, W, K)
    for a in (10.0, 30.0, 60.0):
        want = (1 + a / (W.num_ref * (1 + snr))) ** -W.num_ref
        assert abs(np.mean(cell > a * stat) - want) <= _binomial_tol(want, m)


# -- realized-P_FA arithmetic and the detector_pfa family --------------------------------------

def _margins_table(counts: np.ndarray) -> pd.DataFrame:
    nz = np.flatnonzero(counts)
    return pd.DataFrame({"pair": 0, "margin_lo_db": dm.EDGES_DB[nz], "count": counts[nz]})


def _absent_run(counts, seed, calib_seeds, num_cfar_cells=0):
    cfg = run_config(targets=[], num_cpi=4, sensing={"export_margins": True, "cfar": {
        "threshold_mode": "calibrated", "offset_db": -2.82, "calibration_seeds": calib_seeds}})
    tables = {"margins": _margins_table(counts), "cpi": pd.DataFrame({"cpi": [0], "pair": [0], "num_cfar_cells": [num_cfar_cells]})}
    return RunData({"campaign": "t", "configuration": "baseline", "seed": seed}, cfg,
                   {k: (lambda v=v: v) for k, v in tables.items()})


def test_detector_pfa_family_counts_and_learning_split():
    cfg = _absent_run(np.zeros(1), 1, []).config
    thr = dm.thresholds_db(cfg)
    counts = np.zeros(len(dm.EDGES_DB) - 1, np.int64)
    i0, ic = dm.edge_index(0.0), dm.edge_index(thr["calibrated"])
    counts[i0 - 10] = 700_000  # below every threshold
    counts[i0 + 3] = 299_000  # above alpha = 1 only
    counts[ic] = 100  # exactly at the calibrated edge
    counts[ic - 1] = 5  # just below it
    counts[dm.edge_index(thr["closed_form"]) + 2] = 2  # above the closed form
    n = counts.sum()
    rows = {r["metric"]: r["value"] for r in dm.detector_pfa_family(_absent_run(counts, 5, [1, 2], 107)).rows}
    assert rows["heldout_cells"] == n and rows["heldout_runs"] == 1 and "learn_cells" not in rows
    assert rows["heldout_pfa_empirical"] == pytest.approx((299_000 + 107) / n)
    assert rows["heldout_pfa_calibrated"] == pytest.approx(102 / n)
    assert rows["heldout_pfa_cal_below"] == pytest.approx(107 / n)
    assert rows["heldout_pfa_closed_form"] == pytest.approx(2 / n)
    assert rows["heldout_pfa_configured"] == pytest.approx(107 / n)  # the exact CFAR decisions of cpi.parquet
    lo, hi = wilson_interval(102, int(n))
    assert (rows["heldout_pfa_calibrated_lo"], rows["heldout_pfa_calibrated_hi"]) == pytest.approx((lo, hi))
    learn = {r["metric"]: r["value"] for r in dm.detector_pfa_family(_absent_run(counts, 2, [1, 2])).rows}
    assert "learn_cells" in learn and "heldout_cells" not in learn
    # the learned edge is the pipeline's calibration rule
    a_cf = dm.detector_of(cfg).alpha_closed_form(1e-4)
    assert learn["run_learned_offset_db"] == pytest.approx(calibration_offset_db(counts, a_cf, 1e-4), abs=1e-9)
    pooled = {r["metric"]: r["value"] for r in dm.detector_pfa_pooled(
        [_absent_run(counts, 1, [1, 2]), _absent_run(counts, 2, [1, 2]), _absent_run(counts, 3, [1, 2])]).rows}
    assert pooled["learn_runs"] == 2 and pooled["heldout_runs"] == 1 and pooled["learn_cells"] == 2 * n
    assert pooled["learned_offset_db"] == pytest.approx(calibration_offset_db(2 * counts, a_cf, 1e-4), abs=1e-9)


def test_margin_counts_roundtrip():
    counts = np.zeros(len(dm.EDGES_DB) - 1, np.int64)
    counts[[0, 17, 1200, len(counts) - 1]] = [3, 1, 8, 2]
    t = pd.concat([_margins_table(counts), _margins_table(counts).assign(pair=1)])
    assert np.array_equal(dm.margin_counts(t), 2 * counts)
    assert dm.tail_counts(counts)[0] == counts.sum() and dm.tail_counts(counts)[-1] == 0


# -- P_D, ROC and censoring arithmetic ---------------------------------------------------------

def test_detection_table_and_range_bins():
    cfg = run_config()
    gates = dm.Gates.from_config(cfg)
    cell = cfg.numerology().range_resolution_m
    truth = pd.DataFrame({"cpi": range(6), "pair": 0, "target": "uav1", "y_m": 0.0, "observable": [True] * 5 + [False],
                          "excess_range_m": [41.0, 42.0, 49.0, 60.0, 61.0, 62.0], "range_rate_mps": 1.0})
    det = pd.DataFrame({"cpi": [0, 0, 2, 3, 5], "pair": 0, "range_rate_mps": [1.0, 1.0, 1.0 + 2 * gates.on_target_rate_mps, 1.0, 1.0],
                        "excess_range_m": [41.5, 80.0, 49.0, 60.0, 62.0], "snr_db": [20.0, 30.0, 25.0, 18.0, 40.0]})
    t = dm.detection_table(truth, det, gates)
    assert t.detected.tolist() == [True, False, False, True, False]  # cpi 2: off in rate; cpi 5 not observable
    assert t.echo_snr_db.iloc[0] == 20.0  # the on-target detection, not the stronger off-target one
    m = dm.pd_metrics(t, cell)
    assert (m["observable_cpi"], m["detected_cpi"], m["pd"]) == (5, 2, pytest.approx(0.4))
    b = np.floor(np.array([41.0, 42.0, 49.0, 60.0, 61.0]) / cell).astype(int)
    near, far = b == b.min(), b == b.max()
    assert m["range_near_cpi"] == near.sum() and m["pd_range_near"] == pytest.approx(np.array([1, 0, 0, 1, 0])[near].mean())
    assert m["range_far_lo_m"] == pytest.approx(b.max() * cell) and m["range_far_cpi"] == far.sum()


def test_pd_at_edges_with_censoring():
    roc = pd.DataFrame({"onmax_db": [10.0, 5.0, -np.inf, -np.inf], "censor_db": [2.0, 2.0, 3.0, 1.0]})
    idx = np.array([dm.edge_index(v) for v in (0.5, 2.0, 4.0, 7.0, 12.0)])
    det, cens = dm.pd_at_edges(roc, idx)
    assert det.tolist() == [2, 2, 2, 1, 0]
    assert cens.tolist() == [2, 1, 0, 0, 0]  # unlisted CPIs are undecidable at or below their 512th margin


# -- echo-scale solver: the rendered echo lands on the requested RCS -----------------------------

def test_rendered_echo_lands_on_each_requested_rcs(flat_scene):
    camp = load_campaign(ROOT / "campaigns" / "detector_pd.yaml")
    for name, cfg in camp.configs.items():
        em = ChannelEmulator(cfg.scenario(), camp.scene)
        want = cfg.targets[0].rcs.rcs_dbsm
        assert abs(dm.rendered_rcs_dbsm(em) - want) < 0.1, name


def test_echo_scale_solver_from_a_sphere(flat_scene):
    """Solve the amplitude factor g that takes the 3 m sphere's rendered echo to a requested mean
    bistatic RCS, apply g^2 to the echo, re-render and invert: lands within 0.1 dB."""
    traj = dict(kind="transit", start_m=[27, -40, 55], end_m=[27, 42, 55], speed_mps=2.0)
    sphere = run_config(targets=[dict(name="uav1", trajectory=traj, rcs=dict(kind="sphere", radius_m=3.0))])
    em = ChannelEmulator(sphere.scenario(), flat_scene)
    assert dm.rendered_rcs_dbsm(em) == pytest.approx(10 * np.log10(np.pi * 9 * 0.81), abs=0.01)
    for want in (-20.0, 0.0, 20.0):
        g = dm.echo_scale_for_rcs(em, want)
        scaled = run_config(targets=[dict(name="uav1", trajectory=traj, rcs=dict(
            kind="explicit", rcs_dbsm=float(10 * np.log10(em.rcs_m2[0] * g ** 2))))])
        assert abs(dm.rendered_rcs_dbsm(ChannelEmulator(scaled.scenario(), flat_scene)) - want) < 0.1


def test_rendered_rcs_uses_the_taps_the_channel_carries(flat_scene):
    cfg = run_config(num_cpi=2)
    em = ChannelEmulator(cfg.scenario(), flat_scene)
    c = 1
    h = em.true_channel(c)[0] - em.pairs[0].h_static[:, :, None, :]  # echo only [rx, tx, occ, tone]
    t = em.occasion_times(c)
    pos, _ = em.trajectories[0].state(t)
    pc = em.pairs[0]
    e = em.tracer.echo_paths(pc.tx.positions_m, em.rx.positions_m, pc.tx.centre_m, em.rx.centre_m, pos, em.rcs_m2[0])
    tap_power = np.mean(np.abs(h) ** 2, axis=-1)  # one tap: flat in frequency
    assert np.allclose(tap_power, np.abs(e.gain.transpose(1, 2, 0)) ** 2, rtol=1e-6)
    assert dm.rendered_rcs_dbsm(em, times_s=t) == pytest.approx(13.9, abs=1e-6)


# -- Wilson intervals --------------------------------------------------------------------------

@pytest.mark.parametrize("k, n", [(0, 10), (3, 10), (64, 64), (102, 2_293_760), (0, 2_293_760), (187, 192)])
def test_wilson_interval_against_scipy_and_formula(k, n):
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    lo, hi = wilson_interval(k, n)
    assert (lo, hi) == pytest.approx((ci.low, ci.high), rel=1e-12, abs=1e-15)
    z, p = 1.959963984540054, k / n
    mid, half = (p + z * z / (2 * n)) / (1 + z * z / n), z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    assert (lo, hi) == pytest.approx((mid - half, mid + half), rel=1e-9, abs=1e-12)
    r = dm.rate(k, n)
    assert (r["p"], r["lo"], r["hi"]) == pytest.approx((p, lo, hi))


# -- candidate export --------------------------------------------------------------------------

def test_candidate_export_is_the_top_n_raw_margins():
    rng = np.random.default_rng(3)
    base = dict(cfar=CfarConfig(kind="os"), export_margins=True)
    num = Numerology(RadioConfig(), SrsConfig())
    phy = SensingPipeline(SensingConfig(**base, export_candidates=40), num)
    p = rng.gamma(4, size=(len(phy.map_bins), 128)).astype(np.float32)
    p[40, 70] *= 1e3
    rows = phy.local_rows
    ref = np.asarray(phy.detector.statistic(p, rows), np.float64)
    assert np.array_equal(phy.gated_statistic(p, rows), ref)  # fast exact OS statistic
    m = 10 * np.log10(p[rows] / ref)
    c = phy.candidates(p, rows, phy.map_bins, 4)
    order = np.argsort(-m.ravel(), kind="stable")[:40]
    assert np.allclose(c["cand_margin_db"], m.ravel()[order])
    assert np.all(np.diff(c["cand_margin_db"]) <= 0)
    assert c["cand_range_bin"][0] == phy.map_bins[40] and c["cand_doppler_bin"][0] == 70
    noise = phy.noise_estimate(p, np.array([40]), np.array([70]), 4)[0]
    assert c["cand_snr_db"][0] == pytest.approx(10 * np.log10(p[40, 70] / noise))


def test_default_sensing_exports_nothing_new(flat_scene):
    cfg = run_config(num_cpi=1)
    em = ChannelEmulator(cfg.scenario(), flat_scene)
    h = em.cpi(0, 1)[0][0]
    _, diag = SensingPipeline.from_config(cfg).process(h, 0, 0, 0.32)
    assert not any(k.startswith("cand_") or k == "_margin_hist" for k in diag)
    cfg2 = run_config(num_cpi=1, sensing={"export_candidates": 8})
    _, diag2 = SensingPipeline.from_config(cfg2).process(h, 0, 0, 0.32)
    assert len(diag2["cand_margin_db"]) == 8 and {k for k in diag2 if not k.startswith("cand_")} == set(diag)


# -- manifests and templates -------------------------------------------------------------------

def test_calibrated_manifests_state_the_learned_offset():
    """Every calibrated detector states the offset detector_pfa.yaml learns under the same profile
    (its configuration for ideal, its twin for testbed: learned on the profile's own calibration
    seeds; render-tex verifies it against the pooled learning histogram), and the two differ."""
    pfa = load_campaign(ROOT / "campaigns" / "detector_pfa.yaml").configs
    src = {"ideal": pfa["baseline"].sensing.cfar, "testbed": pfa["baseline_testbed"].sensing.cfar}
    assert all(s.threshold_mode == "calibrated" and s.calibration_seeds for s in src.values())
    assert src["ideal"].offset_db != src["testbed"].offset_db
    for name in ("detector_pd", "detector_speed", "flat_los"):
        for conf, cfg in load_campaign(ROOT / "campaigns" / f"{name}.yaml").configs.items():
            c = cfg.sensing.cfar
            if c.threshold_mode == "calibrated":  # only ideal and testbed configurations are calibrated
                s = src[cfg.impairments.profile]
                assert (c.offset_db, c.calibration_seeds) == (s.offset_db, s.calibration_seeds), (name, conf)


def test_cfar_table_layout(tmp_path):
    """The paper's CFAR table: one tabular, rows CA / OS / GO, four value columns each."""
    from isac_cli.report.aggregate import TIDY_COLUMNS
    from isac_cli.report.render import render_all

    render_all(pd.DataFrame(columns=TIDY_COLUMNS), ROOT / "templates", tmp_path)
    text = (tmp_path / "cfar_table.tex").read_text()
    rows = re.findall(r"^(CA|OS|GO) &(.*)\\\\$", text, re.M)
    assert [r[0] for r in rows] == ["CA", "OS", "GO"] and all(r[1].count("&") == 3 for r in rows)
    assert text.count(r"\begin{tabular}{lcccc}") == 1 and text.rstrip().endswith(r"\end{tabular}")

"""Planar-array elevation study (paper Appendix "Elevation sensing with a planar array"):
the separable estimator, the phase-ramp coherence, the angle and altitude metrics, the
manifests and the numbers-file templates. Known answers only; the campaigns are not run here."""

import re

import numpy as np
import pandas as pd
import pytest

from isac_cli.campaign.manifest import load_campaign
from isac_cli.campaign.stages import stage_keys
from isac_cli.geometry import element_positions
from isac_cli.plugins import RunData, compute_family
from isac_cli.metrics.run_metrics import Gates
from isac_cli.phy.aoa import dual_phase_ramp_upa, interferometric_ula
from isac_cli.families.upa.altitude import altitude_metrics, nees6
from isac_cli.families.upa.metrics import ANGLE_SPLIT, angle_errors, angle_metrics, phase_ramp_coherence
from conftest import ROOT, run_config

MACRO = re.compile(r"\\newcommand\{\\([A-Za-z]+)\}")


def plane_wave(num_rows, num_cols, az, el, spacing=0.5, gain=1.0 + 0j):
    """Far-field snapshot ``[..., element]`` of an arrival from (az, el) [rad] at a y-z array."""
    pos = element_positions(num_rows, num_cols, spacing, "y")  # in wavelengths
    u = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=-1)
    return gain * np.exp(2j * np.pi * (u @ pos.T))


@pytest.mark.parametrize("shape", [(2, 4), (4, 2), (3, 5)])
def test_separable_estimator_recovers_az_el_noiseless(shape):
    """Noiseless synthetic snapshots: az and el to 1e-6 rad over the field of view, any common gain."""
    rows, cols = shape
    az, el = np.meshgrid(np.radians(np.linspace(-60, 60, 25)), np.radians(np.linspace(-40, 60, 21)))
    gain = 3e-4 * np.exp(1j * 2.1)
    a = plane_wave(rows, cols, az, el, gain=gain)
    az_hat, el_hat = dual_phase_ramp_upa(a, rows, cols)
    assert np.max(np.abs(az_hat - az)) < 1e-6 and np.max(np.abs(el_hat - el)) < 1e-6


def test_one_row_is_the_interferometric_ula_and_measures_the_cone_angle():
    az, el = np.radians(20.0), np.radians(25.0)
    a = plane_wave(1, 4, az, el)
    az_hat, el_hat = dual_phase_ramp_upa(a, 1, 4)
    assert np.isnan(el_hat) and az_hat == pytest.approx(float(interferometric_ula(a)), abs=1e-15)
    assert az_hat == pytest.approx(np.arcsin(np.sin(az) * np.cos(el)), abs=1e-9)  # not the azimuth


def test_phase_ramp_coherence_known_answers():
    a = plane_wave(2, 4, np.radians(-17.0), np.radians(31.0), gain=0.2j)
    rows, cols = phase_ramp_coherence(a, 2, 4)
    assert rows == pytest.approx(1.0, abs=1e-12) and cols == pytest.approx(1.0, abs=1e-12)
    # one column's upper element flipped: its row-to-row step turns by pi, |3 - 1| / 4 = 1/2
    b = a.copy()
    b[4 + 2] *= -1
    assert phase_ramp_coherence(b, 2, 4)[0] == pytest.approx(0.5, abs=1e-12)
    # a per-row gain (same step for every column) leaves it at 1; one row: NaN
    assert phase_ramp_coherence(a * np.repeat([1.0, 3.0 * np.exp(0.4j)], 4), 2, 4)[0] == pytest.approx(1.0, abs=1e-12)
    assert np.isnan(phase_ramp_coherence(a[:4], 1, 4)[0])


def _tables(az_err_deg, el_err_deg, ys):
    n = len(ys)
    x = 27.0 + 0 * ys
    az_t = np.degrees(np.arctan2(ys, x + 75.0))
    el_t = np.full(n, 20.0)
    truth = pd.DataFrame({"cpi": np.arange(n), "t_s": np.arange(n) * 0.64, "target": "uav1", "pair": 0, "x_m": x,
                          "y_m": ys, "z_m": 55.0, "vx_mps": 0.0, "vy_mps": 2.0, "vz_mps": 0.0,
                          "excess_range_m": 50.0, "range_rate_mps": 1.0, "azimuth_deg": az_t, "elevation_deg": el_t,
                          "bistatic_angle_deg": 90.0, "visible": True, "blind_zone": False, "observable": True,
                          "rcs_dbsm": 0.0})
    det = pd.DataFrame({"cpi": np.arange(n), "t_s": truth.t_s, "pair": 0, "rank": 0, "excess_range_m": 50.3,
                        "range_rate_mps": 1.01, "azimuth_deg": az_t + az_err_deg, "elevation_deg": el_t + el_err_deg,
                        "snr_db": 30.0, "cfar_margin_db": 20.0, "range_bin": 41, "doppler_bin": 70})
    return truth, det


def test_angle_errors_split_and_rmse():
    ys = np.array([-40.0, -30.0, -5.0, 0.0, 5.0, 20.0, 35.0, 41.0])
    az_e = np.array([0.3, -0.3, 0.1, -0.1, 0.1, 9.0, 0.4, -0.4])
    el_e = np.array([0.2, -0.2, 2.0, -2.0, 2.0, 9.0, 0.2, -0.2])
    truth, det = _tables(az_e, el_e, ys)
    # a rank-0 detection 40 m off in range is not on target: not scored
    det.loc[5, "excess_range_m"] = 90.0
    e = angle_errors(truth, det, Gates())
    assert list(e.cpi) == [0, 1, 2, 3, 4, 6, 7]
    seg = ANGLE_SPLIT.segment(e.azimuth_true_deg)
    assert list(seg) == ["endfire", "endfire", "broadside", "broadside", "broadside", "endfire", "endfire"]
    m = angle_metrics(e)
    assert m["aoa_endfire_azimuth_rmse_deg"] == pytest.approx(np.sqrt(np.mean([0.09, 0.09, 0.16, 0.16])))
    assert m["aoa_endfire_elevation_rmse_deg"] == pytest.approx(0.2)
    assert m["aoa_broadside_elevation_rmse_deg"] == pytest.approx(2.0) and m["aoa_broadside_num_scored"] == 3
    assert m["aoa_elevation_bias_deg"] == pytest.approx(2.0 / 7) and m["aoa_rank0_pct"] == 100.0


def _scored(dz, P=None):
    n = len(dz)
    cov = [list((np.eye(6) if P is None else P).ravel())] * n
    return pd.DataFrame({"cpi": np.arange(n), "dx": 3.0, "dy": -4.0, "dz": dz, "z_m": 55.0 + np.asarray(dz),
                         "vx_mps": 0.5, "vx_mps_true": 0.0, "vy_mps": 2.0, "vy_mps_true": 2.0, "vz_mps": 0.0,
                         "vz_mps_true": 0.0, "cov": cov})


def test_altitude_metrics_known_values():
    s = _scored(np.array([1.0, -1.0, 2.0, 2.0]))
    m = altitude_metrics(s, observable_cpi=5)
    assert m["height_rmse_m"] == pytest.approx(np.sqrt(10 / 4)) and m["height_bias_m"] == pytest.approx(1.0)
    assert m["horizontal_rmse_m"] == pytest.approx(5.0) and m["final_altitude_m"] == 57.0
    assert m["position_rmse_m"] == pytest.approx(np.sqrt(25 + 10 / 4)) and m["altitude_continuity_pct"] == 80.0
    # NEES with P = I is |e|^2; with P = diag(4) a quarter of it
    e2 = 9 + 16 + 0.25 + np.array([1.0, 1.0, 4.0, 4.0])
    assert np.allclose(nees6(s), e2) and np.allclose(nees6(_scored(s.dz, 4 * np.eye(6))), e2 / 4)


def test_coherence_recompute_matches_the_reported_angles(flat_scene):
    """The snapshot a detection's angles came from is recomputed bit-for-bit from config and seed."""
    from isac_cli.campaign.stages import compute_sensing
    from isac_cli.channel.emulator import ChannelEmulator

    cfg = run_config(gnb={"array": {"kind": "upa", "num_rows": 2, "num_cols": 4}}, num_cpi=3,
                     impairments={"cfo_hz": 1.5})
    sens = compute_sensing(cfg.scenario(), cfg.sensing, flat_scene, 11, None)
    truth = ChannelEmulator(cfg.scenario(), flat_scene).truth()
    rec = {"campaign": "t", "configuration": "c", "seed": 11, "scene": flat_scene.model_dump(mode="json")}
    run = RunData(rec, cfg, {"truth": lambda: truth, "detections": lambda: sens["detections"]})
    res = compute_family("upa_coherence", run)
    m = {r["metric"]: r["value"] for r in res.rows}
    assert m["recompute_max_err_deg"] < 1e-3  # float32 wire rounding of the reported angles
    assert 0.9 < m["coherence_floor_rank0"] <= 1.0 and m["coherence_loss_max_rank0"] == pytest.approx(
        1 - m["coherence_floor_rank0"])


def test_upa_manifest_is_the_multistatic_cells():
    """upa/baseline and upa/ula are multistatic/upa_1ue and ula_1ue: same stage keys (shared runs)."""
    upa, ms = load_campaign(ROOT / "campaigns" / "upa.yaml"), load_campaign(ROOT / "campaigns" / "multistatic.yaml")
    for a, b in (("baseline", "upa_1ue"), ("ula", "ula_1ue")):
        assert stage_keys(upa.configs[a], upa.scene, 1001) == stage_keys(ms.configs[b], ms.scene, 1001)
    assert upa.header.seeds == ms.header.seeds and len(upa.header.seeds) == 5
    # each cell's testbed twin is the one render-tex --profile testbed reads
    from isac_cli.report.macros import profile_twin

    confs = {"upa": {n: c.model_dump(mode="json") for n, c in upa.configs.items()},
             "multistatic": {n: c.model_dump(mode="json") for n, c in ms.configs.items()}}
    assert profile_twin(confs, "upa", "baseline", "testbed") == "testbed"
    assert profile_twin(confs, "upa", "ula", "testbed") == "ula_testbed"
    for cell in ("ula_1ue", "ula_2ue", "upa_1ue", "upa_2ue"):
        assert profile_twin(confs, "multistatic", cell, "testbed") == f"{cell}_testbed"
    c = upa.configs["baseline"]
    assert (c.gnb.array.kind, c.gnb.array.num_rows, c.gnb.array.num_cols) == ("upa", 2, 4)
    assert c.tracker.kind == "3d" and c.tracker.use_elevation and c.targets[0].rcs.rcs_dbsm == 0.0


def test_hybrid_numbers_has_the_cells_quantities(tmp_path):
    from isac_cli.report.aggregate import TIDY_COLUMNS
    from isac_cli.report.render import render_all

    _, missing = render_all(pd.DataFrame(columns=TIDY_COLUMNS), ROOT / "templates", tmp_path)
    names = MACRO.findall((tmp_path / "hybrid_numbers.tex").read_text())
    assert names == ["MhybridN", "MheightD", "MheightSDD", "MposD", "MhfinalD", "MhfinalSDD", "McontinuityD",
                     "MhbiasD", "MpinRatioD"]
    assert set(names) <= set(missing)
    for table in ("multistatic_cells_table.tex", "hybrid_table.tex"):
        text = (tmp_path / table).read_text()
        assert text.count(r"\\") >= 5 and "tabular" in text

import hashlib
import shutil
from pathlib import Path

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from isac_cli.campaign.stages import TIMING_ARTIFACTS
from isac_cli.cli import app
from conftest import ROOT, run_config

runner = CliRunner()
SMOKE = ROOT / "tests" / "data" / "smoke.yaml"


def _manifest(tmp_path: Path, mutate) -> Path:
    data = yaml.safe_load(SMOKE.read_text())
    data["scene"] = str(ROOT / "scenes" / "flat_los.yaml")
    mutate(data)
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


@pytest.mark.parametrize("mutate, field", [
    (lambda d: d.update(bogus=1), "bogus"),
    (lambda d: d.update(num_cpi="three"), "num_cpi"),
    (lambda d: d.update(radio={"gnb_noise_figure_db": -1.0}), "radio.gnb_noise_figure_db"),
    (lambda d: d.update(scene="no/such/scene.yaml"), "scene"),
    (lambda d: d.update(seeds=[]), "seeds"),
    (lambda d: d["configurations"].update(abl={"sensing": {"cfar": {"kind": "xx"}}}), "configurations.abl.sensing.cfar.kind"),
    (lambda d: d.update(sensing={"range_gate_m": [0, 20000]}), "sensing"),
    (lambda d: d.update(seeds=[7, 7]), "seeds.1"),
    (lambda d: d.update(campaign=".."), "campaign"),
    (lambda d: d["ues"].append({"name": "ue2", "position_m": [-20.0, 55.0, 1.5]}), "ues.1.comb_offset: got 0"),
    (lambda d: d.update(sensing={"doppler_window": "nope"}), "sensing.doppler_window"),
    (lambda d: d.update(sensing={"num_range_bins": 2**34}), "sensing.num_range_bins: got 17179869184"),
    (lambda d: d["targets"][0]["trajectory"].update(end_m=[27.0, -40.0, 55.0]), "targets.0.trajectory"),
])
def test_bad_manifest_one_line_exit_2(tmp_path, mutate, field):
    p = _manifest(tmp_path, mutate)
    for cmd in (["validate", str(p)], ["run", str(p), "--out", str(tmp_path / "o")]):
        res = runner.invoke(app, cmd)
        assert res.exit_code == 2, res.output
        lines = [ln for ln in res.output.strip().splitlines() if ln]
        assert len(lines) == 1 and str(p) in lines[0] and field in lines[0], res.output
        assert "Traceback" not in res.output
    assert not (tmp_path / "o" / "runs").exists()


def _digest(d: Path) -> dict:
    return {f.name: hashlib.sha256(f.read_bytes()).hexdigest() for f in sorted(d.iterdir())}


def test_smoke_run_skip_and_force_bit_identical(tmp_path):
    out = tmp_path / "out"
    res = runner.invoke(app, ["run", str(SMOKE), "--out", str(out), "--jobs", "1"])
    assert res.exit_code == 0, res.output
    run_dir = out / "runs" / "smoke" / "baseline" / "seed-7"
    truth = pd.read_parquet(run_dir / "truth.parquet")
    for col in ["cpi", "t_s", "target", "pair", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "excess_range_m",
                "range_rate_mps", "azimuth_deg", "elevation_deg", "bistatic_angle_deg", "visible", "blind_zone",
                "observable", "rcs_dbsm"]:
        assert col in truth.columns
    assert len(truth) == 3 and truth.t_s.tolist() == pytest.approx([0.315, 0.955, 1.595])
    cpi = pd.read_parquet(run_dir / "cpi.parquet")
    assert {"static_energy_discarded", "clipped_samples", "num_detections"} <= set(cpi.columns)
    timing = pd.read_parquet(run_dir / "timing.parquet")
    assert {"channel_ms", "sensing_ms"} <= set(timing.columns) and (timing.sensing_ms > 0).all()
    det = pd.read_parquet(run_dir / "detections.parquet")
    assert {"cpi", "rank", "excess_range_m", "range_rate_mps", "azimuth_deg", "snr_db"} <= set(det.columns)
    rec = yaml.safe_load((run_dir / "run.yaml").read_text())
    assert rec["seed"] == 7 and rec["configuration"] == "baseline" and rec["config"]["num_cpi"] == 3
    stages = {"truth", "cpi", "detections", "margins", "rd_snapshot", "tracks", "tracker_cpi"}
    families = {"metrics.measurement", "metrics.measurement.errors", "metrics.tracking", "metrics.tracking.scored",
                "metrics.tracking.switches"}  # the manifest's default families, one node each
    assert set(rec["artifacts"]) == stages | families
    assert set(rec["stage_keys"]) == {"truth", "sensing", "tracking", "metrics.measurement", "metrics.tracking"}
    tracks = pd.read_parquet(run_dir / "tracks.parquet")
    assert {"cpi", "t_s", "track", "status", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "cov", "nis",
            "detection"} <= set(tracks.columns)
    first = _digest(run_dir)
    for name in TIMING_ARTIFACTS:
        first.pop(f"{name}.parquet")
    first.pop("wallclock.yaml")  # the CPU times' hashes

    res = runner.invoke(app, ["run", str(SMOKE), "--out", str(out), "--jobs", "1"])
    assert res.exit_code == 0 and "0 run(s) computed, 1 skipped" in res.output

    shutil.rmtree(out / "cache")
    res = runner.invoke(app, ["run", str(SMOKE), "--out", str(out), "--jobs", "1", "--force"])
    assert res.exit_code == 0 and "1 run(s) computed" in res.output
    second = _digest(run_dir)
    for name in TIMING_ARTIFACTS:
        second.pop(f"{name}.parquet")
    second.pop("wallclock.yaml")  # the CPU times' hashes
    assert first == second


def test_no_partial_files_on_failure(tmp_path, monkeypatch):
    import isac_cli.campaign.stages as st

    def boom(*a, **k):
        raise RuntimeError("interrupted")

    stages = list(st.STAGES)
    monkeypatch.setattr(st, "STAGES", [stages[0], st.Stage(stages[1].name, stages[1].outputs, True, None,
                                                            stages[1].slices, boom)])
    import isac_cli.campaign.executor as ex
    monkeypatch.setattr(ex, "STAGES", st.STAGES)
    out = tmp_path / "out"
    with pytest.raises(RuntimeError):
        from isac_cli.campaign.manifest import load_campaign
        ex.execute(ex.plan(load_campaign(SMOKE), out)[0])
    run_dir = out / "runs" / "smoke" / "baseline" / "seed-7"
    assert not (run_dir / "run.yaml").exists()
    leftovers = [p for p in out.rglob("*") if p.is_file() and p.suffix == ".tmp"]
    assert leftovers == []


def test_process_pool_gives_the_same_artifacts_as_in_process(tmp_path):
    data = yaml.safe_load(SMOKE.read_text())
    data["scene"] = str(ROOT / "scenes" / "flat_los.yaml")
    data["seeds"] = [7, 8]
    p = tmp_path / "two.yaml"
    p.write_text(yaml.safe_dump(data))
    for jobs, out in (("1", "a"), ("2", "b")):
        res = runner.invoke(app, ["run", str(p), "--out", str(tmp_path / out), "--jobs", jobs])
        assert res.exit_code == 0, res.output
    for seed in (7, 8):
        da, db = (tmp_path / o / "runs" / "smoke" / "baseline" / f"seed-{seed}" for o in ("a", "b"))
        for name in ("truth", "detections", "tracks", "cpi"):
            assert (da / f"{name}.parquet").read_bytes() == (db / f"{name}.parquet").read_bytes()
    # different seeds draw different noise
    assert (tmp_path / "a/runs/smoke/baseline/seed-7/detections.parquet").read_bytes() != \
        (tmp_path / "a/runs/smoke/baseline/seed-8/detections.parquet").read_bytes()


def test_force_computes_a_shared_sensing_stage_once(tmp_path, monkeypatch):
    import isac_cli.campaign.executor as ex
    import isac_cli.campaign.stages as st
    from isac_cli.campaign.manifest import load_campaign

    data = yaml.safe_load(SMOKE.read_text())
    data["scene"] = str(ROOT / "scenes" / "flat_los.yaml")
    data["configurations"] = {"a": {}, "b": {"tracker": {"sigma_range_m": 4.0}}}
    p = tmp_path / "ab.yaml"
    p.write_text(yaml.safe_dump(data))
    calls = []
    sens = st.STAGES[1]

    def counted(*a, **k):
        calls.append(1)
        return sens.compute(*a, **k)

    monkeypatch.setattr(ex, "STAGES", [st.STAGES[0], st.Stage(sens.name, sens.outputs, True, None, sens.slices,
                                                              counted), st.STAGES[2]])
    jobs = ex.plan(load_campaign(p), tmp_path / "out")
    ex.run_jobs(jobs, 1)
    assert len(calls) == 1
    ex.run_jobs(jobs, 1, force=True)
    assert len(calls) == 2


def test_a_bad_cfar_backend_is_one_line_before_anything_runs(tmp_path, monkeypatch):
    monkeypatch.setenv("ISAC_CFAR_BACKEND", "bogus")
    res = runner.invoke(app, ["run", str(ROOT / "campaigns" / "flat_los.yaml"), "-c", "baseline", "-s", "1001",
                              "--out", str(tmp_path / "o")])
    assert res.exit_code == 2, res.output
    [line] = [ln for ln in res.output.splitlines() if ln.strip()]
    assert line == "error: ISAC_CFAR_BACKEND='bogus': expected auto, numpy or numba"
    assert not (tmp_path / "o").exists()


def test_calibrate_commands_refuse_what_they_cannot_calibrate(tmp_path):
    res = runner.invoke(app, ["calibrate", "cfar", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "detector_pfa: no pooled learning result" in res.output
    res = runner.invoke(app, ["calibrate", "jitter", str(SMOKE), "-c", "nope"])
    assert res.exit_code == 2 and "--config: got 'nope'; expected one of ['baseline']" in res.output


def test_calibrate_jitter_lands_on_its_target(monkeypatch):
    """The bisection stops within its tolerance of the target: with a stand-in SNR law (SNR falls
    as 20 log10 of the jitter, as the residual's sigma^2 growth gives) the result is the law's
    inverse at the target."""
    import numpy as np

    from isac_cli.families.testbed import calibration as cal

    def law(cfg, scene, seeds, cpis=None):  # 17 dB at sigma = 1 ns
        return 17.0 - 20 * np.log10(cfg.impairments.timing_jitter_sigma_s / 1e-9)

    monkeypatch.setattr(cal, "echo_cell_snr_db", law)
    from isac_cli.campaign.manifest import load_campaign

    c = load_campaign(SMOKE)
    steps = []
    sigma, snr = cal.calibrate_jitter_sigma_s(c.configs["baseline"], c.scene, 17.0, [7],
                                              progress=lambda v, s: steps.append((v, s)))
    assert abs(snr - 17.0) <= 0.05 and sigma == pytest.approx(1e-9, rel=0.006)
    assert len(steps) >= 2 and steps[-1] == (sigma, snr)


def test_a_candidate_mechanism_is_bisected_or_reported_unreachable(monkeypatch):
    """calibrate_mechanism: a law that reaches the target inside the bracket is inverted; a law
    whose floor lies above the target returns the bracket's top and that floor (not reached)."""
    import numpy as np

    from isac_cli.campaign.manifest import load_campaign
    from isac_cli.families.testbed import calibration as cal

    c = load_campaign(SMOKE)
    cfg = c.configs["baseline"]
    monkeypatch.setattr(cal, "echo_cell_snr_db",  # 17 dB at 1 ppm, falling 10 dB per decade
                        lambda cfg, scene, seeds, cpis=None: 17.0 - 10 * np.log10(cfg.impairments.sampling_clock_offset_ppm))
    ppm, snr = cal.calibrate_mechanism(cfg, c.scene, "sampling_clock_offset_ppm", 17.0, [7])
    assert abs(snr - 17.0) <= 0.05 and ppm == pytest.approx(1.0, rel=0.012)
    monkeypatch.setattr(cal, "echo_cell_snr_db",  # saturates at 25 dB: 17 dB is out of reach
                        lambda cfg, scene, seeds, cpis=None: 25.0 + 5.0 / (1.0 + cfg.impairments.phase_noise_sigma_deg))
    top, snr = cal.calibrate_mechanism(cfg, c.scene, "phase_noise_sigma_deg", 17.0, [7])
    assert top == cal.CALIBRATABLE["phase_noise_sigma_deg"][1] and snr == pytest.approx(25.0 + 5.0 / 31.0)
    with pytest.raises(ValueError, match="expected one of"):
        cal.calibrate_mechanism(cfg, c.scene, "rx_gain_sigma_db", 17.0, [7])


def test_a_family_dropped_from_the_manifest_leaves_no_stored_output(tmp_path):
    out = tmp_path / "out"
    m = _manifest(tmp_path, lambda d: None)
    assert runner.invoke(app, ["run", str(m), "--out", str(out), "-j", "1"]).exit_code == 0
    run_dir = out / "runs" / "smoke" / "baseline" / "seed-7"
    assert (run_dir / "metrics.tracking.parquet").exists()
    m = _manifest(tmp_path, lambda d: d.update(metrics={"families": ["measurement"]}))
    res = runner.invoke(app, ["run", str(m), "--out", str(out), "-j", "1"])
    assert res.exit_code == 0 and "1 run(s) computed" in res.output
    assert sorted(p.name for p in run_dir.glob("metrics.*")) == ["metrics.measurement.errors.parquet",
                                                                 "metrics.measurement.parquet"]
    rec = yaml.safe_load((run_dir / "run.yaml").read_text())
    assert not [a for a in rec["artifacts"] if a.startswith("metrics.tracking")]


@pytest.mark.parametrize("cmd", [["run", str(SMOKE), "-j", "1"], ["aggregate"], ["render-tex"], ["figures"], ["claims"],
                                 ["report"]])
def test_out_through_a_file_is_one_line_naming_the_path(tmp_path, cmd):
    """--out below a regular file (ENOTDIR): one line, exit 2, no traceback."""
    f = tmp_path / "a-file"
    f.write_text("x")
    out = f / "out"
    res = runner.invoke(app, [*cmd, "--out", str(out)])
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert res.exit_code == 2 and len(lines) == 1 and "Traceback" not in res.output, res.output
    assert lines[0].startswith("error: ") and str(f) in lines[0], res.output


def test_the_bearing_calibration_inverts_its_law_or_reports_the_nearer_end(monkeypatch):
    """calibrate_bearing_correlation: a correlation rising with log f (as geometry-independent
    scatter dilutes the endfire-growing bias) is inverted at the target; a target outside the
    bracket's values returns the nearer end and its value."""
    import numpy as np

    from isac_cli.campaign.manifest import load_campaign
    from isac_cli.families.testbed import calibration as cal

    c = load_campaign(SMOKE)
    cfg = c.configs["baseline"]
    law = lambda cfg, scene, seeds: (-0.9 + 0.25 * (np.log10(cfg.impairments.echo_diffuse_fraction) + 3), 1)  # noqa: E731
    monkeypatch.setattr(cal, "azimuth_beta_corr", law)
    steps = []
    f, corr = cal.calibrate_bearing_correlation(cfg, c.scene, "echo_diffuse_fraction", -0.24, [7],
                                                progress=lambda v, r: steps.append((v, r)))
    assert abs(corr + 0.24) <= 0.005 and f == pytest.approx(10 ** (0.66 / 0.25 - 3), rel=0.05)
    # every evaluation is reported: both bracket ends, then each bisection step, the last the answer
    assert steps[:2] == [(1e-3, pytest.approx(-0.9)), (1.0, pytest.approx(-0.15))] and steps[-1] == (f, corr)
    f, corr = cal.calibrate_bearing_correlation(cfg, c.scene, "echo_diffuse_fraction", 0.5, [7])
    assert f == 1.0 and corr == pytest.approx(-0.15)
    with pytest.raises(ValueError, match="expected one of"):
        cal.calibrate_bearing_correlation(cfg, c.scene, "timing_jitter_sigma_s", -0.24, [7])
    res = runner.invoke(app, ["calibrate", "bearing", str(SMOKE), "-c", "baseline", "--target-corr", "1.5"])
    assert res.exit_code == 2 and "--target-corr: got 1.5; expected a correlation in [-1, 1]" in res.output


def test_per_cpi_speckle_flattens_the_bearing_error_growth_toward_endfire(flat_scene):
    """The measurement behind the bearing calibration, on the flat-LOS transit (one seed, 64
    CPIs): the ideal receiver's |azimuth error| grows toward endfire (the cone-angle bias: a
    strong negative correlation with beta); fully diffuse per-CPI speckle leaves bearing errors
    independent of the geometry (|r| within 3.2 sigma of 0 for n = 64: 0.4)."""
    from isac_cli.families.testbed.calibration import azimuth_beta_corr

    base = dict(cfo_hz=0.0, cfo_random_phase=False)
    r0, n0 = azimuth_beta_corr(run_config(impairments=base), flat_scene, [1001])
    r1, n1 = azimuth_beta_corr(run_config(impairments=dict(base, echo_diffuse_fraction=1.0, echo_speckle_period="cpi")),
                               flat_scene, [1001])
    assert n0 >= 60 and n1 >= 40
    assert r0 < -0.7 and abs(r1) < 0.4

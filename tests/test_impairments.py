"""Each impairment mechanism against its closed form on a synthetic case (isac_cli.channel.impairments)."""

import re

import numpy as np
import pytest
from conftest import run_config

from isac_cli.channel import impairments as imp
from isac_cli.channel.emulator import ChannelEmulator
from isac_cli.channel.scene import Scene
from isac_cli.config import ImpairmentConfig
from isac_cli.constants import SPEED_OF_LIGHT
from isac_cli.phy.aoa import interferometric_ula
from isac_cli.phy.pipeline import SensingPipeline
from isac_cli.phy.preprocess import deflate

N_OCC, T_SRS = 64, 0.01


def _emulator(**impairments):
    cfg = run_config(impairments=dict(cfo_hz=0.0, cfo_random_phase=False, **impairments))
    return ChannelEmulator(cfg, Scene(name="flat")), cfg


@pytest.fixture(scope="module")
def static():
    """The flat-LOS static return of one element pair on the SRS tones: (a_k, f_k)."""
    em, _ = _emulator()
    pc = em.pairs[0]
    return pc.h_static[0, 0], pc.tone_hz


def _occasions():
    return np.arange(N_OCC) * T_SRS


def _static_over_cpi(a, tone_hz, delta_s):
    """Static return with per-occasion timing error: H[l, k] = a_k exp(j 2 pi f_k delta_l)."""
    return a[None, :] * np.exp(2j * np.pi * np.asarray(delta_s)[:, None] * tone_hz[None, :])


# -- timing-reference error -> excess-range shift ------------------------------------------------

def test_timing_bias_and_per_cpi_error_shift_the_excess_range():
    """A late reference by tau reads every excess range c tau short (one range bin of tolerance)."""
    bias = 8.0 / SPEED_OF_LIGHT
    em0, cfg = _emulator()
    em1, _ = _emulator(timing_offset_s=bias, timing_cpi_sigma_s=5e-9)
    phy = SensingPipeline.from_config(cfg)
    for c in (5, 30):
        d0 = phy.process(em0.true_channel(c)[0], 0, c, 0.0)[0].detections[0]
        d1 = phy.process(em1.cpi(c, 7)[0][0].astype(complex), 0, c, 0.0)[0].detections[0]
        tau = bias + imp.timing_error_s(em1.cfg.impairments, 7, 0, c, em1.occasion_times(c))
        assert np.ptp(tau) == 0  # held over the CPI
        expect = float(imp.excess_range_shift_m(tau[0]))
        assert d1.excess_range_m - d0.excess_range_m == pytest.approx(expect, abs=phy.range_bin_m)
    assert imp.excess_range_shift_m(bias) == pytest.approx(-8.0)


def test_per_cpi_timing_error_statistics():
    cfg = ImpairmentConfig(timing_cpi_sigma_s=3e-9)
    d = np.array([imp.timing_error_s(cfg, 11, 0, c, _occasions())[0] for c in range(2000)])
    assert d.std() == pytest.approx(3e-9, rel=4 / np.sqrt(2 * 2000))
    assert abs(d.mean()) < 4 * 3e-9 / np.sqrt(2000)


# -- delay drift -> rank of the static return ----------------------------------------------------

def test_delay_drift_makes_the_static_return_rank_two(static):
    a, f = static
    cfg = ImpairmentConfig(sampling_clock_offset_ppm=2e-3)
    delta = imp.timing_error_s(cfg, 1, 0, 0, _occasions())
    s = np.linalg.svd(_static_over_cpi(a, f, delta), compute_uv=False)
    expect = imp.drift_singular_value_ratio(2e-3, T_SRS, N_OCC, f, np.abs(a) ** 2)
    assert s[1] / s[0] == pytest.approx(expect, rel=0.01)
    assert s[2] / s[0] < (s[1] / s[0]) ** 2  # the third is second order in the phase
    # without drift the static return is rank 1 to rounding
    s_ideal = np.linalg.svd(_static_over_cpi(a, f, np.zeros(N_OCC)), compute_uv=False)
    assert s_ideal[1] / s_ideal[0] < 1e-12


# -- jitter -> residual power after rank-1 deflation ----------------------------------------------

@pytest.mark.parametrize("sigma_s", [1e-10, 4e-10])
def test_jitter_residual_after_deflation_matches_small_angle(static, sigma_s):
    a, f = static
    cfg = ImpairmentConfig(timing_jitter_sigma_s=sigma_s)
    w = np.abs(a) ** 2
    rho, rho_cf = [], []
    for c in range(20):
        delta = imp.timing_error_s(cfg, 3, 0, c, _occasions())
        h = _static_over_cpi(a, f, delta)
        res = deflate(h[None], 1)[0]
        rho.append(np.sum(np.abs(res) ** 2) / np.sum(np.abs(h) ** 2))
        rho_cf.append(imp.jitter_residual_fraction(delta, f, w))
    # realisation by realisation (the closed form uses the drawn delta_l), small-angle error ~ rho
    np.testing.assert_allclose(rho, rho_cf, rtol=0.02 + 2 * max(rho_cf))
    # and the expectation (2 pi sigma)^2 (N - 1)/N Var_w(f): chi-square(N - 1) spread over 20 CPIs
    expect = (2 * np.pi * sigma_s) ** 2 * (N_OCC - 1) / N_OCC * imp.weighted_tone_variance_hz2(f, w)
    assert np.mean(rho) == pytest.approx(expect, rel=4 * np.sqrt(2 / (20 * (N_OCC - 1))) + 0.02)


def test_flat_band_tone_variance_is_bandwidth_squared_over_twelve(static):
    _, f = static
    df = f[1] - f[0]
    assert imp.weighted_tone_variance_hz2(f) == pytest.approx((len(f) ** 2 - 1) / 12 * df**2)


# -- phase noise / residual CFO: common phase, static stays rank 1, echo peak loss ----------------

def test_common_phase_noise_keeps_static_rank_one_and_costs_the_echo_exp_minus_sigma2(static):
    a, f = static
    sigma_deg = 15.0
    cfg = ImpairmentConfig(phase_noise_sigma_deg=sigma_deg)
    st = imp.occasion_state(cfg, 5, 0, 0, _occasions(), T_SRS)
    h = a[None, :] * np.exp(1j * st.phase_rad)[:, None]
    s = np.linalg.svd(h, compute_uv=False)
    assert s[1] / s[0] < 1e-12
    # coherent slow-time peak of a return: E|mean exp(j psi)|^2 = exp(-s^2) + (1 - exp(-s^2)) / N
    gains = [np.abs(np.mean(np.exp(1j * imp.common_phase_rad(cfg, 5, 0, c, N_OCC, T_SRS)))) ** 2 for c in range(400)]
    s2 = np.radians(sigma_deg) ** 2
    expect = np.exp(-s2) + (1 - np.exp(-s2)) / N_OCC
    assert np.mean(gains) == pytest.approx(expect, rel=0.01)
    assert imp.phase_noise_peak_loss_db(sigma_deg) == pytest.approx(-10 * np.log10(np.exp(-s2)))


def test_residual_cfo_per_occasion_is_a_random_walk():
    cfg = ImpairmentConfig(cfo_jitter_sigma_hz=0.5)
    phi = np.array([imp.common_phase_rad(cfg, 2, 0, c, N_OCC, T_SRS) for c in range(300)])
    assert np.all(phi[:, 0] == 0)
    inc = np.diff(phi, axis=1)
    assert inc.std() == pytest.approx(2 * np.pi * T_SRS * 0.5, rel=4 / np.sqrt(2 * inc.size))
    # variance grows linearly with the occasion index
    var_end = phi[:, -1].var()
    assert var_end == pytest.approx((N_OCC - 1) * (2 * np.pi * T_SRS * 0.5) ** 2, rel=4 * np.sqrt(2 / 300))


# -- receive chains: a phase ramp biases the bearing, gain mismatch does not ------------------------

def test_chain_phase_ramp_biases_bearing_by_closed_form_and_gain_mismatch_does_not():
    az, el = np.radians(23.0), np.radians(21.0)
    p = np.arange(4)
    a = np.exp(1j * np.pi * p * np.sin(az) * np.cos(el))
    ramp = np.radians(12.0)
    got = interferometric_ula(a * np.exp(1j * ramp * p))
    assert got == pytest.approx(imp.ula_bearing_with_phase_ramp(az, el, ramp), abs=1e-12)
    g = imp.chain_response(ImpairmentConfig(rx_gain_sigma_db=2.0), 9, 4)
    assert np.allclose(np.angle(g), 0) and np.std(20 * np.log10(np.abs(g))) > 0
    assert interferometric_ula(a * g) == pytest.approx(interferometric_ula(a), abs=1e-12)
    gp = imp.chain_response(ImpairmentConfig(rx_phase_sigma_deg=5.0), 9, 4)
    assert np.allclose(np.abs(gp), 1) and not np.allclose(np.angle(gp), 0)
    assert np.array_equal(gp, imp.chain_response(ImpairmentConfig(rx_phase_sigma_deg=5.0), 9, 4))


# -- the emulator applies them; ideal is untouched; draws are deterministic ------------------------

def test_ideal_is_a_no_op_and_draws_are_deterministic():
    h = np.ones((4, 1, N_OCC, 8), complex)
    f = np.linspace(-1e7, 1e7, 8)
    assert imp.impair(h, ImpairmentConfig(), 1, 0, 0, _occasions(), T_SRS, f) is h
    cfg = ImpairmentConfig(timing_jitter_sigma_s=1e-10, phase_noise_sigma_deg=1.0, cfo_jitter_sigma_hz=0.1,
                           rx_gain_sigma_db=0.5, rx_phase_sigma_deg=1.0, sampling_clock_offset_ppm=1e-3)
    one = imp.impair(h.copy(), cfg, 1, 0, 3, _occasions(), T_SRS, f)  # in place: each call its own copy
    assert not np.array_equal(one, h)
    assert np.array_equal(one, imp.impair(h.copy(), cfg, 1, 0, 3, _occasions(), T_SRS, f))
    assert not np.array_equal(one, imp.impair(h.copy(), cfg, 1, 0, 4, _occasions(), T_SRS, f))
    assert not np.array_equal(one, imp.impair(h.copy(), cfg, 1, 1, 3, _occasions(), T_SRS, f))


def test_emulator_applies_the_mechanisms_before_noise():
    em0, _ = _emulator()
    em1, _ = _emulator(timing_jitter_sigma_s=2e-10)
    c = 4
    h0, h1 = em0.true_channel(c)[0], em1.cpi(c, 5)[0][0]
    st = imp.occasion_state(em1.cfg.impairments, 5, 0, c, em1.occasion_times(c), em1.t_srs)
    expect = imp.apply_occasion_state(h0, st, em1.pairs[0].tone_hz)
    noise = h1 - expect
    # |n|^2 of a circular complex Gaussian is exponential: the sample mean's relative sd is 1/sqrt(n)
    assert np.mean(np.abs(noise) ** 2) == pytest.approx(em1.tone_noise_var(), rel=5 / np.sqrt(noise.size))


# -- profiles: named parameter sets with a source for every parameter ------------------------------

def test_profiles_are_parameter_sets_with_a_source_for_every_parameter():
    from isac_cli.config.scenario import impairment_profile, impairment_profiles

    assert {"ideal", "testbed"} <= set(impairment_profiles())
    assert impairment_profile("ideal")["parameters"] == {}
    tb = impairment_profile("testbed")
    fields = set(ImpairmentConfig.model_fields) - {"profile"}
    assert set(tb["parameters"]) <= fields
    assert set(tb["parameters"]) == set(tb["sources"])  # every parameter states its source
    for name, text in tb["sources"].items():
        kind = re.split(r"[.:]", text)[0]
        assert kind in ("quoted", "calibrated from one signature", "off"), (name, kind)
        assert (kind == "off") == (tb["parameters"][name] == 0), name
    assert tb["parameters"]["timing_offset_s"] * SPEED_OF_LIGHT == pytest.approx(8.0)


def test_profile_fills_unstated_fields_and_explicit_values_win():
    from isac_cli.config.scenario import impairment_profile

    p = impairment_profile("testbed")["parameters"]
    cfg = ImpairmentConfig.model_validate({"profile": "testbed", "cfo_hz": 1.5, "timing_jitter_sigma_s": 0.0})
    assert cfg.timing_offset_s == p["timing_offset_s"] and cfg.timing_cpi_sigma_s == p["timing_cpi_sigma_s"]
    assert cfg.timing_jitter_sigma_s == 0.0 and cfg.cfo_hz == 1.5
    # a resolved configuration re-validates to itself (run.yaml round trip)
    assert ImpairmentConfig.model_validate(cfg.model_dump()) == cfg
    assert ImpairmentConfig() == ImpairmentConfig.model_validate({"profile": "ideal"})


def test_unknown_profile_is_a_one_line_manifest_error(tmp_path):
    import yaml

    from isac_cli.campaign.manifest import ManifestError, load_campaign
    from conftest import ROOT

    d = yaml.safe_load((ROOT / "campaigns" / "flat_los.yaml").read_text())
    d["scene"] = str(ROOT / "scenes" / "flat_los.yaml")
    d["impairments"]["profile"] = "tesbed"
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(d))
    with pytest.raises(ManifestError, match=r"impairments\.profile: got 'tesbed'; expected: one of \[.*'ideal', 'testbed'"):
        load_campaign(tmp_path / "m.yaml", memory_bytes=0)


def test_cand_jitter_reproduces_its_calibration_signature():
    """The jitter candidate's stored sigma_j puts the rank-1 echo-cell SNR of the +0 dBsm flat-LOS
    transit on 17 dB (the calibration used all 64 CPIs of seeds 1001-1003; here every 8th CPI of
    one seed); the testbed profile, without it, stays near the ideal receiver's ~31 dB."""
    from conftest import ROOT, run_config
    from isac_cli.channel.scene import load_scene

    from isac_cli.families.testbed.calibration import echo_cell_snr_db

    def snr(profile):
        cfg = run_config(impairments={"profile": profile, "cfo_hz": 1.5},
                         targets=[dict(name="uav1", trajectory=dict(kind="transit", start_m=[27, -40, 55], end_m=[27, 42, 55],
                                                                    speed_mps=2.0), rcs=dict(kind="explicit", rcs_dbsm=0.0))])
        return echo_cell_snr_db(cfg, load_scene(ROOT / "scenes" / "flat_los.yaml"), [1001], range(3, 64, 8))

    assert snr("cand_jitter") == pytest.approx(17.0, abs=1.0)
    assert snr("testbed") > 27.0


# -- rendering under a profile reads each configuration's twin --------------------------------------

def test_profile_twin_matches_everything_but_the_profile_expansion():
    from isac_cli.config.scenario import impairment_profile
    from isac_cli.report.macros import profile_twin

    ideal = {"profile": "ideal", "cfo_hz": 1.5, "timing_offset_s": 0.0, "timing_jitter_sigma_s": 0.0}
    tb = {**ideal, **impairment_profile("testbed")["parameters"], "profile": "testbed"}
    partial = {**tb, "timing_cpi_sigma_s": 0.0}
    configs = {"c": {"baseline": {"impairments": ideal, "tracker": {"h": 55}},
                     "hlow": {"impairments": ideal, "tracker": {"h": 15}},
                     "testbed_jitter_off": {"impairments": partial, "tracker": {"h": 55}},
                     "testbed": {"impairments": tb, "tracker": {"h": 55}},
                     "hlow_testbed": {"impairments": tb, "tracker": {"h": 15}}}}
    assert profile_twin(configs, "c", "baseline", "testbed") == "testbed"
    assert profile_twin(configs, "c", "hlow", "testbed") == "hlow_testbed"
    assert profile_twin(configs, "c", "baseline", "ideal") == "baseline"
    assert profile_twin(configs, "c", "testbed", "ideal") is None  # twins are found from the ideal side
    assert profile_twin(configs, "other", "baseline", "testbed") is None


def test_render_reads_the_twin_under_the_requested_profile(tmp_path):
    import pandas as pd

    from isac_cli.config.scenario import impairment_profile
    from isac_cli.report.render import render_all

    ideal = {"profile": "ideal"}
    tb = {**impairment_profile("testbed")["parameters"], "profile": "testbed"}
    configs = {"flat_los": {"baseline": {"impairments": ideal}, "testbed": {"impairments": tb}}}
    tidy = pd.DataFrame([{"campaign": "flat_los", "configuration": c, "seed": 1, "family": "measurement", "pair": -1,
                          "target": "*", "metric": "range_rmse_m", "value": v, "text": ""}
                         for c, v in (("baseline", 0.35), ("testbed", 8.3))])
    (tmp_path / "t").mkdir()
    (tmp_path / "t" / "x.tex.j2").write_text('{{ cmd("R", family("CAMPflat").stat("range_rmse_m") | num(2)) }}'
                                             '{{ cmd("L", family("CAMPload").stat("range_rmse_m") | num(2)) }}\n')
    for profile, want in (("testbed", "8.30"), ("ideal", "0.35"), (None, "0.35")):
        used: dict = {}
        render_all(tidy, tmp_path / "t", tmp_path / "o", configs, profile=profile, used=used)
        assert (tmp_path / "o" / "x.tex").read_text().startswith(f"\\newcommand{{\\R}}{{{want}}}")
        assert used["CAMPflat"] == ("testbed" if profile == "testbed" else "baseline",
                                    "testbed" if profile == "testbed" else "ideal")
        assert used["CAMPload"] == ("load", "-")  # no such campaign: rendered as missing, no profile


# -- static-return level: the echo share a rank-1 deflation captures (candidate cand_capture) --------

@pytest.mark.parametrize("ratio, rho", [(1e-3, 0.0), (1e-3, 0.4), (0.5, 0.3 + 0.2j), (0.9, 0.5), (1.0, 0.1),
                                        (2.0, 0.3)])
def test_rank1_echo_retained_matches_the_deflation(ratio, rho):
    """H = s a^H + e b^H with orthonormal s (constant) and e (Doppler bin 7), |b|/|a| = ratio,
    a^H b/(|a||b|) = rho: the echo power the pipeline's rank-1 deflation leaves on the echo's
    matched slow-time/tone filter equals the closed form."""
    rng = np.random.default_rng(3)
    n_occ, n_tone = 64, 96
    s = np.ones(n_occ) / np.sqrt(n_occ)
    e = np.exp(2j * np.pi * 7 * np.arange(n_occ) / n_occ) / np.sqrt(n_occ)
    a = rng.standard_normal(n_tone) + 1j * rng.standard_normal(n_tone)
    a /= np.linalg.norm(a)
    w = rng.standard_normal(n_tone) + 1j * rng.standard_normal(n_tone)
    w -= a * np.vdot(a, w)
    w /= np.linalg.norm(w)
    b = ratio * (rho * a + np.sqrt(1 - abs(rho) ** 2) * w)  # a^H b = ratio rho
    h = (np.outer(s, a.conj()) + np.outer(e, b.conj()))[None]
    out = deflate(h, 1)[0]
    amp = np.vdot(e, out @ (b / np.linalg.norm(b)))  # e^H H' b/|b|
    assert abs(amp) ** 2 / ratio ** 2 == pytest.approx(imp.rank1_echo_retained(ratio, rho), rel=1e-6, abs=1e-12)


def test_rank1_capture_needs_the_echo_near_the_static_level():
    """Far below the static return a rank-1 deflation keeps (1 - |rho|^2)^2 of the echo whatever its
    level (it removes only the echo's tone-response component along the static's); a 15 dB loss
    (the text's 32 -> 17 dB) at a small tone correlation needs the echo within a few dB of the static."""
    for rho in (0.05, 0.2):
        assert imp.rank1_echo_retained(1e-4, rho) == pytest.approx((1 - rho ** 2) ** 2, rel=1e-6)
    keep_15db = 10 ** -1.5
    assert imp.rank1_echo_retained(0.5, 0.2) > keep_15db
    assert imp.rank1_echo_retained(1.2, 0.2) < keep_15db


def test_static_return_loss_scales_only_the_static_taps_and_keeps_stage_keys():
    em0, cfg0 = _emulator()
    em1, cfg1 = _emulator(static_return_loss_db=20.0)
    assert np.allclose(em1.pairs[0].h_static, 0.1 * em0.pairs[0].h_static, rtol=1e-12, atol=0)
    echo0 = em0.true_channel(3)[0] - em0.pairs[0].h_static[:, :, None, :]
    echo1 = em1.true_channel(3)[0] - em1.pairs[0].h_static[:, :, None, :]
    # the echo is what is left of static + echo (complex64) less the static part: equal to the
    # rounding of that sum, half an ulp of the static amplitude per component
    ulp = np.spacing(np.float32(np.abs(em0.pairs[0].h_static).max()))
    assert np.abs(echo0).max() > 1e3 * ulp  # the bound is far below the echo itself
    np.testing.assert_allclose(echo0, echo1, rtol=0, atol=2 * ulp)
    # at its default the field is left out of the dump, so every existing stage key stands
    assert "static_return_loss_db" not in cfg0.impairments.model_dump()
    assert cfg1.impairments.model_dump()["static_return_loss_db"] == 20.0
    assert ImpairmentConfig.model_validate(cfg1.impairments.model_dump()) == cfg1.impairments


@pytest.mark.parametrize("rank", [1, 2])
def test_a_cfo_estimate_error_commutes_with_deflation(rank):
    """Candidate "CFO estimate pulled by the echo": a wrong phase step phi is the diagonal ramp
    D = diag(e^{-j phi l}); the deflation vectors of D H are D u, so deflate(D H) = D deflate(H):
    the error shifts the whole map in Doppler and cannot change any cell's power by deflation
    rank (so it cannot make the echo-cell SNR rank-dependent, whatever its size)."""
    from isac_cli.phy.preprocess import compensate_cfo

    rng = np.random.default_rng(11)
    l = np.arange(N_OCC)[:, None]
    a = rng.standard_normal(80) + 1j * rng.standard_normal(80)
    b = 0.05 * (rng.standard_normal(80) + 1j * rng.standard_normal(80))
    h = (np.ones((N_OCC, 1)) * a + np.exp(2j * np.pi * 5.3 * l / N_OCC) * b
         + 1e-3 * (rng.standard_normal((N_OCC, 80)) + 1j * rng.standard_normal((N_OCC, 80))))[None]
    for phi in (0.003, 0.4, 2.0):
        left = deflate(compensate_cfo(h, phi), rank, num_iter=300)
        right = compensate_cfo(deflate(h, rank, num_iter=300), phi)
        assert np.max(np.abs(left - right)) <= 1e-9 * np.max(np.abs(h))


def test_echo_speckle_keeps_the_mean_power_and_a_coherent_share():
    """s = sqrt(1 - f) + sqrt(f) w: E[s] = sqrt(1 - f) and E|s|^2 = 1 within Monte Carlo error
    (n = 200k draws: the standard error of the mean power is 1/sqrt(n) for f = 1), independent
    across elements, and the same draws for the same (seed, pair, target, cpi)."""
    f, shape = 0.7, (500, 4, 100)
    s = imp.echo_speckle(f, 1001, 0, 0, 5, shape)
    n = s.size
    assert abs(np.mean(s) - np.sqrt(1 - f)) < 5 * np.sqrt(f / n)
    assert abs(np.mean(np.abs(s) ** 2) - 1.0) < 5 * np.sqrt(2 * f) / np.sqrt(n) * 2
    d = s - np.sqrt(1 - f)
    assert abs(np.mean(d[:, 0] * np.conj(d[:, 1]))) < 5 * f / np.sqrt(d[:, 0].size)  # elements independent
    assert np.array_equal(s, imp.echo_speckle(f, 1001, 0, 0, 5, shape))
    assert not np.array_equal(s, imp.echo_speckle(f, 1001, 0, 0, 6, shape))


def test_echo_speckle_touches_only_the_echo_and_keeps_stage_keys():
    em0, cfg0 = _emulator()
    em1, cfg1 = _emulator(echo_diffuse_fraction=0.5)
    plain = em0.true_channel(3)[0]
    assert np.array_equal(em0.true_channel(3, 1001)[0], plain)  # f = 0: no draw, same bits
    assert np.array_equal(em1.true_channel(3)[0], plain)        # no seed: the deterministic echo
    static = em0.pairs[0].h_static[:, :, None, :]
    echo, speckled = plain - static, em1.true_channel(3, 1001)[0] - static
    # the speckled echo's component along the plain echo keeps sqrt(1 - f) of its amplitude
    # (64 occasions x 4 x 1 element pairs of independent draws: a loose Monte Carlo bound)
    ratio = np.vdot(echo, speckled) / np.vdot(echo, echo)
    assert abs(ratio - np.sqrt(0.5)) < 0.15
    assert np.mean(np.abs(speckled) ** 2) == pytest.approx(np.mean(np.abs(echo) ** 2), rel=0.3)
    assert "echo_diffuse_fraction" not in cfg0.impairments.model_dump()
    assert cfg1.impairments.model_dump()["echo_diffuse_fraction"] == 0.5


def test_echo_speckle_per_cpi_holds_over_the_occasions_and_decorrelates_the_array():
    """period "cpi": one draw per element, the same at every occasion (so the echo stays a
    coherent slow-time tone: its Doppler is kept), independent across elements, mean power 1
    within Monte Carlo error (4 x 100 draws per CPI over 500 CPIs)."""
    f, shape = 0.5, (64, 4, 100)
    draws = np.stack([imp.echo_speckle(f, 1001, 0, 0, c, shape, period="cpi") for c in range(500)])
    assert draws.shape == (500, 1, 4, 100)
    n = draws.size
    assert abs(np.mean(np.abs(draws) ** 2) - 1.0) < 5 * np.sqrt(2 * f) / np.sqrt(n) * 2
    d = (draws - np.sqrt(1 - f))[:, 0]
    assert abs(np.mean(d[:, 0] * np.conj(d[:, 1]))) < 5 * f / np.sqrt(d[:, 0].size)
    with pytest.raises(ValueError, match="period"):
        imp.echo_speckle(f, 1001, 0, 0, 0, shape, period="tone")
    em0, _ = _emulator()
    em1, cfg1 = _emulator(echo_diffuse_fraction=0.5, echo_speckle_period="cpi")
    static = em0.pairs[0].h_static[:, :, None, :]
    echo, speckled = em0.true_channel(3)[0] - static, em1.true_channel(3, 1001)[0] - static
    ratio = speckled / echo                                # [rx, tx, occ, tone]
    assert np.allclose(ratio, ratio[:, :, :1, :1], rtol=1e-4, atol=1e-5)  # one scalar per element
    assert np.std(ratio[:, 0, 0, 0]) > 0.1                 # that differs between elements
    assert cfg1.impairments.model_dump()["echo_speckle_period"] == "cpi"
    assert "echo_speckle_period" not in _emulator()[1].impairments.model_dump()

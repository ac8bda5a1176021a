import numpy as np
import pytest

from isac_cli.channel.emulator import ChannelEmulator
from isac_cli.channel.srs import OutputStage, srs_sequence, srs_subcarriers, waveform_grid, zadoff_chu_base
from isac_cli.phy.preprocess import comb_ls, srs_estimate
from isac_cli.channel.tracer import segments_blocked
from isac_cli.geometry import azimuth, elevation
from conftest import run_config


def _paths(em):
    pc = em.pairs[0]
    return em.tracer.static_paths(pc.tx.positions_m, em.rx.positions_m, pc.tx.centre_m, em.rx.centre_m)


def test_flat_static_paths_match_sionna_magnitudes(flat_scene):
    em = ChannelEmulator(run_config(), flat_scene)
    p = _paths(em)
    assert p.kind == ["direct", "ground"]
    db = 10 * np.log10(p.power())
    assert db[0] == pytest.approx(-85.17, abs=0.02)  # FSPL at 130.28 m
    assert db[1] == pytest.approx(-88.46, abs=0.05)  # Sionna RT: -88.46 dB
    assert db[0] - db[1] == pytest.approx(3.3, abs=0.05)


def test_flat_truncation_discards_nothing(flat_scene):
    em = ChannelEmulator(run_config(), flat_scene)
    assert em.pairs[0].audit["static_energy_discarded"] == 0.0


def test_canyon_truncation_and_visibility(canyon_scene):
    em = ChannelEmulator(run_config(), canyon_scene)
    a = em.pairs[0].audit
    assert a["static_paths_found"] >= 3 and 0.2 < a["static_energy_discarded"] < 0.7
    assert -3.0 < a["strongest_dropped_vs_weakest_kept_db"] < 0.0
    truth = em.truth()
    frac = truth.visible.mean()
    # gNB->UAV blocked by the 50.9 m buildings except near the street axis (|y| <~ 12 m)
    assert 0.15 < frac < 0.4
    assert truth.loc[truth.visible, "y_m"].abs().max() < 15


def test_occlusion_slab():
    lo, hi = np.array([[0.0, 0.0, 0.0]]), np.array([[1.0, 1.0, 1.0]])
    a = np.array([[-1.0, 0.5, 0.5], [-1.0, 2.0, 0.5], [-1.0, 0.5, 0.5]])
    b = np.array([[2.0, 0.5, 0.5], [2.0, 2.0, 0.5], [0.0, 0.5, 0.5]])
    assert segments_blocked(a, b, lo, hi).tolist() == [True, False, False]


def test_ula_phase_ramp_is_cone_angle(flat_scene):
    """A single echo's per-element phase step is pi sin(az) cos(el) (far field)."""
    cfg = run_config(channel=dict(num_static_taps=0))
    em = ChannelEmulator(cfg, flat_scene)
    pc = em.pairs[0]
    for pos in ([27.0, -39.0, 55.0], [27.0, 20.0, 30.0], [10.0, 35.0, 55.0]):
        # far field: place the target 100x further along the same direction from the gNB
        d = np.array(pos) - em.rx.centre_m
        far = em.rx.centre_m + 100 * d
        e = em.tracer.echo_paths(pc.tx.positions_m, em.rx.positions_m, pc.tx.centre_m, em.rx.centre_m, far[None], 1.0)
        ph = -2 * np.pi * em.carrier_hz * e.delay_s[0, :, 0]
        step = np.angle(np.exp(1j * np.diff(ph)))
        az, el = azimuth(far, em.rx.centre_m), elevation(far, em.rx.centre_m)
        assert np.allclose(step, np.pi * np.sin(az) * np.cos(el), atol=1e-3)


def test_zadoff_chu_definition():
    r = zadoff_chu_base(624, u=5, v=0)
    n_zc = 619
    q_bar = n_zc * 6 / 31
    q = int(np.floor(q_bar + 0.5))
    m = np.arange(624) % n_zc
    assert np.allclose(r, np.exp(-1j * np.pi * q * m * (m + 1) / n_zc))
    assert np.allclose(np.abs(r), 1)
    # distinct cyclic shifts are orthogonal over 624 tones (624 is a multiple of n_cs_max = 8)
    s0, s3 = srs_sequence(624, 5, 0), srs_sequence(624, 5, 3)
    assert abs(np.vdot(s0, s3)) < 1e-9 * 624


def test_srs_tones_span():
    sc = srs_subcarriers(624, 2, 0, 106)
    assert len(sc) == 624 and np.all(np.diff(sc) == 2)
    assert (sc[-1] - sc[0]) * 30e3 == pytest.approx(37.38e6)  # B_SRS = (M-1) k_TC df


def test_waveform_equals_estimate_noiseless(flat_scene):
    em = ChannelEmulator(run_config(), flat_scene)
    h = em.true_channel(0)
    pc = em.pairs[0]
    grids, res = waveform_grid([h[0][:, 0]], [pc.sequence], [pc.subcarriers], em.tone_power_mw,
                               em.noise_sc_mw, None, OutputStage("none"), fft_size=em.numerology.fft_size,
                               cp_len=em.numerology.cp_length, num_prb=106)
    g = grids[0]
    est = comb_ls(g.grid, g.reference, g.bins)  # the gNB's comb LS on the received grid
    err = np.linalg.norm(est - h[0][:, 0]) / np.linalg.norm(h[0])
    assert err < 1e-6 and res.clipped == 0
    assert g.grid.shape[-1] == em.numerology.fft_size and srs_estimate(g).shape == h[0].shape


def test_two_ues_separated_by_comb(flat_scene):
    cfg = run_config(ues=[dict(name="a", position_m=[55, 0, 1.5], comb_offset=0),
                          dict(name="b", position_m=[-20, 50, 1.5], comb_offset=1, cyclic_shift=4)])
    em = ChannelEmulator(cfg, flat_scene)
    h = em.true_channel(0)
    grids, _ = waveform_grid([x[:, 0] for x in h], [p.sequence for p in em.pairs],
                             [p.subcarriers for p in em.pairs], em.tone_power_mw, em.noise_sc_mw, None,
                             OutputStage("none"), fft_size=1536, cp_len=108, num_prb=106)
    assert grids[0].grid is grids[1].grid  # one received grid, two combs in it
    est = [comb_ls(g.grid, g.reference, g.bins) for g in grids]
    for k in range(2):
        assert np.linalg.norm(est[k] - h[k][:, 0]) / np.linalg.norm(h[k]) < 1e-6
    assert not np.allclose(h[0], h[1])


def test_ues_on_shared_resource_elements_are_refused(flat_scene):
    # the manifest refuses a shared comb; the grid refuses tones that land on another UE's, even
    # where that UE's channel happens to be zero
    em = ChannelEmulator(run_config(), flat_scene)
    pc = em.pairs[0]
    h = np.zeros_like(em.true_channel(0)[0][:, 0])
    with pytest.raises(ValueError, match="share SRS resource elements"):
        waveform_grid([h, h], [pc.sequence] * 2, [pc.subcarriers, pc.subcarriers[::3]], em.tone_power_mw,
                      em.noise_sc_mw, None, OutputStage("none"), fft_size=1536, cp_len=108, num_prb=106)


@pytest.mark.parametrize("fidelity", ["estimate", "waveform"])
def test_noise_level_matches_link_budget(flat_scene, fidelity):
    cfg = run_config(channel=dict(fidelity=fidelity, output_stage=dict(kind="agc")),
                     impairments=dict(cfo_hz=0.0, cfo_random_phase=False))
    em = ChannelEmulator(cfg, flat_scene)
    received, diag = em.cpi(2, seed=11)
    h = em.true_channel(2)
    w = srs_estimate(received[0]).astype(complex) - h[0]
    n = w.size
    var = np.mean(np.abs(w) ** 2)
    # the sample variance of n complex Gaussians has relative std 1/sqrt(n); 5 sigma
    assert var == pytest.approx(em.tone_noise_var(), rel=5 / np.sqrt(n))
    assert diag["pairs"][0]["static_tone_snr_db"] == pytest.approx(
        10 * np.log10(np.mean(np.abs(em.pairs[0].h_static) ** 2) / em.tone_noise_var()))
    assert diag["cpi"]["clipped_samples"] == 0


def test_direct_path_tone_snr_from_link_budget(flat_scene):
    """-62.2 dBm over 624 tones against -93.2 dBm of kTBF spread over 1272 subcarriers."""
    em = ChannelEmulator(run_config(channel=dict(num_static_taps=1)), flat_scene)
    assert em.pairs[0].audit["static_taps_kept"] == "direct"
    snr = 10 * np.log10(np.mean(np.abs(em.pairs[0].h_static) ** 2) / em.tone_noise_var())
    expected = (23.0 - 85.17 - 10 * np.log10(624)) - (-93.2 - 10 * np.log10(1272))
    assert snr == pytest.approx(expected, abs=0.05)
    assert em.noise_dbm == pytest.approx(-93.2, abs=0.05)


def test_pinned_gain_clips_when_too_hot(flat_scene):
    cfg = run_config(channel=dict(fidelity="waveform", output_stage=dict(kind="pinned", gain_db=200.0)))
    em = ChannelEmulator(cfg, flat_scene)
    _, diag = em.cpi(0, seed=1)
    assert diag["cpi"]["clipped_samples"] > 0


def test_gauss_markov_hover_statistics():
    from isac_cli.channel.kinematics import GaussMarkovHover

    h = GaussMarkovHover(np.array([10.0, 5.0, 40.0]), sigma_v_mps=0.3, tau_s=2.0, duration_s=2000.0, seed=4,
                         dt_s=0.05)
    t = np.arange(0, 2000, 0.05)
    p, v = h.state(t)
    # stationary first-order GM: marginal std sigma_v (horizontal), correlation exp(-dt/tau);
    # ~ 2000 s / (2 tau) = 500 independent samples -> 5 sigma relative tolerance ~ 0.16
    assert np.std(v[:, 0]) == pytest.approx(0.3, rel=0.16) and np.std(v[:, 2]) == pytest.approx(0.06, rel=0.16)
    lag = int(2.0 / 0.05)
    rho = np.corrcoef(v[:-lag, 0], v[lag:, 0])[0, 1]
    assert rho == pytest.approx(np.exp(-1), abs=0.12)
    # position integrates velocity; same seed, same path
    assert np.allclose(np.diff(p[:, 0]) / 0.05, v[:-1, 0], atol=1e-9)
    p2, _ = GaussMarkovHover(np.array([10.0, 5.0, 40.0]), 0.3, 2.0, 2000.0, 4, 0.05).state(t[:100])
    assert np.array_equal(p2, p[:100])


def test_numerology_derives_the_paper_resolutions():
    from isac_cli.config import Numerology, RadioConfig, SrsConfig

    n = Numerology(RadioConfig(), SrsConfig())
    # DESIGN.md conventions: B_SRS = 623 * 2 * 30 kHz = 37.38 MHz -> 8.02 m; bin c/(4096 * 60 kHz)
    assert n.srs_bandwidth_hz == pytest.approx(37.38e6)
    assert n.range_resolution_m == pytest.approx(8.020, abs=1e-3)
    assert n.range_bin_m == pytest.approx(1.2199, abs=1e-4)
    assert n.doppler_resolution_mps == pytest.approx(0.14111, abs=1e-4)
    assert n.doppler_bin_mps == pytest.approx(0.07055, abs=1e-4)
    assert n.range_rate_nyquist_mps == pytest.approx(4.5154, abs=1e-4)
    assert (n.fft_size, n.cp_length, n.sample_rate_hz) == (1536, 108, 46.08e6)
    # another carrier / SCS / PRF moves them: 273 PRB at 30 kHz -> 4096-point FFT (100 MHz)
    m = Numerology(RadioConfig(num_prb=273, carrier_hz=3.5e9), SrsConfig(period_s=5e-3))
    assert (m.fft_size, m.cp_length) == (4096, 288)
    assert m.range_rate_nyquist_mps == pytest.approx(299792458 / 3.5e9 / (2 * 5e-3))


def test_channel_on_tones_split_phasors_match_the_sum_of_exponentials():
    """On a uniform comb the tone phasor is split into coarse x fine factors; the response must
    equal sum_p g_p exp(-j2pi(f_c tau_p + f_k (tau_p - tau_ref))) evaluated directly, on the comb
    and (through the direct path) on an irregular grid."""
    from isac_cli.channel.srs import channel_on_tones, srs_subcarriers, tone_offsets_hz

    rng = np.random.default_rng(3)
    tone = tone_offsets_hz(srs_subcarriers(624, 2, 1, 106), 30e3, 106)
    delay = 2e-7 + 1e-6 * rng.random((3, 4, 1, 64))  # [path, rx, tx, occasion]
    gain = rng.standard_normal(delay.shape) + 1j * rng.standard_normal(delay.shape)
    ref, fc = 1.7e-7, 3.31968e9

    def direct(t):
        ph = np.exp(-2j * np.pi * (fc * delay[..., None] + (delay - ref)[..., None] * t))
        return np.sum(gain[..., None] * ph, axis=0)

    got = channel_on_tones(delay, gain, fc, tone, ref)
    assert got.shape == (4, 1, 64, 624)
    # phase arguments reach ~1e4 rad: rounding of the reference itself is ~1e-12 relative
    np.testing.assert_allclose(got, direct(tone), rtol=0, atol=1e-11 * np.abs(got).max())
    irregular = np.sort(rng.uniform(-9e6, 9e6, 50))
    np.testing.assert_allclose(channel_on_tones(delay, gain, fc, irregular, ref), direct(irregular),
                               rtol=0, atol=1e-11 * np.abs(got).max())

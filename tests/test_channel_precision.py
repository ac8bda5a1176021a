"""The SRS channel in single precision (``SRS_CHANNEL_DTYPE``) against the double-precision forms
it replaced: each within a few float32 rounding steps of the exact value, and no closer to
anything else (the bounds are far below the quantities they compare)."""

import numpy as np
import pytest
from conftest import run_config

from isac_cli.channel import impairments as imp
from isac_cli.channel.emulator import SRS_CHANNEL_DTYPE, ChannelEmulator
from isac_cli.channel.scene import Scene
from isac_cli.channel.srs import channel_on_tones
from isac_cli.config import ImpairmentConfig

EPS32 = float(np.finfo(np.float32).eps)  # 1.19e-7


def test_single_precision_phasors_round_the_double_precision_sum():
    rng = np.random.default_rng(3)
    delay = rng.uniform(1e-7, 6e-7, (3, 4, 1, 64))  # [path, rx, tx, occasion]
    gain = rng.standard_normal(delay.shape) + 1j * rng.standard_normal(delay.shape)
    tone = (np.arange(624) * 2 - 624) * 15e3  # a comb-2 grid [Hz]
    ref = 1.5e-7
    h64 = channel_on_tones(delay, gain, 3.5e9, tone, ref, np.complex64)
    h128 = channel_on_tones(delay, gain, 3.5e9, tone, ref)
    assert h64.dtype == np.complex64 and h128.dtype == np.complex128 and h64.shape == h128.shape
    err = np.abs(h64 - h128) / np.abs(gain).sum(axis=0)[..., None]  # relative to the sum's scale
    assert err.max() < 8 * EPS32
    assert np.abs(h128).mean() > 1e4 * 8 * EPS32  # the bound says something about h


def test_occasion_rotation_is_the_product_of_every_occasion_phase():
    t = np.arange(64) * 0.01
    f = np.linspace(-4.5e6, 4.5e6, 312)
    cfg = ImpairmentConfig(timing_jitter_sigma_s=3e-9, timing_cpi_sigma_s=5e-9, phase_noise_sigma_deg=2.0,
                           cfo_jitter_sigma_hz=0.2, sampling_clock_offset_ppm=0.1)
    cfo = 2 * np.pi * 1.5 * t + 4.0  # the emulator's CFO phase, large arguments included
    rot = imp.occasion_rotation(cfg, 7, 0, 3, t, 0.01, f, cfo)
    st = imp.occasion_state(cfg, 7, 0, 3, t, 0.01)
    expect = imp.apply_occasion_state(np.ones((1, 1, 64, 312), complex), st, f)[0, 0] * np.exp(1j * cfo)[:, None]
    assert rot.dtype == SRS_CHANNEL_DTYPE and rot.shape == (64, 312)
    assert np.abs(rot - expect).max() < 8 * EPS32  # unit phasors: an absolute phase error [rad]
    # the phase terms alone (no timing): tone-independent, one column
    only = imp.occasion_rotation(ImpairmentConfig(), 7, 0, 3, t, 0.01, f, cfo)
    assert only.shape == (64, 1)
    assert np.abs(only[:, 0] - np.exp(1j * cfo)).max() < 8 * EPS32
    assert imp.occasion_rotation(ImpairmentConfig(), 7, 0, 3, t, 0.01, f) is None
    # carrier-phase mechanisms without a timing term stay tone-independent too
    ph = ImpairmentConfig(phase_noise_sigma_deg=2.0, cfo_jitter_sigma_hz=0.2)
    rot = imp.occasion_rotation(ph, 7, 0, 3, t, 0.01, f, cfo)
    st = imp.occasion_state(ph, 7, 0, 3, t, 0.01)
    assert rot.shape == (64, 1) and np.abs(rot[:, 0] - np.exp(1j * (st.phase_rad + cfo))).max() < 8 * EPS32


def test_estimates_carry_the_double_precision_channel_to_float32_rounding():
    """The emulator's noise-free channel against the same sum formed in double precision: the
    static taps and the echo on the tones, the CFO and the per-CPI timing error applied."""
    cfg = run_config(impairments=dict(cfo_hz=1.5, cfo_random_phase=True, timing_cpi_sigma_s=5e-9))
    em = ChannelEmulator(cfg, Scene(name="flat"))
    c, seed = 9, 11
    front = em.front(c, seed)
    pc = em.pairs[0]
    paths = em.tracer.static_paths(pc.tx.positions_m, em.rx.positions_m, pc.tx.centre_m, em.rx.centre_m)
    from isac_cli.channel.tracer import truncate_static

    kept, _ = truncate_static(paths, cfg.channel.num_static_taps)
    static = channel_on_tones(kept.delay_s, kept.gain, em.carrier_hz, pc.tone_hz, pc.ref_delay_s)
    t = em.occasion_times(c)
    pos, _ = em.trajectories[0].state(t)
    e = em.tracer.echo_paths(pc.tx.positions_m, em.rx.positions_m, pc.tx.centre_m, em.rx.centre_m, pos, em.rcs_m2[0])
    echo = channel_on_tones(e.delay_s.transpose(1, 2, 0)[None], e.gain.transpose(1, 2, 0)[None], em.carrier_hz,
                            pc.tone_hz, pc.ref_delay_s)
    from isac_cli.config import rng_for

    cfo = 2 * np.pi * 1.5 * (t - t[0]) + rng_for(seed, "channel", "cfo", c).uniform(0, 2 * np.pi)
    st = imp.occasion_state(cfg.impairments, seed, 0, c, t, em.t_srs)
    expect = imp.apply_occasion_state(static[:, :, None, :] + echo, st, pc.tone_hz) * np.exp(1j * cfo)[:, None]
    got = front.h_true[0]
    assert got.dtype == SRS_CHANNEL_DTYPE
    scale = np.abs(static).max()
    assert np.abs(got - expect).max() < 16 * EPS32 * scale
    # far below the echo the sensing looks for, and below the estimate's own noise
    assert np.abs(echo).max() > 1e3 * 16 * EPS32 * scale
    assert np.sqrt(em.tone_noise_var()) > 1e2 * 16 * EPS32 * scale
    # the estimate is that channel plus its noise, whose variance is the link budget's
    noise = front.estimates[0] - expect
    # |n|^2 of a circular complex Gaussian is exponential: the sample mean's relative sd is 1/sqrt(n)
    assert np.mean(np.abs(noise) ** 2) == pytest.approx(em.tone_noise_var(), rel=5 / np.sqrt(noise.size))

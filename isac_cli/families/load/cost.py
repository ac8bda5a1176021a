"""Per-CPI cost split of the loaded link's waveform level (a benchmark, never a test).

``python -m isac_cli.families.load.cost [campaigns/load.yaml] [--cpis N]`` times, in process CPU
seconds on one core, each part of one CPI of every configuration: the channel on the SRS tones,
the SRS symbols' OFDM synthesis, their thermal noise, the PUSCH peak law, the output stage,
demodulation + comb LS, the estimate diagnostics, the gNB sensing stage and the SM-SENS codec,
plus the run-long link trace (scheduler, outer loop, decoding) per CPI. The parts re-run the
functions :meth:`isac_cli.channel.emulator.ChannelEmulator.cpi` calls, on the same arrays; the
sum is checked against a timed ``cpi`` call.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ...campaign.manifest import load_campaign
from ...channel.emulator import ChannelEmulator
from ...channel.srs import OutputStage, add_thermal_noise, ofdm_symbols, output_stage_detail
from ...channel.uplink import array_peak, gaussian_clip_count
from ...config import rng_for
from ...constants import SC_PER_PRB
from ...determinism import compute_boundary
from ...phy.preprocess import comb_ls


def _cpu(fn, reps: int):
    t = time.process_time()
    for _ in range(reps):
        r = fn()
    return (time.process_time() - t) / reps * 1e3, r


@compute_boundary  # one core, as a node of isac run
def cost_split(cfg, scene, cpis: int = 8, seed: int = 1001) -> dict[str, float]:
    """Mean CPU milliseconds per CPI of each part (see module docstring)."""
    from ...phy.pipeline import SensingPipeline
    from ...phy.sm_sens import ReportLimits, decode, encode

    em = ChannelEmulator(cfg, scene)
    num = em.numerology
    sc = cfg.scenario()
    phy = SensingPipeline.from_config(sc, cfg.sensing)
    limits = ReportLimits(*phy.report_limits_m)
    t0 = time.process_time()
    if cfg.channel.uplink is not None:
        em.link_trace(seed)
    link_ms = (time.process_time() - t0) * 1e3 / em.num_cpi
    parts: dict[str, list[float]] = {}

    def add(k, v):
        parts.setdefault(k, []).append(v)

    pc = em.pairs[0]
    amp = np.sqrt(em.tone_power_mw)
    n_sc = cfg.radio.num_prb * SC_PER_PRB
    b = (pc.subcarriers - n_sc // 2) % num.fft_size
    os_ = cfg.channel.output_stage
    st = OutputStage(os_.kind, os_.headroom_db, os_.gain_db, os_.bits)
    for c in range(cpis):
        ms, h = _cpu(lambda: em.true_channel(c), 1)
        add("channel on the SRS tones (static + echo)", ms)
        h = h[0][:, 0]

        def synth():
            g = np.zeros((h.shape[0], h.shape[1], num.fft_size), complex)
            g[..., b] = h * (amp * pc.sequence)
            return ofdm_symbols(g, num.cp_length)

        ms, x = _cpu(synth, 1)
        add("SRS OFDM synthesis (RE map, IFFT, CP)", ms)
        rng = rng_for(seed, "channel", "noise", c)
        ms, x = _cpu(lambda: add_thermal_noise(x, rng, em.noise_sc_mw), 1)
        add("thermal noise on the SRS symbols", ms)
        other = None
        if cfg.channel.uplink is not None:
            def peak():
                cov, n, coh = em.link_trace(seed).window_groups(c, em.noise_sc_mw, num.fft_size)
                pk = array_peak(rng_for(seed, "channel", "pusch_peak", c), cov, n, coh)
                return cov, n, pk

            ms, (cov, n, pk) = _cpu(peak, 1)
            add("PUSCH peak law (window covariances, draws)", ms)
            other = pk.max(axis=1)
        ms, res = _cpu(lambda: output_stage_detail(x, st, other), 1)
        if cfg.channel.uplink is not None:
            def clips():
                lim = (st.full_scale + 0.5) / res.gain[:, None, None]
                power = np.real(np.diagonal(cov, axis1=-2, axis2=-1))
                return gaussian_clip_count(rng_for(seed, "channel", "pusch_clip", c), power, n[..., None],
                                           pk[..., None], lim)
            ms += _cpu(clips, 1)[0]
        add("output stage (gain, quantise, clip, error)", ms)
        ms, yf = _cpu(lambda: np.fft.fft(res.y[..., num.cp_length:], axis=-1, norm="ortho"), 1)
        add("OFDM demodulation (the received grid)", ms)
        ms, est = _cpu(lambda: comb_ls(yf, amp * pc.sequence, b), 1)
        add("comb LS (the gNB's estimate)", ms)
        ms, _ = _cpu(lambda: float(np.mean(np.abs(est - h) ** 2)), 1)
        add("estimate diagnostics (effective SNR)", ms)
        H = est[:, None].astype(np.complex64)
        if not parts.get("gNB sensing stage"):  # untimed once: loading the compiled OS-CFAR is per process
            phy.process(H, 0, c, float(em.cpi_centre(c)))
        ms, (rep, _) = _cpu(lambda: phy.process(H, 0, c, float(em.cpi_centre(c))), 1)
        add("gNB sensing stage", ms)
        ms, _ = _cpu(lambda: decode(encode(rep, limits)), 1)
        add("SM-SENS codec", ms)
        add("link trace (run-long, per CPI)", link_ms)
        ms, _ = _cpu(lambda: em.cpi(c, seed), 1)
        add("_check: ChannelEmulator.cpi as called", ms)
    return {k: float(np.mean(v)) for k, v in parts.items()}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("manifest", nargs="?", default="campaigns/load.yaml")
    ap.add_argument("--cpis", type=int, default=8)
    a = ap.parse_args(argv)
    camp = load_campaign(a.manifest)
    for name, cfg in camp.configs.items():
        split = cost_split(cfg, camp.scene, a.cpis)
        check = split.pop("_check: ChannelEmulator.cpi as called")
        chan = sum(v for k, v in split.items() if k not in ("gNB sensing stage", "SM-SENS codec"))
        print(f"{camp.name}/{name}: CPU ms per CPI (one core, mean of {a.cpis} CPIs)")
        for k, v in split.items():
            print(f"  {k:46s} {v:7.1f}")
        print(f"  {'total':46s} {sum(split.values()):7.1f}   (channel parts {chan:.1f}; cpi() as called {check:.1f})")


if __name__ == "__main__":
    main()

"""The loaded link: slot grid, TBS, QAM, link abstraction, scheduler, output stage, AGC trap.

Known answers are computed by hand from the cited clauses (TS 38.211 / 38.212 / 38.214) or in
closed form; nothing here is a regression number read off a run.
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from conftest import run_config
from isac_cli.channel.emulator import ChannelEmulator
from isac_cli.channel.link_abstraction import bicm_information, block_error_rate, code_blocks, code_blocks_array
from isac_cli.channel.srs import OutputStage, output_stage_detail, srs_subcarriers
from isac_cli.channel.uplink import (DATA, DMRS, EMPTY, SRS, UplinkFrame, array_peak, coherent_peak,
                                     dmrs_symbols_type_a, gaussian_peak, mcs_params, ofdm_symbol_peaks,
                                     pam_labels, pusch_grid, qam_map, transport_block_size)
from isac_cli.config import rng_for

FRAME = UplinkFrame("DDDDDDDSUU", 30e3, 10e-3)


# -- TS 38.214 clause 5.1.3.2 (TBS), by hand --------------------------------------------------

@pytest.mark.parametrize("table, mcs, n_prb, n_sym, n_dmrs, tbs", [
    # MCS 0 (QPSK, R = 120/1024), 5 PRB, 14 symbols, 3 DM-RS symbols (36 RE/PRB):
    # N'_RE = 168 - 36 = 132, N_RE = 660, N_info = 660 * 0.1171875 * 2 = 154.6875 <= 3824;
    # n = max(3, floor(log2 154.69) - 6) = 3, N'_info = 8 floor(154.69 / 8) = 152 -> Table 5.1.3.2-1: 152
    ("qam64", 0, 5, 14, 36, 152),
    # MCS 0, 106 PRB: N_RE = 13992, N_info = 3279.375; n = 11 - 6 = 5, N'_info = 32 * 102 = 3264 -> 3368
    ("qam64", 0, 106, 14, 36, 3368),
    # MCS 1 (QPSK 157/1024), 106 PRB: N_info = 13992 * 0.1533203125 * 2 = 4290.52 > 3824;
    # n = floor(log2 4266.52) - 5 = 7, N'_info = max(3840, 128 round(33.33)) = 4224; R <= 1/4:
    # C = ceil(4248 / 3816) = 2, TBS = 16 ceil(4248 / 16) - 24 = 4232
    ("qam64", 1, 106, 14, 36, 4232),
    # MCS 10 (16QAM 340/1024), 52 PRB, 13 symbols (the SRS slot), 36 DM-RS RE: N'_RE = 120,
    # N_info = 6240 * 1.328125 = 8287.5; n = 13 - 5 = 8, N'_info = 256 * round(32.28) = 8192 <= 8424:
    # TBS = 8 ceil(8216 / 8) - 24 = 8192
    ("qam64", 10, 52, 13, 36, 8192),
    # MCS 28 (64QAM 948/1024), 106 PRB, 14 symbols: N_info = 13992 * 5.5546875 = 77721.19;
    # n = 16 - 5 = 11, N'_info = 2048 * round(37.94) = 77824; C = ceil(77848 / 8424) = 10,
    # TBS = 80 ceil(77848 / 80) - 24 = 77896
    ("qam64", 28, 106, 14, 36, 77896),
    # 256QAM table MCS 27 (8, 948/1024): N_info = 103628.25; n = 11, N'_info = 2048 * 51 = 104448;
    # C = ceil(104472 / 8424) = 13, TBS = 104 ceil(104472 / 104) - 24 = 104496
    ("qam256", 27, 106, 14, 36, 104496),
])
def test_tbs_by_hand(table, mcs, n_prb, n_sym, n_dmrs, tbs):
    qm, r = mcs_params(table, mcs)
    assert transport_block_size(qm, r, n_prb, n_sym, n_dmrs) == tbs


def test_mcs_tables_spectral_efficiency():
    """TS 38.214 Tables 5.1.3.1-1/-2: a few (Q_m, R x 1024) rows and the tables' lengths."""
    assert mcs_params("qam64", 0) == (2, 120 / 1024) and mcs_params("qam64", 17) == (6, 438 / 1024)
    assert mcs_params("qam256", 20) == (8, 682.5 / 1024) and mcs_params("qam256", 26) == (8, 916.5 / 1024)
    with pytest.raises(ValueError):
        mcs_params("qam64", 29)  # 29-31 are reserved (retransmissions)
    with pytest.raises(ValueError):
        mcs_params("qam256", 28)


def test_code_blocks_ts38212():
    # A = 77896 > 3824: CRC 24, R = 0.93 -> BG1, K_cb = 8448: C = ceil(77920 / 8424) = 10, K' = (77920 + 240) / 10
    assert code_blocks(77896, 0.926) == (10, 7816)
    # A = 152 <= 292: BG2, CRC 16, one block of 168 bits
    assert code_blocks(152, 0.117) == (1, 168)
    c, k = code_blocks_array(np.array([77896, 152, 4232]), np.array([0.926, 0.117, 0.153]))
    assert list(c) == [10, 1, 2] and list(k) == [7816, 168, (4256 + 48) // 2]


# -- TS 38.211: DM-RS positions, modulation, the slot grid -----------------------------------------

def test_dmrs_positions_table_6_4_1_1_3_3():
    assert dmrs_symbols_type_a(14, 1) == (2, 11)
    assert dmrs_symbols_type_a(13, 2) == (2, 7, 11)
    assert dmrs_symbols_type_a(12, 3) == (2, 5, 8, 11)
    assert dmrs_symbols_type_a(10, 2, 3) == (3, 6, 9)


@pytest.mark.parametrize("qm", [2, 4, 6, 8])
def test_qam_mapping_ts38211(qm):
    bits = ((np.arange(2**qm)[:, None] >> np.arange(qm - 1, -1, -1)[None]) & 1)
    d = qam_map(bits, qm)
    assert np.mean(np.abs(d) ** 2) == pytest.approx(1.0)  # unit average energy
    assert len(np.unique(np.round(d, 9))) == 2**qm
    # the clause's formula for 16QAM, literally
    if qm == 4:
        b = bits
        ref = ((1 - 2 * b[:, 0]) * (2 - (1 - 2 * b[:, 2])) + 1j * (1 - 2 * b[:, 1]) * (2 - (1 - 2 * b[:, 3]))) / np.sqrt(10)
        assert np.allclose(d, ref)
    # Gray: neighbouring levels of one dimension differ in one bit
    levels, lab = pam_labels(qm)
    assert np.all(np.sum(np.abs(np.diff(lab, axis=0)), axis=1) == 1)
    assert np.allclose(np.sort(np.unique(np.round(d.real, 9))), np.round(levels, 9))


def test_tdd_frame_and_window():
    assert FRAME.slot_s == pytest.approx(0.5e-3) and FRAME.slots_per_period == 20
    assert FRAME.period_pattern == "DDDDDDDSUU" * 2
    assert FRAME.srs_slot_index == 19  # the last U slot of the 10 ms SRS period
    assert list(FRAME.window_slots) == [-11, -10, -1, 0]  # slots 8, 9, 18, 19
    assert FRAME.pusch_symbols(0) == 13 and FRAME.pusch_symbols(-1) == 14
    with pytest.raises(ValueError):
        UplinkFrame("DDDDDDDSUU", 30e3, 10e-3, srs_slot=3).srs_slot_index  # a D slot


def test_pusch_and_srs_resource_elements_disjoint():
    """PUSCH (data and DM-RS) never occupies an SRS RE (TS 38.214 6.2.1: SRS after the PUSCH)."""
    srs_sc = srs_subcarriers(624, 2, 0, 106)
    for off in FRAME.window_slots:
        g = FRAME.resource_grid(int(off), 106, (0, 106), srs_sc)
        pusch = (g == DATA) | (g == DMRS)
        srs = g == SRS
        assert not np.any(pusch & srs)
        if off == 0:
            assert srs.sum() == 624 and np.all(srs[13, srs_sc]) and not srs[:13].any()
            assert not pusch[13].any()
        else:
            assert not srs.any()
        n_sym = FRAME.pusch_symbols(int(off))
        dm = FRAME.dmrs_symbols(n_sym)
        assert np.all(g[list(dm), 0::2] == DMRS) and np.all(g[list(dm), 1::2] == EMPTY)
        data_syms = [l for l in range(n_sym) if l not in dm]
        assert np.all(g[data_syms] == DATA)
        # TBS's N_DMRS^PRB: 12 per DM-RS symbol with two CDM groups without data
        assert FRAME.dmrs_re_per_prb(n_sym) == 12 * len(dm)
        assert (g == DATA).sum() == 106 * (12 * n_sym - FRAME.dmrs_re_per_prb(n_sym))


# -- link abstraction ---------------------------------------------------------------------------

def test_bicm_information_qpsk_is_bi_awgn_capacity():
    """QPSK's BICM information per coded bit equals the binary-input AWGN capacity at Es/N0."""
    def c_bpsk(snr):
        a = np.sqrt(snr)
        return quad(lambda y: np.exp(-(y - a) ** 2 / 2) / np.sqrt(2 * np.pi) * (1 - np.log2(1 + np.exp(-2 * a * y))),
                    -40, 40)[0]

    for snr_db in (-10.0, 0.0, 5.0):
        assert bicm_information(2, np.array(snr_db))[0] == pytest.approx(c_bpsk(10 ** (snr_db / 10)), abs=2e-6)
    # 0 dB: the textbook 0.486 bit
    assert bicm_information(2, np.array(0.0))[0] == pytest.approx(0.4859, abs=1e-4)
    # higher orders carry less per coded bit at the same SNR, all approach 1 at high SNR
    i = [bicm_information(q, np.array(10.0))[0] for q in (2, 4, 6, 8)]
    assert i == sorted(i, reverse=True)
    assert bicm_information(6, np.array(40.0))[0] == pytest.approx(1.0, abs=1e-6)


def test_block_error_rate_normal_approximation():
    """At the rate equal to capacity the normal approximation gives ~50 % (minus the log term);
    BLER falls with SNR and rises with rate."""
    n, k = 10000, 5000
    # mean information exactly k/n, dispersion 0.5: z = 0.5 log2(n) / sqrt(n V) -> eps = Q(z)
    eps = block_error_rate(0.5, 0.5, n, 1, k)
    assert eps == pytest.approx(0.5 * math.erfc(0.5 * math.log2(n) / math.sqrt(n * 0.5) / math.sqrt(2)))
    b = [block_error_rate(*bicm_information(2, np.array(s)), 2000, 1, 300) for s in (-6.0, -4.0, -2.0, 0.0)]
    assert all(x > y for x, y in zip(b, b[1:]))
    # C blocks fail if any fails
    e1 = float(block_error_rate(0.6, 0.4, 4000, 1, 2300))
    assert block_error_rate(0.6, 0.4, 4 * 4000, 4, 2300) == pytest.approx(1 - (1 - e1) ** 4)


# -- scheduler -------------------------------------------------------------------------------

def _link_cfg(rate, **ul):
    return run_config(num_cpi=3, channel=dict(fidelity="waveform", uplink=dict(offered_rate_mbps=rate, **ul)))


def test_idle_link_minimum_grant_signalling_only(flat_scene):
    em = ChannelEmulator(_link_cfg(0.0), flat_scene)
    tr = em.link_trace(5)
    s = tr.slots
    g = s["kind"] != 0
    # one 5-PRB MCS-0 grant per 100 ms: 19.2 s of ... here 3 CPIs = 1.92 s -> 20 grants
    assert g.sum() == math.ceil(3 * 0.64 / 0.1)
    assert set(s["mcs"][g]) == {0} and set(s["n_prb"][g]) == {5}
    assert s["user_bits"].sum() == 0
    # every grant carries TBS(MCS 0, 5 PRB) = 152 (14-symbol slot) or 120 (13-symbol SRS slot)
    assert set(s["tbs"][g]) <= {152, transport_block_size(2, 120 / 1024, 5, 13, 36)}


def test_loaded_link_carries_the_flow_on_the_full_band(flat_scene):
    em = ChannelEmulator(_link_cfg(10.0), flat_scene)
    tr = em.link_trace(5)
    s = tr.slots
    d = s["kind"] == 2
    assert set(s["n_prb"][d]) == {106}
    # CBR 10 Mbit/s: every packet that arrived before the last uplink slot is delivered
    radio = 3 * 0.64
    assert s["user_bits"].sum() / radio / 1e6 == pytest.approx(10.0, rel=0.01)
    assert s["buffer_bits"][-1] <= 12000 * 5
    # lowest MCS whose TBS carries the buffer, never above the outer loop's
    assert np.all(s["mcs"][d] <= s["mcs_olla"][d])
    # power-rich link (44 dB per-RE SINR): the outer loop sits at the top of the table, BLER ~ 0
    assert set(s["mcs_olla"][d]) == {28} and s["bler"][d].max() < 1e-6


def test_outer_loop_converges_to_the_bler_target(flat_scene):
    """Channel-limited link (the buffer policy at a 256QAM ceiling, UE 30 dB weaker via a raised
    noise margin): the realised BLER of the outer loop's MCS approaches the 10 % target."""
    cfg = run_config(num_cpi=6, radio=dict(interference_margin_db=30.0),
                     channel=dict(fidelity="waveform", uplink=dict(offered_rate_mbps=200.0, prb_policy="buffer",
                                                                   mcs_table="qam256", olla_step_db=0.5)))
    tr = ChannelEmulator(cfg, flat_scene).link_trace(3)
    s = tr.slots
    d = s["kind"] == 2
    late = d & (s["cpi"] >= 2)
    bler = 1 - s["ack"][late].mean()
    assert bler == pytest.approx(0.10, abs=0.03)
    assert 0 < s["mcs"][late].mean() < 27


# -- PUSCH peak law against exact generation ----------------------------------------------------

def test_gaussian_peak_law():
    """The drawn maximum of n CN(0, P) samples has CDF erf(m / sqrt P)^(2n)."""
    rng = np.random.default_rng(0)
    p, n = 2.0, 1536
    m = gaussian_peak(rng, np.full(20000, p), np.full(20000, n))
    for q in (0.1, 0.5, 0.9):
        mq = np.quantile(m, q)
        assert math.erf(mq / math.sqrt(p)) ** (2 * n) == pytest.approx(q, abs=0.015)
    x = np.sqrt(p / 2) * (rng.standard_normal((2000, n)) + 1j * rng.standard_normal((2000, n)))
    exact = np.maximum(np.abs(x.real), np.abs(x.imag)).max(axis=1)
    assert np.median(exact) == pytest.approx(np.median(m), rel=0.01)


def test_coherent_peak_rank_one():
    """Four elements seeing one signal with equal phases: the array peak is one element's."""
    rng = np.random.default_rng(1)
    u = np.full((4000, 4), 0.5 + 0j)
    m = coherent_peak(rng, np.full(4000, 4.0), u, np.full(4000, 1000))
    single = gaussian_peak(rng, np.full(4000, 1.0), np.full(4000, 1000))
    assert np.median(m) == pytest.approx(np.median(single), rel=0.01)


def test_pusch_peak_model_against_exact_ofdm_symbols(flat_scene):
    """Full-band 64QAM PUSCH symbols through the flat-LOS channel: the model's peak over the
    array matches the exact OFDM symbols' (QAM payload from a seeded stream) within 0.15 dB."""
    em = ChannelEmulator(_link_cfg(10.0), flat_scene)
    h = em.flow_static  # [rx, sc]
    g = FRAME.resource_grid(-1, 106, (0, 106), em.pairs[0].subcarriers)
    rng = rng_for(1, "test", "payload")
    exact = []
    for _ in range(40):
        x = pusch_grid(rng, g, 6, em.tone_power_mw)  # [14, sc]
        data = [l for l in range(14) if l not in FRAME.dmrs_symbols(14)]
        f = h[:, None, :] * x[None, data]
        exact.append(ofdm_symbol_peaks(f, 106, 1536).max())
    tr = em.link_trace(1)
    cov = tr.cum_data_cov_mw[106][None, None]
    model = array_peak(np.random.default_rng(2), np.broadcast_to(cov, (2000, 1, 4, 4)), np.full((2000, 1), 11 * 1536),
                       np.array([True]))
    assert 20 * np.log10(np.median(exact) / np.median(model)) == pytest.approx(0.0, abs=0.15)


def test_pusch_channel_leaves_out_a_negligible_echo(flat_scene):
    """The PUSCH uses the static channel: the UAV echo is <= -30 dB of it over the transit."""
    em = ChannelEmulator(_link_cfg(10.0), flat_scene)
    st = em.flow_static
    worst = max(10 * np.log10(np.mean(np.abs(em.flow_channel(c) - st[:, None]) ** 2, axis=(0, 2)).max()
                             / np.mean(np.abs(st) ** 2)) for c in range(0, em.num_cpi))
    assert worst < -30.0


# -- output stage --------------------------------------------------------------------------------

def test_16bit_quantisation_noise_of_full_scale_gaussian():
    """Pinned gain of 1 LSB per unit, a Gaussian input filling the 16-bit range (sigma = FS / 6
    per component: P(|x| > FS) = 2e-9, so no sample clips): the rounding error per component is
    uniform on one LSB, Delta^2 / 12 (a single clipped sample would dominate the mean)."""
    rng = np.random.default_rng(3)
    st = OutputStage("pinned", gain_db=0.0, bits=16)
    sigma = st.full_scale / 6
    n = 2**20
    x = sigma * (rng.standard_normal((1, 4, n // 4)) + 1j * rng.standard_normal((1, 4, n // 4)))
    r = output_stage_detail(x, st)
    assert r.clipped == 0 and np.max(np.abs(x.real)) > 0.75 * st.full_scale
    q_per_component = r.quant_noise_mw / 2
    # var(e^2) for e ~ U(-1/2, 1/2) is 1/80 - 1/144; 5 sigma over 2n components
    tol = 5 * math.sqrt((1 / 80 - 1 / 144) / (2 * n))
    assert q_per_component == pytest.approx(1 / 12, abs=tol)
    # in physical units the step is 1 / g: at gain 2^k the noise drops by 4^k
    r2 = output_stage_detail(x / 8, OutputStage("pinned", gain_db=20 * math.log10(8), bits=16))
    assert r2.quant_noise_mw / 2 == pytest.approx(1 / 12 / 64, rel=5 * tol * 12)


def test_quantisation_noise_in_the_srs_estimate(flat_scene):
    """The estimate's extra noise equals the closed form Delta^2 / 6 per complex RE."""
    # an 8-bit wire pinned 12.7 dB below where the SRS peak would reach full scale
    cfg = run_config(num_cpi=2, channel=dict(fidelity="waveform", output_stage=dict(kind="pinned", gain_db=116.0, bits=8)),
                     impairments=dict(cfo_hz=0.0, cfo_random_phase=False))
    em = ChannelEmulator(cfg, flat_scene)
    _, d = em.cpi(0, 4)
    assert d["cpi"]["clipped_samples"] == 0
    q_rel = 10 ** (d["cpi"]["quant_noise_rel_db"] / 10)
    g = 10 ** (116.0 / 20)
    # step 1 / g: Delta^2 / 12 per component, Delta^2 / 6 per complex sample
    assert q_rel * em.noise_sc_mw == pytest.approx(1 / (6 * g**2), rel=0.01)
    snr_th, snr_eff = d["pairs"][0]["srs_snr_thermal_db"], d["pairs"][0]["srs_snr_eff_db"]
    expected = snr_th - 10 * np.log10(1 + q_rel)
    assert snr_eff == pytest.approx(expected, abs=0.1)


def _arms(flat_scene, kind, gain_db=0.0):
    out = {}
    for rate in (0.0, 10.0):
        cfg = run_config(num_cpi=1, channel=dict(fidelity="waveform", output_stage=dict(kind=kind, gain_db=gain_db),
                                                uplink=dict(offered_rate_mbps=rate)))
        out[rate] = ChannelEmulator(cfg, flat_scene).cpi(0, 11)[1]
    return out


def test_pinned_arms_share_the_quantiser_gain_and_do_not_clip(flat_scene):
    d = _arms(flat_scene, "pinned", 150.0)
    assert d[0.0]["cpi"]["output_gain_db"] == d[10.0]["cpi"]["output_gain_db"] == pytest.approx(150.0)
    assert d[0.0]["cpi"]["clipped_samples"] == d[10.0]["cpi"]["clipped_samples"] == 0
    assert d[0.0]["cpi"]["quant_noise_rel_db"] == pytest.approx(d[10.0]["cpi"]["quant_noise_rel_db"], abs=1e-3)


def test_agc_arms_do_not_share_the_gain(flat_scene):
    """The trap: the loaded stream's PUSCH peaks (CP-OFDM QAM, +3 dB power over the low-crest
    Zadoff-Chu SRS symbol) lower the running-peak AGC gain by ~11 dB."""
    d = _arms(flat_scene, "agc")
    gi, gl = d[0.0]["cpi"]["output_gain_db"], d[10.0]["cpi"]["output_gain_db"]
    # the AGC law, gain = headroom x full scale / running peak: the loaded arm's running peak is its
    # PUSCH peak, the idle arm's its SRS peak (its own PUSCH-over-SRS ratio is negative), so the gap is
    # the loaded stream's PUSCH-over-SRS peak ratio, less the occasions before the running peak
    # reaches it (the reported gain is the mean over occasions)
    peak_gap_db = d[10.0]["cpi"]["pusch_peak_over_srs_db"] - max(0.0, d[0.0]["cpi"]["pusch_peak_over_srs_db"])
    assert peak_gap_db > 8.0 and gi - gl == pytest.approx(peak_gap_db, abs=0.5)  # 11.77 against 11.83 dB
    assert d[10.0]["cpi"]["quant_noise_rel_db"] - d[0.0]["cpi"]["quant_noise_rel_db"] == pytest.approx(gi - gl, abs=0.5)
    assert d[0.0]["cpi"]["clipped_samples"] == d[10.0]["cpi"]["clipped_samples"] == 0


def test_pinned_gain_too_hot_clips_the_pusch(flat_scene):
    """A gain that puts the PUSCH peaks past full scale is counted (model draw) even when the
    SRS symbol itself stays inside."""
    d = _arms(flat_scene, "pinned", 166.0)
    assert d[0.0]["cpi"]["clipped_srs_samples"] == 0
    assert d[10.0]["cpi"]["clipped_samples"] > d[10.0]["cpi"]["clipped_srs_samples"]


# -- campaigns, metric family, paired comparison -------------------------------------------------

def test_paired_summary_known_answer():
    import pandas as pd

    from isac_cli.families.load.metrics import paired_summary, reference_of

    assert reference_of("load", {"idle", "load"}) == "idle"
    assert reference_of("load_q8", {"idle", "load", "idle_q8", "load_q8"}) == "idle_q8"
    assert reference_of("idle_q8", {"idle", "idle_q8"}) is None
    v_idle = np.array([1.0, 2.0, 3.0])
    d = pd.DataFrame({"configuration": "load", "reference": "idle", "seed": [1, 2, 3], "metric": "m",
                      "value": v_idle + [0.1, -0.1, 0.3], "reference_value": v_idle})
    d["difference"] = d.value - d.reference_value
    s = paired_summary(d).iloc[0]
    assert s.diff_mean == pytest.approx(0.1) and s.diff_sd == pytest.approx(0.2)
    assert s.seed_sd == pytest.approx(max(np.std(v_idle, ddof=1), np.std(d.value, ddof=1)))
    assert s.within_spread and not s.identical
    d2 = d.assign(value=d.reference_value, difference=0.0)
    s2 = paired_summary(d2).iloc[0]
    assert s2.identical and s2.within_spread
    d3 = d.assign(value=d.reference_value + 5.0, difference=5.0)
    assert not paired_summary(d3).iloc[0].within_spread


def test_load_campaign_arms_through_the_sensing_stage():
    """Two CPIs of both arms of campaigns/load.yaml: the link family reads what the emulator
    wrote; with the gain pinned the SRS estimates - hence the detections - are identical."""
    from pathlib import Path

    import pandas as pd

    from isac_cli.campaign.manifest import load_campaign
    from isac_cli.campaign.stages import compute_sensing
    from isac_cli.plugins import RunData, compute_family

    camp = load_campaign(Path(__file__).resolve().parents[1] / "campaigns" / "load.yaml")
    out = {}
    for conf in ("idle", "load"):
        cfg = camp.configs[conf].model_copy(update={"num_cpi": 2})
        tables = compute_sensing(cfg.scenario(), cfg.sensing, camp.scene, 1001, {})
        run = RunData({"campaign": "load", "configuration": conf, "seed": 1001}, cfg,
                      {"cpi": lambda t=tables: t["cpi"]})
        out[conf] = (tables, {r["metric"]: r["value"] for r in compute_family("link", run).rows})
    (ti, li), (tl, ll) = out["idle"], out["load"]
    assert li["output_gain_db"] == ll["output_gain_db"] == pytest.approx(150.0)
    assert li["clipped_samples"] == ll["clipped_samples"] == 0
    assert li["mcs"] == 0 and li["prb"] == 5 and li["throughput_mbps"] == 0
    assert ll["prb"] == 106 and ll["throughput_mbps"] == pytest.approx(10.0, rel=0.02) and 0 < ll["mcs"] <= 28
    pd.testing.assert_frame_equal(ti["detections"], tl["detections"])


def test_exact_pusch_samples_give_the_model_gain(flat_scene):
    """pusch_samples: exact (the PUSCH symbols generated: seeded 64QAM payload, channel, OFDM,
    noise) and the peak law set the running-peak AGC gain of a loaded CPI alike: over three
    seeds of 8-occasion CPIs the mean difference is within 0.3 dB (one CPI's running maximum
    fluctuates by ~0.3 dB either way)."""
    diff = []
    for seed in (21, 22, 23):
        g = {}
        for mode in ("model", "exact"):
            cfg = run_config(num_cpi=1, srs=dict(num_occasions=8),
                             channel=dict(fidelity="waveform", uplink=dict(offered_rate_mbps=10.0, pusch_samples=mode)))
            g[mode] = ChannelEmulator(cfg, flat_scene).cpi(0, seed)[1]["cpi"]["output_gain_db"]
        diff.append(g["exact"] - g["model"])
    assert np.mean(diff) == pytest.approx(0.0, abs=0.3)
    assert np.max(np.abs(diff)) < 1.0


@pytest.mark.parametrize("kind, gain_db", [("agc", 0.0), ("pinned", 96.0), ("pinned", 104.0)])
def test_output_stage_compiled_pass_equals_numpy_bit_for_bit(kind, gain_db):
    pytest.importorskip("numba")
    rng = np.random.default_rng(11)
    # a heavy tail, so the pinned gains clip a few to a third of the components (both signs)
    x = (rng.standard_t(3, (3, 12, 400)) + 1j * rng.standard_t(3, (3, 12, 400))) * 1e-1
    st = OutputStage(kind, headroom_db=3.0, gain_db=gain_db, bits=16)
    other = np.abs(rng.standard_normal(12))
    a = output_stage_detail(x, st, other, backend="numpy")
    b = output_stage_detail(x, st, other)
    if kind == "pinned":
        assert a.clipped > 100
    assert b.clipped == a.clipped and b.quant_noise_mw == a.quant_noise_mw
    assert np.array_equal(a.y.view(float), b.y.view(float)) and np.array_equal(a.gain, b.gain)


def test_output_stage_without_numba_is_the_numpy_pass(monkeypatch):
    import isac_cli.channel.srs as srs

    monkeypatch.setattr(srs, "_KERNEL", [None])  # as when numba does not load
    rng = np.random.default_rng(2)
    x = rng.standard_normal((2, 4, 64)) + 1j * rng.standard_normal((2, 4, 64))
    st = OutputStage("pinned", gain_db=84.0, bits=16)
    a, b = output_stage_detail(x, st, backend="numpy"), output_stage_detail(x, st)
    assert a.clipped == b.clipped > 0 and np.array_equal(a.y, b.y) and a.quant_noise_mw == b.quant_noise_mw
    with pytest.raises(ValueError, match="expected auto or numpy"):
        output_stage_detail(x, st, backend="cuda")

import numpy as np
import pytest

from isac_cli.constants import SPEED_OF_LIGHT
from isac_cli.phy import cfar as cf
from isac_cli.phy.aoa import dual_phase_ramp_upa, interferometric_ula
from isac_cli.phy.pipeline import SensingConfig, SensingPipeline
from isac_cli.phy.preprocess import compensate_cfo, deflate, dominant_left_vector, estimate_cfo_phase_step
from isac_cli.phy.rdmap import noncoherent_sum

FC = 3319.68e6
LAM = SPEED_OF_LIGHT / FC
T_SRS = 0.01
DF = 60e3
N_OCC, N_TONE, N_RX = 64, 624, 4


def synth(targets, static_amp=1.0, noise_var=1.0, rows=1, cols=4, seed=0, cfo_step=0.0):
    """H[rx, 1, occ, tone]: static path + point scatterers (excess range [m], v_bi [m/s], az, el [deg], amp)."""
    rng = np.random.default_rng(seed)
    k = np.arange(N_TONE)
    l = np.arange(N_OCC)
    e = np.arange(rows * cols)
    r_i, c_i = e // cols, e % cols
    h = np.zeros((rows * cols, N_OCC, N_TONE), complex)
    h += static_amp * np.exp(1j * 0.3)
    for dr, v, az, el, amp in targets:
        az, el = np.radians(az), np.radians(el)
        steer = np.exp(1j * np.pi * (c_i * np.sin(az) * np.cos(el) + r_i * np.sin(el)))
        rng_ph = np.exp(-2j * np.pi * DF * k * dr / SPEED_OF_LIGHT)
        dop = np.exp(2j * np.pi * v / LAM * l * T_SRS)
        h += amp * steer[:, None, None] * dop[None, :, None] * rng_ph[None, None, :]
    h *= np.exp(1j * cfo_step * l)[None, :, None]
    h += np.sqrt(noise_var / 2) * (rng.standard_normal(h.shape) + 1j * rng.standard_normal(h.shape))
    return h[:, None]


def pipeline(rows=1, cols=4, **over):
    from isac_cli.config import Numerology, RadioConfig, SrsConfig

    cfg = SensingConfig.model_validate(over)
    num = Numerology(RadioConfig(carrier_hz=FC), SrsConfig(period_s=T_SRS, comb=2, num_tones=N_TONE))
    assert num.tone_spacing_hz == DF
    return SensingPipeline(cfg, num, rows, cols, 0.5)


# per-tone amplitude giving a given coherent cell SNR on one port: |A|^2 N_occ N_tone / sigma^2
def amp_for_cell_snr_db(snr_db):
    return np.sqrt(10 ** (snr_db / 10) / (N_OCC * N_TONE))


@pytest.mark.parametrize("v_bi", [1.75, -1.2])
def test_point_scatterer_detected_at_right_cell_and_bearing(v_bi):
    phy = pipeline(nms_doppler_radius_bins=None, keep_within_db=20.0)
    dr, az = 47.3, -18.0
    h = synth([(dr, v_bi, az, 0.0, amp_for_cell_snr_db(30.0))], static_amp=30.0, seed=3)
    rep, diag = phy.process(h, 0, 0, 0.0)
    d = rep.detections[0]
    assert abs(d.range_bin - dr / phy.range_bin_m) <= 1
    assert abs(d.doppler_bin - (v_bi / phy.doppler_bin_mps + 64)) <= 1
    assert np.sign(d.range_rate_mps) == np.sign(v_bi)
    assert d.azimuth_deg == pytest.approx(az, abs=1.0)
    assert d.excess_range_m == pytest.approx(dr, abs=phy.range_bin_m)


def test_two_scatterers_one_cell_apart():
    a = amp_for_cell_snr_db(35.0)
    res_m = SPEED_OF_LIGHT / ((N_TONE - 1) * DF)
    assert res_m == pytest.approx(8.0, abs=0.05)
    # different Doppler: both survive NMS (Doppler radius 8 bins, 1 m/s apart = 14 bins)
    phy = pipeline(nms_doppler_radius_bins=8)
    h = synth([(40.0, 1.0, 0.0, 0.0, a), (40.0 + res_m, 2.0, 0.0, 0.0, a)], static_amp=10.0, seed=4)
    rep, _ = phy.process(h, 0, 0, 0.0)
    bins = sorted((d.range_bin, d.doppler_bin) for d in rep.detections[:2])
    assert abs(bins[0][0] - 40.0 / phy.range_bin_m) <= 1 and abs(bins[1][0] - (40 + res_m) / phy.range_bin_m) <= 1
    # same Doppler: the map has two peaks, but the 18-bin NMS merges them into one detection
    h = synth([(40.0, 1.0, 0.0, 0.0, a), (40.0 + res_m, 1.0, 0.0, 0.0, a)], static_amp=10.0, seed=5)
    x, _ = phy.clean(h)
    p = np.sum(np.abs(phy.rd_map(x)) ** 2, axis=0)
    col = p[:, int(round(1.0 / phy.doppler_bin_mps)) + 64]
    seg = col[25:50]
    peaks = np.flatnonzero((seg[1:-1] > seg[:-2]) & (seg[1:-1] > seg[2:]) & (seg[1:-1] > 0.3 * seg.max()))
    assert len(peaks) == 2
    rep, _ = phy.process(h, 0, 0, 0.0)
    d_t = int(round(1.0 / phy.doppler_bin_mps)) + 64
    near = [d for d in rep.detections if 25 <= d.range_bin <= 50 and abs(d.doppler_bin - d_t) <= 8]
    assert len(near) == 1 and near[0].snr_db > 30


def test_deflation_suppresses_static_keeps_target():
    a = amp_for_cell_snr_db(40.0)
    h = synth([(50.0, 1.5, 10.0, 0.0, a)], static_amp=3.0, noise_var=0.0)[:, 0]
    static = np.full_like(h, 3.0 * np.exp(1j * 0.3))
    target = h - static
    out = deflate(h, 1)
    # project the output on the static (constant slow-time) and target components
    s_res = np.abs(np.sum(out * static.conj())) ** 2 / np.sum(np.abs(static) ** 2) ** 2
    t_res = np.abs(np.sum(out * target.conj())) ** 2 / np.sum(np.abs(target) ** 2) ** 2
    assert 10 * np.log10(s_res * np.sum(np.abs(static) ** 2) / np.sum(np.abs(static) ** 2)) < -40
    assert 10 * np.log10(t_res) > -1.0


def test_power_iteration_matches_svd():
    rng = np.random.default_rng(1)
    h = rng.standard_normal((3, 64, 100)) + 1j * rng.standard_normal((3, 64, 100))
    h[:, :, :] += 4 * np.exp(1j * rng.uniform(0, 6, (3, 64, 1)))
    u = dominant_left_vector(h, num_iter=500)
    for p in range(3):
        U, s, _ = np.linalg.svd(h[p])
        assert abs(abs(np.vdot(U[:, 0], u[p])) - 1) < 1e-8
    out = deflate(h, 1)
    for p in range(3):
        s_out = np.linalg.svd(out[p], compute_uv=False)
        s_in = np.linalg.svd(h[p], compute_uv=False)
        assert np.allclose(s_out[:-1], s_in[1:], rtol=1e-6)


def test_cfo_estimated_from_data():
    h = synth([(50.0, 1.5, 10.0, 0.0, 0.01)], static_amp=5.0, cfo_step=0.094, seed=2)[:, 0]
    step = estimate_cfo_phase_step(h)
    assert step == pytest.approx(0.094, abs=1e-3)
    z = compensate_cfo(h, step)
    ph = np.unwrap(np.angle(z.mean(axis=(0, 2))))
    assert abs(np.polyfit(np.arange(len(ph)), ph, 1)[0]) < 2e-4  # residual ramp [rad/occasion]


@pytest.mark.parametrize("kind", ["ca", "os"])
def test_closed_form_pfa_on_exponential_noise(kind):
    w = cf.CfarWindow(14, 5, 28, 8)
    pfa = 1e-3
    alpha = cf.scale_factor(kind, "closed_form", w, pfa)
    rng = np.random.default_rng(7)
    fa = tested = 0
    for _ in range(6):
        p = rng.exponential(size=(1024, 128)).astype(np.float32)
        rows = np.arange(40, 980)
        if kind == "ca":
            det = p[rows] > alpha * cf.ca_statistic(p, rows, w)
        else:
            det = cf.os_detect(p, rows, w, cf.os_rank(w), alpha)
        fa += det.sum()
        tested += det.size
    # binomial tolerance for the cells tested (4.5 sd: ~4 % of 722 expected false alarms)
    assert abs(fa / tested - pfa) <= 4.5 * np.sqrt(pfa * (1 - pfa) / tested)


def test_go_closed_form_pfa():
    w = cf.CfarWindow(2, 1, 8, 3)
    assert cf.pfa_go(cf.alpha_go(1e-2, w.num_half), w.num_half) == pytest.approx(1e-2, rel=1e-6)
    alpha = cf.scale_factor("go", "closed_form", w, 1e-2)
    rng = np.random.default_rng(8)
    p = rng.exponential(size=(2048, 128))
    rows = np.arange(20, 2020)
    det = p[rows] > alpha * cf.go_statistic(p, rows, w)
    assert det.mean() == pytest.approx(1e-2, rel=0.1)


def test_go_n1_formula():
    assert cf.pfa_go(3.0, 1) == pytest.approx(2 / 4 - 2 / 5)


@pytest.mark.parametrize("alpha", [1.0, 3.0, 20.0])
def test_os_detect_identical_to_ndimage(alpha, cfar_backend):
    w = cf.CfarWindow(3, 2, 7, 4)
    k = cf.os_rank(w)
    rng = np.random.default_rng(int(alpha))
    p = rng.exponential(size=(96, 32)).astype(np.float32)
    p[40, 10] *= 300
    p[41, 10] *= 50
    p[70, 3] *= 30
    rows = np.arange(0, 96)
    ref = p.astype(np.float64) > alpha * cf.os_statistic_ndimage(p, w, k).astype(np.float64)
    assert np.array_equal(cf.os_detect(p, rows, w, k, alpha, backend=cfar_backend), ref)
    stat = cf.os_statistic_exact(p, np.repeat(rows, 32), np.tile(np.arange(32), 96), w, k).reshape(96, 32)
    assert np.array_equal(stat.astype(np.float32), cf.os_statistic_ndimage(p, w, k))


def test_upa_recovers_elevation_and_reduces_to_ula():
    az, el = np.radians(-25.0), np.radians(22.0)
    rows, cols = 2, 4
    e = np.arange(8)
    a = np.exp(1j * np.pi * ((e % cols) * np.sin(az) * np.cos(el) + (e // cols) * np.sin(el)))
    az_h, el_h = dual_phase_ramp_upa(a, rows, cols)
    assert np.degrees(el_h) == pytest.approx(22.0, abs=1e-9)
    assert np.degrees(az_h) == pytest.approx(-25.0, abs=1e-9)
    row = a[:4]
    az1, el1 = dual_phase_ramp_upa(row, 1, 4)
    assert np.isnan(el1) and az1 == interferometric_ula(row)
    # the ULA alone sees the cone angle asin(sin az cos el), not the azimuth
    assert np.degrees(az1) == pytest.approx(np.degrees(np.arcsin(np.sin(az) * np.cos(el))), abs=1e-9)


def test_upa_pipeline_reports_elevation():
    phy = pipeline(rows=2, cols=4, nms_doppler_radius_bins=None)
    h = synth([(45.0, 1.0, 15.0, 25.0, amp_for_cell_snr_db(30.0))], static_amp=5.0, rows=2, cols=4, seed=9)
    d = phy.process(h, 0, 0, 0.0)[0].detections[0]
    assert d.elevation_deg == pytest.approx(25.0, abs=1.5) and d.azimuth_deg == pytest.approx(15.0, abs=1.5)


def test_gated_map_gives_the_same_report_as_the_full_map():
    phy = pipeline(nms_doppler_radius_bins=None, keep_within_db=20.0)
    h = synth([(47.3, 1.75, -18.0, 0.0, amp_for_cell_snr_db(30.0)), (70.0, -1.0, 30.0, 0.0, amp_for_cell_snr_db(25.0))],
              static_amp=30.0, seed=12)
    gated, _ = phy.process(h, 0, 0, 0.0)
    full, _, maps = phy.process(h, 0, 0, 0.0, keep_maps=True)
    assert maps["power"].shape == (4096, 128)
    assert len(gated) == len(full) >= 2
    for a, b in zip(gated.detections, full.detections):
        assert (a.range_bin, a.doppler_bin) == (b.range_bin, b.doppler_bin)
        # the gated path deflates after the range DFT (float32 rounding differs: ~1e-6 deg)
        assert a.snr_db == pytest.approx(b.snr_db, abs=1e-3) and a.azimuth_deg == pytest.approx(b.azimuth_deg, abs=1e-4)
        assert a.elevation_deg == pytest.approx(b.elevation_deg, abs=1e-4, nan_ok=True)


def test_margin_export_realized_pfa_and_calibration():
    """Target-absent noise: the exported margins give the realized Pfa of any alpha, and the
    learned calibration offset attains the nominal rate."""
    from isac_cli.phy.pipeline import calibration_offset_db, realized_pfa

    phy = pipeline(export_margins=True, cfar={"kind": "os", "threshold_mode": "closed_form", "pfa": 1e-2})

    def margins(seeds):
        counts = 0
        for seed in seeds:
            h = synth([], static_amp=10.0, seed=seed)
            _, diag = phy.process(h, 0, 0, 0.0)
            counts = counts + diag["_margin_hist"]
        return counts

    learn, check = margins(range(100, 104)), margins(range(104, 108))  # disjoint noise draws
    n = check.sum()
    assert n == 4 * len(phy.rows) * 128
    # 4-port chi2(8) cells are not single-look exponential: the closed form misses the rate
    pfa_closed = realized_pfa(check, phy.alpha)
    assert pfa_closed < 0.5e-2
    # the offset learned on one half attains the nominal rate on the other (out of sample), to
    # within a binomial tolerance widened for the cells' shared reference windows (x2 in sd)
    off = calibration_offset_db(learn, phy.alpha, 1e-2)
    assert off < 0
    pfa_cal = realized_pfa(check, phy.alpha * 10 ** (off / 10))
    assert abs(pfa_cal - 1e-2) <= 2 * 4.5 * np.sqrt(1e-2 * (1 - 1e-2) / n)


@pytest.mark.parametrize("kind", ["ca", "os", "go"])
def test_statistic_at_listed_cells_matches_the_map_statistic(kind):
    w = cf.CfarWindow(3, 2, 7, 4)
    k = cf.os_rank(w)
    rng = np.random.default_rng(11)
    p = rng.exponential(size=(80, 32))
    rows = np.arange(80)
    full = {"ca": lambda: cf.ca_statistic(p, rows, w), "go": lambda: cf.go_statistic(p, rows, w),
            "os": lambda: cf.os_statistic_ndimage(p, w, k)}[kind]()
    r = rng.integers(0, 80, 25)
    d = rng.integers(0, 32, 25)
    assert np.allclose(cf.statistic_at(p, r, d, w, kind, k), full[r, d], rtol=1e-10)


def test_reported_margin_is_power_over_threshold():
    for kind in ("ca", "go", "os"):
        phy = pipeline(cfar={"kind": kind, "threshold_mode": "closed_form"})
        h = synth([(47.3, 1.75, -18.0, 0.0, amp_for_cell_snr_db(30.0)), (75.0, -1.0, 20.0, 0.0, amp_for_cell_snr_db(28.0))],
                  static_amp=10.0, seed=13)
        rep, _, maps = phy.process(h, 0, 0, 0.0, keep_maps=True)
        p = maps["power"]
        for det in rep.detections:
            stat = cf.statistic_at(p, np.array([det.range_bin]), np.array([det.doppler_bin]), phy.window, kind, phy.k)
            assert det.cfar_margin_db == pytest.approx(10 * np.log10(p[det.range_bin, det.doppler_bin] / (phy.alpha * stat[0])))
            assert det.cfar_margin_db > 0


def _campaign_cpi(imp, **over):
    from isac_cli.channel.emulator import ChannelEmulator
    from isac_cli.channel.scene import Scene
    from conftest import run_config

    cfg = run_config(impairments=imp, **over)
    em = ChannelEmulator(cfg, Scene(name="flat"))
    return em, SensingPipeline.from_config(cfg)


def test_timing_offset_biases_excess_range_and_phase_offsets_bias_bearing():
    em0, phy = _campaign_cpi({})
    em1, _ = _campaign_cpi({"timing_offset_s": 8.0 / SPEED_OF_LIGHT})
    em2, _ = _campaign_cpi({"rx_phase_offsets_deg": [0.0, 30.0, 60.0, 90.0]})
    d0 = phy.process(em0.cpi(5, 1)[0][0], 0, 5, 0.0)[0].detections[0]
    d1 = phy.process(em1.cpi(5, 1)[0][0], 0, 5, 0.0)[0].detections[0]
    d2 = phy.process(em2.cpi(5, 1)[0][0], 0, 5, 0.0)[0].detections[0]
    assert d1.excess_range_m - d0.excess_range_m == pytest.approx(-8.0, abs=phy.range_bin_m)
    # a 30 deg per-element ramp adds 30/180 to the measured sin: bearing shifts by that
    s0 = np.sin(np.radians(d0.azimuth_deg))
    assert np.sin(np.radians(d2.azimuth_deg)) - s0 == pytest.approx(30 / 180, abs=2e-3)


def test_cpi_dropout_rate():
    em, _ = _campaign_cpi({"cpi_drop_probability": 0.2}, num_cpi=400)
    drops = np.array([em.dropped(c, 3) for c in range(400)])
    # binomial(400, 0.2): std 8 CPIs; 4 sigma
    assert abs(drops.sum() - 80) < 32
    assert np.array_equal(drops, [em.dropped(c, 3) for c in range(400)])


@pytest.mark.parametrize("rank,window", [(1, "none"), (2, "hann")])
def test_gated_map_deflates_after_the_range_dft_as_the_reference_order_does(rank, window):
    """CFO compensation and deflation act on the occasion axis: applied after the pruned range
    DFT (gated_rd_map) they give the map of compensate -> deflate -> DFT, to float32 rounding."""
    phy = pipeline(clutter_rank=rank, range_window=window)
    h = synth([(47.3, 1.75, -18.0, 0.0, amp_for_cell_snr_db(30.0)), (20.0, -3.0, 5.0, 0.0, amp_for_cell_snr_db(20.0))],
              static_amp=30.0, cfo_step=0.05, seed=5).astype(np.complex64)
    got, _ = phy.gated_rd_map(h)
    x, _ = phy.clean(h)
    ref = phy.rd_map(x, gated=True)
    assert got.shape == ref.shape == (4, len(phy.map_bins), 128)
    # float32 rounding of the strong static return both orders cancel: bound it by the
    # undeflated map's largest cell
    big = np.max(np.abs(phy.rd_map(h.reshape(-1, *h.shape[2:]), gated=True)))
    assert np.max(np.abs(got - ref)) < 1e-6 * big
    # and the static return is gone from both (deflation did act): zero Doppler is at noise level
    p = np.sum(np.abs(got) ** 2, axis=0)
    assert np.median(p[:, 64]) < 10 * np.median(p)


def test_os_detect_exact_with_32_bit_count_lanes(cfar_backend):
    """A ring of more than 2^15 cells: the counts no longer fit the 16-bit lanes' rank test, so
    they are packed two per word; the decisions still equal the k-th order statistic's."""
    w = cf.CfarWindow(50, 20, 150, 80)
    assert w.num_ref >= 2 ** 15
    k = cf.os_rank(w)
    rng = np.random.default_rng(3)
    p = rng.exponential(size=(400, 32)).astype(np.float32)
    p[200, 5] *= 30
    rows = np.arange(198, 202)
    r, d = np.repeat(rows, 32), np.tile(np.arange(32), len(rows))
    stat = np.partition(cf._ring_values_2d(p, r, d, w), k - 1, axis=1)[:, k - 1].reshape(len(rows), 32)
    for alpha in (1.0, 1.2):
        assert np.array_equal(cf.os_detect(p, rows, w, k, alpha, backend=cfar_backend), p[rows] > alpha * stat)


def test_os_backends_decide_a_sensing_map_at_the_tracking_operating_point_exactly(cfar_backend, monkeypatch):
    """alpha = 1 (empirical, 0 dB): a quarter of the cells over threshold, hundreds of them
    within a ladder step of it. Each backend's CFAR cells equal direct counting on the map, and
    the report is that of the full-map reference path (the exact OS statistic of every cell)."""
    h = synth([(47.3, 1.75, -18.0, 0.0, amp_for_cell_snr_db(30.0)), (20.0, -3.0, 5.0, 0.0, amp_for_cell_snr_db(20.0))],
              static_amp=30.0, seed=9).astype(np.complex64)
    phy = pipeline(nms_doppler_radius_bins=None)
    monkeypatch.setenv(cf.BACKEND_ENV, cfar_backend)
    got, diag = phy.process(h, 0, 0, 0.0)
    X, _ = phy.gated_rd_map(h)
    p = noncoherent_sum(X)
    rows = phy.local_rows
    stat = cf.os_statistic_exact(p, np.repeat(rows, 128), np.tile(np.arange(128), len(rows)), phy.window, phy.k)
    exact = p[rows].astype(np.float64) > phy.alpha * stat.reshape(len(rows), 128)
    assert diag["num_cfar_cells"] == int(exact.sum()) > 0.1 * len(rows) * 128
    assert len(got) >= 2 and got.detections[0].range_bin == int(round(47.3 / phy.range_bin_m))


def test_os_backend_choice_is_checked(monkeypatch):
    monkeypatch.setenv(cf.BACKEND_ENV, "fortran")
    with pytest.raises(ValueError, match="ISAC_CFAR_BACKEND='fortran'"):
        cf.os_backend()
    assert cf.os_backend("numpy") == "numpy"
    import importlib.util

    monkeypatch.setattr(importlib.util, "find_spec", lambda name: None)  # numba absent
    assert cf.os_backend("auto") == "numpy"
    with pytest.raises(RuntimeError, match="not installed"):
        cf.os_backend("numba")


@pytest.mark.parametrize("alpha", [0.0, -1.0, float("nan")])
def test_os_detect_rejects_a_multiplier_that_is_not_positive(alpha):
    p = np.ones((40, 16), np.float32)
    with pytest.raises(ValueError, match="alpha must be > 0"):
        cf.os_detect(p, np.arange(10, 20), cf.CfarWindow(2, 1, 4, 2), 10, alpha)


@pytest.mark.parametrize("kind", ["hann", "hamming", "blackman"])
def test_native_cosine_windows_are_scipys_bits(kind):
    """The windows built without importing scipy.signal equal get_window's, bit for bit."""
    from scipy.signal import get_window

    from isac_cli.phy.rdmap import _general_cosine, _COSINE_WINDOWS

    for n in (1, 2, 3, 16, 64, 127, 128, 624, 4096):
        ref = get_window(kind, n, fftbins=False)
        got = _general_cosine(n, _COSINE_WINDOWS[kind])
        assert got.dtype == ref.dtype and np.array_equal(got, ref), (kind, n)


def test_window_mainlobe_and_canceller_image_band():
    from isac_cli.phy.nms import canceller_image_band
    from isac_cli.phy.rdmap import mainlobe_halfwidth_cycles

    assert mainlobe_halfwidth_cycles("none", 64) == pytest.approx(1 / 64, abs=1e-12)
    # the symmetric Hann window's first null is at 2 / (n - 1) cycles per sample
    assert mainlobe_halfwidth_cycles("hann", 64) == pytest.approx(2 / 63, abs=1 / (64 * 64))
    bands = [canceller_image_band(64, 128, "hann"), canceller_image_band(64, 128, "none"),
             canceller_image_band(64, 256, "hann")]
    assert [(b.centre, b.radius) for b in bands] == [(64, 4), (64, 2), (128, 8)]
    assert bands[0].source.all()  # no keep window: every peak's image may show
    # with a 20 dB keep window only peaks within 3.5 native bins of zero Doppler have an image
    # above it: the Dirichlet kernel is -20 dB at ~3.2 bins (1 / (pi f N)), Hann adds < -31 dB
    assert np.flatnonzero(canceller_image_band(64, 128, "hann", 20.0).source).tolist() == list(range(57, 72))


def _slow_target_h(native_bins, snr_db=40.0, seed=6, extra=()):
    v = native_bins * LAM / (N_OCC * T_SRS)  # bistatic range rate [m/s] of that Doppler offset
    return synth([(45.0, v, -5.0, 0.0, amp_for_cell_snr_db(snr_db)), *extra], static_amp=30.0,
                 noise_var=1e-3, seed=seed)


def test_deflation_leaves_a_zero_doppler_image_of_a_slow_target():
    # x - u (u^H x) with u the constant clutter vector is x minus its CPI mean: the mean's windowed
    # spectrum is a replica at zero Doppler, relative amplitude |D_rect(f)| (Dirichlet kernel)
    phy = pipeline(range_window="hann")
    f = 2.5 / N_OCC
    dirichlet = abs(np.sin(np.pi * f * N_OCC) / (N_OCC * np.sin(np.pi * f)))
    x, _ = phy.clean(_slow_target_h(2.5))
    p = np.sum(np.abs(phy.rd_map(x)) ** 2, axis=0)
    rb = int(round(45.0 / phy.range_bin_m))
    col = p[rb - 2:rb + 3].max(axis=0)
    target_bin = 64 + 5
    assert int(np.argmax(col)) == target_bin
    # the Hann window's own response at 2.5 bins (-31.5 dB) adds to or subtracts from the image
    level_db = 10 * np.log10(col[64] / col[target_bin])
    assert level_db == pytest.approx(20 * np.log10(dirichlet), abs=3.5)
    assert col[64] > col[63] and col[64] > col[65]  # a peak of its own, 5 bins from the target


def test_image_band_nms_drops_the_image_and_keeps_a_slow_target_elsewhere():
    base = dict(range_window="hann", nms_range_radius_bins=13, nms_doppler_radius_bins=4, keep_within_db=20.0)
    h = _slow_target_h(2.5)
    rep, _ = pipeline(**base).process(h, 0, 0, 0.0)
    near_zero = [d for d in rep.detections if abs(d.doppler_bin - 64) <= 4]
    assert len(rep.detections) == 2 and len(near_zero) == 1  # the target and its image
    rep, _ = pipeline(**base, nms_image_band=True).process(h, 0, 0, 0.0)
    assert [d.doppler_bin for d in rep.detections] == [69]
    # a second, genuinely slow target outside the first's range neighbourhood is still reported
    slow = (75.0, 0.5 * LAM / (N_OCC * T_SRS), 10.0, 0.0, amp_for_cell_snr_db(34.0))
    phy = pipeline(**base, nms_image_band=True)
    rep, _ = phy.process(_slow_target_h(2.5, extra=(slow,)), 0, 0, 0.0)
    got = sorted(d.range_bin * phy.range_bin_m for d in rep.detections)
    assert len(got) == 2 and got == pytest.approx([45.0, 75.0], abs=phy.range_bin_m)


def test_image_band_keeps_a_slow_target_in_another_beam_at_the_same_range():
    # inside the notch a second target 5 m away in range is not resolved in range or Doppler,
    # but 45 deg away in azimuth it is outside the 4-element array's half-power beam
    base = dict(range_window="hann", nms_range_radius_bins=13, nms_doppler_radius_bins=4, keep_within_db=20.0,
                nms_image_band=True)
    phy = pipeline(**base)
    slow = (50.0, -1.5 * LAM / (N_OCC * T_SRS), 40.0, 0.0, amp_for_cell_snr_db(38.0))
    rep, _ = phy.process(_slow_target_h(2.5, extra=(slow,)), 0, 0, 0.0)
    az = sorted(d.azimuth_deg for d in rep.detections)
    assert len(az) == 2 and az == pytest.approx([-5.0, 40.0], abs=3.0)
    # a target in the first one's beam (az -5 deg) with its peak in the band is taken for its image
    slow_same_beam = (50.0, 0.5 * LAM / (N_OCC * T_SRS), -5.0, 0.0, slow[4])
    rep, _ = phy.process(_slow_target_h(2.5, extra=(slow_same_beam,)), 0, 0, 0.0)
    assert [d.doppler_bin for d in rep.detections] == [69]


def test_image_band_flag_is_key_neutral_at_its_default():
    # a sensing configuration that does not use the flag keeps its stage keys (cached artifacts)
    assert "nms_image_band" not in SensingConfig().model_dump()
    assert SensingConfig(nms_image_band=True).model_dump()["nms_image_band"] is True
    assert SensingConfig(nms_image_band=False).model_dump() == SensingConfig().model_dump()

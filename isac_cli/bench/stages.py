"""Every stage beside the floor of its own work (``isac bench``; never a timed test).

A *floor* is the arithmetic a stage cannot avoid, done alone on the same inputs; the ratio
stage / floor says how much the stage spends beyond it. Stage and floor are timed in
alternation (so machine drift hits both), ``repeat`` rounds, and the ratio is taken per round:
its minimum, median and maximum are reported with the load average. A stage meets its target
when its median ratio does. The order within a round flips every round (stage then floor, then
floor then stage): whichever runs second reuses the caches the first warmed on the same inputs
(measured: the gated sensing floor is 2.24 ms second and 2.70 ms first), so a fixed order would
favour one side.

* **channel, estimate fidelity** (flat-LOS transit, one CPI, one pair): the stage is
  :meth:`~isac_cli.channel.emulator.ChannelEmulator.cpi`. Floor: the per-path, per-element
  phasor synthesis of the echo on every tone and occasion (:func:`~isac_cli.channel.srs.channel_on_tones`
  on the tracer's delays and gains, computed beforehand) at the stage's precision (complex64,
  ``SRS_CHANNEL_DTYPE``), the static part added, and the estimate noise (two Gaussian draws of
  the estimate's shape, added into complex64).
* **channel, waveform fidelity** (the idle loaded-link arm, 16-bit AGC): floor as above plus the
  OFDM modulation and demodulation of the CPI's grid (one inverse and one forward FFT of
  ``[rx, occasion, fft size]``) and the thermal noise on the time samples.
* **sensing, gated and full map** (the same CPI as ``isac bench --part sensing``): the stage is
  :meth:`~isac_cli.phy.pipeline.SensingPipeline.process`; floors as in :mod:`isac_cli.bench`
  (gated: the pruned range DFT matrix product of the gated bins + the 128-point Doppler DFT,
  issue 20's floor, the target's; full: the 4096-point range IDFT + Doppler DFT of every bin).
  The stage computes that product in factored form (:func:`~isac_cli.phy.rdmap.range_dft_factors`,
  rank 33 for the 126 gated bins), so a second gated line, ``sensing (gated, SVD)``, no target,
  puts it beside that cheaper floor: what the stage spends beyond its range and Doppler
  transforms as it now does them.
* **OS-CFAR** (the gated power map of that CPI, every gated cell): the stage is the exact
  OS decisions (:func:`~isac_cli.phy.cfar.os_detect`). Floor: CA-CFAR decisions on the same
  cells (the ring sums by one summed-area table), the least any ring statistic reads.
* **report codec**: SM-SENS encode + decode of a 16-detection report. Floor: the same 16 x 8
  fields packed to and read back from float32 / int16 bytes with numpy.
* **tracker step, GNN and JPDA** (the flat-LOS run's detections, every CPI): the stage is
  :meth:`~isac_cli.tracking.xapp.Tracker.step`. Floor: Stone Soup's extended Kalman predictor
  and updater (the ``dev`` extra) doing the same predicts and updates with the same bistatic
  measurement function and numeric Jacobian; without Stone Soup the line says so.
* **tracker step, 8 UAVs** (24 CPIs of the 8-UAV scene of campaigns/multi_uav.yaml, its receiver):
  the GNN tracker's step, judged on the median of its per-CPI step times over every round (issue
  21: <= 2 ms; the mean step, births included, is printed beside it). Floor:
  Stone Soup's EKF as above, one filter per detection rank (filter work only, no association).
* **metrics (tracking)** (one flat-LOS run's truth, detections and tracks): the stage is the
  tracking family's per-run computation (:func:`~isac_cli.metrics.run_metrics.target_tracking_metrics`
  and :func:`~isac_cli.metrics.run_metrics.multitarget_metrics`: on-target verdicts, nearest state
  per CPI, RMSE, continuity, identities, NEES, OSPA/GOSPA, NIS). Floor: on numpy columns, the
  nearest measured state to the truth in each CPI (one sorted join, one per-CPI minimum), its
  dx/dy RMSE, continuity, identity switches and NEES; no target verdicts and no assignment, so
  it is below the stage's work. No target (none is set for it).
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..determinism import compute_boundary

TARGETS = {"channel (estimate)": 2.0, "channel (waveform)": 2.0, "sensing (gated)": 2.0,
           "sensing (gated, SVD)": None, "sensing (full map)": None,
           "OS-CFAR": None, "report codec": None, "tracker step (GNN)": 1.5,
           "tracker step (JPDA)": 1.5, "tracker step, 8 UAVs": None, "metrics (tracking)": None}
# absolute targets [ms per call of the unit the pair names] (issue 21: the GNN step at 8 UAVs)
ABS_TARGETS_MS = {"tracker step, 8 UAVs": 2.0}


@dataclass(frozen=True)
class Pair:
    """One stage and its floor: ``stage()`` and ``floor()`` do the same work once; ``floor_def``
    says what the floor is."""

    name: str
    stage: Callable[[], object]
    floor: Callable[[], object]
    floor_def: str
    num_units: int = 1  # the stage's work in units (CPIs) for a per-unit figure


def alternate(pairs: list[Pair], repeat: int) -> list[dict]:
    """Time every stage and floor in alternation; per pair: medians [ms] and the ratio's
    min / median / max over the rounds, with the target and whether the median meets it."""
    for p in pairs:  # warm-up (caches, compiled kernels, allocator)
        p.stage(), p.floor()
    ts = {p.name: ([], []) for p in pairs}
    units = {p.name: [] for p in pairs}  # per-unit times [s] of a stage that reports them
    for i in range(repeat):
        for p in pairs:
            # ABBA: the one run second finds the caches warm from the same inputs, so the
            # order flips every round (stage first, then floor first)
            for fn in ((p.stage, p.floor) if i % 2 == 0 else (p.floor, p.stage)):
                t0 = time.perf_counter()
                r = fn()
                dt = time.perf_counter() - t0
                if fn is p.stage:
                    got, s_t = r, dt
                else:
                    f_t = dt
            if isinstance(got, np.ndarray) and len(got) == p.num_units > 1:
                units[p.name].append(got)
            ts[p.name][0].append(s_t)
            ts[p.name][1].append(f_t)
    out = []
    for p in pairs:
        s, f = (np.asarray(v) for v in ts[p.name])
        r = s / f
        target, abs_target = TARGETS.get(p.name), ABS_TARGETS_MS.get(p.name)
        per_unit_ms = float(np.median(s) * 1e3 / p.num_units)  # the mean unit of the median round
        # the median unit over every round (a step's own time: births and steady state alike)
        unit_median_ms = float(np.median(np.concatenate(units[p.name])) * 1e3) if units[p.name] else per_unit_ms
        met = None if target is None else bool(np.median(r) <= target)
        if abs_target is not None:
            met = unit_median_ms <= abs_target
        out.append({"name": p.name, "floor_def": p.floor_def, "stage_ms": float(np.median(s) * 1e3),
                    "floor_ms": float(np.median(f) * 1e3), "ratio_min": float(r.min()),
                    "ratio_median": float(np.median(r)), "ratio_max": float(r.max()), "target": target,
                    "abs_target_ms": abs_target, "per_unit_ms": per_unit_ms, "unit_median_ms": unit_median_ms,
                    "num_units": p.num_units,
                    "met": met})
    return out


def _flat_config(**over):
    from ..config import RunConfig

    base = {"ues": [{"name": "ue1", "position_m": [55, 0, 1.5]}],
            "targets": [{"name": "uav", "trajectory": {"kind": "transit", "start_m": [27, -40, 55],
                                                       "end_m": [27, 42, 55], "speed_mps": 2.0},
                         "rcs": {"kind": "explicit", "rcs_dbsm": 13.9}}],
            "impairments": {"cfo_hz": 1.5, "cfo_random_phase": True}}
    base.update(over)
    return RunConfig.model_validate(base)


def _channel_pairs(seed: int, c: int = 20) -> list[Pair]:
    from ..channel.emulator import ChannelEmulator
    from ..channel.scene import Scene
    from ..channel.srs import channel_on_tones
    from ..config import rng_for

    out = []
    for name, over in (("channel (estimate)", {}),
                       ("channel (waveform)", {"channel": {"fidelity": "waveform",
                                                           "output_stage": {"kind": "agc", "bits": 16}}})):
        em = ChannelEmulator(_flat_config(**over).scenario(), Scene(name="flat"))
        pc = em.pairs[0]
        t = em.occasion_times(c)
        pos, _ = em.trajectories[0].state(t)
        e = em.tracer.echo_paths(pc.tx.positions_m, em.rx.positions_m, pc.tx.centre_m, em.rx.centre_m, pos,
                                 em.rcs_m2[0])
        delay, gain = e.delay_s.transpose(1, 2, 0)[None], e.gain.transpose(1, 2, 0)[None]
        static = pc.h_static[:, :, None, :]
        s = np.sqrt(em.tone_noise_var(pc.tx.num_elements) / 2)
        num = em.numerology
        waveform = name.endswith("(waveform)")

        def floor(delay=delay, gain=gain, static=static, s=s, pc=pc, em=em, num=num, waveform=waveform):
            h = np.add(static, channel_on_tones(delay, gain, em.carrier_hz, pc.tone_hz, pc.ref_delay_s,
                                                static.dtype))
            rng = rng_for(seed, "bench", "noise", c)
            if waveform:  # grid, OFDM there and back, noise on the time samples
                grid = np.zeros((h.shape[0], h.shape[2], num.fft_size), complex)
                grid[..., : h.shape[3]] = h[:, 0]
                x = np.fft.ifft(grid, axis=-1, norm="ortho")
                x += rng.standard_normal(x.shape) + 1j * rng.standard_normal(x.shape)
                return np.fft.fft(x, axis=-1, norm="ortho")
            est = np.empty(h.shape, np.complex64)
            a = rng.standard_normal(h.shape) * s
            a += h.real
            est.real = a
            rng.standard_normal(h.shape, out=a)
            a *= s
            a += h.imag
            est.imag = a
            return est

        out.append(Pair(name, lambda em=em: em.cpi(c, seed), floor,
                        "echo phasors on every tone and occasion + static part + noise"
                        + (" + OFDM IFFT/FFT of the grid" if waveform else "")))
    return out


def _sensing_pairs(seed: int) -> list[Pair]:
    from . import sensing_case
    from ..phy import cfar as cf
    from ..phy.rdmap import noncoherent_sum

    case = sensing_case(seed)
    phy = case.phy
    pg = noncoherent_sum(phy.gated_rd_map(case.h)[0])
    rows, w, k, alpha = phy.local_rows, phy.window, phy.k, phy.alpha
    return [Pair("sensing (gated)", case.gated_stage, case.gated_floor,
                 f"pruned range DFT [tone x {len(case.bins)} bins] matrix product + Doppler DFT of those bins"),
            # not a target: the floor with the range DFT in the factored form the stage computes
            Pair("sensing (gated, SVD)", case.gated_stage, case.gated_factored_floor,
                 f"the same bins by the rank-{case.rank} factored DFT product + Doppler DFT"),
            Pair("sensing (full map)", case.full_stage, case.full_floor,
                 f"range IDFT {case.nr} + Doppler DFT {case.nd} of every bin"),
            Pair("OS-CFAR", lambda: cf.os_detect(pg, rows, w, k, alpha),
                 lambda: pg[rows] > alpha * cf.ca_statistic(pg, rows, w),
                 f"CA-CFAR decisions on the same {len(rows) * pg.shape[1]} cells (summed-area ring sums)")]


def _codec_pair() -> Pair:
    from ..phy.sm_sens import Detection, DetectionReport, ReportLimits, decode, encode

    rng = np.random.default_rng(0)
    dets = tuple(Detection(float(rng.uniform(0, 80)), float(rng.uniform(-4, 4)), float(rng.uniform(-60, 60)),
                           float("nan"), float(rng.uniform(10, 40)), float(rng.uniform(0, 20)), int(i), int(i + 3))
                 for i in range(16))
    rep = DetectionReport(1_000_000, 0, dets)
    lim = ReportLimits(85.0, 4.6)
    vals = np.array([[d.excess_range_m, d.range_rate_mps, d.azimuth_deg, d.elevation_deg, d.snr_db, d.cfar_margin_db]
                     for d in dets])
    bins = np.array([[d.range_bin, d.doppler_bin] for d in dets])

    def floor():
        b = vals.astype(np.float32).tobytes() + bins.astype(np.int16).tobytes()
        return np.frombuffer(b[: vals.size * 4], np.float32), np.frombuffer(b[vals.size * 4:], np.int16)

    return Pair("report codec", lambda: decode(encode(rep, lim)), floor,
                "the 16 x 8 fields to float32 / int16 bytes and back (numpy)")


def _recorded_reports(cfg, seed: int) -> list[tuple]:
    """``[(cpi, t_s, [report per pair])]`` of a run, each report through the SM-SENS codec."""
    from ..campaign.stages import SensingSource
    from ..channel.scene import Scene
    from ..phy.sm_sens import decode, encode

    src = SensingSource(cfg.scenario(), cfg.sensing, Scene(name="flat"), seed)
    per_cpi = []
    for c in range(src.num_cpi):
        got = src.channel(c)
        reports = [decode(encode(src.sense(c, k, rx)[0], src.limits)) for k, rx in enumerate(got[0])]
        per_cpi.append((c, src.t_s(c), reports))
    return per_cpi


def _tracker_stage(tcfg, pairs, per_cpi, timed: bool = False) -> Callable[[], object]:
    """A fresh tracker stepped over every recorded CPI; ``timed``: it returns each step's time [s]."""
    from ..tracking.xapp import Tracker

    def stage():
        tr = Tracker(tcfg, pairs, False)
        out = np.empty(len(per_cpi))
        for k, (c, t_s, reports) in enumerate(per_cpi):
            t0 = time.perf_counter()
            tr.step(c, t_s, reports)
            out[k] = time.perf_counter() - t0
        return out if timed else None

    return stage


def _tracker_pairs(seed: int) -> list[Pair]:
    """The tracker over one flat-LOS run's reports, GNN and JPDA, against Stone Soup's EKF."""
    cfg = _flat_config(num_cpi=24)
    per_cpi = _recorded_reports(cfg, seed)
    pairs = cfg.bistatic_pairs
    ss = _stone_soup_floor(cfg, pairs, per_cpi)
    out = []
    for name, over in (("tracker step (GNN)", {}), ("tracker step (JPDA)", {"associator": "jpda"})):
        stage = _tracker_stage(cfg.tracker.model_copy(update=over), pairs, per_cpi)

        if ss is None:
            out.append(Pair(name, stage, stage, "Stone Soup not installed (the dev extra): no floor, ratio 1"))
        else:
            out.append(Pair(name, stage, ss, "Stone Soup ExtendedKalmanPredictor + Updater, the same predicts and "
                                             "updates (bistatic model, numeric Jacobian)"))
    return out


def _stone_soup_floor(cfg, pairs, per_cpi, every_detection: bool = False):
    """A callable doing, with Stone Soup's EKF, one predict per CPI and one update per detection
    of the strongest report's first detection (the work the GNN tracker's filter does on a
    single target), or None without Stone Soup. ``every_detection``: one filter per detection
    rank, each predicted every CPI and updated by its rank's detection (the filter work of as
    many tracks as detections, association aside)."""
    try:
        from datetime import datetime, timedelta

        from stonesoup.models.measurement.nonlinear import NonLinearGaussianMeasurement
        from stonesoup.models.transition.linear import CombinedLinearGaussianTransitionModel, ConstantVelocity
        from stonesoup.predictor.kalman import ExtendedKalmanPredictor
        from stonesoup.types.detection import Detection
        from stonesoup.types.hypothesis import SingleHypothesis
        from stonesoup.types.state import GaussianState
        from stonesoup.updater.kalman import ExtendedKalmanUpdater
    except ImportError:
        return None
    from ..tracking.models import BistaticModel

    t = cfg.tracker
    model = BistaticModel(np.asarray(pairs[0][0]), np.asarray(pairs[0][1]), 2, t.height_prior_m)
    R = np.diag([t.sigma_range_m ** 2, t.sigma_range_rate_mps ** 2, np.radians(t.sigma_azimuth_deg) ** 2])

    class Bistatic(NonLinearGaussianMeasurement):
        @property
        def ndim_meas(self) -> int:
            return 3

        def function(self, state, noise=False, **kwargs):
            x = np.asarray(state.state_vector, float).ravel()[[0, 2, 1, 3]]  # Stone Soup: [px, vx, py, vy]
            return model.hx(x).reshape(-1, 1)

        def covar(self, **kwargs):
            return R

    meas = Bistatic(ndim_state=4, mapping=(0, 1, 2, 3), noise_covar=R)
    trans = CombinedLinearGaussianTransitionModel([ConstantVelocity(t.sigma_a_mps2 ** 2)] * 2)
    pred, upd = ExtendedKalmanPredictor(trans), ExtendedKalmanUpdater(meas)
    t0 = datetime(2026, 1, 1)
    L = model.baseline_m
    def vec(d):
        return np.array([[d.excess_range_m + L], [d.range_rate_mps], [np.radians(d.azimuth_deg)]])

    num_filters = max((len(r.detections) for _, _, reps in per_cpi for r in reps[:1]), default=1) \
        if every_detection else 1
    zs = [(t_s, [vec(r.detections[k]) if k < len(r.detections) else None for k in range(num_filters)])
          for _, t_s, reps in per_cpi for r in reps[:1]]

    def floor():
        states = [GaussianState(np.array([[27.0], [0.0], [-40.0], [2.0]]), np.diag([64.0, 1.0, 64.0, 1.0]),
                                timestamp=t0) for _ in range(num_filters)]
        for t_s, z_k in zs:
            for k, z in enumerate(z_k):
                p = pred.predict(states[k], timestamp=t0 + timedelta(seconds=t_s))
                if z is None:
                    states[k] = p
                    continue
                hyp = upd.predict_measurement(p, measurement_model=meas)
                states[k] = upd.update(SingleHypothesis(p, Detection(z, timestamp=p.timestamp, measurement_model=meas),
                                                        hyp))
        return states

    return floor


def _tracker_multi_pair(seed: int, num_cpi: int = 24) -> Pair:
    """The paper's tracker (GNN, unique identities) over an 8-UAV flat-LOS run's reports: the
    eight paths of campaigns/multi_uav.yaml (:func:`~isac_cli.families.multi_uav.design.search`)
    and its receiver (Hann range window, 13 x 4 bin NMS with the canceller image band)."""
    from ..families.multi_uav.design import DURATION_S, search

    targets = [{"name": f"uav{k + 1}", "trajectory": {"kind": "transit", "start_m": [float(v) for v in p0],
                                                       "end_m": [float(v) for v in p1],
                                                       "speed_mps": float(np.linalg.norm(p1 - p0) / DURATION_S)},
                "rcs": {"kind": "explicit", "rcs_dbsm": 13.9}} for k, (p0, p1) in enumerate(search())]
    cfg = _flat_config(num_cpi=num_cpi, targets=targets,
                       sensing={"range_window": "hann", "nms_range_radius_bins": 13, "nms_doppler_radius_bins": 4,
                                "nms_image_band": True},
                       tracker={"id_policy": "unique"})
    per_cpi = _recorded_reports(cfg, seed)
    pairs = cfg.bistatic_pairs
    stage = _tracker_stage(cfg.tracker, pairs, per_cpi, timed=True)
    ss = _stone_soup_floor(cfg, pairs, per_cpi, every_detection=True)
    if ss is None:
        return Pair("tracker step, 8 UAVs", stage, stage, "Stone Soup not installed (the dev extra): no floor, ratio 1",
                    num_cpi)
    return Pair("tracker step, 8 UAVs", stage, ss, "Stone Soup EKF, one filter per detection rank predicted every "
                "CPI and updated by it (filter work only, no association)", num_cpi)


def _metrics_pair(seed: int) -> Pair:
    import tempfile
    from pathlib import Path

    from ..campaign.executor import RunJob
    from ..campaign.store import load_run
    from ..channel.scene import Scene
    from ..metrics.run_metrics import multitarget_metrics, target_tracking_metrics

    cfg = _flat_config(num_cpi=64)
    with tempfile.TemporaryDirectory(prefix="isac-bench-") as tmp:
        job = RunJob("bench", "flat", seed, cfg, Scene(name="flat"), Path(tmp))
        job.execute(False, frozenset(), {})
        run = load_run(job.run_dir)
        truth, det, tracks = (run.table(n) for n in ("truth", "detections", "tracks"))
    g = cfg.gates

    def stage():
        target_tracking_metrics(truth, det, tracks, g)
        return multitarget_metrics(truth, tracks, 3, g)

    tt = truth.sort_values(["cpi", "pair"]).drop_duplicates("cpi")
    t_cpi, t_xy = tt.cpi.to_numpy(), tt[["x_m", "y_m", "vx_mps", "vy_mps"]].to_numpy()
    t_obs = tt.observable.to_numpy()

    def floor():
        ok = (tracks.status.to_numpy() == "confirmed") & (tracks.detection.to_numpy() >= 0) & \
            ~tracks.bridged.to_numpy()
        c = tracks.cpi.to_numpy()[ok]
        xy = tracks[["x_m", "y_m", "vx_mps", "vy_mps"]].to_numpy()[ok]
        i = np.searchsorted(t_cpi, c)
        e = xy - t_xy[i]
        d = np.hypot(e[:, 0], e[:, 1])
        o = np.lexsort((d, c))
        c, e, d, tid = c[o], e[o], d[o], tracks.track.to_numpy()[ok][o]
        first = np.r_[True, c[1:] != c[:-1]]
        en, ids = e[first], tid[first]
        cov = np.stack(tracks["cov"].to_numpy()[ok][o][first]) if len(en) else np.zeros((0, 16))
        n = int(round(np.sqrt(cov.shape[1])))
        cov = cov.reshape(len(en), n, n)[:, :4, :4]
        nees = np.einsum("ni,ni->n", en, np.linalg.solve(cov, en[..., None])[..., 0]) if len(en) else en[:, 0]
        return (np.sqrt(np.mean(en[:, :2] ** 2, axis=0)), len(en) / max(1, int(t_obs.sum())),
                int(np.sum(ids[1:] != ids[:-1])), float(np.mean(nees)) if len(nees) else np.nan)

    return Pair("metrics (tracking)", stage, floor,
                "nearest measured state per CPI on numpy columns: dx/dy RMSE, continuity, switches, NEES")


@compute_boundary  # one BLAS thread, as every node of isac run
def stage_bench(repeat: int = 10, seed: int = 1001) -> dict:
    """Every stage of this module's docstring against its floor; ``{"load": ..., "rows": [...]}``."""
    pairs = [*_channel_pairs(seed), *_sensing_pairs(seed), _codec_pair(), *_tracker_pairs(seed),
             _tracker_multi_pair(seed), _metrics_pair(seed)]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    rows = alternate(pairs, repeat)
    return {"repeat": repeat, "load_before": load, "load_after": os.getloadavg()[0] if hasattr(os, "getloadavg")
            else float("nan"), "rows": rows}

"""The calibration of a candidate mechanism onto the rank-1 echo-cell SNR (``isac calibrate jitter``).

Every profile (``isac_cli/config/profiles/``) quotes each parameter from the paper's text or derives
it from one stated signature by one documented calibration. A candidate mechanism of the rank
pattern (issue 23) is derived from the rank-1 echo-cell SNR the text states for the +0 dBsm
operating point (17 dB at K_c = 1, App. Detector characterization): :func:`calibrate_jitter_sigma_s`
(per-occasion timing jitter, ``cand_jitter``; the testbed profile's until the jitter was falsified)
and :func:`calibrate_mechanism` (any field of :data:`CALIBRATABLE`) bisect :func:`echo_cell_snr_db`
(the ``detector_pd`` family's ``cell_snr_db`` definition) over the same seeds and CPIs at every
step. A candidate of the bearing signatures (per-CPI echo speckle, ``cand_speckle_cpi``) is
derived instead from the azimuth-error correlation with the bistatic angle the text states for
the flat-LOS transit (-0.24 over the pooled target-matched CPIs, Sec. Detection and Tracking
Performance): :func:`calibrate_bearing_correlation` bisects it on :func:`azimuth_beta_corr`, a
measurement of the strongest detection against truth (no tracker). Each runs the channel and
the gNB transforms, so it is a command of its own, never part of a metric."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ...channel.emulator import ChannelEmulator
from ...determinism import compute_boundary
from ...metrics.run_metrics import _pearson, measurement_metrics
from ...phy.pipeline import SensingPipeline
from ...phy.preprocess import srs_estimate
from ..detector.metrics import roc_table


@compute_boundary
def echo_cell_snr_db(cfg, scene, seeds, cpis=None) -> float:
    """Median echo-cell SNR [dB] of a run configuration over its observable CPIs and ``seeds``.

    The detector characterization's definition (``detector_pd``'s ``cell_snr_db``): per CPI, the
    largest SNR (cell power over the ring-median noise estimate) among the 512 cells of largest
    raw CFAR margin that lie on target (:func:`~isac_cli.families.detector.metrics.roc_table`), so it is
    defined whether or not NMS / keep-strongest report that cell. ``cfg`` : RunConfig; ``cpis``
    : CPI indices (all by default).
    """
    sensing = cfg.sensing.model_copy(update={"export_candidates": 512})
    snr = []
    for seed in seeds:
        em = ChannelEmulator(cfg.scenario(), scene)
        phy = SensingPipeline.from_config(cfg, sensing)
        cs = range(em.num_cpi) if cpis is None else cpis
        truth = em.truth()
        rows = []
        for c in cs:
            for k, received in enumerate(em.cpi(c, seed)[0]):
                _, d = phy.process(srs_estimate(received), k, c, float(em.cpi_centre(c)))
                rows.append({"cpi": c, "pair": k, **{n: v for n, v in d.items() if n.startswith("cand_")}})
        roc = roc_table(truth[truth.cpi.isin(list(cs))], pd.DataFrame(rows), cfg)
        snr.append(roc.onsnr_db.to_numpy())
    return float(np.median(np.concatenate(snr)))


#: the fields a candidate mechanism is calibrated through (issue 23 part 2), with the bracket of
#: the bisection [field unit]; the echo-cell SNR falls monotonically with each over its bracket
CALIBRATABLE = {
    "timing_jitter_sigma_s": (1e-11, 1e-8),
    "phase_noise_sigma_deg": (0.01, 30.0),
    "cfo_jitter_sigma_hz": (0.01, 50.0),
    "sampling_clock_offset_ppm": (0.01, 1000.0),
    "static_return_loss_db": (1.0, 80.0),
    "echo_diffuse_fraction": (1e-3, 1.0),
}


def _bisect_log(snr, lo: float, hi: float, target_db: float, tol_db: float, max_iter: int) -> tuple[float, float]:
    """Bisection in ``log x`` of a decreasing ``snr(x)`` [dB] onto ``target_db`` over [lo, hi]."""
    lo, hi = np.log(lo), np.log(hi)
    x, v = float(np.exp(0.5 * (lo + hi))), float("nan")
    for _ in range(max_iter):
        x = float(np.exp(0.5 * (lo + hi)))
        v = snr(x)
        if abs(v - target_db) <= tol_db:
            break
        if v > target_db:
            lo = np.log(x)
        else:
            hi = np.log(x)
    return x, v


def _noted(fn, progress):
    """``fn`` that also reports each ``(argument, value)`` it computes to ``progress`` (if any)."""
    if progress is None:
        return fn

    def noted(x):
        v = fn(x)
        progress(x, v)
        return v

    return noted


def _with(cfg, field: str, value: float):
    return cfg.model_copy(update={"impairments": cfg.impairments.model_copy(update={field: value})})


def calibrate_mechanism(cfg, scene, field: str, target_snr_db: float, seeds, cpis=None, lo: float | None = None,
                        hi: float | None = None, tol_db: float = 0.05, max_iter: int = 30,
                        progress=None) -> tuple[float, float]:
    """The value of one mechanism parameter ``field`` that puts the rank-``K_c`` echo-cell SNR
    on ``target_snr_db``: bisection in ``log field`` on :func:`echo_cell_snr_db` (same seeds and
    CPIs at every step, so the noise is common) until the SNR is within ``tol_db``. Every other
    field of ``cfg`` is held. Returns ``(value, measured SNR [dB])``; when even the bracket's top
    leaves the SNR above the target, the top and its SNR (the mechanism cannot produce the target
    there: the caller reports it).
    """
    if field not in CALIBRATABLE:
        raise ValueError(f"field {field!r}: expected one of {sorted(CALIBRATABLE)}")
    blo, bhi = CALIBRATABLE[field]
    lo, hi = lo or blo, hi or bhi

    def snr(v):
        return echo_cell_snr_db(_with(cfg, field, v), scene, seeds, cpis)

    snr = _noted(snr, progress)

    v_hi = snr(hi)
    if v_hi > target_snr_db:
        return float(hi), v_hi
    return _bisect_log(snr, lo, hi, target_snr_db, tol_db, max_iter)


def calibrate_jitter_sigma_s(cfg, scene, target_snr_db: float, seeds, cpis=None, lo_s: float = 1e-11,
                             hi_s: float = 1e-8, tol_db: float = 0.05, max_iter: int = 30,
                             progress=None) -> tuple[float, float]:
    """Per-occasion timing jitter that puts the rank-``K_c`` echo-cell SNR on ``target_snr_db``.

    The residual a jittered static return leaves after deflation grows as ``sigma_j^2``
    (:func:`~isac_cli.channel.impairments.jitter_residual_fraction`), so the echo-cell SNR falls monotonically with
    ``sigma_j``; bisection in ``log sigma_j`` on :func:`echo_cell_snr_db` (same seeds and CPIs at
    every step, so the noise is common) until the SNR is within ``tol_db``. Every other field of
    ``cfg`` (the profile's other mechanisms, the target, ``clutter_rank``) is held.
    Returns ``(sigma_j [s], measured SNR [dB])``.
    """
    return _bisect_log(_noted(lambda s: echo_cell_snr_db(_with(cfg, "timing_jitter_sigma_s", s), scene, seeds, cpis),
                              progress),
                       lo_s, hi_s, target_snr_db, tol_db, max_iter)


#: the fields a bearing candidate is calibrated through, with the bisection's bracket [field unit]
BEARING_CALIBRATABLE = {"echo_diffuse_fraction": (1e-3, 1.0)}
#: how close to its target the bearing calibration's correlation ends
BEARING_TOL = 0.005


@compute_boundary
def azimuth_beta_corr(cfg, scene, seeds) -> tuple[float, int]:
    """Pearson correlation of the strongest detection's |azimuth error| with the bistatic angle,
    pooled over ``seeds`` and every observable CPI of pair 0 and target 0 (the paper's Fig.
    err_angle pools its five seeds' target-matched CPIs), and the number of CPIs pooled.

    The same sensing stage and the same measurement definition as ``isac run`` (the
    ``measurement`` family's errors table), so the value is what the run would report, pooled.
    """
    from ...campaign.stages import compute_sensing, compute_truth

    errs = []
    for seed in seeds:
        truth = compute_truth(cfg.scenario(), scene, seed, None)["truth"]
        det = compute_sensing(cfg.scenario(), cfg.sensing, scene, seed, None)["detections"]
        errs.append(measurement_metrics(truth, det, cfg.gates, pair=0)[1])
    e = pd.concat(errs, ignore_index=True)
    return _pearson(e.bistatic_angle_deg.to_numpy(), e.azimuth_err_deg.abs().to_numpy()), len(e)


def calibrate_bearing_correlation(cfg, scene, field: str, target_corr: float, seeds, tol: float = BEARING_TOL,
                                  max_iter: int = 30, progress=None) -> tuple[float, float]:
    """The value of ``field`` that puts :func:`azimuth_beta_corr` on ``target_corr``: bisection
    in ``log field`` over :data:`BEARING_CALIBRATABLE`'s bracket. The correlation rises toward 0
    as a geometry-independent bearing scatter grows (it dilutes the cone-angle bias that grows
    toward endfire); the same seeds, so the same draws, at every step. Returns ``(value,
    correlation)``; when the bracket's ends do not straddle the target, the nearer end and its
    value (the caller reports that the target was not reached). ``progress``: called with each
    ``(value, correlation)`` computed."""
    if field not in BEARING_CALIBRATABLE:
        raise ValueError(f"field {field!r}: expected one of {sorted(BEARING_CALIBRATABLE)}")
    lo, hi = BEARING_CALIBRATABLE[field]

    def corr(v):
        return azimuth_beta_corr(_with(cfg, field, v), scene, seeds)[0]

    corr = _noted(corr, progress)

    c_lo, c_hi = corr(lo), corr(hi)
    if not (min(c_lo, c_hi) <= target_corr <= max(c_lo, c_hi)):
        return (lo, c_lo) if abs(c_lo - target_corr) < abs(c_hi - target_corr) else (hi, c_hi)
    # _bisect_log expects a decreasing function: bisect the negated correlation
    x, v = _bisect_log(lambda x: -corr(x), lo, hi, -target_corr, tol, max_iter)
    return x, -v

"""Planar-array (UPA) elevation study (paper Appendix "Elevation sensing with a planar array").

Metric families
---------------
``upa_angles``
    Per-CPI azimuth and elevation error of the strongest on-target detection against the truth at
    the gNB phase centre, per pair and pooled over pairs, and split into the endfire and broadside
    segments of the transit (:data:`ANGLE_SPLIT`).
``upa_coherence``
    The ground-truth-free inter-row phase-ramp coherence of every reported detection: the
    detection's array snapshot is recomputed from the run's configuration and seed (the channel
    and the gNB transforms are deterministic functions of both) and checked against the reported
    angles before it is used.
``upa_ideal``
    The ideal-channel observability harness (:mod:`.harness`): the clean
    per-CPI echo, no noise, CFAR or CFO; angles by the same separable estimator; the 3-D EKF
    initialised at a deliberately wrong altitude. Computed from the run's configuration only.
``altitude_bias``
    What could bias the UPA's altitude: the same ideal channel with the echo's ground-reflected
    copy, the tracker referenced to the array's bottom row, or an elevation-scale error.

Macro families and figures: :mod:`.figures` (``upa_ideal`` and ``altitude_bias`` are studies:
nodes of the run computed from its configuration alone, cached and verified like the run).
"""

from __future__ import annotations

from dataclasses import dataclass
import numpy as np
import pandas as pd

from ...metrics.run_metrics import Gates
from ...plugins import POOLED_PAIR, POOLED_TARGET, FamilyResult, RunData, metric_family, study


@dataclass(frozen=True)
class AngleSplit:
    """Endfire / broadside segments of a transit by the true azimuth at the gNB [deg].

    Broadside: ``|az| < broadside_max_abs_az_deg`` (the array's boresight, where the bistatic
    range rate of a crossing target goes through zero); endfire: ``|az| >=
    endfire_min_abs_az_deg`` (towards the array axis: the transit ends). The manifest's
    ``notes.split`` states the same bounds; the metrics configuration has no field for family
    parameters.
    """

    broadside_max_abs_az_deg: float = 5.0
    endfire_min_abs_az_deg: float = 15.0

    def segment(self, az_true_deg) -> np.ndarray:
        a = np.abs(np.asarray(az_true_deg, float))
        return np.where(a < self.broadside_max_abs_az_deg, "broadside",
                        np.where(a >= self.endfire_min_abs_az_deg, "endfire", "middle"))


ANGLE_SPLIT = AngleSplit()


def _rms(e) -> float:
    e = np.asarray(e, float)
    e = e[np.isfinite(e)]
    return float(np.sqrt(np.mean(e**2))) if len(e) else float("nan")


def angle_errors(truth: pd.DataFrame, det: pd.DataFrame, gates: Gates, split: AngleSplit = ANGLE_SPLIT) -> pd.DataFrame:
    """The strongest on-target detection of each observable CPI x pair x target against the truth.

    On target: within the metrics' range and range-rate gates (:class:`Gates`) of that pair's
    truth; of several, the lowest rank (the strongest). Where the echo is the strongest peak this
    is rank 0; under receiver impairments that leave a clutter residual stronger than the echo
    (the ``testbed`` profile's timing jitter) it is the echo's own detection, not the residual's.

    Returns
    -------
    DataFrame
        cpi, pair, target, rank, y_m, azimuth_true_deg, elevation_true_deg, azimuth_deg,
        elevation_deg, azimuth_err_deg, elevation_err_deg (NaN without a vertical aperture), segment.
    """
    obs = truth[truth.observable]
    m = obs.merge(det, on=["cpi", "pair"], suffixes=("_true", ""))
    on = ((m.excess_range_m - m.excess_range_m_true).abs() <= gates.on_target_range_m) & \
        ((m.range_rate_mps - m.range_rate_mps_true).abs() <= gates.on_target_rate_mps)
    m = m[on].sort_values(["cpi", "pair", "target", "rank"], kind="stable").drop_duplicates(["cpi", "pair", "target"])
    return pd.DataFrame({
        "cpi": m.cpi, "pair": m.pair, "target": m.target, "rank": m["rank"], "y_m": m.y_m,
        "azimuth_true_deg": m.azimuth_deg_true, "elevation_true_deg": m.elevation_deg_true,
        "azimuth_deg": m.azimuth_deg, "elevation_deg": m.elevation_deg,
        "azimuth_err_deg": m.azimuth_deg - m.azimuth_deg_true, "elevation_err_deg": m.elevation_deg - m.elevation_deg_true,
        "segment": split.segment(m.azimuth_deg_true),
    }).reset_index(drop=True)


def angle_metrics(e: pd.DataFrame) -> dict:
    """RMSE and bias of azimuth and elevation, whole transit and per segment [deg].

    Every name carries the ``aoa_`` prefix: the ``measurement`` family of the same runs has its
    own ``azimuth_rmse_deg`` (rank 0, no on-target test), and templates select metrics by name.
    """
    out = {"aoa_num_scored": float(len(e)),
           "aoa_rank0_pct": 100.0 * float((e["rank"] == 0).mean()) if len(e) else float("nan"),
           "aoa_azimuth_rmse_deg": _rms(e.azimuth_err_deg), "aoa_elevation_rmse_deg": _rms(e.elevation_err_deg),
           "aoa_azimuth_bias_deg": float(e.azimuth_err_deg.mean()) if len(e) else float("nan"),
           "aoa_elevation_bias_deg": float(e.elevation_err_deg.mean()) if len(e) else float("nan")}
    for seg in ("endfire", "broadside"):
        s = e[e.segment == seg]
        out[f"aoa_{seg}_num_scored"] = float(len(s))
        out[f"aoa_{seg}_azimuth_rmse_deg"] = _rms(s.azimuth_err_deg)
        out[f"aoa_{seg}_elevation_rmse_deg"] = _rms(s.elevation_err_deg)
    return out


@metric_family("upa_angles", reads=("truth", "detections"))
def upa_angles_family(run: RunData) -> FamilyResult:
    """Per-CPI azimuth / elevation RMSE and bias, whole transit, endfire and broadside
    (:func:`angle_errors`, :func:`angle_metrics`); ``aoa_rank0_pct``: the share of scored CPIs
    whose on-target detection was the strongest of its report."""
    truth, det = run.table("truth"), run.table("detections")
    res = FamilyResult()
    if not len(truth):
        return res
    e = angle_errors(truth, det, run.config.gates)
    for (pair, target), g in e.groupby(["pair", "target"]):
        res.add(angle_metrics(g), int(pair), target)
    res.add(angle_metrics(e), POOLED_PAIR, POOLED_TARGET)
    res.tables["angles"] = e
    return res


# -- inter-row phase-ramp coherence ----------------------------------------------------------------
def phase_ramp_coherence(a: np.ndarray, num_rows: int, num_cols: int) -> tuple[np.ndarray, np.ndarray]:
    """Inter-row and inter-column phase-ramp coherence of snapshots ``a : complex [..., row * num_cols + col]``.

    With ``z_rc = a[r+1, c] a[r, c]^*`` over every adjacent row pair and column, the inter-row
    coherence is ``|sum z| / sum |z|`` in [0, 1]: 1 when every column sees the same row-to-row
    phase step (one plane wave, what the separable estimator of :func:`isac_cli.phy.aoa.dual_phase_ramp_upa`
    assumes), lower when several arrivals or noise mix in the cell. It needs no truth. The
    inter-column coherence is the same along the rows. NaN where the array has one row (column).
    """
    g = a.reshape(*a.shape[:-1], num_rows, num_cols)

    def coh(z):
        den = np.sum(np.abs(z), axis=(-2, -1))
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.abs(np.sum(z, axis=(-2, -1))) / den

    rows = coh(g[..., 1:, :] * np.conj(g[..., :-1, :])) if num_rows > 1 else np.full(a.shape[:-1], np.nan)
    cols = coh(g[..., :, 1:] * np.conj(g[..., :, :-1])) if num_cols > 1 else np.full(a.shape[:-1], np.nan)
    return rows, cols


def detection_snapshots(run: RunData) -> pd.DataFrame:
    """Array snapshot of every reported detection, recomputed from the run's configuration and seed.

    The channel estimates of a CPI are a deterministic function of (configuration, scene, seed,
    CPI) (:class:`isac_cli.channel.emulator.ChannelEmulator`, streams from ``rng_for``) and so are
    the gNB's CFO compensation, deflation and transforms (:class:`isac_cli.phy.pipeline.SensingPipeline`);
    the cell of a detection's (range bin, Doppler bin) is therefore the one its angles were
    estimated from. Each snapshot's separable estimate is compared with the reported (float32)
    angles: ``recompute_err_deg`` is the larger of the two differences.

    Returns the detections table with ``snapshot`` (complex [element], transmit ports summed) and
    ``recompute_err_deg``.
    """
    from ...channel.emulator import ChannelEmulator
    from ...channel.scene import Scene
    from ...phy.aoa import dual_phase_ramp_upa
    from ...phy.pipeline import SensingPipeline
    from ...phy.preprocess import srs_estimate

    cfg, det = run.config, run.table("detections").sort_values(["cpi", "pair", "rank"]).reset_index(drop=True)
    seed = int(run.record["seed"])
    em = ChannelEmulator(cfg.scenario(), Scene.model_validate(run.record["scene"]))
    phy = SensingPipeline.from_config(cfg)
    a = cfg.gnb.array
    n_rx = a.num_rows * a.num_cols
    snaps = np.zeros((len(det), n_rx), complex)
    nbins = cfg.sensing.num_range_bins
    for c, g in det.groupby("cpi", sort=True):
        hs, _ = em.cpi(int(c), seed)
        for k, gk in g.groupby("pair"):
            x, _ = phy.clean(srs_estimate(hs[int(k)]))
            X = phy.rd_map(x, gated=cfg.sensing.gated_map)
            rb = gk.range_bin.to_numpy()
            rows = (rb - phy.map_bins[0]) % nbins if cfg.sensing.gated_map else rb
            cells = X[:, rows, gk.doppler_bin.to_numpy()].T  # [det, port]
            n_tx = x.shape[0] // n_rx
            cells = cells.reshape(len(gk), n_rx, n_tx)
            snaps[gk.index.to_numpy()] = cells.sum(axis=2) if n_tx > 1 else cells[:, :, 0]
    az, el = dual_phase_ramp_upa(snaps, a.num_rows, a.num_cols, a.spacing_wavelengths)
    err = np.abs(np.degrees(az) - det.azimuth_deg.to_numpy())
    if a.num_rows > 1:
        err = np.maximum(err, np.abs(np.degrees(el) - det.elevation_deg.to_numpy()))
    return det.assign(snapshot=list(snaps), recompute_err_deg=err)


@metric_family("upa_coherence", reads=("truth", "detections"))
def upa_coherence_family(run: RunData) -> FamilyResult:
    """Inter-row phase-ramp coherence of every detection (ground-truth free) and its floor.

    Metrics (pooled over pairs): ``coherence_floor`` (minimum over every detection),
    ``coherence_floor_rank0`` (over the strongest detection of each CPI and pair; ground-truth
    free; ``coherence_loss_max`` and ``coherence_loss_max_rank0`` are ``1 -`` the two floors, whose
    maxima over runs give the floors of all runs together),
    ``coherence_floor_on_target`` (over detections on target, which needs truth: a diagnostic
    only), the medians, ``col_coherence_floor_rank0`` along the rows, and
    ``recompute_max_err_deg`` (the integrity check of :func:`detection_snapshots`).
    """
    res = FamilyResult()
    det = run.table("detections")
    a = run.config.gnb.array
    if not len(det) or a.num_rows < 2:
        return res
    d = detection_snapshots(run)
    rows, cols = phase_ramp_coherence(np.stack(d.snapshot.to_numpy()), a.num_rows, a.num_cols)
    d = d.assign(row_coherence=rows, col_coherence=cols).drop(columns=["snapshot"])
    truth = run.table("truth")
    gates = run.config.gates
    j = d.merge(truth[["cpi", "pair", "excess_range_m", "range_rate_mps"]].drop_duplicates(["cpi", "pair"]),
                on=["cpi", "pair"], how="left", suffixes=("", "_true"))
    on = ((j.excess_range_m - j.excess_range_m_true).abs() <= gates.on_target_range_m) & \
        ((j.range_rate_mps - j.range_rate_mps_true).abs() <= gates.on_target_rate_mps)
    d = d.assign(on_target=on.to_numpy())
    r0 = d[d["rank"] == 0]
    ot = d[d.on_target]
    res.add({"num_detections": float(len(d)), "coherence_floor": float(d.row_coherence.min()),
             "coherence_median": float(d.row_coherence.median()),
             "coherence_floor_rank0": float(r0.row_coherence.min()) if len(r0) else float("nan"),
             # 1 - floor: its maximum over runs is the loss of the pooled floor (templates read maxima)
             "coherence_loss_max": float(1.0 - d.row_coherence.min()),
             "coherence_loss_max_rank0": float(1.0 - r0.row_coherence.min()) if len(r0) else float("nan"),
             "coherence_median_rank0": float(r0.row_coherence.median()) if len(r0) else float("nan"),
             "coherence_floor_on_target": float(ot.row_coherence.min()) if len(ot) else float("nan"),
             "coherence_floor_off_target": float(d[~d.on_target].row_coherence.min()) if (~d.on_target).any()
             else float("nan"),
             "col_coherence_floor_rank0": float(r0.col_coherence.min()) if len(r0) else float("nan"),
             "recompute_max_err_deg": float(d.recompute_err_deg.max())})
    res.tables["coherence"] = d
    return res


# -- ideal-channel observability (offline harness) --------------------------------------------------
def _pearson(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok] - a[ok].mean(), b[ok] - b[ok].mean()
    den = np.sqrt(np.sum(a * a) * np.sum(b * b))
    return float(np.sum(a * b) / den) if den > 0 else float("nan")


def track_elevation_deg(states: pd.DataFrame, p_gnb: np.ndarray) -> np.ndarray:
    """Elevation [deg] of the tracked position seen from the gNB phase centre."""
    d = states[["x_m", "y_m", "z_m"]].to_numpy() - p_gnb
    return np.degrees(np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1])))


@study("upa_ideal")
def upa_ideal_family(run: RunData) -> FamilyResult:
    """Ideal-channel observability (paper App. UPA, Observability), from the run's configuration.

    The clean per-CPI echo over the whole trajectory (:func:`~.harness.ideal_channel_detections`:
    no noise, clutter, CFO or CFAR) gives per-CPI angles from the separable estimator; the
    production 3-D EKF runs on those detections, started at ``tracker.init_height_m`` when it is
    set (the deliberately wrong altitude, :class:`~.harness.AltitudeInitiator`)
    or by the production initiator when it is null.

    Metrics: ``azimuth_rmse_deg``, ``elevation_rmse_deg``, ``range_rmse_m``,
    ``range_rate_rmse_mps`` (per-CPI estimates against the truth at the CPI centre),
    ``elevation_corr`` (of the per-CPI elevation estimates with the truth); the track's
    altitude metrics (:func:`~.altitude.harness_metrics`); ``elevation_track_rmse_deg``
    and ``elevation_track_corr``: the tracked position's elevation at the gNB against the truth.
    The live run of the campaign (one CPI) is not read: the study needs no artifact.
    """
    from ...channel.scene import Scene
    from .harness import closest_states, harness_truth, ideal_channel_detections, run_tracker
    from .altitude import harness_metrics

    cfg = run.config
    scene = Scene.model_validate(run.record["scene"])
    truth = harness_truth(cfg, scene)
    det = ideal_channel_detections(cfg, scene)
    res = FamilyResult()
    m = det.merge(truth, on=["cpi", "pair"], suffixes=("", "_true"))
    out = {"num_detections": float(len(det)),
           "azimuth_rmse_deg": _rms(m.azimuth_deg - m.azimuth_deg_true),
           "elevation_rmse_deg": _rms(m.elevation_deg - m.elevation_deg_true),
           "range_rmse_m": _rms(m.excess_range_m - m.excess_range_m_true),
           "range_rate_rmse_mps": _rms(m.range_rate_mps - m.range_rate_mps_true),
           "elevation_corr": _pearson(m.elevation_deg, m.elevation_deg_true)}
    cpis = truth.drop_duplicates("cpi")[["cpi", "t_s"]]
    tracks = run_tracker(cfg.tracker, cfg.bistatic_pairs, det, cpis, cfg.tracker.init_height_m)
    st = closest_states(truth, tracks)
    out.update(harness_metrics(st, len(cpis)))
    g = np.array(cfg.gnb.position_m, float)
    el_true = np.degrees(np.arctan2(st.z_m_true - g[2], np.hypot(st.x_m_true - g[0], st.y_m_true - g[1])))
    el_trk = track_elevation_deg(st, g)
    out["elevation_track_rmse_deg"] = _rms(el_trk - el_true)
    out["elevation_track_corr"] = _pearson(el_trk, el_true)
    out["elevation_true_min_deg"], out["elevation_true_max_deg"] = float(np.min(el_true)), float(np.max(el_true))
    res.add(out)
    res.tables["detections"] = m
    res.tables["states"] = st.assign(elevation_track_deg=el_trk, elevation_true_deg=el_true)
    return res


# -- altitude-bias investigation (offline harness) ----------------------------------------------------
# The paper's UPA seeds settle 48.9-49.3 m against 55 m, a common bias it attributes to
# "elevation-scale calibration in the estimator itself"; the candidates the issue names are the
# ground-reflected echo in the elevation cut and the array's vertical phase centre.
BIAS_GROUND_ECHO = (("ground_tm_dry", "tm", None), ("ground_te_dry", "te", None),
                    ("ground_tm_concrete", "tm", "concrete"), ("ground_te_concrete", "te", "concrete"))
BIAS_ELEVATION_SCALES = (0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1)


def _bias_metrics(det: pd.DataFrame, truth: pd.DataFrame, cfg, pairs) -> dict:
    from .harness import closest_states, run_tracker

    m = det.merge(truth, on=["cpi", "pair"], suffixes=("", "_true"))
    cpis = truth.drop_duplicates("cpi")[["cpi", "t_s"]]
    st = closest_states(truth, run_tracker(cfg.tracker, pairs, det, cpis, cfg.tracker.init_height_m))
    return {"elevation_bias_deg": float((m.elevation_deg - m.elevation_deg_true).mean()),
            "final_height_error_m": float(st.dz.iloc[-1]) if len(st) else float("nan"),
            "height_bias_m": float(st.dz.mean()) if len(st) else float("nan")}


@study("altitude_bias")
def altitude_bias_family(run: RunData) -> FamilyResult:
    """What could bias the UPA's altitude (paper App. UPA, "Repeatability without unbiasedness").

    On the ideal channel of the run's configuration (:func:`~.harness.ideal_channel_detections`,
    noiseless, so every difference is the mechanism's), the production 3-D EKF's final height
    error, mean height error and the per-CPI elevation bias, as metrics ``<variant>:<metric>``:

    * ``echo_only``: the reproduction's echo (one direct point-scatterer tap);
    * ``ground_{tm,te}_{dry,concrete}``: plus the echo's ground-reflected copy on the gNB leg
      (:func:`~.harness.ground_echo_channel`), vertical (TM) or horizontal (TE)
      polarisation, the scene's very dry ground or Sionna's bundled concrete floor;
    * ``phase_centre_bottom_row``: the tracker's gNB reference at the array's lowest row instead of
      its phase centre (``-(rows - 1) d / 2`` in z);
    * ``scale_<s>``: the estimator assuming a row spacing ``1 / s`` times the true one, an
      elevation-scale error ``s - 1`` (:func:`~.harness.rescale_elevation`), for
      ``s`` in :data:`BIAS_ELEVATION_SCALES`.
    """
    from ...channel.scene import Scene
    from .harness import harness_truth, ideal_channel_detections, rescale_elevation

    cfg = run.config
    scene = Scene.model_validate(run.record["scene"])
    truth = harness_truth(cfg, scene)
    pairs = cfg.bistatic_pairs
    base = ideal_channel_detections(cfg, scene)
    variants = {"echo_only": _bias_metrics(base, truth, cfg, pairs)}
    for name, pol, mat in BIAS_GROUND_ECHO:
        variants[name] = _bias_metrics(ideal_channel_detections(cfg, scene, (pol, mat)), truth, cfg, pairs)
    a = cfg.gnb.array
    dz = -(a.num_rows - 1) / 2 * a.spacing_wavelengths * cfg.numerology().wavelength_m
    low = [(g + np.array([0.0, 0.0, dz]), u) for g, u in pairs]
    variants["phase_centre_bottom_row"] = _bias_metrics(base, truth, cfg, low)
    for s in BIAS_ELEVATION_SCALES:
        d = base.copy()
        d["azimuth_deg"], d["elevation_deg"] = rescale_elevation(d.azimuth_deg.to_numpy(), d.elevation_deg.to_numpy(), s)
        variants[f"scale_{s:g}"] = _bias_metrics(d, truth, cfg, pairs)
    res = FamilyResult()
    res.add({f"{v}:{k}": x for v, m in variants.items() for k, x in m.items()})
    res.tables["variants"] = pd.DataFrame([{"variant": v, **m} for v, m in variants.items()])
    return res

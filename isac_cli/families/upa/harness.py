"""Offline harness of the altitude studies: the tracker fed with measurements generated from truth.

The offline studies of the altitude appendices (paper Apps. "Elevation sensing with a planar
array", Observability, and "Multistatic geometry", Fusion proof): the clean-echo detections
(:func:`ideal_channel_detections`), analytic detections with white noise
(:func:`analytic_detections`), the production xApp started at a stated altitude
(:func:`run_tracker`, :class:`AltitudeInitiator`), the scoring of its states against the truth
(:func:`closest_states`) and the least-squares fix of two bistatic ellipsoids and a bearing
(:func:`two_pair_intersection`). Each is a function of a run configuration, a scene and a seed;
the studies of this family and of :mod:`isac_cli.families.multistatic` call them (the
generic truth-plus-noise helpers live in :mod:`isac_cli.tracking.synthetic`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from ...config import RunConfig
from ...geometry import azimuth, elevation, excess_range, range_rate
from ...phy.pipeline import DETECTION_COLUMNS
from ...tracking.initiator import MeasurementInversionInitiator
from ...tracking.types import TRACK_COLUMNS
from ...tracking.xapp import Tracker, reports_by_cpi


# -- the offline studies of the altitude appendices ---------------------------------------------------

def harness_scenario(cfg: RunConfig, num_static_taps: int | None = None):
    """The channel slice of ``cfg`` spanning its whole trajectory (``num_cpi`` ignored).

    The offline studies run as campaigns whose live runs are one CPI long (``num_cpi: 1``, so
    the executor's stages cost little); the study itself covers every CPI of the trajectory, as
    the emulator does when ``num_cpi`` is unset. ``num_static_taps`` overrides the channel's.
    """
    scen = cfg.scenario()
    ch = scen.channel if num_static_taps is None else scen.channel.model_copy(update={"num_static_taps": num_static_taps})
    return scen.model_copy(update={"num_cpi": None, "channel": ch})


def harness_truth(cfg: RunConfig, scene) -> pd.DataFrame:
    """The truth table (schema of ``truth.parquet``) over the whole trajectory of ``cfg``."""
    from ...channel.emulator import ChannelEmulator

    return ChannelEmulator(harness_scenario(cfg), scene).truth()


IDEAL_SEARCH_CELLS = 2.0  # peak search half-width of the ideal-channel harness [range resolution cells]


def ground_echo_channel(em, c: int, k: int, polarisation: str, material: str | None = None) -> np.ndarray:
    """The echo's ground-reflected copy on the gNB leg, UE -> UAV -> ground -> gNB, of pair ``k``
    in CPI ``c``: ``[rx, tx, occasion, tone]``, to add to :meth:`ChannelEmulator.true_channel`.

    Image method, as the tracer's static ground bounce: each gNB element is mirrored in the ground
    plane ``z = z_g`` and the point-scatterer echo is evaluated to the images (the unfolded path's
    delay and spreading), times the Fresnel coefficient of the ground at the specular incidence,
    ``cos theta_i = (z_T + z_G - 2 z_g) / |T - G'|``. ``polarisation`` "tm" (vertical, the tracer's
    choice for the ground) or "te" (horizontal); ``material`` defaults to the scene's ground. The
    copy arrives from below the horizon (negative elevation), about one range cell later than the
    direct echo. The analytic tracer's echo is the single direct tap; this is a what-if of the
    altitude-bias study (paper App. UPA, "Repeatability without unbiasedness"), not part of any
    live run.

    Parameters
    ----------
    em : ChannelEmulator
        The harness's emulator (:func:`harness_scenario`).
    c, k : int
        CPI and pair index.
    polarisation : {"tm", "te"}
    material : str, optional
        An ITU-R P.2040 material of :mod:`isac_cli.channel.materials`; default the scene's ground.

    Returns
    -------
    ndarray, complex [rx, tx, occasion, tone]
        In channel-gain units, on the pair's tones, delays from its uplink timing reference.
    """
    from ...channel.materials import complex_permittivity, fresnel_te, fresnel_tm
    from ...channel.srs import channel_on_tones

    zg = em.scene.ground.z_m
    eps = complex_permittivity(material or em.scene.ground.material, em.carrier_hz)
    pc = em.pairs[k]
    img = em.rx.positions_m.copy()
    img[:, 2] = 2 * zg - img[:, 2]
    img_c = em.rx.centre_m.copy()
    img_c[2] = 2 * zg - img_c[2]
    t = em.occasion_times(c)
    h = np.zeros((em.rx.num_elements, pc.tx.num_elements, len(t), len(pc.tone_hz)), complex)
    for traj, rcs in zip(em.trajectories, em.rcs_m2):
        pos, _ = traj.state(t)
        e = em.tracer.echo_paths(pc.tx.positions_m, img, pc.tx.centre_m, img_c, pos, rcs)
        cos_i = (pos[:, 2] + em.rx.centre_m[2] - 2 * zg) / np.linalg.norm(pos - img_c, axis=1)
        gam = (fresnel_tm if polarisation == "tm" else fresnel_te)(cos_i, eps)  # [occ]
        g = e.gain * gam[:, None, None]
        h += channel_on_tones(e.delay_s.transpose(1, 2, 0)[None], g.transpose(1, 2, 0)[None], em.carrier_hz,
                              pc.tone_hz, pc.ref_delay_s)
    return h


def rescale_elevation(az_deg: np.ndarray, el_deg: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """The separable estimator's output had it assumed a row spacing ``1 / scale`` times the true one.

    The row-to-row phase gives ``u_z = sin(el)``; a mis-stated vertical spacing scales it,
    ``sin(el') = scale sin(el)``, and the azimuth follows from the unchanged ``u_y``,
    ``az' = asin(sin(az) cos(el) / cos(el'))`` (:func:`~isac_cli.phy.aoa.dual_phase_ramp_upa`).
    An elevation-scale calibration error of ``scale - 1``.
    """
    az, el = np.radians(az_deg), np.radians(el_deg)
    el2 = np.arcsin(np.clip(scale * np.sin(el), -1, 1))
    az2 = np.arcsin(np.clip(np.sin(az) * np.cos(el) / np.cos(el2), -1, 1))
    return np.degrees(az2), np.degrees(el2)


def ideal_channel_detections(cfg: RunConfig, scene, ground_echo: tuple[str, str | None] | None = None) -> pd.DataFrame:
    """One detection per CPI and pair from the clean per-CPI echo (paper App. UPA, Observability).

    The channel is the noise-free echo alone (:meth:`ChannelEmulator.true_channel` with no static
    taps: no thermal noise, no clutter, no CFO or other receiver impairment, which
    :meth:`ChannelEmulator.cpi` would add). It goes through the gNB's own range-Doppler transforms
    (:class:`~isac_cli.phy.pipeline.SensingPipeline`, no deflation: there is no clutter to remove)
    and, instead of CFAR, the strongest cell inside the range and Doppler gates is taken (no CFAR
    miss). The map is evaluated only on the range bins within :data:`IDEAL_SEARCH_CELLS` range
    resolution cells of the true excess range (the same pruned transform, fewer rows): with the
    echo alone in the channel the strongest cell is its mainlobe, so nothing else could win. Range and range rate are that cell's bin (the pipeline's bin rounding, or its
    sub-bin interpolation when ``sensing.subbin`` says so); the angles come from the same separable
    estimator (:func:`~isac_cli.phy.aoa.dual_phase_ramp_upa`) on that cell's array snapshot.

    ``ground_echo`` = (polarisation, material or None) adds the echo's ground-reflected copy on the
    gNB leg (:func:`ground_echo_channel`), the what-if of the altitude-bias study.

    Parameters
    ----------
    cfg : RunConfig
        The run's configuration (array, pairs, sensing transforms and gates, trajectory).
    scene : Scene
    ground_echo : (str, str or None), optional
        (polarisation, material) of :func:`ground_echo_channel`; None: the echo alone.

    Returns
    -------
    DataFrame
        The ``detections.parquet`` schema, one row per CPI and pair (``snr_db`` / ``cfar_margin_db``
        NaN: a noiseless map has neither); a CPI whose echo is occluded, or whose true excess
        range lies outside the range gate (where the pipeline could not detect it), has no row.
    """
    from ...channel.emulator import ChannelEmulator
    from ...phy.aoa import dual_phase_ramp_upa
    from ...phy.pipeline import SensingPipeline, parabolic_offsets
    from ...phy.rdmap import noncoherent_sum, range_doppler

    em = ChannelEmulator(harness_scenario(cfg, num_static_taps=0), scene)
    sens = cfg.sensing.model_copy(update={"clutter_rank": 0, "cfo_compensation": False})
    a = cfg.gnb.array
    phy = SensingPipeline(sens, em.numerology, a.num_rows, a.num_cols, a.spacing_wavelengths)
    n_rx = a.num_rows * a.num_cols
    truth = em.truth().set_index(["cpi", "pair"])
    lo, hi = sens.range_gate_m
    gate_bins = phy.rows  # the range bins the pipeline tests
    half = int(np.ceil(IDEAL_SEARCH_CELLS * em.numerology.range_resolution_m / phy.range_bin_m))
    rows = []
    for c in range(em.num_cpi):
        for k, h in enumerate(em.true_channel(c)):
            tr = truth.loc[(c, k)]
            tr = tr.iloc[0] if isinstance(tr, pd.DataFrame) else tr
            if not (tr.visible and lo <= tr.excess_range_m <= hi):
                continue
            b0 = int(round(tr.excess_range_m / phy.range_bin_m))
            bins = gate_bins[np.abs(gate_bins - b0) <= half]
            bins = np.arange(bins[0] - 1, bins[-1] + 2)  # one neighbour each side for the sub-bin fit
            if ground_echo is not None:
                h = h + ground_echo_channel(em, c, k, *ground_echo)
            x, _ = phy.clean(h)
            X = range_doppler(x, sens.num_range_bins, sens.num_doppler_bins, sens.range_window, sens.doppler_window,
                              range_bins=bins % sens.num_range_bins)
            p = noncoherent_sum(X)
            pg = np.where(phy.dopp_ok[None, :], p, -np.inf)
            pg[[0, -1]] = -np.inf  # the neighbours lie outside the searched bins
            r, d = np.unravel_index(int(np.argmax(pg)), pg.shape)
            cell = X[:, r, d].reshape(n_rx, -1).sum(axis=1)  # transmit ports summed
            az, el = dual_phase_ramp_upa(cell, a.num_rows, a.num_cols, a.spacing_wavelengths)
            rng_m = bins[r] * phy.range_bin_m
            rate = phy.doppler_mps[d]
            if sens.subbin == "parabolic":
                d_r, d_d = parabolic_offsets(p, np.array([r]), np.array([d]))
                rng_m += float(d_r[0]) * phy.range_bin_m
                rate += float(d_d[0]) * phy.doppler_bin_mps
            rows.append({"cpi": c, "t_s": float(em.cpi_centre(c)), "pair": k, "rank": 0, "excess_range_m": float(rng_m),
                         "range_rate_mps": float(rate), "azimuth_deg": float(np.degrees(az)),
                         "elevation_deg": float(np.degrees(el)), "snr_db": np.nan, "cfar_margin_db": np.nan,
                         "range_bin": int(bins[r]), "doppler_bin": int(d)})
    return pd.DataFrame(rows, columns=DETECTION_COLUMNS)


def analytic_detections(truth: pd.DataFrame, pairs, rng: np.random.Generator, sigma_range_m: float,
                        sigma_range_rate_mps: float, sigma_azimuth_deg: float,
                        sigma_elevation_deg: float | None) -> pd.DataFrame:
    """One detection per CPI and pair: the analytic bistatic observables of the truth plus white
    Gaussian noise (paper App. Multistatic, Fusion proof), vectorised over CPIs and pairs.

    Parameters
    ----------
    truth : DataFrame
        The truth table of one target (rows where ``visible`` is False give no detection).
    pairs : list of (ndarray [3], ndarray [3])
        (p_gnb, p_ue) per pair, indexed like the truth's ``pair`` [m].
    rng : numpy.random.Generator
        The noise stream (``rng_for(seed, "harness", "noise")``).
    sigma_range_m, sigma_range_rate_mps, sigma_azimuth_deg : float
        Noise stds of excess range [m], range rate [m/s] and azimuth [deg].
    sigma_elevation_deg : float or None
        Elevation noise std [deg]; None: no vertical aperture, elevation NaN.

    Returns
    -------
    DataFrame
        The ``detections.parquet`` schema. The draws are ``rng.standard_normal((n, 4))`` in the
        truth's (cpi, pair) order, columns (range, range rate, azimuth, elevation), so a
        configuration without elevation consumes the same draws as one with.
    """
    t = truth.sort_values(["cpi", "pair"], kind="stable").reset_index(drop=True)
    t = t[t.visible].reset_index(drop=True)
    p = t[["x_m", "y_m", "z_m"]].to_numpy()
    v = t[["vx_mps", "vy_mps", "vz_mps"]].to_numpy()
    g = np.array([pairs[k][0] for k in t.pair], float)
    u = np.array([pairs[k][1] for k in t.pair], float)
    w = rng.standard_normal((len(t), 4))
    el = np.degrees(elevation(p, g)) + (sigma_elevation_deg or 0.0) * w[:, 3]
    return pd.DataFrame({
        "cpi": t.cpi.to_numpy(np.int64), "t_s": t.t_s.to_numpy(float), "pair": t.pair.to_numpy(np.int64), "rank": 0,
        "excess_range_m": excess_range(p, g, u) + sigma_range_m * w[:, 0],
        "range_rate_mps": range_rate(p, v, g, u) + sigma_range_rate_mps * w[:, 1],
        "azimuth_deg": np.degrees(azimuth(p, g)) + sigma_azimuth_deg * w[:, 2],
        "elevation_deg": el if sigma_elevation_deg is not None else np.full(len(t), np.nan),
        "snr_db": np.nan, "cfar_margin_db": np.nan, "range_bin": 0, "doppler_bin": 0,
    }, columns=DETECTION_COLUMNS)


class AltitudeInitiator(MeasurementInversionInitiator):
    """Starts every track at a stated altitude, even when the detection carries an elevation.

    The position is the bistatic ellipsoid on the detection's azimuth at ``init_height_m``
    (:meth:`BistaticModel.invert` without the elevation), its covariance that of
    :class:`MeasurementInversionInitiator` without elevation: the altitude's std
    ``init_height_std_m`` propagated through the inversion. This is the offline study's
    deliberately wrong starting altitude (paper App. UPA: "initialized with a deliberately wrong
    altitude"); the filter's updates then use the full model, elevation included.
    """

    def initiate(self, z: np.ndarray, model):
        return super().initiate(np.asarray(z, float)[:3], dataclasses.replace(model, use_elevation=False))


def run_tracker(tcfg, pairs, detections: pd.DataFrame, cpis: pd.DataFrame,
                start_height_m: float | None = None) -> pd.DataFrame:
    """The production xApp (:class:`~isac_cli.tracking.xapp.Tracker`) over a detection table.

    Exactly :func:`~isac_cli.tracking.xapp.track_detections` (one decoded report per pair and CPI,
    :meth:`Tracker.step`), with the initiator replaced by :class:`AltitudeInitiator` at
    ``start_height_m`` when given.

    Parameters
    ----------
    tcfg : TrackerConfig
    pairs : list of (ndarray [3], ndarray [3])
        (p_gnb, p_ue) per pair [m].
    detections : DataFrame
        ``detections.parquet`` schema.
    cpis : DataFrame
        Every CPI (cpi, t_s), detections or not.
    start_height_m : float, optional
        Altitude every track starts at [m]; None: the production initiator.

    Returns
    -------
    DataFrame
        The ``tracks`` table (:data:`~isac_cli.tracking.types.TRACK_COLUMNS`).
    """
    has_el = bool(len(detections) and detections.elevation_deg.notna().any())
    init = None
    if start_height_m is not None:
        probe = Tracker(tcfg, pairs, has_el)
        init = AltitudeInitiator(probe.R, probe.dim, start_height_m, tcfg.init_height_std_m,
                                 tcfg.init_velocity_std_mps)
    tracker = Tracker(tcfg, pairs, has_el, initiator=init)
    by_cpi = reports_by_cpi(detections)
    rows = []
    for c, t_s in zip(cpis.cpi.to_numpy(), cpis.t_s.to_numpy()):
        rows.extend(tracker.step(int(c), float(t_s), by_cpi.get(int(c), [])))
    return pd.DataFrame(rows, columns=TRACK_COLUMNS)


def closest_states(truth: pd.DataFrame, tracks: pd.DataFrame) -> pd.DataFrame:
    """Per CPI, the published track state closest in 3-D to the (single) target's truth.

    With no false detections every track is the target's; a gate rejection can start a second
    one, so the union of fragments is scored, as in the live metrics. Columns: the track row, the
    truth (``*_true``) and the errors ``dx, dy, dz`` [m].
    """
    t = truth.sort_values(["cpi", "pair"]).drop_duplicates("cpi")[["cpi", "x_m", "y_m", "z_m", "vx_mps", "vy_mps",
                                                                    "vz_mps"]]
    j = tracks.merge(t, on="cpi", suffixes=("", "_true"))
    if not len(j):
        return j.assign(dx=[], dy=[], dz=[])
    j = j.assign(dx=j.x_m - j.x_m_true, dy=j.y_m - j.y_m_true, dz=j.z_m - j.z_m_true)
    j = j.assign(d=np.sqrt(j.dx**2 + j.dy**2 + j.dz**2)).sort_values(["cpi", "d", "track"], kind="stable")
    return j.groupby("cpi", as_index=False).first().drop(columns="d")


def two_pair_intersection(z_range_m: np.ndarray, pairs, azimuth_rad: float, x0: np.ndarray) -> np.ndarray:
    """Least-squares point of several bistatic ellipsoids and one gNB azimuth.

    Minimises ``sum_i (|p - g| + |p - u_i| - R_i)^2 + (rho (az(p) - azimuth))^2`` over ``p`` [3]
    (``rho`` the horizontal distance from the gNB, so the bearing residual is in metres too) by
    Levenberg-Marquardt (MINPACK's lmder through :func:`scipy.optimize.leastsq`, analytic Jacobian) from ``x0`` [3].
    z_range_m : total bistatic paths ``R_i`` [m] of the pairs (p_gnb, p_ue_i), which share the
    gNB. Two ellipsoids with a common focus and a bearing fix a point: the pairs' range
    diversity replaces the vertical aperture (paper App. Multistatic, eq. excess_i). With noisy
    ranges the ellipsoids need not meet the bearing's half-plane; the point is then the
    least-squares compromise.
    """
    from scipy.optimize import leastsq

    g = np.asarray(pairs[0][0], float)
    us = np.array([u for _, u in pairs], float)
    R = np.asarray(z_range_m, float)

    def fun(p):
        d = p - g
        rho = np.hypot(d[0], d[1])
        r_bi = np.linalg.norm(d) + np.linalg.norm(p - us, axis=1) - R
        return np.append(r_bi, rho * np.angle(np.exp(1j * (np.arctan2(d[1], d[0]) - azimuth_rad))))

    def jac(p):
        d = p - g
        du = p - us
        J = d / np.linalg.norm(d) + du / np.linalg.norm(du, axis=1)[:, None]
        rho = np.hypot(d[0], d[1])
        daz = np.angle(np.exp(1j * (np.arctan2(d[1], d[0]) - azimuth_rad)))
        # d(rho daz)/dp = daz d rho/dp + rho d az/dp
        return np.vstack([J, (daz * np.array([d[0], d[1], 0.0]) + np.array([-d[1], d[0], 0.0])) / rho])

    # MINPACK's lmder as least_squares(method="lm", x_scale="jac") calls it (the same arguments,
    # so the same point), without that wrapper's ~0.4 ms of set-up per call (7680 fixes per
    # fusion campaign)
    x0 = np.asarray(x0, float)
    return leastsq(fun, x0, Dfun=jac, full_output=False, col_deriv=False, ftol=1e-12, xtol=1e-12, gtol=1e-8,
                   maxfev=100 * x0.size, factor=100.0, diag=None)[0]

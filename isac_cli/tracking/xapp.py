"""The xApp: composes the tracker's role components and drives them per CPI.

Per CPI (paper Sec. Bistatic EKF Tracker and Sec. EKF xApp Integration): predict every track to
the CPI time (:mod:`.ekf` predictor); then for each pair in ascending order, turn its decoded
SM-SENS report into measurements (baseline restored, ``R_bi = dR + L``), optionally cluster
them (:mod:`.associator` clusterer), assign them to the tracks (:mod:`.associator`), update the
assigned tracks with that pair's model (:mod:`.updater`) and start tracks from the unassigned
detections (:mod:`.initiator`, identifiers from :mod:`.manager`); finally confirm, delete and
merge (:mod:`.manager`, :mod:`.deleter`) and publish, plus the coast-bridge's rows
(:mod:`.bridging`).

Beyond the paper's tracker, selected by :class:`~isac_cli.config.TrackerConfig` fields (all off
by default): ``associator: jpda`` (:mod:`.jpda`: every gated detection updates its tracks by
PDA and starts none), ``spawn_suppression`` (a detection inside a predicted track's gate starts
no track) and ``stitching`` (:mod:`.stitching`: the fragment that re-confirms continues the
identity of the coasting or deleted track it matches).

:func:`track_detections` is the batch driver over the ``detections.parquet`` table: it turns
each CPI's rows back into one :class:`DetectionReport` per pair and calls :meth:`Tracker.step`,
exactly what a live E2 plane does with the reports it decodes.
"""

from __future__ import annotations

import time
from typing import Sequence

import numpy as np
import pandas as pd

from ..determinism import compute_boundary

from ..config import TrackerConfig
from ..phy.sm_sens import Detection, DetectionReport
from .associator import Associator, Clusterer, GatedHungarianAssociator, NoClustering, StrongestInCellClusterer
from .bridging import Bridger, NoBridging, TimeDrivenBridger
from .ekf import BistaticEKF, ConstantVelocityPredictor, Predictor
from .initiator import Initiator, MeasurementInversionInitiator
from .jpda import JPDAAssociator, PDAUpdater, SpawnSuppressor
from .manager import TrackManager
from .models import BistaticModel
from .stitching import StitchingTrackManager
from .types import TRACK_COLUMNS, PairMeasurements, Track, track_row
from .updater import BistaticEKFUpdater, Updater

__all__ = ["Track", "Tracker", "TrackerConfig", "make_tracker", "reports_by_cpi", "reports_from_detections",
           "track_detections"]


class Tracker:
    """Bistatic multi-target tracker over one or more pairs of one or more gNBs.

    Parameters
    ----------
    cfg : TrackerConfig
        Tracker parameters; each component not given is built from it.
    pairs : list of (p_gnb_m [3], p_ue_m [3]) or (p_gnb_m [3], p_ue_m [3], yaw_rad)
        Pair geometry, indexed by the reports' ``pair``; ``yaw_rad`` is the boresight of the
        pair's gNB (0 if absent). Pairs of several cells (gNBs) are fused in one update:
        centralised measurement fusion, each pair through its own model.
    has_elevation : bool
        Whether the reports carry elevation (a UPA); used in 3-D when ``cfg.use_elevation``.
    predictor, initiator, clusterer, associator, updater, manager, bridger : optional
        Role components replacing the configured ones.

    Attributes
    ----------
    tracks : list of Track
        Live tracks in birth order.
    R : ndarray [dim_z, dim_z]
        Measurement noise ``diag(sigma_R^2, sigma_v^2, sigma_az^2(, sigma_el^2))``.
    last_step_ms : float
        Wall-clock time of the last step's filtering (reports to management) [ms].
    """

    def __init__(self, cfg: TrackerConfig, pairs: list[tuple[np.ndarray, np.ndarray]], has_elevation: bool, *,
                 predictor: Predictor | None = None, initiator: Initiator | None = None,
                 clusterer: Clusterer | None = None, associator: Associator | None = None,
                 updater: Updater | None = None, manager: TrackManager | None = None,
                 bridger: Bridger | None = None):
        self.cfg = cfg
        self.dim = 2 if cfg.kind == "2d" else 3
        use_el = bool(cfg.use_elevation and has_elevation and self.dim == 3)
        self.models = [BistaticModel(np.asarray(p[0], float), np.asarray(p[1], float), self.dim, cfg.height_prior_m,
                                     use_el, cfg.azimuth_model, float(p[2]) if len(p) > 2 else 0.0) for p in pairs]
        r = [cfg.sigma_range_m**2, cfg.sigma_range_rate_mps**2, np.radians(cfg.sigma_azimuth_deg) ** 2]
        if use_el:
            r.append(np.radians(cfg.sigma_elevation_deg) ** 2)
        self.R = np.diag(r)
        self.predictor = predictor or ConstantVelocityPredictor(cfg.sigma_a_mps2, self.dim)
        self.initiator = initiator or MeasurementInversionInitiator.from_config(cfg, self.R, self.dim)
        self.clusterer = clusterer or (StrongestInCellClusterer(cfg.cluster_range_m, cfg.cluster_range_rate_mps)
                                       if cfg.cluster else NoClustering())
        if cfg.azimuth_model == "cone" and use_el:
            raise ValueError("azimuth_model 'cone' is the ULA's measurement; reports with elevation (a UPA) "
                             "carry the azimuth itself")
        if associator is None:
            associator = (JPDAAssociator.from_config(cfg) if cfg.associator == "jpda"
                          else GatedHungarianAssociator.from_config(cfg))
        self.associator = associator
        self.updater = updater or (PDAUpdater() if isinstance(associator, JPDAAssociator) else BistaticEKFUpdater())
        # spawn suppression: a detection in the gate of a live track (spawn_suppression) or of a
        # track another detection of the same report just started (also under JPDA, whose gated
        # detections start nothing) starts no track
        spawn_gate = cfg.spawn_gate if cfg.spawn_gate is not None else cfg.gate
        self.spawn_suppressor = SpawnSuppressor(spawn_gate) if cfg.spawn_suppression else None
        self.newborn_suppressor = (SpawnSuppressor(spawn_gate)
                                   if cfg.spawn_suppression or isinstance(self.associator, JPDAAssociator) else None)
        self.manager = manager or (StitchingTrackManager.from_config(cfg) if cfg.stitching.enabled
                                   else TrackManager.from_config(cfg))
        self.bridger = bridger or (TimeDrivenBridger.from_config(cfg.bridging, cfg, self.dim) if cfg.bridging.enabled
                                   else NoBridging())
        self.tracks: list[Track] = []
        self.t_prev: float | None = None
        self.cpi = -1
        self.last_step_ms = np.nan

    @compute_boundary
    def step(self, cpi: int, t_s: float, reports: Sequence[DetectionReport]) -> list[dict]:
        """Process one CPI's decoded reports (at most one per pair) and publish.

        Parameters
        ----------
        cpi : int
            CPI index.
        t_s : float
            CPI time [s], the tracker's clock (the reports' ``cpi_timestamp_us`` is not read).
        reports : sequence of DetectionReport
            The CPI's reports in any order; a pair without a report (or with an empty one) had
            no detection. A detection's rank is its index in ``report.detections``.

        Returns
        -------
        list of dict
            The CPI's rows of the ``tracks`` table: every live track, then the bridged rows.
        """
        t0 = time.perf_counter()
        by_pair: dict[int, DetectionReport] = {}
        for rep in reports:
            p = int(rep.pair)
            if not 0 <= p < len(self.models):
                raise ValueError(f"report for pair {p}, but the tracker has {len(self.models)} pair(s)")
            if p in by_pair:
                raise ValueError(f"two reports for pair {p} in CPI {cpi}")
            by_pair[p] = rep
        self._filter(cpi, t_s, [PairMeasurements.from_report(by_pair[p], self.models[p]) for p in sorted(by_pair)])
        self.last_step_ms = (time.perf_counter() - t0) * 1e3
        return self.published(t_s) + self.bridger.bridge(cpi, t_s, self.tracks)

    def _filter(self, cpi: int, t_s: float, per_pair: list[PairMeasurements]) -> None:
        """Predict, then associate / update / initiate pair by pair, then manage."""
        self.cpi = cpi
        dt = 0.0 if self.t_prev is None else t_s - self.t_prev
        self.t_prev = t_s
        for tr in self.tracks:
            if dt > 0:
                self.predictor.predict(tr.ekf, dt)
            tr.updated_now, tr.nis, tr.detection, tr.pair = False, np.nan, -1, -1
        for meas in per_pair:
            meas = meas.subset(self.clusterer.cluster(meas))
            # each pair may update every track once (sequential per-pair updates), including
            # tracks an earlier pair started in this CPI
            live = list(self.tracks)
            assigned = set()
            # spawn suppression reads the predicted (not yet updated) tracks
            blocked = self.spawn_suppressor.blocked(live, meas, self.R) if self.spawn_suppressor else set()
            if isinstance(self.associator, JPDAAssociator):
                # every gated detection updates its tracks (PDA); which ones may also start a
                # track is jpda.initiation's rule
                hyps = self.associator.hypotheses(live, meas, self.R)
                for tr, h in zip(live, hyps):
                    self.updater.update_hypotheses(tr, meas, h, self.R, t_s)
                assigned = self.associator.absorbed(hyps, self.cfg.jpda.initiation)
            else:
                for i, j in self.associator.associate(live, meas, self.R):
                    self.updater.update(live[i], meas, j, self.R, t_s)
                    assigned.add(j)
            newborn: list[Track] = []
            for j in range(len(meas)):
                if j in assigned or j in blocked:
                    continue
                if newborn and self.newborn_suppressor.blocked(newborn, meas.subset(np.array([j])), self.R):
                    continue
                init = self.initiator.initiate(meas.z[j], meas.model)
                # no identifier is drawn for a detection that cannot start a track
                tid = self.manager.new_id(self.tracks) if init is not None else None
                if tid is None:
                    continue
                x0, P0 = init
                tr = Track(tid, BistaticEKF(x0, P0, self.cfg.sigma_a_mps2, self.dim), cpi)
                tr.updated_now, tr.detection, tr.pair, tr.snr_db = True, int(meas.rank[j]), meas.pair, meas.snr_db[j]
                tr.last_update_t, tr.num_updates = t_s, 1
                self.tracks.append(tr)
                if self.newborn_suppressor is not None:
                    newborn.append(tr)
        if isinstance(self.manager, StitchingTrackManager):
            self.tracks = self.manager.manage_at(self.tracks, t_s)
        else:
            self.tracks = self.manager.manage(self.tracks)

    def published(self, t_s: float) -> list[dict]:
        """Rows of the live tracks: tentative, confirmed (updated this CPI) or coasted."""
        rows = []
        for tr in self.tracks:
            status = "tentative" if not tr.confirmed else ("confirmed" if tr.updated_now else "coasted")
            rows.append(track_row(self.cpi, t_s, tr.id, status, tr.ekf.x, tr.ekf.P, self.dim, self.cfg.height_prior_m,
                                  tr.nis, tr.detection, tr.pair, False))
        return rows


def make_tracker(tcfg: TrackerConfig, pairs, has_elevation: bool):
    """The run's tracker: :class:`Tracker` (centralised measurement fusion over every pair), or
    with ``fusion.kind: covariance_intersection`` and pairs of more than one gNB, one tracker per
    cell fused track to track (:class:`~.fusion.CellFusionTracker`)."""
    if tcfg.fusion.kind == "covariance_intersection":
        from .fusion import CellFusionTracker, pair_cells

        if max(pair_cells(pairs), default=0) > 0:
            return CellFusionTracker(tcfg, pairs, has_elevation, Tracker)
    return Tracker(tcfg, pairs, has_elevation)


REPORT_FIELDS = ("excess_range_m", "range_rate_mps", "azimuth_deg", "elevation_deg", "snr_db", "cfar_margin_db")


def reports_by_cpi(detections: pd.DataFrame) -> dict[int, list[DetectionReport]]:
    """The ``detections`` table -> ``{cpi: [DetectionReport per pair, ascending pair]}``, in one
    vectorised pass (column arrays, group boundaries from a stable sort; no per-CPI pandas).

    Within a (CPI, pair) the rows are ordered by ``rank``, which must be ``0 .. n-1`` (the report's
    tuple index is the rank); the timestamp is ``round(t_s * 1e6)`` [us].
    """
    if not len(detections):
        return {}
    order = np.lexsort((detections["rank"].to_numpy(), detections["pair"].to_numpy(), detections["cpi"].to_numpy()))
    cpi, pair, rank = (detections[c].to_numpy()[order] for c in ("cpi", "pair", "rank"))
    t_s = detections["t_s"].to_numpy()[order]
    cols = [detections[c].to_numpy()[order].tolist() for c in REPORT_FIELDS]
    bins = [detections[c].to_numpy()[order].tolist() for c in ("range_bin", "doppler_bin")]
    starts = np.flatnonzero(np.r_[True, (np.diff(cpi) != 0) | (np.diff(pair) != 0)])
    ends = np.r_[starts[1:], len(cpi)]
    expected = np.arange(len(cpi)) - np.repeat(starts, ends - starts)  # 0 .. n-1 within each group
    bad = np.flatnonzero(rank != expected)
    if len(bad):
        g = np.searchsorted(starts, bad[0], side="right") - 1
        a, b = starts[g], ends[g]
        raise ValueError(f"pair {pair[a]}: detection ranks {rank[a:b].tolist()} are not 0..{b - a - 1}")
    out: dict[int, list[DetectionReport]] = {}
    for a, b in zip(starts.tolist(), ends.tolist()):
        dets = tuple(Detection(*(float(col[i]) for col in cols), int(bins[0][i]), int(bins[1][i])) for i in range(a, b))
        out.setdefault(int(cpi[a]), []).append(DetectionReport(int(round(float(t_s[a]) * 1e6)), int(pair[a]), dets))
    return out


def reports_from_detections(rows: pd.DataFrame) -> list[DetectionReport]:
    """One CPI's rows of the ``detections`` table -> one :class:`DetectionReport` per pair
    (:func:`reports_by_cpi` of those rows)."""
    return next(iter(reports_by_cpi(rows).values()), [])


@compute_boundary
def track_detections(tcfg: TrackerConfig, pairs, has_elevation: bool, detections: pd.DataFrame,
                     cpis: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """Tracker over a detection table; ``cpis`` lists every CPI (cpi, t_s), detections or not.

    Returns the tables ``tracks`` (columns :data:`~.types.TRACK_COLUMNS`), ``tracker_cpi``
    (cpi, t_s, num_tracks) and ``tracker_timing`` (cpi, ekf_ms: wall-clock of the filtering).
    """
    tracker = make_tracker(tcfg, pairs, has_elevation)
    rows, diag, timing = [], [], []
    by_cpi = reports_by_cpi(detections)
    for c, t_s in zip(cpis.cpi.to_numpy(), cpis.t_s.to_numpy()):
        rows.extend(tracker.step(int(c), float(t_s), by_cpi.get(int(c), [])))
        diag.append({"cpi": int(c), "t_s": float(t_s), "num_tracks": len(tracker.tracks)})
        timing.append({"cpi": int(c), "ekf_ms": tracker.last_step_ms})
    return {"tracks": pd.DataFrame(rows, columns=TRACK_COLUMNS), "tracker_cpi": pd.DataFrame(diag),
            "tracker_timing": pd.DataFrame(timing)}

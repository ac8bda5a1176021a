"""The xApp: per-CPI association, EKF updates and track management; coast-bridging.

Per CPI: restore the baseline (``R_bi = dR + L``), optionally cluster the detections of each
pair, predict every track to the CPI time, then for each pair in turn build the cost matrix
(squared Mahalanobis distance of the innovation, gated at ``gamma``, plus an SNR-consistency
term), solve it with the Hungarian method (scipy), update the assigned tracks with that pair's
model and spawn tracks from the unassigned detections. Tracks missing more than the coast limit
are deleted; identifiers come from a fixed pool of reusable slots or are never reused.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import numpy as np
import pandas as pd
from scipy.optimize import linear_sum_assignment

from ..config import TrackerConfig
from .ekf import BistaticEKF, cv_transition
from .models import BistaticModel


@dataclass
class Track:
    id: int
    ekf: BistaticEKF
    born_cpi: int
    hits: list = field(default_factory=list)  # 1/0 per CPI since birth
    misses: int = 0
    confirmed: bool = False
    snr_db: float = np.nan
    last_update_t: float = 0.0
    updated_now: bool = False
    nis: float = np.nan
    detection: int = -1
    pair: int = -1
    num_updates: int = 0


class Tracker:
    """Bistatic multi-target tracker over one or more pairs sharing the gNB."""

    def __init__(self, cfg: TrackerConfig, pairs: list[tuple[np.ndarray, np.ndarray]], has_elevation: bool):
        self.cfg = cfg
        self.dim = 2 if cfg.kind == "2d" else 3
        use_el = bool(cfg.use_elevation and has_elevation and self.dim == 3)
        self.models = [BistaticModel(np.asarray(g, float), np.asarray(u, float), self.dim, cfg.height_prior_m, use_el,
                                     cfg.azimuth_model) for g, u in pairs]
        r = [cfg.sigma_range_m**2, cfg.sigma_range_rate_mps**2, np.radians(cfg.sigma_azimuth_deg) ** 2]
        if use_el:
            r.append(np.radians(cfg.sigma_elevation_deg) ** 2)
        self.R = np.diag(r)
        self.tracks: list[Track] = []
        self.next_id = 0
        self.t_prev: float | None = None
        self.cpi = -1

    # -- identifiers ------------------------------------------------------------------------
    def _new_id(self) -> int | None:
        if self.cfg.id_policy == "unique":
            self.next_id += 1
            return self.next_id - 1
        used = {t.id for t in self.tracks}
        free = [i for i in range(self.cfg.id_pool_size) if i not in used]
        return free[0] if free else None

    # -- initiation -------------------------------------------------------------------------
    def initiate(self, z: np.ndarray, pair: int) -> tuple[np.ndarray, np.ndarray] | None:
        """Initial state and covariance from one measurement.

        Position by inverting the measurement (:meth:`BistaticModel.invert`); its covariance is
        ``J R J^T`` with J the numerical Jacobian of the inversion w.r.t. (R_bi, az(, el)).
        Velocity starts at zero with ``init_velocity_std_mps``; in 3-D without elevation the
        altitude starts at ``init_height_m`` (default the prior) and the position covariance
        gains ``sigma_h^2 j_h j_h^T`` with ``j_h = dp/dh`` of the inversion (``init_height_std_m``).
        """
        m = self.models[pair]
        h0 = self.cfg.init_height_m if self.cfg.init_height_m is not None else self.cfg.height_prior_m
        p = m.invert(z, h0)
        if p is None:
            return None
        idx = [0, 2] + ([3] if m.use_elevation else [])
        J = np.zeros((3, len(idx)))
        for j, k in enumerate(idx):
            dz = np.zeros(len(z))
            eps = 1e-4 if k else 1e-3
            dz[k] = eps
            hi, lo = m.invert(z + dz, h0), m.invert(z - dz, h0)
            if hi is None or lo is None:
                return None
            J[:, j] = (hi - lo) / (2 * eps)
        Pp = J @ self.R[np.ix_(idx, idx)] @ J.T
        sv2 = self.cfg.init_velocity_std_mps**2
        if self.dim == 2:
            x0 = np.array([p[0], p[1], 0.0, 0.0])
            P0 = np.zeros((4, 4))
            P0[:2, :2] = Pp[:2, :2] + np.eye(2) * 1e-6
            P0[2, 2] = P0[3, 3] = sv2
        else:
            x0 = np.array([p[0], p[1], 0.0, 0.0, p[2], 0.0])
            P0 = np.zeros((6, 6))
            pos = [0, 1, 4]
            P0[np.ix_(pos, pos)] = Pp + np.eye(3) * 1e-6
            if not m.use_elevation:
                # the assumed altitude is uncertain: add its sensitivity column dp/dh, which
                # also carries the ellipsoid's x-y-z correlation
                dh = 1e-3
                hi, lo = m.invert(z, h0 + dh), m.invert(z, h0 - dh)
                if hi is None or lo is None:
                    return None
                jh = (hi - lo) / (2 * dh)
                P0[np.ix_(pos, pos)] += self.cfg.init_height_std_m**2 * np.outer(jh, jh)
            P0[2, 2] = P0[3, 3] = P0[5, 5] = sv2
        return x0, P0

    # -- per CPI ----------------------------------------------------------------------------
    def _cluster(self, z: np.ndarray, snr: np.ndarray) -> np.ndarray:
        """Indices of detections kept after intra-CPI clustering (strongest of each cluster)."""
        order = np.argsort(-snr, kind="stable")
        keep = []
        for i in order:
            if all(abs(z[i, 0] - z[j, 0]) > self.cfg.cluster_range_m
                   or abs(z[i, 1] - z[j, 1]) > self.cfg.cluster_range_rate_mps for j in keep):
                keep.append(i)
        return np.array(sorted(keep, key=lambda i: -snr[i]), int)

    def step(self, cpi: int, t_s: float, dets_by_pair: dict[int, pd.DataFrame]) -> None:
        cfg = self.cfg
        self.cpi = cpi
        dt = 0.0 if self.t_prev is None else t_s - self.t_prev
        self.t_prev = t_s
        for tr in self.tracks:
            if dt > 0:
                tr.ekf.predict(dt)
            tr.updated_now, tr.nis, tr.detection, tr.pair = False, np.nan, -1, -1
        for pair in sorted(dets_by_pair):
            d = dets_by_pair[pair]
            m = self.models[pair]
            z = np.column_stack([d.excess_range_m.to_numpy() + m.baseline_m, d.range_rate_mps.to_numpy(),
                                 np.radians(d.azimuth_deg.to_numpy())]
                                + ([np.radians(d.elevation_deg.to_numpy())] if m.use_elevation else []))
            snr = d.snr_db.to_numpy()
            ranks = d["rank"].to_numpy()
            idx = self._cluster(z, snr) if cfg.cluster else np.arange(len(z))
            z, snr, ranks = z[idx], snr[idx], ranks[idx]
            assigned = set()
            live = list(self.tracks)  # each pair may update every track once (sequential updates)
            if live and len(z):
                cost = np.full((len(live), len(z)), 1e9)
                for i, tr in enumerate(live):
                    for j in range(len(z)):
                        y, S = tr.ekf.innovation(z[j], m, self.R)
                        d2 = float(y @ np.linalg.solve(S, y))
                        if d2 <= cfg.gate:
                            snr_term = 0.0 if np.isnan(tr.snr_db) else ((snr[j] - tr.snr_db) / cfg.snr_std_db) ** 2
                            cost[i, j] = d2 + cfg.snr_weight * snr_term
                rows, cols = linear_sum_assignment(cost)
                for i, j in zip(rows, cols):
                    if cost[i, j] >= 1e9:
                        continue
                    tr = live[i]
                    tr.nis = tr.ekf.update(z[j], m, self.R)
                    tr.updated_now, tr.detection, tr.pair = True, int(ranks[j]), pair
                    tr.snr_db = snr[j] if np.isnan(tr.snr_db) else 0.7 * tr.snr_db + 0.3 * snr[j]
                    tr.last_update_t = t_s
                    tr.num_updates += 1
                    assigned.add(j)
            for j in range(len(z)):
                if j in assigned:
                    continue
                init = self.initiate(z[j], pair)
                tid = self._new_id() if init is not None else None
                if tid is None:
                    continue
                x0, P0 = init
                tr = Track(tid, BistaticEKF(x0, P0, cfg.sigma_a_mps2, self.dim), cpi)
                tr.updated_now, tr.detection, tr.pair, tr.snr_db = True, int(ranks[j]), pair, snr[j]
                tr.last_update_t, tr.num_updates = t_s, 1
                self.tracks.append(tr)
        # Track management: hit history, confirmation, coasting, deletion, merging.
        survivors = []
        for tr in self.tracks:
            tr.hits.append(1 if tr.updated_now else 0)
            tr.misses = 0 if tr.updated_now else tr.misses + 1
            if not tr.confirmed and sum(tr.hits[-cfg.confirm_n:]) >= cfg.confirm_m:
                tr.confirmed = True
            limit = cfg.coast_limit
            if cfg.adaptive_coast and tr.confirmed:
                limit = min(2 * cfg.coast_limit, cfg.coast_limit + tr.num_updates // 10)
            if not tr.confirmed and len(tr.hits) >= cfg.confirm_n:
                continue  # failed M-of-N: drop the tentative track
            if tr.misses > limit:
                continue
            survivors.append(tr)
        self.tracks = survivors
        if cfg.merge:
            self._merge()

    def _merge(self) -> None:
        """Drop the younger of two tracks whose positions are within ``merge_gate`` (Mahalanobis)."""
        drop = set()
        for a in range(len(self.tracks)):
            for b in range(a + 1, len(self.tracks)):
                ta, tb = self.tracks[a], self.tracks[b]
                if ta.id in drop or tb.id in drop:
                    continue
                d = ta.ekf.x[:2] - tb.ekf.x[:2]
                S = ta.ekf.P[:2, :2] + tb.ekf.P[:2, :2]
                if d @ np.linalg.solve(S, d) < self.cfg.merge_gate:
                    older, younger = (ta, tb) if (ta.num_updates, -ta.born_cpi) >= (tb.num_updates, -tb.born_cpi) else (tb, ta)
                    drop.add(younger.id)
        self.tracks = [t for t in self.tracks if t.id not in drop]

    def published(self, t_s: float) -> list[dict]:
        rows = []
        for tr in self.tracks:
            status = "tentative" if not tr.confirmed else ("confirmed" if tr.updated_now else "coasted")
            rows.append(_row(self.cpi, t_s, tr.id, status, tr.ekf.x, tr.ekf.P, self.dim, self.cfg.height_prior_m,
                             tr.nis, tr.detection, tr.pair, False))
        return rows


def _row(cpi, t_s, tid, status, x, P, dim, h, nis, det, pair, bridged) -> dict:
    if dim == 2:
        pz, vz = h, 0.0
    else:
        pz, vz = x[4], x[5]
    return {"cpi": cpi, "t_s": t_s, "track": tid, "status": status, "x_m": x[0], "y_m": x[1], "z_m": pz,
            "vx_mps": x[2], "vy_mps": x[3], "vz_mps": vz, "cov_xx": P[0, 0], "cov_xy": P[0, 1], "cov_yy": P[1, 1],
            "cov": P.ravel().tolist(), "nis": nis, "detection": det, "pair": pair, "bridged": bridged}


def track_detections(tcfg: TrackerConfig, pairs, has_elevation: bool, detections: pd.DataFrame,
                     cpis: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """Tracker over a detection table; ``cpis`` lists every CPI (cpi, t_s), detections or not."""
    import time

    tracker = Tracker(tcfg, pairs, has_elevation)
    rows, diag, timing = [], [], []
    by_cpi = {c: g for c, g in detections.groupby("cpi")} if len(detections) else {}
    bridge = tcfg.bridging
    next_tick = bridge.period_s
    last_post: dict[int, tuple] = {}  # track id -> (t, x, P) of its last confirmed update
    for c, t_s in zip(cpis.cpi.to_numpy(), cpis.t_s.to_numpy()):
        g = by_cpi.get(c)
        per_pair = {int(p): d.sort_values("rank") for p, d in g.groupby("pair")} if g is not None else {}
        t0 = time.perf_counter()
        tracker.step(int(c), float(t_s), per_pair)
        ms = (time.perf_counter() - t0) * 1e3
        pub = tracker.published(float(t_s))
        rows.extend(pub)
        diag.append({"cpi": int(c), "t_s": float(t_s), "num_tracks": len(tracker.tracks)})
        timing.append({"cpi": int(c), "ekf_ms": ms})
        if bridge.enabled:
            for tr in tracker.tracks:
                if tr.confirmed and tr.updated_now:
                    last_post[tr.id] = (float(t_s), tr.ekf.x.copy(), tr.ekf.P.copy())
            # time-driven pass: at each tick of radio time inside this CPI, republish predictions
            while next_tick <= t_s:
                measured = {r["track"] for r in pub if r["status"] == "confirmed"}
                for tid, (t_u, x, P) in list(last_post.items()):
                    age = float(t_s) - t_u
                    if tid in measured or age <= 0:
                        continue
                    if age > bridge.horizon_s:
                        del last_post[tid]
                        continue
                    F = cv_transition(age, tracker.dim)
                    rows.append(_row(int(c), float(t_s), tid, "coasted", F @ x, F @ P @ F.T, tracker.dim,
                                     tcfg.height_prior_m, np.nan, -1, -1, True))
                next_tick += bridge.period_s
    tracks = pd.DataFrame(rows, columns=list(_row(0, 0, 0, "", np.zeros(6), np.eye(6), 3, 0, 0, 0, 0, False)))
    return {"tracks": tracks, "tracker_cpi": pd.DataFrame(diag), "tracker_timing": pd.DataFrame(timing)}

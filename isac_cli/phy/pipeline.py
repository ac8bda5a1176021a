"""Per-CPI gNB sensing: estimates ``H[rx, tx, occasion, tone]`` -> :class:`DetectionReport`."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pandas as pd
from scipy.special import gammaincinv

from ..config import Numerology, SensingConfig
from . import cfar as cf
from .aoa import dual_phase_ramp_upa
from .nms import canceller_image_band, single_peak_nms
from .preprocess import clutter_vectors, compensate_cfo, deflate, estimate_cfo_phase_step, project_out
from .rdmap import doppler_cells, noncoherent_sum, pruned_range_profiles, range_doppler
from .sm_sens import Detection, DetectionReport


class SensingPipeline:
    """Comb-LS estimates -> CFO comp -> deflation -> RD map -> CFAR -> gates/NMS -> AoA."""

    def __init__(self, cfg: SensingConfig, numerology: Numerology, num_rows: int = 1, num_cols: int = 4,
                 spacing_wavelengths: float = 0.5):
        self.cfg = cfg
        # the transform sizes are the sensing config's; the rest of the numerology is the radio's
        num = Numerology(numerology.radio, numerology.srs, cfg.num_range_bins, cfg.num_doppler_bins)
        self.numerology = num
        self.window = cf.CfarWindow(cfg.cfar.guard_cells[0], cfg.cfar.guard_cells[1],
                                    cfg.cfar.training_cells[0], cfg.cfar.training_cells[1])
        self.detector = cf.make_detector(cfg.cfar.kind, self.window, cfg.cfar.percentile)
        self.k = cf.os_rank(self.window, cfg.cfar.percentile)
        self.alpha = self.detector.scale_factor(cfg.cfar.threshold_mode, cfg.cfar.pfa, cfg.cfar.offset_db)
        self.range_bin_m = num.range_bin_m
        self.doppler_bin_mps = num.doppler_bin_mps
        self.range_rate_limit_mps = num.range_rate_nyquist_mps
        lo, hi = cfg.range_gate_m
        self.rows = np.arange(int(np.ceil(lo / self.range_bin_m)), int(np.floor(hi / self.range_bin_m)) + 1)
        nd = cfg.num_doppler_bins
        v = (np.arange(nd) - nd // 2) * self.doppler_bin_mps
        self.doppler_mps = v
        dhi = cfg.doppler_gate_mps[1] if cfg.doppler_gate_mps[1] is not None else self.range_rate_limit_mps
        self.dopp_ok = (np.abs(v) >= cfg.doppler_gate_mps[0]) & (np.abs(v) <= dhi)
        self.image_band = (canceller_image_band(num.srs.num_occasions, nd, cfg.doppler_window, cfg.keep_within_db)
                           if cfg.nms_image_band else None)
        self.num_rows, self.num_cols, self.spacing = num_rows, num_cols, spacing_wavelengths
        tr = self.window.train_r
        # Range bins the detector reads: the gate plus the training margin on each side (circular).
        self.map_bins = np.arange(self.rows[0] - tr, self.rows[-1] + tr + 1) % cfg.num_range_bins
        self.local_rows = np.arange(tr, tr + len(self.rows))

    @classmethod
    def from_config(cls, run_cfg, sensing: SensingConfig | None = None) -> "SensingPipeline":
        """The pipeline of a run configuration (``sensing`` overrides its sensing slice)."""
        a = run_cfg.gnb.array
        return cls(sensing or run_cfg.sensing, Numerology(run_cfg.radio, run_cfg.srs), a.num_rows, a.num_cols,
                   a.spacing_wavelengths)

    @property
    def report_limits_m(self) -> tuple[float, float]:
        """(max excess range [m], max |range rate| [m/s]) the report's fields must carry."""
        return float(self.cfg.range_gate_m[1]), float(self.range_rate_limit_mps)

    # -- stages -----------------------------------------------------------------------------
    def clean(self, h: np.ndarray) -> tuple[np.ndarray, float]:
        """CFO compensation and deflation. h : [rx, tx, occ, tone] -> ([port, occ, tone], phase step)."""
        n_rx, n_tx, n_occ, n_tone = h.shape
        x = h.reshape(n_rx * n_tx, n_occ, n_tone)
        step = 0.0
        if self.cfg.cfo_compensation:
            step = estimate_cfo_phase_step(x)
            x = compensate_cfo(x, step)
        return deflate(x, self.cfg.clutter_rank), step

    def gated_rd_map(self, h: np.ndarray) -> tuple[np.ndarray, float]:
        """The map of :meth:`clean` then :meth:`rd_map` (gated), in the cheap order:
        h : [rx, tx, occ, tone] -> (complex64 [port, len(map_bins), doppler], CFO phase step).

        Both clean-up steps act on the occasion axis, so they commute with the range DFT over
        tones and are applied to the ~126 gated range bins instead of the 624 tones. With
        ``D = diag(e^{-j phi l})`` the compensation, the dominant left vector of ``D H`` is
        ``D u`` for ``u`` that of ``H``, so ``(I - D u u^H D^H) D H F = D ((H F) - u (u^H (H F)))``:
        the deflation vectors come from the uncompensated full-tone ``H`` (they need every
        tone), the projection is applied to the pruned profiles ``H F``, and ``D`` is folded
        into the slow-time factor of the Doppler DFT. Equal to the reference order up to the
        power iteration's tolerance (1e-4 in float32; the two orders start it from different
        vectors) and float32 rounding: a test bounds the difference by 1e-6 of the largest
        undeflated cell.
        """
        c = self.cfg
        n_rx, n_tx, n_occ, n_tone = h.shape
        x = h.reshape(n_rx * n_tx, n_occ, n_tone)
        step = estimate_cfo_phase_step(x) if c.cfo_compensation else 0.0
        r = pruned_range_profiles(x, c.num_range_bins, self.map_bins, c.range_window)
        if c.clutter_rank:
            r = project_out(r, clutter_vectors(x, c.clutter_rank), overwrite_x=True)  # r is ours
        return doppler_cells(r, c.num_doppler_bins, c.doppler_window, step), step

    def rd_map(self, x: np.ndarray, gated: bool = False) -> np.ndarray:
        """Complex map [port, range, doppler]; ``gated`` keeps only ``map_bins`` range rows."""
        c = self.cfg
        return range_doppler(x, c.num_range_bins, c.num_doppler_bins, c.range_window, c.doppler_window,
                             range_bins=self.map_bins if gated else None)

    def statistic_and_detect(self, p: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """CFAR decisions on the gated rows (``rows`` of ``p``): bool [len(rows), doppler]."""
        return self.detector.detect(p, self.rows if rows is None else rows, self.alpha)

    MARGIN_EDGES_DB = np.arange(-60.0, 60.0001, 0.05)

    def gated_statistic(self, p: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """The CFAR statistic (before alpha) of every cell of ``rows``: float64 [len(rows), doppler].

        OS-CFAR: the exact k-th smallest ring value of each cell of the circular slab by the
        bracket-then-select algorithm of :func:`~isac_cli.phy.cfar.os_statistic_slab` (the same
        values as :meth:`~isac_cli.phy.cfar.OsCfar.statistic`, bit for bit). Other kinds: the
        detector's own (summed-area-table) statistic.
        """
        if self.detector.kind != "os":
            return np.asarray(self.detector.statistic(p, rows), np.float64)
        w = self.window
        rows = np.asarray(rows)
        nr, nd = p.shape
        slab = p[np.ix_(np.arange(rows[0] - w.train_r, rows[-1] + w.train_r + 1) % nr,
                        np.arange(-w.train_d, nd + w.train_d) % nd)]  # circular, rows consecutive
        return cf.os_statistic_slab(slab, w, self.k, len(rows), nd).astype(np.float64)

    def raw_margins_db(self, p: np.ndarray, rows: np.ndarray, stat: np.ndarray | None = None) -> np.ndarray:
        """Raw margin ``10 log10(P / statistic)`` (before alpha) of every cell of ``rows``:
        float64 [len(rows), doppler]; cells outside the Doppler gate are NaN."""
        stat = self.gated_statistic(p, rows) if stat is None else stat
        m = 10 * np.log10(p[rows] / stat)
        m[:, ~self.dopp_ok] = np.nan
        return m

    def margin_histogram(self, p: np.ndarray, rows: np.ndarray, stat: np.ndarray | None = None) -> np.ndarray:
        """Counts of the raw margin ``10 log10(P / statistic)`` (before alpha) over all gated cells.

        With it the realized false-alarm rate of any multiplier alpha is the fraction of cells
        above ``10 log10 alpha`` (see :func:`realized_pfa`). Exact statistic for every cell.
        """
        stat = self.gated_statistic(p, rows) if stat is None else stat
        ok = self.dopp_ok[None, :] & np.ones((len(rows), 1), bool)
        m = 10 * np.log10(p[rows][ok] / stat[ok])
        return np.histogram(np.clip(m, -60, 60), self.MARGIN_EDGES_DB)[0]

    def candidates(self, p: np.ndarray, rows: np.ndarray, to_abs: np.ndarray, num_looks: int,
                   stat: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """The ``export_candidates`` gated cells of largest raw margin, strongest first.

        Returns ``cand_range_bin`` (absolute range bin), ``cand_doppler_bin`` (int64),
        ``cand_margin_db`` (float64, before alpha) and ``cand_snr_db`` (power over the ring-median
        noise estimate, the detections' ``snr_db``). Ties break by cell index, so the list is a
        pure function of the map. Whether a cell is on target, and the detection decision at
        any threshold, are left to the metrics (App. Detector characterization, CFAR
        comparison): a threshold sweep needs no second pass over the map.
        """
        n = self.cfg.export_candidates
        m = self.raw_margins_db(p, rows, stat).ravel()
        ok = np.flatnonzero(np.isfinite(m))
        n = min(n, len(ok))
        top = ok[np.argpartition(-m[ok], n - 1)[:n]] if n < len(ok) else ok
        top = top[np.lexsort((top, -m[top]))]  # margin descending, then cell index
        ri, di = np.divmod(top, p.shape[1])
        r = rows[ri]
        snr = 10 * np.log10(p[r, di] / self.noise_estimate(p, r, di, num_looks)) if n else np.zeros(0)
        return {"cand_range_bin": to_abs[r].astype(np.int64), "cand_doppler_bin": di.astype(np.int64),
                "cand_margin_db": m[top], "cand_snr_db": snr.astype(np.float64)}

    def noise_estimate(self, p: np.ndarray, r: np.ndarray, d: np.ndarray, num_looks: int) -> np.ndarray:
        """Local noise mean from the ring median (robust to target leakage) [power]."""
        return self.noise_from_ring(cf._ring_values(p, np.asarray(r), np.asarray(d), self.window), num_looks)

    @staticmethod
    def noise_from_ring(vals: np.ndarray, num_looks: int) -> np.ndarray:
        """:meth:`noise_estimate` from gathered ring values ``[cells, N_ref]``."""
        med = np.median(vals, axis=1)
        # the median of a Gamma(num_looks) cell is gammaincinv(num_looks, 1/2) times its scale
        return med * num_looks / _median_over_mean(num_looks)

    def process(self, h: np.ndarray, pair: int, cpi: int, t_s: float, keep_maps: bool = False):
        """One CPI of one pair: returns (DetectionReport, diagnostics dict[, maps])."""
        gated = self.cfg.gated_map and not keep_maps
        if gated:
            X, step = self.gated_rd_map(h)
        else:
            x, step = self.clean(h)
            X = self.rd_map(x)
        num_ports = X.shape[0]
        p = noncoherent_sum(X)
        # rows of p tested by CFAR, and the absolute range bin of each row of p
        rows = self.local_rows if gated else self.rows
        to_abs = self.map_bins if gated else np.arange(p.shape[0])
        det = self.statistic_and_detect(p, rows) & self.dopp_ok[None, :]
        ri, di = np.nonzero(det)
        r_loc = rows[ri]
        if self.cfg.keep_within_db is not None and len(ri):
            # Cells weaker than the keep window below the strongest can neither be kept nor
            # suppress a cell that could: dropping them first leaves the NMS output unchanged.
            pc = p[r_loc, di]
            near = 10 * np.log10(pc / pc.max()) >= -self.cfg.keep_within_db
            ri, di, r_loc = ri[near], di[near], r_loc[near]
        # the array snapshot of each candidate cell: the image band suppresses only within a beam
        sig = X[:, r_loc, di].T if self.image_band is not None else None
        keep = single_peak_nms(to_abs[r_loc], di, p[r_loc, di], self.cfg.nms_range_radius_bins,
                               self.cfg.nms_doppler_radius_bins, p.shape[1], self.cfg.max_detections,
                               self.image_band, sig)
        r_k, d_k = r_loc[keep], di[keep]
        if self.cfg.keep_within_db is not None and len(keep):
            pk = p[r_k, d_k]
            ok = 10 * np.log10(pk / pk[0]) >= -self.cfg.keep_within_db
            r_k, d_k = r_k[ok], d_k[ok]
        dets = []
        if len(r_k):
            vals = cf._ring_values(p, r_k, d_k, self.window)  # once for both
            stat = self.detector.reduce_ring(vals, self.window, self.k)
            noise = self.noise_from_ring(vals, num_ports)
            cells = X[:, r_k, d_k].T  # [det, port]
            n_rx = self.num_rows * self.num_cols
            n_tx = num_ports // n_rx
            cells = cells.reshape(len(r_k), n_rx, n_tx).transpose(0, 2, 1)  # [det, tx, rx]
            # Average the phase products over transmit ports: sum cells coherently per tx.
            az, el = dual_phase_ramp_upa(cells, self.num_rows, self.num_cols, self.spacing)
            if n_tx > 1:
                az, el = az.mean(axis=1), el.mean(axis=1)
            else:
                az, el = az[:, 0], el[:, 0]
            pk = p[r_k, d_k].astype(np.float64)
            rng_m = to_abs[r_k] * self.range_bin_m
            rate_mps = self.doppler_mps[d_k]
            if self.cfg.subbin == "parabolic":
                d_r, d_d = parabolic_offsets(p, r_k, d_k)
                rng_m = np.clip(rng_m + d_r * self.range_bin_m, *self.cfg.range_gate_m)
                lim = self.range_rate_limit_mps
                rate_mps = np.clip(rate_mps + d_d * self.doppler_bin_mps, -lim, lim)
            for i in range(len(r_k)):
                dets.append(Detection(
                    excess_range_m=float(rng_m[i]),
                    range_rate_mps=float(rate_mps[i]),
                    azimuth_deg=float(np.degrees(az[i])), elevation_deg=float(np.degrees(el[i])),
                    snr_db=float(10 * np.log10(pk[i] / noise[i])),
                    cfar_margin_db=float(10 * np.log10(pk[i] / (self.alpha * stat[i]))),
                    range_bin=int(to_abs[r_k[i]]), doppler_bin=int(d_k[i])))
        report = DetectionReport(int(round(t_s * 1e6)), pair, tuple(dets))
        diag = {"cfo_phase_step_rad": step, "num_cfar_cells": int(det.sum())}
        if self.cfg.export_margins or self.cfg.export_candidates:
            stat = self.gated_statistic(p, rows)  # once per CPI, shared by both exports
            if self.cfg.export_margins:
                diag["_margin_hist"] = self.margin_histogram(p, rows, stat)
            if self.cfg.export_candidates:
                diag.update(self.candidates(p, rows, to_abs, num_ports, stat))
        if keep_maps:
            return report, diag, {"power": p}
        return report, diag

    def snapshot(self, h: np.ndarray) -> dict[str, np.ndarray]:
        """Power maps over the detector's range bins before and after deflation (for figures).

        Returns ``{"none": P0, "rank-K": PK}`` (float32 [len(map_bins), doppler]); the range bin of
        row i is ``map_bins[i]``.
        """
        n_rx, n_tx, n_occ, n_tone = h.shape
        x = h.reshape(n_rx * n_tx, n_occ, n_tone)
        if self.cfg.cfo_compensation:
            x = compensate_cfo(x, estimate_cfo_phase_step(x))
        out = {}
        for rank in (0, self.cfg.clutter_rank):
            out["none" if rank == 0 else f"rank-{rank}"] = noncoherent_sum(self.rd_map(deflate(x, rank), gated=True))
        return out


@lru_cache(maxsize=16)
def _median_over_mean(num_looks: int) -> float:
    """Median of a unit-scale Gamma(num_looks) variable (cached: the special function is slow)."""
    return float(gammaincinv(num_looks, 0.5))


def parabolic_offsets(p: np.ndarray, r: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sub-bin peak offsets in range and Doppler from a parabola through the log-power of the
    peak and its two neighbours on each axis (Gaussian interpolation), clipped to +-1/2 bin.

    ``delta = (l_- - l_+) / (2 (l_- - 2 l_0 + l_+))``, ``l = ln P``; Doppler neighbours wrap.
    p : float [range, doppler]; r, d : int [n] peak cells (r +- 1 must exist in p).
    """
    nr, nd = p.shape
    tiny = np.finfo(np.float64).tiny

    def delta(lm, l0, lp):
        den = lm - 2 * l0 + lp
        with np.errstate(divide="ignore", invalid="ignore"):
            dl = np.where(den < 0, 0.5 * (lm - lp) / den, 0.0)
        return np.clip(dl, -0.5, 0.5)

    lg = lambda a: np.log(np.maximum(a.astype(np.float64), tiny))
    l0 = lg(p[r, d])
    d_r = delta(lg(p[np.clip(r - 1, 0, nr - 1), d]), l0, lg(p[np.clip(r + 1, 0, nr - 1), d]))
    d_d = delta(lg(p[r, (d - 1) % nd]), l0, lg(p[r, (d + 1) % nd]))
    return d_r, d_d


def realized_pfa(counts: np.ndarray, alpha: float) -> float:
    """Fraction of cells whose raw margin exceeds ``10 log10 alpha`` (bin-edge resolution 0.05 dB)."""
    edges = SensingPipeline.MARGIN_EDGES_DB
    thr = 10 * np.log10(alpha)
    above = counts[edges[:-1] >= thr].sum()
    return float(above / counts.sum())


def calibration_offset_db(counts: np.ndarray, alpha_closed: float, pfa: float) -> float:
    """Offset [dB] over the closed-form alpha that attains ``pfa`` on target-absent margins.

    The smallest threshold (a histogram edge) whose exceedance fraction is at most ``pfa``,
    minus ``10 log10 alpha_closed``: the value to store as the ``calibrated`` mode's offset.
    """
    edges = SensingPipeline.MARGIN_EDGES_DB
    tail = np.cumsum(counts[::-1])[::-1] / counts.sum()  # fraction with margin >= edges[i]
    i = int(np.argmax(tail <= pfa))
    return float(edges[i] - 10 * np.log10(alpha_closed))


DETECTION_COLUMNS = ["cpi", "t_s", "pair", "rank", "excess_range_m", "range_rate_mps", "azimuth_deg",
                     "elevation_deg", "snr_db", "cfar_margin_db", "range_bin", "doppler_bin"]


def detections_frame(items) -> pd.DataFrame:
    """Flatten ``(cpi, report)`` items into the ``detections.parquet`` table (rank 0 = strongest)."""
    cols: dict[str, list] = {c: [] for c in DETECTION_COLUMNS}
    for cpi, rep in items:
        for rank, d in enumerate(rep.detections):
            cols["cpi"].append(cpi)
            cols["t_s"].append(rep.cpi_timestamp_us * 1e-6)
            cols["pair"].append(rep.pair)
            cols["rank"].append(rank)
            for name in DETECTION_COLUMNS[4:]:
                cols[name].append(getattr(d, name))
    ints = {"cpi", "pair", "rank", "range_bin", "doppler_bin"}
    return pd.DataFrame({c: np.asarray(v, dtype=np.int64 if c in ints else np.float64) for c, v in cols.items()})

"""Per-CPI gNB sensing: estimates ``H[rx, tx, occasion, tone]`` -> :class:`DetectionReport`."""

from __future__ import annotations

from typing import Literal

import numpy as np
import pandas as pd
from pydantic import BaseModel, ConfigDict, Field, model_validator
from scipy.stats import gamma

from ..constants import SPEED_OF_LIGHT
from . import cfar as cf
from .aoa import dual_phase_ramp_upa
from .nms import single_peak_nms
from .preprocess import compensate_cfo, deflate, estimate_cfo_phase_step
from .rdmap import noncoherent_sum, range_doppler
from .sm_sens import MAX_DETECTIONS, RANGE_LIMITS_M, RANGE_RATE_LIMIT_MPS, Detection, DetectionReport


class CfarConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")
    kind: Literal["ca", "os", "go"] = "os"
    percentile: float = Field(75.0, gt=0, lt=100)
    guard_cells: tuple[int, int] = (14, 5)
    training_cells: tuple[int, int] = (28, 8)
    pfa: float = Field(1e-4, gt=0, lt=1)
    threshold_mode: Literal["empirical", "closed_form", "calibrated"] = "empirical"
    offset_db: float = 0.0


class SensingConfig(BaseModel):
    """gNB sensing parameters (paper Table params, sensing rows)."""

    model_config = ConfigDict(extra="forbid")
    clutter_rank: int = Field(1, ge=0)
    cfo_compensation: bool = True
    num_range_bins: int = Field(4096, gt=0)
    num_doppler_bins: int = Field(128, gt=0)
    range_window: str = "none"
    doppler_window: str = "hann"
    cfar: CfarConfig = CfarConfig()
    range_gate_m: tuple[float, float] = (0.0, 85.0)
    doppler_gate_mps: tuple[float, float] = (0.0, RANGE_RATE_LIMIT_MPS)
    nms_range_radius_bins: int = Field(18, ge=0)
    nms_doppler_radius_bins: int | None = Field(None, ge=0)  # None: all Doppler bins
    keep_within_db: float | None = Field(20.0, gt=0)  # keep-strongest selectivity
    max_detections: int = Field(16, ge=0, le=MAX_DETECTIONS)
    gated_map: bool = True  # Doppler-transform only the gated range bins (+ CFAR margin)
    export_margins: bool = False  # histogram of 10 log10(P / statistic) over every gated cell

    @model_validator(mode="after")
    def _report_limits(self):
        lo, hi = self.range_gate_m
        if not (RANGE_LIMITS_M[0] <= lo < hi <= RANGE_LIMITS_M[1]):
            raise ValueError(f"range_gate_m {self.range_gate_m} must lie within the report's "
                             f"{RANGE_LIMITS_M[0]:g}-{RANGE_LIMITS_M[1]:g} m excess-range field")
        if not (0 <= self.doppler_gate_mps[0] <= self.doppler_gate_mps[1]):
            raise ValueError(f"doppler_gate_mps {self.doppler_gate_mps} must be (min, max) magnitudes")
        return self


class SensingPipeline:
    """Comb-LS estimates -> CFO comp -> deflation -> RD map -> CFAR -> gates/NMS -> AoA."""

    def __init__(self, cfg: SensingConfig, tone_spacing_hz: float, srs_period_s: float, wavelength_m: float,
                 num_rows: int, num_cols: int, spacing_wavelengths: float):
        self.cfg = cfg
        self.window = cf.CfarWindow(cfg.cfar.guard_cells[0], cfg.cfar.guard_cells[1],
                                    cfg.cfar.training_cells[0], cfg.cfar.training_cells[1])
        self.k = cf.os_rank(self.window, cfg.cfar.percentile)
        self.alpha = cf.scale_factor(cfg.cfar.kind, cfg.cfar.threshold_mode, self.window, cfg.cfar.pfa,
                                     cfg.cfar.percentile, cfg.cfar.offset_db)
        self.range_bin_m = SPEED_OF_LIGHT / (cfg.num_range_bins * tone_spacing_hz)
        self.doppler_bin_mps = wavelength_m / (cfg.num_doppler_bins * srs_period_s)
        lo, hi = cfg.range_gate_m
        self.rows = np.arange(int(np.ceil(lo / self.range_bin_m)), int(np.floor(hi / self.range_bin_m)) + 1)
        nd = cfg.num_doppler_bins
        v = (np.arange(nd) - nd // 2) * self.doppler_bin_mps
        self.doppler_mps = v
        self.dopp_ok = (np.abs(v) >= cfg.doppler_gate_mps[0]) & (np.abs(v) <= cfg.doppler_gate_mps[1])
        self.num_rows, self.num_cols, self.spacing = num_rows, num_cols, spacing_wavelengths
        tr = self.window.train_r
        # Range bins the detector reads: the gate plus the training margin on each side (circular).
        self.map_bins = np.arange(self.rows[0] - tr, self.rows[-1] + tr + 1) % cfg.num_range_bins
        self.local_rows = np.arange(tr, tr + len(self.rows))

    @classmethod
    def from_config(cls, run_cfg, emulator) -> "SensingPipeline":
        a = run_cfg.gnb.array
        return cls(run_cfg.sensing, run_cfg.radio.scs_hz * run_cfg.srs.comb, run_cfg.srs.period_s,
                   emulator.lam, a.num_rows, a.num_cols, a.spacing_wavelengths)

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

    def rd_map(self, x: np.ndarray, gated: bool = False) -> np.ndarray:
        """Complex map [port, range, doppler]; ``gated`` keeps only ``map_bins`` range rows."""
        c = self.cfg
        return range_doppler(x, c.num_range_bins, c.num_doppler_bins, c.range_window, c.doppler_window,
                             range_bins=self.map_bins if gated else None)

    def statistic_and_detect(self, p: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """CFAR decisions on the gated rows (``rows`` of ``p``): bool [len(rows), doppler]."""
        rows = self.rows if rows is None else rows
        kind = self.cfg.cfar.kind
        if kind == "os":
            return cf.os_detect(p, rows, self.window, self.k, self.alpha)
        stat = cf.ca_statistic(p, rows, self.window) if kind == "ca" else cf.go_statistic(p, rows, self.window)
        return p[rows] > self.alpha * stat

    def local_statistic(self, p: np.ndarray, r: np.ndarray, d: np.ndarray) -> np.ndarray:
        """The CFAR statistic (before alpha) at listed cells."""
        return cf.statistic_at(p, r, d, self.window, self.cfg.cfar.kind, self.k)

    MARGIN_EDGES_DB = np.arange(-60.0, 60.0001, 0.05)

    def margin_histogram(self, p: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Counts of the raw margin ``10 log10(P / statistic)`` (before alpha) over all gated cells.

        With it the realized false-alarm rate of any multiplier alpha is the fraction of cells
        above ``10 log10 alpha`` (see :func:`realized_pfa`). Exact statistic for every cell.
        """
        nd = p.shape[1]
        kind = self.cfg.cfar.kind
        if kind == "os":
            r = np.repeat(rows, nd)
            d = np.tile(np.arange(nd), len(rows))
            stat = cf.os_statistic_exact(p, r, d, self.window, self.k).reshape(len(rows), nd)
        elif kind == "ca":
            stat = cf.ca_statistic(p, rows, self.window)
        else:
            stat = cf.go_statistic(p, rows, self.window)
        ok = self.dopp_ok[None, :] & np.ones((len(rows), 1), bool)
        m = 10 * np.log10(p[rows][ok] / stat[ok])
        return np.histogram(np.clip(m, -60, 60), self.MARGIN_EDGES_DB)[0]

    def noise_estimate(self, p: np.ndarray, r: np.ndarray, d: np.ndarray, num_looks: int) -> np.ndarray:
        """Local noise mean from the ring median (robust to target leakage) [power]."""
        vals = cf._ring_values(p, np.asarray(r), np.asarray(d), self.window)
        med = np.median(vals, axis=1)
        return med * num_looks / gamma.ppf(0.5, num_looks)

    def process(self, h: np.ndarray, pair: int, cpi: int, t_s: float, keep_maps: bool = False):
        """One CPI of one pair: returns (DetectionReport, diagnostics dict[, maps])."""
        x, step = self.clean(h)
        gated = self.cfg.gated_map and not keep_maps
        X = self.rd_map(x, gated)
        p = noncoherent_sum(X)
        # rows of p tested by CFAR, and the absolute range bin of each row of p
        rows = self.local_rows if gated else self.rows
        to_abs = self.map_bins if gated else np.arange(p.shape[0])
        det = self.statistic_and_detect(p, rows) & self.dopp_ok[None, :]
        ri, di = np.nonzero(det)
        r_loc = rows[ri]
        keep = single_peak_nms(to_abs[r_loc], di, p[r_loc, di], self.cfg.nms_range_radius_bins,
                               self.cfg.nms_doppler_radius_bins, p.shape[1], self.cfg.max_detections)
        r_k, d_k = r_loc[keep], di[keep]
        if self.cfg.keep_within_db is not None and len(keep):
            pk = p[r_k, d_k]
            ok = 10 * np.log10(pk / pk[0]) >= -self.cfg.keep_within_db
            r_k, d_k = r_k[ok], d_k[ok]
        dets = []
        if len(r_k):
            stat = self.local_statistic(p, r_k, d_k)
            noise = self.noise_estimate(p, r_k, d_k, x.shape[0])
            cells = X[:, r_k, d_k].T  # [det, port]
            n_rx = self.num_rows * self.num_cols
            n_tx = x.shape[0] // n_rx
            cells = cells.reshape(len(r_k), n_rx, n_tx).transpose(0, 2, 1)  # [det, tx, rx]
            # Average the phase products over transmit ports: sum cells coherently per tx.
            az, el = dual_phase_ramp_upa(cells, self.num_rows, self.num_cols, self.spacing)
            if n_tx > 1:
                az, el = az.mean(axis=1), el.mean(axis=1)
            else:
                az, el = az[:, 0], el[:, 0]
            pk = p[r_k, d_k].astype(np.float64)
            for i in range(len(r_k)):
                dets.append(Detection(
                    excess_range_m=float(to_abs[r_k[i]] * self.range_bin_m),
                    range_rate_mps=float(self.doppler_mps[d_k[i]]),
                    azimuth_deg=float(np.degrees(az[i])), elevation_deg=float(np.degrees(el[i])),
                    snr_db=float(10 * np.log10(pk[i] / noise[i])),
                    cfar_margin_db=float(10 * np.log10(pk[i] / (self.alpha * stat[i]))),
                    range_bin=int(to_abs[r_k[i]]), doppler_bin=int(d_k[i])))
        report = DetectionReport(int(round(t_s * 1e6)), pair, tuple(dets))
        diag = {"cfo_phase_step_rad": step, "num_cfar_cells": int(det.sum())}
        if self.cfg.export_margins:
            diag["_margin_hist"] = self.margin_histogram(p, rows)
        if keep_maps:
            return report, diag, {"power": p}
        return report, diag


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

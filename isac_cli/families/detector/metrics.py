"""Detector-characterization metric families (paper Appendix "Detector characterization" and
its "Comparison of CFAR estimators").

* ``detector_pfa`` (target-absent runs, ``margins.parquet`` + ``cpi.parquet``): realized
  false-alarm probability, with Wilson intervals, at (a) the empirical operating point
  ``alpha = 1`` (raw margin 0 dB), (b) the single-look closed-form ``alpha_OS`` at the nominal
  ``pfa``, (c) the calibrated threshold (closed form plus ``sensing.cfar.offset_db``), and the
  exact ``Gamma(L)`` OS threshold of :mod:`isac_cli.phy.cfar_theory`. Runs whose seed is in
  ``sensing.cfar.calibration_seeds`` form the learning set (metric prefix ``learn_``), the others
  the held-out set (``heldout_``). Every count is emitted so pooled rates are sums over runs.
* ``detector_pd`` (target-present runs, ``truth`` + ``detections``): detection probability over
  observable CPIs from the *reported* detections (a CPI is detected when a detection lies within
  the run's on-target gates, :class:`~isac_cli.metrics.run_metrics.Gates`), with Wilson
  intervals; the echo-cell SNR of the on-target detection; P_D in the nearest and farthest
  excess-range bins (bins one range resolution cell ``c / B_SRS`` wide); the mean bistatic RCS
  of the rendered echo (radar equation inverted on the emulator's echo taps).
* ``cfar_compare`` (``truth`` + ``cpi`` + ``margins``): per run, the realized P_FA at the
  closed-form thresholds of nominal 1e-2, 1e-3, 1e-4 (target-absent) and P_D there
  (target-present, from the exported top-N raw-margin candidates); the pooled family traces the
  ROC (P_D vs realized P_FA for every histogram edge, one vectorised pass) and reads P_D at
  matched realized P_FA.

Thresholds are applied at the margin histogram's edges (``SensingPipeline.MARGIN_EDGES_DB``,
0.05 dB): a threshold ``t`` counts the cells whose raw margin is at least the edge nearest to
``t`` (at most 0.025 dB away). The exact count at the run's own configured threshold is also
reported (``*_configured``, from the CFAR decisions in ``cpi.parquet``).

Wilson intervals treat every cell test as an independent Bernoulli trial. Neighbouring cells of
the zero-padded range IDFT (4096 bins for 624 tones) and the Hann-windowed Doppler DFT are
correlated, so the intervals of the false-alarm rates are narrower than the true sampling
uncertainty; the seed-to-seed spread of the per-run rates shows the real one.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pandas as pd

from ...metrics.run_metrics import Gates, on_target
from ...metrics.stats import wilson_interval
from ...phy import cfar as cf
from ...phy.cfar_theory import alpha_ca_gamma, alpha_os_gamma, pfa_os_gamma
from ...phy.pipeline import SensingPipeline
from ...plugins import FamilyResult, RunData, metric_family, pooled_family

EDGES_DB = SensingPipeline.MARGIN_EDGES_DB
STEP_DB = float(EDGES_DB[1] - EDGES_DB[0])
NOMINAL_PFAS = {"em2": 1e-2, "em3": 1e-3, "em4": 1e-4}  # the paper's ROC markers / table columns


# -- histogram arithmetic ----------------------------------------------------------------------

def margin_counts(margins: pd.DataFrame) -> np.ndarray:
    """Margin-histogram counts per bin ``[len(EDGES_DB) - 1]`` summed over pairs."""
    counts = np.zeros(len(EDGES_DB) - 1, np.int64)
    if len(margins):
        idx = np.rint((margins.margin_lo_db.to_numpy(float) - EDGES_DB[0]) / STEP_DB).astype(np.int64)
        np.add.at(counts, idx, margins["count"].to_numpy(np.int64))
    return counts


def edge_index(threshold_db: float) -> int:
    """Index of the histogram edge nearest to ``threshold_db`` (clipped to the edges)."""
    return int(np.clip(np.rint((threshold_db - EDGES_DB[0]) / STEP_DB), 0, len(EDGES_DB) - 1))


def tail_counts(counts: np.ndarray) -> np.ndarray:
    """``tail[i]`` = number of cells with raw margin >= ``EDGES_DB[i]``: int [len(EDGES_DB)]."""
    return np.concatenate([np.cumsum(counts[::-1])[::-1], [0]]).astype(np.int64)


def learned_edge_index(counts: np.ndarray, pfa: float) -> int:
    """Smallest edge whose exceedance count is at most ``pfa`` times the cells (the rule of
    :func:`isac_cli.phy.pipeline.calibration_offset_db`)."""
    tail = tail_counts(counts)
    return int(np.argmax(tail <= pfa * counts.sum()))


def rate(k: int, n: int) -> dict[str, float]:
    """Proportion ``k/n`` with its 95 % Wilson score interval."""
    if n <= 0:
        return {"p": float("nan"), "lo": float("nan"), "hi": float("nan")}
    lo, hi = wilson_interval(int(k), int(n))
    return {"p": float(k) / n, "lo": lo, "hi": hi}


# -- detector and thresholds of a run ----------------------------------------------------------

def detector_of(cfg) -> cf.CfarDetector:
    """The CFAR detector of a run configuration (``sensing.cfar``)."""
    c = cfg.sensing.cfar
    w = cf.CfarWindow(c.guard_cells[0], c.guard_cells[1], c.training_cells[0], c.training_cells[1])
    return cf.make_detector(c.kind, w, c.percentile)


def num_looks(cfg, pair: int = 0) -> int:
    """Looks ``L`` of a map cell: receive elements times the UE's transmit ports (eq. nc_combine)."""
    a = cfg.gnb.array
    return int(a.num_rows * a.num_cols * cfg.ues[pair].num_tx_ports)


@lru_cache(maxsize=64)
def _alpha_gamma(kind: str, pfa: float, n: int, k: int, looks: int) -> float:
    if kind == "os":
        return alpha_os_gamma(pfa, n, k, looks)
    if kind == "ca":
        return alpha_ca_gamma(pfa, n, looks)
    return float("nan")  # no Gamma(L) form implemented for GO


def alpha_gamma_exact(cfg, pfa: float | None = None) -> float:
    """Multiplier attaining ``pfa`` (default ``sensing.cfar.pfa``) on i.i.d. ``Gamma(L)`` cells."""
    det = detector_of(cfg)
    pfa = cfg.sensing.cfar.pfa if pfa is None else pfa
    k = cf.os_rank(det.window, det.percentile)
    return _alpha_gamma(det.kind, float(pfa), det.window.num_ref, k, num_looks(cfg))


def thresholds_db(cfg) -> dict[str, float]:
    """Raw-margin thresholds [dB] of the characterization: empirical (alpha = 1, the tracking
    operating point), closed_form (single-look alpha for the nominal pfa), calibrated (closed
    form plus ``offset_db``), gamma_exact (exact alpha for ``Gamma(L)`` cells)."""
    c = cfg.sensing.cfar
    det = detector_of(cfg)
    a_cf = det.alpha_closed_form(c.pfa)
    return {"empirical": 10 * np.log10(det.scale_factor("empirical", c.pfa, 0.0)),
            "closed_form": 10 * np.log10(a_cf),
            "calibrated": 10 * np.log10(a_cf) + c.offset_db,
            "gamma_exact": 10 * np.log10(alpha_gamma_exact(cfg))}


def calibration_role(run: RunData) -> str:
    """``learn`` when the run's seed is in ``sensing.cfar.calibration_seeds``, else ``heldout``."""
    return "learn" if int(run.record["seed"]) in run.config.sensing.cfar.calibration_seeds else "heldout"


# -- detector_pfa ------------------------------------------------------------------------------

@metric_family("detector_pfa", reads=("margins", "cpi"))
def detector_pfa_family(run: RunData) -> FamilyResult:
    """Realized P_FA of a target-absent run at the empirical, closed-form, calibrated and exact
    Gamma(L) thresholds (App. Detector characterization, "Realized false-alarm rate")."""
    cfg, res = run.config, FamilyResult()
    if cfg.targets:
        return res  # false alarms are measured on target-absent runs only
    counts = margin_counts(run.table("margins"))
    n = int(counts.sum())
    if n == 0:
        return res
    role = calibration_role(run)
    thr = thresholds_db(cfg)
    tail = tail_counts(counts)
    c = cfg.sensing.cfar
    det = detector_of(cfg)
    k_os = cf.os_rank(det.window, det.percentile)
    hits = {name: int(tail[edge_index(t)]) for name, t in thr.items() if np.isfinite(t)}
    hits["cal_below"] = int(tail[max(edge_index(thr["calibrated"]) - 1, 0)])  # one edge below
    cpi = run.table("cpi")
    hits["configured"] = int(cpi.num_cfar_cells.fillna(0).sum())  # exact decisions at the run's alpha
    m = {f"{role}_runs": 1.0, f"{role}_cells": float(n)}
    for name, k in hits.items():
        r = rate(k, n)
        m.update({f"{role}_fa_{name}": float(k), f"{role}_pfa_{name}": r["p"],
                  f"{role}_pfa_{name}_lo": r["lo"], f"{role}_pfa_{name}_hi": r["hi"]})
    m.update({f"threshold_{name}_db": float(t) for name, t in thr.items()})
    m["configured_threshold_db"] = float(10 * np.log10(det.scale_factor(c.threshold_mode, c.pfa, c.offset_db)))
    m["offset_db"] = float(c.offset_db)
    m["gamma_exact_offset_db"] = float(thr["gamma_exact"] - thr["closed_form"])
    m["run_learned_offset_db"] = float(EDGES_DB[learned_edge_index(counts, c.pfa)] - thr["closed_form"])
    m["looks"] = float(num_looks(cfg))
    m["pfa_nominal"] = float(c.pfa)
    if det.kind == "os":
        n_ref, L = det.window.num_ref, num_looks(cfg)
        for name in ("empirical", "closed_form", "calibrated"):
            m[f"theory_gamma_pfa_{name}"] = pfa_os_gamma(10 ** (thr[name] / 10), n_ref, k_os, L)
            m[f"theory_single_look_pfa_{name}"] = cf.pfa_os(10 ** (thr[name] / 10), n_ref, k_os)
    res.add(m)
    return res


@pooled_family("detector_pfa")
def detector_pfa_pooled(runs: list[RunData]) -> FamilyResult:
    """Pooled learning/held-out result: the offset learned on the pooled learning histogram, the
    held-out P_FA at each threshold (Wilson), and whether the manifests' offset is the learned one."""
    res = FamilyResult()
    absent = [r for r in runs if not r.config.targets and r.has("margins")]
    if not absent:
        return res
    cfg = absent[0].config
    thr = thresholds_db(cfg)
    pfa = cfg.sensing.cfar.pfa
    sets = {role: [r for r in absent if calibration_role(r) == role] for role in ("learn", "heldout")}
    counts = {role: sum((margin_counts(r.table("margins")) for r in rs), np.zeros(len(EDGES_DB) - 1, np.int64))
              for role, rs in sets.items()}
    m: dict[str, float] = {}
    if counts["learn"].sum():
        i = learned_edge_index(counts["learn"], pfa)
        m["learned_offset_db"] = float(EDGES_DB[i] - thr["closed_form"])
        m["learned_threshold_db"] = float(EDGES_DB[i])
        m["manifest_offset_db"] = float(cfg.sensing.cfar.offset_db)
        m["offset_matches_manifest"] = float(edge_index(thr["calibrated"]) == i)
        thr = {**thr, "learned": float(EDGES_DB[i])}
    for role, cnt in counts.items():
        n = int(cnt.sum())
        m[f"{role}_runs"] = float(len(sets[role]))
        m[f"{role}_cells"] = float(n)
        if not n:
            continue
        tail = tail_counts(cnt)
        for name, t in thr.items():
            if np.isfinite(t):
                r = rate(int(tail[edge_index(t)]), n)
                m.update({f"{role}_pfa_{name}": r["p"], f"{role}_pfa_{name}_lo": r["lo"],
                          f"{role}_pfa_{name}_hi": r["hi"]})
    res.add(m)
    return res


# -- detector_pd -------------------------------------------------------------------------------

def detection_table(truth: pd.DataFrame, det: pd.DataFrame, gates: Gates) -> pd.DataFrame:
    """One row per observable (CPI, pair, target): truth excess range / range rate, whether a
    reported detection lies on target, and the largest SNR among the on-target detections."""
    obs = truth[truth.observable][["cpi", "pair", "target", "excess_range_m", "range_rate_mps", "y_m"]]
    d = det[["cpi", "pair", "excess_range_m", "range_rate_mps", "snr_db"]].merge(
        obs, on=["cpi", "pair"], suffixes=("", "_true"))
    d = d[on_target(d.excess_range_m, d.range_rate_mps, d.excess_range_m_true, d.range_rate_mps_true, gates)]
    best = d.groupby(["cpi", "pair", "target"], as_index=False).snr_db.max().rename(columns={"snr_db": "echo_snr_db"})
    out = obs.merge(best, on=["cpi", "pair", "target"], how="left")
    out["detected"] = out.echo_snr_db.notna()
    return out.sort_values(["target", "pair", "cpi"], kind="stable").reset_index(drop=True)


def pd_metrics(t: pd.DataFrame, range_cell_m: float) -> dict[str, float]:
    """P_D (Wilson), echo-cell SNR and near/far excess-range bins of a :func:`detection_table`.

    Range bins are ``[b, b+1) * range_cell_m`` of the true excess range; "near" is the lowest
    occupied bin, "far" the highest.
    """
    n, k = len(t), int(t.detected.sum())
    r = rate(k, n)
    out = {"observable_cpi": float(n), "detected_cpi": float(k), "pd": r["p"], "pd_lo": r["lo"], "pd_hi": r["hi"]}
    snr = t.echo_snr_db[t.detected]
    out["echo_snr_db"] = float(snr.median()) if len(snr) else float("nan")
    out["echo_snr_n"] = float(len(snr))
    if n:
        b = np.floor(t.excess_range_m.to_numpy() / range_cell_m).astype(int)
        for name, bb in (("near", b.min()), ("far", b.max())):
            sel = b == bb
            out[f"range_{name}_cpi"] = float(sel.sum())
            out[f"range_{name}_detected"] = float(t.detected.to_numpy()[sel].sum())
            out[f"pd_range_{name}"] = float(t.detected.to_numpy()[sel].mean())
            out[f"range_{name}_lo_m"] = float(bb * range_cell_m)
            out[f"range_{name}_hi_m"] = float((bb + 1) * range_cell_m)
    return out


def rendered_rcs_dbsm(emulator, target: int = 0, pair: int = 0, times_s: np.ndarray | None = None) -> float:
    """Mean bistatic RCS [dBsm] of the echo the emulator renders, from its echo taps: the linear
    mean over the visible samples of :meth:`~isac_cli.channel.emulator.ChannelEmulator.echo_rcs_dbsm`
    (every SRS occasion of the run by default; App. Detector characterization, "Detection
    probability versus echo SNR")."""
    em = emulator
    if times_s is None:
        times_s = np.concatenate([em.occasion_times(c) for c in range(em.num_cpi)])
    rcs = em.echo_rcs_dbsm(target, pair, times_s)
    rcs = rcs[np.isfinite(rcs)]
    return float(10 * np.log10(np.mean(10 ** (rcs / 10)))) if len(rcs) else float("nan")


def echo_scale_for_rcs(emulator, requested_dbsm: float, target: int = 0, pair: int = 0) -> float:
    """Amplitude factor ``g`` that moves the rendered echo's mean bistatic RCS onto
    ``requested_dbsm``: the echo power scales by ``g^2``, i.e. the RCS by ``g^2``."""
    return float(10 ** ((requested_dbsm - rendered_rcs_dbsm(emulator, target, pair)) / 20))


def truth_rendered_rcs_dbsm(truth: pd.DataFrame) -> float:
    """The run's mean rendered bistatic RCS [dBsm] from the truth stage's per-CPI means and
    sample counts (``rendered_rcs_dbsm``, ``rendered_rcs_samples``): the linear mean over every
    visible sample of the run, as :func:`rendered_rcs_dbsm` computes it from the emulator."""
    n = truth.rendered_rcs_samples.to_numpy(float)
    lin = np.where(n > 0, 10 ** (truth.rendered_rcs_dbsm.to_numpy(float) / 10), 0.0)
    return float(10 * np.log10(np.sum(lin * n) / np.sum(n))) if np.sum(n) > 0 else float("nan")


def _speed_mps(tcfg) -> float:
    return float(getattr(tcfg.trajectory, "speed_mps", float("nan")))


@metric_family("detector_pd", reads=("truth", "detections"))
def detector_pd_family(run: RunData) -> FamilyResult:
    """P_D over observable CPIs from the reported detections (Wilson), echo-cell SNR, near/far
    range bins and the rendered mean bistatic RCS (App. Detector characterization)."""
    truth, det = run.table("truth"), run.table("detections")
    cfg, res = run.config, FamilyResult()
    if not len(truth):
        return res
    gates = cfg.gates
    cell_m = cfg.numerology().range_resolution_m
    t = detection_table(truth, det, gates)
    names = [tc.name for tc in cfg.targets]
    common = {"clutter_rank": float(cfg.sensing.clutter_rank), "range_cell_m": float(cell_m)}
    for (pair, target), g in t.groupby(["pair", "target"], sort=True):
        i = names.index(target)
        tt = truth[(truth.pair == pair) & (truth.target == target)]
        m = pd_metrics(g, cell_m)
        m.update(common, rcs_dbsm=float(tt.rcs_dbsm.iloc[0]), rendered_rcs_dbsm=truth_rendered_rcs_dbsm(tt),
                 speed_mps=_speed_mps(cfg.targets[i]))
        res.add(m, int(pair), target)
    m = pd_metrics(t, cell_m)
    m.update(common)
    cpi = run.table("cpi") if run.has("cpi") else pd.DataFrame()
    if has_candidates(cpi):
        # echo-cell SNR from the exported candidates: defined even where no detection is reported
        roc = roc_table(truth, cpi, cfg)
        snr = roc.onsnr_db.to_numpy()
        m["cell_snr_db"] = float(np.median(snr)) if np.mean(np.isfinite(snr)) > 0.5 else float("nan")
        m["cell_snr_unlisted_cpi"] = float(np.sum(~np.isfinite(snr)))  # no on-target cell among the top N
        res.tables["cell_snr"] = roc
    if len(cfg.targets) == 1:
        m.update(rcs_dbsm=float(truth.rcs_dbsm.iloc[0]), speed_mps=_speed_mps(cfg.targets[0]),
                 rendered_rcs_dbsm=float(np.mean([r["value"] for r in res.rows if r["metric"] == "rendered_rcs_dbsm"])))
    res.add(m)
    res.tables["pd_cpi"] = t
    return res


# -- cfar_compare ------------------------------------------------------------------------------

CANDIDATE_COLUMNS = {"cand_range_bin": ("range_bin", np.int64), "cand_doppler_bin": ("doppler_bin", np.int64),
                     "cand_margin_db": ("margin_db", np.float64), "cand_snr_db": ("snr_db", np.float64)}


def has_candidates(cpi: pd.DataFrame) -> bool:
    """Whether a run exported raw-margin candidates (``sensing.export_candidates``)."""
    return "cand_margin_db" in cpi and any(isinstance(v, (list, np.ndarray)) and len(v) for v in cpi.cand_margin_db)


def candidate_frame(cpi: pd.DataFrame) -> pd.DataFrame:
    """The exported top-N raw-margin cells (``sensing.export_candidates``) as a long table:
    cpi, pair, range_bin, doppler_bin, margin_db, snr_db, plus ``censor_db`` = the smallest
    exported margin of that (cpi, pair) (every cell not listed lies below it)."""
    cols = ["cpi", "pair"] + [n for n, _ in CANDIDATE_COLUMNS.values()] + ["censor_db"]
    if "cand_margin_db" not in cpi:
        return pd.DataFrame(columns=cols)
    c = cpi[[isinstance(v, (list, np.ndarray)) and len(v) > 0 for v in cpi.cand_margin_db]]
    if not len(c):
        return pd.DataFrame(columns=cols)
    lens = np.array([len(v) for v in c.cand_margin_db], int)
    out = {"cpi": np.repeat(c.cpi.to_numpy(), lens), "pair": np.repeat(c.pair.to_numpy(), lens)}
    for col, (name, dt) in CANDIDATE_COLUMNS.items():
        if col in c:
            out[name] = np.concatenate([np.asarray(v, dt) for v in c[col]])
    out["censor_db"] = np.repeat([np.min(v) for v in c.cand_margin_db], lens)
    return pd.DataFrame(out)


def roc_table(truth: pd.DataFrame, cpi: pd.DataFrame, cfg) -> pd.DataFrame:
    """One row per observable (CPI, pair, target): ``onmax_db``, the largest raw margin of an
    exported cell on target (``-inf`` when none is listed), ``onsnr_db``, the largest SNR among
    them (the echo-cell SNR, independent of NMS and of any threshold), and ``censor_db``. At a
    threshold ``t`` the CPI is detected iff ``onmax_db >= t``; it is *censored* (undecidable)
    iff no on-target cell is listed and ``t <= censor_db``."""
    gates = cfg.gates
    num = cfg.numerology()
    nd = cfg.sensing.num_doppler_bins
    obs = truth[truth.observable][["cpi", "pair", "target", "excess_range_m", "range_rate_mps"]]
    c = candidate_frame(cpi)
    d = c.merge(obs, on=["cpi", "pair"])
    on = on_target(d.range_bin * num.range_bin_m, (d.doppler_bin - nd // 2) * num.doppler_bin_mps,
                    d.excess_range_m, d.range_rate_mps, gates)
    best = d[on].groupby(["cpi", "pair", "target"], as_index=False).agg(onmax_db=("margin_db", "max"),
                                                                        onsnr_db=("snr_db", "max"))
    cens = c.groupby(["cpi", "pair"], as_index=False).censor_db.first()
    out = obs.merge(best, on=["cpi", "pair", "target"], how="left").merge(cens, on=["cpi", "pair"], how="left")
    out["onmax_db"] = out.onmax_db.fillna(-np.inf)
    out["onsnr_db"] = out.onsnr_db.fillna(-np.inf)
    out["censor_db"] = out.censor_db.fillna(np.inf)  # no candidates exported: every threshold undecidable
    return out.sort_values(["target", "pair", "cpi"], kind="stable").reset_index(drop=True)


def pd_at_edges(roc: pd.DataFrame, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(detected count, censored count) at the histogram edges ``EDGES_DB[idx]``, one vectorised
    pass over the sorted on-target maxima."""
    e = EDGES_DB[np.asarray(idx)]
    on = np.sort(roc.onmax_db.to_numpy())
    det = len(on) - np.searchsorted(on, e, side="left")  # onmax >= e
    miss = roc.censor_db.to_numpy()[~np.isfinite(roc.onmax_db.to_numpy())]
    miss = np.sort(miss)
    cens = len(miss) - np.searchsorted(miss, e, side="left")  # censor >= e: undecided
    return det.astype(np.int64), cens.astype(np.int64)

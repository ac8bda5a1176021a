"""All metrics of one run from its truth, detections and tracks tables.

Conventions (stated once, used everywhere):

* Measurement metrics are computed per (pair, target); tracking metrics per target (a track
  fuses every pair). Pooled rows (pair -1, target "*") are computed from the pooled samples,
  not averaged from the per-pair rows (see :mod:`isac_cli.metrics.families`). Observable CPIs: the echo exists
  (no occlusion) and the bistatic angle is below the blind-zone limit of the manifest
  (``blind_zone_bistatic_angle_deg``, 150 deg by default: the near-baseline blind zone).
* Measurement accuracy: the strongest detection (rank 0) of each observable CPI against the
  truth at the CPI centre. Range-rate sign agreement counts CPIs whose true range rate exceeds
  one Doppler bin (``lambda / (N_doppler T_SRS)``, 0.07 m/s) in magnitude.
* Two denominators for the single-detection rate: ``single_det_pct`` over the observable CPIs
  and ``single_det_all_pct`` over every blind-zone-excluded CPI of the transit (the paper's
  table row; in the canyon the occluded CPIs carry noise or reflection peaks). Continuity is
  over observable CPIs (paper eq. continuity); ``continuity_all_pct`` over the whole transit.
* A detection is *on target* when it lies within ``on_target_range_cells`` range resolution
  cells ``c / B_SRS`` (2 x 8.0 m) in excess range and ``on_target_rate_cells`` range-rate
  cells ``lambda / T_CPI`` (4 x 0.14 m/s) of the target's truth, all from the radio
  configuration (:class:`Gates`). A
  track state is *associated* with the target at a CPI when it is confirmed and was updated in
  that CPI by an on-target detection; the coasted variant adds the coasted states (coast limit
  or coast-bridging) of a track whose latest update was on target. The target is matched at a
  CPI when some state is associated; the one closest to the truth is scored (union of
  fragments). Association is decided in measurement space, so a biased tracker (a wrong
  height prior) is scored on its error, not dropped by a position gate.
* OSPA and GOSPA use the ground-plane positions of measured states against the observable
  targets, both as the RMS over CPIs (``sqrt(mean d^2)``, so the two are comparable);
  ``ospa_mean_m`` is the plain mean over CPIs. GOSPA's decomposition is ``sqrt(mean term)``
  so that ``GOSPA^2 = loc^2 + missed^2 + false^2``.
"""

from __future__ import annotations

import bisect

import numpy as np
import pandas as pd

from ..config.run import Gates  # noqa: F401  (the metrics' gates, derived from the configuration)
from .multitarget import gospa_per_cpi, ospa
from .stats import chi2_verdict


def _pearson(a, b) -> float:
    a, b = np.asarray(a, float) - np.mean(a), np.asarray(b, float) - np.mean(b)
    den = np.sqrt(np.sum(a * a) * np.sum(b * b))
    return float(np.sum(a * b) / den) if den > 0 else float("nan")


def _rmse(e) -> float:
    e = np.asarray(e, float)
    return float(np.sqrt(np.mean(e**2))) if len(e) else float("nan")


def measurement_metrics(truth: pd.DataFrame, det: pd.DataFrame, gates: Gates = Gates(), pair: int = 0,
                        target: str | None = None) -> tuple[dict, pd.DataFrame]:
    """Measurement accuracy and detection statistics of one (pair, target).

    The scored detection of a CPI is the strongest (rank 0) when the run has one target; with
    several, the detection nearest this target (largest of |excess-range error| and |range-rate
    error| in units of the on-target window), since the strongest may be another target's.
    """
    target = truth.target.iloc[0] if target is None else target
    t0 = truth[(truth.pair == pair) & (truth.target == target)]
    det = det[det.pair == pair]
    obs = t0[t0.observable]
    if truth.target.nunique() > 1 and len(det):
        j = obs[["cpi", "excess_range_m", "range_rate_mps"]].merge(det, on="cpi", suffixes=("_t", ""))
        score = np.maximum((j.excess_range_m - j.excess_range_m_t).abs() / gates.on_target_range_m,
                           (j.range_rate_mps - j.range_rate_mps_t).abs() / gates.on_target_rate_mps)
        d0 = j.loc[score.groupby(j.cpi).idxmin().to_numpy(), list(det.columns)] if len(j) else det.iloc[:0]
    else:
        d0 = det[det["rank"] == 0]
    m = obs.merge(d0, on="cpi", suffixes=("_true", ""))
    e_r = m.excess_range_m - m.excess_range_m_true
    e_v = m.range_rate_mps - m.range_rate_mps_true
    e_a = m.azimuth_deg - m.azimuth_deg_true
    sig = m.range_rate_mps_true.abs() > gates.sign_min_rate_mps
    per_cpi = det.groupby("cpi").size()
    n_det = per_cpi.reindex(obs.cpi, fill_value=0)
    non_blind = t0[~t0.blind_zone] if "blind_zone" in t0 else t0[~(t0.visible & ~t0.observable)]
    n_all = per_cpi.reindex(non_blind.cpi, fill_value=0)
    out = {
        "num_cpi": float(len(t0)), "observable_cpi": float(len(obs)),
        "los_pct": 100.0 * float(t0.visible[non_blind.index].mean()) if len(non_blind) else float("nan"),
        "range_rmse_m": _rmse(e_r), "range_bias_m": float(e_r.mean()) if len(m) else float("nan"),
        "range_rate_rmse_mps": _rmse(e_v), "azimuth_rmse_deg": _rmse(e_a),
        "azimuth_bias_deg": float(e_a.mean()) if len(m) else float("nan"),
        "azimuth_excess_kurtosis": excess_kurtosis(e_a.to_numpy(float)),
        "sign_agree_pct": 100.0 * float((np.sign(m.range_rate_mps[sig]) == np.sign(m.range_rate_mps_true[sig])).mean())
        if sig.any() else float("nan"),
        "cfar_margin_db": float(m.cfar_margin_db.median()) if len(m) else float("nan"),
        "snr_db": float(m.snr_db.median()) if len(m) else float("nan"),
        "coverage_pct": 100.0 * len(m) / len(obs) if len(obs) else float("nan"),
        "single_det_pct": 100.0 * float((n_det == 1).mean()) if len(obs) else float("nan"),
        "single_det_all_pct": 100.0 * float((n_all == 1).mean()) if len(non_blind) else float("nan"),
        "detections_per_cpi": float(len(det) / max(len(t0), 1)),
    }
    det_t = np.sort(m.t_s.to_numpy())
    gaps = np.diff(det_t)
    out["det_gap_median_s"] = float(np.median(gaps)) if len(gaps) else float("nan")
    out["det_gap_max_s"] = float(np.max(gaps)) if len(gaps) else float("nan")
    errs = pd.DataFrame({"cpi": m.cpi, "pair": pair, "target": target, "y_m": m.y_m, "bistatic_angle_deg": m.bistatic_angle_deg,
                         "range_err_m": e_r, "range_rate_err_mps": e_v, "azimuth_err_deg": e_a,
                         "excess_range_m": m.excess_range_m, "excess_range_true_m": m.excess_range_m_true,
                         "range_rate_mps": m.range_rate_mps, "range_rate_true_mps": m.range_rate_mps_true,
                         "azimuth_deg": m.azimuth_deg, "azimuth_true_deg": m.azimuth_deg_true})
    out.update(angle_dependence(errs))
    return out, errs


def angle_dependence(errs: pd.DataFrame) -> dict:
    """|error| vs bistatic angle: lowest-tercile (endfire ends) over highest-tercile (broadside)
    mean ratio, and the Pearson correlation of |error| with beta."""
    out = {}
    if len(errs) < 6:
        return out
    b = errs.bistatic_angle_deg.to_numpy()
    lo, hi = np.quantile(b, [1 / 3, 2 / 3])
    for col, name in (("range_err_m", "range"), ("range_rate_err_mps", "range_rate"), ("azimuth_err_deg", "azimuth")):
        a = errs[col].abs().to_numpy()
        den = a[b >= hi].mean()
        out[f"{name}_endfire_broadside_ratio"] = float(a[b <= lo].mean() / den) if den > 0 else float("nan")
        out[f"{name}_beta_corr"] = _pearson(b, a)
    return out


def group_bounds(key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(starts, ends)`` of each run of equal values of a sorted key [row] (the groups a
    ``groupby`` of a sorted column forms, in row order, without a frame per group)."""
    key = np.asarray(key)
    if not len(key):
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
    edges = np.flatnonzero(key[1:] != key[:-1]) + 1
    return np.r_[0, edges], np.r_[edges, len(key)]


def first_per_group(s: pd.DataFrame, key: str) -> pd.DataFrame:
    """``s.groupby(key, as_index=False).first()`` for ``s`` sorted by ``key`` (the key, then the
    other columns; per column the group's first non-null value), from the groups' first rows:
    a pandas group-by costs ~2 ms on these tables. A float column whose first value in some
    group is NaN takes pandas' per-column answer; any other null there, the whole group-by."""
    starts = group_bounds(s[key].to_numpy())[0]
    cols = [key] + [c for c in s.columns if c != key]
    out = s[cols].iloc[starts].reset_index(drop=True)
    if len(starts) == len(s):  # one row per group: its values are the first non-null or null
        return out
    for c in cols[1:]:
        if not out[c].isna().to_numpy().any():
            continue
        if out[c].dtype.kind != "f":
            return s.groupby(key, as_index=False).first()
        out[c] = s.groupby(key, sort=True)[c].first().to_numpy()
    return out


def target_observable(truth_t: pd.DataFrame) -> pd.DataFrame:
    """One row per CPI of one target: position, velocity, observable in any pair."""
    s = truth_t.sort_values(["cpi", "pair"])
    first = first_per_group(s[["cpi", "t_s", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps"]], "cpi")
    starts = group_bounds(s.cpi.to_numpy())[0]
    first["observable"] = np.logical_or.reduceat(s.observable.to_numpy(bool), starts) if len(starts) else \
        np.zeros(0, bool)
    return first


def on_target_states(truth_t: pd.DataFrame, det: pd.DataFrame, tracks: pd.DataFrame, coasted: bool,
                     gates: Gates = Gates()) -> pd.DataFrame:
    """Track rows associated with one target (see module docstring), with the truth joined.

    truth_t : the target's truth rows of every pair (detections are checked against their pair).
    """
    if not len(tracks):
        return tracks.assign(on=[])
    t, measured = _track_verdicts(truth_t, det, tracks, gates)
    return _states_on_target(t, measured, coasted, target_observable(truth_t))


def on_target(range_m, rate_mps, true_range_m, true_rate_mps, gates: Gates) -> np.ndarray:
    """Whether detections lie in the on-target window of their truth: |excess-range error| <=
    ``gates.on_target_range_m`` and |range-rate error| <= ``gates.on_target_rate_mps`` (bool array)."""
    return (np.abs(np.asarray(range_m) - np.asarray(true_range_m)) <= gates.on_target_range_m) & \
        (np.abs(np.asarray(rate_mps) - np.asarray(true_rate_mps)) <= gates.on_target_rate_mps)


def _row_of(*cols) -> dict:
    """``{key tuple: row}`` of key columns whose rows have unique keys (callers check)."""
    return {k: i for i, k in enumerate(zip(*(np.asarray(c).tolist() for c in cols)))}


def _track_verdicts(truth_t: pd.DataFrame, det: pd.DataFrame, tracks: pd.DataFrame, gates: Gates):
    """``(t, measured)``: the track rows (fresh index) with ``rank`` (of the detection that updated
    them; float with NaN when some row has none, as a left join gives) and ``on`` (updated in their
    CPI by a detection on the target), and the mask of measured updates [row]; shared by both
    variants of :func:`on_target_states`. Keys (cpi, pair) of the truth and (cpi, pair, rank) of
    the detections are unique by construction; joined on numpy columns (a pandas merge here cost
    ~3 ms per call on tables of ~100 rows)."""
    truth_row = _row_of(truth_t.cpi, truth_t.pair)
    if len(truth_row) != len(truth_t):
        raise ValueError("truth of one target: several rows share a (cpi, pair)")
    dc, dp, dr = (det[c].to_numpy() for c in ("cpi", "pair", "rank"))
    ti = np.array([truth_row.get(k, -1) for k in zip(dc.tolist(), dp.tolist())], dtype=np.intp)
    has = ti >= 0  # a detection without truth at its (cpi, pair) is no verdict (inner join)
    on_d = on_target(det.excess_range_m.to_numpy()[has], det.range_rate_mps.to_numpy()[has],
                     truth_t.excess_range_m.to_numpy()[ti[has]], truth_t.range_rate_mps.to_numpy()[ti[has]], gates)
    rank_d = dr[has]
    det_row = _row_of(dc[has], dp[has], rank_d)
    if len(det_row) != len(rank_d):
        raise ValueError("detections: several rows share a (cpi, pair, rank)")
    key = zip(tracks.cpi.to_numpy().tolist(), tracks.pair.to_numpy().tolist(), tracks.detection.to_numpy().tolist())
    mi = np.array([det_row.get(k, -1) for k in key], dtype=np.intp)
    hit = mi >= 0
    rank = rank_d[mi] if hit.all() else np.where(hit, rank_d[mi].astype(float) if len(rank_d) else np.nan, np.nan)
    measured = ((tracks.status.to_numpy() == "confirmed") & (tracks.detection.to_numpy() >= 0)
                & ~tracks.bridged.to_numpy(bool))
    on = np.where(hit, on_d[mi] if len(on_d) else False, False) & measured
    return tracks.reset_index(drop=True).assign(rank=rank, on=on), measured


def _states_on_target(t: pd.DataFrame, measured: np.ndarray, coasted: bool, tob: pd.DataFrame) -> pd.DataFrame:
    """The states of ``t`` associated with the target at its observable CPIs, the truth joined
    (``x_m_true`` ...), ``dx``/``dy``: rows in CPI order; within a CPI the measured states in the
    order of ``t``, then (coasted variant) the coasted ones in the order numpy's quicksort of
    their CPIs gives, as pandas' ``sort_values`` did (ties are not in table order)."""
    rows = np.flatnonzero(t.on.to_numpy())
    if coasted:
        # a coasted state inherits the verdict of its track's latest measured update before it
        track, cpi, on = t.track.to_numpy(), t.cpi.to_numpy(), t.on.to_numpy()
        last: dict = {}
        for i in np.flatnonzero(measured)[np.argsort(cpi[measured], kind="stable")].tolist():
            last.setdefault(int(track[i]), []).append((int(cpi[i]), bool(on[i])))
        co = np.flatnonzero(t.status.to_numpy() == "coasted")
        co = co[np.argsort(cpi[co], kind="quicksort")]  # the order pandas' sort_values gives
        keep = []
        for i in co.tolist():
            ups = last.get(int(track[i]), ())
            k = bisect.bisect_left(ups, (int(cpi[i]),)) - 1  # strictly before this CPI
            if k >= 0 and ups[k][1]:
                keep.append(i)
        rows = np.r_[rows, np.asarray(keep, dtype=np.intp)]
    obs = tob[tob.observable.to_numpy(bool)]
    obs_row = {c: i for i, c in enumerate(obs.cpi.to_numpy().tolist())}
    oi = np.array([obs_row.get(c, -1) for c in t.cpi.to_numpy()[rows].tolist()], dtype=np.intp)
    sel = np.argsort(oi, kind="stable")
    sel = sel[oi[sel] >= 0]  # inner join on cpi: CPI order, then the order of the states
    left = obs[["cpi", "x_m", "y_m", "vx_mps", "vy_mps"]].iloc[oi[sel]].reset_index(drop=True)
    left.columns = ["cpi", "x_m_true", "y_m_true", "vx_mps_true", "vy_mps_true"]
    right = t.iloc[rows[sel]].drop(columns=["cpi"]).reset_index(drop=True)
    if coasted:
        right["on"] = True
    j = pd.concat([left, right], axis=1)
    return j.assign(dx=j.x_m - j.x_m_true, dy=j.y_m - j.y_m_true)


def excess_kurtosis(x: np.ndarray, min_samples: int = 8) -> float:
    """Excess kurtosis ``m4 / m2^2 - 3`` of a sample (0 for a Gaussian, > 0 heavy-tailed; the
    moment estimator, no bias correction); NaN below ``min_samples`` samples or with no spread."""
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if len(x) < min_samples:
        return float("nan")
    d = x - x.mean()
    m2 = float(np.mean(d * d))
    return float(np.mean(d ** 4) / m2 ** 2 - 3.0) if m2 > 0 else float("nan")


def closest(states: pd.DataFrame) -> pd.DataFrame:
    """One row per CPI: the associated state closest to the truth."""
    if not len(states):
        return states.assign(d=[])
    s = states.assign(d=np.hypot(states.dx, states.dy)).sort_values(["cpi", "d", "track"], kind="stable")
    return first_per_group(s, "cpi")


def _measured(tracks: pd.DataFrame) -> pd.DataFrame:
    """Confirmed states updated by a detection in their CPI (not coasted, not bridged)."""
    if not len(tracks):
        return tracks
    return tracks[(tracks.status == "confirmed") & (tracks.detection >= 0) & ~tracks.bridged]


_SCORED_COLUMNS = ("cpi", "track", "on", "dx", "dy", "x_m_true", "y_m_true", "vx_mps", "vx_mps_true", "vy_mps",
                   "vy_mps_true", "cov")


def target_tracking_metrics(truth: pd.DataFrame, det: pd.DataFrame, tracks: pd.DataFrame, gates: Gates = Gates(),
                            target: str | None = None) -> tuple[dict, pd.DataFrame, pd.DataFrame]:
    """Position accuracy, continuity, identity and NEES of one target.

    Returns the scalars, the identity switches, and the scored states (one per matched CPI).
    """
    target = truth.target.iloc[0] if target is None else target
    tt = truth[truth.target == target]
    tob = target_observable(tt)
    n_obs = int(tob.observable.sum())
    non_blind = tt[~tt.blind_zone].cpi.nunique() if "blind_zone" in tt else len(tob)
    out: dict = {"observable_cpi": float(n_obs)}
    if len(tracks):  # both variants from one set of verdicts and one observability table
        t, measured = _track_verdicts(tt, det, tracks, gates)
        plain, with_coasted = (_states_on_target(t, measured, c, tob) for c in (False, True))
    else:  # no track at all: the scored-state columns, empty
        plain = with_coasted = pd.DataFrame({c: pd.Series(dtype=float) for c in _SCORED_COLUMNS})
    m = closest(plain)
    out["dx_rmse_m"], out["dy_rmse_m"] = _rmse(m.dx), _rmse(m.dy)
    out["continuity_pct"] = 100.0 * len(m) / n_obs if n_obs else float("nan")
    out["continuity_all_pct"] = 100.0 * len(m) / non_blind if non_blind else float("nan")
    mc = closest(with_coasted)
    out["continuity_coasted_pct"] = 100.0 * len(mc) / n_obs if n_obs else float("nan")
    out["target_track_ids"] = float(m.track.nunique()) if len(m) else 0.0
    ids = m.track.to_numpy()
    sw = np.flatnonzero(ids[1:] != ids[:-1]) + 1 if len(ids) > 1 else np.array([], int)
    out["id_switches"] = float(len(sw))
    switches = m.iloc[sw][["cpi", "x_m_true", "y_m_true", "track"]].rename(columns={"x_m_true": "x_m", "y_m_true": "y_m"})
    switches = switches.assign(target=target)
    if len(m):
        prim = m.track.value_counts().sort_index().idxmax()
        pm = m[m.track == prim]
        out["primary_rmse_m"] = _rmse(np.hypot(pm.dx, pm.dy))
        out["primary_share_pct"] = 100.0 * len(pm) / n_obs
        e = np.column_stack([m.dx, m.dy, m.vx_mps - m.vx_mps_true, m.vy_mps - m.vy_mps_true])
        nees = [ei @ np.linalg.solve(np.asarray(P).reshape(int(np.sqrt(len(P))), -1)[:4, :4], ei)
                for ei, P in zip(e, m["cov"])]
    else:
        out["primary_rmse_m"] = out["primary_share_pct"] = float("nan")
        nees = []
    out["nees"], out["nees_verdict"] = chi2_verdict(np.array(nees), 4)[:2]
    out["nees_n"] = float(len(nees))
    return out, switches, m.assign(target=target)


def _xy_by_cpi(rows: pd.DataFrame) -> dict[int, np.ndarray]:
    """``{cpi: positions [n, 2] (x_m, y_m)}`` in the rows' order within each CPI (a stable sort and
    one split: what ``groupby("cpi")`` gives, without a pandas frame per CPI)."""
    if not len(rows):
        return {}
    cpi = rows.cpi.to_numpy()
    order = np.argsort(cpi, kind="stable")
    c, xy = cpi[order], rows[["x_m", "y_m"]].to_numpy()[order]
    starts = group_bounds(c)[0]
    return {int(c[a]): v for a, v in zip(starts, np.split(xy, starts[1:]))}


def multitarget_metrics(truth: pd.DataFrame, tracks: pd.DataFrame, dim_z: int = 3, gates: Gates = Gates()) -> dict:
    """Run-level metrics over all targets: identifiers, OSPA / GOSPA, NIS."""
    meas = _measured(tracks)
    out = {"track_ids": float(meas.track.nunique()) if len(meas) else 0.0}
    truths = truth[truth.observable].drop_duplicates(["cpi", "target"])
    o, g = [], {"distance": [], "localisation": [], "missed": [], "false": []}
    c_m = gates.ospa_cutoff_m
    for tt, ee, gg in gospa_per_cpi(_xy_by_cpi(truths), _xy_by_cpi(meas), sorted(truth.cpi.unique()), c_m):
        o.append(ospa(ee, tt, c_m))
        for k in g:
            g[k].append(gg[k] ** 2 if k == "distance" else gg[k])
    o = np.asarray(o)
    out["ospa_m"] = float(np.sqrt(np.mean(o**2))) if len(o) else float("nan")
    out["ospa_mean_m"] = float(np.mean(o)) if len(o) else float("nan")
    for k, v in g.items():
        out["gospa_m" if k == "distance" else f"gospa_{k}_m"] = float(np.sqrt(np.mean(v))) if v else float("nan")
    nis = meas.nis.to_numpy() if len(meas) else np.array([])
    out["nis"], out["nis_verdict"] = chi2_verdict(nis, dim_z)[:2]
    out["nis_n"] = float(np.isfinite(nis).sum())
    out["nis_dof"] = float(dim_z)
    return out


def tracking_metrics(truth: pd.DataFrame, det: pd.DataFrame, tracks: pd.DataFrame, dim_z: int = 3,
                     gates: Gates = Gates(), target: str | None = None) -> tuple[dict, pd.DataFrame]:
    """One target's tracking metrics plus the run-level ones (single-target convenience)."""
    per, sw, _ = target_tracking_metrics(truth, det, tracks, gates, target)
    return {**per, **multitarget_metrics(truth, tracks, dim_z, gates)}, sw

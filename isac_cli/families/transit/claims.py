"""Claims of the transit campaigns (paper Secs. Detection and Tracking Performance, Filter
Consistency, Track fragmentation; App. Street-Canyon) and the ideal-vs-testbed table of their
quantities with the one-mechanism-at-a-time configurations beside them."""

from __future__ import annotations

import pandas as pd

from ...plugins import MacroFamily, claim, report_table
from ...report.claims import PROFILES, fmt, sd, value
from ...report.render import Context, Selector

THRESHOLDS = {
    "coverage_min_pct": 95.0,  # "a detection in every observable CPI"
    "sign_agree_min_pct": 90.0,  # range-rate sign agrees with truth (|v| > one Doppler bin)
    "endfire_ratio_min": 1.0,  # |error| at the endfire ends over broadside (terciles of beta)
    "hlow_dx_factor_min": 2.0,  # "degrades": h = 15 m at least doubles the Delta-x RMSE
    "sigold_rel_max": 0.10,  # "barely moves": within max(2 sd, 10 %) of the baseline
    "nis_max": 3.0,  # NIS below its expectation dim(z) = 3
    "nees_min": 10.0,  # NEES >> 4: at least 2.5 x its expectation dim(x) = 4
    "bridge_gain_min_pts": 5.0,  # "lifts continuity": >= 5 percentage points
    "bridge_ids_drop_max": 0.5,  # "but not identity": identifiers fall by < 0.5 per run
    "canyon_los_max_pct": 50.0,  # "blocks most of the transit"
    "canyon_single_ratio_max": 0.5,  # "collapses": at most half the flat-LOS single-detection rate ...
    "canyon_flat_single_min_pct": 50.0,  # ... which itself is mostly single-detection (there is a contrast)
}
T = THRESHOLDS


@claim("detection", "Detection in ~every observable CPI (Sec. Detection and Tracking Performance)",
       f"flat-LOS detection coverage >= {T['coverage_min_pct']:g} % of observable CPIs", ("CAMPflat",), order=10)
def _detection(F: Selector):
    cov = value(F.stat("coverage_pct"))
    return cov >= T["coverage_min_pct"], f"coverage {cov:.1f} %"


@claim("signatures", "Bistatic range-rate sign reversal and monotonic azimuth (Fig. track)",
       f"range-rate sign agreement >= {T['sign_agree_min_pct']:g} %, and the azimuth RMSE below the filter's "
       "sigma_theta (so the measured bearing follows the monotone true sweep; monotonicity itself is not a metric)",
       ("CAMPflat",), order=20)
def _signatures(F: Selector):
    sign, az = value(F.stat("sign_agree_pct")), value(F.stat("azimuth_rmse_deg"))
    sig = float(F.config("tracker.sigma_azimuth_deg"))
    return sign >= T["sign_agree_min_pct"] and az < sig, f"sign {sign:.1f} %, azimuth RMSE {az:.2f} deg (< {sig:g})"


@claim("endfire", "Errors grow toward endfire (Fig. err_angle: 1.34x range, 1.94x azimuth)",
       f"endfire/broadside mean |error| ratio > {T['endfire_ratio_min']:g} for range and azimuth", ("CAMPflat",), order=30)
def _endfire(F: Selector):
    r, a = value(F.stat("range_endfire_broadside_ratio")), value(F.stat("azimuth_endfire_broadside_ratio"))
    return r > T["endfire_ratio_min"] and a > T["endfire_ratio_min"], f"range {r:.2f}x, azimuth {a:.2f}x"


@claim("height_prior", "A wrong height prior degrades Delta-x (outward radial bias) while sigma_R = c/2B barely "
       "moves it (Table htgt_ablation)",
       f"Delta-x RMSE at h = 15 m >= {T['hlow_dx_factor_min']:g}x the baseline's, and at sigma_R = 4 m within "
       f"max(2 sd, {T['sigold_rel_max']:.0%}) of it (the outward sign is not scored: no Delta-x bias metric)",
       ("CAMPflat", "CAMPhlow", "CAMPsigold"), order=50)
def _height_prior(F: Selector, H: Selector, S: Selector):
    b, h, s = F.stat("dx_rmse_m"), value(H.stat("dx_rmse_m")), value(S.stat("dx_rmse_m"))
    bv = value(b)
    tol = max(2 * sd(b), T["sigold_rel_max"] * bv)
    ok = h >= T["hlow_dx_factor_min"] * bv and abs(s - bv) <= tol
    return ok, f"Delta-x {bv:.2f} m; h = 15 m {h:.2f} m ({h / bv:.1f}x); sigma_R = 4 m {s:.2f} m"


@claim("consistency", "NIS < 3 with NEES >> 4 (Sec. Filter Consistency)",
       f"pooled NIS < {T['nis_max']:g} and pooled NEES > {T['nees_min']:g}", ("CAMPflat",), order=60)
def _consistency(F: Selector):
    nis, nees = value(F.pooled("nis")[0]), value(F.pooled("nees")[0])
    return nis < T["nis_max"] and nees > T["nees_min"], f"NIS {nis:.2f}, NEES {nees:.2f}"


@claim("bridging", "Bridging lifts continuity but not identity (Sec. Track fragmentation; Future Work)",
       f"coast-bridged continuity >= baseline + {T['bridge_gain_min_pts']:g} points, and identifiers per run fall "
       f"by less than {T['bridge_ids_drop_max']:g}", ("CAMPflat", "CAMPflatBridge"), order=70)
def _bridging(F: Selector, B: Selector):
    c0, c1 = value(F.stat("continuity_pct")), value(B.stat("continuity_coasted_pct"))
    i0, i1 = value(F.stat("track_ids")), value(B.stat("track_ids"))
    ok = c1 - c0 >= T["bridge_gain_min_pts"] and i0 - i1 < T["bridge_ids_drop_max"]
    return ok, f"continuity {c0:.1f} -> {c1:.1f} %, identifiers {i0:.1f} -> {i1:.1f}"


@claim("canyon", "The canyon blocks most of the transit and the single-detection rate collapses (App. Street-Canyon)",
       f"canyon LOS visibility < {T['canyon_los_max_pct']:g} % and its single-detection rate (whole transit) at most "
       f"{T['canyon_single_ratio_max']:g}x the flat-LOS one, which is >= {T['canyon_flat_single_min_pct']:g} %",
       ("CAMPflat", "CAMPnlos"), order=80)
def _canyon(F: Selector, N: Selector):
    los, s_n, s_f = value(N.stat("los_pct")), value(N.stat("single_det_all_pct")), value(F.stat("single_det_all_pct"))
    ok = los < T["canyon_los_max_pct"] and s_n <= T["canyon_single_ratio_max"] * s_f \
        and s_f >= T["canyon_flat_single_min_pct"]
    return ok, f"LOS {los:.1f} %, single-detection {s_n:.1f} % (flat {s_f:.1f} %)"


# -- the ideal-vs-testbed table --------------------------------------------------------------------

#: (label, campaign, ideal configuration, metric, kind) -- kind "stat" (mean over seeds) or "pooled"
PROFILE_ROWS = [
    ("excess-range RMSE [m]", "flat_los", "baseline", "range_rmse_m", "stat"),
    ("excess-range bias [m]", "flat_los", "baseline", "range_bias_m", "stat"),
    ("range-rate RMSE [m/s]", "flat_los", "baseline", "range_rate_rmse_mps", "stat"),
    ("azimuth RMSE [deg]", "flat_los", "baseline", "azimuth_rmse_deg", "stat"),
    ("strongest-detection SNR [dB]", "flat_los", "baseline", "snr_db", "stat"),
    ("detection coverage [%]", "flat_los", "baseline", "coverage_pct", "stat"),
    ("single-detection CPIs [%]", "flat_los", "baseline", "single_det_all_pct", "stat"),
    ("detections per CPI", "flat_los", "baseline", "detections_per_cpi", "stat"),
    ("longest detection gap [s]", "flat_los", "baseline", "det_gap_max_s", "stat"),
    ("Delta-x RMSE [m]", "flat_los", "baseline", "dx_rmse_m", "stat"),
    ("Delta-y RMSE [m]", "flat_los", "baseline", "dy_rmse_m", "stat"),
    ("track continuity [%]", "flat_los", "baseline", "continuity_pct", "stat"),
    ("coast-bridged continuity [%]", "flat_los", "bridge", "continuity_coasted_pct", "stat"),
    ("identifiers per run", "flat_los", "baseline", "track_ids", "stat"),
    ("identifiers per run, bridged", "flat_los", "bridge", "track_ids", "stat"),
    ("identity switches per run", "flat_los", "baseline", "id_switches", "stat"),
    ("OSPA [m]", "flat_los", "baseline", "ospa_m", "stat"),
    ("GOSPA [m]", "flat_los", "baseline", "gospa_m", "stat"),
    ("GOSPA localisation / missed / false [m]", "flat_los", "baseline",
     ("gospa_localisation_m", "gospa_missed_m", "gospa_false_m"), "stat"),
    ("NIS (pooled)", "flat_los", "baseline", "nis", "pooled"),
    ("NEES (pooled)", "flat_los", "baseline", "nees", "pooled"),
    ("h = 15 m ablation Delta-x [m]", "flat_los", "hlow", "dx_rmse_m", "stat"),
    ("sigma_R = 4 m ablation Delta-x [m]", "flat_los", "sigold", "dx_rmse_m", "stat"),
    ("sub-bin excess-range RMSE [m]", "flat_los", "subbin", "range_rmse_m", "stat"),
    ("canyon: LOS visibility [%]", "nlos", "baseline", "los_pct", "stat"),
    ("canyon: detection coverage [%]", "nlos", "baseline", "coverage_pct", "stat"),
    ("canyon: excess-range RMSE [m]", "nlos", "baseline", "range_rmse_m", "stat"),
    ("canyon: single-detection CPIs [%]", "nlos", "baseline", "single_det_all_pct", "stat"),
    ("canyon: detections per CPI", "nlos", "baseline", "detections_per_cpi", "stat"),
    ("canyon: Delta-x / Delta-y RMSE [m]", "nlos", "baseline", ("dx_rmse_m", "dy_rmse_m"), "stat"),
    ("canyon: continuity [%]", "nlos", "baseline", "continuity_pct", "stat"),
    ("canyon: identifiers per run", "nlos", "baseline", "track_ids", "stat"),
]

#: one-mechanism configurations (campaigns/flat_los.yaml, nlos.yaml): column label -> configuration
MECHANISM_COLUMNS = {"bias only": "testbed_bias", "spread only": "testbed_spread", "jitter only": "testbed_jitter"}


@report_table("profiles")
def profile_table(tidy: pd.DataFrame, configs: dict) -> pd.DataFrame:
    """The flat-LOS / canyon quantities under the ideal and testbed profiles (mean ± sd over seeds;
    pooled rows: the sample-weighted mean), with the one-mechanism configurations beside them."""
    ctx = {p: Context(tidy, configs, p) for p in PROFILES}
    out = []
    for label, camp, conf, metric, kind in PROFILE_ROWS:
        fam = MacroFamily(f"_profile_{camp}_{conf}", camp, conf)
        metrics = metric if isinstance(metric, tuple) else (metric,)
        row = {"quantity": label}
        cols = {p: (ctx[p], fam) for p in PROFILES}
        for lab, mconf in MECHANISM_COLUMNS.items():
            cols[lab] = (ctx["ideal"], MacroFamily(f"_profile_{camp}_{mconf}", camp, mconf if conf == "baseline" else None))
        for col, (c, f) in cols.items():
            if f.configuration is None:
                row[col] = "—"
                continue
            s = Selector(c, f)
            if col in PROFILES and c.used[f.name][1] != col:
                row[col] = "not run"
                continue
            vals = [(s.pooled(m)[0] if kind == "pooled" else s.stat(m)) for m in metrics]
            row[col] = " / ".join(fmt(v, 3 if "mps" in m else 2) for v, m in zip(vals, metrics))
        out.append(row)
    return pd.DataFrame(out, columns=["quantity", *PROFILES, *MECHANISM_COLUMNS])

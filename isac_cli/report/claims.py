"""``isac claims``: the paper's qualitative claims, tested on the aggregated metrics under each profile.

Each :class:`Claim` names the macro families it reads (:mod:`isac_cli.report.macros`; under an
impairment profile a family reads its configuration's twin, :func:`~.macros.profile_twin`) and
one rule: a function of those families' :class:`~isac_cli.report.render.Selector` returning
``(holds, measured figures)``. Every threshold is a named constant of :data:`THRESHOLDS`,
written once here and never tuned per result. A claim is *not run* under a profile when one of
its families has no runs there (the campaign does not exist yet, or runs no configuration under
that profile).

The same module builds the ideal-vs-testbed table of the flat-LOS and canyon quantities
(:func:`profile_table`), with the one-mechanism-at-a-time configurations beside them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import pandas as pd

from .macros import macro_family
from .render import MISSING, Context, Selector

PROFILES = ("ideal", "testbed")
HOLDS, FAILS, NOT_RUN = "holds", "does not hold", "not run"

# The deflation-rank sweep under the testbed profile (campaigns/testbed_rank.yaml); the ideal
# profile's are CAMPpdOp / CAMPpdRankZero / CAMPpdRankTwo of campaigns/detector_pd.yaml.
macro_family("TBpdOp", "testbed_rank", "rcs_0", doc="testbed profile, +0 dBsm, K_c = 1")
macro_family("TBpdRankZero", "testbed_rank", "rank0_rcs_0", doc="testbed profile, +0 dBsm, K_c = 0")
macro_family("TBpdRankTwo", "testbed_rank", "rank2_rcs_0", doc="testbed profile, +0 dBsm, K_c = 2")

#: every threshold of every rule (name -> value); the rule texts quote them
THRESHOLDS = {
    "coverage_min_pct": 95.0,            # "a detection in every observable CPI"
    "sign_agree_min_pct": 90.0,          # range-rate sign agrees with truth (|v| > one Doppler bin)
    "endfire_ratio_min": 1.0,            # |error| at the endfire ends over broadside (terciles of beta)
    "kc2_loss_min_db": 10.0,             # "removes the target": the echo cell loses >= 10 dB at K_c = 2
    "hlow_dx_factor_min": 2.0,           # "degrades": h = 15 m at least doubles the Delta-x RMSE
    "sigold_rel_max": 0.10,              # "barely moves": within max(2 sd, 10 %) of the baseline
    "nis_max": 3.0,                      # NIS below its expectation dim(z) = 3
    "nees_min": 10.0,                    # NEES >> 4: at least 2.5 x its expectation dim(x) = 4
    "bridge_gain_min_pts": 5.0,          # "lifts continuity": >= 5 percentage points
    "bridge_ids_drop_max": 0.5,          # "but not identity": identifiers fall by < 0.5 per run
    "canyon_los_max_pct": 50.0,          # "blocks most of the transit"
    "canyon_single_ratio_max": 0.5,      # "collapses": at most half the flat-LOS single-detection rate ...
    "canyon_flat_single_min_pct": 50.0,  # ... which itself is mostly single-detection (there is a contrast)
    "load_coverage_max_pts": 2.0,        # "changes neither coverage ..."
    "load_rmse_rel_max": 0.10,           # "... nor pinned-gain accuracy" (range, azimuth RMSE)
    "pd_monotone_tol": 0.02,             # P_D non-decreasing in RCS up to this
    "speed_pd_spread_max": 0.10,         # "flat in speed": max - min P_D over the speeds
    "altitude_pin_ratio_max": 0.5,       # height RMSE of 2-UE / UPA at most half the 1-UE ULA's
    "e2_cpi_fraction_max": 0.01,         # "E2 transport < 1 % of the CPI"
}
T = THRESHOLDS


class NotRun(Exception):
    """A family the rule needs has no value under this profile."""


class _Absent:
    """An optional family with no run under the profile: every value is missing."""

    def __init__(self, sel: Selector):
        self.fam = sel.fam

    def stat(self, *a, **k):
        return MISSING


def _v(x):
    """A Stat / float value, or NotRun when the metric is missing."""
    if x is MISSING or x is None:
        raise NotRun
    v = float(getattr(x, "mean", x))
    if not np.isfinite(v):
        raise NotRun
    return v


def _sd(x) -> float:
    return float(getattr(x, "std", 0.0) or 0.0)


@dataclass(frozen=True)
class Claim:
    """One qualitative claim: its text (with the paper's section), the rule in words, the macro
    families it reads (per profile when they differ) and the rule itself."""

    key: str
    claim: str
    test: str
    families: tuple[str, ...] | dict[str, tuple[str, ...]]
    rule: Callable[..., tuple[bool, str]]
    optional: tuple[str, ...] | dict[str, tuple[str, ...]] = ()  # shown when run, never required

    @staticmethod
    def _for(f, profile: str) -> tuple[str, ...]:
        return tuple(f.get(profile, ())) if isinstance(f, dict) else tuple(f)

    def families_for(self, profile: str) -> tuple[str, ...]:
        return self._for(self.families, profile)

    def optional_for(self, profile: str) -> tuple[str, ...]:
        return self._for(self.optional, profile)


CLAIMS: list[Claim] = []


def claim(key: str, text: str, test: str, families, optional=()):
    """Register a rule ``fn(*selectors of families, *selectors of optional)``."""
    def deco(fn):
        CLAIMS.append(Claim(key, text, test, families, fn, optional))
        return fn
    return deco


# -- the claims (issue 14, part 2) ---------------------------------------------------------------

@claim("detection", "Detection in ~every observable CPI (Sec. Detection and Tracking Performance)",
       f"flat-LOS detection coverage >= {T['coverage_min_pct']:g} % of observable CPIs", ("CAMPflat",))
def _detection(F: Selector):
    cov = _v(F.stat("coverage_pct"))
    return cov >= T["coverage_min_pct"], f"coverage {cov:.1f} %"


@claim("signatures", "Bistatic range-rate sign reversal and monotonic azimuth (Fig. track)",
       f"range-rate sign agreement >= {T['sign_agree_min_pct']:g} %, and the azimuth RMSE below the filter's "
       "sigma_theta (so the measured bearing follows the monotone true sweep; monotonicity itself is not a metric)",
       ("CAMPflat",))
def _signatures(F: Selector):
    sign, az = _v(F.stat("sign_agree_pct")), _v(F.stat("azimuth_rmse_deg"))
    sig = float(F.config("tracker.sigma_azimuth_deg"))
    return sign >= T["sign_agree_min_pct"] and az < sig, f"sign {sign:.1f} %, azimuth RMSE {az:.2f} deg (< {sig:g})"


@claim("endfire", "Errors grow toward endfire (Fig. err_angle: 1.34x range, 1.94x azimuth)",
       f"endfire/broadside mean |error| ratio > {T['endfire_ratio_min']:g} for range and azimuth", ("CAMPflat",))
def _endfire(F: Selector):
    r, a = _v(F.stat("range_endfire_broadside_ratio")), _v(F.stat("azimuth_endfire_broadside_ratio"))
    return r > T["endfire_ratio_min"] and a > T["endfire_ratio_min"], f"range {r:.2f}x, azimuth {a:.2f}x"


@claim("kc2", "K_c >= 2 removes the target (Sec. Clutter-Subspace Deflation; App. Detector characterization)",
       f"echo-cell SNR at K_c = 2 at least {T['kc2_loss_min_db']:g} dB below K_c = 1 (+0 dBsm operating point)",
       {"ideal": ("CAMPpdOp", "CAMPpdRankTwo"), "testbed": ("TBpdOp", "TBpdRankTwo")},
       optional={"ideal": ("CAMPpdRankZero",), "testbed": ("TBpdRankZero",)})
def _kc2(one: Selector, two: Selector, zero: Selector):
    s1, s2 = _v(one.stat("cell_snr_db")), _v(two.stat("cell_snr_db"))
    s0 = zero.stat("cell_snr_db")
    s0 = f"{s0.mean:.1f} / " if s0 is not MISSING and np.isfinite(s0.mean) else ""
    return s1 - s2 >= T["kc2_loss_min_db"], f"K_c = 0/1/2: {s0}{s1:.1f} / {s2:.1f} dB (paper 32 / 17 / 15)"


@claim("height_prior", "A wrong height prior degrades Delta-x (outward radial bias) while sigma_R = c/2B barely "
       "moves it (Table htgt_ablation)",
       f"Delta-x RMSE at h = 15 m >= {T['hlow_dx_factor_min']:g}x the baseline's, and at sigma_R = 4 m within "
       f"max(2 sd, {T['sigold_rel_max']:.0%}) of it (the outward sign is not scored: no Delta-x bias metric)",
       ("CAMPflat", "CAMPhlow", "CAMPsigold"))
def _height_prior(F: Selector, H: Selector, S: Selector):
    b, h, s = F.stat("dx_rmse_m"), _v(H.stat("dx_rmse_m")), _v(S.stat("dx_rmse_m"))
    bv = _v(b)
    tol = max(2 * _sd(b), T["sigold_rel_max"] * bv)
    ok = h >= T["hlow_dx_factor_min"] * bv and abs(s - bv) <= tol
    return ok, f"Delta-x {bv:.2f} m; h = 15 m {h:.2f} m ({h / bv:.1f}x); sigma_R = 4 m {s:.2f} m"


@claim("consistency", "NIS < 3 with NEES >> 4 (Sec. Filter Consistency)",
       f"pooled NIS < {T['nis_max']:g} and pooled NEES > {T['nees_min']:g}", ("CAMPflat",))
def _consistency(F: Selector):
    nis, nees = _v(F.pooled("nis")[0]), _v(F.pooled("nees")[0])
    return nis < T["nis_max"] and nees > T["nees_min"], f"NIS {nis:.2f}, NEES {nees:.2f}"


@claim("bridging", "Bridging lifts continuity but not identity (Sec. Track fragmentation; Future Work)",
       f"coast-bridged continuity >= baseline + {T['bridge_gain_min_pts']:g} points, and identifiers per run fall "
       f"by less than {T['bridge_ids_drop_max']:g}", ("CAMPflat", "CAMPflatBridge"))
def _bridging(F: Selector, B: Selector):
    c0, c1 = _v(F.stat("continuity_pct")), _v(B.stat("continuity_coasted_pct"))
    i0, i1 = _v(F.stat("track_ids")), _v(B.stat("track_ids"))
    ok = c1 - c0 >= T["bridge_gain_min_pts"] and i0 - i1 < T["bridge_ids_drop_max"]
    return ok, f"continuity {c0:.1f} -> {c1:.1f} %, identifiers {i0:.1f} -> {i1:.1f}"


@claim("canyon", "The canyon blocks most of the transit and the single-detection rate collapses (App. Street-Canyon)",
       f"canyon LOS visibility < {T['canyon_los_max_pct']:g} % and its single-detection rate (whole transit) at most "
       f"{T['canyon_single_ratio_max']:g}x the flat-LOS one, which is >= {T['canyon_flat_single_min_pct']:g} %",
       ("CAMPflat", "CAMPnlos"))
def _canyon(F: Selector, N: Selector):
    los, s_n, s_f = _v(N.stat("los_pct")), _v(N.stat("single_det_all_pct")), _v(F.stat("single_det_all_pct"))
    ok = los < T["canyon_los_max_pct"] and s_n <= T["canyon_single_ratio_max"] * s_f \
        and s_f >= T["canyon_flat_single_min_pct"]
    return ok, f"LOS {los:.1f} %, single-detection {s_n:.1f} % (flat {s_f:.1f} %)"


@claim("load", "Load changes neither coverage nor pinned-gain accuracy (App. Sensing on a Loaded Link)",
       f"|coverage(load) - coverage(idle)| <= {T['load_coverage_max_pts']:g} points and range / azimuth RMSE within "
       f"{T['load_rmse_rel_max']:.0%}", ("CAMPidle", "CAMPload"))
def _load(I: Selector, L: Selector):
    ci, cl = _v(I.stat("coverage_pct")), _v(L.stat("coverage_pct"))
    rel = [abs(_v(L.stat(m)) / _v(I.stat(m)) - 1) for m in ("range_rmse_m", "azimuth_rmse_deg")]
    ok = abs(cl - ci) <= T["load_coverage_max_pts"] and max(rel) <= T["load_rmse_rel_max"]
    return ok, f"coverage {ci:.1f} -> {cl:.1f} %, RMSE change {100 * max(rel):.1f} %"


@claim("os_cfar", "OS holds the nominal P_FA best (App. Comparison of CFAR estimators)",
       "OS's realized/nominal P_FA ratio at 1e-4 is strictly the closest of CA / OS / GO to 1 (in log; a tie, "
       "e.g. no false alarm at all, does not hold)", ("CAMPcfarAbsCA", "CAMPcfarAbsOS", "CAMPcfarAbsGO"))
def _os_cfar(CA: Selector, OS: Selector, GO: Selector):
    r = {k: _v(S.pooled("pfa_ratio_nominal_em4", "cells")[0]) for k, S in (("CA", CA), ("OS", OS), ("GO", GO))}
    dist = {k: abs(np.log10(max(v, 1e-12))) for k, v in r.items()}
    best = min(dist.values())
    tie = sum(d == best for d in dist.values()) > 1
    cells = _v(OS.total("cells"))
    text = ", ".join(f"{k} {v:.2g}x" for k, v in r.items()) + f" ({cells:.3g} cells each)" + ("; a tie" if tie else "")
    return dist["OS"] == best and not tie, text


@claim("pd_rcs_speed", "P_D monotone in RCS and flat in speed (App. Detector characterization)",
       f"P_D non-decreasing over -20..+20 dBsm (tolerance {T['pd_monotone_tol']:g}) and max - min P_D over the "
       f"crossing speeds <= {T['speed_pd_spread_max']:g}",
       ("CAMPpdM20", "CAMPpdM10", "CAMPpdOp", "CAMPpdP10", "CAMPpdP20", "CAMPspdA", "CAMPspdB", "CAMPspdC", "CAMPspdD"))
def _pd(*sel: Selector):
    pd_ = [_v(S.pooled("pd", "observable_cpi")[0]) for S in sel]
    rcs, spd = pd_[:5], pd_[5:]
    mono = all(b >= a - T["pd_monotone_tol"] for a, b in zip(rcs, rcs[1:]))
    spread = max(spd) - min(spd)
    return mono and spread <= T["speed_pd_spread_max"], \
        f"P_D vs RCS {' '.join(f'{p:.2f}' for p in rcs)}; vs speed {' '.join(f'{p:.2f}' for p in spd)}"


@claim("altitude", "Vertical aperture and second UE pin altitude (Secs. UPA, Multistatic)",
       f"height RMSE of the ULA + 2 UEs and of the UPA + 1 UE each <= {T['altitude_pin_ratio_max']:g}x the "
       "ULA + 1 UE's", ("MSa", "MSb", "MSc"))
def _altitude(A: Selector, B: Selector, C: Selector):
    a, b, c = (_v(S.stat("height_rmse_m")) for S in (A, B, C))
    r = T["altitude_pin_ratio_max"]
    return b <= r * a and c <= r * a, f"height RMSE ULA/1 UE {a:.1f} m, ULA/2 UE {b:.1f} m, UPA/1 UE {c:.1f} m"


@claim("e2", "E2 transport < 1 % of the CPI (App. End-to-End Latency)",
       f"mean E2 transport latency < {T['e2_cpi_fraction_max']:.0%} of T_CPI", ("CAMPlat", "CAMPflat"))
def _e2(L: Selector, F: Selector):
    tx = _v(L.stat("tx_mean_ms"))
    t_cpi_ms = 1e3 * float(F.config("srs.period_s")) * float(F.config("srs.num_occasions"))
    return tx < T["e2_cpi_fraction_max"] * t_cpi_ms, f"E2 transport {tx:.2f} ms of a {t_cpi_ms:.0f} ms CPI"


# -- evaluation ------------------------------------------------------------------------------------

def evaluate(tidy: pd.DataFrame, configs: dict, profiles=PROFILES, claims=None) -> pd.DataFrame:
    """One row per claim and profile: claim, test, profile, verdict (holds / does not hold /
    not run), measured figures, and the configurations read."""
    rows = []
    for profile in profiles:
        ctx = Context(tidy, configs, profile)
        for c in claims or CLAIMS:
            names = c.families_for(profile)
            sel = [ctx.family(n) for n in names]
            opt = [ctx.family(n) for n in c.optional_for(profile)]
            opt = [s if ctx.used[s.fam.name][1] == profile else _Absent(s) for s in opt]
            read = [f"{ctx.used[n][0]}" for n in names]
            wrong = [n for n in names if ctx.used[n][1] != profile]
            verdict, measured = NOT_RUN, ""
            if not names:
                measured = f"no {profile} campaign"
            elif wrong or any(s.num_runs() is MISSING for s in sel):
                bad = [n for n, s in zip(names, sel) if s.num_runs() is MISSING or n in wrong]
                measured = "no runs under this profile: " + ", ".join(bad)
            else:
                try:
                    ok, measured = c.rule(*sel, *opt)
                    verdict = HOLDS if ok else FAILS
                except (NotRun, KeyError, TypeError, ValueError):
                    measured = "a metric it needs is missing"
            rows.append({"claim": c.claim, "key": c.key, "test": c.test, "profile": profile, "verdict": verdict,
                         "measured": measured, "configurations": ", ".join(sorted(set(read)))})
    return pd.DataFrame(rows, columns=["claim", "key", "test", "profile", "verdict", "measured", "configurations"])


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|")


def claims_markdown(ev: pd.DataFrame) -> str:
    """The claims table: claim | test | one column per profile (verdict: measured)."""
    profiles = list(dict.fromkeys(ev.profile))
    head = "| claim | test | " + " | ".join(profiles) + " |\n| --- | --- | " + " | ".join("---" for _ in profiles) + " |\n"
    lines = []
    for key, g in ev.groupby("key", sort=False):
        r0 = g.iloc[0]
        cells = []
        for p in profiles:
            r = g[g.profile == p].iloc[0]
            cells.append(_cell(f"**{r.verdict}**" + (f": {r.measured}" if r.measured else "")))
        lines.append(f"| {_cell(r0.claim)} | {_cell(r0.test)} | " + " | ".join(cells) + " |")
    return head + "\n".join(lines) + "\n"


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


def _fmt(x, nd: int = 2) -> str:
    if x is MISSING or x is None or not np.isfinite(float(getattr(x, "mean", x))):
        return "—"
    m = float(getattr(x, "mean", x))
    sd = getattr(x, "std", None)
    s = f"{m:.{nd}f}"
    return s + (f" ± {sd:.{nd}f}" if sd is not None and getattr(x, "n", 1) > 1 else "")


def profile_table(tidy: pd.DataFrame, configs: dict) -> pd.DataFrame:
    """The flat-LOS / canyon quantities under the ideal and testbed profiles (mean ± sd over seeds;
    pooled rows: the sample-weighted mean), with the one-mechanism configurations beside them."""
    from .macros import MacroFamily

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
            row[col] = " / ".join(_fmt(v, 3 if "mps" in m else 2) for v, m in zip(vals, metrics))
        out.append(row)
    return pd.DataFrame(out, columns=["quantity", *PROFILES, *MECHANISM_COLUMNS])


def table_markdown(t: pd.DataFrame) -> str:
    cols = list(t.columns)
    lines = ["| " + " | ".join(cols) + " |", "| " + " | ".join("---" for _ in cols) + " |"]
    lines += ["| " + " | ".join(_cell(r[c]) for c in cols) + " |" for _, r in t.iterrows()]
    return "\n".join(lines) + "\n"

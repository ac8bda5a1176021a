"""``isac signatures``: the paper's statements about the testbed's behaviour, evaluated as data.

Each row of ``isac_cli/families/testbed/signatures.yaml`` quotes one statement of the paper's text
(file, line, section), names the macro family whose runs carry the quantity and the metric, and
one rule (``approx``, ``between``, ``at_most_factor``, ``at_most``; over a ladder of families,
``not_monotonic`` and ``span_below``). Under an impairment profile
the family's twin configuration is read (:meth:`~.render.Context.configuration_of`), as for the
claims. A row is *not run* when a family has no runs under the profile or no family reports its
metric, with the reason; nothing is guessed.

Tolerances are two named constants, written once: :data:`ABOUT_REL` for a value the text gives
as "about" / "roughly", :data:`STATED_REL` for a value it states.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from ..yamlio import load_yaml
from .claims import FAILS, HOLDS, NOT_RUN, PROFILES
from .render import MISSING, Context

SIGNATURES = Path(__file__).resolve().parents[1] / "families" / "testbed" / "signatures.yaml"
ABOUT_REL = 0.25  # "about -8 m": within a quarter of the value
STATED_REL = 0.15  # a stated value ("32 dB", "2.3 m"): within 15 %
RULES = ("approx", "between", "at_most_factor", "at_most", "not_monotonic", "span_below")
LADDER_RULES = ("not_monotonic", "span_below")  # read rule[kind]["families"], in ascending order
#: metrics the rows read that are functions of the seed means of measured ones: (function, inputs)
DERIVED = {
    "range_sd_m": (lambda rmse, bias: math.sqrt(max(rmse**2 - bias**2, 0.0)), ("range_rmse_m", "range_bias_m")),
    "continuity_shortfall_pct": (lambda c: 100.0 - c, ("continuity_pct",)),  # "100 - continuity"
    "coasted_shortfall_pct": (lambda c: 100.0 - c, ("continuity_coasted_pct",)),
}


class SignatureError(ValueError):
    """A malformed signatures file (one line: file, row, field, expectation)."""


def load_signatures(path: Path = SIGNATURES) -> list[dict]:
    rows = load_yaml(Path(path).read_text()) or []
    for i, r in enumerate(rows):
        for k in ("id", "quote", "file", "line", "section", "family", "metric", "rule"):
            if k not in r:
                raise SignatureError(f"{path}: row {i} ({r.get('id', '?')}): missing field {k!r}")
        kinds = [k for k in r["rule"] if k in RULES]
        if len(kinds) != 1:
            raise SignatureError(f"{path}: row {r['id']}: rule {r['rule']}: expected one of {', '.join(RULES)}")
    return rows


def _metric(ctx: Context, family: str, metric: str):
    """(value, why-not-run): the seed mean of ``metric`` (``pd``: pooled over observable CPIs)."""
    sel = ctx.family(family)
    if sel.num_runs() is MISSING or (ctx.profile is not None and ctx.used[family][1] != ctx.profile):
        return None, f"{family}: no runs under this profile"
    if metric in DERIVED:
        fn, names = DERIVED[metric]
        got = [_metric(ctx, family, m) for m in names]
        missing = next((why for v, why in got if v is None), None)
        return (None, missing) if missing is not None else (fn(*(v for v, _ in got)), "")
    if metric == "pd":
        v, _ = sel.pooled("pd", "observable_cpi")
    else:
        s = sel.stat(metric)
        v = s if s is MISSING else s.mean
    if v is MISSING or v is None or not math.isfinite(float(v)):
        return None, f"{family}: no metric {metric!r} (not measured by any family)"
    return float(v), ""


def evaluate_signatures(tidy: pd.DataFrame, configs: dict, profiles=PROFILES, rows=None) -> pd.DataFrame:
    """One row per signature and profile: id, profile, verdict, measured, expected, quote, source."""
    from ..plugins import load_families

    load_families()
    rows = rows if rows is not None else load_signatures()
    out = []
    for profile in profiles:
        ctx = Context(tidy, configs, profile)
        for r in rows:
            rule = r["rule"]
            v, why = _metric(ctx, r["family"], r["metric"])
            verdict, measured, expected = NOT_RUN, why, ""
            ref = None
            if "approx" in rule:
                rel = {"about": ABOUT_REL, "stated": STATED_REL}[rule.get("rel", "stated")]
                expected = f"{rule['approx']:g} ± {rel:.0%}"
                ok = (lambda x: abs(x - rule["approx"]) <= rel * abs(rule["approx"]))
            elif "between" in rule:
                lo, hi = (float(x) for x in rule["between"])
                expected = f"in [{lo:g}, {hi:g}]"
                ok = (lambda x: lo <= x <= hi)
            elif any(k in rule for k in LADDER_RULES):  # decided over the ladder, not on v alone
                verdict, measured, expected = _ladder(ctx, r)
                v = None
            else:
                spec = rule.get("at_most_factor") or rule.get("at_most")
                f = float(spec.get("factor", 1.0))
                ref, why2 = _metric(ctx, spec["family"], spec["metric"])
                expected = f"<= {f:g} x {spec['family']}:{spec['metric']}"
                if ref is None:
                    v, why = None, why2
                    measured = why2
                # a fall relative to a reference of zero is no fall (never decided by a tie of zeros)
                ok = (lambda x: ref > 0 and x <= f * ref)
            if v is not None:
                verdict = HOLDS if ok(v) else FAILS
                measured = f"{v:.3g}" + (f" (reference {ref:.3g}" + (": nothing to fall from" if ref <= 0 else "")
                                         + ")" if ref is not None else "")
            out.append({"id": r["id"], "profile": profile, "verdict": verdict, "measured": measured,
                        "expected": expected, "quote": r["quote"], "source": f"{r['file']}:{r['line']} ({r['section']})"})
    return pd.DataFrame(out)


def _ladder(ctx: Context, r: dict) -> tuple[str, str, str]:
    """(verdict, measured, expected) of a ladder rule: the row's metric over ``families`` (a
    configuration ladder in ascending order of ``axis``, a configuration field).

    ``not_monotonic``: holds when some step of the ladder lowers the metric.
    ``span_below``: holds when the metric's span (max - min) is below the span of ``axis``.
    """
    kind = next(k for k in LADDER_RULES if k in r["rule"])
    spec = r["rule"][kind]
    vals, axis = [], []
    for fam in spec["families"]:
        v, why = _metric(ctx, fam, r["metric"])
        if v is None:
            return NOT_RUN, why, ""
        vals.append(v)
        if kind == "span_below":
            a = ctx.family(fam).config(spec["axis"])
            if a is MISSING:
                return NOT_RUN, f"{fam}: no configuration field {spec['axis']}", ""
            axis.append(float(a))
    seq = " / ".join(f"{v:.3g}" for v in vals)
    if kind == "not_monotonic":
        ok = any(b < a for a, b in zip(vals, vals[1:]))
        return (HOLDS if ok else FAILS), seq, "some step lowers it"
    span, ref = max(vals) - min(vals), max(axis) - min(axis)
    return (HOLDS if span < ref else FAILS), f"span {span:.3g} ({seq})", f"span < {ref:g} ({spec['axis']})"


def signatures_markdown(ev: pd.DataFrame) -> str:
    lines = ["| signature | profile | verdict | measured | expected | source |", "|---|---|---|---|---|---|"]
    for r in ev.itertuples(index=False):
        lines.append(f"| {r.id}: “{r.quote}” | {r.profile} | {r.verdict} | {r.measured} | {r.expected} | {r.source} |")
    return "\n".join(lines) + "\n"


# -- mechanism selection by falsification (issue 23 part 2) ----------------------------------------
#: the candidate profiles scored beside the ideal receiver and the testbed profile
CANDIDATES = ("ideal", "testbed", "cand_jitter", "cand_phase", "cand_cfo", "cand_drift", "cand_capture", "cand_speckle",
              "cand_speckle_cpi")
#: where each signature family's runs live in the mechanism campaigns (campaigns/mechanisms_*.yaml):
#: family -> (campaign, base configuration); a profile P's runs are ``<base>_<P>``
MECHANISM_ROLES = {
    "CAMPflat": ("mechanisms_flat", "baseline"),
    "CAMPflatBridge": ("mechanisms_flat", "bridge"),
    "CAMPnlos": ("mechanisms_canyon", "baseline"),
    "CAMPpdRankZero": ("mechanisms_rank", "rank0_rcs_0"),
    "CAMPpdOp": ("mechanisms_rank", "rcs_0"),
    "CAMPpdRankTwo": ("mechanisms_rank", "rank2_rcs_0"),
    "CAMPpdM20": ("mechanisms_ladder", "rcs_m20"),
    "CAMPpdM10": ("mechanisms_ladder", "rcs_m10"),
    "CAMPpdP10": ("mechanisms_ladder", "rcs_p10"),
    "CAMPpdP20": ("mechanisms_ladder", "rcs_p20"),
}


def evaluate_candidates(tidy: pd.DataFrame, configs: dict, candidates=CANDIDATES, rows=None) -> pd.DataFrame:
    """Every signature row under every candidate profile, each from the mechanism campaigns' runs
    of that profile: the runs of ``MECHANISM_ROLES`` are read as the families the rows name (so a
    row is scored by exactly the rule of :func:`evaluate_signatures`, on a profile's own runs).
    Returns evaluate_signatures' columns, ``profile`` = the candidate."""
    from ..plugins import load_families
    from .macros import MACRO_FAMILIES

    load_families()
    out = []
    for cand in candidates:
        parts, confs = [], {}
        for fam_name, (camp, base) in MECHANISM_ROLES.items():
            fam = MACRO_FAMILIES.get(fam_name)
            conf = base if cand == "ideal" else f"{base}_{cand}"
            sel = tidy[(tidy.campaign == camp) & (tidy.configuration == conf)]
            parts.append(sel.assign(campaign=fam.campaign, configuration=fam.configuration))
            if conf in configs.get(camp, {}):
                confs.setdefault(fam.campaign, {})[fam.configuration] = configs[camp][conf]
        t = pd.concat(parts, ignore_index=True) if parts else tidy.iloc[:0]
        ev = evaluate_signatures(t, confs, profiles=(None,), rows=rows)
        out.append(ev.assign(profile=cand))
    return pd.concat(out, ignore_index=True)


def falsification_rows(ev: pd.DataFrame) -> tuple[list[str], list[list[str]]]:
    """The falsification table as (head, rows): one row per signature, one column per candidate
    (verdict and the measured value), and a last row saying which candidates no signature
    falsifies. ``ev``: :func:`evaluate_candidates` (or its CSV read as strings)."""
    cands = list(dict.fromkeys(ev.profile))
    mark = {HOLDS: "holds", FAILS: "**falsified**", NOT_RUN: "not run"}
    rows = []
    for sid, g in ev.groupby("id", sort=False):
        by = {r.profile: r for r in g.itertuples(index=False)}
        rows.append([sid, g.expected.iloc[0]] + [
            f"{mark[by[c].verdict]}: {by[c].measured}" if by[c].verdict != NOT_RUN else f"not run ({by[c].measured})"
            for c in cands])
    surv = []
    for c in cands:
        g = ev[ev.profile == c]
        nf, nr = int((g.verdict == FAILS).sum()), int((g.verdict == NOT_RUN).sum())
        if nr == len(g):
            surv.append("not run")
        else:
            surv.append(("survives" if nf == 0 else f"falsified by {nf}") + (f", {nr} not run" if nr else ""))
    rows.append(["**verdict**", ""] + surv)
    return ["signature", "expected", *cands], rows


def falsification_markdown(ev: pd.DataFrame) -> str:
    """:func:`falsification_rows` as a Markdown table."""
    head, rows = falsification_rows(ev)
    lines = ["| " + " | ".join(head) + " |", "|---|---|" + "---|" * (len(head) - 2)]
    lines += ["|" + "|".join(f" {c} " if c else " " for c in r) + "|" for r in rows]
    return "\n".join(lines) + "\n"

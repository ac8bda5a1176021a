"""``isac claims``: every family's qualitative claims, tested on the gathered metrics per profile.

Each :class:`~isac_cli.plugins.Claim` (registered by its family with
:func:`isac_cli.plugins.claim`) names the macro families it reads (under an impairment profile
a family reads its configuration's twin, :func:`~.macros.profile_twin`) and one rule: a function
of those families' :class:`~isac_cli.report.render.Selector` returning ``(holds, measured
figures)``. Every threshold is a named constant of its family's claims module, written once and
never tuned per result. A claim is *not run* under a profile when one of its families has no
runs there (the campaign does not exist yet, or runs no configuration under that profile).

Families may also register tables ``isac claims`` prints beside the claims
(:func:`isac_cli.plugins.report_table`), e.g. the transit family's ideal-vs-testbed table.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..plugins import REPORT_TABLES, load_families, ordered_claims
from .render import MISSING, Context, Selector

PROFILES = ("ideal", "testbed")
HOLDS, FAILS, NOT_RUN = "holds", "does not hold", "not run"


class NotRun(Exception):
    """A family the rule needs has no value under this profile."""


class _Absent:
    """An optional family with no run under the profile: every value is missing."""

    def __init__(self, sel: Selector):
        self.fam = sel.fam

    def stat(self, *a, **k):
        return MISSING


def value(x) -> float:
    """A Stat / float value, or NotRun when the metric is missing."""
    if x is MISSING or x is None:
        raise NotRun
    v = float(getattr(x, "mean", x))
    if not np.isfinite(v):
        raise NotRun
    return v


def sd(x) -> float:
    return float(getattr(x, "std", 0.0) or 0.0)


# -- evaluation ------------------------------------------------------------------------------------

def evaluate(tidy: pd.DataFrame, configs: dict, profiles=PROFILES, claims=None) -> pd.DataFrame:
    """One row per claim and profile: claim, test, profile, verdict (holds / does not hold /
    not run), measured figures, and the configurations read."""
    load_families()
    rows = []
    for profile in profiles:
        ctx = Context(tidy, configs, profile)
        for c in claims or ordered_claims():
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


# -- tables families register beside the claims ----------------------------------------------------
def fmt(x, nd: int = 2) -> str:
    """``mean ± sd`` of a Stat (sd when over more than one seed), a float, or an em dash."""
    if x is MISSING or x is None or not np.isfinite(float(getattr(x, "mean", x))):
        return "—"
    m = float(getattr(x, "mean", x))
    s_ = getattr(x, "std", None)
    s = f"{m:.{nd}f}"
    return s + (f" ± {s_:.{nd}f}" if s_ is not None and getattr(x, "n", 1) > 1 else "")


def report_tables(tidy: pd.DataFrame, configs: dict) -> dict[str, pd.DataFrame]:
    """Every registered report table, by name."""
    load_families()
    return {name: fn(tidy, configs) for name, fn in REPORT_TABLES.items()}


def table_markdown(t: pd.DataFrame) -> str:
    cols = list(t.columns)
    lines = ["| " + " | ".join(cols) + " |", "| " + " | ".join("---" for _ in cols) + " |"]
    lines += ["| " + " | ".join(_cell(r[c]) for c in cols) + " |" for _, r in t.iterrows()]
    return "\n".join(lines) + "\n"

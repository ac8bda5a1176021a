"""``isac render-tex``: jinja2 templates in ``templates/`` -> the paper's numbers files.

Templates call ``cmd(name, value)``; a value that no run has determined renders as
``\\textbf{??}`` and its macro is recorded as missing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import jinja2
import numpy as np
import pandas as pd
from scipy.stats import chi2

from ..campaign.store import write_text

MISSING_TEX = r"\textbf{??}"


class _Missing:
    def __str__(self):
        return MISSING_TEX


MISSING = _Missing()


@dataclass(frozen=True)
class Stat:
    mean: float
    std: float
    n: int
    sum: float = float("nan")
    max: float = float("nan")


def fmt_num(v, decimals: int = 2):
    """Fixed decimals; MISSING and NaN propagate as missing. ``-0.00`` prints as ``0.00``."""
    if v is MISSING or v is None:
        return MISSING
    x = v.mean if isinstance(v, Stat) else float(v)
    if not np.isfinite(x):
        return MISSING
    s = f"{x:.{decimals}f}"
    return s[1:] if s.startswith("-") and float(s) == 0 else s


def fmt_pm(v, decimals: int = 2):
    """``mean $\\pm$ std`` (sample std over runs), e.g. ``8.66 $\\pm$ 0.04``."""
    if v is MISSING or not isinstance(v, Stat):
        return MISSING
    m = fmt_num(v.mean, decimals)
    if m is MISSING:
        return MISSING
    sd = v.std if np.isfinite(v.std) else 0.0
    return f"{m} $\\pm$ {fmt_num(sd, decimals)}"


def fmt_int(v):
    if v is MISSING:
        return MISSING
    x = v.mean if isinstance(v, Stat) else float(v)
    return MISSING if not np.isfinite(x) else f"{int(round(x))}"


FILTERS = {"num": fmt_num, "pm": fmt_pm, "int": fmt_int}


class Context:
    """Lookup of aggregated metrics for templates: ``stat("flat_los/baseline", "range_rmse_m")``."""

    def __init__(self, tidy: pd.DataFrame):
        self.tidy = tidy
        self.missing: list[str] = []

    def _sel(self, where: str, metric: str):
        camp, conf = where.split("/")
        t = self.tidy
        return t[(t.campaign == camp) & (t.configuration == conf) & (t.metric == metric)]

    def stat(self, where: str, metric: str):
        v = self._sel(where, metric).value.dropna()
        if v.empty:
            return MISSING
        return Stat(float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else 0.0, int(len(v)), float(v.sum()),
                    float(v.max()))

    def total(self, where: str, metric: str):
        s = self.stat(where, metric)
        return s if s is MISSING else s.sum

    def maximum(self, where: str, metric: str):
        s = self.stat(where, metric)
        return s if s is MISSING else s.max

    def num_runs(self, where: str):
        camp, conf = where.split("/")
        t = self.tidy
        n = t[(t.campaign == camp) & (t.configuration == conf)].seed.nunique()
        return n if n else MISSING

    def pooled_verdict(self, where: str, stat_name: str, dof_metric: str | None = None, dof: int = 3):
        """Pooled NIS/NEES mean over all samples of all runs and its chi-square verdict."""
        m, n = self._sel(where, stat_name), self._sel(where, f"{stat_name}_n")
        if m.empty or n.empty:
            return MISSING, MISSING
        j = m.merge(n, on="seed", suffixes=("", "_n"))
        j = j[np.isfinite(j.value) & (j.value_n > 0)]
        if j.empty:
            return MISSING, MISSING
        if dof_metric:
            d = self._sel(where, dof_metric).value.dropna()
            dof = int(d.iloc[0]) if len(d) else dof
        N = float(j.value_n.sum())
        mean = float((j.value * j.value_n).sum() / N)
        lo, hi = chi2.ppf([0.025, 0.975], N * dof) / N
        verdict = "conservative" if mean < lo else ("over-confident" if mean > hi else "consistent")
        return mean, verdict

    def cmd(self, name: str, value) -> str:
        text = str(value)
        if value is MISSING or text == MISSING_TEX:
            self.missing.append(name)
            text = MISSING_TEX
        return f"\\newcommand{{\\{name}}}{{{text}}}"


def render_all(tidy: pd.DataFrame, templates_dir: Path, out_dir: Path) -> tuple[list[Path], list[str]]:
    """Render every ``*.tex.j2`` template; returns written files and the missing macro names."""
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(templates_dir)), undefined=jinja2.StrictUndefined,
                             keep_trailing_newline=True, autoescape=False)
    env.filters.update(FILTERS)
    ctx = Context(tidy)
    written = []
    for tpl in sorted(Path(templates_dir).glob("*.tex.j2")):
        text = env.get_template(tpl.name).render(cmd=ctx.cmd, stat=ctx.stat, total=ctx.total, maximum=ctx.maximum,
                                                 num_runs=ctx.num_runs, pooled=ctx.pooled_verdict, MISSING=MISSING)
        out = Path(out_dir) / tpl.name[:-3]
        write_text(text, out)
        written.append(out)
    return written, ctx.missing

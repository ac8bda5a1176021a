"""``isac render-tex``: jinja2 templates in ``templates/`` -> the paper's numbers files.

Templates select a macro family (:mod:`isac_cli.report.macros`) with ``family(name)`` and
call ``cmd(name, value)``; a value that no run has determined renders as ``\\textbf{??}``
and its macro is recorded as missing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import jinja2
from jinja2.sandbox import SandboxedEnvironment
import numpy as np
import pandas as pd

from ..campaign.store import dump_yaml, write_text
from ..metrics.stats import chi2_mean_verdict
from ..plugins import POOLED_CONFIGURATION
from .macros import MACRO_FAMILIES, MacroFamily, configuration_profile, main_profile, pooled_name, profile_twin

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


@dataclass(frozen=True)
class Source:
    """Where a macro's value came from: one macro family, the configuration it read under the
    rendering profile (None: pooled over the campaign) and that configuration's profile, with
    what was read there (``stat:<metric>``, ``config:<dotted key>``, ``num_runs``), sorted.
    ``via``: how the read was tied to the macro (:class:`Context`): ``"expression"`` (its own
    output expression), ``"previous"`` (reads since the previous macro) or ``"preamble"`` (the
    template's reads before its first output: a superset of what the value needed)."""

    family: str
    campaign: str
    configuration: str | None
    profile: str
    reads: tuple[str, ...] = ()
    via: str = "expression"


class Selector:
    """Metrics of one macro family (campaign, configuration or all, pair, target) for templates."""

    def __init__(self, ctx: "Context", fam: MacroFamily):
        self.ctx, self.fam = ctx, fam
        # the family's configuration, or its twin under the context's impairment profile
        self.configuration = ctx.configuration_of(fam)
        self.profile = ctx.used[fam.name][1]

    def _rows(self, metric: str, pair: int | None = None, target: str | None = None) -> pd.DataFrame:
        """Rows of ``metric`` (``"family:metric"`` names the metric family too). A bare name
        that two metric families both produce here is an error, not a mean over both."""
        f = self.fam
        pair = f.pair if pair is None else pair
        target = f.target if target is None else target
        family, _, name = metric.rpartition(":")
        self.ctx.note_read(self, f"stat:{metric}")
        rows = self.ctx.rows_of(f.campaign, name, pair, target)
        if family or self.configuration is not None:
            m = np.ones(len(rows), bool)
            if family:
                m &= (rows.family == family).to_numpy()
            if self.configuration is not None:
                m &= (rows.configuration == self.configuration).to_numpy()
            rows = rows[m]
        if not family and "family" in rows and rows.family.nunique() > 1:
            fams = ", ".join(sorted(rows.family.unique()))
            raise ValueError(f"macro family {f.name}: metric {name!r} is produced by several metric families "
                             f"({fams}); name one, e.g. \"{sorted(rows.family.unique())[0]}:{name}\"")
        return rows

    def stat(self, metric: str, **sel):
        """Mean, sample std and N over the family's runs (all configurations when pooled)."""
        v = self._rows(metric, **sel).value.dropna()
        if v.empty:
            return MISSING
        return Stat(float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else 0.0, int(len(v)), float(v.sum()),
                    float(v.max()))

    def quantile(self, metric: str, q: float, **sel):
        """The ``q``-quantile (linear interpolation) of ``metric`` over the family's runs (all
        configurations when pooled): e.g. the 90th percentile of a per-run RMSE over random paths."""
        v = self._rows(metric, **sel).value.dropna()
        return MISSING if v.empty else float(v.astype(float).quantile(q))

    def mean_sd(self, mean_metric: str, sd_metric: str, **sel):
        """``mean_metric`` with ``sd_metric`` as its spread (e.g. a pooled sample sd), for ``pm``."""
        m, s = self.stat(mean_metric, **sel), self.stat(sd_metric, **sel)
        if m is MISSING or s is MISSING:
            return MISSING
        return Stat(m.mean, s.mean, m.n, m.sum, m.max)

    def total(self, metric: str, **sel):
        s = self.stat(metric, **sel)
        return s if s is MISSING else s.sum

    def maximum(self, metric: str, **sel):
        s = self.stat(metric, **sel)
        return s if s is MISSING else s.max

    def num_runs(self):
        t, f = self.ctx.tidy, self.fam
        self.ctx.note_read(self, "num_runs")
        m = t.campaign == f.campaign
        if self.configuration is not None:
            m &= t.configuration == self.configuration
        n = t[m][["configuration", "seed"]].drop_duplicates().shape[0]
        return n if n else MISSING

    def pooled(self, metric: str, weight: str | None = None):
        """Sample-weighted mean over runs: ``sum(value * n) / sum(n)``, n = ``weight`` (default
        ``<metric>_n``), i.e. the mean of all pooled samples; returns (mean, total n)."""
        m, n = self._rows(metric), self._rows(weight or f"{metric}_n")
        j = m.merge(n, on=["configuration", "seed"], suffixes=("", "_n"))
        if j.empty:
            return MISSING, MISSING
        j = j[np.isfinite(j.value.astype(float)) & (j.value_n.astype(float) > 0)]
        if j.empty:
            return MISSING, MISSING
        total = float(j.value_n.sum())
        return float((j.value * j.value_n).sum() / total), total

    def pooled_verdict(self, metric: str, dof_metric: str | None = None, dof: int = 3):
        """Pooled NIS/NEES mean and its chi-square verdict (:func:`chi2_mean_verdict`)."""
        mean, n = self.pooled(metric)
        if mean is MISSING:
            return MISSING, MISSING
        if dof_metric:
            d = self._rows(dof_metric).value.dropna()
            dof = int(d.iloc[0]) if len(d) else dof
        return mean, chi2_mean_verdict(mean, n, dof)[0]

    def config(self, dotted: str):
        """A value of the family's resolved manifest, e.g. ``config("tracker.bridging.horizon_s")``."""
        f = self.fam
        self.ctx.note_read(self, f"config:{dotted}")
        confs = self.ctx.configs.get(f.campaign, {})
        cfg = confs.get(self.configuration) if self.configuration is not None else next(iter(confs.values()), None)
        if cfg is None:
            return MISSING
        v = cfg
        for part in dotted.split("."):
            if isinstance(v, dict) and part in v:
                v = v[part]
            elif isinstance(v, list) and part.isdigit() and int(part) < len(v):
                v = v[int(part)]
            else:
                raise KeyError(f"{f.campaign}/{f.configuration}: no configuration value {dotted!r}")
        return v


class Context:
    """Template context: ``family(name)`` selectors over the tidy metrics and resolved configs.

    Provenance: every read of a :class:`Selector` is logged, and each ``cmd(name, value)`` records
    in :attr:`provenance` (macro -> :class:`Source` tuple) the reads its value came from: those
    made while evaluating its own output expression; failing that (a value computed earlier by
    ``{% set %}``), those since the previous ``cmd``; failing that, the template preamble's
    (reads before its first output). The output boundaries come from :meth:`begin_template` and
    :meth:`output_chunk`, which :func:`render_all` calls; without them only the reads since the
    previous ``cmd`` count.
    """

    def __init__(self, tidy: pd.DataFrame, configs: dict | None = None, profile: str | None = None):
        self.tidy = tidy
        self._by_key: dict | None = None  # (campaign, metric, pair, target) -> tidy row positions
        self.configs = configs or {}
        self.missing: list[str] = []
        self.profile = profile  # impairment profile to render (None: every family's own configuration)
        self.used: dict[str, tuple[str | None, str]] = {}  # family -> (configuration read, its profile)
        self.provenance: dict[str, tuple[Source, ...]] = {}  # macro -> the sources of its value
        self.begin_template()

    def rows_of(self, campaign: str, metric: str, pair, target) -> pd.DataFrame:
        """The tidy rows of one (campaign, metric, pair, target), in table order: what the four
        equality masks select, from an index built on first use (a template reads ~1000 of them;
        four masks over the whole table each cost ~4 ms)."""
        if self._by_key is None:
            t = self.tidy
            keys = zip(t.campaign.tolist(), t.metric.tolist(), t.pair.tolist(), t.target.tolist())
            by: dict = {}
            for i, k in enumerate(keys):
                by.setdefault(k, []).append(i)
            self._by_key = by
        return self.tidy.iloc[self._by_key.get((campaign, metric, pair, target), [])]

    def begin_template(self) -> None:
        """Start a template: forget the previous template's reads."""
        # read log of (family, campaign, configuration, profile, what); indices into it mark the
        # previous cmd, the last output chunk and the end of the preamble (None: no output yet)
        self._reads: list[tuple[str, str, str | None, str, str]] = []
        self._since_cmd = self._since_chunk = 0
        self._preamble_end: int | None = None

    def output_chunk(self) -> None:
        """A piece of template output was produced: later reads belong to later expressions."""
        self._since_chunk = len(self._reads)
        if self._preamble_end is None:
            self._preamble_end = self._since_chunk

    def note_read(self, sel: Selector, what: str) -> None:
        f = sel.fam
        self._reads.append((f.name, f.campaign, sel.configuration, sel.profile, what))

    def _sources(self) -> tuple[Source, ...]:
        log = self._reads
        reads, via = log[max(self._since_cmd, self._since_chunk):], "expression"
        if not reads:
            reads, via = log[self._since_cmd:], "previous"
        if not reads:
            reads, via = log[:self._preamble_end or 0], "preamble"
        grouped: dict[tuple, set[str]] = {}
        for fam, camp, conf, prof, what in reads:
            grouped.setdefault((fam, camp, conf, prof), set()).add(what)
        return tuple(Source(*k, tuple(sorted(v)), via)
                     for k, v in sorted(grouped.items(), key=lambda kv: (kv[0][0], kv[0][1], kv[0][2] or "")))

    def configuration_of(self, fam: MacroFamily) -> str | None:
        """The configuration a family reads under :attr:`profile` (:func:`~.macros.profile_twin`);
        a campaign with no configuration under that profile keeps the family's own."""
        conf = fam.configuration
        confs = self.configs.get(fam.campaign, {})
        profs = {configuration_profile(c) for c in confs.values()}
        if conf == POOLED_CONFIGURATION and len(profs) > 1:  # one pooled node per profile
            prof = self.profile if self.profile in profs else main_profile(profs)
            conf = pooled_name(prof, profs)
        elif conf == POOLED_CONFIGURATION or conf is None:  # the campaign's one profile, when it has one
            prof = next(iter(profs)) if len(profs) == 1 else "-"
        else:
            if self.profile is not None:
                conf = profile_twin(self.configs, fam.campaign, conf, self.profile) or conf
            prof = configuration_profile(confs[conf]) if conf in confs else "-"
        self.used[fam.name] = (conf, prof)
        return conf

    def family(self, name: str) -> Selector:
        return Selector(self, MACRO_FAMILIES.get(name))

    def cmd(self, name: str, value) -> str:
        text = str(value)
        if value is MISSING or text == MISSING_TEX:
            self.missing.append(name)
            text = MISSING_TEX
        # a macro defined twice (two templates) keeps the sources of both definitions
        prev = self.provenance.get(name, ())
        self.provenance[name] = tuple(dict.fromkeys(prev + self._sources()))
        self._since_cmd = len(self._reads)
        return f"\\newcommand{{\\{name}}}{{{text}}}"


class TemplateError(ValueError):
    """A template that cannot be rendered (one line: the template and the reason)."""


def render_all(tidy: pd.DataFrame, templates_dir, out_dir: Path,
               configs: dict | None = None, inputs: dict | None = None, profile: str | None = None,
               used: dict | None = None, provenance: dict | None = None) -> tuple[list[Path], list[str]]:
    """Render every ``*.tex.j2`` template; returns written files and the missing macro names.

    ``templates_dir``: a folder of templates, or a list of folders (the project's and those the
    families ship, :func:`isac_cli.plugins.template_dirs`); two templates of one name are an error.

    ``profile``: the impairment profile to render (each family reads its configuration's
    profile twin, :meth:`Context.configuration_of`); ``used`` (a dict, filled if given):
    family -> (configuration read, its profile). ``provenance`` (a dict, filled if given): macro ->
    tuple of :class:`Source`, the families / configurations its value was read from
    (:class:`Context`).

    ``inputs`` (``{file read: sha256}``, e.g. of metrics.parquet and configs.yaml) is recorded
    in ``out_dir/inputs.yaml`` with the hash of every template and every file written.
    """
    import hashlib

    dirs = [Path(d) for d in (templates_dir if isinstance(templates_dir, (list, tuple)) else [templates_dir])]
    found: dict[str, Path] = {}
    for d in dirs:
        for tpl in sorted(d.glob("*.tex.j2")):
            if tpl.name in found:
                raise TemplateError(f"{tpl}: a template of this name is also in {found[tpl.name].parent}")
            found[tpl.name] = tpl
    # sandboxed: a template (a plug-in's included) reads metrics; it cannot reach Python internals
    env = SandboxedEnvironment(loader=jinja2.FileSystemLoader([str(d) for d in dirs]), undefined=jinja2.StrictUndefined,
                               keep_trailing_newline=True, autoescape=False)
    env.filters.update(FILTERS)
    ctx = Context(tidy, configs, profile)
    written, templates, outputs, texts = [], {}, {}, {}
    for tpl in sorted(found.values(), key=lambda t: t.name):
        templates[tpl.name] = hashlib.sha256(tpl.read_bytes()).hexdigest()
        try:
            ctx.begin_template()
            chunks = []
            # generate() (the pieces render() joins) so each output expression's reads are told apart
            for chunk in env.get_template(tpl.name).generate(cmd=ctx.cmd, family=ctx.family, MISSING=MISSING):
                chunks.append(chunk)
                ctx.output_chunk()
            texts[tpl.name[:-3]] = "".join(chunks)
        except (ValueError, KeyError, jinja2.TemplateError) as exc:
            msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
            raise TemplateError(f"{tpl}: {msg}") from None
    for name, text in texts.items():  # every template rendered before any file is written
        out = Path(out_dir) / name
        write_text(text, out)
        outputs[out.name] = hashlib.sha256(text.encode()).hexdigest()
        written.append(out)
    if inputs is not None:
        record = {**inputs, "profile": profile, "templates": templates, "outputs": outputs}
        write_text(dump_yaml(record), Path(out_dir) / "inputs.yaml")
    if used is not None:
        used.update(ctx.used)
    if provenance is not None:
        provenance.update(ctx.provenance)
    return written, ctx.missing

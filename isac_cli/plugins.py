"""What a campaign family plugs in, and where the families are found.

A *family* is one package (``isac_cli/families/<name>/`` or any installed distribution) that
holds one campaign family's metric functions, studies, pooled (campaign-level) metrics, macro
families, figures, claims, templates and campaigns. It announces itself with a :class:`Family`
declaration named by an entry point of the group ``isac.families``::

    # pyproject.toml of the plug-in
    [project.entry-points."isac.families"]
    toy = "isac_toy:FAMILY"

    # isac_toy/__init__.py (imports nothing heavy: `isac validate` reads it)
    FAMILY = Family("toy", package=__name__, metrics={"toy_peak": "metrics"},
                    modules=("metrics", "report"), templates="templates")

The declaration names the metric families (so a manifest's ``metrics.families`` is checked
without importing them) and the modules to import for the rest; those modules register their
pieces with the decorators of this module. Registries live here, below everything else: this
module imports nothing of the project but :mod:`isac_cli.registry`, so a family may import any
layer of ``isac_cli`` and no registry imports a family.

Node kinds a family contributes (the stage graph, :mod:`isac_cli.campaign.stages`):

* :func:`metric_family` — per run, a function of the run's artifact tables (``reads``);
* :func:`study` — per run, an offline harness that computes from the run's configuration,
  scene and seed alone (it reads no artifact); cached and verified like any node;
* :func:`pooled_family` — per campaign, a function of every run of the campaign that lists it;
* :func:`figure` — reads stored tables only; :func:`macro_family` / :func:`claim` /
  :func:`report_table` — read the gathered metric table only.
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from .registry import Registry, RegistryError

if TYPE_CHECKING:  # annotations only: `isac validate` must not import pandas
    import pandas as pd

ENTRY_POINT_GROUP = "isac.families"
POOLED_PAIR = -1  # pair id of rows pooled over every pair
POOLED_TARGET = "*"  # target name of rows pooled over every target (or not target-specific)
POOLED_CONFIGURATION = "_pooled"  # configuration of a campaign's pooled-family rows
POOLED_SEED = -1


def main_profile(profiles) -> str:
    """The profile whose runs a campaign's plain ``_pooled`` node pools when its configurations
    run under several (``profile_twins``): ``ideal`` if any does, else the first by name. The
    runs of every other profile ``P`` pool into their own node, configuration ``_pooled_P``, so a
    pooled statistic never mixes profiles."""
    profiles = set(profiles)
    return "ideal" if "ideal" in profiles or not profiles else sorted(profiles)[0]


def pooled_node_name(family: str, profile: str | None) -> str:
    """Folder of a pooled node under ``_pooled/``: the family, ``<family>@<profile>`` for a
    campaign's runs under a profile other than its main one (``profile`` None: the main one)."""
    return family if profile is None else f"{family}@{profile}"


def pooled_name(profile: str, profiles) -> str:
    """Configuration name of the pooled rows of ``profile``'s runs (:func:`main_profile`)."""
    return POOLED_CONFIGURATION if profile == main_profile(profiles) else f"{POOLED_CONFIGURATION}_{profile}"


_FAMILIES: dict | None = None  # the declared families, once discovered
_LOADED = False  # every family module imported
_DISCOVERING = False  # discovery or loading under way (registries must not recurse into it)


# -- what a metric function sees and returns ------------------------------------------------------
@dataclass
class RunData:
    """One run as the metric families see it (no file access: tables are handed in).

    record : the run.yaml mapping (campaign, configuration, seed, scene, ...); config : its
    resolved ``RunConfig``; loaders : artifact name -> DataFrame loader (called lazily, once).
    """

    record: dict
    config: Any
    loaders: dict[str, Callable[[], "pd.DataFrame"]]
    _cache: dict = field(default_factory=dict)

    def has(self, name: str) -> bool:
        return name in self.loaders

    def table(self, name: str) -> "pd.DataFrame":
        if name not in self._cache:
            self._cache[name] = self.loaders[name]()
        return self._cache[name]

    @property
    def seed(self) -> int:
        return int(self.record["seed"])

    def family_result(self, family: str) -> "FamilyResult":
        """What metric family ``family`` stored for this run (its rows and tables), read from the
        run's ``metrics.<family>*`` artifacts: a pooled family reads per-run results this way
        instead of recomputing them. KeyError when the run has no such output."""
        rows = self.table(family_artifact(family))
        res = FamilyResult(rows=frame_rows(rows))
        prefix = family_artifact(family) + "."
        for name in sorted(self.loaders):
            if name.startswith(prefix):
                res.tables[name[len(prefix):]] = self.table(name)
        return res


@dataclass
class FamilyResult:
    """Tidy rows ``{metric, value | text, pair, target}`` and named per-CPI tables (for figures)."""

    rows: list[dict] = field(default_factory=list)
    tables: dict[str, "pd.DataFrame"] = field(default_factory=dict)

    def add(self, metrics: dict, pair: int = POOLED_PAIR, target: str = POOLED_TARGET) -> None:
        for k, v in metrics.items():
            self.rows.append({"metric": k, "value": v, "pair": int(pair), "target": str(target)})


METRICS_PREFIX = "metrics."  # a run's family outputs: metrics.<family>[.<table>].parquet in the run directory


def family_artifact(family: str, table: str | None = None) -> str:
    """Artifact name of a family's rows (``metrics.<family>``) or of one of its tables."""
    return f"{METRICS_PREFIX}{family}" + (f".{table}" if table else "")


def frame_rows(df) -> list[dict]:
    """A stored rows table (metric, value, text, pair, target) back as FamilyResult rows (text
    verdicts in ``value``)."""
    return [{"metric": r.metric, "value": r.text if r.text else float(r.value), "pair": int(r.pair),
             "target": str(r.target)} for r in df.itertuples(index=False)]


# -- registries -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MetricFamily:
    """A per-run node: ``compute(run: RunData) -> FamilyResult``.

    reads : the artifacts it needs (a run lacking one gets no rows); study : computed from the
    configuration, scene and seed alone (``reads == ()``), an offline harness; version : part of
    the node's cache key (bump when the numbers change).
    """

    name: str
    reads: tuple[str, ...]
    compute: Callable[[RunData], FamilyResult]
    doc: str = ""
    version: int = 1
    study: bool = False


@dataclass(frozen=True)
class PooledFamily:
    """A per-campaign node: ``compute(runs: list[RunData]) -> FamilyResult`` over every run of a
    campaign whose manifest lists ``name`` (rows land under configuration ``_pooled``)."""

    name: str
    compute: Callable[[list[RunData]], FamilyResult]
    doc: str = ""
    version: int = 1


@dataclass(frozen=True)
class MacroFamily:
    """Which campaign / configuration / pair / target a template's ``family(name)`` reads;
    ``configuration=None`` pools every configuration of the campaign."""

    name: str
    campaign: str
    configuration: str | None = "baseline"
    pair: int = POOLED_PAIR
    target: str = POOLED_TARGET
    doc: str = ""


@dataclass(frozen=True)
class Figure:
    """``draw(out: Path, plt) -> matplotlib figure`` of the runs of (campaign, configuration)
    and ``extra`` ones; it reads stored tables only."""

    name: str
    campaign: str
    configuration: str
    draw: Callable
    extra: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class Claim:
    """One qualitative claim: its text (with the paper's section), the rule in words, the macro
    families it reads (per profile when they differ) and the rule ``fn(*selectors) -> (holds,
    measured figures)``; ``optional`` families are shown when run, never required."""

    key: str
    claim: str
    test: str
    families: tuple[str, ...] | dict[str, tuple[str, ...]]
    rule: Callable[..., tuple[bool, str]]
    optional: tuple[str, ...] | dict[str, tuple[str, ...]] = ()
    order: int = 0

    @staticmethod
    def _for(f, profile: str) -> tuple[str, ...]:
        return tuple(f.get(profile, ())) if isinstance(f, dict) else tuple(f)

    def families_for(self, profile: str) -> tuple[str, ...]:
        return self._for(self.families, profile)

    def optional_for(self, profile: str) -> tuple[str, ...]:
        return self._for(self.optional, profile)


class _PluginRegistry(Registry):
    """A registry the families fill: asking it anything first discovers the declared families
    (metric and pooled names, lazily) and, with ``full``, imports every family module."""

    def __init__(self, what: str, full: bool = False):
        super().__init__(what)
        self.full = full

    def _discover(self) -> None:
        if _FAMILIES is None and not _DISCOVERING:
            families()
        if self.full and not _LOADED and not _DISCOVERING and _FAMILIES is not None:
            load_families()

    def names(self) -> list[str]:
        self._discover()
        return super().names()

    def __contains__(self, name: str) -> bool:
        self._discover()
        return super().__contains__(name)

    def get(self, name: str):
        self._discover()
        return super().get(name)


METRIC_FAMILIES: Registry[MetricFamily] = _PluginRegistry("metric family")
POOLED_FAMILIES: Registry[PooledFamily] = _PluginRegistry("pooled metric family")
MACRO_FAMILIES: Registry[MacroFamily] = _PluginRegistry("macro family", full=True)
FIGURES: Registry[Figure] = _PluginRegistry("figure", full=True)
CLAIMS: Registry[Claim] = _PluginRegistry("claim", full=True)
REPORT_TABLES: Registry[Callable] = _PluginRegistry("report table", full=True)  # (tidy, configs) -> DataFrame


def metric_family(name: str, reads: tuple[str, ...], version: int = 1):
    """Decorator registering ``compute(run: RunData) -> FamilyResult`` as metric family ``name``."""

    def deco(fn):
        METRIC_FAMILIES.register(name, MetricFamily(name, tuple(reads), fn, (fn.__doc__ or "").strip(), version))
        return fn

    return deco


def study(name: str, version: int = 1):
    """Decorator registering an offline harness ``compute(run: RunData) -> FamilyResult`` that
    reads no artifact (only ``run.config``, ``run.record['scene']`` and ``run.seed``)."""

    def deco(fn):
        METRIC_FAMILIES.register(name, MetricFamily(name, (), fn, (fn.__doc__ or "").strip(), version, study=True))
        return fn

    return deco


def pooled_family(name: str, version: int = 1):
    """Decorator registering ``compute(runs: list[RunData]) -> FamilyResult`` as pooled family ``name``."""

    def deco(fn):
        POOLED_FAMILIES.register(name, PooledFamily(name, fn, (fn.__doc__ or "").strip(), version))
        return fn

    return deco


def macro_family(name: str, campaign: str, configuration: str | None = "baseline", pair: int = POOLED_PAIR,
                 target: str = POOLED_TARGET, doc: str = "") -> MacroFamily:
    return MACRO_FAMILIES.register(name, MacroFamily(name, campaign, configuration, pair, target, doc))


def figure(name: str, campaign: str, configuration: str = "baseline", extra=()):
    def deco(fn):
        FIGURES.register(name, Figure(name, campaign, configuration, fn, tuple(extra)))
        return fn

    return deco


def claim(key: str, text: str, test: str, families, optional=(), order: int = 0):
    """Register a claim's rule ``fn(*selectors of families, *selectors of optional)``; claims are
    listed by ``order`` (then key)."""

    def deco(fn):
        CLAIMS.register(key, Claim(key, text, test, families, fn, optional, order))
        return fn

    return deco


def report_table(name: str):
    """Register ``fn(tidy, configs) -> DataFrame``, a table ``isac claims`` prints and writes."""
    return REPORT_TABLES.register(name)


def compute_family(name: str, run: RunData) -> FamilyResult:
    """Rows and tables of metric family (or study) ``name`` for one run (no file access; a run
    without the family's artifacts yields none). The stage graph's family nodes call this."""
    families()
    fam = METRIC_FAMILIES.get(name)
    if not all(run.has(a) for a in fam.reads):
        return FamilyResult()
    return fam.compute(run)


def ordered_claims() -> list[Claim]:
    load_families()
    return sorted((c for _, c in CLAIMS.items()), key=lambda c: (c.order, c.key))


# -- discovery --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Family:
    """A family's declaration (what its entry point names).

    name : the family's name; package : its import name (``__name__`` of the declaring
    package); metrics : metric family (and study) name -> module of ``package`` that registers
    it, so manifests are checked without importing them; pooled : pooled family name -> module;
    modules : the modules to import for everything else (macros, figures, claims, tables);
    templates, campaigns : folders of the package holding ``*.tex.j2`` templates and manifests.
    """

    name: str
    package: str
    metrics: dict[str, str] = field(default_factory=dict)
    pooled: dict[str, str] = field(default_factory=dict)
    modules: tuple[str, ...] = ()
    templates: str | None = None
    campaigns: str | None = None
    doc: str = ""

    def module(self, rel: str) -> str:
        return f"{self.package}.{rel}"

    def folder(self, rel: str | None) -> Path | None:
        if rel is None:
            return None
        spec = importlib.util.find_spec(self.package)
        if spec is None or not spec.submodule_search_locations:
            return None
        return Path(list(spec.submodule_search_locations)[0]) / rel


class FamilyError(RuntimeError):
    """A family that cannot be loaded or that registers what it does not declare (one line)."""




def families() -> dict[str, Family]:
    """Every declared family by name (entry points of ``isac.families``, sorted by name).

    Registers the declared metric and pooled family names lazily; imports only the declaring
    packages (which must stay light).
    """
    global _FAMILIES, _DISCOVERING
    if _FAMILIES is not None:
        return _FAMILIES
    _DISCOVERING = True
    try:
        _FAMILIES = _discover()
    finally:
        _DISCOVERING = False
    return _FAMILIES


def _discover() -> dict[str, Family]:
    found: dict[str, Family] = {}
    for ep in sorted(metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
        try:
            fam = ep.load()
        except Exception as exc:  # a broken plug-in: one line naming it
            raise FamilyError(f"family {ep.name!r} ({ep.value}): cannot be loaded ({type(exc).__name__}: {exc})") \
                from None
        if not isinstance(fam, Family):
            raise FamilyError(f"family {ep.name!r} ({ep.value}): not an isac_cli.plugins.Family")
        if fam.name in found:
            raise FamilyError(f"family {fam.name!r} is declared twice ({found[fam.name].package}, {fam.package})")
        found[fam.name] = fam
    if "transit" not in found:
        raise FamilyError("no built-in families among the installed entry points (group isac.families); "
                          "reinstall the package: pip install -e .")
    for fam in found.values():
        for reg, table in ((METRIC_FAMILIES, fam.metrics), (POOLED_FAMILIES, fam.pooled)):
            for name, mod in table.items():
                if name in reg and reg.owner(name) not in (None, fam.module(mod)):
                    raise FamilyError(f"{reg.what} {name!r} is declared by two families "
                                      f"({reg.owner(name)}, {fam.module(mod)})")
                reg.register_lazy(name, fam.module(mod))
    return found


def load_families() -> dict[str, Family]:
    """Import every module of every family: all metric families, studies, pooled families, macro
    families, figures, claims and report tables registered. Idempotent."""
    global _LOADED, _DISCOVERING
    fams = families()
    if _LOADED:
        return fams
    _DISCOVERING = True
    try:
        _load_modules(fams)
    finally:
        _DISCOVERING = False
    _LOADED = True
    return fams


def _load_modules(fams: dict[str, Family]) -> None:
    for fam in fams.values():
        for mod in sorted({*fam.metrics.values(), *fam.pooled.values(), *fam.modules}):
            try:
                importlib.import_module(fam.module(mod))
            except ImportError as exc:
                raise FamilyError(f"family {fam.name!r}: module {fam.module(mod)} cannot be imported ({exc})") \
                    from None
        for reg, table in ((METRIC_FAMILIES, fam.metrics), (POOLED_FAMILIES, fam.pooled)):
            for name in table:
                try:
                    reg.get(name)
                except RegistryError:
                    raise FamilyError(f"family {fam.name!r} declares {reg.what} {name!r}, which "
                                      f"{fam.module(table[name])} does not register") from None


def template_dirs() -> list[Path]:
    """The ``templates`` folders of every family that ships templates (sorted by family)."""
    return [d for f in families().values() if (d := f.folder(f.templates)) is not None and d.is_dir()]

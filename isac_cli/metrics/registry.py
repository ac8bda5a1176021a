"""Metric-family registry: ``aggregate`` runs, per run, every family its manifest lists.

A family is a function of a :class:`RunData` (the run's record, resolved configuration and
whatever artifact tables it has) returning a :class:`FamilyResult`: tidy rows
``{metric, value | text, pair, target}`` plus optional per-CPI tables for figures. It declares
the artifacts it reads; a run lacking one gets no rows from that family (and says why).

Registering a new family is one decorator; a manifest opts in with ``metrics: {families: [...]}``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

if TYPE_CHECKING:  # annotations only: `isac validate` must not import pandas
    import pandas as pd

from ..determinism import compute_boundary
from ..registry import Registry

POOLED_PAIR = -1  # pair id of rows pooled over every pair
POOLED_TARGET = "*"  # target name of rows pooled over every target (or not target-specific)


@dataclass
class RunData:
    """One run as the metric families see it (no file access: tables are handed in).

    record : the run.yaml mapping; config : its resolved RunConfig; tables : artifact name ->
    DataFrame loader (called lazily, once).
    """

    record: dict
    config: object
    loaders: dict[str, Callable[[], pd.DataFrame]]
    _cache: dict = field(default_factory=dict)

    def has(self, name: str) -> bool:
        return name in self.loaders

    def table(self, name: str) -> pd.DataFrame:
        if name not in self._cache:
            self._cache[name] = self.loaders[name]()
        return self._cache[name]


@dataclass
class FamilyResult:
    rows: list[dict] = field(default_factory=list)
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)

    def add(self, metrics: dict, pair: int = POOLED_PAIR, target: str = POOLED_TARGET) -> None:
        for k, v in metrics.items():
            self.rows.append({"metric": k, "value": v, "pair": int(pair), "target": str(target)})


@dataclass(frozen=True)
class MetricFamily:
    name: str
    reads: tuple[str, ...]
    compute: Callable[[RunData], FamilyResult]
    doc: str = ""


METRIC_FAMILIES: Registry[MetricFamily] = Registry("metric family")


def metric_family(name: str, reads: tuple[str, ...]):
    """Decorator registering ``compute(run: RunData) -> FamilyResult`` as family ``name``."""

    def deco(fn):
        METRIC_FAMILIES.register(name, MetricFamily(name, tuple(reads), fn, (fn.__doc__ or "").strip()))
        return fn

    return deco


@compute_boundary
def compute_family(name: str, run: RunData) -> FamilyResult:
    """Rows of one family for one run; a run without the family's artifacts yields none."""
    fam = METRIC_FAMILIES.get(name)
    if not all(run.has(a) for a in fam.reads):
        return FamilyResult()
    return fam.compute(run)


# Every family by name, imported on first use: `isac validate` checks a manifest's family names
# without importing the families' heavy modules; a new family is one line here.
for _name, _module in {
    "measurement": "isac_cli.metrics.families", "tracking": "isac_cli.metrics.families",
    "identity": "isac_cli.metrics.identity",  # IDF1, CLEAR-MOT identity switches
    "detector_pfa": "isac_cli.metrics.detector", "detector_pd": "isac_cli.metrics.detector",
    "cfar_compare": "isac_cli.metrics.detector",  # detector characterization
    "upa_angles": "isac_cli.studies.upa", "upa_coherence": "isac_cli.studies.upa", "upa_ideal": "isac_cli.studies.upa",
    "altitude_bias": "isac_cli.studies.upa", "altitude": "isac_cli.studies.altitude",
    "fusion": "isac_cli.studies.multistatic",  # altitude studies
    "link": "isac_cli.studies.link",  # loaded link (and its pooled idle/load differences)
    "latency": "isac_cli.live.metrics",  # live plane
}.items():
    METRIC_FAMILIES.register_lazy(_name, _module)

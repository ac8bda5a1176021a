"""Metric-family registry: ``aggregate`` runs, per run, every family its manifest lists.

A family is a function of a :class:`RunData` (the run's record, resolved configuration and
whatever artifact tables it has) returning a :class:`FamilyResult`: tidy rows
``{metric, value | text, pair, target}`` plus optional per-CPI tables for figures. It declares
the artifacts it reads; a run lacking one gets no rows from that family (and says why).

Registering a new family is one decorator; a manifest opts in with ``metrics: {families: [...]}``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import pandas as pd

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


def compute_family(name: str, run: RunData) -> FamilyResult:
    """Rows of one family for one run; a run without the family's artifacts yields none."""
    fam = METRIC_FAMILIES.get(name)
    if not all(run.has(a) for a in fam.reads):
        return FamilyResult()
    return fam.compute(run)


# the built-in families register on import
from . import families  # noqa: E402,F401
from . import detector  # noqa: E402,F401  (detector characterization: detector_pfa, detector_pd, cfar_compare)
from ..studies import upa, multistatic  # noqa: E402,F401  (altitude studies: upa_angles, upa_coherence, altitude, ...)
from . import identity  # noqa: E402,F401  (IDF1, CLEAR-MOT identity switches: identity)
from ..live import metrics as _live_metrics  # noqa: E402,F401  (live plane: latency)
from ..studies import link  # noqa: E402,F401  (loaded link: link family, paired idle/load differences)

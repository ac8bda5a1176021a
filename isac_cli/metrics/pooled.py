"""Campaign-level ("pooled") metric families: one computation over all runs of a campaign.

Some results are not a function of one run: a threshold learned on the pooled target-absent
histogram of several seeds and applied to others, or a ROC whose false-alarm axis comes from
target-absent runs and whose detection axis comes from target-present runs (paper Appendix
Detector characterization, CFAR comparison). A pooled family is registered under the same
name as a per-run family (:mod:`isac_cli.metrics.registry`); for every campaign whose runs list
that name in ``metrics.families`` it is called once with those runs and returns a
:class:`~isac_cli.metrics.registry.FamilyResult`. Its rows go to the tidy table with
``configuration = POOLED_CONFIGURATION`` and ``seed = POOLED_SEED``, so a macro family reads them
like any other (``macro_family(..., configuration="_pooled")``).

Wiring (``report/aggregate.py``, the loop over runs that builds the tidy rows)::

    from ..metrics.pooled import pooled_rows, wants_pooled
    ...
        rows.extend(tidy_rows(run))
        if wants_pooled(run):
            pooled_runs.append(run)       # pooled_runs = [] before the loop
    rows.extend(pooled_rows(pooled_runs))  # after the loop
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable

import numpy as np

from ..determinism import compute_boundary
from ..registry import Registry

if TYPE_CHECKING:  # no runtime import: metric modules imported by .registry import this one
    from .registry import FamilyResult, RunData

POOLED_CONFIGURATION = "_pooled"
POOLED_SEED = -1

POOLED_FAMILIES: Registry[Callable[[list["RunData"]], "FamilyResult"]] = Registry("pooled metric family")


def pooled_family(name: str):
    """Decorator registering ``compute(runs: list[RunData]) -> FamilyResult`` as pooled family ``name``."""

    def deco(fn):
        POOLED_FAMILIES.register(name, fn)
        return fn

    return deco


def wants_pooled(run: "RunData") -> bool:
    """Whether a run lists a family that has a pooled counterpart (only those are kept)."""
    return any(f in POOLED_FAMILIES for f in run.config.metrics.families)


@compute_boundary
def pooled_rows(runs: list["RunData"]) -> list[dict]:
    """Tidy rows of every pooled family over the runs of each campaign that lists it.

    Campaigns and families are visited in sorted order and runs in (configuration, seed) order,
    so the rows are a pure function of the artifacts.
    """
    by_campaign: dict[str, list[RunData]] = {}
    for r in runs:
        by_campaign.setdefault(r.record["campaign"], []).append(r)
    rows = []
    for camp in sorted(by_campaign):
        runs_c = sorted(by_campaign[camp], key=lambda r: (r.record["configuration"], int(r.record["seed"])))
        names = sorted({f for r in runs_c for f in r.config.metrics.families if f in POOLED_FAMILIES})
        for name in names:
            sel = [r for r in runs_c if name in r.config.metrics.families]
            res = POOLED_FAMILIES.get(name)(sel)
            for row in res.rows:
                v = row["value"]
                num = isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool)
                rows.append({"campaign": camp, "configuration": POOLED_CONFIGURATION, "seed": POOLED_SEED,
                             "family": name, "pair": row["pair"], "target": row["target"], "metric": row["metric"],
                             "value": float(v) if num else np.nan, "text": "" if num else str(v)})
    return rows

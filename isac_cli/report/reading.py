"""What figures read: the runs' stored artifacts and family results, hash-verified.

A figure never computes a node: it reads the tables its families stored when the run was
computed (``metrics.<family>.parquet`` and ``metrics.<family>.<table>.parquet`` of each run;
``_pooled/<family>/`` of a campaign), through the same verified loads as ``isac aggregate``.
"""

from __future__ import annotations

from pathlib import Path

from ..campaign import store
import numpy as np

from ..plugins import POOLED_TARGET, FamilyResult, RunData

COL_W = 3.5  # column width [in]


def seed_dirs(out: Path, campaign: str, configuration: str) -> list[Path]:
    """Run directories of every seed of (campaign, configuration), in seed order."""
    return store.seed_dirs(Path(out), campaign, configuration)


def run_dir(out: Path, campaign: str, configuration: str = "baseline", seed: int | None = None) -> Path:
    """The run directory of ``seed`` (the first seed by default); FileNotFoundError if none."""
    dirs = seed_dirs(out, campaign, configuration)
    if seed is not None:
        dirs = [d for d in dirs if d.name == store.seed_name(seed)]
    if not dirs:
        raise FileNotFoundError(f"{store.configuration_dir(Path(out), campaign, configuration)}: no runs "
                                f"(run `isac run campaigns/{campaign}.yaml` first)")
    return dirs[0]


def campaign_run_dirs(out: Path, campaign: str) -> list[Path]:
    """Every run directory of a campaign (configuration, then seed order)."""
    return store.campaign_run_dirs(Path(out), campaign)


def load_run(d: Path) -> RunData:
    """A run directory as :class:`RunData`, every artifact checked against its ``run.yaml``."""
    return store.load_run(Path(d))


def family_result(d: Path, family: str) -> FamilyResult:
    """The rows and tables family ``family`` stored for the run at ``d`` (verified)."""
    return store.load_family_result(Path(d), family)


def pooled_result(out: Path, campaign: str, family: str) -> FamilyResult:
    """The rows and tables of pooled family ``family`` over ``campaign``'s runs (verified)."""
    return store.load_pooled_result(Path(out), campaign, family)


def metric_values(dirs, family: str, target: str = POOLED_TARGET) -> dict[str, np.ndarray]:
    """``{metric: values}`` that family ``family`` stored for ``target`` in the runs at ``dirs``,
    in their order (every pair's row; text-valued metrics such as verdicts left out)."""
    vals: dict[str, list] = {}
    for d in dirs:
        for r in family_result(d, family).rows:
            if r["target"] == target and isinstance(r["value"], (int, float)):
                vals.setdefault(r["metric"], []).append(r["value"])
    return {k: np.asarray(v, float) for k, v in vals.items()}

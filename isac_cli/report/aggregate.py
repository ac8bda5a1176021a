"""``isac aggregate``: every run under ``outputs/runs`` -> tidy metric tables.

Per run, the metric families its manifest lists (``metrics.families``) are computed from
whatever artifacts the run has. Tidy columns: campaign, configuration, seed, family, pair,
target, metric, value (float), text (verdicts). The resolved configuration of every
(campaign, configuration) goes to ``configs.yaml`` beside the tables, so templates read
configuration values from the manifests, not from metrics.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from ..campaign.store import write_parquet, write_text
from ..config import RunConfig
from ..metrics.registry import FamilyResult, RunData, compute_family

TIDY_COLUMNS = ["campaign", "configuration", "seed", "family", "pair", "target", "metric", "value", "text"]


def run_dirs(runs_root: Path) -> list[Path]:
    return sorted(p.parent for p in Path(runs_root).glob("*/*/seed-*/run.yaml"))


def load_run(d: Path) -> RunData:
    """A run directory as :class:`RunData`: its record, configuration and every Parquet table."""
    d = Path(d)
    rec = yaml.safe_load((d / "run.yaml").read_text())
    loaders = {p.stem: partial(pd.read_parquet, p) for p in sorted(d.glob("*.parquet"))}
    return RunData(rec, RunConfig.model_validate(rec["config"]), loaders)


def families_of_run(run: RunData) -> dict[str, FamilyResult]:
    return {name: compute_family(name, run) for name in run.config.metrics.families}


def tidy_rows(run: RunData) -> list[dict]:
    rec = run.record
    rows = []
    for fam, res in families_of_run(run).items():
        for r in res.rows:
            v = r["value"]
            num = isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool)
            rows.append({"campaign": rec["campaign"], "configuration": rec["configuration"], "seed": int(rec["seed"]),
                         "family": fam, "pair": r["pair"], "target": r["target"], "metric": r["metric"],
                         "value": float(v) if num else np.nan, "text": "" if num else str(v)})
    return rows


def tidy(runs_root: Path) -> pd.DataFrame:
    rows = []
    for d in run_dirs(runs_root):
        rows.extend(tidy_rows(load_run(d)))
    return pd.DataFrame(rows, columns=TIDY_COLUMNS)


def configs(runs_root: Path) -> dict:
    """``{campaign: {configuration: resolved config}}`` from the run records (first seed)."""
    out: dict = {}
    for d in run_dirs(runs_root):
        rec = yaml.safe_load((d / "run.yaml").read_text())
        out.setdefault(rec["campaign"], {}).setdefault(rec["configuration"], rec["config"])
    return out


def summarise(t: pd.DataFrame) -> pd.DataFrame:
    """Mean, sample std, sum, min, max and N over seeds per (campaign, configuration, pair, target, metric)."""
    cols = ["campaign", "configuration", "family", "pair", "target", "metric"]
    if not len(t):
        return pd.DataFrame(columns=cols + ["mean", "std", "sum", "min", "max", "n"])
    num = t[t.text == ""]
    g = num.groupby(cols).value
    return g.agg(mean="mean", std=lambda v: v.std(ddof=1) if len(v) > 1 else 0.0, sum="sum", min="min", max="max",
                 n="count").reset_index()


def write_tables(runs_root: Path, out_dir: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    t = tidy(runs_root)
    s = summarise(t)
    out_dir = Path(out_dir)
    write_parquet(t, out_dir / "metrics.parquet")
    write_text(t.to_csv(index=False), out_dir / "metrics.csv")
    write_parquet(s, out_dir / "summary.parquet")
    write_text(s.to_csv(index=False), out_dir / "summary.csv")
    write_text(yaml.safe_dump(configs(runs_root), sort_keys=False), out_dir / "configs.yaml")
    return t, s

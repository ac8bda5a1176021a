"""``isac aggregate``: every run under ``outputs/runs`` -> tidy metric tables."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from ..campaign.store import write_parquet, write_text
from ..metrics.run_metrics import run_metrics


def run_dirs(runs_root: Path) -> list[Path]:
    return sorted(p.parent for p in Path(runs_root).glob("*/*/seed-*/run.yaml"))


def load_run(d: Path) -> dict:
    rec = yaml.safe_load((d / "run.yaml").read_text())
    tables = {n: pd.read_parquet(d / f"{n}.parquet") for n in ("truth", "detections", "tracks") if (d / f"{n}.parquet").exists()}
    return {"record": rec, **tables}


def metrics_of_run(d: Path) -> tuple[dict, dict, dict]:
    run = load_run(d)
    rec = run["record"]
    use_el = rec["config"]["tracker"]["kind"] == "3d" and run["detections"].elevation_deg.notna().any()
    scal, per_cpi = run_metrics(run["truth"], run["detections"], run.get("tracks"), 4 if use_el else 3)
    return rec, scal, per_cpi


def tidy(runs_root: Path) -> pd.DataFrame:
    """Long table: campaign, configuration, seed, metric, value (float), text (verdicts)."""
    rows = []
    for d in run_dirs(runs_root):
        rec, scal, _ = metrics_of_run(d)
        for k, v in scal.items():
            num = isinstance(v, (int, float, np.floating)) and not isinstance(v, bool)
            rows.append({"campaign": rec["campaign"], "configuration": rec["configuration"], "seed": int(rec["seed"]),
                         "metric": k, "value": float(v) if num else np.nan, "text": "" if num else str(v)})
        rows.append({"campaign": rec["campaign"], "configuration": rec["configuration"], "seed": int(rec["seed"]),
                     "metric": "bridging_horizon_s", "value": float(rec["config"]["tracker"]["bridging"]["horizon_s"]),
                     "text": ""})
    return pd.DataFrame(rows, columns=["campaign", "configuration", "seed", "metric", "value", "text"])


def summarise(t: pd.DataFrame) -> pd.DataFrame:
    """Mean, sample std, sum, min, max and N over seeds per (campaign, configuration, metric)."""
    num = t[t.text == ""]
    g = num.groupby(["campaign", "configuration", "metric"]).value
    s = g.agg(mean="mean", std=lambda v: v.std(ddof=1) if len(v) > 1 else 0.0, sum="sum", min="min", max="max",
              n="count").reset_index()
    return s


def write_tables(runs_root: Path, out_dir: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    t = tidy(runs_root)
    s = summarise(t) if len(t) else pd.DataFrame(columns=["campaign", "configuration", "metric", "mean", "std",
                                                            "sum", "min", "max", "n"])
    out_dir = Path(out_dir)
    write_parquet(t, out_dir / "metrics.parquet")
    write_text(t.to_csv(index=False), out_dir / "metrics.csv")
    write_parquet(s, out_dir / "summary.parquet")
    write_text(s.to_csv(index=False), out_dir / "summary.csv")
    return t, s

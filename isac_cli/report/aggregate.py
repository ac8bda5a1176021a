"""``isac aggregate``: every run under ``outputs/runs`` -> tidy metric tables.

Per run, the metric families its manifest lists (``metrics.families``) are computed from
whatever artifacts the run has. Tidy columns: campaign, configuration, seed, family, pair,
target, metric, value (float), text (verdicts). The resolved configuration of every
(campaign, configuration) goes to ``configs.yaml`` beside the tables, so templates read
configuration values from the manifests, not from metrics.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from ..campaign.store import (IntegrityError, bytes_hash, parquet_bytes, parse_run_record, parse_yaml_mapping,
                              read_parquet_bytes, write_bytes)
from ..config import RunConfig
from ..metrics.registry import FamilyResult, RunData, compute_family

TIDY_COLUMNS = ["campaign", "configuration", "seed", "family", "pair", "target", "metric", "value", "text"]


def run_dirs(runs_root: Path) -> list[Path]:
    return sorted(p.parent for p in Path(runs_root).glob("*/*/seed-*/run.yaml"))


def load_run(d: Path) -> RunData:
    """A run directory ``.../<campaign>/<configuration>/seed-<n>`` as :class:`RunData`, its
    artifacts checked against ``run.yaml`` (:func:`load_verified_run`): what the figures and
    the studies read is what aggregate and render-tex verified. Raises :class:`IntegrityError`."""
    d = Path(d)
    return load_verified_run(d, "/".join(d.parts[-3:]))[0]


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


def _parquet_loader(run_id: str, name: str, data: bytes):
    def load():
        try:
            return read_parquet_bytes(data)
        except Exception as exc:  # an unhashed (timing) table that does not parse
            raise IntegrityError(f"run {run_id}: {name} unreadable ({type(exc).__name__}); rerun `isac run`")

    return load


def load_verified_run(d: Path, run_id: str) -> tuple[RunData, dict[str, str]]:
    """A run as :class:`RunData`, every artifact its ``run.yaml`` lists checked against the
    sha256 recorded there (other tables, wall-clock ones, are read as they are), and the
    hashes of all it read (``{file name: sha256}``). Tables are parsed from
    the very bytes that were hashed. Raises :class:`IntegrityError` (one line) if the record is
    damaged or an artifact is missing or altered."""
    d = Path(d)
    data = (d / "run.yaml").read_bytes()
    read = {"run.yaml": bytes_hash(data)}
    rec, problem = parse_run_record(data)
    if rec is None:
        raise IntegrityError(f"run {run_id}: run.yaml {problem}; rerun `isac run`")
    if f"{rec['campaign']}/{rec['configuration']}/seed-{rec['seed']}" != run_id:
        raise IntegrityError(f"run {run_id}: run.yaml is the record of another run; rerun `isac run`")
    try:
        config = RunConfig.model_validate(rec["config"])
    except ValueError as exc:
        raise IntegrityError(f"run {run_id}: run.yaml configuration no longer valid "
                             f"({str(exc).splitlines()[0]}); rerun `isac run`")
    blobs = {}
    for name, h in rec["artifacts"].items():
        f = d / f"{name}.parquet"
        try:
            blobs[name] = f.read_bytes()
        except FileNotFoundError:
            raise IntegrityError(f"run {run_id}: {f.name} missing; rerun `isac run`") from None
        if bytes_hash(blobs[name]) != h:
            raise IntegrityError(f"run {run_id}: {f.name} altered since the run (hash mismatch); rerun `isac run`")
    for f in sorted(d.glob("*.parquet")):  # wall-clock tables (timing, live latency): unhashed, read as they are
        if f.stem not in blobs:
            blobs[f.stem] = f.read_bytes()
    loaders = {}
    for name in sorted(blobs):
        read[f"{name}.parquet"] = bytes_hash(blobs[name])
        loaders[name] = _parquet_loader(run_id, f"{name}.parquet", blobs[name])
    return RunData(rec, config, loaders), read


def _collect(runs_root: Path) -> tuple[pd.DataFrame, dict, dict]:
    """Tidy rows, resolved configs and ``{run id: {file: sha256}}`` of every verified run."""
    from ..metrics.pooled import pooled_rows, wants_pooled

    rows, confs, inputs, pooled_runs = [], {}, {}, []
    for d in run_dirs(runs_root):
        run_id = "/".join(d.relative_to(runs_root).parts)
        run, read = load_verified_run(d, run_id)
        rows.extend(tidy_rows(run))
        if wants_pooled(run):  # campaign-level families (calibration, ROC, paired differences)
            pooled_runs.append(run)
        rec = run.record
        confs.setdefault(rec["campaign"], {}).setdefault(rec["configuration"], rec["config"])
        inputs[run_id] = read
    rows.extend(pooled_rows(pooled_runs))
    return pd.DataFrame(rows, columns=TIDY_COLUMNS), confs, inputs


def tidy(runs_root: Path) -> pd.DataFrame:
    return _collect(Path(runs_root))[0]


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


INPUTS = "inputs.yaml"


def write_tables(runs_root: Path, out_dir: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Verify and tidy every run, then write the tables, ``configs.yaml`` and, last,
    ``inputs.yaml``: the sha256 of every file read (per run) and of every file written.
    Nothing is written if a run fails verification (:class:`IntegrityError`)."""
    runs_root, out_dir = Path(runs_root), Path(out_dir)
    t, confs, inputs = _collect(runs_root)
    s = summarise(t)
    outputs = {"metrics.parquet": parquet_bytes(t), "metrics.csv": t.to_csv(index=False).encode(),
               "summary.parquet": parquet_bytes(s), "summary.csv": s.to_csv(index=False).encode(),
               "configs.yaml": yaml.safe_dump(confs, sort_keys=False).encode()}
    for name, data in outputs.items():
        write_bytes(data, out_dir / name)
    record = {"runs": inputs, "outputs": {name: bytes_hash(data) for name, data in outputs.items()}}
    write_bytes(yaml.safe_dump(record, sort_keys=False).encode(), out_dir / INPUTS)
    return t, s


def read_metrics(metrics_dir: Path) -> tuple[pd.DataFrame, dict, dict[str, str]]:
    """``metrics.parquet`` and ``configs.yaml`` as ``isac aggregate`` last wrote them (checked
    against its ``inputs.yaml``), with their sha256; else :class:`IntegrityError` (one line)."""
    metrics_dir = Path(metrics_dir)
    rerun = "rerun `isac aggregate`"
    rec = parse_yaml_mapping((metrics_dir / INPUTS).read_bytes()) if (metrics_dir / INPUTS).exists() else None
    written = rec.get("outputs") if rec else None
    if not isinstance(written, dict):
        raise IntegrityError(f"{metrics_dir / INPUTS}: no record of what `isac aggregate` wrote; {rerun}")
    out, hashes = {}, {}
    for name in ("metrics.parquet", "configs.yaml"):
        f = metrics_dir / name
        try:
            data = f.read_bytes()
        except FileNotFoundError:
            raise IntegrityError(f"{f}: missing; {rerun}") from None
        hashes[name] = bytes_hash(data)
        if hashes[name] != written.get(name):
            raise IntegrityError(f"{f}: not what `isac aggregate` wrote (hash mismatch); {rerun}")
        try:
            out[name] = read_parquet_bytes(data) if name.endswith(".parquet") else yaml.safe_load(data.decode())
        except Exception as exc:
            raise IntegrityError(f"{f}: unreadable ({type(exc).__name__}); {rerun}") from None
    return out["metrics.parquet"], out["configs.yaml"] or {}, hashes

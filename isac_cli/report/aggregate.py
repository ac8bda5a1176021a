"""``isac aggregate``: gather every run's stored family rows into tidy metric tables.

Nothing is computed here: each run's family nodes stored their tidy rows when the run was
computed (``metrics.<family>.parquet`` in the run directory, listed and hashed in its
``run.yaml``), and each campaign's pooled nodes theirs (``runs/<campaign>/_pooled/<family>/``).
Gathering verifies every record and every file it reads against its sha256, concatenates the
rows and writes them with the seed statistics. Tidy columns: campaign, configuration, seed,
family, pair, target, metric, value (float), text (verdicts). The resolved configuration of
every (campaign, configuration) goes to ``configs.yaml`` beside the tables, so templates read
configuration values from the manifests, not from metrics.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from ..campaign import store
from ..campaign.store import (METRICS_PREFIX, IntegrityError, bytes_hash, parquet_bytes,
                              parse_yaml_mapping, read_parquet_bytes, write_bytes)
from ..plugins import POOLED_CONFIGURATION, POOLED_SEED

TIDY_COLUMNS = ["campaign", "configuration", "seed", "family", "pair", "target", "metric", "value", "text"]


def _tidy(frame: pd.DataFrame, campaign: str, configuration: str, seed: int, family: str) -> pd.DataFrame:
    return frame.assign(campaign=campaign, configuration=configuration, seed=int(seed), family=family)[TIDY_COLUMNS]


def tidy_frame(rows: list[dict], campaign: str, configuration: str, seed: int, family: str) -> pd.DataFrame:
    """A family's result rows as tidy rows of the gathered table (what a stored node yields)."""
    return _tidy(store.rows_frame(rows), campaign, configuration, seed, family)


class _Rows:
    """Stored rows tables with the ids of their run, concatenated once (Arrow, not per-frame pandas)."""

    def __init__(self):
        self.tables, self.ids = [], []

    def add(self, blob: bytes, campaign: str, configuration: str, seed: int, family: str) -> None:
        tb = pq.read_table(pa.BufferReader(blob))
        if tb.num_rows:
            self.tables.append(tb.select(["metric", "value", "text", "pair", "target"]))
            self.ids.append((campaign, configuration, int(seed), family, tb.num_rows))

    def frame(self) -> pd.DataFrame:
        if not self.tables:
            return pd.DataFrame(columns=TIDY_COLUMNS)
        rows = pa.concat_tables(self.tables).to_pandas()
        n = [i[4] for i in self.ids]
        for j, col in enumerate(("campaign", "configuration", "seed", "family")):
            rows[col] = np.repeat(np.array([i[j] for i in self.ids], dtype=np.int64 if col == "seed" else object), n)
        return rows[TIDY_COLUMNS].astype({"seed": "int64", "pair": "int64", "value": "float64"})


def _collect(out: Path, warn=None) -> tuple[pd.DataFrame, dict, dict]:
    """Tidy rows, resolved configs and ``{run or node id: {file: sha256}}`` of every verified run
    and pooled node under ``out``."""
    frames, confs, inputs, stale = _Rows(), {}, {}, []
    missing = store.incomplete_run_dirs(out)
    if missing:  # never gather around a hole: the tables would silently lack its rows
        raise IntegrityError(f"run {store.run_id_of(missing[0])}: no run.yaml (interrupted, failed or still being "
                             f"computed; {len(missing)} such run(s)); rerun `isac run` on its campaign or remove it")
    for d in store.all_run_dirs(out):
        rid = store.run_id_of(d)
        rec, data = store.read_verified_record(d, rid)
        read = {"run.yaml": bytes_hash(data)}
        listed = [f for f in rec["config"].get("metrics", {}).get("families", [])]
        have = {n[len(METRICS_PREFIX):] for n in rec["artifacts"] if n.startswith(METRICS_PREFIX) and n.count(".") == 1}
        if set(listed) - have:
            stale.append(rid)
        for fam in listed:
            if fam not in have:
                continue
            name = store.family_artifact(fam)
            blob = store.read_verified_artifact(d, rec, name, rid)
            read[f"{name}.parquet"] = bytes_hash(blob)
            frames.add(blob, rec["campaign"], rec["configuration"], rec["seed"], fam)
        confs.setdefault(rec["campaign"], {}).setdefault(rec["configuration"], rec["config"])
        inputs[rid] = read
    for d in store.pooled_dirs(out):
        rec = store.read_node_record(d)
        blob = store.read_node_artifact(d, rec, "rows")
        nid = f"{rec['campaign']}/{store.POOLED_DIR}/{d.name}"
        inputs[nid] = {store.NODE_RECORD: bytes_hash((d / store.NODE_RECORD).read_bytes()),
                       "rows.parquet": bytes_hash(blob)}
        conf = POOLED_CONFIGURATION + (f"_{rec['profile']}" if rec.get("profile") else "")
        frames.add(blob, rec["campaign"], conf, POOLED_SEED, rec["family"])
    if stale and warn:
        warn(f"{len(stale)} run(s) lack the stored results of a family their manifest lists (computed before "
             f"it was added, e.g. {stale[0]}): rerun `isac run` on their campaign")
    return frames.frame(), confs, inputs


def tidy(out: Path) -> pd.DataFrame:
    return _collect(Path(out))[0]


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


def _yaml(obj) -> bytes:
    """YAML bytes (:func:`isac_cli.campaign.store.dump_yaml`)."""
    return store.dump_yaml(obj).encode()


def write_tables(out: Path, out_dir: Path, warn=None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Gather and verify every run's rows, then write the tables, ``configs.yaml`` and, last,
    ``inputs.yaml``: the sha256 of every file read (per run) and of every file written.
    Nothing is written if a run fails verification (:class:`IntegrityError`)."""
    out, out_dir = Path(out), Path(out_dir)
    t, confs, inputs = _collect(out, warn)
    s = summarise(t)
    outputs = {"metrics.parquet": parquet_bytes(t), "metrics.csv": t.to_csv(index=False).encode(),
               "summary.parquet": parquet_bytes(s), "summary.csv": s.to_csv(index=False).encode(),
               "configs.yaml": _yaml(confs)}
    for name, data in outputs.items():
        write_bytes(data, out_dir / name)
    record = {"runs": inputs, "outputs": {name: bytes_hash(data) for name, data in outputs.items()}}
    write_bytes(_yaml(record), out_dir / INPUTS)
    return t, s


def read_metrics(metrics_dir: Path) -> tuple[pd.DataFrame, dict, dict[str, str]]:
    """``metrics.parquet`` and ``configs.yaml`` as ``isac aggregate`` last wrote them (checked
    against its ``inputs.yaml``), with their sha256; else :class:`IntegrityError` (one line)."""
    metrics_dir = Path(metrics_dir)
    rerun = "rerun `isac aggregate`"
    present = (metrics_dir / INPUTS).exists()
    rec = parse_yaml_mapping((metrics_dir / INPUTS).read_bytes()) if present else None
    written = rec.get("outputs") if rec else None
    if not isinstance(written, dict):
        why = "unreadable (not the record `isac aggregate` writes)" if present else \
            "no record of what `isac aggregate` wrote"
        raise IntegrityError(f"{metrics_dir / INPUTS}: {why}; {rerun}")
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
            out[name] = read_parquet_bytes(data) if name.endswith(".parquet") else store.load_yaml(data.decode())
        except Exception as exc:
            raise IntegrityError(f"{f}: unreadable ({type(exc).__name__}); {rerun}") from None
    return out["metrics.parquet"], out["configs.yaml"] or {}, hashes

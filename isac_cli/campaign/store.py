"""Artifact store: atomic writes, content hashes, file locks and the per-stage cache."""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

import pandas as pd
import yaml

from ..plugins import METRICS_PREFIX, POOLED_CONFIGURATION, family_artifact, frame_rows  # noqa: F401  (the layout)
from ..yamlio import dump_yaml, load_yaml  # noqa: F401  (the steps find them here)

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no inter-process locking
    fcntl = None


class IntegrityError(Exception):
    """A file on disk is not what its record says it is (one-line message)."""


def canonical_hash(obj) -> str:
    """sha256 of the canonical JSON of ``obj`` (sorted keys), first 16 hex digits."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


def file_hash(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def bytes_hash(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def warn(msg: str) -> None:
    """One line on stderr."""
    print(f"warning: {msg}", file=sys.stderr, flush=True)


def parquet_bytes(df: pd.DataFrame) -> bytes:
    """``df`` as Parquet (the bytes :func:`write_parquet` writes)."""
    buf = io.BytesIO()
    df.to_parquet(buf, index=False, engine="pyarrow")
    return buf.getvalue()


def read_parquet_bytes(data: bytes) -> pd.DataFrame:
    return pd.read_parquet(io.BytesIO(data), engine="pyarrow")


def parse_yaml_mapping(data: bytes) -> dict | None:
    """The mapping a YAML document holds, or None if it is not UTF-8 YAML or holds anything else."""
    try:
        obj = load_yaml(data.decode("utf-8"))
    except (UnicodeDecodeError, yaml.YAMLError):
        return None
    return obj if isinstance(obj, dict) else None


def read_yaml_mapping(path: Path) -> dict | None:
    """A YAML file holding a mapping, or None if it is missing, unreadable or holds anything else."""
    try:
        return parse_yaml_mapping(Path(path).read_bytes())
    except OSError:
        return None


RECORD_HASH = "record_sha256"
INCOMPLETE = "incomplete"  # run.yaml live section: why a live run is not a complete run
LEGACY_RECORD = "written before records carried a digest"  # recomputed without a warning
RUN_RECORD_KEYS = {"campaign": str, "configuration": str, "seed": int, "stage_keys": dict, "artifacts": dict,
                   "config": dict, "scene": dict}


def record_digest(rec: dict) -> str:
    """sha256 of a record's canonical JSON, its own digest field left out."""
    body = {k: v for k, v in rec.items() if k != RECORD_HASH}
    return hashlib.sha256(json.dumps(body, sort_keys=True, default=str).encode()).hexdigest()


def read_run_record(path: Path) -> tuple[dict | None, str | None]:
    """``(record, None)`` for an intact ``run.yaml``, else ``(None, what is wrong)``."""
    try:
        return parse_run_record(Path(path).read_bytes())
    except OSError as exc:
        return None, f"unreadable ({exc.strerror})"


def parse_run_record(data: bytes) -> tuple[dict | None, str | None]:
    rec = parse_yaml_mapping(data)
    if rec is None:
        return None, "unreadable or not a run record"
    if any(not isinstance(rec.get(k), t) for k, t in RUN_RECORD_KEYS.items()) or \
            not all(isinstance(h, str) for h in rec["artifacts"].values()):
        return None, "not a complete run record"
    if RECORD_HASH not in rec:
        return None, LEGACY_RECORD
    if rec[RECORD_HASH] != record_digest(rec):
        return None, "truncated or edited (record digest mismatch)"
    return rec, None


@contextlib.contextmanager
def file_lock(path: Path, on_wait=None):
    """Exclusive ``flock`` on ``path`` (created if needed) for the ``with`` block; yields whether
    another holder had to be waited for (``on_wait()`` is called first). The kernel releases
    the lock when its holder dies; lock files are never removed (that would race)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        waited = False
        if fcntl is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                if on_wait:
                    on_wait()
                fcntl.flock(fd, fcntl.LOCK_EX)
                waited = True
        yield waited
    finally:
        os.close(fd)


def _umask() -> int:
    """The process's file-mode creation mask, read without changing it where Linux shows it
    (``os.umask`` sets while it reads: another thread creating a file in between would get 0)."""
    try:
        with open("/proc/self/status") as fh:
            for ln in fh:
                if ln.startswith("Umask:"):
                    return int(ln.split()[1], 8)
    except OSError:
        pass
    old = os.umask(0o022)
    os.umask(old)
    return old


def _atomic(path: Path, write) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:  # mkstemp makes the file 0600; the artifact gets the mode an ordinary open() would give
        os.fchmod(fd, 0o666 & ~_umask())
    finally:
        os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_parquet(df: pd.DataFrame, path: Path) -> None:
    """Write ``df`` to ``path`` via a temporary file and an atomic rename."""
    _atomic(Path(path), lambda tmp: df.to_parquet(tmp, index=False, engine="pyarrow"))


def write_bytes(data: bytes, path: Path) -> None:
    def w(tmp):
        with open(tmp, "wb") as fh:
            fh.write(data)

    _atomic(Path(path), w)


def write_yaml(obj, path: Path) -> None:
    def w(tmp):
        with open(tmp, "w") as fh:
            fh.write(dump_yaml(obj))

    _atomic(Path(path), w)


def write_text(text: str, path: Path) -> None:
    def w(tmp):
        with open(tmp, "w") as fh:
            fh.write(text)

    _atomic(Path(path), w)


def copy_atomic(src: Path, dst: Path) -> None:
    _atomic(Path(dst), lambda tmp: shutil.copyfile(src, tmp))


class StageCache:
    """``<root>/<stage>/<key>/<artifact>.parquet``; an entry counts once its ``done`` marker exists.

    The marker (written last) is YAML recording the sha256 of every artifact of the entry, so a
    reused entry is checked against it: a truncated, altered or missing file is recomputed.
    """

    MARKER = "done"

    def __init__(self, root: Path):
        self.root = Path(root)

    def entry(self, stage: str, key: str) -> Path:
        return self.root / stage / key

    def lock(self, stage: str, key: str):
        """Inter-process lock of one entry (held while it is checked, read or computed)."""
        return file_lock(self.entry(stage, key) / ".lock")

    def has(self, stage: str, key: str) -> bool:
        return (self.entry(stage, key) / self.MARKER).exists()

    def put(self, stage: str, key: str, tables: dict[str, pd.DataFrame]) -> dict[str, bytes]:
        """Write the entry (marker last); returns each artifact's Parquet bytes."""
        return self.put_bytes(stage, key, {name: parquet_bytes(df) for name, df in tables.items()})

    def put_bytes(self, stage: str, key: str, blobs: dict[str, bytes]) -> dict[str, bytes]:
        """Write an entry of already-serialised artifacts (marker last)."""
        d = self.entry(stage, key)
        for name, data in blobs.items():
            write_bytes(data, d / f"{name}.parquet")
        write_yaml({"key": key, "artifacts": {n: bytes_hash(b) for n, b in blobs.items()}}, d / self.MARKER)
        return blobs

    def load(self, stage: str, key: str, names=None) -> tuple[dict[str, tuple[pd.DataFrame, bytes]] | None, str | None]:
        """``({name: (table, bytes)}, None)`` for a whole, verified entry; ``(None, None)`` if there
        is none; ``(None, problem)`` if it is damaged (``problem`` names the file). ``names``: the
        artifacts expected (None: every artifact the marker records, a node whose outputs are
        what it returned)."""
        d = self.entry(stage, key)
        marker = d / self.MARKER
        if not marker.exists():
            return None, None
        with contextlib.suppress(OSError):
            if marker.read_bytes() == key.encode():  # an entry from before markers had hashes
                return None, None
        rec = read_yaml_mapping(marker)
        hashes = rec.get("artifacts") if rec else None
        if not isinstance(hashes, dict) or rec.get("key") != key:
            return None, f"{marker}: not a valid cache marker (no artifact hashes)"
        out = {}
        for n in (sorted(hashes) if names is None else names):
            p = d / f"{n}.parquet"
            if n not in hashes:
                return None, f"{p}: not recorded in {marker}"
            try:
                data = p.read_bytes()
            except FileNotFoundError:
                return None, f"{p}: missing from the cache entry"
            except OSError as exc:
                return None, f"{p}: unreadable ({exc.strerror})"
            if bytes_hash(data) != hashes[n]:
                return None, f"{p}: altered or truncated (hash mismatch)"
            try:
                out[n] = (read_parquet_bytes(data), data)
            except Exception as exc:  # recorded hash, yet unparseable: still not to be trusted
                return None, f"{p}: unreadable Parquet ({type(exc).__name__})"
        return out, None

    def get(self, stage: str, key: str, names) -> dict[str, pd.DataFrame]:
        got, problem = self.load(stage, key, names)
        if got is None:
            raise IntegrityError(problem or f"{self.entry(stage, key)}: no cache entry")
        return {n: df for n, (df, _) in got.items()}


# -- the run-directory layout (the one place it is spelled out) -------------------------------------
RUNS, CACHE = "runs", "cache"
POOLED_DIR = "_pooled"  # runs/<campaign>/_pooled/<family>/: a campaign's pooled-family node
NODE_RECORD = "node.yaml"


SEED_PREFIX = "seed-"


def seed_name(seed: int) -> str:
    return f"{SEED_PREFIX}{int(seed)}"


def run_id(campaign: str, configuration: str, seed: int) -> str:
    """``<campaign>/<configuration>/seed-<seed>``: how a run is named in messages and records."""
    return f"{campaign}/{configuration}/{seed_name(seed)}"


def runs_root(out: Path) -> Path:
    return Path(out) / RUNS


def cache_root(out: Path) -> Path:
    return Path(out) / CACHE


def configuration_dir(out: Path, campaign: str, configuration: str) -> Path:
    return runs_root(out) / campaign / configuration


def run_dir(out: Path, campaign: str, configuration: str, seed: int) -> Path:
    """``<out>/runs/<campaign>/<configuration>/seed-<seed>/``: one run's artifacts and run.yaml."""
    return configuration_dir(out, campaign, configuration) / seed_name(seed)


def _seed_of(d: Path) -> int:
    try:
        return int(d.name.removeprefix(SEED_PREFIX))
    except ValueError:
        return 1 << 62


def seed_dirs(out: Path, campaign: str, configuration: str) -> list[Path]:
    """The run directories of (campaign, configuration) that hold a run.yaml, in seed order."""
    base = configuration_dir(out, campaign, configuration)
    return sorted((d for d in base.glob(f"{SEED_PREFIX}*") if (d / "run.yaml").exists()), key=_seed_of)


def campaign_run_dirs(out: Path, campaign: str) -> list[Path]:
    """Every run directory of a campaign: configurations by name, then seeds in order."""
    base = runs_root(out) / campaign
    confs = sorted(p.name for p in base.iterdir() if p.is_dir() and p.name != POOLED_DIR) if base.is_dir() else []
    return [d for c in confs for d in seed_dirs(out, campaign, c)]


def all_run_dirs(out: Path) -> list[Path]:
    """Every run directory under ``<out>/runs`` (campaign, configuration, seed order)."""
    root = runs_root(out)
    camps = sorted(p.name for p in root.iterdir() if p.is_dir()) if root.is_dir() else []
    return [d for c in camps for d in campaign_run_dirs(out, c)]


def incomplete_run_dirs(out: Path) -> list[Path]:
    """Run directories without a ``run.yaml``: a run interrupted, failed or still being computed
    (its record is written last)."""
    root = runs_root(out)
    return sorted(d for d in root.glob(f"*/*/{SEED_PREFIX}*") if d.is_dir() and not (d / "run.yaml").exists()
                  and d.parent.name != POOLED_DIR)


def run_id_of(d: Path) -> str:
    """The run id a run directory stands for (its last three path parts)."""
    return "/".join(Path(d).parts[-3:])


def pooled_dir(out: Path, campaign: str, family: str) -> Path:
    return runs_root(out) / campaign / POOLED_DIR / family


def pooled_dirs(out: Path) -> list[Path]:
    """Every pooled-family node directory holding a record (campaign, family order)."""
    return sorted(p.parent for p in runs_root(out).glob(f"*/{POOLED_DIR}/*/{NODE_RECORD}"))


# -- tidy rows of a family, as stored --------------------------------------------------------------
ROW_COLUMNS = ["metric", "value", "text", "pair", "target"]


def rows_frame(rows: list[dict]) -> pd.DataFrame:
    """A family's rows as a table: numeric values in ``value``, text verdicts in ``text``."""
    import numpy as np

    out = []
    for r in rows:
        v = r["value"]
        num = isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool)
        out.append({"metric": str(r["metric"]), "value": float(v) if num else float("nan"),
                    "text": "" if num else str(v), "pair": int(r["pair"]), "target": str(r["target"])})
    df = pd.DataFrame(out, columns=ROW_COLUMNS)
    return df.astype({"metric": object, "value": "float64", "text": object, "pair": "int64", "target": object})


# -- verified reads of a run (what every reader after `isac run` uses) -------------------------------
def read_verified_record(d: Path, expected_id: str | None = None) -> tuple[dict, bytes]:
    """A run directory's intact ``run.yaml`` (its own digest checked) and its bytes; raises
    :class:`IntegrityError` (one line) otherwise."""
    d = Path(d)
    rid = expected_id or run_id_of(d)
    try:
        data = (d / "run.yaml").read_bytes()
    except FileNotFoundError:
        raise IntegrityError(f"run {rid}: run.yaml missing; rerun `isac run`") from None
    rec = parse_yaml_mapping(data)
    problem = None
    if rec is None:
        problem = "unreadable or not a run record"
    elif any(not isinstance(rec.get(k), t) for k, t in RUN_RECORD_KEYS.items()) or \
            not all(isinstance(h, str) for h in rec["artifacts"].values()):
        problem = "not a complete run record"
    elif RECORD_HASH not in rec:
        problem = LEGACY_RECORD
    elif rec[RECORD_HASH] != record_digest(rec):
        problem = "truncated or edited (record digest mismatch)"
    if problem:
        raise IntegrityError(f"run {rid}: run.yaml {problem}; rerun `isac run`")
    if run_id(rec["campaign"], rec["configuration"], rec["seed"]) != rid:
        raise IntegrityError(f"run {rid}: run.yaml is the record of another run; rerun `isac run`")
    why = (rec.get("live") or {}).get(INCOMPLETE) if isinstance(rec.get("live"), dict) else None
    if why:
        raise IntegrityError(f"run {rid}: an incomplete live run ({why}); rerun it")
    return rec, data


WALLCLOCK = "wallclock.yaml"  # run directory: sha256 of the wall-clock tables, tied to run.yaml's digest


def wallclock_record(run_record: dict, hashes: dict[str, str]) -> dict:
    """The wall-clock tables' record: their sha256, and the digest of the ``run.yaml`` written with
    them. Kept apart from ``run.yaml``, whose bytes are the same in every process that computes
    the run, while these tables (CPU times) differ from run to run."""
    return {"run_record_sha256": run_record[RECORD_HASH], "tables": dict(sorted(hashes.items()))}


def read_wallclock(d: Path, rec: dict, rid: str) -> dict[str, str]:
    """``{table: sha256}`` of the run's wall-clock tables, from an intact ``wallclock.yaml``
    written with ``rec``; IntegrityError (one line) otherwise."""
    try:
        w = parse_yaml_mapping((Path(d) / WALLCLOCK).read_bytes())
    except FileNotFoundError:
        raise IntegrityError(f"run {rid}: {WALLCLOCK} missing; rerun `isac run`") from None
    tables = w.get("tables") if w else None
    if not w or w.get("run_record_sha256") != rec.get(RECORD_HASH) or not isinstance(tables, dict) or \
            not all(isinstance(k, str) and isinstance(h, str) for k, h in tables.items()):
        raise IntegrityError(f"run {rid}: {WALLCLOCK} is not the wall-clock record of this run.yaml; rerun `isac run`")
    return tables


def _verified_bytes(f: Path, expected: str | None, who: str, since: str) -> bytes:
    """The bytes of ``f`` if their sha256 is ``expected``, else IntegrityError (one line)."""
    try:
        data = f.read_bytes()
    except FileNotFoundError:
        raise IntegrityError(f"{who}: {f.name} missing; rerun `isac run`") from None
    if bytes_hash(data) != expected:
        raise IntegrityError(f"{who}: {f.name} altered since {since}; rerun `isac run`")
    return data


def read_verified_artifact(d: Path, rec: dict, name: str, rid: str | None = None) -> bytes:
    """The bytes of artifact ``name`` of the run at ``d``, checked against ``rec``'s sha256."""
    return _verified_bytes(Path(d) / f"{name}.parquet", rec["artifacts"].get(name), f"run {rid or run_id_of(d)}",
                           "the run (hash mismatch)")


def _parquet_loader(rid: str, name: str, data: bytes):
    def load():
        try:
            return read_parquet_bytes(data)
        except Exception as exc:  # an unhashed (wall-clock) table that does not parse
            raise IntegrityError(f"run {rid}: {name}.parquet unreadable ({type(exc).__name__}); rerun `isac run`")

    return load


def load_verified_run(d: Path, rid: str | None = None):
    """A run as :class:`~isac_cli.plugins.RunData` with every artifact its ``run.yaml`` lists
    checked against the recorded sha256 (the wall-clock tables against ``wallclock.yaml``), and
    ``{file name: sha256}`` of all it read. Tables parse from the very bytes hashed."""
    from ..config import RunConfig
    from ..plugins import RunData

    d = Path(d)
    rid = rid or run_id_of(d)
    rec, data = read_verified_record(d, rid)
    read = {"run.yaml": bytes_hash(data)}
    try:
        config = RunConfig.model_validate(rec["config"])
    except ValueError as exc:
        raise IntegrityError(f"run {rid}: run.yaml configuration no longer valid "
                             f"({str(exc).splitlines()[0]}); rerun `isac run`") from None
    blobs = {name: read_verified_artifact(d, rec, name, rid) for name in rec["artifacts"]}
    for name, h in sorted(read_wallclock(d, rec, rid).items()):  # wall-clock tables (timing, live latency)
        if name not in blobs:
            blobs[name] = _verified_bytes(d / f"{name}.parquet", h, f"run {rid}", "the run (hash mismatch)")
    loaders = {}
    for name in sorted(blobs):
        read[f"{name}.parquet"] = bytes_hash(blobs[name])
        loaders[name] = _parquet_loader(rid, name, blobs[name])
    return RunData(rec, config, loaders), read


def load_run(d: Path):
    """:func:`load_verified_run` without the hashes read."""
    return load_verified_run(d)[0]


def load_family_result(d: Path, family: str):
    """The rows and tables a family stored for the run at ``d``, verified; IntegrityError when the
    run lists the family but its output is missing or altered, or when it does not list it."""
    from ..plugins import FamilyResult

    rid = run_id_of(d)
    rec, _ = read_verified_record(d, rid)
    rows_name = family_artifact(family)
    if rows_name not in rec["artifacts"]:
        raise IntegrityError(f"run {rid}: no stored results of metric family {family!r} "
                             f"(the manifest does not list it, or the run predates it); rerun `isac run`")
    res = FamilyResult(rows=frame_rows(read_parquet_bytes(read_verified_artifact(d, rec, rows_name, rid))))
    prefix = rows_name + "."
    for name in sorted(rec["artifacts"]):
        if name.startswith(prefix):
            res.tables[name[len(prefix):]] = read_parquet_bytes(read_verified_artifact(d, rec, name, rid))
    return res


# -- a campaign's pooled-family node --------------------------------------------------------------
def read_node_record(d: Path) -> dict:
    """The intact ``node.yaml`` of a pooled node directory, else IntegrityError."""
    rid = "/".join(Path(d).parts[-3:])
    try:
        rec = parse_yaml_mapping((Path(d) / NODE_RECORD).read_bytes())
    except FileNotFoundError:
        raise IntegrityError(f"pooled node {rid}: {NODE_RECORD} missing; rerun `isac run`") from None
    if rec is None or not isinstance(rec.get("artifacts"), dict) or rec.get(RECORD_HASH) != record_digest(rec):
        raise IntegrityError(f"pooled node {rid}: {NODE_RECORD} truncated or edited; rerun `isac run`")
    return rec


def read_node_artifact(d: Path, rec: dict, name: str) -> bytes:
    """The bytes of table ``name`` of the pooled node at ``d``, checked against its record."""
    return _verified_bytes(Path(d) / f"{name}.parquet", rec["artifacts"].get(name),
                           f"pooled node {'/'.join(Path(d).parts[-3:])}", "it was computed")


def load_pooled_result(out: Path, campaign: str, family: str):
    """Rows and tables of pooled family ``family`` over ``campaign`` (verified)."""
    from ..plugins import FamilyResult

    d = pooled_dir(out, campaign, family)
    if not (d / NODE_RECORD).exists():
        raise FileNotFoundError(f"{d}: no pooled results (run `isac run` on every configuration of {campaign})")
    rec = read_node_record(d)
    res = FamilyResult(rows=frame_rows(read_parquet_bytes(read_node_artifact(d, rec, "rows"))))
    for name in sorted(rec["artifacts"]):
        if name != "rows":
            res.tables[name] = read_parquet_bytes(read_node_artifact(d, rec, name))
    return res

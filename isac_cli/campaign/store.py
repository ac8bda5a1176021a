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
        obj = yaml.safe_load(data.decode("utf-8"))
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


def _atomic(path: Path, write) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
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
            yaml.safe_dump(obj, fh, sort_keys=False)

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
        d = self.entry(stage, key)
        blobs = {name: parquet_bytes(df) for name, df in tables.items()}
        for name, data in blobs.items():
            write_bytes(data, d / f"{name}.parquet")
        write_yaml({"key": key, "artifacts": {n: bytes_hash(b) for n, b in blobs.items()}}, d / self.MARKER)
        return blobs

    def load(self, stage: str, key: str, names) -> tuple[dict[str, tuple[pd.DataFrame, bytes]] | None, str | None]:
        """``({name: (table, bytes)}, None)`` for a whole, verified entry; ``(None, None)`` if there
        is none; ``(None, problem)`` if it is damaged (``problem`` names the file)."""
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
        for n in names:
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

"""Artifact store: atomic writes, content hashes and the per-stage cache."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

import pandas as pd
import yaml


def canonical_hash(obj) -> str:
    """sha256 of the canonical JSON of ``obj`` (sorted keys), first 16 hex digits."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


def file_hash(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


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
    """``<root>/<stage>/<key>/<artifact>.parquet``; an entry counts once its ``done`` marker exists."""

    def __init__(self, root: Path):
        self.root = Path(root)

    def entry(self, stage: str, key: str) -> Path:
        return self.root / stage / key

    def has(self, stage: str, key: str) -> bool:
        return (self.entry(stage, key) / "done").exists()

    def put(self, stage: str, key: str, tables: dict[str, pd.DataFrame]) -> None:
        d = self.entry(stage, key)
        for name, df in tables.items():
            write_parquet(df, d / f"{name}.parquet")
        write_text(key, d / "done")

    def get(self, stage: str, key: str, names) -> dict[str, pd.DataFrame]:
        d = self.entry(stage, key)
        return {n: pd.read_parquet(d / f"{n}.parquet") for n in names}

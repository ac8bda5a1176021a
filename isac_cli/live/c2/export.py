"""``isac export``: a batch run's tracks as an ASTERIX CAT062 or SAPIENT stream in a file.

The run is a run directory (``tracks.parquet``, and ``run.yaml`` whose resolved configuration
holds the ``c2`` section) or a manifest plus one (configuration, seed), whose run directory is
where ``isac run`` put it and whose ``c2`` section is the manifest's. Either way the run must be
complete: its ``run.yaml`` intact and ``tracks.parquet`` the bytes it records (a damaged or
altered file is one line naming it, as for every reader after ``isac run``). The file is written under a
temporary name and renamed, so it is complete or absent.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from ...campaign.store import (IntegrityError, read_parquet_bytes, read_verified_artifact, read_verified_record,
                               read_yaml_mapping, run_id, run_id_of, write_bytes)
from ...config.c2 import C2Config

FORMATS = ("asterix062", "sapient")
NEEDED = ("cpi", "t_s", "track", "status", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "cov", "nis")


class ExportError(ValueError):
    """Bad export input (one line, naming what is wrong)."""


def run_from_dir(d: Path) -> tuple[dict, C2Config, str]:
    """(intact run record, its C2 configuration, run id) of a run directory.

    The record is read as every reader after ``isac run`` reads it (its own digest checked;
    :func:`~isac_cli.campaign.store.read_verified_record`), under the run id it records, so a
    run directory copied elsewhere still exports. ExportError (one line) otherwise."""
    rec0 = read_yaml_mapping(d / "run.yaml") or {}
    rid = None
    if {"campaign", "configuration", "seed"} <= set(rec0):
        try:
            rid = run_id(str(rec0["campaign"]), str(rec0["configuration"]), int(rec0["seed"]))
        except (TypeError, ValueError):
            rid = None
    try:
        rec, _ = read_verified_record(d, rid or run_id_of(d.resolve()))
    except IntegrityError as exc:
        raise ExportError(f"{d}: {exc}") from None
    c2 = rec["config"].get("c2")
    try:
        cfg = C2Config.model_validate(c2 or {})
    except ValueError as exc:
        raise ExportError(f"{d / 'run.yaml'}: config.c2: {' '.join(str(exc).split())}") from None
    return rec, cfg, run_id(rec["campaign"], rec["configuration"], rec["seed"])


def read_tracks(d: Path, rec: dict, rid: str) -> pd.DataFrame:
    """The tracks table of run ``rid`` at ``d``, its bytes checked against the sha256 ``rec`` records."""
    p = d / "tracks.parquet"
    if "tracks" not in rec["artifacts"]:
        raise ExportError(f"{p}: the run records no tracks table")
    try:
        data = read_verified_artifact(d, rec, "tracks", rid)
    except IntegrityError as exc:
        raise ExportError(str(exc)) from None
    try:
        t = read_parquet_bytes(data)
    except Exception as exc:  # pyarrow's errors are many; any of them is an unreadable table
        raise ExportError(f"{p}: unreadable ({' '.join(str(exc).split())[:200]})") from None
    missing = [c for c in NEEDED if c not in t.columns]
    if missing:
        raise ExportError(f"{p}: not a tracks table (missing columns {', '.join(missing)})")
    return t


def encode(tracks: pd.DataFrame, fmt: str, cfg: C2Config, rid: str) -> bytes:
    """The stream of ``tracks`` in ``fmt`` (:data:`FORMATS`)."""
    if fmt == "asterix062":
        from .asterix import encode_tracks

        return encode_tracks(tracks, cfg)
    if fmt == "sapient":
        from .sapient import encode_tracks

        return encode_tracks(tracks, cfg, rid)
    raise ExportError(f"--format: got {fmt!r}; expected one of {', '.join(FORMATS)}")


def export_run(d: Path, fmt: str, out: Path, cfg: C2Config | None = None, rid: str | None = None) -> int:
    """Encode run directory ``d``'s tracks to ``out`` atomically; returns the bytes written."""
    if fmt not in FORMATS:
        raise ExportError(f"--format: got {fmt!r}; expected one of {', '.join(FORMATS)}")
    rec, cfg0, rid0 = run_from_dir(d)
    data = encode(read_tracks(d, rec, rid0), fmt, cfg or cfg0, rid or rid0)
    write_bytes(data, out)
    return len(data)

"""``isac export``: a batch run's tracks as an ASTERIX CAT062 or SAPIENT stream in a file.

The run is a run directory (``tracks.parquet``, and ``run.yaml`` whose resolved configuration
holds the ``c2`` section) or a manifest plus one (configuration, seed), whose run directory is
where ``isac run`` put it and whose ``c2`` section is the manifest's. The file is written under a
temporary name and renamed, so it is complete or absent.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from ...campaign.store import read_yaml_mapping, run_id, run_id_of, write_bytes
from ...config.c2 import C2Config

FORMATS = ("asterix062", "sapient")
NEEDED = ("cpi", "t_s", "track", "status", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "cov", "nis")


class ExportError(ValueError):
    """Bad export input (one line, naming what is wrong)."""


def run_from_dir(d: Path) -> tuple[Path, C2Config, str]:
    """(run dir, its C2 configuration, run id) of a run directory; the C2 section of its
    run.yaml when it has one, else the defaults."""
    rec = read_yaml_mapping(d / "run.yaml") or {}
    c2 = ((rec.get("config") or {}).get("c2")) if isinstance(rec.get("config"), dict) else None
    try:
        cfg = C2Config.model_validate(c2 or {})
    except ValueError as exc:
        raise ExportError(f"{d / 'run.yaml'}: config.c2: {' '.join(str(exc).split())}") from None
    if {"campaign", "configuration", "seed"} <= set(rec):
        rid = run_id(str(rec["campaign"]), str(rec["configuration"]), int(rec["seed"]))
    else:
        rid = run_id_of(d.resolve())
    return d, cfg, rid


def read_tracks(d: Path) -> pd.DataFrame:
    p = d / "tracks.parquet"
    if not p.is_file():
        raise ExportError(f"{p}: no tracks table (not a run directory, or the run has not been computed)")
    try:
        t = pd.read_parquet(p)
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
    _, cfg0, rid0 = run_from_dir(d)
    data = encode(read_tracks(d), fmt, cfg or cfg0, rid or rid0)
    write_bytes(data, out)
    return len(data)

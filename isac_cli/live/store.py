"""Track store: what the xApp publishes per CPI (and the emulator's truth) for the dashboard.

Two implementations behind one interface, by URL: ``sqlite`` (default: ``live.sqlite`` in the
run directory; ``sqlite:///abs/path`` elsewhere) and ``redis://host:port/db`` (a real Redis
server, e.g. Debian's ``redis-server``). A run's keys are namespaced by its run id, so one
Redis holds many runs. Written per CPI:

* ``meta``: the run (id, campaign, configuration, seed, geometry, the resolved manifest's key
  values, number of CPIs) -- written by the gNB process at start;
* ``truth`` rows of the CPI (one per target: position, velocity, observable) -- by the gNB
  process, which hosts the channel emulator (the only process that knows the truth);
* ``tracks`` rows of the CPI (the published track list: state, covariance, status), the CPI
  record (time, number of tracks, detections) and the CPI's decoded ``detections`` (what the
  xApp received, per pair and rank) -- by the xApp, after each tracker step;
* ``rdmaps``: one range-Doppler heat-map per (CPI, pair) for the operator display (quantised
  dB, :func:`rd_record`) -- by each cell's gNB process when a dashboard
  is attached.

Readers (:meth:`TrackStore.state_rows`) get every row up to a CPI: the dashboard's state
endpoint is a pure function of the store and the requested CPI.
"""

from __future__ import annotations

import json
import math
import sqlite3

import numpy as np
from pathlib import Path

from ..registry import Registry

TRUTH_FIELDS = ["cpi", "t_s", "target", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "observable"]
TRACK_FIELDS = ["cpi", "t_s", "track", "status", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "cov_xx",
                "cov_xy", "cov_yy", "nis", "detection", "pair", "bridged"]
CPI_FIELDS = ["cpi", "t_s", "num_tracks", "num_detections"]
DET_FIELDS = ["cpi", "pair", "rank", "excess_range_m", "range_rate_mps", "azimuth_deg", "elevation_deg", "snr_db"]


RD_STEP_DB = 0.25  # heat-map quantisation step [dB]; 255 steps above the map's median


def rd_record(pair: int, range_m: np.ndarray, rate_mps: np.ndarray, power: np.ndarray) -> dict:
    """One range-Doppler heat-map for the display: power ``[range, rate]`` (linear) on the bin
    centres ``range_m`` [m] and ``rate_mps`` [m/s], rows and columns put in ascending order, as
    uint8 steps of :data:`RD_STEP_DB` above the map's median (base64, row-major, range first)."""
    import base64

    ri, di = np.argsort(range_m, kind="stable"), np.argsort(rate_mps, kind="stable")
    p = np.asarray(power, float)[np.ix_(ri, di)]
    db = 10 * np.log10(np.maximum(p, np.finfo(float).tiny))
    floor = float(np.median(db))
    q = np.clip(np.round((db - floor) / RD_STEP_DB), 0, 255).astype(np.uint8)
    r, v = np.asarray(range_m, float)[ri], np.asarray(rate_mps, float)[di]
    return {"pair": int(pair), "num_range": int(q.shape[0]), "num_rate": int(q.shape[1]),
            "range_m": [float(r[0]), float(r[-1])], "rate_mps": [float(v[0]), float(v[-1])],
            "floor_db": floor, "step_db": RD_STEP_DB, "data": base64.b64encode(q.tobytes()).decode()}


def detection_rows(cpi: int, reports) -> list[dict]:
    """The store's detection rows of one CPI from its decoded reports (rank = index in the report)."""
    return [{"cpi": int(cpi), "pair": int(rep.pair), "rank": i, "excess_range_m": d.excess_range_m,
             "range_rate_mps": d.range_rate_mps, "azimuth_deg": d.azimuth_deg, "elevation_deg": d.elevation_deg,
             "snr_db": d.snr_db} for rep in reports for i, d in enumerate(rep.detections)]


class StoreError(Exception):
    """A store that cannot be opened or used (one line)."""


def _clean(v):
    """JSON/SQL-safe scalar: numpy -> Python, NaN -> None."""
    if hasattr(v, "item"):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _row(d: dict, fields: list[str]) -> dict:
    return {f: _clean(d.get(f)) for f in fields}


class TrackStore:
    """Interface: ``reset``, ``put_meta``, ``put_truth``, ``put_cpi``, ``put_rdmap``, ``meta``,
    ``last_cpi``, ``state_rows``, ``cpi_rows``; ``close``."""

    url: str

    def reset(self) -> None: ...
    def put_rdmap(self, cpi: int, pair: int, record: dict) -> None: ...
    def cpi_rows(self, cpi: int) -> dict[str, list[dict]]: ...
    def put_meta(self, meta: dict) -> None: ...
    def put_truth(self, cpi: int, rows: list[dict]) -> None: ...
    def put_cpi(self, cpi: int, t_s: float, tracks: list[dict], num_detections: int,
                detections: list[dict] = ()) -> None: ...
    def meta(self) -> dict | None: ...
    def last_cpi(self) -> int | None: ...
    def state_rows(self, upto: int) -> dict[str, list[dict]]: ...
    def close(self) -> None: ...


class SqliteStore(TrackStore):
    SCHEMA = [
        "CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)",
        f"CREATE TABLE IF NOT EXISTS truth ({', '.join(TRUTH_FIELDS)})",
        f"CREATE TABLE IF NOT EXISTS tracks ({', '.join(TRACK_FIELDS)})",
        f"CREATE TABLE IF NOT EXISTS cpis ({', '.join(CPI_FIELDS)}, PRIMARY KEY (cpi))",
        f"CREATE TABLE IF NOT EXISTS detections ({', '.join(DET_FIELDS)})",
        "CREATE TABLE IF NOT EXISTS rdmaps (cpi, pair, value TEXT NOT NULL, PRIMARY KEY (cpi, pair))",
        "CREATE INDEX IF NOT EXISTS detections_cpi ON detections (cpi)",
        "CREATE INDEX IF NOT EXISTS tracks_cpi ON tracks (cpi)",
        "CREATE INDEX IF NOT EXISTS truth_cpi ON truth (cpi)",
    ]

    def __init__(self, path: Path, url: str):
        self.path, self.url = Path(path), url
        if url != "sqlite" and not self.path.parent.is_dir():  # a typo in sqlite:///PATH makes no folders
            raise StoreError(f"{self.path}: cannot open the SQLite track store (no such directory "
                             f"{self.path.parent}; expected a file in an existing directory)")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.db = sqlite3.connect(str(self.path), timeout=10.0, isolation_level=None, check_same_thread=False)
            self.db.execute("PRAGMA journal_mode=WAL")  # readers (the dashboard) never block the writers
            self.db.execute("PRAGMA synchronous=NORMAL")
            for s in self.SCHEMA:
                self.db.execute(s)
        except (sqlite3.Error, OSError) as exc:
            raise StoreError(f"{self.path}: cannot open the SQLite track store ({exc})") from None

    def reset(self) -> None:
        with self.db:
            for t in ("meta", "truth", "tracks", "cpis", "detections", "rdmaps"):
                self.db.execute(f"DELETE FROM {t}")

    def put_meta(self, meta: dict) -> None:
        self.db.execute("INSERT OR REPLACE INTO meta VALUES ('meta', ?)", (json.dumps(meta, default=_clean),))

    def _insert(self, table: str, fields: list[str], rows: list[dict]) -> None:
        q = f"INSERT INTO {table} VALUES ({', '.join('?' * len(fields))})"
        self.db.executemany(q, [tuple(_row(r, fields).values()) for r in rows])

    def put_truth(self, cpi: int, rows: list[dict]) -> None:
        self.db.execute("BEGIN")
        self.db.execute("DELETE FROM truth WHERE cpi = ?", (cpi,))
        self._insert("truth", TRUTH_FIELDS, rows)
        self.db.execute("COMMIT")

    def put_cpi(self, cpi: int, t_s: float, tracks: list[dict], num_detections: int,
                detections: list[dict] = ()) -> None:
        self.db.execute("BEGIN")
        self.db.execute("DELETE FROM tracks WHERE cpi = ?", (cpi,))
        self.db.execute("DELETE FROM detections WHERE cpi = ?", (cpi,))
        self._insert("tracks", TRACK_FIELDS, tracks)
        self._insert("detections", DET_FIELDS, list(detections))
        self.db.execute("INSERT OR REPLACE INTO cpis VALUES (?, ?, ?, ?)", (cpi, t_s, len(tracks), num_detections))
        self.db.execute("COMMIT")

    def meta(self) -> dict | None:
        r = self.db.execute("SELECT value FROM meta WHERE key = 'meta'").fetchone()
        return json.loads(r[0]) if r else None

    def last_cpi(self) -> int | None:
        r = self.db.execute("SELECT MAX(cpi) FROM cpis").fetchone()
        return None if r is None or r[0] is None else int(r[0])

    def _select(self, table: str, fields: list[str], upto: int) -> list[dict]:
        cur = self.db.execute(f"SELECT {', '.join(fields)} FROM {table} WHERE cpi <= ? ORDER BY rowid", (upto,))
        return [dict(zip(fields, r)) for r in cur.fetchall()]

    def put_rdmap(self, cpi: int, pair: int, record: dict) -> None:
        self.db.execute("INSERT OR REPLACE INTO rdmaps VALUES (?, ?, ?)", (int(cpi), int(pair), json.dumps(record)))

    def state_rows(self, upto: int) -> dict[str, list[dict]]:
        return {"truth": self._select("truth", TRUTH_FIELDS, upto), "tracks": self._select("tracks", TRACK_FIELDS, upto),
                "cpis": self._select("cpis", CPI_FIELDS, upto)}

    def cpi_rows(self, cpi: int) -> dict[str, list[dict]]:
        cur = self.db.execute(f"SELECT {', '.join(DET_FIELDS)} FROM detections WHERE cpi = ? ORDER BY pair, rank", (cpi,))
        dets = [dict(zip(DET_FIELDS, r)) for r in cur.fetchall()]
        maps = [json.loads(r[0]) for r in self.db.execute("SELECT value FROM rdmaps WHERE cpi = ? ORDER BY pair", (cpi,))]
        return {"detections": dets, "rdmaps": maps}

    def close(self) -> None:
        self.db.close()


class RedisStore(TrackStore):
    """Keys ``isac:<run id>:meta`` (JSON), ``...:truth`` / ``...:tracks`` / ``...:cpis`` (hashes:
    CPI -> JSON list of that CPI's rows); one MULTI/EXEC transaction per CPI."""

    def __init__(self, url: str, run_id: str):
        try:
            import redis
        except ImportError:
            raise StoreError("--store redis://...: needs the redis client (pip install 'isac[live]')") from None
        self.url, self.prefix = url, f"isac:{run_id}:"
        try:
            self.r = redis.Redis.from_url(url, socket_timeout=5.0, socket_connect_timeout=5.0)
            self.r.ping()
        except (redis.RedisError, ValueError) as exc:
            raise StoreError(f"{url}: cannot reach the Redis track store ({exc})") from None

    def reset(self) -> None:
        self.r.delete(*(self.prefix + k for k in ("meta", "truth", "tracks", "cpis", "detections", "rdmaps")))

    def put_meta(self, meta: dict) -> None:
        self.r.set(self.prefix + "meta", json.dumps(meta, default=_clean))

    def put_truth(self, cpi: int, rows: list[dict]) -> None:
        self.r.hset(self.prefix + "truth", str(cpi), json.dumps([_row(x, TRUTH_FIELDS) for x in rows]))

    def put_cpi(self, cpi: int, t_s: float, tracks: list[dict], num_detections: int,
                detections: list[dict] = ()) -> None:
        p = self.r.pipeline(transaction=True)
        p.hset(self.prefix + "tracks", str(cpi), json.dumps([_row(x, TRACK_FIELDS) for x in tracks]))
        p.hset(self.prefix + "detections", str(cpi), json.dumps([_row(x, DET_FIELDS) for x in detections]))
        p.hset(self.prefix + "cpis", str(cpi), json.dumps(
            {"cpi": cpi, "t_s": t_s, "num_tracks": len(tracks), "num_detections": num_detections}))
        p.execute()

    def meta(self) -> dict | None:
        v = self.r.get(self.prefix + "meta")
        return json.loads(v) if v else None

    def last_cpi(self) -> int | None:
        keys = self.r.hkeys(self.prefix + "cpis")
        return max(int(k) for k in keys) if keys else None

    def _rows(self, key: str, upto: int) -> list[dict]:
        h = self.r.hgetall(self.prefix + key)
        out = []
        for k in sorted(h, key=int):
            if int(k) <= upto:
                v = json.loads(h[k])
                out.extend(v if isinstance(v, list) else [v])
        return out

    def put_rdmap(self, cpi: int, pair: int, record: dict) -> None:
        self.r.hset(self.prefix + "rdmaps", f"{int(cpi)}:{int(pair)}", json.dumps(record))

    def state_rows(self, upto: int) -> dict[str, list[dict]]:
        return {"truth": self._rows("truth", upto), "tracks": self._rows("tracks", upto), "cpis": self._rows("cpis", upto)}

    def cpi_rows(self, cpi: int) -> dict[str, list[dict]]:
        d = self.r.hget(self.prefix + "detections", str(cpi))
        maps = {k.decode() if isinstance(k, bytes) else k: v for k, v in self.r.hgetall(self.prefix + "rdmaps").items()}
        mine = sorted((int(k.split(":")[1]), json.loads(v)) for k, v in maps.items() if k.split(":")[0] == str(cpi))
        return {"detections": json.loads(d) if d else [], "rdmaps": [m for _, m in mine]}

    def close(self) -> None:
        self.r.close()


STORES: Registry = Registry("track store")
STORES.register("sqlite", SqliteStore)
STORES.register("redis", RedisStore)
SQLITE_NAME = "live.sqlite"


def check_url(url: str) -> None:
    """One-line :class:`StoreError` unless ``url`` names a store kind (nothing is opened)."""
    if url == "sqlite" or (url.startswith("sqlite:///") and len(url) > len("sqlite:///")):
        return
    if url.startswith("redis://"):
        from urllib.parse import urlsplit

        bad = f"--store {url!r}: expected redis://HOST:PORT/DB (a port in 1..65535, an integer DB >= 0)"
        try:
            u = urlsplit(url)
            port = u.port  # ValueError when out of range or not a number
        except ValueError:
            raise StoreError(bad) from None
        db = u.path.lstrip("/")
        if not u.hostname or (port is not None and port < 1) or (db and not (db.isdigit() and db.isascii())):
            raise StoreError(bad)
        return
    raise StoreError(f"--store {url!r}: expected sqlite, sqlite:///PATH or redis://HOST:PORT/DB")


def open_store(url: str, run_dir: Path, run_id: str) -> TrackStore:
    check_url(url)
    if url == "sqlite":
        return SqliteStore(Path(run_dir) / SQLITE_NAME, url)
    if url.startswith("sqlite:///"):
        return SqliteStore(Path(url[len("sqlite://"):]), url)
    return RedisStore(url, run_id)

"""The dashboard: a FastAPI app over a track store, polled by one static page.

Stateless: every response is a pure function of the store and the request. ``GET /api/meta``
gives the run (geometry, scene, the resolved manifest's key values); ``GET /api/state?cpi=N``
(``N`` omitted or ``latest``: the newest CPI in the store) gives the state at CPI ``N``: the truth
path up to it, the published tracks of that CPI (position, velocity, 2-sigma covariance
ellipse), and each target's error series up to it. The page (``static/index.html``) draws a
top-down canvas map, the error series and the parameter table, and owns the playback cursor
(play / pause / seek) for recorded runs; attached to a live run it follows the newest CPI.

Error series (Delta x, Delta y per target): at each CPI, the confirmed or coasted track paired
with the target's truth, minus the truth; with one target its nearest track, with several a
one-to-one minimum-distance assignment in the ground plane (two targets never share a track). A
target left without a track at a CPI has no point there.

Sources: a live run's store (``live.sqlite`` in its directory, or ``--store redis://...``), or,
for a batch run, an in-memory SQLite store filled from its Parquet artifacts -- one code path.
"""

from __future__ import annotations

import re

import math
import os
import threading
import time
from pathlib import Path

import numpy as np

from .store import SQLITE_NAME, SqliteStore, TrackStore, open_store
from ..campaign.store import run_id

STATIC = Path(__file__).with_name("static")


def params_table(meta: dict) -> list[list[str]]:
    """[[group, name, value], ...]: the resolved manifest's key values for the page."""
    c = meta.get("config") or {}
    r, s, g, sen, t = (c.get(k, {}) for k in ("radio", "srs", "gnb", "sensing", "tracker"))
    rows = [
        ["run", "id", meta.get("run_id", "")],
        ["run", "transport / pace / payload", f"{meta.get('transport', '-')} / {meta.get('pace', '-')} / "
                                              f"{meta.get('payload', '-')}"],
        ["radio", "carrier", f"{r.get('carrier_hz', float('nan')) / 1e6:.2f} MHz"],
        ["radio", "SCS, PRB", f"{r.get('scs_hz', float('nan')) / 1e3:g} kHz, {r.get('num_prb')}"],
        ["SRS", "tones, comb, period", f"{s.get('num_tones')}, {s.get('comb')}, {s.get('period_s', 0) * 1e3:g} ms"],
        ["SRS", "occasions per CPI", f"{s.get('num_occasions')} (T_CPI {meta.get('t_cpi_s', 0) * 1e3:g} ms)"],
        ["gNB", "position", _vec(g.get("position_m"))],
        ["gNB", "array", f"{(g.get('array') or {}).get('kind')} {(g.get('array') or {}).get('num_rows')}x"
                         f"{(g.get('array') or {}).get('num_cols')}"],
    ]
    rows += [["UE", u.get("name", ""), _vec(u.get("position_m"))] for u in c.get("ues", [])]
    for tg in c.get("targets", []):
        tr = tg.get("trajectory", {})
        kind = tr.get("kind")
        if kind == "transit":
            desc = f"transit {_vec(tr.get('start_m'))} -> {_vec(tr.get('end_m'))} at {tr.get('speed_mps')} m/s"
        elif kind == "waypoints":
            desc = f"waypoints {' -> '.join(_vec(p) for p in tr.get('points_m', []))} at {tr.get('speed_mps')} m/s"
        elif kind == "random":
            desc = f"random path (seed {tr.get('seed')}, {tr.get('duration_s')} s, area {tr.get('area_m')})"
        else:
            desc = f"{kind} at {_vec(tr.get('centre_m'))}"
        rows.append(["target", tg.get("name", ""), desc])
    cf = sen.get("cfar") or {}
    rows += [
        ["sensing", "clutter rank K_c", str(sen.get("clutter_rank"))],
        ["sensing", "range x Doppler bins", f"{sen.get('num_range_bins')} x {sen.get('num_doppler_bins')}"],
        ["sensing", "CFAR", f"{cf.get('kind', '').upper()} {cf.get('percentile', '')}%, Pfa {cf.get('pfa')}"],
        ["sensing", "range gate", f"{_vec(sen.get('range_gate_m'))} m"],
        ["tracker", "kind, height prior", f"{t.get('kind')}, {t.get('height_prior_m')} m"],
        ["tracker", "sigma_a, sigma_R, sigma_v, sigma_az",
         f"{t.get('sigma_a_mps2')} m/s2, {t.get('sigma_range_m')} m, {t.get('sigma_range_rate_mps')} m/s, "
         f"{t.get('sigma_azimuth_deg')} deg"],
        ["tracker", "gate, coast limit", f"{t.get('gate')}, {t.get('coast_limit')} CPIs"],
    ]
    return [[str(a), str(b), str(v)] for a, b, v in rows]


def _vec(v) -> str:
    if v is None:
        return "-"
    return "(" + ", ".join(f"{float(x):g}" for x in v) + ")"


def ellipse(cxx, cxy, cyy, k: float = 2.0) -> dict | None:
    """``k``-sigma ellipse of a ground-plane covariance: semi-axes [m], angle of the major axis [rad]."""
    if any(v is None or not math.isfinite(v) for v in (cxx, cxy, cyy)):
        return None
    w, v = np.linalg.eigh(np.array([[cxx, cxy], [cxy, cyy]], float))
    w = np.clip(w, 0.0, None)
    return {"a_m": float(k * math.sqrt(w[1])), "b_m": float(k * math.sqrt(w[0])),
            "angle_rad": float(math.atan2(v[1, 1], v[0, 1]))}


def error_series(truth: list[dict], tracks: list[dict]) -> dict[str, list[dict]]:
    """Per target: ``[{cpi, dx_m, dy_m, track}]`` (see the module docstring)."""
    by_cpi: dict[int, list[dict]] = {}
    for tr in tracks:
        if tr["status"] in ("confirmed", "coasted") and tr["x_m"] is not None:
            by_cpi.setdefault(int(tr["cpi"]), []).append(tr)
    out: dict[str, list[dict]] = {}
    truth_by_cpi: dict[int, list[dict]] = {}
    for t in truth:
        out.setdefault(t["target"], [])
        truth_by_cpi.setdefault(int(t["cpi"]), []).append(t)
    for c in sorted(truth_by_cpi):
        ts, cands = truth_by_cpi[c], by_cpi.get(c, [])
        if not cands:
            continue
        txy = np.array([[t["x_m"], t["y_m"]] for t in ts])
        cxy = np.array([[r["x_m"], r["y_m"]] for r in cands])
        d2 = ((txy[:, None, :] - cxy[None, :, :]) ** 2).sum(axis=-1)  # [truth, track]
        if len(ts) == 1:
            pairs = [(0, int(np.argmin(d2[0])))]
        else:
            from scipy.optimize import linear_sum_assignment

            pairs = list(zip(*linear_sum_assignment(d2)))
        for i, j in pairs:
            t, best = ts[int(i)], cands[int(j)]
            out[t["target"]].append({"cpi": c, "dx_m": best["x_m"] - t["x_m"], "dy_m": best["y_m"] - t["y_m"],
                                     "track": int(best["track"])})
    return out


class Source:
    """A track store read by the dashboard (one lock: the store's connection is shared)."""

    def __init__(self, store: TrackStore, live: bool):
        self.store, self.live = store, live
        self.lock = threading.Lock()

    def meta(self) -> dict:
        with self.lock:
            m = self.store.meta() or {}
        return {**{k: v for k, v in m.items() if k != "config"}, "params": params_table(m), "live": self.live}

    def state(self, cpi: int | None) -> dict:
        with self.lock:
            last = self.store.last_cpi()
            if last is None:
                return {"cpi": None, "last_cpi": None, "truth": [], "tracks": [], "errors": {}}
            c = last if cpi is None else max(0, min(int(cpi), last))
            rows = self.store.state_rows(c)
        truth = rows["truth"]
        tracks_now = [dict(tr, ellipse=ellipse(tr["cov_xx"], tr["cov_xy"], tr["cov_yy"]))
                      for tr in rows["tracks"] if int(tr["cpi"]) == c]
        cpis = {int(r["cpi"]): r for r in rows["cpis"]}
        return {"cpi": c, "last_cpi": last, "t_s": (cpis.get(c) or {}).get("t_s"),
                "num_detections": (cpis.get(c) or {}).get("num_detections"),
                "truth": truth, "tracks": tracks_now, "errors": error_series(truth, rows["tracks"])}


def record_meta(rec: dict, num_cpi: int, t_cpi_s: float) -> dict:
    """The store's meta of a run, from its run.yaml record."""
    from .gnb import _scene

    from ..channel.scene import Scene

    live = rec.get("live") or {}
    cfg = rec["config"]
    return {"run_id": run_id(rec["campaign"], rec["configuration"], rec["seed"]), "campaign": rec["campaign"],
            "configuration": rec["configuration"], "seed": rec["seed"], "num_cpi": num_cpi, "t_cpi_s": t_cpi_s,
            "transport": live.get("transport", "batch"), "pace": live.get("pace", "-"),
            "payload": live.get("payload", "-"), "gnb_m": list(cfg["gnb"]["position_m"]),
            "ues": [{"name": u["name"], "position_m": list(u["position_m"])} for u in cfg["ues"]],
            "targets": [t["name"] for t in cfg.get("targets", [])], "scene": _scene(Scene.model_validate(rec["scene"])),
            "config": cfg}


def store_from_artifacts(run_dir: Path) -> SqliteStore:
    """An in-memory store holding a recorded run's truth and tracks (from its Parquet files)."""
    import pandas as pd
    import yaml

    d = Path(run_dir)
    rec = yaml.safe_load((d / "run.yaml").read_text())
    truth = pd.read_parquet(d / "truth.parquet")
    tracks = pd.read_parquet(d / "tracks.parquet")
    cpis = pd.read_parquet(d / "cpi.parquet").drop_duplicates("cpi").sort_values("cpi")
    det = pd.read_parquet(d / "detections.parquet")
    srs = rec["config"]["srs"]
    s = SqliteStore(Path(":memory:"), "memory")
    s.put_meta(record_meta(rec, len(cpis), srs["num_occasions"] * srs["period_s"]))
    t0 = truth.drop_duplicates(["cpi", "target"])
    for c, t_s in zip(cpis.cpi, cpis.t_s):
        s.put_truth(int(c), t0[t0.cpi == c].to_dict("records"))
        s.put_cpi(int(c), float(t_s), tracks[tracks.cpi == c].to_dict("records"), int((det.cpi == c).sum()))
    return s


def open_source(run_dir: Path | None = None, store: str | None = None, run_id: str | None = None,
                live: bool = False) -> Source:
    """The dashboard's source: ``store`` (URL) for ``run_id``, else the run directory's
    ``live.sqlite``, else its Parquet artifacts."""
    if store and store != "sqlite":
        return Source(open_store(store, Path(run_dir or "."), run_id or ""), live)
    d = Path(run_dir)
    if (d / SQLITE_NAME).exists():
        return Source(SqliteStore(d / SQLITE_NAME, "sqlite"), live)
    if live:
        return Source(SqliteStore(d / SQLITE_NAME, "sqlite"), live)
    if not (d / "run.yaml").exists():
        raise FileNotFoundError(f"{d}: not a run directory (no run.yaml, no {SQLITE_NAME})")
    return Source(store_from_artifacts(d), live)


CPI_QUERY = re.compile(r"-?[0-9]{1,9}")


def make_app(source: Source):
    from fastapi import FastAPI, HTTPException, Query
    from fastapi.responses import FileResponse, JSONResponse

    app = FastAPI(title="isac live dashboard", docs_url=None, redoc_url=None)

    @app.get("/")
    def index():
        return FileResponse(STATIC / "index.html", media_type="text/html")

    @app.get("/api/meta")
    def meta():
        return JSONResponse(source.meta())

    @app.get("/api/state")
    def state(cpi: str | None = Query(None)):
        if cpi in (None, "", "latest"):
            return JSONResponse(source.state(None))
        if not CPI_QUERY.fullmatch(cpi):  # ASCII digits only ('²' is a digit to str.isdigit), bounded
            raise HTTPException(400, f"cpi={cpi[:40]!r}: expected an integer of at most 9 digits or 'latest'")
        return JSONResponse(source.state(int(cpi)))

    return app


def serve(source: Source, host: str, port: int, on_ready=None) -> None:
    """Run uvicorn until SIGINT / SIGTERM; ``on_ready(url)`` once it listens."""
    import socket

    import uvicorn

    sock = socket.create_server((host, port))
    url = f"http://{host}:{sock.getsockname()[1]}/"
    config = uvicorn.Config(make_app(source), log_level="warning", access_log=False)
    server = uvicorn.Server(config)
    if on_ready:
        on_ready(url)
    server.run(sockets=[sock])


def serve_main(spec) -> int:
    """The dashboard process of ``isac live --dashboard``: the live run's store."""
    from .proc import Log, fatal, say

    log = Log("dashboard")
    parent = os.getppid()

    def watch():  # uvicorn owns SIGINT / SIGTERM; exit if the launcher died
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="parent-watch").start()
    try:
        host, _, port = spec.extra["listen"].rpartition(":")
        rid = run_id(spec.campaign, spec.configuration, spec.seed)
        src = open_source(Path(spec.run_dir), spec.store, rid, live=True)
        serve(src, host, int(port), on_ready=lambda url: say(f"ready url={url}"))
        return 0
    except Exception as exc:
        return fatal(log, exc)

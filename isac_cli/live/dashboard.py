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

The operator display (beyond the paper's dashboard): every cell's gNB and UEs, each detection
of the CPI as its bistatic iso-range curve -- the ellipse with foci gNB and UE on which the
total path ``dR + L`` is constant, cut at the tracker's height prior -- with the bearing ray
from its gNB (world bearing = gNB yaw + reported azimuth) and the arc of the curve within two
azimuth sigmas of it; track trails; and a range-Doppler heat-map per pair of the CPI
(:func:`rd_record`: the gNB's map after clutter deflation, quantised in dB; a live run's gNBs
write one per CPI when a dashboard is attached, a batch run has those of ``rd_snapshot_cpis``).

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

from .store import RD_STEP_DB, SQLITE_NAME, SqliteStore, TrackStore, open_store, rd_record  # noqa: F401
from ..campaign.store import run_id

STATIC = Path(__file__).with_name("static")


TRAIL_CPIS = 30  # track history drawn behind each track [CPIs]


def cells_of(cfg: dict) -> list[dict]:
    """Every cell of a resolved configuration (dict): ``[{name, gnb_m, yaw_deg, ues: [{name,
    position_m}]}]``, the first cell (``gnb`` + ``ues``) then ``cells``; pairs run through them."""
    raw = [{"gnb": cfg.get("gnb") or {}, "ues": cfg.get("ues") or []}, *(cfg.get("cells") or [])]
    return [{"name": c["gnb"].get("name", f"gnb{i + 1}"), "gnb_m": list(c["gnb"].get("position_m", [0, 0, 0])),
             "yaw_deg": float(c["gnb"].get("yaw_deg", 0.0)),
             "ues": [{"name": u["name"], "position_m": list(u["position_m"])} for u in c["ues"]]}
            for i, c in enumerate(raw)]


def pairs_of(cells: list[dict]) -> list[dict]:
    """``[{pair, cell, gnb_m, ue_m, yaw_deg, ue}]`` in run order."""
    out = []
    for i, c in enumerate(cells):
        for u in c["ues"]:
            out.append({"pair": len(out), "cell": i, "gnb_m": c["gnb_m"], "ue_m": u["position_m"],
                        "yaw_deg": c["yaw_deg"], "gnb": c["name"], "ue": u["name"]})
    return out


def iso_range_xy(gnb_m, ue_m, total_m: float, height_m: float, angle_rad: np.ndarray) -> np.ndarray:
    """Ground-plane points ``[n, 2]`` [m] of the iso-range curve at height ``height_m``, the
    plane's cut of the spheroid ``|p - gnb| + |p - ue| = total_m``: for each angle psi about the
    baseline's midpoint (horizontal position c), the distance rho with
    ``p = (c + rho (cos psi, sin psi), height_m)`` on the spheroid.

    The path sum is convex along any line and grows without bound, so from a point inside the
    spheroid each direction has one root (bisection, vectorised over psi). NaN everywhere when
    the plane at c lies outside it (the curve does not exist at that height).
    """
    g, u = np.asarray(gnb_m, float), np.asarray(ue_m, float)
    psi = np.atleast_1d(np.asarray(angle_rad, float))
    c = 0.5 * (g[:2] + u[:2])
    d = np.stack([np.cos(psi), np.sin(psi)], axis=-1)

    def path(r):
        p = c + r[:, None] * d
        return (np.sqrt(((p - g[:2]) ** 2).sum(-1) + (height_m - g[2]) ** 2)
                + np.sqrt(((p - u[:2]) ** 2).sum(-1) + (height_m - u[2]) ** 2))

    lo, hi = np.zeros(len(psi)), np.full(len(psi), float(total_m))
    if not path(lo[:1])[0] < total_m:
        return np.full((len(psi), 2), np.nan)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        above = path(mid) > total_m
        hi, lo = np.where(above, mid, hi), np.where(above, lo, mid)
    return c + (0.5 * (lo + hi))[:, None] * d


def detection_geometry(det: dict, pair: dict, height_m: float, sigma_az_deg: float, num_points: int = 180) -> dict:
    """What the display draws of one detection: the iso-range curve (``curve``), the part of it
    whose bearing from the gNB lies within two azimuth sigmas of the measured one (``arc``), and
    the bearing ray from the gNB to the curve point nearest that bearing (``ray``); points as
    ``[[x, y], ...]`` [m], None where the curve is absent or outside the arc."""
    g, u = np.asarray(pair["gnb_m"], float), np.asarray(pair["ue_m"], float)
    total = float(det["excess_range_m"]) + float(np.linalg.norm(g - u))
    bearing = math.radians(float(pair["yaw_deg"]) + float(det["azimuth_deg"]))
    xy = iso_range_xy(g, u, total, height_m, np.linspace(-math.pi, math.pi, num_points, endpoint=False))
    seen = np.arctan2(xy[:, 1] - g[1], xy[:, 0] - g[0])
    off = np.abs((seen - bearing + math.pi) % (2 * math.pi) - math.pi)
    inside = np.isfinite(off) & (off <= math.radians(2.0 * sigma_az_deg))

    def pts(a, keep):
        return [[float(x[0]), float(x[1])] if k else None for x, k in zip(a, keep)]

    ray_end = None
    if inside.any():
        j = int(np.nanargmin(np.where(inside, off, np.inf)))
        ray_end = [float(xy[j, 0]), float(xy[j, 1])]
    ok = np.isfinite(xy).all(axis=1)
    return {"curve": pts(xy, ok), "arc": pts(xy, inside), "ray": [[float(g[0]), float(g[1])], ray_end]}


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
        cells = cells_of(m.get("config") or {"gnb": {"position_m": m.get("gnb_m", [0, 0, 0])}, "ues": m.get("ues", [])})
        return {**{k: v for k, v in m.items() if k != "config"}, "params": params_table(m), "live": self.live,
                "cells": cells, "pairs": pairs_of(cells)}

    def _geometry(self) -> tuple[list[dict], float, float]:
        with self.lock:
            m = self.store.meta() or {}
        cfg = m.get("config") or {}
        t = cfg.get("tracker") or {}
        cells = cells_of(cfg or {"gnb": {"position_m": m.get("gnb_m", [0, 0, 0])}, "ues": m.get("ues", [])})
        return pairs_of(cells), float(t.get("height_prior_m", 55.0)), float(t.get("sigma_azimuth_deg", 9.0))

    def state(self, cpi: int | None) -> dict:
        pairs, height_m, sigma_az = self._geometry()
        with self.lock:
            last = self.store.last_cpi()
            if last is None:
                return {"cpi": None, "last_cpi": None, "truth": [], "tracks": [], "errors": {}, "detections": [],
                        "trails": {}, "rdmaps": []}
            c = last if cpi is None else max(0, min(int(cpi), last))
            rows = self.store.state_rows(c)
            now = self.store.cpi_rows(c)
        truth = rows["truth"]
        tracks_now = [dict(tr, ellipse=ellipse(tr["cov_xx"], tr["cov_xy"], tr["cov_yy"]))
                      for tr in rows["tracks"] if int(tr["cpi"]) == c]
        cpis = {int(r["cpi"]): r for r in rows["cpis"]}
        dets = [dict(d, **detection_geometry(d, pairs[int(d["pair"])], height_m, sigma_az))
                for d in now["detections"] if 0 <= int(d["pair"]) < len(pairs) and d["excess_range_m"] is not None]
        live_ids = {int(tr["track"]) for tr in tracks_now}
        trails: dict[str, list] = {}
        for tr in rows["tracks"]:  # each live track's recent positions, oldest first
            if int(tr["track"]) in live_ids and int(tr["cpi"]) > c - TRAIL_CPIS and not tr.get("bridged"):
                trails.setdefault(str(int(tr["track"])), []).append([tr["x_m"], tr["y_m"]])
        return {"cpi": c, "last_cpi": last, "t_s": (cpis.get(c) or {}).get("t_s"),
                "num_detections": (cpis.get(c) or {}).get("num_detections"),
                "truth": truth, "tracks": tracks_now, "errors": error_series(truth, rows["tracks"]),
                "detections": dets, "trails": trails, "rdmaps": now["rdmaps"]}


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

    from ..yamlio import load_yaml

    d = Path(run_dir)
    rec = load_yaml((d / "run.yaml").read_text())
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
        s.put_cpi(int(c), float(t_s), tracks[tracks.cpi == c].to_dict("records"), int((det.cpi == c).sum()),
                  det[det.cpi == c].to_dict("records"))
    snap = d / "rd_snapshot.parquet"
    if snap.exists():  # the CPIs the run kept maps of (sensing.rd_snapshot_cpis): after deflation
        rd = pd.read_parquet(snap)
        rd = rd[rd.deflation != "none"]
        for (c, k), g in rd.groupby(["cpi", "pair"], sort=True):
            r_ax, r_ix = np.unique(g.range_m.to_numpy(), return_inverse=True)
            v_ax, v_ix = np.unique(g.range_rate_mps.to_numpy(), return_inverse=True)
            pm = np.zeros((len(r_ax), len(v_ax)))
            pm[r_ix, v_ix] = g.power.to_numpy()
            s.put_rdmap(int(c), int(k), rd_record(int(k), r_ax, v_ax, pm))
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
    if (d / "run.yaml").exists():  # a complete batch run: its artifacts (following it waits for nothing)
        return Source(store_from_artifacts(d), live)
    if live:  # a live run about to start: the store it will write, to wait on
        return Source(SqliteStore(d / SQLITE_NAME, "sqlite"), live)
    raise FileNotFoundError(f"{d}: not a run directory (no run.yaml, no {SQLITE_NAME})")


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

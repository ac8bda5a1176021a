"""Semantic and feasibility checks of a validated run configuration, and its cost estimate.

The pydantic models (``isac_cli.config``) check each field and the invariants within one
model. What needs the scene (a UE inside a building, a target below the ground or flying
through a building), several stages at once (a CFAR window against the map size, a
trajectory against the CPI length) or this machine (peak memory) is checked here, before
anything is written. Each problem is an :class:`Issue` naming the manifest field to change;
the manifest loader turns the first into the one-line ``ManifestError``.

:func:`estimate_cost` is a pure function of the configuration: CPIs, map size, peak memory
and a rough run time (see its docstring for the model and its calibration).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any, Iterable

import numpy as np

from ..channel.scene import Scene
from ..config import RunConfig
from ..constants import ECHO_SHARE_BYTES, ECHO_SHARE_SCENARIOS, SPEED_OF_LIGHT

MIN_CLEARANCE_M = 1.0  # closest a target's path may pass the gNB or a UE, and the shortest baseline
MEMORY_FRACTION = 0.8  # of physical memory a single run may plan to use
DEFAULTS = {"num_range_bins": 4096, "num_doppler_bins": 128, "num_occasions": 64, "num_tones": 624,
            "array_elements": 4, "range_gate_span_m": 85.0, "num_cpi": 64}


@dataclass(frozen=True)
class Issue:
    """One problem: ``field`` (dotted manifest path), the value found, what would be accepted."""

    field: str
    value: str
    expected: str

    def line(self, file, prefix: str = "") -> str:
        return f"{file}: {prefix}{self.field}: got {self.value}; expected: {self.expected}"


def _v(x: Any) -> str:
    """Display of a value in an issue (floats short, tuples as lists)."""
    if isinstance(x, tuple):
        x = list(x)
    if isinstance(x, list):
        return "[" + ", ".join(_v(e) for e in x) + "]"
    if isinstance(x, float):
        return f"{x:.6g}"
    return repr(x)


# -- formatting ---------------------------------------------------------------------------

def _scaled(x: float, units) -> str:
    for unit, scale in units:
        if x >= scale:
            v = x / scale
            return f"{v:.3g} {unit}" if v < 1000 else f"{v:.0f} {unit}"
    return ""


def format_bytes(n: float) -> str:
    units = (("EiB", 2**60), ("PiB", 2**50), ("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10))
    return _scaled(n, units) or f"{n:.0f} B"


def format_seconds(s: float) -> str:
    units = (("years", 365.25 * 86400), ("days", 86400), ("h", 3600), ("min", 60), ("s", 1))
    return _scaled(s, units) or f"{s * 1e3:.3g} ms"


def machine_memory_bytes() -> int:
    """Physical memory of this machine (0 if unknown)."""
    try:
        return int(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return 0


# -- trajectories and CPIs -----------------------------------------------------------------

def trajectory_duration_s(traj) -> float:
    return float(traj.duration_s)


def num_cpis(cfg: RunConfig) -> int:
    """CPIs of a run (:attr:`~isac_cli.config.run.ScenarioConfig.resolved_num_cpi`; 0 when unknown)."""
    return int(cfg.resolved_num_cpi or 0)


def _shortest_target(cfg: RunConfig) -> int:
    return int(np.argmin([trajectory_duration_s(t.trajectory) for t in cfg.targets]))


def _describe_trajectory(traj) -> str:
    if traj.kind == "transit":
        length = float(np.linalg.norm(np.subtract(traj.end_m, traj.start_m)))
        return f"a {trajectory_duration_s(traj):.4g} s transit ({length:.4g} m at {traj.speed_mps:.4g} m/s)"
    if traj.kind == "waypoints":
        return (f"a {traj.duration_s:.4g} s waypoint path ({len(traj.points_m) - 1} legs, {traj.length_m:.4g} m at "
                f"{traj.speed_mps:.4g} m/s)")
    if traj.kind == "random":
        return f"a {traj.duration_s:.4g} s random path (seed {traj.seed}, {traj.num_turns + 1} legs)"
    return f"a {traj.duration_s:.4g} s hover"


def polyline_m(traj) -> np.ndarray | None:
    """The vertices [n, 3] [m] of a declared straight-leg path (transit, waypoints); None for a
    hover or a random path (its draws are checked through its box)."""
    if traj.kind == "transit":
        return np.array([traj.start_m, traj.end_m], float)
    if traj.kind == "waypoints":
        return np.array(traj.points_m, float)
    return None


# -- cost estimate -------------------------------------------------------------------------

@dataclass(frozen=True)
class MemoryTerm:
    """One array (or group) held at the peak: ``drivers`` are (field, value, growth over default)."""

    name: str
    bytes: float
    drivers: tuple[tuple[str, Any, float], ...] = ()
    shared: bool = False  # kept across runs by the process (the echo share), not freed with the run

    def driver(self) -> tuple[str, Any] | None:
        if not self.drivers:
            return None
        f, v, _ = max(self.drivers, key=lambda d: d[2])
        return f, v


@dataclass(frozen=True)
class Cost:
    num_cpi: int
    num_pairs: int
    map_shape: tuple[int, int, int]  # (ports, range bins, Doppler bins) of the largest pair's map
    terms: tuple[MemoryTerm, ...] = field(default=())
    seconds: float = 0.0  # one run, one process

    @property
    def map_bytes(self) -> int:
        p, r, d = self.map_shape
        return p * r * d * 8  # complex64

    @property
    def peak_bytes(self) -> float:
        return sum(t.bytes for t in self.terms)

    def largest(self) -> MemoryTerm:
        return max(self.terms, key=lambda t: t.bytes)

    def summary(self) -> str:
        p, r, d = self.map_shape
        pairs = f"{self.num_pairs} pair{'s' if self.num_pairs != 1 else ''}"
        return (f"{self.num_cpi} CPIs x {pairs}, map {p} x {r} x {d} complex64 ({format_bytes(self.map_bytes)}), "
                f"peak ~{format_bytes(self.peak_bytes)}, ~{format_seconds(self.seconds)} per run")


# Time model, fitted on the default flat_los configuration (4 rx ports, 64 occasions, 624 tones,
# 4096 x 128 map, 126 gated range bins), one thread: channel 8.5 ms per CPI and pair at
# estimate fidelity (+31 ms at waveform), sensing 16.3 ms gated and 26.7 ms with the full map.
MS_PER_H_ELEMENT = 5.3e-5      # channel synthesis per element of H [rx*tx, occ, tone] per (1 + targets) / 2
MS_PER_OFDM_SAMPLE = 7.3e-5    # waveform fidelity per sample of the OFDM grid [rx, occ, fft + cp]
MS_PER_IDFT_ELEMENT = 1.52e-5  # range IDFT (and the per-tone work before it) per output element
MS_PER_MAP_CELL = 5.1e-6       # Doppler DFT, power, CFAR per complex map cell
MS_PER_CPI_TRACKER = 0.5       # EKF tracker per CPI


def _gate_rows(cfg: RunConfig) -> int:
    """Range bins inside the range gate (the CFAR-tested rows), as SensingPipeline computes them."""
    s = cfg.sensing
    bin_m = cfg.numerology().range_bin_m
    lo, hi = s.range_gate_m
    return max(0, math.floor(hi / bin_m) - math.ceil(lo / bin_m) + 1)


def estimate_cost(cfg: RunConfig) -> Cost:
    """CPIs, map size, peak memory and run time of one run of ``cfg`` (a rough model).

    Peak memory is the sum of what one CPI holds (each array at its largest pair) plus what
    grows with the run: the channel estimates ``H`` of every pair (complex64) and the complex64
    true channel and echo and float64 noise they are synthesised from; the noise-free echoes the
    process keeps for its next seed (every CPI, pair and target, up to ``ECHO_SHARE_BYTES``); the
    sensing stage's working copies of ``H`` [rx*tx, occasions, tones]; the range IDFT output
    [ports, occasions, num_range_bins] complex64 and its zero-padded input; the range-Doppler map [ports, gated bins,
    num_doppler_bins] complex64 (the full ``num_range_bins`` rows when ``sensing.gated_map`` is
    false) with its padded input; four float32 power maps (power, statistic, margins); at
    waveform fidelity six complex128 OFDM grids [rx, occasions, fft_size + cp]; the per-CPI
    tables (~2 KiB per CPI and pair plus ~1 KiB per target truth row); hover trajectory grids
    (10 ms steps); and ~300 MiB for the interpreter and libraries.

    Time: per CPI and pair, channel synthesis and sensing scaled from the default sizes by the
    element counts above (constants ``MS_PER_*``, measured on one core), plus the tracker.
    """
    num = cfg.numerology()
    s, srs = cfg.sensing, cfg.srs
    n_rx = cfg.gnb.array.num_rows * cfg.gnb.array.num_cols
    ports = [c.gnb.array.num_rows * c.gnb.array.num_cols * u.num_tx_ports for c in cfg.cell_list for u in c.ues]
    pmax = max(ports)
    occ, tones, nr, nd = srs.num_occasions, srs.num_tones, s.num_range_bins, s.num_doppler_bins
    n_pairs, n_tgt = len(ports), len(cfg.targets)  # every cell's pairs
    c = num_cpis(cfg)
    rows = _gate_rows(cfg)
    train_r = max(s.cfar.training_cells[0], 0)
    g = rows + 2 * train_r if s.gated_map else nr  # Doppler-transformed range rows
    ofdm = num.fft_size + num.cp_length
    D = DEFAULTS
    span = s.range_gate_m[1] - s.range_gate_m[0]
    arr_field = "gnb.array.num_cols" if cfg.gnb.array.num_cols >= cfg.gnb.array.num_rows else "gnb.array.num_rows"
    h_drivers = (("srs.num_occasions", occ, occ / D["num_occasions"]),
                 ("srs.num_tones", tones, tones / D["num_tones"]),
                 (arr_field, getattr(cfg.gnb.array, arr_field.rsplit(".", 1)[1]), n_rx / D["array_elements"]))
    # the per-pair terms scale with the ports of the largest pair (its elements x UE ports)
    port_driver = h_drivers[2][:2] + (pmax / D["array_elements"],)
    map_drivers = (("sensing.num_doppler_bins", nd, nd / D["num_doppler_bins"]),
                   ("sensing.num_range_bins", nr, nr / D["num_range_bins"]))
    map_drivers += ((("sensing.range_gate_m", list(s.range_gate_m), span / D["range_gate_span_m"]),) if s.gated_map
                    else (("sensing.gated_map", False, nr / max(rows + 2 * train_r, 1)),))
    if cfg.num_cpi is not None or not cfg.targets:
        cpi_driver = ("num_cpi", cfg.num_cpi, c / D["num_cpi"])
    else:
        k = _shortest_target(cfg)
        cpi_driver = (f"targets.{k}.trajectory", _describe_trajectory(cfg.targets[k].trajectory), c / D["num_cpi"])
    terms = [
        MemoryTerm("channel estimates H of every pair [rx*tx, occasions, tones] complex64",
                   sum(ports) * occ * tones * 8.0, h_drivers),
        MemoryTerm("channel synthesis (complex64 true channel and echo, float64 noise)",
                   pmax * occ * tones * 8.0 * 3, h_drivers),
        MemoryTerm(f"noise-free echoes kept for the next seed (complex64, at most {format_bytes(ECHO_SHARE_BYTES)})",
                   0.0 if cfg.impairments.echo_diffuse_fraction > 0 else  # speckled echoes are the seed's own
                   min(float(ECHO_SHARE_BYTES), c * n_tgt * sum(ports) * occ * tones * 8.0), h_drivers + (cpi_driver,),
                   shared=True),
        MemoryTerm("sensing working copies of H [rx*tx, occasions, tones] complex64", pmax * occ * tones * 8.0 * 3,
                   h_drivers),
        MemoryTerm(f"range IDFT output [{pmax}, {occ}, {nr}] complex64 and its padded input",
                   pmax * occ * nr * 8.0 * 2,
                   (("sensing.num_range_bins", nr, nr / D["num_range_bins"]),
                    ("srs.num_occasions", occ, occ / D["num_occasions"]), port_driver)),
        MemoryTerm(f"range-Doppler map [{pmax}, {g}, {nd}] complex64 and its padded input",
                   pmax * g * (2.0 * nd + occ) * 8.0, map_drivers + (port_driver,)),
        MemoryTerm(f"power maps [{g}, {nd}] float32", g * nd * 4.0 * 4, map_drivers),
        MemoryTerm("per-CPI tables", c * n_pairs * (2048.0 + 1024.0 * n_tgt), (cpi_driver,)),
        MemoryTerm("interpreter and libraries", 300.0 * 2**20),
    ]
    if cfg.channel.fidelity == "waveform":
        terms.append(MemoryTerm(f"waveform OFDM grids [{n_rx}, {occ}, {ofdm}] complex128", n_rx * occ * ofdm * 16.0 * 6,
                                (("srs.num_occasions", occ, occ / D["num_occasions"]),
                                 ("channel.fidelity", "waveform", 1.0))))
    for i, t in enumerate(cfg.targets):
        if t.trajectory.kind == "hover":
            steps = t.trajectory.duration_s / 0.01 + 2
            terms.append(MemoryTerm(f"hover grid of targets.{i} (10 ms steps)", steps * 3 * 8.0 * 5,
                                    ((f"targets.{i}.trajectory.duration_s", t.trajectory.duration_s, 1.0),)))
    per_cpi_ms = MS_PER_CPI_TRACKER
    for p in ports:
        ms = MS_PER_H_ELEMENT * p * occ * tones * (1 + n_tgt) / 2
        if cfg.channel.fidelity == "waveform":
            ms += MS_PER_OFDM_SAMPLE * n_rx * occ * ofdm
        ms += MS_PER_IDFT_ELEMENT * p * occ * nr + MS_PER_MAP_CELL * p * g * nd
        per_cpi_ms += ms
    return Cost(c, n_pairs, (pmax, g, nd), tuple(terms), c * per_cpi_ms / 1e3)


def process_peak_bytes(runs: Iterable[tuple]) -> float:
    """Peak memory of one process that computes every one of ``runs`` in turn (a pool worker, a
    Dask worker, ``--jobs 1``): the largest run's own arrays plus the echoes the process keeps
    across runs.

    The echo share (:class:`isac_cli.channel.emulator._EchoShare`) keeps up to
    ``ECHO_SHARE_SCENARIOS`` scenarios and ``ECHO_SHARE_BYTES`` in all, so a process that runs
    several configurations can hold several scenarios' echoes at once, more than any one run's
    estimate counts: at most the ``ECHO_SHARE_SCENARIOS`` largest distinct scenarios, capped at
    ``ECHO_SHARE_BYTES``. Configurations of one scenario in one scene (differing only downstream
    of the channel) share one entry, as the share keys them; the same scenario in another scene
    (a campaign and its canyon twin) is another entry.

    ``runs`` : ``(RunConfig, Cost)`` or ``(RunConfig, Cost, Scene)`` tuples (no scene: one scene
    for all).
    """
    own, kept = 0.0, {}
    for cfg, cost, *scene in runs:
        own = max(own, sum(t.bytes for t in cost.terms if not t.shared))
        echo = sum(t.bytes for t in cost.terms if t.shared)
        if echo > 0:
            key = (cfg.scenario().model_dump_json(), scene[0].model_dump_json() if scene and scene[0] else "")
            kept[key] = max(kept.get(key, 0.0), echo)
    largest = sorted(kept.values())[-ECHO_SHARE_SCENARIOS:]
    return own + min(float(ECHO_SHARE_BYTES), sum(largest))


# -- the checks ----------------------------------------------------------------------------

def _nonfinite(obj, path: str = "") -> Iterable[tuple[str, float]]:
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _nonfinite(v, f"{path}.{k}" if path else str(k))
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            yield from _nonfinite(v, f"{path}.{i}")
    elif isinstance(obj, float) and not math.isfinite(obj):
        yield path, obj


def scene_issues(scene: Scene) -> list[Issue]:
    """Problems of the scene file itself (reported against the scene file)."""
    return [Issue(p, _v(v), "a finite number") for p, v in _nonfinite(scene.model_dump())]


def _inside(p, lo, hi) -> np.ndarray:
    """Which boxes strictly contain point ``p``."""
    p = np.asarray(p, float)
    return np.all((p > lo) & (p < hi), axis=1)


def _segment_point_distance(a, b, p) -> float:
    a, b, p = (np.asarray(x, float) for x in (a, b, p))
    d = b - a
    t = np.clip(np.dot(p - a, d) / np.dot(d, d), 0.0, 1.0) if np.dot(d, d) > 0 else 0.0
    return float(np.linalg.norm(a + t * d - p))


def _segment_enters_box(a, b, lo, hi) -> float | None:
    """Parameter in [0, 1] where segment a -> b first enters the open box (lo, hi), else None."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    t0, t1 = 0.0, 1.0
    for k in range(3):
        if d[k] == 0.0:
            if not lo[k] < a[k] < hi[k]:
                return None
            continue
        u0, u1 = (lo[k] - a[k]) / d[k], (hi[k] - a[k]) / d[k]
        t0, t1 = max(t0, min(u0, u1)), min(t1, max(u0, u1))
    return t0 if t0 < t1 else None


def _geometry_issues(cfg: RunConfig, scene: Scene) -> Iterable[Issue]:
    z_g = scene.ground.z_m
    lo, hi = scene.box_arrays()
    names = [b.name for b in scene.buildings]
    gnb = np.asarray(cfg.gnb.position_m, float)

    def placed(field_, p, what):
        if p[2] < z_g:
            yield Issue(field_, _v(list(p)), f"{what} above the ground (z >= {z_g:g} m)")
        hit = np.nonzero(_inside(p, lo, hi))[0] if len(names) else []
        if len(hit):
            b = scene.buildings[hit[0]]
            yield Issue(field_, _v(list(p)), f"{what} outside building {b.name!r} (x {_v(b.x_m)}, y {_v(b.y_m)}, "
                        f"height {b.height_m:g} m)")

    yield from placed("gnb.position_m", cfg.gnb.position_m, "a gNB")
    for i, u in enumerate(cfg.ues):
        yield from placed(f"ues.{i}.position_m", u.position_m, "a UE")
        base = float(np.linalg.norm(np.asarray(u.position_m) - gnb))
        if base < MIN_CLEARANCE_M:
            yield Issue(f"ues.{i}.position_m", _v(list(u.position_m)),
                        f"a UE at least {MIN_CLEARANCE_M:g} m from the gNB at gnb.position_m {_v(cfg.gnb.position_m)} "
                        f"(bistatic baseline {base:.3g} m)")
    nodes = [("the gNB", cfg.gnb.position_m)] + [(f"UE {u.name!r}", u.position_m) for u in cfg.ues]
    for i, t in enumerate(cfg.targets):
        tr = t.trajectory
        f = f"targets.{i}.trajectory"
        verts = polyline_m(tr)
        if verts is not None:
            names_v = (("start_m", "end_m") if tr.kind == "transit" else
                       tuple(f"points_m.{j}" for j in range(len(verts))))
            for name, p in zip(names_v, verts):
                if p[2] < z_g:
                    yield Issue(f"{f}.{name}", _v(list(p)), f"a target above the ground (z >= {z_g:g} m)")
            for a, b_ in zip(verts[:-1], verts[1:]):
                path = f"{'transit' if tr.kind == 'transit' else 'leg'} {_v(list(a))} -> {_v(list(b_))}"
                for what, p in nodes:
                    d = _segment_point_distance(a, b_, p)
                    if d < MIN_CLEARANCE_M:
                        yield Issue(f, path, f"a path at least {MIN_CLEARANCE_M:g} m from {what} at {_v(p)} "
                                    f"(it passes {d:.3g} m away)")
                for k, b in enumerate(scene.buildings):
                    s = _segment_enters_box(a, b_, lo[k], hi[k])
                    if s is not None:
                        at = np.asarray(a) + s * np.subtract(b_, a)
                        yield Issue(f, path, f"a path clear of building {b.name!r} (it enters the box at "
                                    f"{_v(list(at))})")
        elif tr.kind == "random":
            if tr.altitude_m[0] < z_g:
                yield Issue(f"{f}.altitude_m", _v(list(tr.altitude_m)), f"altitudes above the ground (>= {z_g:g} m)")
            if len(names):
                (x0, x1), (y0, y1) = tr.area_m
                over = [b.name for b in scene.buildings if b.x_m[0] < x1 and b.x_m[1] > x0 and b.y_m[0] < y1
                        and b.y_m[1] > y0 and b.height_m > tr.altitude_m[0]]
                if over:
                    yield Issue(f"{f}.area_m", _v([list(a) for a in tr.area_m]), f"a box clear of the buildings "
                                f"or altitudes above them (building {over[0]!r} reaches into it)")
        else:
            c = tr.centre_m
            if c[2] < z_g:
                yield Issue(f"{f}.centre_m", _v(list(c)), f"a hover centre above the ground (z >= {z_g:g} m)")
            for what, p in nodes:
                d = float(np.linalg.norm(np.subtract(c, p)))
                if d < MIN_CLEARANCE_M:
                    yield Issue(f"{f}.centre_m", _v(list(c)), f"a hover centre at least {MIN_CLEARANCE_M:g} m from "
                                f"{what} at {_v(p)}")
            hit = np.nonzero(_inside(c, lo, hi))[0] if len(names) else []
            if len(hit):
                yield Issue(f"{f}.centre_m", _v(list(c)), f"a hover centre outside building {names[hit[0]]!r}")


def _trajectory_issues(cfg: RunConfig) -> Iterable[Issue]:
    num = cfg.numerology()
    cpi_s = num.cpi_s
    short = True
    for i, t in enumerate(cfg.targets):
        dur = trajectory_duration_s(t.trajectory)
        if not dur >= cpi_s:
            short = False
            yield Issue(f"targets.{i}.trajectory", _describe_trajectory(t.trajectory),
                        f"a trajectory lasting at least one CPI ({cpi_s:.4g} s = srs.period_s x srs.num_occasions)")
        elif cfg.num_cpi is not None and cfg.num_cpi * cpi_s > dur * (1 + 1e-9):
            short = False  # the target would fly on past its end (or its random walk run out)
            yield Issue("num_cpi", _v(cfg.num_cpi), f"at most {int(np.floor(dur / cpi_s + 1e-9))} CPIs: "
                        f"targets.{i} ({_describe_trajectory(t.trajectory)}) ends after {dur / cpi_s:.4g} CPIs of "
                        f"{cpi_s:.4g} s")
    if cfg.num_cpi is None and not cfg.targets:
        yield Issue("num_cpi", "None", "a CPI count (there is no target trajectory to take it from)")
    if short and cfg.targets:
        yield from _aliasing_issues(cfg, num)
    n = num_cpis(cfg)
    for j, c in enumerate(cfg.sensing.rd_snapshot_cpis):
        if not 0 <= c < max(n, 1):
            yield Issue(f"sensing.rd_snapshot_cpis.{j}", _v(c), f"a CPI index in 0..{n - 1} (the run has {n} CPIs)")


MAX_CHECK_SAMPLES = 20_001  # times at which a long run's trajectories are checked


def _run_times_s(cfg: RunConfig, num) -> np.ndarray:
    """The SRS occasions of the run [s] (the times the channel renders); for a long run, that
    many instants spread evenly over it (trajectories vary on scales of seconds)."""
    n = num_cpis(cfg) * cfg.srs.num_occasions
    if n <= MAX_CHECK_SAMPLES:
        return np.arange(n) * cfg.srs.period_s
    return np.linspace(0.0, (n - 1) * cfg.srs.period_s, MAX_CHECK_SAMPLES)


def _trajectories(cfg: RunConfig):
    """``(trajectories, None)`` of the run (:func:`~isac_cli.channel.kinematics.make_trajectories`),
    or ``(None, TrajectoryError)`` naming the target whose random path cannot be drawn."""
    from ..channel.kinematics import TrajectoryError, make_trajectories

    try:
        return make_trajectories(cfg.targets), None
    except TrajectoryError as exc:
        return None, exc


def _aliasing_issues(cfg: RunConfig, num) -> Iterable[Issue]:
    """A target whose bistatic range rate leaves +-lambda PRF / 2 at some SRS occasion: its
    Doppler would alias (40 m/s reads as -0.49 m/s), so it is refused, not silently folded."""
    from ..geometry import range_rate

    trajectories, err = _trajectories(cfg)
    if trajectories is None:
        yield Issue(f"targets.{err.index}.trajectory", _describe_trajectory(cfg.targets[err.index].trajectory),
                    err.detail)
        return

    nyq = num.range_rate_nyquist_mps
    t = _run_times_s(cfg, num)
    if not len(t):
        return
    for i, (tc, tr) in enumerate(zip(cfg.targets, trajectories)):
        if tc.trajectory.kind == "random" and 2 * tc.trajectory.speed_mps[1] > nyq:
            yield Issue(f"targets.{i}.trajectory.speed_mps", _v(list(tc.trajectory.speed_mps)),
                        f"speeds up to {nyq / 2:.4g} m/s (a bistatic range rate reaches twice the speed; the "
                        f"unambiguous range rate is +-lambda PRF / 2 = +-{nyq:.4g} m/s)")
            return
        pos, vel = tr.state(t)
        for k, (g, u) in enumerate(cfg.bistatic_pairs):
            rr = np.abs(range_rate(pos, vel, g, u))
            j = int(np.argmax(rr))
            if rr[j] > nyq:
                yield Issue(f"targets.{i}.trajectory", _describe_trajectory(tc.trajectory),
                            f"a bistatic range rate within the unambiguous +-lambda PRF / 2 = +-{nyq:.4g} m/s "
                            f"(pair {k} sees {rr[j]:.4g} m/s at t = {t[j]:.4g} s; its Doppler would alias)")
                return


def _scene_bounds_issues(cfg: RunConfig, scene: Scene) -> Iterable[Issue]:
    """The gNB, the UEs and every target position of the run inside the scene's boundary."""
    (x0, x1), (y0, y1) = scene.boundary_x_m, scene.boundary_y_m

    def outside(p) -> bool:
        p = np.atleast_2d(np.asarray(p, float))
        return bool(np.any((p[:, 0] < x0) | (p[:, 0] > x1) | (p[:, 1] < y0) | (p[:, 1] > y1)))

    box = f"the scene's boundary x {_v([x0, x1])}, y {_v([y0, y1])}"
    if outside(cfg.gnb.position_m):
        yield Issue("gnb.position_m", _v(list(cfg.gnb.position_m)), f"a gNB inside {box}")
    for i, u in enumerate(cfg.ues):
        if outside(u.position_m):
            yield Issue(f"ues.{i}.position_m", _v(list(u.position_m)), f"a UE inside {box}")
    if not cfg.targets or num_cpis(cfg) < 1:
        return
    trajectories, _ = _trajectories(cfg)
    if trajectories is None:  # reported by the trajectory checks
        return
    t = _run_times_s(cfg, cfg.numerology())
    for i, (tc, traj) in enumerate(zip(cfg.targets, trajectories)):
        tr = tc.trajectory
        pos = np.array([tr.start_m, tr.end_m], float) if tr.kind == "transit" and num_cpis(cfg) * \
            cfg.numerology().cpi_s <= tr.duration_s * (1 + 1e-9) else traj.state(t)[0]
        if outside(pos):
            p = pos[np.argmax((pos[:, 0] < x0) | (pos[:, 0] > x1) | (pos[:, 1] < y0) | (pos[:, 1] > y1))]
            yield Issue(f"targets.{i}.trajectory", _describe_trajectory(tr),
                        f"a target inside {box} for the whole run (it reaches ({', '.join(f'{v:.2f}' for v in p)}) m)")


RCS_LIMITS_DBSM = (-100.0, 100.0)  # an insect is about -40 dBsm, a ship about +70: beyond is a typo


def _radio_issues(cfg: RunConfig) -> Iterable[Issue]:
    if cfg.channel.fidelity == "waveform":
        for i, u in enumerate(cfg.ues):
            if u.num_tx_ports != 1:
                yield Issue(f"ues.{i}.num_tx_ports", _v(u.num_tx_ports), "1 at channel.fidelity: waveform "
                            "(one SRS port per UE)")
    for i, t in enumerate(cfg.targets):
        r = t.rcs
        dbsm = r.rcs_dbsm if r.kind == "explicit" else (  # pi r^2 S^2 in logs: no overflow for any radius
            10 * math.log10(math.pi) + 20 * math.log10(r.radius_m) + 20 * math.log10(r.scattering_coefficient))
        if not RCS_LIMITS_DBSM[0] <= dbsm <= RCS_LIMITS_DBSM[1]:
            f, v = ("rcs_dbsm", r.rcs_dbsm) if r.kind == "explicit" else ("radius_m", r.radius_m)
            got = "" if r.kind == "explicit" else f" (this sphere: {dbsm:.4g} dBsm)"
            yield Issue(f"targets.{i}.rcs.{f}", _v(v), f"an RCS within {RCS_LIMITS_DBSM[0]:g}..{RCS_LIMITS_DBSM[1]:g} "
                        f"dBsm{got}")
    yield from _report_limit_issues(cfg)
    yield from _uplink_issues(cfg)


def _report_limit_issues(cfg: RunConfig) -> Iterable[Issue]:
    """The SM-SENS report limits the run's sender and receiver derive (``sm_sens.run_limits``,
    the very call of the sensing stage) must be ones the report can carry."""
    from ..phy.sm_sens import RANGE_RATE_MAX_CAP_MPS, ReportError, run_limits

    nyq = cfg.numerology().range_rate_nyquist_mps
    try:
        run_limits(float(cfg.sensing.range_gate_m[1]), nyq)
    except ReportError:
        if nyq * (1 + 1e-6) > RANGE_RATE_MAX_CAP_MPS or not math.isfinite(nyq):
            f, v = (("srs.period_s", cfg.srs.period_s) if "period_s" in cfg.srs.model_fields_set
                    else ("radio.carrier_hz", cfg.radio.carrier_hz))
            yield Issue(f, _v(v), f"a carrier and SRS period whose unambiguous range rate lambda / (2 srs.period_s) "
                        f"= {nyq:.5g} m/s fits the SM-SENS report's {RANGE_RATE_MAX_CAP_MPS:g} m/s")


def _uplink_issues(cfg: RunConfig) -> Iterable[Issue]:
    """The loaded link's slot grid and grant sizes, through the objects the channel stage builds."""
    ul = cfg.channel.uplink
    if ul is None:
        return
    from ..channel.uplink import UplinkFrame

    frame = UplinkFrame(ul.tdd_pattern, cfg.radio.scs_hz, cfg.srs.period_s, ul.srs_slot, ul.srs_symbol,
                        ul.dmrs_additional_position, ul.dmrs_type_a_position)
    try:
        frame.slots_per_period
    except ValueError as exc:
        yield Issue("srs.period_s", _v(cfg.srs.period_s), f"a whole number of TDD periods ({exc})")
        return
    period = frame.period_pattern
    if "U" not in period:
        yield Issue("channel.uplink.tdd_pattern", _v(ul.tdd_pattern), "a pattern with at least one uplink slot 'U' "
                    "(the SRS is sent in one)")
        return
    if ul.srs_slot is not None and not (ul.srs_slot < len(period) and period[ul.srs_slot] == "U"):
        ups = [j for j, k in enumerate(period) if k == "U"]
        yield Issue("channel.uplink.srs_slot", _v(ul.srs_slot), f"an uplink slot of the SRS period {period!r}: one "
                    f"of {ups}")
        return
    nprb = cfg.radio.num_prb
    if ul.max_prb is not None and ul.max_prb > nprb:
        yield Issue("channel.uplink.max_prb", _v(ul.max_prb), f"at most the carrier's radio.num_prb = {nprb} PRB")
    elif ul.min_grant_prb > (ul.max_prb or nprb):
        yield Issue("channel.uplink.min_grant_prb", _v(ul.min_grant_prb),
                    f"at most channel.uplink.max_prb = {ul.max_prb or nprb} PRB")


# Windows scipy.signal.get_window builds from the name alone (a fixed list, so `isac validate`
# does not import scipy.signal; tests/test_manifest_errors.py checks scipy accepts each one).
WINDOW_NAMES = frozenset({"barthann", "bartlett", "blackman", "blackmanharris", "bohman", "boxcar", "cosine",
                          "exponential", "flattop", "hamming", "hann", "lanczos", "nuttall", "parzen", "taylor",
                          "triang", "tukey"})


def _window_ok(name: str) -> bool:
    return name in ("none", "rect") or name in WINDOW_NAMES


def _sensing_issues(cfg: RunConfig) -> Iterable[Issue]:
    s, srs = cfg.sensing, cfg.srs
    num = cfg.numerology()
    for f, name in (("sensing.range_window", s.range_window), ("sensing.doppler_window", s.doppler_window)):
        if not _window_ok(name):
            yield Issue(f, _v(name), "'none', 'rect' or a window scipy.signal.get_window knows by name alone "
                        "(hann, hamming, blackman, blackmanharris, bartlett, ...)")
    if s.num_range_bins < srs.num_tones:
        yield Issue("sensing.num_range_bins", _v(s.num_range_bins),
                    f"at least srs.num_tones = {srs.num_tones} (the range IDFT zero-pads the tones)")
    if s.num_doppler_bins < srs.num_occasions:
        yield Issue("sensing.num_doppler_bins", _v(s.num_doppler_bins),
                    f"at least srs.num_occasions = {srs.num_occasions} (the Doppler DFT zero-pads the occasions)")
    (gr, gd), (tr, td) = s.cfar.guard_cells, s.cfar.training_cells
    if min(gr, gd) < 0:
        yield Issue("sensing.cfar.guard_cells", _v([gr, gd]), "non-negative guard half-sizes (range, Doppler)")
    elif min(tr, td) < 0 or tr < gr or td < gd:
        yield Issue("sensing.cfar.training_cells", _v([tr, td]),
                    f"training half-sizes enclosing sensing.cfar.guard_cells {_v([gr, gd])} (>= in each axis)")
    else:
        num_ref = (2 * tr + 1) * (2 * td + 1) - (2 * gr + 1) * (2 * gd + 1)
        num_half = tr * (2 * td + 1) - gr * (2 * gd + 1)
        if num_ref < 1 or (s.cfar.kind == "go" and num_half < 1):
            yield Issue("sensing.cfar.training_cells", _v([tr, td]),
                        f"a training ring with cells outside sensing.cfar.guard_cells {_v([gr, gd])}")
        if 2 * td + 1 > s.num_doppler_bins:
            yield Issue("sensing.cfar.training_cells", _v([tr, td]),
                        f"a window no wider than the map: 2 x {td} + 1 Doppler cells > sensing.num_doppler_bins "
                        f"= {s.num_doppler_bins}")
        if 2 * tr + 1 > s.num_range_bins:
            yield Issue("sensing.cfar.training_cells", _v([tr, td]),
                        f"a window no wider than the map: 2 x {tr} + 1 range cells > sensing.num_range_bins "
                        f"= {s.num_range_bins}")
    amb = SPEED_OF_LIGHT / num.tone_spacing_hz
    if _gate_rows(cfg) < 1:
        yield Issue("sensing.range_gate_m", _v(s.range_gate_m),
                    f"a gate holding at least one range bin of {num.range_bin_m:.4g} m")
    elif s.range_gate_m[1] >= amb:
        yield Issue("sensing.range_gate_m", _v(s.range_gate_m),
                    f"a maximum below the unambiguous excess range {amb:.5g} m (c / (srs.comb x radio.scs_hz))")
    if s.pair_range_gates_m is not None:
        num_pairs = sum(len(c.ues) for c in cfg.scenario().cell_list)
        if len(s.pair_range_gates_m) != num_pairs:
            yield Issue("sensing.pair_range_gates_m", _v([list(g) for g in s.pair_range_gates_m]),
                        f"one (min, max) gate per bistatic pair: {num_pairs} (the run's UEs, in order)")
    nyq = num.range_rate_nyquist_mps
    if s.doppler_gate_mps[0] >= nyq:
        yield Issue("sensing.doppler_gate_mps", _v(s.doppler_gate_mps),
                    f"a minimum below the unambiguous range rate {nyq:.4g} m/s (lambda PRF / 2)")


def _tracker_issues(cfg: RunConfig) -> Iterable[Issue]:
    t = cfg.tracker
    if t.confirm_m > t.confirm_n:
        yield Issue("tracker.confirm_m", _v(t.confirm_m), f"at most tracker.confirm_n = {t.confirm_n} "
                    "(M-of-N confirmation; more would never confirm a track)")


def memory_issue(cost: Cost, limit_bytes: float, physical_bytes: float | None = None) -> Issue | None:
    """The issue if the estimated peak exceeds ``limit_bytes``, naming the field driving the largest term."""
    if limit_bytes <= 0 or cost.peak_bytes <= limit_bytes:
        return None
    big = cost.largest()
    drv = big.driver() or ("(top level)", None)
    have = f"have {format_bytes(limit_bytes)} usable"
    if physical_bytes:
        have += f" of {format_bytes(physical_bytes)}"
    value = drv[1] if isinstance(drv[1], str) and drv[0].startswith("targets.") else _v(drv[1])
    return Issue(drv[0], value, f"a run that fits in memory (needs ~{format_bytes(cost.peak_bytes)} at peak, "
                 f"mostly the {big.name}; {have})")


def _cell_issues(cfg: RunConfig, scene: Scene) -> Iterable[Issue]:
    """The further cells' gNBs and UEs checked as the first cell's are (placement, clearance,
    the scene's boundary), each issue named by its ``cells.<i>.`` field."""
    for i, c in enumerate(cfg.cells):
        sub = cfg.model_copy(update={"gnb": c.gnb, "ues": c.ues, "cells": [], "targets": []})
        for issue in (*_geometry_issues(sub, scene), *_scene_bounds_issues(sub, scene)):
            if issue.field.startswith(("gnb", "ues")):
                yield Issue(f"cells.{i}.{issue.field}", issue.value, issue.expected)


def config_issues(cfg: RunConfig, scene: Scene, memory_bytes: float | None = None) -> list[Issue]:
    """Problems of one resolved configuration, the first group that has any: geometry, radio,
    sensing, tracker, then memory (before the trajectory checks, so a CPI made enormous by
    ``srs.num_occasions`` is blamed on that field), then trajectories, CPI counts and range-rate
    aliasing, then everything of the run inside the scene's boundary.
    ``memory_bytes``: physical memory to check against (default: this machine's; 0 skips the
    memory check). Registered names are the manifest loader's check."""
    phys = machine_memory_bytes() if memory_bytes is None else memory_bytes

    def memory(c):
        m = memory_issue(estimate_cost(c), MEMORY_FRACTION * phys, phys) if phys else None
        return [m] if m is not None else []

    for gen in (lambda c: _geometry_issues(c, scene), lambda c: _cell_issues(c, scene), _radio_issues,
                _sensing_issues, _tracker_issues, memory, _trajectory_issues, lambda c: _scene_bounds_issues(c, scene)):
        out = list(gen(cfg))
        if out:
            return out  # later checks may assume the earlier ones passed
    return []

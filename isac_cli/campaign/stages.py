"""The nodes of one run: each a pure function of (its config slice, upstream artifacts, seed).

Stages (truth -> sensing -> tracking) chain their keys: ``key = hash(stage, version, config
slice, seed?, upstream key)``, so a configuration that differs only in tracker settings reuses
the cached detections. Then one node per metric family (or study) the manifest lists
(:func:`family_nodes`): its key hashes the family, its version, the run's configuration, scene
and seed, and the identity of every artifact it reads (the key of the stage that produced it,
or the artifact's own sha256 for a table no stage produces, such as a live run's latency);
its outputs are ``metrics.<family>`` (tidy rows) and ``metrics.<family>.<table>``.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pandas as pd

from ..channel.scene import Scene
from ..config import RunConfig, ScenarioConfig, SensingConfig, TrackerConfig
from ..determinism import compute_boundary
from ..phy.preprocess import srs_estimate
from ..plugins import RunData, compute_family
from .store import canonical_hash, family_artifact, rows_frame

# Wall-clock tables: excluded from the artifact hashes (they cannot be bit-identical).
TIMING_ARTIFACTS = {"timing", "tracker_timing"}
STAGE_VERSION = {"truth": 4, "sensing": 8, "tracking": 3}  # bump when a stage changes (truth 4: the rendered RCS; sensing 8: factored range DFT)


@dataclass(frozen=True)
class Stage:
    """One cached stage: ``compute(**slices, scene=, seed=, upstream=)`` -> tables.

    ``slices(cfg)`` picks the configuration the stage reads (and is hashed into its key).
    """

    name: str
    outputs: tuple[str, ...]
    seeded: bool
    upstream: str | None
    slices: Callable[[RunConfig], dict]
    compute: Callable[..., dict[str, pd.DataFrame]]
    uses_scene: bool = True


def _dump(v):
    return v.model_dump(mode="json") if hasattr(v, "model_dump") else v


def stage_keys(cfg: RunConfig, scene: Scene, seed: int) -> dict[str, str]:
    keys: dict[str, str] = {}
    for st in STAGES:
        keys[st.name] = canonical_hash({
            "stage": st.name, "version": STAGE_VERSION[st.name],
            "config": {k: _dump(v) for k, v in st.slices(cfg).items()},
            "scene": scene.model_dump(mode="json") if st.uses_scene else None,
            "seed": seed if st.seeded else None, "upstream": keys.get(st.upstream),
        })
    return keys


def channel_key(cfg: RunConfig, scene: Scene, seed: int) -> str:
    """What the channel of a run reads up to the gNB's output stage (the scenario but its
    ``channel.output_stage``, the scene, the seed: :meth:`ChannelEmulator.front
    <isac_cli.channel.emulator.ChannelEmulator.front>`). Runs with the same channel key and
    different sensing keys (another output stage, CFAR, deflation rank ...) are variants of one
    channel (:func:`compute_sensing_variants`)."""
    return canonical_hash({"channel": {"scenario": _front_dump(cfg.scenario()), "scene": _dump(scene)},
                           "seed": seed})


def _front_dump(scenario: ScenarioConfig) -> dict:
    d = _dump(scenario)
    # the front reads no output stage (the cells of a multi-cell scenario have none of their own)
    del d["channel"]["output_stage"]
    return d


def node_keys(cfg: RunConfig, scene: Scene, seed: int, artifact_hashes: dict[str, str] | None = None) -> dict[str, str]:
    """Keys of every node of a run: the stages, then each family node (see the module docstring).

    ``artifact_hashes``: sha256 of artifacts no stage produces (a live run's ``latency``).
    """
    keys = stage_keys(cfg, scene, seed)
    for node in family_nodes(cfg):
        keys[node.name] = node.key(cfg, scene, seed, keys, artifact_hashes or {})
    return keys


@compute_boundary
def run_stage(st: Stage, cfg: RunConfig, scene: Scene, seed: int, upstream: dict) -> dict[str, pd.DataFrame]:
    return st.compute(**st.slices(cfg), scene=scene, seed=seed, upstream=upstream)


@compute_boundary
def compute_truth(scenario: ScenarioConfig, scene: Scene, seed: int, upstream) -> dict[str, pd.DataFrame]:
    from ..channel.emulator import ChannelEmulator

    if not scenario.cells:
        return {"truth": ChannelEmulator(scenario, scene).truth()}
    frames, offset = [], 0
    for cell, sc in enumerate(scenario.cell_scenarios()):
        t = ChannelEmulator(sc, scene).truth()
        t["pair"] = t["pair"] + offset
        t.insert(t.columns.get_loc("pair") + 1, "cell", cell)
        frames.append(t)
        offset += len(sc.ues)
    truth = pd.concat(frames, ignore_index=True)
    return {"truth": truth.sort_values(["cpi", "target", "pair"], kind="stable").reset_index(drop=True)}


SNAPSHOT_COLUMNS = ["cpi", "pair", "deflation", "range_bin", "range_m", "doppler_bin", "range_rate_mps", "power"]


class SensingSource:
    """The sensing stage one CPI at a time: channel emulation, the gNB pipeline, and the rows
    of the stage's tables recorded from each report as the SM-SENS wire carries it.

    :func:`compute_sensing` drives it in a loop; the live gNB (:mod:`isac_cli.live.gnb`) drives
    it on the radio clock and puts the encoded reports on its transports in between, so both
    produce the same tables from one implementation.
    """

    def __init__(self, scenario: ScenarioConfig, sensing: SensingConfig, scene: Scene, seed: int, cell: int = 0,
                 emulator=None, share_echoes: bool = True):
        from ..channel.emulator import ChannelEmulator
        from ..phy.pipeline import SensingPipeline
        from ..phy.sm_sens import run_limits

        if type(scenario) is not ScenarioConfig:
            scenario = scenario.scenario()
        cells = scenario.cell_scenarios()
        if not 0 <= cell < len(cells):
            raise ValueError(f"cell {cell}: the scenario has {len(cells)} cell(s)")
        # one cell's gNB: its own pairs (numbered after the earlier cells') and its own streams
        self.cell = int(cell)
        self.pair_offset = sum(len(c.ues) for c in scenario.cell_list[:cell])
        self.multicell = bool(scenario.cells)
        self.scenario, self.sensing, self.seed = cells[cell], sensing, cell_seed(int(seed), cell)
        # ``emulator``: another source's, of the same scenario, scene, seed and cell (a sensing
        # variant of the same channel, :func:`compute_sensing_variants`)
        # ``share_echoes``: keep the noise-free echoes for this process's next run of the scenario
        # (the next seed); a process that runs one seed (the live gNB) has no use for them
        self.em = ChannelEmulator(self.scenario, scene, share_echoes=share_echoes) if emulator is None else emulator
        self.phy = SensingPipeline.from_config(self.scenario, sensing)
        # the report's fields carry what the gates can produce (the receiver expects the same):
        # range_gate_m, which holds every per-pair gate
        self.limits = run_limits(*self.phy.report_limits_m)
        self.num_pairs = len(self.em.pairs)
        gates = sensing.pair_range_gates_m
        # one pipeline per pair when the pairs have their own range gates
        self.pair_phy = [self.phy] * self.num_pairs if gates is None else [
            SensingPipeline.from_config(self.scenario, sensing.model_copy(update={"range_gate_m": tuple(gates[
                self.pair_offset + k]), "pair_range_gates_m": None})) for k in range(self.num_pairs)]
        self.num_cpi = int(self.em.num_cpi)
        self.t_cpi = float(self.em.t_cpi)
        self.rows, self.dets, self.timing, self.snaps = [], [], [], []
        self.margin_hist: dict[int, np.ndarray] = {}
        self.snapshot_cpis = set(sensing.rd_snapshot_cpis)

    def t_s(self, c: int) -> float:
        return float(self.em.cpi_centre(c))

    @compute_boundary
    def channel(self, c: int):
        """``(hs, diag, channel_ms)`` of CPI ``c``, or None when the CPI is lost whole (its
        rows are recorded here: one per pair, flagged dropped)."""
        got = self.channel_front(c)
        if got is None:
            return None
        front, front_ms = got
        hs, diag, finish_ms = self.channel_finish(front)
        return hs, diag, front_ms + finish_ms

    @compute_boundary
    def channel_front(self, c: int):
        """``(front, channel_ms)`` of CPI ``c`` up to the output stage
        (:meth:`~isac_cli.channel.emulator.ChannelEmulator.front`), or None when it is lost whole."""
        t0 = time.perf_counter()
        if self.em.dropped(c, self.seed):
            self.record_dropped(c, (time.perf_counter() - t0) * 1e3)
            return None
        return self.em.front(c, self.seed), (time.perf_counter() - t0) * 1e3

    @compute_boundary
    def channel_finish(self, front):
        """``(hs, diag, channel_ms)``: ``front`` behind this source's own output stage (the
        emulator may be another variant's, :func:`compute_sensing_variants`)."""
        t0 = time.perf_counter()
        hs, diag = self.em.finish(front, self.scenario.channel.output_stage)
        return hs, diag, (time.perf_counter() - t0) * 1e3

    def record_dropped(self, c: int, channel_ms: float) -> None:
        """The rows of a CPI lost whole: one per pair, flagged dropped."""
        for k in range(self.num_pairs):
            self.rows.append({"cpi": c, "t_s": self.t_s(c), "pair": self.pair_offset + k, "dropped": True,
                              "num_detections": 0, **self._cell_col})
            self.timing.append({"cpi": c, "pair": self.pair_offset + k, "channel_ms": channel_ms})

    @compute_boundary
    def warm_up(self) -> float:
        """CPI 0's channel and the gNB pipeline run once, recording nothing: the one-time costs
        (the compiled OS-CFAR's load, transform tables) fall before the first measured CPI.
        Both are pure functions of (configuration, seed, CPI), so nothing recorded changes.
        Returns its duration [ms]."""
        t0 = time.perf_counter()
        received, _ = self.em.cpi(0, self.seed)
        self.phy.process(srs_estimate(received[0]), 0, 0, self.t_s(0))
        return (time.perf_counter() - t0) * 1e3

    @compute_boundary
    def sense(self, c: int, k: int, received):
        """The gNB of one pair (``k``: the cell's own index): its SRS channel estimate of what it
        received (:func:`~isac_cli.phy.preprocess.srs_estimate`), then the sensing pipeline; returns
        ``(report, sdiag, sensing_ms, h)`` with ``h : complex64 [port, occasion, tone]``; the
        report carries the run's pair id (the cell's offset + ``k``)."""
        ts = time.perf_counter()
        h = srs_estimate(received)
        report, sdiag = self.pair_phy[k].process(h, self.pair_offset + k, c, self.t_s(c))
        return report, sdiag, (time.perf_counter() - ts) * 1e3, h

    @compute_boundary
    def record(self, c: int, k: int, h, decoded, sdiag: dict, diag: dict, payload_len: int, channel_ms: float,
               sensing_ms: float, codec_ms: float) -> None:
        """The stage's rows of one (CPI, pair ``k`` of this cell), from the report as the wire carries it."""
        g = self.pair_offset + k
        self.timing.append({"cpi": c, "pair": g, "channel_ms": channel_ms, "sensing_ms": sensing_ms,
                            "codec_ms": codec_ms})
        self.dets.append((c, decoded))
        hist = sdiag.pop("_margin_hist", None)
        if hist is not None:
            self.margin_hist[g] = hist if g not in self.margin_hist else self.margin_hist[g] + hist
        row = {"cpi": c, "t_s": self.t_s(c), "pair": g, "dropped": False, "num_detections": len(decoded),
               "report_bytes": payload_len, **self._cell_col}
        row.update(sdiag)
        row.update(diag["cpi"])
        row.update(diag["pairs"][k])
        self.rows.append(row)
        if c in self.snapshot_cpis:
            phy = self.pair_phy[k]
            for name, pm in phy.snapshot(h).items():
                self.snaps.append(_snapshot_frame(c, g, name, pm, phy))

    @property
    def _cell_col(self) -> dict:
        # a multi-cell run's cpi rows name their cell; a single-cell run's table is unchanged
        return {"cell": self.cell} if self.multicell else {}

    def tables(self) -> dict[str, pd.DataFrame]:
        """The stage's artifacts: detections, cpi, timing, margins, rd_snapshot."""
        from ..phy.pipeline import SensingPipeline, detections_frame

        edges = SensingPipeline.MARGIN_EDGES_DB
        margins = pd.DataFrame([{"pair": k, "margin_lo_db": lo, "count": int(n)}
                                for k, h in sorted(self.margin_hist.items()) for lo, n in zip(edges[:-1], h) if n],
                               columns=["pair", "margin_lo_db", "count"])
        snapshot = pd.concat(self.snaps, ignore_index=True) if self.snaps else pd.DataFrame(columns=SNAPSHOT_COLUMNS)
        return {"detections": detections_frame(self.dets), "cpi": pd.DataFrame(self.rows),
                "timing": pd.DataFrame(self.timing), "margins": margins, "rd_snapshot": snapshot}


@compute_boundary
def compute_sensing(scenario: ScenarioConfig, sensing: SensingConfig, scene: Scene, seed: int, upstream,
                    progress=None) -> dict[str, pd.DataFrame]:
    """Channel emulation and gNB sensing, CPI by CPI (the estimates are never stored).

    Each CPI's report goes through the SM-SENS codec, so detections.parquet holds what the
    xApp decodes (float32 fields), not the sensing stage's float64 values. Per-CPI tables are
    long-format: one row per CPI x pair.
    """
    return compute_sensing_variants([(scenario, sensing)], scene, seed, progress)[0]


@compute_boundary
def compute_sensing_variants(variants: list[tuple[ScenarioConfig, SensingConfig]], scene: Scene, seed: int,
                             progress=None) -> list[dict[str, pd.DataFrame]]:
    """The sensing stage's tables for each ``(scenario, sensing)`` of ``variants`` over one
    channel: every CPI is emulated once up to the output stage
    (:meth:`~isac_cli.channel.emulator.ChannelEmulator.front`), then each variant puts it
    behind its own output stage and its gNB senses its own copy of what it received.

    The variants' scenarios may differ in ``channel.output_stage`` only (one
    :func:`channel_key`); their sensing configurations in anything. Each variant's pipeline gets
    the arrays a run of its own would emulate, so every variant's tables are the bytes of
    :func:`compute_sensing` with that variant alone (tests/test_sensing_variants.py). The
    executor groups the runs that share a channel key (an output-stage, CFAR, deflation or
    keep-strongest sweep) into one such call.
    """
    from ..phy.sm_sens import decode, encode

    if not variants:
        raise ValueError("compute_sensing_variants: no variant")
    scenarios = [sc if type(sc) is ScenarioConfig else sc.scenario() for sc, _ in variants]
    fronts = {canonical_hash(_front_dump(sc)) for sc in scenarios}
    if len(fronts) > 1:
        raise ValueError("compute_sensing_variants: the scenarios differ beyond channel.output_stage")
    cells = range(1 + len(scenarios[0].cells))
    lead = [SensingSource(scenarios[0], variants[0][1], scene, seed, cell) for cell in cells]
    sources = [lead] + [[SensingSource(sc, s, scene, seed, cell, emulator=lead[cell].em) for cell in cells]
                        for sc, (_, s) in zip(scenarios[1:], variants[1:])]
    # variants behind one output stage share what it gives; each other stage finishes the front anew
    stage_of = [canonical_hash(_dump(sc.channel.output_stage)) for sc in scenarios]
    for c in range(lead[0].num_cpi):
        for cell, src0 in enumerate(lead):  # each cell's gNB senses its own pairs
            got = src0.channel_front(c)
            finished: dict[str, tuple] = {}
            for v, srcs in enumerate(sources):
                src = srcs[cell]
                if got is None:
                    if v:
                        src.record_dropped(c, src0.timing[-1]["channel_ms"])
                    continue
                front, front_ms = got
                if stage_of[v] not in finished:
                    finished[stage_of[v]] = src.channel_finish(front)
                hs, diag, finish_ms = finished[stage_of[v]]
                channel_ms = front_ms + finish_ms
                last = v == len(sources) - 1  # the last variant senses the arrays given, the others a copy
                for k, received in enumerate(hs):
                    report, sdiag, sensing_ms, h = src.sense(c, k, received if last else _copy(received))
                    # SM-SENS transport: the xApp sees exactly what the wire format carries
                    tt = time.perf_counter()
                    payload = encode(report, src.limits)
                    decoded = decode(payload)
                    codec_ms = (time.perf_counter() - tt) * 1e3
                    src.record(c, k, h, decoded, sdiag, diag, len(payload), channel_ms, sensing_ms, codec_ms)
        if progress:
            progress()
    out = []
    for srcs in sources:
        out.append(srcs[0].tables() if len(srcs) == 1 else merge_cell_tables([src.tables() for src in srcs]))
    return out


def _copy(received):
    """A private copy of one pair's received CPI (an estimate array or a waveform grid)."""
    return received.copy() if isinstance(received, np.ndarray) else copy.deepcopy(received)


def merge_cell_tables(per_cell: list[dict[str, pd.DataFrame]]) -> dict[str, pd.DataFrame]:
    """The tables of a multi-cell run from each cell's (pairs already numbered run-wide): rows
    concatenated and ordered by (cpi, pair), as one gNB with all the pairs would have written them."""
    out = {}
    for name in per_cell[0]:
        frames = [t[name] for t in per_cell if len(t[name])]
        if not frames:
            out[name] = per_cell[0][name]
            continue
        df = pd.concat(frames, ignore_index=True)
        keys = [k for k in ("cpi", "pair", "rank") if k in df.columns]  # stable: a pair's rows keep their order
        out[name] = df.sort_values(keys, kind="stable").reset_index(drop=True) if keys else df
    return out


def cell_seed(seed: int, cell: int) -> int:
    """The seed of cell ``cell``'s streams: the run's own for cell 0 (a single-cell run is
    unchanged), an independent ``SeedSequence(seed, spawn_key=(0xCE11, cell))`` draw for the others."""
    if cell == 0:
        return int(seed)
    w = np.random.SeedSequence(int(seed), spawn_key=(0xCE11, int(cell))).generate_state(2, np.uint32)
    return int(w[0]) << 32 | int(w[1])


def _snapshot_frame(cpi: int, pair: int, name: str, pm: np.ndarray, phy) -> pd.DataFrame:
    nr, nd = pm.shape
    rb = np.repeat(phy.map_bins, nd)
    db = np.tile(np.arange(nd), nr)
    n = phy.cfg.num_range_bins
    signed = np.where(rb > n // 2, rb - n, rb)  # the training margin below the gate wraps round
    return pd.DataFrame({"cpi": cpi, "pair": pair, "deflation": name, "range_bin": rb, "range_m": signed * phy.range_bin_m,
                         "doppler_bin": db, "range_rate_mps": phy.doppler_mps[db], "power": pm.ravel()})


@compute_boundary
def compute_tracking(tracker: TrackerConfig, pairs: list, scene: Scene, seed: int, upstream) -> dict[str, pd.DataFrame]:
    from ..tracking.xapp import track_detections

    det = upstream["sensing"]["detections"]
    cpis = upstream["sensing"]["cpi"][["cpi", "t_s"]].drop_duplicates("cpi").sort_values("cpi")
    geometry = [(np.array(g, float), np.array(u, float), float(np.radians(yaw))) for g, u, yaw in pairs]
    has_el = bool(len(det) and det.elevation_deg.notna().any())
    return track_detections(tracker, geometry, has_el, det, cpis)


def _pairs(cfg: RunConfig) -> list:
    """Every pair's ``[p_gnb [m], p_ue [m], gNB yaw [deg]]``, through all cells."""
    return [[list(c.gnb.position_m), list(u.position_m), c.gnb.yaw_deg] for c in cfg.cell_list for u in c.ues]


STAGES: list[Stage] = [
    # truth: seed-independent; sensing: channel + gNB per CPI; tracking: xApp on the detections
    Stage("truth", ("truth",), False, None, lambda cfg: {"scenario": cfg.scenario()}, compute_truth),
    Stage("sensing", ("detections", "cpi", "timing", "margins", "rd_snapshot"), True, None,
          lambda cfg: {"scenario": cfg.scenario(), "sensing": cfg.sensing}, compute_sensing),
    Stage("tracking", ("tracks", "tracker_cpi", "tracker_timing"), True, "sensing",
          lambda cfg: {"tracker": cfg.tracker, "pairs": _pairs(cfg)}, compute_tracking, uses_scene=False),
]


# -- family nodes ----------------------------------------------------------------------------------
STAGE_OF_ARTIFACT = {name: st.name for st in STAGES for name in st.outputs}


@dataclass(frozen=True)
class FamilyNode:
    """The node of one metric family (or study) of a run; ``name`` is its rows' artifact name."""

    family: object  # isac_cli.plugins.MetricFamily

    @property
    def name(self) -> str:
        return family_artifact(self.family.name)

    def key(self, cfg: RunConfig, scene: Scene, seed: int, stage_keys_: dict[str, str],
            artifact_hashes: dict[str, str]) -> str:
        reads = {a: (stage_keys_.get(STAGE_OF_ARTIFACT[a]) if a in STAGE_OF_ARTIFACT else artifact_hashes.get(a))
                 for a in self.family.reads}
        return canonical_hash({"node": self.name, "version": self.family.version, "study": self.family.study,
                               "config": cfg.model_dump(mode="json"), "scene": scene.model_dump(mode="json"),
                               "seed": int(seed), "reads": reads})

    @compute_boundary
    def compute(self, run: RunData) -> dict[str, pd.DataFrame]:
        """``{metrics.<family>: rows, metrics.<family>.<table>: table}``; a run lacking an
        artifact the family reads gets empty rows."""
        fam = self.family
        res = compute_family(fam.name, run)
        out = {self.name: rows_frame(res.rows)}
        for t, df in sorted(res.tables.items()):
            out[family_artifact(fam.name, t)] = df.reset_index(drop=True)
        return out


def family_nodes(cfg: RunConfig) -> list[FamilyNode]:
    """The family nodes of a run, in the manifest's ``metrics.families`` order."""
    from ..plugins import METRIC_FAMILIES, families

    families()  # the declared names (their modules load on first use)
    return [FamilyNode(METRIC_FAMILIES.get(name)) for name in cfg.metrics.families]


def family_run_data(cfg: RunConfig, scene: Scene, seed: int, tables: dict[str, pd.DataFrame]) -> RunData:
    """What a family node sees of its run: the tables, the configuration, and a record holding
    only the seed and the scene (never the campaign or configuration names: a node's result is a
    function of its inputs, so equal runs of two campaigns share it)."""
    rec = {"seed": int(seed), "scene": scene.model_dump(mode="json"), "config": cfg.model_dump(mode="json")}
    return RunData(rec, cfg, {name: (lambda df=df: df) for name, df in tables.items()})

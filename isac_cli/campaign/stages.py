"""The run's stages: each a pure function of (config slice, upstream artifacts, seed).

Stage keys chain: ``key = hash(stage, version, config slice, seed?, upstream key)``, so a
configuration that differs only in tracker settings reuses the cached detections.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pandas as pd

from .manifest import RunConfig
from .store import canonical_hash
from ..channel.scene import Scene

# Wall-clock tables: excluded from the artifact hashes (they cannot be bit-identical).
TIMING_ARTIFACTS = {"timing", "tracker_timing"}
STAGE_VERSION = {"truth": 2, "sensing": 4, "tracking": 1}  # bump when a stage changes


def channel_slice(cfg: RunConfig, scene: Scene) -> dict:
    d = cfg.model_dump(mode="json", exclude={"sensing", "tracker"})
    d["scene"] = scene.model_dump(mode="json")
    return d


@dataclass(frozen=True)
class Stage:
    name: str
    outputs: tuple[str, ...]
    seeded: bool
    upstream: str | None
    config_slice: Callable[[RunConfig, Scene], dict]
    compute: Callable  # (cfg, scene, seed, upstream tables) -> dict[str, DataFrame]


def stage_keys(cfg: RunConfig, scene: Scene, seed: int) -> dict[str, str]:
    keys: dict[str, str] = {}
    for st in STAGES:
        keys[st.name] = canonical_hash({
            "stage": st.name, "version": STAGE_VERSION[st.name], "config": st.config_slice(cfg, scene),
            "seed": seed if st.seeded else None, "upstream": keys.get(st.upstream),
        })
    return keys


def compute_truth(cfg: RunConfig, scene: Scene, seed: int, upstream) -> dict[str, pd.DataFrame]:
    from ..channel.emulator import ChannelEmulator

    return {"truth": ChannelEmulator(cfg, scene).truth()}


def compute_sensing(cfg: RunConfig, scene: Scene, seed: int, upstream, progress=None) -> dict[str, pd.DataFrame]:
    """Channel emulation and gNB sensing, CPI by CPI (the estimates are never stored).

    Each CPI's report goes through the SM-SENS codec, so detections.parquet holds what the
    xApp decodes (float32 fields), not the sensing stage's float64 values.
    """
    from ..channel.emulator import ChannelEmulator
    from ..phy.pipeline import SensingPipeline, detections_frame
    from ..phy.sm_sens import decode, encode

    em = ChannelEmulator(cfg, scene)
    phy = SensingPipeline.from_config(cfg, em)
    rows, dets, timing = [], [], []
    margin_hist: dict[int, np.ndarray] = {}
    for c in range(em.num_cpi):
        t0 = time.perf_counter()
        if em.dropped(c, seed):
            rows.append({"cpi": c, "t_s": float(em.cpi_centre(c)), "dropped": True, "num_detections": 0})
            timing.append({"cpi": c, "channel_ms": (time.perf_counter() - t0) * 1e3})
            continue
        hs, diag = em.cpi(c, seed)
        t1 = time.perf_counter()
        row = {"cpi": c, "t_s": float(em.cpi_centre(c)), "dropped": False}
        trow = {"cpi": c, "channel_ms": (t1 - t0) * 1e3}
        n_det = 0
        for k, h in enumerate(hs):
            ts = time.perf_counter()
            report, sdiag = phy.process(h, k, c, float(em.cpi_centre(c)))
            trow[f"sensing_ms_pair{k}"] = (time.perf_counter() - ts) * 1e3
            # SM-SENS transport: the xApp sees exactly what the wire format carries
            tt = time.perf_counter()
            payload = encode(report)
            report = decode(payload)
            trow[f"codec_ms_pair{k}"] = (time.perf_counter() - tt) * 1e3
            row[f"report_bytes_pair{k}" if len(hs) > 1 else "report_bytes"] = len(payload)
            dets.append((c, report))
            n_det += len(report)
            hist = sdiag.pop("_margin_hist", None)
            if hist is not None:
                margin_hist[k] = hist if k not in margin_hist else margin_hist[k] + hist
            for name, val in sdiag.items():
                row[f"{name}_pair{k}" if len(hs) > 1 else name] = val
        trow["sensing_ms"] = sum(v for n, v in trow.items() if n.startswith("sensing_ms_pair"))
        timing.append(trow)
        row["num_detections"] = n_det
        row.update(diag)
        rows.append(row)
        if progress:
            progress()
    edges = SensingPipeline.MARGIN_EDGES_DB
    margins = pd.DataFrame([{"pair": k, "margin_lo_db": lo, "count": int(n)}
                            for k, h in sorted(margin_hist.items()) for lo, n in zip(edges[:-1], h) if n],
                           columns=["pair", "margin_lo_db", "count"])
    return {"detections": detections_frame(dets), "cpi": pd.DataFrame(rows), "timing": pd.DataFrame(timing),
            "margins": margins}


def compute_tracking(cfg: RunConfig, scene: Scene, seed: int, upstream) -> dict[str, pd.DataFrame]:
    from ..tracking.xapp import run_tracker

    return run_tracker(cfg, upstream["sensing"]["detections"], upstream["sensing"]["cpi"])


STAGES: list[Stage] = [
    # truth: seed-independent; sensing: channel + gNB per CPI; tracking: xApp on the detections
    Stage("truth", ("truth",), False, None, channel_slice, compute_truth),
    Stage("sensing", ("detections", "cpi", "timing", "margins"), True, None,
          lambda cfg, scene: {"channel": channel_slice(cfg, scene), "sensing": cfg.sensing.model_dump(mode="json")},
          compute_sensing),
    Stage("tracking", ("tracks", "tracker_cpi", "tracker_timing"), True, "sensing",
          lambda cfg, scene: {"tracker": cfg.tracker.model_dump(mode="json"),
                              "pairs": [cfg.gnb.position_m] + [u.position_m for u in cfg.ues]},
          compute_tracking),
]

"""Benchmarks of the sensing stage (run with ``isac bench``; never a timed test)."""

from __future__ import annotations

import time

import numpy as np


def _best(f, repeat: int) -> float:
    f()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def sensing_bench(repeat: int = 20, seed: int = 0) -> dict:
    """Time one 4-port 4096 x 128 CPI: full sensing vs the two transforms; OS-CFAR vs ndimage."""
    import scipy.fft as sfft

    from ..config import RunConfig
    from ..channel.emulator import ChannelEmulator
    from ..channel.scene import Scene
    from ..phy import cfar as cf
    from ..phy.pipeline import SensingPipeline
    from ..phy.rdmap import noncoherent_sum

    cfg = RunConfig.model_validate({
        "ues": [{"name": "ue1", "position_m": [55, 0, 1.5]}], "num_cpi": 1,
        "targets": [{"name": "uav", "trajectory": {"kind": "transit", "start_m": [27, -40, 55], "end_m": [27, 42, 55],
                                                   "speed_mps": 2.0}, "rcs": {"kind": "explicit", "rcs_dbsm": 13.9}}],
        "sensing": {"doppler_window": "hann", "nms_doppler_radius_bins": None, "keep_within_db": 20.0},
    })
    em = ChannelEmulator(cfg, Scene(name="flat"))
    phy = SensingPipeline.from_config(cfg)
    h = em.cpi(0, seed)[0][0]
    x = h.reshape(-1, *h.shape[2:]).astype(np.complex64)

    def transforms():
        r = sfft.ifft(x, n=4096, axis=2, norm="forward", workers=1)
        sfft.fft(r, n=128, axis=1, workers=1, overwrite_x=True)

    t_full = _best(lambda: phy.process(h, 0, 0, 0.0), repeat)
    t_fullmap = _best(lambda: phy.process(h, 0, 0, 0.0, keep_maps=True), repeat)
    t_floor = _best(transforms, repeat)
    xc, _ = phy.clean(h)
    p = noncoherent_sum(phy.rd_map(xc))
    rows, w, k, alpha = phy.rows, phy.window, phy.k, phy.alpha
    # ndimage over the same cells: the gated rows plus the training margin it needs (circular)
    pad = np.take(p, np.arange(rows[0] - w.train_r, rows[-1] + w.train_r + 1), axis=0, mode="wrap")

    def nd():
        return cf.os_statistic_ndimage(pad, w, k)[w.train_r:-w.train_r] * alpha

    t_os = _best(lambda: cf.os_detect(p, rows, w, k, alpha), repeat)
    t_nd = _best(nd, max(3, repeat // 4))
    same = bool(np.array_equal(cf.os_detect(p, rows, w, k, alpha), p[rows] > nd()))
    return {"sensing_fullmap_ms": t_fullmap * 1e3, "fullmap_over_floor": t_fullmap / t_floor, "sensing_ms": t_full * 1e3, "transform_floor_ms": t_floor * 1e3, "os_cfar_ms": t_os * 1e3,
            "ndimage_os_ms": t_nd * 1e3, "sensing_over_floor": t_full / t_floor, "ndimage_over_os": t_nd / t_os,
            "identical_detections": same, "cells": int(len(rows) * p.shape[1])}

"""Benchmarks of the sensing stage (run with ``isac bench``; never a timed test).

Each sensing stage is compared with the floor of the *same* work, i.e. with the transforms it
cannot avoid, timed alone on the same CPI:

* full-map stage (``keep_maps=True``): 4096 x 128 map of every port. Floor: the range IDFT
  (4096 points over the 624 tones of 64 occasions x 4 ports) plus the Doppler DFT (128 points)
  of all 4096 range bins, by ``scipy.fft`` as the stage does them.
* gated stage (the default, ``sensing.gated_map: true``): only the range bins the detector
  reads (the range gate plus the CFAR training margin, ~126 of 4096). Floor: the minimum
  transform work for those bins as the stage itself computes it, the pruned range DFT (one
  ``[tone x gated bins]`` complex64 matrix product, matrix precomputed) plus the 128-point
  Doppler DFT of the gated bins. No FFT-based or zoom transform we tried is cheaper for ~126
  bins, so this is the floor; a faster pruned transform would lower the floor too. For
  reference only the bench also times the same bins by the full 4096-point IFFT followed by
  the gated Doppler DFT (the transforms of the stage before the pruned DFT; not a floor).

The target is "gated stage <= 2 x its own floor", judged on the median ratio (the min is
printed alongside). Stage and floor are timed in alternation so machine drift hits both; each
function then runs after others that evict the caches, as the sensing stage does after the
channel emulation of its CPI. For reference the bench also prints the ratio with warm caches
(each function back to back), which is higher (the cold misses weigh more on the floor), and,
when the compiled OS-CFAR is in use, the stage on the numpy OS-CFAR.

What the gated stage does beyond its floor (``parts``): the CFO estimate and the clutter
vectors need every tone (a lag-one correlation and a power iteration over ``[occasion x tone]``
per port); the deflation projection and the CFO ramp act on the occasion axis, so they are
applied after the pruned DFT to the gated bins only (:meth:`SensingPipeline.gated_rd_map`);
then the exact OS-CFAR decisions of every gated cell, NMS, AoA and the report. At the paper's
tracking operating point (``threshold_mode: empirical``, offset 0 dB, so alpha = 1) about a
quarter of the cells exceed their ring's 75th percentile and many lie within a fraction of a dB
of it, so the exact decisions alone (packed ring counts on a 22-level ladder plus exact counts
of the ~300 cells left between two levels) cost about as much as the whole transform floor.
"""

from __future__ import annotations

import time

import numpy as np
from ..determinism import compute_boundary

TARGET_RATIO = 2.0


def _timings(fns: dict, repeat: int) -> dict[str, np.ndarray]:
    """Per-function wall times [s] over ``repeat`` rounds, the functions run in turn each round,
    in reverse order every other round (a function run after another on the same inputs finds
    the caches warm: no fixed order favours one)."""
    for f in fns.values():  # warm-up (caches, DFT matrices, allocator)
        f()
    ts = {name: [] for name in fns}
    items = list(fns.items())
    for i in range(repeat):
        for name, f in (items if i % 2 == 0 else items[::-1]):
            t0 = time.perf_counter()
            f()
            ts[name].append(time.perf_counter() - t0)
    return {name: np.asarray(v) for name, v in ts.items()}


def _stats(t: np.ndarray) -> dict[str, float]:
    return {"min_ms": float(t.min() * 1e3), "median_ms": float(np.median(t) * 1e3)}


def _ratio(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    return {"min": float(a.min() / b.min()), "median": float(np.median(a) / np.median(b))}


def sensing_case(seed: int = 0):
    """The benchmarked CPI: the flat-LOS transit's first CPI through the default (gated) sensing
    config, with the stage and floor functions of the module docstring. Returns a namespace:
    ``phy``, ``h`` (estimates), ``x`` [port, occasion, tone] complex64, ``bins`` (gated range
    bins), ``gated_floor``, ``gated_factored_floor``, ``full_floor``, ``gated_fft``, ``gated_stage``,
    ``full_stage``, ``rank`` (of the factored range DFT, None where it is not factored)."""
    from types import SimpleNamespace

    import scipy.fft as sfft

    from ..config import RunConfig
    from ..channel.emulator import ChannelEmulator
    from ..channel.scene import Scene
    from ..phy.pipeline import SensingPipeline
    from ..phy.preprocess import srs_estimate
    from ..phy.rdmap import range_dft_factors, range_dft_matrix

    cfg = RunConfig.model_validate({
        "ues": [{"name": "ue1", "position_m": [55, 0, 1.5]}], "num_cpi": 1,
        "targets": [{"name": "uav", "trajectory": {"kind": "transit", "start_m": [27, -40, 55], "end_m": [27, 42, 55],
                                                   "speed_mps": 2.0}, "rcs": {"kind": "explicit", "rcs_dbsm": 13.9}}],
        "sensing": {"doppler_window": "hann", "nms_doppler_radius_bins": None, "keep_within_db": 20.0},
    })
    em = ChannelEmulator(cfg, Scene(name="flat"))
    phy = SensingPipeline.from_config(cfg)
    if not phy.cfg.gated_map:
        raise RuntimeError("the default sensing config no longer gates the map; the bench compares against it")
    h = srs_estimate(em.cpi(0, seed)[0][0])
    x = h.reshape(-1, *h.shape[2:]).astype(np.complex64)  # [port, occasion, tone]
    nr, nd = phy.cfg.num_range_bins, phy.cfg.num_doppler_bins
    bins = phy.map_bins
    f_range = range_dft_matrix(x.shape[2], nr, bins)
    ab = range_dft_factors(x.shape[2], nr, bins)

    def full_floor():
        r = sfft.ifft(x, n=nr, axis=2, norm="forward", workers=1)
        sfft.fft(r, n=nd, axis=1, workers=1, overwrite_x=True)

    def gated_floor():
        r = np.matmul(x, f_range)
        sfft.fft(r, n=nd, axis=1, workers=1, overwrite_x=True)

    def gated_factored_floor():  # the same bins by the factored product the stage uses
        r = np.matmul(np.matmul(x, ab[0]), ab[1]) if ab is not None else np.matmul(x, f_range)
        sfft.fft(r, n=nd, axis=1, workers=1, overwrite_x=True)

    def gated_fft():  # for reference only: the same bins by the full IFFT (not a floor)
        r = sfft.ifft(x, n=nr, axis=2, norm="forward", workers=1)[:, :, bins]
        sfft.fft(r, n=nd, axis=1, workers=1, overwrite_x=True)

    return SimpleNamespace(phy=phy, h=h, x=x, bins=bins, nr=nr, nd=nd, full_floor=full_floor,
                           gated_floor=gated_floor, gated_factored_floor=gated_factored_floor, gated_fft=gated_fft,
                           rank=None if ab is None else ab[0].shape[1],
                           gated_stage=lambda: phy.process(h, 0, 0, 0.0),
                           full_stage=lambda: phy.process(h, 0, 0, 0.0, keep_maps=True))


@compute_boundary  # one BLAS thread, as every node of isac run
def sensing_bench(repeat: int = 20, seed: int = 0) -> dict:
    """Time one 4-port 4096 x 128 CPI: each sensing stage vs the floor of its own work;
    OS-CFAR vs ndimage. See the module docstring for what each floor is."""
    from ..phy import cfar as cf
    from ..phy.preprocess import clutter_vectors, estimate_cfo_phase_step
    from ..phy.rdmap import noncoherent_sum

    case = sensing_case(seed)
    phy, h, x, bins, nr, nd = case.phy, case.h, case.x, case.bins, case.nr, case.nd
    full_floor, gated_floor, gated_fft = case.full_floor, case.gated_floor, case.gated_fft

    pg = noncoherent_sum(phy.gated_rd_map(h)[0])
    rank = phy.cfg.clutter_rank
    t = _timings({
        "full_floor": full_floor,
        "full_stage": lambda: phy.process(h, 0, 0, 0.0, keep_maps=True),
        "gated_floor": gated_floor,
        "gated_fft": gated_fft,
        "gated_stage": lambda: phy.process(h, 0, 0, 0.0),
        "cleanup": lambda: (estimate_cfo_phase_step(x), clutter_vectors(x, rank)),
        "gated_map": lambda: noncoherent_sum(phy.gated_rd_map(h)[0]),
        "gated_cfar": lambda: phy.statistic_and_detect(pg, phy.local_rows),
    }, repeat)

    # the gated report must be the full-map report (same cells; values to float32 rounding)
    rep_g, _ = phy.process(h, 0, 0, 0.0)
    rep_f, _, maps = phy.process(h, 0, 0, 0.0, keep_maps=True)
    same_cells = [(d.range_bin, d.doppler_bin) for d in rep_g.detections] == \
        [(d.range_bin, d.doppler_bin) for d in rep_f.detections]

    p = maps["power"]
    rows, w, k, alpha = phy.rows, phy.window, phy.k, phy.alpha
    # ndimage over the same cells: the gated rows plus the training margin it needs (circular)
    pad = np.take(p, np.arange(rows[0] - w.train_r, rows[-1] + w.train_r + 1), axis=0, mode="wrap")

    def nd_os():
        return cf.os_statistic_ndimage(pad, w, k)[w.train_r:-w.train_r] * alpha

    # warm caches (each function back to back): the same ratio without the cold misses the
    # interleaved protocol gives both (a per-CPI pipeline meets its map after the channel)
    warm = {name: _timings({name: f}, repeat)[name] for name, f in
            (("gated_floor", gated_floor), ("gated_stage", lambda: phy.process(h, 0, 0, 0.0)))}
    backend = cf.os_backend()
    t_np = None
    if backend != "numpy":  # the stage on the numpy OS-CFAR, for reference
        t_np = _timings({"gated_floor": gated_floor, "gated_stage": lambda: _with_backend("numpy", phy.process, h, 0, 0, 0.0)},
                        repeat)
    t_os = _timings({"os": lambda: cf.os_detect(p, rows, w, k, alpha)}, repeat)["os"]
    t_nd = _timings({"nd": nd_os}, max(3, repeat // 4))["nd"]
    same = bool(np.array_equal(cf.os_detect(p, rows, w, k, alpha), p[rows] > nd_os()))
    gated_ratio = _ratio(t["gated_stage"], t["gated_floor"])
    return {
        "repeat": repeat,
        "full_floor": _stats(t["full_floor"]), "full_stage": _stats(t["full_stage"]),
        "full_ratio": _ratio(t["full_stage"], t["full_floor"]),
        "gated_floor": _stats(t["gated_floor"]), "gated_stage": _stats(t["gated_stage"]),
        "gated_ratio": gated_ratio, "gated_fft": _stats(t["gated_fft"]),
        "gated_stage_over_gated_fft": _ratio(t["gated_stage"], t["gated_fft"]),
        "target_ratio": TARGET_RATIO, "target_met": gated_ratio["median"] <= TARGET_RATIO,
        "gated_bins": int(len(bins)), "num_range_bins": nr, "num_doppler_bins": nd,
        "num_ports": int(x.shape[0]), "num_occasions": int(x.shape[1]), "num_tones": int(x.shape[2]),
        "parts": {name: _stats(t[name]) for name in ("cleanup", "gated_map", "gated_cfar")},
        "gated_same_cells_as_full": bool(same_cells), "num_detections": len(rep_g.detections),
        "os_cfar": _stats(t_os), "ndimage_os": _stats(t_nd),
        "ndimage_over_os": float(np.median(t_nd) / np.median(t_os)),
        "identical_detections": same, "cells": int(len(rows) * p.shape[1]),
        "os_backend": backend,
        "warm_floor": _stats(warm["gated_floor"]), "warm_stage": _stats(warm["gated_stage"]),
        "warm_ratio": _ratio(warm["gated_stage"], warm["gated_floor"]),
        "numpy_stage": None if t_np is None else _stats(t_np["gated_stage"]),
        "numpy_ratio": None if t_np is None else _ratio(t_np["gated_stage"], t_np["gated_floor"]),
    }


def _with_backend(name: str, f, *args):
    """``f(*args)`` with ``$ISAC_CFAR_BACKEND`` set to ``name`` (restored after)."""
    import os

    from ..phy.cfar import BACKEND_ENV

    old = os.environ.get(BACKEND_ENV)
    os.environ[BACKEND_ENV] = name
    try:
        return f(*args)
    finally:
        if old is None:
            del os.environ[BACKEND_ENV]
        else:
            os.environ[BACKEND_ENV] = old

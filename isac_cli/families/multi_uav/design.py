"""How campaigns/multi_uav.yaml's eight paths were chosen (``python -m isac_cli.families.multi_uav.design``).

Straight 41 s paths in the flat scene (gNB at (-75, 0, 10) m, UE at (55, 0, 1.5) m), drawn from
``numpy.random.default_rng(2026)``: start uniform in x, y in [-50, 50] m and altitude 50-62 m,
heading uniform, speed 1.6-2.1 m/s; a draw is admissible when it ends inside |x|, |y| <= 55 m,
its excess range stays in 15-80 m (the 85 m gate), it passes 40 m or more from the gNB and the
UE and its range rate within +-2.2 m/s. uav1 is the paper's transit. uav2-uav4 are the first
admissible draws that share an NMS cell (:func:`unresolved_fraction`) with every kept path in at
most 3 % of the CPIs; uav5-uav8 the best of 2000 admissible draws each by their worst pair (the
85 m gate is too crowded for eight mutually resolved paths). Nothing here reads a metric.
"""

from __future__ import annotations

import itertools

import numpy as np

GNB_M = np.array([-75.0, 0.0, 10.0])
UE_M = np.array([55.0, 0.0, 1.5])
DURATION_S = 41.0
CPI_MID_S = np.arange(64) * 0.64 + 0.32
# one NMS cell of campaigns/multi_uav.yaml: 13 range bins of 1.22 m (the Hann-windowed range main
# lobe, 2 c/B), 4 Doppler bins of 0.0706 m/s (the Hann-windowed Doppler main lobe)
CELL_RANGE_M = 13 * 1.2199
CELL_RATE_MPS = 4 * 0.07055


def profile(p0: np.ndarray, p1: np.ndarray):
    """Excess range [m], its rate d e / dt [m/s] (the radar-sign range rate's negative; only
    differences are used) at the CPI midpoints, closest approach [m]."""
    v = (p1 - p0) / DURATION_S
    p = p0 + v * CPI_MID_S[:, None]
    dg, du = p - GNB_M, p - UE_M
    rg, ru = np.linalg.norm(dg, axis=1), np.linalg.norm(du, axis=1)
    rate = np.sum(v * (dg / rg[:, None] + du / ru[:, None]), axis=1)
    return rg + ru - np.linalg.norm(GNB_M - UE_M), rate, float(min(rg.min(), ru.min()))


def unresolved_fraction(a, b) -> float:
    """Share of CPIs in which two paths' (excess range, range rate) lie within one NMS cell."""
    return float(np.mean((np.abs(a[0] - b[0]) < CELL_RANGE_M) & (np.abs(a[1] - b[1]) < CELL_RATE_MPS)))


def search(seed: int = 2026) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)

    def draw():
        while True:
            p0 = np.r_[rng.uniform(-50, 50, 2), rng.uniform(50, 62)]
            ang, sp = rng.uniform(0, 2 * np.pi), rng.uniform(1.6, 2.1)
            p1 = p0 + np.r_[np.cos(ang), np.sin(ang), 0] * sp * DURATION_S
            if np.abs(p1[:2]).max() > 55:
                continue
            pr = profile(p0, p1)
            if pr[0].min() < 15 or pr[0].max() > 80 or pr[2] < 40 or np.abs(pr[1]).max() > 2.2:
                continue
            return (p0, p1), pr

    sel = [(np.array([27.0, -40.0, 55.0]), np.array([27.0, 42.0, 55.0]))]
    prof = [profile(*sel[0])]
    while len(sel) < 4:
        c, pr = draw()
        if all(unresolved_fraction(pr, q) <= 0.03 for q in prof):
            sel.append(c)
            prof.append(pr)
    while len(sel) < 8:
        best = None
        for _ in range(2000):
            c, pr = draw()
            w = max(unresolved_fraction(pr, q) for q in prof)
            if best is None or w < best[0]:
                best = (w, c, pr)
        sel.append(best[1])
        prof.append(best[2])
    return sel


def worst_pairs(paths) -> dict[int, float]:
    """``{k: worst unresolved fraction among the first k paths}`` for k = 2, 4, 8."""
    prof = [profile(np.asarray(a, float), np.asarray(b, float)) for a, b in paths]
    return {k: max(unresolved_fraction(prof[i], prof[j]) for i, j in itertools.combinations(range(k), 2))
            for k in (2, 4, 8) if k <= len(prof)}


if __name__ == "__main__":  # pragma: no cover - prints the manifest's target list
    paths = search()
    for i, (a, b) in enumerate(paths):
        a, b = np.round(a, 1), np.round(b, 1)
        v = 2.0 if i == 0 else np.floor(np.linalg.norm(b - a) / DURATION_S * 1000) / 1000
        print(f"  - {{name: uav{i + 1}, start_m: {a.tolist()}, end_m: {b.tolist()}, speed_mps: {v}}}")
    print(worst_pairs(paths))


# -- the resolution study (campaigns/resolution.yaml) ----------------------------------------------

RESOLUTION_SEPARATIONS_CELLS = (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0)
REFERENCE_START_M = np.array([27.0, -30.0, 55.0])  # on the paper's transit, closing at +1.4 m/s (clear of the zero-Doppler blind zone)
REFERENCE_VELOCITY_MPS = np.array([0.0, 2.0, 0.0])


def excess_range_gradient(p: np.ndarray) -> np.ndarray:
    """``grad e(p) = u_G + u_U``: the unit vectors from the gNB and the UE to ``p`` (flat scene)."""
    return (p - GNB_M) / np.linalg.norm(p - GNB_M) + (p - UE_M) / np.linalg.norm(p - UE_M)


def resolution_pair(dimension: str, separation_cells: float, range_cell_m: float, rate_cell_mps: float):
    """``(start_a, start_b, velocity_b)`` [m, m, m/s] of two UAVs whose excess range (``range``) or
    range rate (``doppler``, in magnitude) differ by ``separation_cells`` cells at the start, the other
    coordinate equal to first order: B is A moved along grad e by ``d / |grad e|^2`` with its
    velocity corrected along its own gradient so that its range rate is A's (range), or A's
    position (0.5 m higher) with the velocity ``v + d grad e / |grad e|^2`` (Doppler). UAV A is
    on the paper's transit."""
    g = excess_range_gradient(REFERENCE_START_M)
    step = g / float(g @ g)
    if dimension == "range":
        b = REFERENCE_START_M + separation_cells * range_cell_m * step
        gb = excess_range_gradient(b)  # b's velocity corrected so its range rate is a's
        v = REFERENCE_VELOCITY_MPS + float(REFERENCE_VELOCITY_MPS @ (g - gb)) * gb / float(gb @ gb)
        return REFERENCE_START_M, b, v
    if dimension == "doppler":
        return REFERENCE_START_M, REFERENCE_START_M + np.array([0.0, 0.0, 0.5]), \
            REFERENCE_VELOCITY_MPS + separation_cells * rate_cell_mps * step
    raise ValueError(f"dimension: got {dimension!r}; expected range or doppler")


def resolution_configuration(dimension: str, separation_cells: float) -> str:
    """Configuration name of one point of the study, e.g. ``range_1p5``."""
    return f"{dimension}_{str(separation_cells).replace('.', 'p')}"


def resolution_configurations(range_cell_m: float, rate_cell_mps: float, duration_s: float = 6.0) -> dict:
    """The configurations of campaigns/resolution.yaml: ``{name: {"targets": [...]}}``."""
    out = {}
    for dim in ("range", "doppler"):
        for s in RESOLUTION_SEPARATIONS_CELLS:
            a, b, vb = resolution_pair(dim, s, range_cell_m, rate_cell_mps)
            targets = []
            for name, p0, v in (("a", a, REFERENCE_VELOCITY_MPS), ("b", b, vb)):
                speed = float(np.linalg.norm(v))
                end = p0 + v / speed * speed * duration_s
                targets.append({"name": name, "trajectory": {"kind": "transit", "start_m": [round(float(x), 4) for x in p0],
                                                             "end_m": [round(float(x), 4) for x in end],
                                                             "speed_mps": round(speed, 6)},
                                "rcs": {"kind": "explicit", "rcs_dbsm": 13.9}})
            out[resolution_configuration(dim, s)] = {"targets": targets}
    return out

"""Geometry of several cells: the horizontal position bound of a set of bistatic pairs (GDOP)
and the site search behind campaigns/multicell.yaml. Reads geometry only, never a metric.

For a 2-D position ``p = (x, y)`` at a known height and pairs ``k`` measuring the total path
``R_k`` (std ``sigma_R``) and the azimuth ``az_k`` in their gNB's array frame (std ``sigma_az``),
the Fisher information is ``J = sum_k G_k^T R^-1 G_k`` with ``G_k`` the measurement model's
Jacobian in (x, y) (:class:`isac_cli.tracking.models.BistaticModel`, the tracker's own model),
and the horizontal bound is ``sqrt(trace(J^-1))`` [m]: what the GDOP map draws (Kaplan &
Hegarty, *Understanding GPS*, Sec. 7.3, with the pairs' own noise instead of a unit one).
Only pairs that observe the point (an unblocked echo) contribute.
"""

from __future__ import annotations

import numpy as np

from ...tracking.models import BistaticModel


def horizontal_bound_m(models: list[BistaticModel], points_m: np.ndarray, observable: np.ndarray,
                       sigma_range_m: float, sigma_azimuth_rad: float) -> np.ndarray:
    """Horizontal position bound ``sqrt(trace(J^-1))`` [m] at each point.

    models : one per pair (2-D models: the point's own height is passed through ``height_m``)
    points_m : float array [num_points, 3]
    observable : bool array [num_points, num_pairs], whether pair k sees the point
    Returns float array [num_points]; inf where the pairs that see the point leave (x, y)
    undetermined (fewer than two independent rows).
    """
    pts = np.asarray(points_m, float)
    w = np.array([1.0 / sigma_range_m**2, 1.0 / sigma_azimuth_rad**2])
    out = np.full(len(pts), np.inf)
    # 3-D models: the point's own height is a state, its (x, y) columns the 2-D model's at that height
    models3 = [BistaticModel(m.p_gnb_m, m.p_ue_m, 3, m.height_m, False, m.azimuth_model, m.yaw_rad) for m in models]
    for i, p in enumerate(pts):
        J = np.zeros((2, 2))
        for k, m in enumerate(models3):
            if not observable[i, k]:
                continue
            with np.errstate(invalid="ignore", divide="ignore"):  # a point on the gNB: NaN, refused below
                G = m.jacobian_analytic(np.array([p[0], p[1], 0.0, 0.0, p[2], 0.0]))[[0, 2], :2]  # (R_bi, az) x (x, y)
            J += G.T @ (w[:, None] * G)
        # no pair, a single row, or a point on a gNB (NaN Jacobian): undetermined
        if np.all(np.isfinite(J)) and np.trace(J) > 0 and np.linalg.det(J) > 1e-12 * np.trace(J) ** 2:
            out[i] = float(np.sqrt(np.trace(np.linalg.inv(J))))
    return out


def site_candidates(scene, xs_m, ys_m, height_m: float) -> list[tuple[float, float, float]]:
    """Grid points outside every building's footprint (gNB or UE sites)."""
    out = []
    for x in xs_m:
        for y in ys_m:
            if not any(b.x_m[0] <= x <= b.x_m[1] and b.y_m[0] <= y <= b.y_m[1] for b in scene.buildings):
                out.append((float(x), float(y), float(height_m)))
    return out


def pair_models(sc, azimuth_model: str) -> list[BistaticModel]:
    """One 2-D model per pair of scenario ``sc`` (every cell's, in its gNB's array frame)."""
    return [BistaticModel(np.array(g, float), np.array(u, float), azimuth_model=azimuth_model, yaw_rad=yaw)
            for (g, u), yaw in zip(sc.bistatic_pairs, sc.pair_yaw_rad)]


def _qualifies(truth, num, max_excess_m: float) -> np.ndarray:
    return (truth.observable.to_numpy() & (truth.excess_range_m.to_numpy() < max_excess_m)
            & (np.abs(truth.range_rate_mps.to_numpy()) > num.doppler_resolution_mps))


def rank_sites(cfg, scene, gnb_sites, ue_sites, aim_m=(27.0, 0.0), min_baseline_m: float = 30.0,
               max_excess_m: float = 80.0, name: str = "gnbX") -> list[dict]:
    """Rank (gNB, UE) sites for one further cell beside ``cfg``'s cells, by geometry alone.

    A pair covers a CPI of the (first) target's transit when its echo is observable (truth),
    its excess range is below ``max_excess_m`` (inside the gate) and its |range rate| exceeds
    one Doppler cell (out of the clutter notch). A candidate needs a direct gNB-UE path (the
    timing reference, and the static component the deflation removes: without any static tap
    rank-1 deflation takes the echo itself). Its gNB looks at ``aim_m``. Rows: the coverage of
    the union of every cell with the candidate, the candidate's own, and the mean horizontal
    bound (:func:`horizontal_bound_m`, the tracker's ``sigma_R`` and ``sigma_az``) over the CPIs the
    union covers. Sorted by coverage (to 0.1 %), then bound.
    """
    from ...channel.emulator import ChannelEmulator
    from ...config.scenario import GnbConfig, UeConfig

    num = cfg.numerology()
    base = cfg.scenario()
    tr = cfg.tracker
    first = base.cell_scenarios()[0]
    t0 = ChannelEmulator(first, scene).truth()
    t0 = t0[t0.pair == 0]
    pts = t0[["x_m", "y_m", "z_m"]].to_numpy()
    have_models = pair_models(base, tr.azimuth_model)
    have = []
    for sc in base.cell_scenarios():
        t = ChannelEmulator(sc, scene).truth()
        target = t.target.iloc[0]
        for k in range(len(sc.ues)):
            have.append(_qualifies(t[(t.pair == k) & (t.target == target)], num, max_excess_m))
    have = np.column_stack(have)
    rows = []
    for g in gnb_sites:
        yaw = round(float(np.degrees(np.arctan2(aim_m[1] - g[1], aim_m[0] - g[0]))), 1)
        for u in ue_sites:
            if np.hypot(g[0] - u[0], g[1] - u[1]) < min_baseline_m:
                continue
            sc = first.model_copy(update={
                "gnb": GnbConfig(position_m=g, yaw_deg=yaw, name=name), "ues": [UeConfig(name="ue", position_m=u)]})
            em = ChannelEmulator(sc, scene)
            if "direct" not in em.pairs[0].audit["static_taps_kept"]:
                continue
            t = em.truth()
            ok = _qualifies(t[t.target == t.target.iloc[0]], num, max_excess_m)
            obs = np.column_stack([have, ok])
            both = obs.any(axis=1)
            m = BistaticModel(np.array(g, float), np.array(u, float), azimuth_model=tr.azimuth_model,
                              yaw_rad=float(np.radians(yaw)))
            b = horizontal_bound_m(have_models + [m], pts[both], obs[both], tr.sigma_range_m,
                                   np.radians(tr.sigma_azimuth_deg))
            rows.append({"gnb_m": g, "yaw_deg": yaw, "ue_m": u, "coverage": float(both.mean()),
                         "own_coverage": float(ok.mean()), "bound_m": float(np.mean(b)) if len(b) else np.inf})
    rows.sort(key=lambda r: (-round(r["coverage"], 3), r["bound_m"]))
    return rows


def main(manifest: str = "campaigns/multicell.yaml") -> None:
    """Print the site ranking behind the manifest's cells 2 and 3 (its configurations with one
    and with two cells)."""
    from ...campaign.manifest import load_campaign

    c = load_campaign(manifest)
    xs = [-90, -60, -30, 0, 24, 50, 75, 90]
    g = site_candidates(c.scene, xs, [-58, -45, 0, 45, 58], 10.0)
    u = site_candidates(c.scene, xs, [-55, -45, 0, 45, 55], 1.5)
    for conf in [k for k in c.configs if k.endswith(("_1cell", "_2cells"))][:2]:
        for r in rank_sites(c.configs[conf], c.scene, g, u)[:3]:
            print(conf, {k: (round(v, 3) if isinstance(v, float) else v) for k, v in r.items()})


if __name__ == "__main__":
    main()

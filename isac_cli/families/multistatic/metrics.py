"""Multistatic geometry study (paper Appendix "Multistatic geometry": one gNB, two UEs).

Live campaign ``multistatic`` (campaigns/multistatic.yaml): configurations ``ula_1ue`` (A),
``ula_2ue`` (B), ``upa_1ue`` (C) of the paper's table and the hybrid ``upa_2ue`` (D) the paper
could not measure; every row is scored by the ``altitude`` family (:mod:`.altitude`).

Macro families and figures: :mod:`.macros`, :mod:`.figures`; the ``altitude`` family and the
offline harness are the UPA family's (:mod:`isac_cli.families.upa`).
"""

from __future__ import annotations

import numpy as np

from ...config import rng_for
from ...metrics.run_metrics import group_bounds
from ...plugins import FamilyResult, RunData, study

# (macro family, configuration of campaign multistatic, row label) of the paper's table, and D
CELLS = (("MSa", "ula_1ue", "ULA, 1 UE"), ("MSb", "ula_2ue", "ULA, 2 UE"), ("MSc", "upa_1ue", "UPA, 1 UE"),
         ("MSd", "upa_2ue", "UPA, 2 UE (hybrid)"))


# -- offline fusion proof (paper App. Multistatic, "Fusion and Observability") ------------------------


def snapshot_fix_errors(truth, det, pairs) -> np.ndarray:
    """Per CPI, the height error [m] of the least-squares fix of every pair's bistatic ellipsoid
    and the gNB azimuth (:func:`~isac_cli.families.upa.harness.two_pair_intersection`), started at the
    truth: the geometric conditioning of one CPI's measurements, no filter. Needs two pairs."""
    from ..upa.harness import two_pair_intersection

    t = truth.drop_duplicates(["cpi", "pair"])
    truth_at = {(int(c), int(k)): i for i, (c, k) in enumerate(zip(t.cpi.to_numpy(), t.pair.to_numpy()))}
    t_xyz = t[["x_m", "y_m", "z_m"]].to_numpy(float)
    base = np.array([np.linalg.norm(np.subtract(g, u)) for g, u in pairs])
    # numpy columns, one CPI's rows at a time by pair (pandas per CPI cost ~2 ms of each fix)
    order = np.lexsort((det.pair.to_numpy(), det.cpi.to_numpy()))
    cpi, pair = det.cpi.to_numpy()[order], det.pair.to_numpy()[order]
    excess, az_deg = det.excess_range_m.to_numpy()[order], det.azimuth_deg.to_numpy()[order]
    out = []
    for lo, hi in zip(*group_bounds(cpi)):
        k = pair[lo:hi]
        if len(np.unique(k)) < 2:
            continue
        p0 = t_xyz[truth_at[(int(cpi[lo]), int(k[0]))]]
        R = excess[lo:hi] + base[k]
        p = two_pair_intersection(R, [pairs[i] for i in k], np.radians(az_deg[lo]), p0)
        out.append(p[2] - p0[2])
    return np.array(out)


@study("fusion")
def fusion_family(run: RunData) -> FamilyResult:
    """Offline fusion proof: the production 3-D EKF on analytic detections with white noise.

    Per CPI and pair, the truth's excess range, range rate, azimuth (and, when the gNB array has
    rows, elevation) plus Gaussian noise of exactly the tracker's measurement stds
    (``tracker.sigma_*``: the filter's R, so a consistent filter has NEES 6), drawn from
    ``rng_for(seed, "harness", "noise")``, over the whole trajectory
    (:func:`~isac_cli.families.upa.harness.analytic_detections`). Every track starts at
    ``tracker.init_height_m`` with std ``init_height_std_m``
    (:class:`~isac_cli.families.upa.harness.AltitudeInitiator`), the elevation notwithstanding.
    Metrics: :func:`~isac_cli.families.upa.altitude.harness_metrics` (height / horizontal / position
    RMSE, 6-state NEES, final height error and the filter's own final height std), and with two
    pairs ``snapshot_height_rmse_m``, the per-CPI least-squares fix without the filter
    (:func:`snapshot_fix_errors`).
    """
    from ...channel.scene import Scene
    from ..upa.harness import analytic_detections, closest_states, harness_truth, run_tracker
    from ..upa.altitude import harness_metrics

    cfg, seed = run.config, run.seed
    tc = cfg.tracker
    truth = harness_truth(cfg, Scene.model_validate(run.record["scene"]))
    pairs = cfg.bistatic_pairs
    sigma_el = tc.sigma_elevation_deg if (cfg.gnb.array.num_rows > 1 and tc.use_elevation) else None
    det = analytic_detections(truth, pairs, rng_for(seed, "harness", "noise"), tc.sigma_range_m,
                              tc.sigma_range_rate_mps, tc.sigma_azimuth_deg, sigma_el)
    cpis = truth.drop_duplicates("cpi")[["cpi", "t_s"]]
    st = closest_states(truth, run_tracker(tc, pairs, det, cpis, tc.init_height_m))
    out = harness_metrics(st, len(cpis))
    if len(pairs) > 1:
        e = snapshot_fix_errors(truth, det, pairs)
        out["snapshot_height_rmse_m"] = float(np.sqrt(np.mean(e**2))) if len(e) else float("nan")
    res = FamilyResult()
    res.add(out)
    P = np.stack([np.asarray(c, float) for c in st["cov"]]) if len(st) else np.zeros((0, 36))
    res.tables["states"] = st[["cpi", "t_s", "track", "dx", "dy", "dz"]].assign(
        sigma_z_m=np.sqrt(P[:, 28]) if P.shape[1] == 36 else np.nan, seed=seed)
    return res

"""The coverage family (issue 21): LOS share and P_D by hand, the grid of campaigns/coverage.yaml."""

import pandas as pd
import pytest

from isac_cli.campaign.manifest import load_campaign
from isac_cli.families.coverage.macros import GNB_HEIGHTS_M, UAV_ALTITUDES_M, configuration
from isac_cli.families.coverage.metrics import coverage_family
from isac_cli.plugins import RunData
from conftest import ROOT, run_config


def _run(truth, det):
    run = RunData({}, run_config(), {"truth": lambda: truth, "detections": lambda: det})
    return {r["metric"]: r["value"] for r in coverage_family(run).rows if r["target"] == "uav1"}


def test_coverage_by_hand():
    """Four CPIs: visible + detected; visible, missed; blocked with a clutter detection inside the
    on-target window; blocked with none."""
    truth = pd.DataFrame({"cpi": range(4), "pair": 0, "target": "uav1", "excess_range_m": 50.0,
                          "range_rate_mps": 1.0, "visible": [True, True, False, False],
                          "observable": [True, True, False, False], "z_m": 55.0})
    det = pd.DataFrame({"cpi": [0, 1, 2], "pair": 0, "excess_range_m": [51.0, 80.0, 45.0],
                        "range_rate_mps": [1.1, 1.0, 0.9]})
    m = _run(truth, det)
    assert m["los_pct"] == 50.0 and m["observable_pct"] == 50.0
    assert m["pd_observable"] == 0.5 and m["pd_all"] == 0.25  # the blocked CPI's hit is not a detection of the UAV
    assert m["blocked_on_target_pct"] == 50.0 and m["num_cpi"] == 4


def test_coverage_campaign_is_the_declared_grid():
    camp = load_campaign(ROOT / "campaigns" / "coverage.yaml")
    assert len(camp.configs) == len(GNB_HEIGHTS_M) * len(UAV_ALTITUDES_M)
    for gh in GNB_HEIGHTS_M:
        for ua in UAV_ALTITUDES_M:
            cfg = camp.configs[configuration(gh, ua)]
            tr = cfg.targets[0].trajectory
            assert cfg.gnb.position_m[2] == gh and tr.start_m[2] == tr.end_m[2] == ua
            assert (tr.start_m[:2], tr.end_m[:2]) == ((27.0, -40.0), (27.0, 42.0))
            assert cfg.sensing.range_gate_m[1] == pytest.approx(200.0)


def test_random_transit_campaigns_fly_the_same_declared_paths():
    flat = load_campaign(ROOT / "campaigns" / "random_transits.yaml")
    canyon = load_campaign(ROOT / "campaigns" / "random_transits_canyon.yaml")
    assert len(flat.configs) == len(canyon.configs) == 50 and flat.header.seeds == canyon.header.seeds
    seeds = set()
    for name, cfg in flat.configs.items():
        tr = cfg.targets[0].trajectory
        assert tr.kind == "random" and tr.altitude_m == (55.0, 55.0) and tr.duration_s == 41.0
        assert canyon.configs[name].targets[0].trajectory == tr
        assert 2 * tr.speed_mps[1] <= cfg.numerology().range_rate_nyquist_mps
        seeds.add(tr.seed)
    assert len(seeds) == 50
    assert flat.scene.name != canyon.scene.name


def test_quantile_selector_over_every_configuration():
    """render-tex's ``quantile``: over all runs of a pooled macro family (configuration None)."""
    from isac_cli.report.macros import MACRO_FAMILIES, macro_family
    from isac_cli.report.render import Context

    rows = [{"campaign": "toyq", "configuration": f"p{i}", "seed": s, "family": "tracking", "pair": -1,
             "target": "uav1", "metric": "dx_rmse_m", "value": float(10 * i + s), "text": ""}
            for i in range(5) for s in (1, 2)]
    macro_family("TOYq", "toyq", None, target="uav1")
    try:
        sel = Context(pd.DataFrame(rows)).family("TOYq")
        values = sorted(10 * i + s for i in range(5) for s in (1, 2))
        assert sel.quantile("dx_rmse_m", 0.5) == pytest.approx(float(pd.Series(values).quantile(0.5)))
        assert sel.quantile("dx_rmse_m", 0.9) == pytest.approx(float(pd.Series(values).quantile(0.9)))
    finally:
        MACRO_FAMILIES.unregister("TOYq")


def test_bistatic_angle_campaign_holds_path_lengths_and_range_rate_fixed():
    """Every configuration: the same gNB-target and target-UE distances at the path's centre
    (hence the same echo SNR), a closing range rate of 1.0 m/s there, and bistatic angles that
    sweep 12-125 deg in order."""
    import numpy as np

    from isac_cli.geometry import range_rate

    camp = load_campaign(ROOT / "campaigns" / "bistatic_angle.yaml")
    betas = []
    for name in (f"phi{p:03d}" for p in (180, 150, 120, 90, 60, 30, 0)):
        cfg = camp.configs[name]
        tr = cfg.targets[0].trajectory
        p = (np.array(tr.start_m) + np.array(tr.end_m)) / 2
        v = (np.array(tr.end_m) - np.array(tr.start_m)) / np.linalg.norm(np.subtract(tr.end_m, tr.start_m)) * tr.speed_mps
        g, u = (np.array(a) for a in cfg.bistatic_pairs[0])
        assert np.linalg.norm(p - g) == pytest.approx(80.78, abs=0.01)
        assert np.linalg.norm(p - u) == pytest.approx(69.62, abs=0.01)
        assert float(range_rate(p, v, g, u)) == pytest.approx(1.0, abs=1e-3)
        a, b = (g - p) / np.linalg.norm(g - p), (u - p) / np.linalg.norm(u - p)
        betas.append(np.degrees(np.arccos(a @ b)))
    assert np.all(np.diff(betas) > 0) and betas[0] == pytest.approx(11.8, abs=0.1) and betas[-1] == pytest.approx(124.6, abs=0.1)

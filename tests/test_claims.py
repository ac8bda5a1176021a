"""isac claims: each rule on synthetic metric tables, its thresholds, profiles and "not run"."""

import pandas as pd
import pytest

from isac_cli.config.scenario import impairment_profile
from isac_cli.families.transit.claims import THRESHOLDS as TRANSIT_T, profile_table
from isac_cli.plugins import ordered_claims
from isac_cli.report import claims as cl

CLAIMS = ordered_claims()

SEEDS = (1001, 1002, 1003)
IDEAL = {"profile": "ideal", "cfo_hz": 1.5}
TESTBED = {**IDEAL, **impairment_profile("testbed")["parameters"], "profile": "testbed"}

FLAT = {"coverage_pct": 100.0, "sign_agree_pct": 100.0, "azimuth_rmse_deg": 1.0,
        "range_endfire_broadside_ratio": 1.3, "azimuth_endfire_broadside_ratio": 1.9, "dx_rmse_m": 10.0,
        "continuity_pct": 54.0, "track_ids": 2.5, "single_det_all_pct": 90.0,
        "nis": 1.0, "nis_n": 50.0, "nees": 24.0, "nees_n": 50.0}


def rows(campaign, configuration, metrics, seeds=SEEDS):
    return [{"campaign": campaign, "configuration": configuration, "seed": s, "family": "f", "pair": -1, "target": "*",
             "metric": m, "value": float(v), "text": ""} for s in seeds for m, v in metrics.items()]


def cfg(imp, **tracker):
    return {"impairments": imp, "tracker": {"sigma_azimuth_deg": 9.0, "h": 55.0, **tracker},
            "srs": {"period_s": 0.01, "num_occasions": 64}}


def tables(flat=None, testbed=None, extra=()):
    """flat_los baseline / hlow / sigold / bridge and nlos baseline (ideal); optional testbed twins."""
    flat = {**FLAT, **(flat or {})}
    t = rows("flat_los", "baseline", flat)
    t += rows("flat_los", "hlow", {"dx_rmse_m": 3 * flat["dx_rmse_m"]})
    t += rows("flat_los", "sigold", {"dx_rmse_m": flat["dx_rmse_m"]})
    t += rows("flat_los", "bridge", {"continuity_coasted_pct": 88.0, "track_ids": flat["track_ids"]})
    t += rows("nlos", "baseline", {"los_pct": 25.0, "single_det_all_pct": 20.0})
    configs = {"flat_los": {"baseline": cfg(IDEAL), "hlow": cfg(IDEAL, h=15.0), "sigold": cfg(IDEAL, s=4.0),
                            "bridge": cfg(IDEAL, b=True)},
               "nlos": {"baseline": cfg(IDEAL)}}
    if testbed is not None:
        tb = {**flat, **testbed}
        t += rows("flat_los", "testbed", tb)
        t += rows("flat_los", "hlow_testbed", {"dx_rmse_m": tb["dx_rmse_m"]})  # the prior no longer matters
        t += rows("flat_los", "sigold_testbed", {"dx_rmse_m": tb["dx_rmse_m"]})
        t += rows("flat_los", "bridge_testbed", {"continuity_coasted_pct": tb["continuity_pct"], "track_ids": 3.0})
        configs["flat_los"].update({"testbed": cfg(TESTBED), "hlow_testbed": cfg(TESTBED, h=15.0),
                                    "sigold_testbed": cfg(TESTBED, s=4.0), "bridge_testbed": cfg(TESTBED, b=True)})
    t += list(extra)
    return pd.DataFrame(t), configs


def verdicts(tidy, configs, profile="ideal"):
    ev = cl.evaluate(tidy, configs, profiles=(profile,))
    return dict(zip(ev.key, ev.verdict)), dict(zip(ev.key, ev.measured))


def test_rules_hold_on_a_table_built_to_satisfy_them_and_absent_campaigns_are_not_run():
    v, m = verdicts(*tables())
    for key in ("detection", "signatures", "endfire", "height_prior", "consistency", "bridging", "canyon"):
        assert v[key] == cl.HOLDS, (key, m[key])
    for key in ("load", "os_cfar", "pd_rcs_speed", "altitude", "e2", "kc2"):
        assert v[key] == cl.NOT_RUN, key
    assert "coverage 100.0 %" in m["detection"]


@pytest.mark.parametrize("key, metric, ok, bad", [
    ("detection", "coverage_pct", 95.0, 94.9),
    ("signatures", "sign_agree_pct", 90.0, 89.9),
    ("signatures", "azimuth_rmse_deg", 8.99, 9.0),          # below the manifest's sigma_theta = 9 deg
    ("endfire", "range_endfire_broadside_ratio", 1.01, 1.0),
    ("consistency", "nis", 2.99, 3.0),
    ("consistency", "nees", 10.01, 10.0),
])
def test_each_threshold_is_applied_at_its_stated_boundary(key, metric, ok, bad):
    assert verdicts(*tables({metric: ok}))[0][key] == cl.HOLDS
    assert verdicts(*tables({metric: bad}))[0][key] == cl.FAILS


def test_ablation_bridging_and_canyon_rules():
    t, c = tables()
    t.loc[(t.configuration == "hlow") & (t.metric == "dx_rmse_m"), "value"] = 19.9  # < 2 x 10 m
    assert verdicts(t, c)[0]["height_prior"] == cl.FAILS
    t, c = tables()
    t.loc[(t.configuration == "sigold") & (t.metric == "dx_rmse_m"), "value"] = 11.5  # > max(2 sd = 0, 10 %)
    assert verdicts(t, c)[0]["height_prior"] == cl.FAILS
    t, c = tables({"continuity_pct": 100.0})  # nothing left to lift
    v, m = verdicts(t, c)
    assert v["bridging"] == cl.FAILS and "100.0 -> 88.0" in m["bridging"]
    t, c = tables()
    t.loc[(t.configuration == "bridge") & (t.metric == "track_ids"), "value"] = 1.0  # identity fixed too
    assert verdicts(t, c)[0]["bridging"] == cl.FAILS
    t, c = tables({"single_det_all_pct": 39.0})  # canyon 20 % is more than half of 39 %
    assert verdicts(t, c)[0]["canyon"] == cl.FAILS
    t, c = tables({"single_det_all_pct": 0.0})  # no contrast: flat LOS already has no single-detection CPI
    t.loc[(t.campaign == "nlos") & (t.metric == "single_det_all_pct"), "value"] = 0.0
    assert verdicts(t, c)[0]["canyon"] == cl.FAILS


def test_profiles_read_the_testbed_twins_and_report_not_run_without_them():
    tidy, configs = tables(testbed={"dx_rmse_m": 45.0, "nis": 1.5, "nees": 105.0, "continuity_pct": 99.0})
    v, m = verdicts(tidy, configs, "testbed")
    assert v["consistency"] == cl.HOLDS and "NEES 105.00" in m["consistency"]
    assert v["height_prior"] == cl.FAILS  # the testbed's own Delta-x swamps the prior's
    assert v["canyon"] == cl.NOT_RUN and "CAMPnlos" in m["canyon"]  # nlos has no testbed twin here
    ev = cl.evaluate(tidy, configs)
    assert list(ev.profile.unique()) == list(cl.PROFILES) and len(ev) == 2 * len(CLAIMS)
    assert set(ev[ev.profile == "testbed"].configurations[ev.key == "detection"]) == {"testbed"}


def test_per_profile_families_kc2():
    extra = rows("detector_pd", "rcs_0", {"cell_snr_db": 31.0}) + rows("detector_pd", "rank2_rcs_0", {"cell_snr_db": 5.0}) \
        + rows("detector_pd", "rcs_0_testbed", {"cell_snr_db": 17.0}) \
        + rows("detector_pd", "rank2_rcs_0_testbed", {"cell_snr_db": 15.0})
    tidy, configs = tables(testbed={}, extra=extra)
    configs["detector_pd"] = {"rcs_0": cfg(IDEAL), "rank2_rcs_0": cfg(IDEAL), "rcs_0_testbed": cfg(TESTBED),
                              "rank2_rcs_0_testbed": cfg(TESTBED)}
    assert verdicts(tidy, configs, "ideal")[0]["kc2"] == cl.HOLDS      # 26 dB lost
    v, m = verdicts(tidy, configs, "testbed")
    assert v["kc2"] == cl.FAILS and "17.0 / 15.0" in m["kc2"]          # 2 dB: the paper's own figures


def test_thresholds_are_written_once_and_quoted_by_the_tests():
    assert len({c.key for c in CLAIMS}) == len(CLAIMS) == 13
    for c in CLAIMS:
        assert c.test and c.claim and callable(c.rule)
    assert "95 %" in next(c.test for c in CLAIMS if c.key == "detection")
    assert f"> {TRANSIT_T['nees_min']:g}" in next(c.test for c in CLAIMS if c.key == "consistency")


def test_markdown_has_a_row_per_claim_and_a_column_per_profile():
    ev = cl.evaluate(*tables(testbed={}))
    md = cl.claims_markdown(ev).splitlines()
    assert md[0] == "| claim | test | ideal | testbed |" and len(md) == 2 + len(CLAIMS)


def test_profile_table_puts_both_profiles_side_by_side():
    tidy, configs = tables(testbed={"dx_rmse_m": 45.0})
    t = profile_table(tidy, configs)
    row = t[t.quantity == "Delta-x RMSE [m]"].iloc[0]
    assert row["ideal"] == "10.00 ± 0.00" and row["testbed"] == "45.00 ± 0.00" and row["bias only"] == "—"
    canyon = t[t.quantity == "canyon: LOS visibility [%]"].iloc[0]
    assert canyon["ideal"] == "25.00 ± 0.00" and canyon["testbed"] == "not run"


def test_os_cfar_rule_needs_a_strict_winner_at_a_counted_level():
    cells = 1e5

    def run(ca, os_, go, level="em4"):
        """realized/nominal ratios at one nominal level; the others count no false alarm."""
        nominal = {"em4": 1e-4, "em3": 1e-3, "em2": 1e-2}
        extra = []
        for conf, r in (("absent_ca", ca), ("absent_os", os_), ("absent_go", go)):
            m = {"cells": cells}
            for k, p in nominal.items():
                ratio = r if k == level else 0.0
                m |= {f"pfa_ratio_nominal_{k}": ratio, f"fa_nominal_{k}": round(ratio * p * cells)}
            extra += rows("cfar_compare", conf, m)
        tidy, configs = tables(extra=extra)
        configs["cfar_compare"] = {c: cfg(IDEAL) for c in ("absent_ca", "absent_os", "absent_go")}
        v, m = verdicts(tidy, configs)
        return v["os_cfar"], m["os_cfar"]

    assert run(30.0, 1.5, 4.0)[0] == cl.HOLDS          # 300 / 15 / 40 false alarms at 1e-4
    assert run(1.2, 1.5, 4.0)[0] == cl.FAILS
    assert run(0.0, 0.0, 0.0)[0] == cl.FAILS           # no false alarm in any: undecidable, not a win
    v, m = run(3.0, 0.2, 2.0)                           # per seed 30 / 2 / 20 at 1e-4: too few for OS, nothing else
    assert v == cl.FAILS and "no nominal level" in m
    v, m = run(0.02, 0.03, 0.01, level="em2")           # per seed 20 / 30 / 10 at 1e-2, none below: read there
    assert v == cl.HOLDS and "at nominal 0.01" in m


def _multistatic(finals: dict, rmse: dict):
    """The three cells of the altitude claim, one row per seed (final altitude and height RMSE)."""
    t = []
    for conf, alts in finals.items():
        for s, h in zip(SEEDS, alts):
            t += rows("multistatic", conf, {"final_altitude_m": h, "height_rmse_m": rmse[conf]}, seeds=(s,))
    tidy, configs = tables(extra=t)
    configs["multistatic"] = {conf: cfg(IDEAL) for conf in finals}
    return tidy, configs


def test_altitude_pinning_is_scored_on_the_cross_seed_spread_not_the_rmse():
    """The text's observability signal is the final altitude's spread over seeds; its planar array
    improves the height RMSE "by roughly a third" only, which a rule on the RMSE at 0.5x would fail."""
    rmse = {"ula_1ue": 15.0, "ula_2ue": 12.0, "upa_1ue": 10.0}           # 0.8x and 0.67x: RMSE barely moves
    wander = [20.0, 55.0, 90.0]                                          # sd 35 m: unobservable
    v, m = verdicts(*_multistatic({"ula_1ue": wander, "ula_2ue": [54.0, 55.0, 56.0],
                                   "upa_1ue": [48.9, 49.1, 49.3]}, rmse))
    assert v["altitude"] == cl.HOLDS and "final altitude sd ULA/1 UE 35.0 m" in m["altitude"], m["altitude"]
    # a second UE that still wanders by more than half the baseline's spread: not pinned
    v, m = verdicts(*_multistatic({"ula_1ue": wander, "ula_2ue": [36.0, 55.0, 74.0],   # sd 19 > 17.5
                                   "upa_1ue": [48.9, 49.1, 49.3]}, rmse))
    assert v["altitude"] == cl.FAILS, m["altitude"]
    v, _ = verdicts(*_multistatic({"ula_1ue": wander, "ula_2ue": [38.0, 55.0, 72.0],   # sd 17 <= 17.5
                                   "upa_1ue": [48.9, 49.1, 49.3]}, rmse))
    assert v["altitude"] == cl.HOLDS

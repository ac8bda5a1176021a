"""The paper's testbed statements as data (isac signatures): the shipped file and the evaluator."""

import pandas as pd
import pytest

from isac_cli.plugins import MACRO_FAMILIES, load_families
from isac_cli.report.signatures import (ABOUT_REL, SignatureError, evaluate_signatures, load_signatures,
                                        signatures_markdown)


def test_shipped_signatures_name_registered_families_and_quote_a_line():
    load_families()
    rows = load_signatures()
    assert len({r["id"] for r in rows}) == len(rows) >= 10
    for r in rows:
        MACRO_FAMILIES.get(r["family"])  # raises on an unknown family
        assert r["file"].endswith(".tex") and int(r["line"]) > 0 and len(r["quote"]) > 20


def _tidy(bias, sd_rmse, single, profile_conf="baseline"):
    rows = [("range_bias_m", bias), ("range_rmse_m", sd_rmse), ("single_det_all_pct", single)]
    return pd.DataFrame([{"campaign": "flat_los", "configuration": profile_conf, "family": "measurement", "pair": -1,
                          "target": "*", "metric": m, "value": v, "seed": s} for m, v in rows for s in (1, 2)])


def test_rules_decide_on_the_measured_value():
    """range_bias at -8 (1 + ABOUT_REL / 2) holds, at -8 (1 + 2 ABOUT_REL) does not; the spread
    row reads sqrt(RMSE^2 - bias^2); a family without runs under a profile is not run."""
    rows = [r for r in load_signatures() if r["id"] in ("range_bias", "range_spread", "single_peak")]
    configs = {"flat_los": {"baseline": {"impairments": {}}}}
    pair = lambda t: t.assign(pair=t.pair.astype("Int64"))  # noqa: E731
    bias = -8 * (1 + ABOUT_REL / 2)
    ok = evaluate_signatures(pair(_tidy(bias, 10.0, 90.0)), configs, ("ideal",), rows)
    v = dict(zip(ok.id, ok.verdict))
    assert v["range_bias"] == "holds" and v["single_peak"] == "holds"
    spread = ok[ok.id == "range_spread"].measured.iloc[0]
    assert float(spread) == pytest.approx((10.0**2 - bias**2) ** 0.5, rel=1e-2)  # printed to 3 figures
    bad = evaluate_signatures(pair(_tidy(-8 * (1 + 2 * ABOUT_REL), 5.0, 30.0)), configs, ("ideal",), rows)
    assert dict(zip(bad.id, bad.verdict))["range_bias"] == "does not hold"
    assert dict(zip(bad.id, bad.verdict))["single_peak"] == "does not hold"
    tb = evaluate_signatures(pair(_tidy(-8.0, 5.0, 90.0)), configs, ("testbed",), rows)
    assert set(tb.verdict) == {"not run"} and all("no runs under this profile" in m for m in tb.measured)
    assert "range_bias" in signatures_markdown(ok)


def test_a_malformed_row_is_one_line(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text("- {id: x, quote: q, file: main.tex, line: 1, section: s, family: CAMPflat, metric: m, rule: {near: 1}}\n")
    with pytest.raises(SignatureError, match="rule"):
        load_signatures(p)


def test_a_fall_from_a_reference_of_zero_is_not_a_fall():
    """canyon_collapse reads canyon <= 0.5 x flat: with both at 0 % it does not hold (no tie of zeros)."""
    rows = [r for r in load_signatures() if r["id"] == "canyon_collapse"]
    configs = {"flat_los": {"baseline": {"impairments": {}}}, "nlos": {"baseline": {"impairments": {}}}}
    t = pd.concat([_tidy(-8.0, 9.0, 0.0), _tidy(-8.0, 9.0, 0.0).assign(campaign="nlos")], ignore_index=True)
    ev = evaluate_signatures(t, configs, ("ideal",), rows)
    assert ev.verdict.tolist() == ["does not hold"] and "nothing to fall from" in ev.measured.iloc[0]
    t2 = pd.concat([_tidy(-8.0, 9.0, 90.0), _tidy(-8.0, 9.0, 20.0).assign(campaign="nlos")], ignore_index=True)
    assert evaluate_signatures(t2, configs, ("ideal",), rows).verdict.tolist() == ["holds"]


def test_candidates_are_scored_on_their_own_mechanism_runs():
    """Each candidate reads the mechanism campaigns' runs of its own profile as the families the
    rows name: a candidate whose flat runs carry the stated bias holds, one whose do not is
    falsified, one without runs is not run; the table's last row names the survivors."""
    from isac_cli.report.signatures import evaluate_candidates, falsification_markdown

    rows = [r for r in load_signatures() if r["id"] in ("range_bias", "single_peak")]
    pair = lambda t: t.assign(pair=t.pair.astype("Int64"))  # noqa: E731
    t = pd.concat([_tidy(0.0, 0.4, 97.0, "baseline"), _tidy(-8.0, 8.3, 0.0, "baseline_testbed"),
                   _tidy(-8.1, 8.4, 90.0, "baseline_cand_drift")], ignore_index=True).assign(campaign="mechanisms_flat")
    configs = {"mechanisms_flat": {c: {"impairments": {"profile": p}} for c, p in (
        ("baseline", "ideal"), ("baseline_testbed", "testbed"), ("baseline_cand_drift", "cand_drift"))}}
    ev = evaluate_candidates(pair(t), configs, ("ideal", "testbed", "cand_drift", "cand_cfo"), rows)
    v = {(r.profile, r.id): r.verdict for r in ev.itertuples()}
    assert v["ideal", "range_bias"] == "does not hold" and v["ideal", "single_peak"] == "holds"
    assert v["testbed", "range_bias"] == "holds" and v["testbed", "single_peak"] == "does not hold"
    assert v["cand_drift", "range_bias"] == "holds" and v["cand_drift", "single_peak"] == "holds"
    assert {v["cand_cfo", i] for i in ("range_bias", "single_peak")} == {"not run"}
    last = falsification_markdown(ev).strip().splitlines()[-1]
    assert last == "| **verdict** | | falsified by 1 | falsified by 1 | survives | not run |"


def _ladder_tidy(snrs):
    """detector_pd's RCS ladder with one cell_snr_db per level (two seeds, same value)."""
    confs = ["rcs_m20", "rcs_m10", "rcs_0", "rcs_p10", "rcs_p20"]
    rows = [{"campaign": "detector_pd", "configuration": c, "family": "detector_pd", "pair": -1, "target": "*",
             "metric": "cell_snr_db", "value": v, "seed": s} for c, v in zip(confs, snrs) for s in (1, 2)]
    configs = {"detector_pd": {c: {"impairments": {}, "targets": [{"rcs": {"rcs_dbsm": r}}]}
                               for c, r in zip(confs, (-20.0, -10.0, 0.0, 10.0, 20.0))}}
    t = pd.DataFrame(rows)
    return t.assign(pair=t.pair.astype("Int64")), configs


@pytest.mark.parametrize("snrs, compressed, non_monotonic", [
    ((10.0, 20.0, 30.0, 40.0, 50.0), False, False),  # one dB of SNR per dB of RCS: 40 dB span
    ((12.0, 21.8, 31.3, 40.6, 49.0), True, False),   # 37 dB over 40 dB: compressed, monotone
    ((15.0, 18.0, 17.0, 21.0, 22.0), True, True),     # 7 dB span with a fall at the operating point
])
def test_ladder_rules_read_the_span_and_the_order_of_the_levels(snrs, compressed, non_monotonic):
    rows = [r for r in load_signatures() if r["id"] in ("snr_compression", "snr_not_monotonic")]
    t, configs = _ladder_tidy(snrs)
    ev = evaluate_signatures(t, configs, ("ideal",), rows)
    v = dict(zip(ev.id, ev.verdict))
    assert v["snr_compression"] == ("holds" if compressed else "does not hold")
    assert v["snr_not_monotonic"] == ("holds" if non_monotonic else "does not hold")
    span = ev[ev.id == "snr_compression"].measured.iloc[0]
    assert span.startswith(f"span {max(snrs) - min(snrs):.3g}")
    missing = evaluate_signatures(t[t.configuration != "rcs_p10"], configs, ("ideal",), rows)
    assert set(missing.verdict) == {"not run"}


def test_continuity_rows_read_the_shortfall_100_minus_continuity():
    """The text gives the continuity shortfall (100 - continuity ~ 46 %), so the row reads 100 - the
    measured continuity: 54 % holds, 100 % (no shortfall) does not."""
    rows = [r for r in load_signatures() if r["id"] == "continuity_shortfall"]
    configs = {"flat_los": {"baseline": {"impairments": {}}}}

    def verdict(cont):
        t = pd.DataFrame([{"campaign": "flat_los", "configuration": "baseline", "family": "tracking", "pair": -1,
                           "target": "*", "metric": "continuity_pct", "value": cont, "seed": s} for s in (1, 2)])
        ev = evaluate_signatures(t.assign(pair=t.pair.astype("Int64")), configs, ("ideal",), rows)
        return ev.verdict.iloc[0], float(ev.measured.iloc[0])

    assert verdict(54.0) == ("holds", 46.0)
    assert verdict(100.0) == ("does not hold", 0.0)

"""Platform extension points: manifest inheritance, multi-pair long tables, registries."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from isac_cli.campaign.manifest import ManifestError, load_campaign
from isac_cli.cli import app
from conftest import ROOT

runner = CliRunner()
DATA = ROOT / "tests" / "data"


def _copy(tmp_path: Path, name: str, **over) -> Path:
    """A copy of tests/data/<name> (and smoke.yaml, its base) with absolute scene paths."""
    for n in {"smoke.yaml", name}:
        d = yaml.safe_load((DATA / n).read_text())
        if "scene" in d:
            d["scene"] = str(ROOT / "scenes" / "flat_los.yaml")
        if n == name:
            d.update(over)
        (tmp_path / n).write_text(yaml.safe_dump(d, sort_keys=False))
    return tmp_path / name


def test_nlos_extends_flat_los_and_differs_only_in_scene():
    flat, nlos = load_campaign(ROOT / "campaigns" / "flat_los.yaml"), load_campaign(ROOT / "campaigns" / "nlos.yaml")
    assert len((ROOT / "campaigns" / "nlos.yaml").read_text().splitlines()) < 12
    assert nlos.scene.name == "street_canyon" and flat.scene.name == "flat_los"
    assert list(nlos.configs) == ["baseline", "testbed", "testbed_jitter"] and nlos.header.seeds == flat.header.seeds
    for name in nlos.configs:  # the ideal baseline and its testbed-profile twins
        assert nlos.configs[name] == flat.configs[name]


def test_extends_cycle_and_missing_base_are_one_line_errors(tmp_path):
    (tmp_path / "a.yaml").write_text("extends: b.yaml\ncampaign: a\n")
    (tmp_path / "b.yaml").write_text("extends: a.yaml\ncampaign: b\n")
    with pytest.raises(ManifestError, match="extends.*cycle"):
        load_campaign(tmp_path / "a.yaml")
    (tmp_path / "c.yaml").write_text("extends: nowhere.yaml\ncampaign: c\n")
    with pytest.raises(ManifestError, match="extends: got 'nowhere.yaml'"):
        load_campaign(tmp_path / "c.yaml")
    p = _copy(tmp_path, "two_ue.yaml")
    d = yaml.safe_load(p.read_text())
    d.pop("campaign")
    p.write_text(yaml.safe_dump(d))
    with pytest.raises(ManifestError, match="campaign: missing"):
        load_campaign(p)  # an extending manifest must not overwrite its base's outputs


def test_two_ue_run_every_table_and_metric_carries_both_pairs(tmp_path):
    man = _copy(tmp_path, "two_ue.yaml")
    one = _copy(tmp_path, "smoke.yaml")
    out = tmp_path / "out"
    for m in (man, one):
        res = runner.invoke(app, ["run", str(m), "--out", str(out), "--jobs", "1"])
        assert res.exit_code == 0, res.output
    two_dir, one_dir = out / "runs" / "two_ue" / "baseline" / "seed-7", out / "runs" / "smoke" / "baseline" / "seed-7"
    for name in ("truth", "detections", "cpi", "timing"):
        t2, t1 = pd.read_parquet(two_dir / f"{name}.parquet"), pd.read_parquet(one_dir / f"{name}.parquet")
        assert set(t2.pair) == {0, 1}, name
        assert list(t2.columns) == list(t1.columns), name  # stable names whatever the number of pairs
    cpi = pd.read_parquet(two_dir / "cpi.parquet")
    assert len(cpi) == 2 * 4 and cpi.groupby("cpi").pair.nunique().eq(2).all()
    truth = pd.read_parquet(two_dir / "truth.parquet")
    # pair 1's excess range is its own geometry (UE2 is 60 m north), not pair 0's
    assert not np.allclose(truth[truth.pair == 0].excess_range_m, truth[truth.pair == 1].excess_range_m)
    res = runner.invoke(app, ["aggregate", "--out", str(out)])
    assert res.exit_code == 0, res.output
    t = pd.read_parquet(out / "metrics" / "metrics.parquet")
    t = t[t.campaign == "two_ue"]
    rr = t[t.metric == "range_rmse_m"]
    assert set(rr.pair) == {0, 1, -1}
    # pooled over pairs = RMS over both pairs' samples, not an average of the two RMSEs
    e0, e1, ep = (float(rr[rr.pair == p].value.iloc[0]) for p in (0, 1, -1))
    n0, n1 = (float(t[(t.metric == "observable_cpi") & (t.pair == p)].value.iloc[0]) for p in (0, 1))
    cov = {p: float(t[(t.metric == "coverage_pct") & (t.pair == p)].value.iloc[0]) for p in (0, 1)}
    k0, k1 = n0 * cov[0] / 100, n1 * cov[1] / 100
    assert ep == pytest.approx(np.sqrt((k0 * e0**2 + k1 * e1**2) / (k0 + k1)), rel=1e-9)
    assert set(t[t.family == "tracking"].target) >= {"uav1", "*"}


def test_a_new_metric_family_template_and_figure_touch_only_new_files(tmp_path):
    """A toy campaign's numbers file: a registered family, one macro-family line, a template."""
    from isac_cli.plugins import METRIC_FAMILIES, FamilyResult, metric_family
    from isac_cli.plugins import FIGURES, figure
    from isac_cli.report.figures import make_figures
    from isac_cli.report.macros import MACRO_FAMILIES, macro_family

    @metric_family("toy_peak", reads=("detections",))
    def toy(run):
        det = run.table("detections")
        res = FamilyResult()
        res.add({"max_snr_db": float(det.snr_db.max())})
        return res

    macro_family("TOYx", "toy", "baseline")

    @figure("toy_snr", "toy")
    def toy_fig(out, plt):
        fig, ax = plt.subplots()
        ax.plot([0, 1], [0, 1])
        return fig

    try:
        man = _copy(tmp_path, "smoke.yaml", campaign="toy",
                    metrics={"families": ["measurement", "toy_peak"]})
        out = tmp_path / "out"
        assert runner.invoke(app, ["run", str(man), "--out", str(out), "--jobs", "1"]).exit_code == 0
        assert runner.invoke(app, ["aggregate", "--out", str(out)]).exit_code == 0
        tpl = tmp_path / "tpl"
        tpl.mkdir()
        (tpl / "toy_numbers.tex.j2").write_text('{{ cmd("TOYxPeak", family("TOYx").stat("max_snr_db") | num(2)) }}\n')
        res = runner.invoke(app, ["render-tex", "--out", str(out), "--templates", str(tpl)])
        assert res.exit_code == 0, res.output
        det = pd.read_parquet(out / "runs" / "toy" / "baseline" / "seed-7" / "detections.parquet")
        assert (out / "tex" / "toy_numbers.tex").read_text().strip() == \
            f"\\newcommand{{\\TOYxPeak}}{{{det.snr_db.max():.2f}}}"
        files = make_figures(out, ["toy_snr"])
        assert [f.name for f in files] == ["toy_snr.pdf", "toy_snr.png"]
    finally:
        METRIC_FAMILIES.unregister("toy_peak")
        MACRO_FAMILIES.unregister("TOYx")
        FIGURES.unregister("toy_snr")


def test_registries_list_what_a_manifest_may_pick(tmp_path):
    from isac_cli.channel.kinematics import TRAJECTORIES
    from isac_cli.channel.tracer import TRACERS
    from isac_cli.phy.cfar import DETECTORS

    assert DETECTORS.names() == ["ca", "go", "os"] and TRAJECTORIES.names() == ["hover", "random", "transit", "waypoints"]
    assert {"analytic", "sionna"} <= set(TRACERS.names())
    man = _copy(tmp_path, "smoke.yaml", channel={"tracer": "raytracer9000"})
    res = runner.invoke(app, ["validate", str(man)])
    assert res.exit_code == 2 and "channel.tracer: got 'raytracer9000'; expected one of" in res.output


def test_a_metric_name_two_families_share_must_be_qualified(tmp_path):
    """Templates pick metrics by name; a name two metric families produce for the same runs is
    an error naming both (no silent mean over both), and ``family:metric`` picks one."""
    from isac_cli.report.macros import MACRO_FAMILIES, macro_family
    from isac_cli.report.render import TemplateError, render_all

    rows = [{"campaign": "toy", "configuration": "baseline", "seed": s, "family": fam, "pair": -1, "target": "*",
             "metric": "peak_db", "value": v + s, "text": ""} for s in (1, 2) for fam, v in (("fa", 10.0), ("fb", 30.0))]
    tidy = pd.DataFrame(rows)
    macro_family("TOYdup", "toy", "baseline")
    try:
        tpl = tmp_path / "tpl"
        tpl.mkdir()
        (tpl / "a_ok.tex.j2").write_text('{{ cmd("TOYok", family("TOYdup").stat("fb:peak_db") | num(1)) }}\n')
        (tpl / "b_dup.tex.j2").write_text('{{ cmd("TOYdup", family("TOYdup").stat("peak_db") | num(1)) }}\n')
        with pytest.raises(TemplateError, match=r"b_dup.tex.j2: macro family TOYdup: metric 'peak_db' is produced "
                                                r"by several metric families \(fa, fb\)"):
            render_all(tidy, tpl, tmp_path / "tex")
        assert not (tmp_path / "tex").exists()  # nothing written, not even the good template
        (tpl / "b_dup.tex.j2").unlink()
        written, missing = render_all(tidy, tpl, tmp_path / "tex")
        assert (tmp_path / "tex" / "a_ok.tex").read_text().strip() == "\\newcommand{\\TOYok}{31.5}" and not missing
    finally:
        MACRO_FAMILIES.unregister("TOYdup")

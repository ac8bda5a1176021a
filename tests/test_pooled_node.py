"""A campaign's pooled node: computed once its runs are complete, from their stored results, cached
under the record digests of the runs it read, and stored where aggregate gathers it."""

import shutil

import pandas as pd
import pytest
import yaml

from conftest import ROOT
from isac_cli.campaign.executor import execute, plan
from isac_cli.campaign.manifest import load_campaign
from isac_cli.campaign.pooled import plan_pooled
from isac_cli.plugins import METRIC_FAMILIES, POOLED_FAMILIES, FamilyResult, metric_family, pooled_family
from isac_cli.report.aggregate import tidy

SMOKE = ROOT / "tests" / "data" / "smoke.yaml"


@pytest.fixture
def toy_pool(tmp_path):
    calls = []

    @metric_family("toy_pool", reads=("detections",))
    def per_run(run):
        res = FamilyResult()
        res.add({"n": float(len(run.table("detections")))})
        return res

    @pooled_family("toy_pool")
    def pooled(runs):
        calls.append(len(runs))
        res = FamilyResult()  # the runs' own stored rows, summed: what a pooled family reads
        res.add({"total": sum(r.family_result("toy_pool").rows[0]["value"] for r in runs)})
        return res

    data = yaml.safe_load(SMOKE.read_text())
    data.update(scene=str(ROOT / "scenes" / "flat_los.yaml"), seeds=[7, 8], metrics={"families": ["toy_pool"]})
    m = tmp_path / "m.yaml"
    m.write_text(yaml.safe_dump(data))
    try:
        yield load_campaign(m), tmp_path / "out", calls
    finally:
        METRIC_FAMILIES.unregister("toy_pool")
        POOLED_FAMILIES.unregister("toy_pool")


def test_pooled_node_waits_computes_reuses_and_follows_its_runs(toy_pool):
    camp, out, calls = toy_pool
    [job] = plan_pooled(camp, out)
    runs = plan(camp, out)
    assert job.run_id == "smoke/_pooled/toy_pool" and [r.seed for r in job.runs] == [7, 8]
    assert execute(runs[0]) == "done"
    assert job.execute() == "incomplete" and calls == []  # seed 8 not run yet: nothing computed
    assert execute(runs[1]) == "done"
    assert job.execute() == "done" and calls == [2]
    assert job.execute() == "skipped" and calls == [2]  # up to date: its runs' records unchanged
    det = [len(pd.read_parquet(r.run_dir / "detections.parquet")) for r in runs]
    t = tidy(out)
    pooled = t[(t.configuration == "_pooled") & (t.metric == "total")]
    assert pooled.value.tolist() == [float(sum(det))] and pooled.seed.tolist() == [-1]
    # a run recomputed bit for bit has the same record: the node stays up to date
    shutil.rmtree(runs[1].run_dir)
    assert execute(runs[1]) == "done"
    assert job.execute() == "skipped" and calls == [2]
    # a run whose content changed (one CPI fewer) has a new record digest: the node is computed again
    short = runs[1].cfg.model_copy(update={"num_cpi": 2})
    camp.configs["baseline"] = short
    [job2] = plan_pooled(camp, out)
    assert job2.execute() == "incomplete"  # both runs are stale for the changed manifest
    for r in plan(camp, out):
        assert execute(r) == "done"
    assert job2.execute() == "done" and calls == [2, 2]


def test_a_pooled_node_sent_to_a_worker_carries_absolute_paths(toy_pool, monkeypatch, tmp_path):
    camp, _, _ = toy_pool
    monkeypatch.chdir(tmp_path)
    [job] = plan_pooled(camp, "rel-out")
    remote = job.resolved()
    assert remote.out_root.is_absolute() and all(r.out_root.is_absolute() for r in remote.runs)
    assert remote.node_dir == (tmp_path / "rel-out" / "runs" / "smoke" / "_pooled" / "toy_pool")


def test_profile_twins_are_generated_and_each_profile_pools_on_its_own(toy_pool, tmp_path):
    from isac_cli.campaign.manifest import ManifestError
    from isac_cli.config.scenario import impairment_profile
    from isac_cli.report.render import Context

    camp, out, calls = toy_pool
    data = yaml.safe_load(camp.path.read_text())
    data["profile_twins"] = ["testbed"]
    m = tmp_path / "twins.yaml"
    m.write_text(yaml.safe_dump(data))
    twins = load_campaign(m)
    names = list(twins.configs)
    assert names == [*camp.configs, *(f"{c}_testbed" for c in camp.configs)]
    for c in camp.configs:  # the twin is its base with the profile's parameters, nothing else
        a, b = camp.configs[c], twins.configs[f"{c}_testbed"]
        assert b.impairments.profile == "testbed" and a.impairments.profile == "ideal"
        params = impairment_profile("testbed")["parameters"]
        assert all(getattr(b.impairments, k) == v for k, v in params.items())
        assert a.model_copy(update={"impairments": b.impairments}) == b
    jobs = {j.run_id: j for j in plan_pooled(twins, out)}
    assert set(jobs) == {"smoke/_pooled/toy_pool", "smoke/_pooled/toy_pool@testbed"}
    assert {r.configuration for r in jobs["smoke/_pooled/toy_pool"].runs} == set(camp.configs)
    assert {r.configuration for r in jobs["smoke/_pooled/toy_pool@testbed"].runs} == {f"{c}_testbed" for c in camp.configs}
    for r in plan(twins, out):
        assert execute(r) == "done"
    assert [j.execute() for j in jobs.values()] == ["done", "done"]
    t = tidy(out)
    got = {}
    for conf, prof in (("_pooled", "ideal"), ("_pooled_testbed", "testbed")):
        runs = [r for r in plan(twins, out) if r.cfg.impairments.profile == prof]
        det = sum(len(pd.read_parquet(r.run_dir / "detections.parquet")) for r in runs)
        got[conf] = t[(t.configuration == conf) & (t.metric == "total")].value.tolist()
        assert got[conf] == [float(det)]
    # the renderer's profile picks the pooled node of that profile
    from isac_cli.plugins import MacroFamily
    fam = MacroFamily("toyPooled", "smoke", "_pooled")
    configs = {"smoke": {n: c.model_dump(mode="json") for n, c in twins.configs.items()}}
    for prof, conf in (("ideal", "_pooled"), ("testbed", "_pooled_testbed")):
        ctx = Context(t, configs, prof)
        assert ctx.configuration_of(fam) == conf and ctx.used["toyPooled"] == (conf, prof)
    # a twin name the manifest states itself, and an unknown profile, are one-line errors
    data["configurations"] = {**data["configurations"], "baseline_testbed": {}}
    m.write_text(yaml.safe_dump(data))
    with pytest.raises(ManifestError, match="configurations.baseline_testbed: got a stated configuration"):
        load_campaign(m)
    data["profile_twins"] = ["lab"]
    m.write_text(yaml.safe_dump(data))
    with pytest.raises(ManifestError, match="profile_twins.0: got 'lab'; expected: an impairment profile"):
        load_campaign(m)


def test_twin_overrides_hold_a_twins_own_learned_offset_and_nothing_else(tmp_path):
    """twin_overrides sets a twin's CFAR offset (what its own calibration learns); the renderer still
    finds it as the twin; any other field, or a profile without twins, is a one-line error."""
    from isac_cli.campaign.manifest import ManifestError
    from isac_cli.report.macros import profile_twin

    smoke = ROOT / "tests" / "data" / "smoke.yaml"
    data = yaml.safe_load(smoke.read_text())
    data["scene"] = str((smoke.parent / data["scene"]).resolve())
    data["profile_twins"] = ["testbed"]
    data["twin_overrides"] = {"testbed": {"sensing": {"cfar": {"offset_db": 4.25}}}}
    m = tmp_path / "twins.yaml"
    m.write_text(yaml.safe_dump(data))
    c = load_campaign(m)
    base, twin = c.configs["baseline"], c.configs["baseline_testbed"]
    assert twin.sensing.cfar.offset_db == 4.25 and base.sensing.cfar.offset_db != 4.25
    assert base.model_copy(update={"impairments": twin.impairments,
                                   "sensing": base.sensing.model_copy(update={"cfar": twin.sensing.cfar})}) == twin
    configs = {"smoke": {n: v.model_dump(mode="json") for n, v in c.configs.items()}}
    assert profile_twin(configs, "smoke", "baseline", "testbed") == "baseline_testbed"
    # a configuration differing in any other sensing field is not a twin
    configs["smoke"]["baseline_testbed"]["sensing"]["num_doppler_bins"] = 32
    assert profile_twin(configs, "smoke", "baseline", "testbed") is None
    for over, msg in (({"testbed": {"sensing": {"clutter_rank": 2}}}, "twin_overrides.testbed: got 'sensing.clutter_rank'"),
                      ({"cand_cfo": {"sensing": {"cfar": {"offset_db": 1.0}}}}, "twin_overrides.cand_cfo: got 'cand_cfo'")):
        data["twin_overrides"] = over
        m.write_text(yaml.safe_dump(data))
        with pytest.raises(ManifestError, match=msg):
            load_campaign(m)

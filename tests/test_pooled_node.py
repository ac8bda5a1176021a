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

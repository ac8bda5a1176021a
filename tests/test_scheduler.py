"""The pool's job graph: a run waits only for the run that computes its sensing node, a pooled
node for the runs it reads; the bytes are those of one process."""

import hashlib

from conftest import ROOT
from isac_cli.campaign.executor import RunJob, batches, dependency_graph, plan, run_jobs
from isac_cli.campaign.manifest import load_campaign
from isac_cli.campaign.pooled import plan_pooled
from isac_cli.campaign.stages import TIMING_ARTIFACTS, stage_keys

SMOKE = ROOT / "tests" / "data" / "smoke.yaml"
DETECTOR = ROOT / "campaigns" / "detector_pfa.yaml"


def _variants(tmp_path):
    p = tmp_path / "variants.yaml"
    p.write_text(f"extends: {SMOKE}\ncampaign: variants\nseeds: [7, 8]\nconfigurations:\n"
                 "  os: {}\n  ca: {sensing: {cfar: {kind: ca}}}\n  rank0: {sensing: {clutter_rank: 0}}\n"
                 "  twin: {}\n")  # twin: the os run's sensing key again (a follower of a follower's key)
    return load_campaign(p, allow_outside=True)


def _sensing_keys(job):
    return {stage_keys(job.cfg, job.scene, job.seed)["sensing"], *(k for k, _ in job.sensing_siblings)}


def test_the_graph_is_the_batches_with_each_follower_on_its_own_leader(tmp_path):
    camp = _variants(tmp_path)
    jobs = plan(camp, tmp_path / "out")
    graph, deps = dependency_graph(jobs)
    first, rest = batches(jobs)
    free = [j for j, d in zip(graph, deps) if not d]
    assert free == first  # the same leaders, carrying the same siblings
    assert sorted((j.configuration, j.seed) for j, d in zip(graph, deps) if d) == \
        sorted((j.configuration, j.seed) for j in rest)
    for i, (j, d) in enumerate(zip(graph, deps)):
        assert all(k < i for k in d)
        if d:  # exactly one dependency: the free run that computes this run's sensing node
            (k,) = d
            assert not deps[k] and graph[k].seed == j.seed
            assert stage_keys(j.cfg, j.scene, j.seed)["sensing"] in _sensing_keys(graph[k])


def test_a_pooled_node_waits_for_every_run_it_reads(tmp_path):
    camp = load_campaign(DETECTOR)
    runs = plan(camp, tmp_path)[:5]  # a selection: the node waits for the selected ones only
    pooled = plan_pooled(camp, tmp_path)
    graph, deps = dependency_graph(runs + pooled)
    assert graph[len(runs):] == pooled and len(pooled) > 0
    for pj, d in zip(pooled, deps[len(runs):]):
        assert d == {i for i, r in enumerate(runs) if r.run_id in {x.run_id for x in pj.runs}}
    assert frozenset(range(len(runs))) in deps[len(runs):]  # the ideal profile's node reads all five


def _artifacts(run_dir):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(run_dir.glob("*.parquet"))
            if p.stem not in TIMING_ARTIFACTS} | {"run.yaml": (run_dir / "run.yaml").read_bytes()}


def test_the_pool_computes_each_node_once_and_the_bytes_of_one_process(tmp_path):
    camp = _variants(tmp_path)
    counts: dict = {}

    def tally(c):
        for k, v in c.items():
            counts[k] = [a + b for a, b in zip(counts.get(k, [0, 0]), v)]

    results = run_jobs(plan(camp, tmp_path / "pool"), num_jobs=2, on_nodes=tally)
    assert {s for _, s in results} == {"done"} and len(results) == 8
    # three sensing keys per seed computed once (by the os run); ca, rank0 and twin find theirs cached
    assert counts["sensing"] == [6, 6]
    assert {s for _, s in run_jobs(plan(camp, tmp_path / "serial"), num_jobs=1)} == {"done"}
    for j in plan(camp, tmp_path / "pool"):
        other = RunJob(j.campaign, j.configuration, j.seed, j.cfg, j.scene, tmp_path / "serial")
        assert _artifacts(j.run_dir) == _artifacts(other.run_dir)

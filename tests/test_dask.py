"""The Dask executor (extra ``dask``): same bytes as the process pool, killed workers retried."""

import os
import signal
import threading
import time
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from isac_cli.campaign.stages import TIMING_ARTIFACTS
from isac_cli.cli import app
from conftest import ROOT

distributed = pytest.importorskip("distributed")

runner = CliRunner()
SMOKE = ROOT / "tests" / "data" / "smoke.yaml"


def _manifest(tmp_path: Path, **over) -> Path:
    data = yaml.safe_load(SMOKE.read_text())
    data["scene"] = str(ROOT / "scenes" / "flat_los.yaml")
    # two configurations sharing each seed's sensing stage, two seeds
    data.update({"seeds": [7, 8], "configurations": {"a": {}, "b": {"tracker": {"sigma_range_m": 4.0}}}, **over})
    p = tmp_path / "m.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def _artifacts(out: Path) -> dict:
    files = sorted((out / "runs").glob("*/*/seed-*/*.parquet"))
    return {str(f.relative_to(out)): f.read_bytes() for f in files if f.stem not in TIMING_ARTIFACTS}


def _records(out: Path) -> dict:
    return {str(f.relative_to(out)): yaml.safe_load(f.read_text())["artifacts"]
            for f in sorted((out / "runs").glob("*/*/seed-*/run.yaml"))}


def test_local_cluster_gives_the_same_bytes_as_one_process(tmp_path):
    m = _manifest(tmp_path)
    res = runner.invoke(app, ["run", str(m), "--out", str(tmp_path / "one"), "--jobs", "1"])
    assert res.exit_code == 0, res.output
    res = runner.invoke(app, ["run", str(m), "--out", str(tmp_path / "dask"), "--scheduler", "local"])
    assert res.exit_code == 0, res.output
    assert "4 run(s) computed, 0 skipped" in res.stdout
    one, dask = _artifacts(tmp_path / "one"), _artifacts(tmp_path / "dask")
    assert len(one) == 4 * (7 + 5) and one == dask  # 7 stage tables + the 5 outputs of 2 family nodes
    assert _records(tmp_path / "one") == _records(tmp_path / "dask")
    # each seed's sensing stage was computed once and shared by a and b
    assert len(list((tmp_path / "dask" / "cache" / "sensing").glob("*/done"))) == 2


def test_unreachable_scheduler_is_one_line_exit_2(tmp_path):
    import dask

    m = _manifest(tmp_path)
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        res = runner.invoke(app, ["run", str(m), "--out", str(tmp_path / "o"), "--scheduler", "tcp://127.0.0.1:9"])
    assert res.exit_code == 2, res.output
    [line] = [ln for ln in res.output.splitlines() if ln.strip()]
    assert "tcp://127.0.0.1:9" in line and "Traceback" not in res.output
    assert not (tmp_path / "o" / "runs").exists()


def test_a_killed_worker_s_runs_are_rescheduled(tmp_path):
    from isac_cli.campaign import dask_executor
    from isac_cli.campaign.executor import is_complete, plan
    from isac_cli.campaign.manifest import load_campaign

    m = _manifest(tmp_path, num_cpi=20, configurations={"a": {}})  # 2 runs: one per worker
    ref = tmp_path / "one"
    assert runner.invoke(app, ["run", str(m), "--out", str(ref), "--jobs", "1"]).exit_code == 0
    out = tmp_path / "dask"
    jobs = plan(load_campaign(m), out)
    client, cluster = dask_executor.connect("local", 2)
    import dask

    # the local workers run without the statistical profiler (connect's config reaches them)
    assert set(client.run(lambda: dask.config.get("distributed.worker.profile.enabled")).values()) == {False}
    killed = []

    def kill_one_worker():  # as soon as a sensing stage is being computed: a worker busy with a run
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not list((out / "cache" / "truth").glob("*/done")):
            time.sleep(0.02)
        worker, in_flight = next((w, keys) for w, keys in client.processing().items() if keys)
        os.kill(client.run(os.getpid, workers=[worker])[worker], signal.SIGKILL)
        killed.append(in_flight)  # the runs the killed worker was computing

    try:
        t = threading.Thread(target=kill_one_worker)
        t.start()
        results = dask_executor.run_jobs(jobs, force=False, client=client)
        t.join()
    finally:
        client.close()
        cluster.close()
    assert killed and killed[0] and sorted(s for _, s in results) == ["done"] * 2
    assert all(is_complete(j) for j in jobs)
    assert _artifacts(out) == _artifacts(ref)
    assert list(out.rglob("*.tmp")) == []


@pytest.mark.parametrize("num_jobs,num_workers", [(0, 2), (1, 2), (7, 2), (8, 2), (75, 2), (75, 3), (9, 16)])
def test_chunks_cover_each_job_once_in_order_and_shrink_to_single_runs(num_jobs, num_workers):
    from isac_cli.campaign.dask_executor import GUIDED_SHARE, chunks

    jobs = list(range(num_jobs))
    got = chunks(jobs, num_workers)
    assert [j for c in got for j in c] == jobs
    sizes = [len(c) for c in got]
    assert all(a >= b >= 1 for a, b in zip(sizes, sizes[1:]))  # non-increasing, none empty
    div = GUIDED_SHARE * num_workers
    left = num_jobs
    for s in sizes:  # each takes ceil(left / (share * workers)) of what is left
        assert s == -(-left // div)
        left -= s
    if num_jobs >= div:  # the wave ends on single runs, one per worker at least, in fewer tasks than runs
        assert sizes[-num_workers:] == [1] * num_workers and len(got) < num_jobs

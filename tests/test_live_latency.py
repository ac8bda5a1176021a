"""The latency metric family and the CAMPlat* macros it feeds (no timing is measured here)."""

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from isac_cli.campaign.manifest import load_campaign
from isac_cli.plugins import METRIC_FAMILIES, RunData, compute_family

ROOT = Path(__file__).resolve().parents[1]


def _table(transport: str, seed: int) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    rows = []
    for c in range(20):
        rows.append({"cpi": c, "t_s": 0.64 * c, "pair": 0, "stage": "pipe", "ms": 10 + c, "transport": transport})
        if transport in ("e2", "both"):
            rows.append({"cpi": c, "t_s": 0.64 * c, "pair": 0, "stage": "tx", "ms": 2.0 + 0.1 * c, "transport": transport})
        if transport in ("queue", "both"):
            rows.append({"cpi": c, "t_s": 0.64 * c, "pair": 0, "stage": "queue", "ms": 1.0 + rng.random(),
                         "transport": transport})
        rows.append({"cpi": c, "t_s": 0.64 * c, "pair": -1, "stage": "ekf", "ms": 0.5, "transport": transport})
    return pd.DataFrame(rows)


def _run(conf: str, seed: int, cfg) -> RunData:
    t = _table(conf, seed)
    return RunData({"campaign": "latency", "configuration": conf, "seed": seed}, cfg, {"latency": lambda: t})


def test_latency_family_statistics():
    cfg = load_campaign(ROOT / "campaigns" / "latency.yaml").configs["e2"]
    assert "latency" in METRIC_FAMILIES and "latency" in cfg.metrics.families
    m = {r["metric"]: r["value"] for r in compute_family("latency", _run("e2", 1, cfg)).rows}
    ms = 10 + np.arange(20)
    assert m["pipe_mean_ms"] == pytest.approx(ms.mean()) and m["pipe_std_ms"] == pytest.approx(ms.std(ddof=1))
    assert m["pipe_p95_ms"] == pytest.approx(np.percentile(ms, 95)) and m["pipe_max_ms"] == 29 and m["pipe_n"] == 20
    assert m["tx_n"] == 20 and "queue_n" not in m and "queue_over_tx" not in m
    b = {r["metric"]: r["value"] for r in compute_family("latency", _run("both", 2, cfg)).rows}
    # a both-transport run: the queue row, and its own E2 mean as the reference (not the E2 row)
    assert "tx_n" not in b and b["queue_n"] == 20
    assert b["queue_over_tx"] == pytest.approx(np.mean(2.0 + 0.1 * np.arange(20)))


def test_every_camplat_macro_is_rendered(tmp_path):
    from isac_cli.plugins import POOLED_FAMILIES, load_families
    from isac_cli.report.aggregate import tidy_frame
    from isac_cli.report.render import render_all

    load_families()
    cfg = load_campaign(ROOT / "campaigns" / "latency.yaml").configs["e2"]
    runs = [_run(conf, s, cfg) for conf in ("e2", "both") for s in (1001, 1002)]
    frames = [tidy_frame(compute_family(f, r).rows, "latency", r.record["configuration"], r.record["seed"], f)
              for r in runs for f in cfg.metrics.families]
    frames.append(tidy_frame(POOLED_FAMILIES.get("latency").compute(runs).rows, "latency", "_pooled", -1, "latency"))
    written, missing = render_all(pd.concat(frames, ignore_index=True), ROOT / "templates", tmp_path)
    assert not [m for m in missing if m.startswith("CAMPlat")]
    text = (tmp_path / "campaign_numbers.tex").read_text()
    macros = dict(re.findall(r"\\newcommand\{\\(CAMPlat\w+)\}\{([^}]*)\}", text))
    assert len(macros) == 21
    # n is the pooled sample count: 2 runs x 20 CPIs for tx (e2 runs) and queue (both runs), 4 x 20 else
    assert (macros["CAMPlattxN"], macros["CAMPlatqueueN"], macros["CAMPlatpipeN"]) == ("40", "40", "80")
    assert macros["CAMPlatpipeM"] == "29.0" and macros["CAMPlatqRefTx"] == "2.95"
    # the statistics are of the pooled per-CPI samples (the paper's per-CPI distribution), not
    # means of per-run statistics: queue samples differ per run, so the two would disagree
    q = np.concatenate([_table("both", s).query("stage == 'queue'").ms.to_numpy() for s in (1001, 1002)])
    assert macros["CAMPlatqueueP"] == f"{np.percentile(q, 95):.1f}"
    assert macros["CAMPlatqueue"] == f"{q.mean():.1f} $\\pm$ {q.std(ddof=1):.1f}"


def test_a_live_record_keys_its_latency_family_on_the_latency_table(tmp_path):
    """The live writer (the batch executor's functions) keys the latency family on the sha256 of
    the wall-clock latency table and records that hash: the run is complete as recorded, and a
    latency table altered afterwards makes it incomplete, naming the file."""
    from isac_cli.campaign.executor import check_run, execute, plan
    from isac_cli.live.supervisor import _write_record

    camp = load_campaign(ROOT / "campaigns" / "latency.yaml")
    job = plan(camp, tmp_path)[0]
    job = type(job)(job.campaign, job.configuration, job.seed, job.cfg.model_copy(update={"num_cpi": 2}),
                    job.scene, job.out_root)
    camp.configs[job.configuration] = job.cfg
    assert execute(job) == "done"  # the batch stages; the latency family finds no table: no rows
    assert pd.read_parquet(job.run_dir / "metrics.latency.parquet").empty
    _table("e2", 1).to_parquet(job.run_dir / "latency.parquet", index=False)
    _write_record(camp, job.configuration, job.seed, job.run_dir, {"transport": "e2"})
    assert check_run(job) == (True, None)
    rows = pd.read_parquet(job.run_dir / "metrics.latency.parquet").set_index("metric").value
    assert rows["pipe_n"] == 20 and rows["pipe_max_ms"] == 29
    _table("e2", 2).assign(ms=lambda t: t.ms + 1).to_parquet(job.run_dir / "latency.parquet", index=False)
    complete, problem = check_run(job)
    assert not complete and "latency.parquet: missing or altered" in problem


def test_an_incomplete_live_run_is_recorded_as_such_and_never_taken_as_complete(tmp_path):
    """A live run that did not track every CPI the gNB sent says why in run.yaml; `isac run`
    sees it as incomplete (and recomputes it), aggregate refuses it."""
    from isac_cli.campaign.executor import check_run, execute, plan
    from isac_cli.campaign.store import IntegrityError
    from isac_cli.live.supervisor import _write_record
    from isac_cli.report.aggregate import tidy

    camp = load_campaign(ROOT / "campaigns" / "latency.yaml")
    job = plan(camp, tmp_path)[0]
    job = type(job)(job.campaign, job.configuration, job.seed, job.cfg.model_copy(update={"num_cpi": 2}),
                    job.scene, job.out_root)
    camp.configs[job.configuration] = job.cfg
    assert execute(job) == "done"
    _table("e2", 1).to_parquet(job.run_dir / "latency.parquet", index=False)
    _write_record(camp, job.configuration, job.seed, job.run_dir, {"incomplete": "1 of the 2 CPIs the gNB sent were tracked"})
    complete, problem = check_run(job)
    assert not complete and "an incomplete live run (1 of the 2 CPIs the gNB sent were tracked)" in problem
    with pytest.raises(IntegrityError, match="an incomplete live run"):
        tidy(tmp_path)
    assert execute(job) == "done" and check_run(job) == (True, None)  # recomputed, as a batch run

"""Metric family ``latency``: per-stage wall-clock statistics of a live run (``latency.parquet``).

Stages (paper Appendix End-to-End Latency; CLOCK_MONOTONIC of one host, per CPI and pair):

* ``pipe`` (2): the gNB's sensing pipeline of the report (CFO, deflation, range-Doppler map,
  CFAR, NMS, AoA), from the RIC INDICATION / queue header; the channel emulation is not in it;
* ``tx`` (3, E2): gNB-side timestamp (pipeline returned) -> xApp has the decoded report:
  SM-SENS encoding, E2SM-SENS header, E2AP encoding, framing and TCP to the RIC, the RIC's
  decode, routing and forwarding, TCP to the xApp, E2AP and SM-SENS decoding;
* ``queue`` (3, direct path): the same timestamp -> decoded report via the gNB's direct
  loopback socket (SM-SENS encoding, framing, TCP, decoding; no E2AP, no RIC hop);
* ``ekf`` (4): the xApp's tracker step of the CPI plus the track-store write.

Per run, for each stage it measured: ``<stage>_{mean,std,p95,p99,max}_ms`` and ``<stage>_n``.
As in the paper's table, the E2 row comes from runs with the queue off and the queue row from
both-transport runs: a ``both`` run reports ``queue_*`` and, as ``queue_over_tx``, its own E2
mean [ms] (the same detections via E2 -- the paper's ``\\CAMPlatqRefTx``), not ``tx_*``.
"""

from __future__ import annotations

from ...metrics.stats import latency_stats
from ...plugins import FamilyResult, RunData, metric_family, pooled_family

STAGES = ("pipe", "tx", "queue", "ekf")


@metric_family("latency", reads=("latency",))
def latency_family(run: RunData) -> FamilyResult:
    """Per-stage latency of a live run: mean, sd, p95, p99, max [ms] and n over its CPIs."""
    return _latency_rows(run.table("latency"))


@pooled_family("latency")
def latency_pooled(runs: list[RunData]) -> FamilyResult:
    """The same statistics over the pooled per-CPI samples of every run of the campaign (what
    the paper's latency table reports: the per-CPI distribution, not the run-to-run one). A
    ``both`` run's E2 samples go to ``queue_over_tx`` only, as per run."""
    import pandas as pd

    tables = []
    for r in runs:
        if r.has("latency"):
            lat = r.table("latency")
            both = "both" in set(lat.transport)
            tables.append(lat.assign(_both=both))
    if not tables:
        return FamilyResult()
    lat = pd.concat(tables, ignore_index=True)
    res = FamilyResult()
    for stage in STAGES:
        sel = (lat.stage == stage) & ~(lat._both if stage == "tx" else False)
        x = lat.ms[sel].to_numpy(float)
        if len(x):
            st = latency_stats(x)
            res.add({f"{stage}_{k}_ms": st[k] for k in ("mean", "std", "p95", "p99", "max")} | {f"{stage}_n": st["n"]})
    tx_both = lat.ms[(lat.stage == "tx") & lat._both].to_numpy(float)
    if len(tx_both):
        res.add({"queue_over_tx": latency_stats(tx_both)["mean"]})
    return res


def _latency_rows(lat) -> FamilyResult:
    res = FamilyResult()
    transports = set(lat.transport) if len(lat) else set()
    both = "both" in transports
    for stage in STAGES:
        x = lat.ms[lat.stage == stage].to_numpy(float)
        if not len(x) or (stage == "tx" and both):
            continue
        s = latency_stats(x)
        res.add({f"{stage}_{k}_ms": s[k] for k in ("mean", "std", "p95", "p99", "max")} | {f"{stage}_n": s["n"]})
    tx = lat.ms[lat.stage == "tx"].to_numpy(float)
    if both and len(tx):
        res.add({"queue_over_tx": latency_stats(tx)["mean"]})
    return res

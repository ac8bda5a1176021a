# End-to-end latency (paper Appendix End-to-End Latency, Table e2e_latency_agg: \CAMPlat*).
# Produced by `isac live` (real processes on loopback sockets), not `isac run`; `make live` runs
#   isac live campaigns/latency.yaml --parallel 4
#   (each configuration with the transport it is named for; four runs at a time, each in its own
#   quarter of the CPI period)
# Each run writes latency.parquet (stages pipe / tx / queue / ekf per CPI) beside the batch
# artifacts; the metric family `latency` (isac_cli/live/metrics.py) summarises it.
campaign: latency
extends: load.yaml
description: >-
  The flat-LOS transit's first 32 CPIs (20.5 s of radio time) through gNB -> E2 -> RIC -> xApp,
  paced at radio time (one CPI per 640 ms), two seeds; E2 only, and E2 plus the direct queue.
seeds: [1001, 1002]
num_cpi: 32
notes:
  short: >-
    Short on purpose (it runs in real time inside `make all`): 32 CPIs x 2 seeds x 4
    configurations (two per profile) = 128 per-CPI samples per stage and profile, in about 1 min
    with four runs at a time (3 min one by one).
  transport: >-
    The configurations are identical; their names are the transport each is run with (isac live
    refuses another). e2: the queue is off (the paper's E2 row, one-for-one delivery); both: the
    same detections via E2 and via the queue, carrying one gNB-side timestamp (the queue row and
    \CAMPlatqRefTx).
  loaded: >-
    The paper's E2 row is a loaded-link measurement (10 Mbit/s uplink flow on the same carrier), so
    both configurations run load.yaml's loaded arm: waveform fidelity, pinned output gain, the
    scheduler's full-band PUSCH around the SRS symbol. profile_twins adds e2_testbed / both_testbed
    (the testbed impairment profile; `make live` runs all four), and each profile pools on its own
    (CAMPlat reads _pooled under ideal, _pooled_testbed under testbed).
  host: >-
    Every stage is wall clock on the host that runs it, all processes on one machine (two cores
    here), from CLOCK_MONOTONIC; the numbers are this machine's, not a deployment's.
metrics: {families: [measurement, tracking, latency]}
profile_twins: [testbed]
configurations:
  e2: {channel: {uplink: {offered_rate_mbps: 10.0}}}
  both: {channel: {uplink: {offered_rate_mbps: 10.0}}}

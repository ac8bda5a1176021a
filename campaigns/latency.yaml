# End-to-end latency (paper Appendix End-to-End Latency, Table e2e_latency_agg: \CAMPlat*).
# Produced by `isac live` (real processes on loopback sockets), not `isac run`; `make live` runs
#   isac live campaigns/latency.yaml -c e2 --transport e2
#   isac live campaigns/latency.yaml -c both --transport both
# Each run writes latency.parquet (stages pipe / tx / queue / ekf per CPI) beside the batch
# artifacts; the metric family `latency` (isac_cli/live/metrics.py) summarises it.
campaign: latency
extends: flat_los.yaml
description: >-
  The flat-LOS transit's first 32 CPIs (20.5 s of radio time) through gNB -> E2 -> RIC -> xApp,
  paced at radio time (one CPI per 640 ms), two seeds; E2 only, and E2 plus the direct queue.
seeds: [1001, 1002]
num_cpi: 32
notes:
  short: >-
    Short on purpose (it runs in real time inside `make all`): 32 CPIs x 2 seeds x 2
    configurations = 128 per-CPI samples per stage in about 90 s of wall clock.
  transport: >-
    The configurations are identical; their names are the transport each is run with (isac live
    refuses another). e2: the queue is off (the paper's E2 row, one-for-one delivery); both: the
    same detections via E2 and via the queue, carrying one gNB-side timestamp (the queue row and
    \CAMPlatqRefTx).
  loaded: >-
    The paper's E2 row is a loaded-link measurement (10 Mbit/s uplink flow on the same carrier).
    This campaign runs the idle link; a loaded configuration is a channel-stage override once the
    uplink-load model is part of the configuration layer.
  host: >-
    Every stage is wall clock on the host that runs it, all processes on one machine (two cores
    here), from CLOCK_MONOTONIC; the numbers are this machine's, not a deployment's.
metrics: {families: [measurement, tracking, latency]}
configurations:
  e2: {}
  both: {}

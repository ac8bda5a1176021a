"""The latency family: per-stage latency of the live plane over every CPI of every live run
(campaigns/latency.yaml, run by ``isac live``; paper App. End-to-End Latency)."""

from ...plugins import Family

FAMILY = Family("latency", __name__, metrics={"latency": "metrics"}, pooled={"latency": "metrics"},
                modules=("macros", "claims"), doc=__doc__)

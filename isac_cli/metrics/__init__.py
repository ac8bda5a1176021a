"""Metrics of one run (paper Sec. Metric definitions, Filter Consistency, Track fragmentation)."""

from .multitarget import gospa, ospa
from .stats import chi2_verdict, latency_stats, wilson_interval

__all__ = ["chi2_verdict", "gospa", "latency_stats", "ospa", "wilson_interval"]

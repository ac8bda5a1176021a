"""Claim of the live plane (paper App. End-to-End Latency)."""

from __future__ import annotations


from ...plugins import claim
from ...report.claims import value
from ...report.render import Selector

THRESHOLDS = {
    "e2_cpi_fraction_max": 0.01,  # "E2 transport < 1 % of the CPI"
}
T = THRESHOLDS


@claim("e2", "E2 transport < 1 % of the CPI (App. End-to-End Latency)",
       f"mean E2 transport latency < {T['e2_cpi_fraction_max']:.0%} of T_CPI", ("CAMPlat", "CAMPflat"), order=130)
def _e2(L: Selector, F: Selector):
    tx = value(L.stat("tx_mean_ms"))
    t_cpi_ms = 1e3 * float(F.config("srs.period_s")) * float(F.config("srs.num_occasions"))
    return tx < T["e2_cpi_fraction_max"] * t_cpi_ms, f"E2 transport {tx:.2f} ms of a {t_cpi_ms:.0f} ms CPI"

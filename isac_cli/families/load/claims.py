"""Claim of the loaded link (paper App. Sensing on a Loaded Link)."""

from __future__ import annotations


from ...plugins import claim
from ...report.claims import value
from ...report.render import Selector

THRESHOLDS = {
    "load_coverage_max_pts": 2.0,  # "changes neither coverage ..."
    "load_rmse_rel_max": 0.10,  # "... nor pinned-gain accuracy" (range, azimuth RMSE)
}
T = THRESHOLDS


@claim("load", "Load changes neither coverage nor pinned-gain accuracy (App. Sensing on a Loaded Link)",
       f"|coverage(load) - coverage(idle)| <= {T['load_coverage_max_pts']:g} points and range / azimuth RMSE within "
       f"{T['load_rmse_rel_max']:.0%}", ("CAMPidle", "CAMPload"), order=90)
def _load(I: Selector, L: Selector):
    ci, cl = value(I.stat("coverage_pct")), value(L.stat("coverage_pct"))
    rel = [abs(value(L.stat(m)) / value(I.stat(m)) - 1) for m in ("range_rmse_m", "azimuth_rmse_deg")]
    ok = abs(cl - ci) <= T["load_coverage_max_pts"] and max(rel) <= T["load_rmse_rel_max"]
    return ok, f"coverage {ci:.1f} -> {cl:.1f} %, RMSE change {100 * max(rel):.1f} %"

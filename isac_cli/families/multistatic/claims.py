"""Claim of the altitude appendices (paper Apps. Elevation sensing with a planar array, Multistatic
geometry): a vertical aperture or a second UE pins the altitude."""

from __future__ import annotations


from ...plugins import claim
from ...report.claims import value
from ...report.render import Selector

THRESHOLDS = {
    "altitude_pin_ratio_max": 0.5,  # height RMSE of 2-UE / UPA at most half the 1-UE ULA's
}
T = THRESHOLDS


@claim("altitude", "Vertical aperture and second UE pin altitude (Secs. UPA, Multistatic)",
       f"height RMSE of the ULA + 2 UEs and of the UPA + 1 UE each <= {T['altitude_pin_ratio_max']:g}x the "
       "ULA + 1 UE's", ("MSa", "MSb", "MSc"), order=120)
def _altitude(A: Selector, B: Selector, C: Selector):
    a, b, c = (value(S.stat("height_rmse_m")) for S in (A, B, C))
    r = T["altitude_pin_ratio_max"]
    return b <= r * a and c <= r * a, f"height RMSE ULA/1 UE {a:.1f} m, ULA/2 UE {b:.1f} m, UPA/1 UE {c:.1f} m"

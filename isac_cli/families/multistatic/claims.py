"""Claim of the altitude appendices (paper Apps. Elevation sensing with a planar array, Multistatic
geometry): a vertical aperture or a second UE pins the altitude."""

from __future__ import annotations

import numpy as np

from ...plugins import claim
from ...report.claims import value
from ...report.render import MISSING, Selector

THRESHOLDS = {
    "altitude_pin_ratio_max": 0.5,  # height RMSE of 2-UE / UPA at most half the 1-UE ULA's
}
T = THRESHOLDS


@claim("altitude", "Vertical aperture and second UE pin altitude (Secs. UPA, Multistatic)",
       f"height RMSE of the ULA + 2 UEs and of the UPA + 1 UE each <= {T['altitude_pin_ratio_max']:g}x the "
       "ULA + 1 UE's (the paper's configuration: one 200 m gate, the full report; the two fixes of the ULA + 2 UE "
       "cell are shown beside it, not scored)", ("MSa", "MSb", "MSc"), optional=("MSbPairGate", "MSbStrongest"),
       order=120)
def _altitude(A: Selector, B: Selector, C: Selector, gate: Selector, strongest: Selector):
    a, b, c = (value(S.stat("height_rmse_m")) for S in (A, B, C))
    r = T["altitude_pin_ratio_max"]
    fixes = []
    for name, S in (("a gate per pair", gate), ("strongest per pair", strongest)):
        h, fa = S.stat("height_rmse_m"), S.stat("final_altitude_m")
        if h is not MISSING and fa is not MISSING and np.isfinite(h.mean):
            fixes.append(f"{name} {h.mean:.1f} m (final altitude sd {fa.std:.1f} m)")
    fb = B.stat("final_altitude_m")
    spread = f" (final altitude sd {fb.std:.1f} m)" if fb is not MISSING else ""
    text = f"height RMSE ULA/1 UE {a:.1f} m, ULA/2 UE {b:.1f} m{spread}, UPA/1 UE {c:.1f} m"
    return b <= r * a and c <= r * a, text + (f"; ULA/2 UE with {', '.join(fixes)}" if fixes else "")

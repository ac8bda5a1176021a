"""Claim of the altitude appendices (paper Apps. Elevation sensing with a planar array, Multistatic
geometry): a vertical aperture or a second UE pins the altitude.

What is scored is the cross-seed spread (sample sd) of the final altitude, as the text states it:
"the spread, not the RMSE, is what distinguishes an observable state, because an unobservable
height wanders with the noise draw" (upa_elevation.tex l.53-54; multistatic.tex l.136-141, "The
claim this section supports is not the RMSE but the cross-seed spread of the final altitude").
The height RMSE is shown beside it: the text expects the planar array to improve it "by roughly
a third" only (upa_elevation.tex l.48), which a rule on the RMSE at half would score as a failure.
"""

from __future__ import annotations

import numpy as np

from ...plugins import claim
from ...report.claims import NotRun, value
from ...report.render import MISSING, Selector

THRESHOLDS = {
    "altitude_pin_ratio_max": 0.5,  # final-altitude sd of 2-UE / UPA at most half the 1-UE ULA's
}
T = THRESHOLDS


def _spread_m(S: Selector) -> float:
    """Cross-seed sample sd of the final altitude [m]; NotRun without two seeds to spread."""
    st = S.stat("final_altitude_m")
    value(st)  # NotRun when missing
    if st.n < 2 or not np.isfinite(st.std):
        raise NotRun
    return st.std


@claim("altitude", "Vertical aperture and second UE pin altitude (Secs. UPA, Multistatic)",
       f"cross-seed sd of the final altitude of the ULA + 2 UEs and of the UPA + 1 UE each <= "
       f"{T['altitude_pin_ratio_max']:g}x the ULA + 1 UE's (the text's observability signal, not the RMSE; the "
       "paper's configuration: one 200 m gate, the full report; the two fixes of the ULA + 2 UE cell are shown "
       "beside it, not scored)", ("MSa", "MSb", "MSc"), optional=("MSbPairGate", "MSbStrongest"), order=120)
def _altitude(A: Selector, B: Selector, C: Selector, gate: Selector, strongest: Selector):
    a, b, c = (_spread_m(S) for S in (A, B, C))
    ha, hb, hc = (value(S.stat("height_rmse_m")) for S in (A, B, C))
    r = T["altitude_pin_ratio_max"]
    fixes = []
    for name, S in (("a gate per pair", gate), ("strongest per pair", strongest)):
        h, fa = S.stat("height_rmse_m"), S.stat("final_altitude_m")
        if h is not MISSING and fa is not MISSING and np.isfinite(h.mean):
            fixes.append(f"{name} sd {fa.std:.1f} m (height RMSE {h.mean:.1f} m)")
    text = (f"final altitude sd ULA/1 UE {a:.1f} m, ULA/2 UE {b:.1f} m, UPA/1 UE {c:.1f} m (height RMSE "
            f"{ha:.1f} / {hb:.1f} / {hc:.1f} m)")
    return b <= r * a and c <= r * a, text + (f"; ULA/2 UE with {', '.join(fixes)}" if fixes else "")

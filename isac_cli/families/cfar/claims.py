"""Claim of the CFAR comparison (paper App. Comparison of CFAR estimators)."""

from __future__ import annotations

import numpy as np

from ...plugins import claim
from ...report.claims import value
from ...report.render import Selector

LEVELS = (("em4", 1e-4), ("em3", 1e-3), ("em2", 1e-2))  # nominal P_FA, the text's own level first
MIN_FALSE_ALARMS = 10  # a realized rate is scored only on this many false alarms per estimator


@claim("os_cfar", "OS holds the nominal P_FA best (App. Comparison of CFAR estimators)",
       "OS's realized/nominal P_FA ratio is strictly the closest of CA / OS / GO to 1 (in log), at the "
       f"smallest nominal of 1e-4 / 1e-3 / 1e-2 where each estimator counts >= {MIN_FALSE_ALARMS} false alarms "
       "(a level with fewer is a tie of near-zeros, not a measurement)",
       ("CAMPcfarAbsCA", "CAMPcfarAbsOS", "CAMPcfarAbsGO"), order=100)
def _os_cfar(CA: Selector, OS: Selector, GO: Selector):
    sel = {"CA": CA, "OS": OS, "GO": GO}
    cells = value(OS.total("cells"))
    counts = {}
    for key, nominal in LEVELS:
        fa = {k: value(S.total(f"fa_nominal_{key}")) for k, S in sel.items()}
        counts[key] = fa
        if min(fa.values()) < MIN_FALSE_ALARMS:
            continue
        r = {k: value(S.pooled(f"pfa_ratio_nominal_{key}", "cells")[0]) for k, S in sel.items()}
        dist = {k: abs(np.log10(v)) for k, v in r.items()}
        best = min(dist.values())
        tie = sum(d == best for d in dist.values()) > 1
        text = (f"at nominal {nominal:g}: " + ", ".join(f"{k} {r[k]:.3g}x ({fa[k]:.0f} FA)" for k in sel)
                + f" over {cells:.3g} cells each" + ("; a tie" if tie else ""))
        return dist["OS"] == best and not tie, text
    shown = "; ".join(f"{n:g}: " + "/".join(f"{v:.0f}" for v in counts[k].values()) for k, n in LEVELS)
    return False, f"no nominal level with >= {MIN_FALSE_ALARMS} false alarms for each of CA/OS/GO ({shown})"

"""Claim of the CFAR comparison (paper App. Comparison of CFAR estimators)."""

from __future__ import annotations

import numpy as np

from ...plugins import claim
from ...report.claims import value
from ...report.render import Selector


@claim("os_cfar", "OS holds the nominal P_FA best (App. Comparison of CFAR estimators)",
       "OS's realized/nominal P_FA ratio at 1e-4 is strictly the closest of CA / OS / GO to 1 (in log; a tie, "
       "e.g. no false alarm at all, does not hold)", ("CAMPcfarAbsCA", "CAMPcfarAbsOS", "CAMPcfarAbsGO"), order=100)
def _os_cfar(CA: Selector, OS: Selector, GO: Selector):
    r = {k: value(S.pooled("pfa_ratio_nominal_em4", "cells")[0]) for k, S in (("CA", CA), ("OS", OS), ("GO", GO))}
    dist = {k: abs(np.log10(max(v, 1e-12))) for k, v in r.items()}
    best = min(dist.values())
    tie = sum(d == best for d in dist.values()) > 1
    cells = value(OS.total("cells"))
    text = ", ".join(f"{k} {v:.2g}x" for k, v in r.items()) + f" ({cells:.3g} cells each)" + ("; a tie" if tie else "")
    return dist["OS"] == best and not tie, text

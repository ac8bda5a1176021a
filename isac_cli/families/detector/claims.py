"""Claims of the detector characterization (paper App. Detector characterization, Comparison of
CFAR estimators; Sec. Clutter-Subspace Deflation)."""

from __future__ import annotations

import numpy as np

from ...plugins import claim
from ...report.claims import value
from ...report.render import MISSING, Selector

THRESHOLDS = {
    "kc2_loss_min_db": 10.0,  # "removes the target": the echo cell loses >= 10 dB at K_c = 2
    "pd_monotone_tol": 0.02,  # P_D non-decreasing in RCS up to this
    "speed_pd_spread_max": 0.10,  # "flat in speed": max - min P_D over the speeds
}
T = THRESHOLDS


@claim("kc2", "K_c >= 2 removes the target (Sec. Clutter-Subspace Deflation; App. Detector characterization)",
       f"echo-cell SNR at K_c = 2 at least {T['kc2_loss_min_db']:g} dB below K_c = 1 (+0 dBsm operating point)",
       ("CAMPpdOp", "CAMPpdRankTwo"), optional=("CAMPpdRankZero",), order=40)
def _kc2(one: Selector, two: Selector, zero: Selector):
    s1, s2 = value(one.stat("cell_snr_db")), value(two.stat("cell_snr_db"))
    s0 = zero.stat("cell_snr_db")
    s0 = f"{s0.mean:.1f} / " if s0 is not MISSING and np.isfinite(s0.mean) else ""
    return s1 - s2 >= T["kc2_loss_min_db"], f"K_c = 0/1/2: {s0}{s1:.1f} / {s2:.1f} dB (paper 32 / 17 / 15)"


@claim("pd_rcs_speed", "P_D monotone in RCS and flat in speed (App. Detector characterization)",
       f"P_D non-decreasing over -20..+20 dBsm (tolerance {T['pd_monotone_tol']:g}) and max - min P_D over the "
       f"crossing speeds <= {T['speed_pd_spread_max']:g}",
       ("CAMPpdM20", "CAMPpdM10", "CAMPpdOp", "CAMPpdP10", "CAMPpdP20", "CAMPspdA", "CAMPspdB", "CAMPspdC", "CAMPspdD"), order=110)
def _pd(*sel: Selector):
    pd_ = [value(S.pooled("pd", "observable_cpi")[0]) for S in sel]
    rcs, spd = pd_[:5], pd_[5:]
    mono = all(b >= a - T["pd_monotone_tol"] for a, b in zip(rcs, rcs[1:]))
    spread = max(spd) - min(spd)
    return mono and spread <= T["speed_pd_spread_max"], \
        f"P_D vs RCS {' '.join(f'{p:.2f}' for p in rcs)}; vs speed {' '.join(f'{p:.2f}' for p in spd)}"

"""OSPA and GOSPA between a set of estimates and a set of truths at one time.

OSPA (Schuhmacher et al. 2008), for ``m <= n``:
``((1/n) (min_pi sum_i d_c(x_i, y_pi(i))^p + c^p (n - m)))^(1/p)``, ``d_c = min(d, c)``.
GOSPA with alpha = 2 (Rahmathullah et al. 2017):
``(min over assignments sum_assigned d^p + c^p/2 (#missed + #false))^(1/p)``, assigned pairs
restricted to ``d < c``; returned with its localisation / missed / false decomposition (each a
term of the p-th power sum).
"""

from __future__ import annotations

import numpy as np


def _dist(est: np.ndarray, truth: np.ndarray) -> np.ndarray:
    est, truth = np.atleast_2d(est), np.atleast_2d(truth)
    return np.linalg.norm(est[:, None, :] - truth[None, :, :], axis=-1)


def ospa(est: np.ndarray, truth: np.ndarray, c: float = 20.0, p: float = 2.0) -> float:
    """OSPA distance [m]; est [m, d], truth [n, d]."""
    m, n = len(est), len(truth)
    if m == 0 and n == 0:
        return 0.0
    if m == 0 or n == 0:
        return float(c)
    d = np.minimum(_dist(est, truth), c) ** p
    from scipy.optimize import linear_sum_assignment  # lazy: keeps `isac validate` start-up light

    r, k = linear_sum_assignment(d)
    big = max(m, n)
    return float(((d[r, k].sum() + c**p * abs(m - n)) / big) ** (1 / p))


def gospa(est: np.ndarray, truth: np.ndarray, c: float = 20.0, p: float = 2.0) -> dict[str, float]:
    """GOSPA (alpha = 2): ``distance`` and the p-th-power terms ``localisation``, ``missed``, ``false``."""
    m, n = len(est), len(truth)
    out = {"localisation": 0.0, "missed": 0.0, "false": 0.0}
    if m and n:
        d = _dist(est, truth)
        from scipy.optimize import linear_sum_assignment

        r, k = linear_sum_assignment(np.minimum(d, c) ** p)
        ok = d[r, k] < c
        out["localisation"] = float(np.sum(d[r, k][ok] ** p))
        n_assigned = int(ok.sum())
    else:
        n_assigned = 0
    out["missed"] = c**p / 2 * (n - n_assigned)
    out["false"] = c**p / 2 * (m - n_assigned)
    out["distance"] = float((out["localisation"] + out["missed"] + out["false"]) ** (1 / p))
    return out


def gospa_per_cpi(truth_xy: dict, est_xy: dict, cpis, c: float = 20.0, p: float = 2.0):
    """``(truth [n, d], estimates [m, d], gospa dict)`` of every CPI in ``cpis`` with a truth or an
    estimate; truth_xy, est_xy : ``{cpi: positions}`` (a CPI missing from one has none there)."""
    none = np.zeros((0, 2))
    for k in cpis:
        tt, ee = truth_xy.get(k, none), est_xy.get(k, none)
        if len(tt) or len(ee):
            yield tt, ee, gospa(ee, tt, c, p)

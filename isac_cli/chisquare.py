"""Chi-square quantile and distribution function through ``scipy.special``.

``scipy.stats.chi2`` evaluates ``ppf(q; k) = 2 P^-1(k / 2, q)`` (``gammaincinv``, the inverse of
the regularised lower incomplete gamma function) and ``cdf(x; k) = chdtr(k, x)``; calling the two
special functions directly gives the same values (tests/test_kalman.py) without importing
``scipy.stats``, ~0.3 CPU-s of a run process's start-up (its import builds every distribution and
parses their docstrings). Used by the tracker's gates and the NIS / NEES verdicts.
"""

from __future__ import annotations

import numpy as np
from scipy import special


def chi2_ppf(q, dof):
    """Quantile(s) ``q`` in [0, 1] of chi-square with ``dof`` > 0 degrees of freedom (float or array)."""
    out = 2 * special.gammaincinv(np.divide(dof, 2), q)
    return float(out) if np.ndim(out) == 0 else out


def chi2_cdf(x, dof):
    """``P(X <= x)`` for X chi-square with ``dof`` > 0 degrees of freedom (float or array)."""
    out = special.chdtr(dof, x)
    return float(out) if np.ndim(out) == 0 else out

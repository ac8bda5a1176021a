"""Statistical helpers: Wilson intervals, chi-square consistency verdicts, latency summaries."""

from __future__ import annotations

import numpy as np


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a proportion ``k/n`` (scipy's binomtest)."""
    from scipy.stats import binomtest  # lazy: scipy.stats costs ~0.25 s to import

    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


def chi2_mean_verdict(mean: float, n: float, dof: int, confidence: float = 0.95) -> tuple[str, tuple[float, float]]:
    """Verdict on the mean of ``n`` independent chi2(dof) samples: the mean lies in
    ``chi2_{a/2, 1-a/2}(n dof) / n`` when consistent; below: "conservative", above:
    "over-confident". The one verdict rule of the project (metrics and render-tex)."""
    if not n or not np.isfinite(mean):
        return "undetermined", (float("nan"), float("nan"))
    from ..chisquare import chi2_ppf

    a = 1 - confidence
    lo, hi = chi2_ppf(np.array([a / 2, 1 - a / 2]), n * dof) / n
    verdict = "conservative" if mean < lo else ("over-confident" if mean > hi else "consistent")
    return verdict, (float(lo), float(hi))


def chi2_verdict(values: np.ndarray, dof: int, confidence: float = 0.95) -> tuple[float, str, tuple[float, float]]:
    """Mean of NIS/NEES samples and its verdict against the chi-square bounds of the mean.

    The mean of ``n`` independent chi2(dof) samples lies in ``chi2_{a/2, 1-a/2}(n dof) / n``;
    below: "conservative", inside: "consistent", above: "over-confident".
    """
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    n = len(v)
    if n == 0:
        return float("nan"), "undetermined", (float("nan"), float("nan"))
    m = float(v.mean())
    verdict, bounds = chi2_mean_verdict(m, n, dof, confidence)
    return m, verdict, bounds


def latency_stats(ms: np.ndarray) -> dict[str, float]:
    """mean, sample std, p95, p99, max and n of per-CPI latencies [ms]."""
    x = np.asarray(ms, float)
    x = x[np.isfinite(x)]
    return {"mean": float(x.mean()), "std": float(x.std(ddof=1)) if len(x) > 1 else 0.0,
            "p95": float(np.percentile(x, 95)), "p99": float(np.percentile(x, 99)), "max": float(x.max()),
            "n": float(len(x))}

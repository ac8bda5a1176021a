"""Exact CFAR false-alarm probabilities for non-coherently combined cells (paper Appendix
"Detector characterization", Sec. CFAR Detection).

The closed forms of :mod:`isac_cli.phy.cfar` assume single-look exponential cells. The map the
detector sees is the non-coherent sum over ``L`` receive ports (paper eq. nc_combine) of
complex-Gaussian noise, so a noise-only cell is ``Gamma(L)`` (``chi^2`` with ``2L`` degrees
of freedom, scaled), not exponential. For ``N`` i.i.d. ``Gamma(L)`` training cells and an
independent ``Gamma(L)`` test cell ``Y``:

* OS-CFAR (k-th smallest ``X_(k)``):
  ``P_FA(alpha) = E[ Q(L, alpha X_(k)) ] = int_0^1 Q(L, alpha F^{-1}(u)) Beta(u; k, N-k+1) du``,
  with ``Q`` the regularised upper incomplete gamma function and ``F`` the ``Gamma(L)`` CDF
  (``U = F(X_(k))`` is the k-th uniform order statistic). For ``L = 1`` this is Rohling's
  product ``prod_{i<k} (N-i)/(N-i+alpha)``.
* CA-CFAR (mean of the ring, ``S = sum X_i ~ Gamma(N L)``, threshold ``alpha S / N``):
  ``P_FA(alpha) = sum_{j<L} C(NL+j-1, j) t^j (1+t)^{-(NL+j)}``, ``t = alpha / N``
  (``E_S[Q(L, tS)]`` term by term); for ``L = 1`` it is ``(1 + alpha/N)^{-N}``.

Both are scale invariant (the cell power scale cancels). They assume independent cells; the
zero-padded range IDFT and the Doppler window correlate neighbouring cells, which the
measured rate includes and these formulas do not.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.special import gammaincc, gammaincinv, gammaln
from scipy.stats import beta as beta_dist


def pfa_os_gamma(alpha: float, n: int, k: int, looks: int) -> float:
    """Exact OS-CFAR false-alarm probability on i.i.d. ``Gamma(looks)`` cells.

    Parameters
    ----------
    alpha : threshold multiplier on the k-th smallest training cell
    n : number of training cells N_ref; k : 1-based order of the statistic
    looks : L, the number of non-coherently summed exponential looks (receive ports)

    Returns
    -------
    float
        ``P(Y > alpha X_(k))`` (module docstring), integrated over the Beta(k, N-k+1)
        distribution of ``F(X_(k))`` with adaptive quadrature.
    """
    if not (1 <= k <= n) or looks < 1 or alpha <= 0:
        raise ValueError(f"need 1 <= k <= n, looks >= 1, alpha > 0; got n={n}, k={k}, looks={looks}, alpha={alpha}")
    a, b = k, n - k + 1
    # the Beta(k, N-k+1) mass outside [lo, hi] is 2e-15: negligible against any P_FA of interest
    lo, hi = beta_dist.ppf([1e-15, 1 - 1e-15], a, b)
    mode = (a - 1) / (a + b - 2) if a + b > 2 else 0.5

    def integrand(u):
        return gammaincc(looks, alpha * gammaincinv(looks, u)) * beta_dist.pdf(u, a, b)

    val, _ = quad(integrand, lo, hi, points=[mode], limit=400, epsabs=0.0, epsrel=1e-10)
    return float(val)


def alpha_os_gamma(pfa: float, n: int, k: int, looks: int) -> float:
    """OS-CFAR multiplier attaining ``pfa`` on i.i.d. ``Gamma(looks)`` cells (inverse of
    :func:`pfa_os_gamma`, by Brent's method on ``log P_FA``)."""
    f = lambda a: np.log(max(pfa_os_gamma(a, n, k, looks), 1e-300)) - np.log(pfa)
    return float(brentq(f, 1e-6, 1e6, xtol=1e-12, rtol=1e-10))


def pfa_ca_gamma(alpha: float, n: int, looks: int) -> float:
    """Exact CA-CFAR false-alarm probability on i.i.d. ``Gamma(looks)`` cells, threshold
    ``alpha mean(ring)`` (module docstring; log-domain sum)."""
    t = alpha / n
    m = n * looks
    j = np.arange(looks)
    logc = gammaln(m + j) - gammaln(j + 1) - gammaln(m)
    return float(np.sum(np.exp(logc + j * np.log(t) - (m + j) * np.log1p(t))))


def alpha_ca_gamma(pfa: float, n: int, looks: int) -> float:
    """CA-CFAR multiplier attaining ``pfa`` on i.i.d. ``Gamma(looks)`` cells."""
    f = lambda a: np.log(max(pfa_ca_gamma(a, n, looks), 1e-300)) - np.log(pfa)
    return float(brentq(f, 1e-9, 1e9, xtol=1e-12, rtol=1e-12))


def monte_carlo_pfa_os(alpha: float, n: int, k: int, looks: int, trials: int, rng: np.random.Generator) -> float:
    """Monte Carlo of OS-CFAR on synthetic ``Gamma(looks)`` noise: the fraction of ``trials``
    independent (test cell, N-cell ring) draws with ``Y > alpha X_(k)`` (the reference the
    tests compare :func:`pfa_os_gamma` against)."""
    hits = 0
    block = max(1, min(trials, 2_000_000 // (n + 1)))
    done = 0
    while done < trials:
        m = min(block, trials - done)
        ring = rng.gamma(looks, size=(m, n))
        y = rng.gamma(looks, size=m)
        xk = np.partition(ring, k - 1, axis=1)[:, k - 1]
        hits += int(np.count_nonzero(y > alpha * xk))
        done += m
    return hits / trials

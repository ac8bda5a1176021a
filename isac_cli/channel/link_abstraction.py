"""PUSCH link abstraction: per-RE SINR -> transport-block error probability, no decoder.

Model (named, with its sources)
-------------------------------
* **Mutual-information effective SINR mapping (MIESM)**: each RE's SINR is mapped to the
  bit-interleaved coded-modulation (BICM) mutual information of its constellation, averaged
  over the transport block's REs (K. Brueninghaus, D. Astely, T. Salzer, S. Visuri,
  A. Alexiou, S. Karger, G.-A. Seraji, "Link performance models for system level simulations
  of broadband radio access systems", IEEE PIMRC 2005). The BICM information per coded bit of
  Gray-labelled square QAM is that of its two PAM dimensions (G. Caire, G. Taricco,
  E. Biglieri, "Bit-interleaved coded modulation", IEEE Trans. Inf. Theory 44(3), 1998),
  computed here by Gauss-Hermite quadrature with the exact log-likelihood ratios of the
  TS 38.211 clause 5.1 constellations (:func:`isac_cli.channel.uplink.qam_map`).
* **AWGN block-error model**: the finite-blocklength normal approximation
  (Y. Polyanskiy, H. V. Poor, S. Verdu, "Channel coding rate in the finite blocklength
  regime", IEEE Trans. Inf. Theory 56(5), 2010): a code of ``k`` information bits over ``n``
  uses of a channel with capacity ``C`` and dispersion ``V`` fails with probability
  ``eps = Q((n C - k + log2(n) / 2) / sqrt(n V))``. For BICM, ``C`` and ``V`` are the mean and
  variance of the per-coded-bit information density ``1 - log2(1 + exp(-s L))`` (``L`` the bit's
  LLR, ``s`` its sign), averaged over the REs (``n C`` and ``n V`` add over independent uses).
* **Code blocks** (TS 38.212): TB CRC of 24 bits above 3824 bits, else 16 (clause 6.2.1); LDPC
  base graph 2 if ``A <= 292``, or ``A <= 3824`` and ``R <= 0.67``, or ``R <= 0.25``, else 1
  (clause 6.2.2); segmentation into ``C`` blocks of ``K_cb = 8448`` (BG1) / 3840 (BG2) with a
  24-bit CRC each (clause 5.2.2); each block gets ``G / C`` of the ``G = N_RE Q_m`` coded bits
  (clause 6.2.5, equal split). The TB fails if any block fails.

What this is: the error rate of the best code of that length and rate on that channel - an
optimistic bound on an LDPC decoder (real NR LDPC decoders sit a fraction of a dB to ~1 dB
to the right at these lengths). No calibration offset is applied.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.special import ndtr

from .uplink import pam_labels

SNR_GRID_DB = np.arange(-20.0, 50.0001, 0.1)  # table grid of Es/N0 per RE [dB]
_GH_NODES = 64


@lru_cache(maxsize=8)
def bicm_table(qm: int) -> tuple[np.ndarray, np.ndarray]:
    """``(I, V)`` on :data:`SNR_GRID_DB`: mean and variance [bit, bit^2] of the BICM information
    density per coded bit of the ``2^qm``-QAM of TS 38.211 clause 5.1 at Es/N0 (unit Es)."""
    levels, bits = pam_labels(qm)  # one dimension: [T], [T, m]
    m = bits.shape[1]
    x, w = np.polynomial.hermite.hermgauss(_GH_NODES)
    w = w / math.sqrt(math.pi)
    ln2 = math.log(2.0)
    one = bits.astype(bool)  # [I, m]
    sign = np.where(one, -1.0, 1.0)  # +1 where the transmitted bit is 0
    snr = 10 ** (SNR_GRID_DB / 10)
    sig2 = 1 / (2 * snr)  # per-dimension noise variance N0 / 2 [S]
    # y = a_t + n: log-likelihood of level i is -(y - a_i)^2 / (2 sig2); work with
    # d_ti = a_t - a_i and n = sqrt(2 sig2) x_j:  -(d_ti + n)^2 / (2 sig2) = -(d^2 / 2sig2) - sqrt(2/sig2) d x - x^2
    d = levels[:, None] - levels[None, :]  # [T, I]
    e1 = np.zeros((m, len(SNR_GRID_DB)))  # per bit position: E[i] and E[i^2] over levels and noise
    e2 = np.zeros((m, len(SNR_GRID_DB)))
    for t in range(len(levels)):
        ll = (-(d[t][None, None, :] ** 2) / (2 * sig2[:, None, None])
              - np.sqrt(2 / sig2)[:, None, None] * d[t][None, None, :] * x[None, :, None])  # [S, J, I]
        ll -= ll.max(axis=-1, keepdims=True)
        p = np.exp(ll)
        for b in range(m):
            llr = (np.log(np.maximum(p[..., ~one[:, b]].sum(-1), 1e-300))
                   - np.log(np.maximum(p[..., one[:, b]].sum(-1), 1e-300)))  # [S, J]
            dens = 1.0 - np.logaddexp(0.0, -sign[t, b] * llr) / ln2
            e1[b] += dens @ w
            e2[b] += (dens**2) @ w
    e1 /= len(levels)
    e2 /= len(levels)
    mean = e1.mean(axis=0)
    var = (e2 - e1**2).mean(axis=0)  # n V adds the per-position variances of independent coded bits
    mean = np.clip(mean, 0.0, 1.0)
    var = np.maximum(var, 0.0)
    mean.setflags(write=False)
    var.setflags(write=False)
    return mean, var


def bicm_information(qm: int, snr_db: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and variance of the information density per coded bit at ``snr_db`` (interpolated)."""
    mi, v = bicm_table(qm)
    s = np.clip(snr_db, SNR_GRID_DB[0], SNR_GRID_DB[-1])
    return np.interp(s, SNR_GRID_DB, mi), np.interp(s, SNR_GRID_DB, v)


def effective_sinr_db(qm: int, mean_information: float) -> float:
    """MIESM effective SINR [dB]: the AWGN SINR whose BICM information equals the RE average."""
    mi, _ = bicm_table(qm)
    return float(np.interp(mean_information, mi, SNR_GRID_DB))


def code_blocks(tbs: int, rate: float) -> tuple[int, int]:
    """``(C, K')``: code blocks and bits per block (incl. CRCs) of a TB, TS 38.212 6.2.1-6.2.3."""
    crc = 24 if tbs > 3824 else 16
    bg2 = tbs <= 292 or (tbs <= 3824 and rate <= 0.67) or rate <= 0.25
    k_cb = 3840 if bg2 else 8448
    b = tbs + crc
    if b <= k_cb:
        return 1, b
    c = math.ceil(b / (k_cb - 24))
    return c, (b + 24 * c) // c


def code_blocks_array(tbs: np.ndarray, rate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`code_blocks` element-wise over arrays (same rules, vectorised)."""
    tbs = np.asarray(tbs, np.int64)
    rate = np.broadcast_to(np.asarray(rate, float), tbs.shape)
    b = tbs + np.where(tbs > 3824, 24, 16)
    bg2 = (tbs <= 292) | ((tbs <= 3824) & (rate <= 0.67)) | (rate <= 0.25)
    k_cb = np.where(bg2, 3840, 8448)
    c = np.where(b <= k_cb, 1, -(-b // (k_cb - 24)))
    k = np.where(c == 1, b, (b + 24 * c) // np.maximum(c, 1))
    return c, k


def block_error_rate(mean_information, mean_dispersion, n_coded_bits, n_blocks, block_bits) -> np.ndarray:
    """TB error probability from the normal approximation per code block (module docstring).

    Broadcasting arrays: mean information and dispersion per coded bit, coded bits of the TB
    ``G = N_RE Q_m``, code blocks ``C`` and bits per block ``K'`` (:func:`code_blocks_array`).
    Each block gets ``E = G / C`` coded bits; ``BLER = 1 - (1 - eps)^C``.
    """
    mi = np.asarray(mean_information, float)
    v = np.asarray(mean_dispersion, float)
    c = np.asarray(n_blocks, float)
    e = np.asarray(n_coded_bits, float) / np.maximum(c, 1)
    k = np.asarray(block_bits, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = (e * mi - k + 0.5 * np.log2(np.maximum(e, 1.0))) / np.sqrt(np.maximum(e * v, 1e-30))
    eps = ndtr(-z)
    bler = -np.expm1(c * np.log1p(-np.minimum(eps, 1 - 1e-16)))
    return np.where((e > 0) & (k > 0), np.clip(bler, 0.0, 1.0), 1.0)

"""UL-SRS emulation (TS 38.211 clause 6.4.1.4) at two fidelity levels.

``estimate`` synthesises the gNB's least-squares channel estimates directly on the comb tones;
``waveform`` generates the SRS resource elements, OFDM-modulates them with a cyclic prefix,
adds thermal noise in the time domain, passes an output stage (AGC or pinned gain, int16
quantisation) and demodulates and LS-estimates them. Both return
``H : complex64 array [rx, tx, occasion, tone]`` in channel-gain units (dimensionless).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ..constants import SC_PER_PRB
from ..phy.cfar import BACKEND_ENV


def _largest_prime_below(n: int) -> int:
    for m in range(n - 1, 1, -1):
        if all(m % d for d in range(2, int(m**0.5) + 1)):
            return m
    raise ValueError(n)


def zadoff_chu_base(m_zc: int, u: int, v: int = 0) -> np.ndarray:
    """Base sequence ``r_bar_{u,v}(n)``, TS 38.211 clause 5.2.2.1 (``M_ZC >= 36``).

    ``x_q(m) = exp(-j pi q m (m + 1) / N_ZC)``, ``q = floor(q_bar + 1/2) + v (-1)^floor(2 q_bar)``,
    ``q_bar = N_ZC (u + 1) / 31``, N_ZC the largest prime below M_ZC, ``r_bar(n) = x_q(n mod N_ZC)``.
    """
    if m_zc < 36:
        raise ValueError(f"M_ZC={m_zc}: sequences shorter than 36 use the tabulated ones, not supported")
    if not 0 <= u <= 29 or v not in (0, 1):
        raise ValueError(f"group u={u} must be in 0..29 and v={v} in {{0, 1}}")
    n_zc = _largest_prime_below(m_zc)
    q_bar = n_zc * (u + 1) / 31.0
    q = int(np.floor(q_bar + 0.5)) + v * (-1) ** int(np.floor(2 * q_bar))
    m = np.arange(m_zc) % n_zc
    return np.exp(-1j * np.pi * q * m * (m + 1) / n_zc)


def srs_sequence(num_tones: int, u: int, cyclic_shift: int, comb: int = 2, v: int = 0) -> np.ndarray:
    """SRS sequence ``r^(alpha)(n) = exp(j alpha n) r_bar(n)``, ``alpha = 2 pi n_cs / n_cs_max``.

    TS 38.211 clause 6.4.1.4.2: ``n_cs_max`` is 8 for comb-2 and 12 for comb-4.
    """
    n_cs_max = {2: 8, 4: 12, 8: 6}[comb]
    if not 0 <= cyclic_shift < n_cs_max:
        raise ValueError(f"cyclic shift {cyclic_shift} outside 0..{n_cs_max - 1} for comb-{comb}")
    alpha = 2 * np.pi * cyclic_shift / n_cs_max
    return np.exp(1j * alpha * np.arange(num_tones)) * zadoff_chu_base(num_tones, u, v)


def srs_subcarriers(num_tones: int, comb: int, comb_offset: int, num_prb: int) -> np.ndarray:
    """Carrier subcarrier indices (0 .. 12 num_prb - 1) of the SRS tones, band centred."""
    span_prb = num_tones * comb // SC_PER_PRB
    start_prb = (num_prb - span_prb) // 2
    if span_prb > num_prb or not 0 <= comb_offset < comb:
        raise ValueError(f"{num_tones} comb-{comb} tones (offset {comb_offset}) do not fit {num_prb} PRB")
    return start_prb * SC_PER_PRB + comb_offset + comb * np.arange(num_tones)


def tone_offsets_hz(subcarriers: np.ndarray, scs_hz: float, num_prb: int) -> np.ndarray:
    """Baseband frequency of each subcarrier relative to the carrier centre [Hz]."""
    return (subcarriers - num_prb * SC_PER_PRB // 2) * scs_hz


def channel_on_tones(delay_s: np.ndarray, gain: np.ndarray, carrier_hz: float, tone_hz: np.ndarray,
                     ref_delay_s: float, dtype=np.complex128) -> np.ndarray:
    """Frequency response of a sum of taps on the tones.

    ``H[..., k] = sum_p g_p exp(-j 2 pi (f_c tau_p + f_k (tau_p - tau_ref)))``: the carrier term
    gives per-element phases and Doppler through the per-occasion delays; delay is measured
    from the uplink timing reference ``tau_ref`` (the direct path).

    delay_s, gain : arrays [path, ...]; returns complex [..., tone].

    On a uniform tone grid ``f_k = f_0 + k df`` (every SRS comb) the tone phasor splits
    exactly as ``exp(-j 2 pi t f_0) exp(-j 2 pi t df n_b a) exp(-j 2 pi t df b)`` with
    ``k = n_b a + b``, ``n_b = ceil(sqrt(K))``: 2 sqrt(K) exponentials per path instead of K,
    and the sum over paths is a batched matrix product. The result agrees with the direct
    form to rounding (relative ~1e-14, the precision of the phase arguments themselves).

    ``dtype`` is the result's: the per-path phasors are computed in double precision either
    way and rounded to it before the sum (``complex64``: the SRS channel, relative ~1e-7).
    """
    carrier_phase = np.exp(-2j * np.pi * np.mod(carrier_hz * delay_s, 1.0))
    g = gain * carrier_phase
    tau = delay_s - ref_delay_s
    tone_hz = np.asarray(tone_hz, float)
    num_tones = tone_hz.shape[-1]
    step = tone_hz[1] - tone_hz[0] if tone_hz.ndim == 1 and num_tones >= 16 else 0.0
    if not step or not np.all(np.diff(tone_hz) == step):
        ph = np.exp(-2j * np.pi * tau[..., None] * tone_hz)
        return np.einsum("p...,p...k->...k", g.astype(dtype, copy=False), ph.astype(dtype, copy=False))
    nb = int(np.ceil(np.sqrt(num_tones)))
    na = -(-num_tones // nb)
    g0 = g * np.exp(-2j * np.pi * tau * tone_hz[0])
    coarse = np.exp(-2j * np.pi * tau[..., None] * (step * nb * np.arange(na)))  # [path, ..., a]
    fine = np.exp(-2j * np.pi * tau[..., None] * (step * np.arange(nb)))  # [path, ..., b]
    coarse *= g0[..., None]
    h = np.einsum("p...a,p...b->...ab", coarse.astype(dtype, copy=False), fine.astype(dtype, copy=False))
    return h.reshape(*h.shape[:-2], na * nb)[..., :num_tones]


@dataclass(frozen=True)
class OutputStage:
    """Output stage before the wire's fixed-point I/Q format (paper Sec. Sionna RT Channel
    Emulation: "applies a headroom-safe automatic gain, and quantizes to the wire's
    fixed-point (16-bit) in-phase/quadrature (IQ) format"; Appendix Sensing on a Loaded Link:
    "that gain is capped by a running estimate of the signal peak").

    kind: "none" (no quantisation), "agc" (gain placing the running peak ``headroom_db`` below
    full scale: ``g_l = FS 10^(-headroom/20) / max_{l' <= l} peak_l'``, so it never clips),
    "pinned" (fixed ``gain_db`` in LSB per sqrt(mW)). ``bits``: word length, full scale
    ``FS = 2^(bits-1) - 1`` (32767 at 16 bits); quantisation rounds to the nearest LSB and
    clips to ``[-FS - 1, FS]``.
    """

    kind: str = "agc"
    headroom_db: float = 12.0
    gain_db: float = 0.0
    bits: int = 16

    @property
    def full_scale(self) -> float:
        return float(2 ** (self.bits - 1) - 1)


@dataclass
class OutputResult:
    """What :func:`output_stage_detail` returns.

    y : rescaled quantised signal (same units as the input); gain : linear gain per occasion
    [LSB per sqrt(mW)]; clipped : components beyond full scale; quant_noise_mw : mean
    ``|Q(g x) / g - x|^2`` per sample (rounding and clipping error, input units);
    peak : per-occasion peak of the generated samples (input units).
    """

    y: np.ndarray
    gain: np.ndarray
    clipped: int
    quant_noise_mw: float
    peak: np.ndarray

    @property
    def gain_db(self) -> float:
        return float(20 * np.log10(np.mean(self.gain))) if self.gain.size else 0.0


def output_stage_detail(x: np.ndarray, stage: OutputStage, other_peak: np.ndarray | None = None,
                        backend: str = "auto") -> OutputResult:
    """Gain and fixed-point quantisation of ``x : complex [rx, occasion, sample]`` (sqrt(mW)).

    The running peak is taken per occasion in time order, so the gain at an occasion never
    depends on later occasions. ``other_peak [occasion]`` is the peak of samples the AGC sees in
    the occasion's stretch of the uplink stream but that are not generated here (the PUSCH
    symbols, :func:`isac_cli.channel.uplink.gaussian_peak`); it enters the running peak.
    ``backend``: ``auto`` (the compiled pass of the ``fast`` extra when numba loads, unless
    ``$ISAC_CFAR_BACKEND`` is ``numpy``) or ``numpy``; both give the same bits.
    """
    if backend not in ("auto", "numpy"):
        raise ValueError(f"output stage backend {backend!r}: expected auto or numpy")
    # one pass per step over the interleaved (re, im) float view: max(|re|, |im|) is the max of
    # |v| over both components, and both components are scaled, rounded and clipped alike
    xf = np.ascontiguousarray(x, complex).view(np.float64)  # [rx, occ, 2 sample]
    mag = np.abs(xf)
    peak = np.max(mag, axis=(0, 2))  # [occ]
    n_occ = x.shape[1]
    if stage.kind == "none":
        return OutputResult(x, np.zeros(0), 0, 0.0, peak)
    if stage.kind == "agc":
        seen = peak if other_peak is None else np.maximum(peak, other_peak)
        running = np.maximum.accumulate(seen)
        g = stage.full_scale * 10 ** (-stage.headroom_db / 20) / running  # [occ]
    elif stage.kind == "pinned":
        g = np.full(n_occ, 10 ** (stage.gain_db / 20))
    else:
        raise ValueError(f"unknown output stage {stage.kind!r}")
    lim = stage.full_scale
    kernel = _quantise_kernel() if backend == "auto" else None
    if kernel is not None:  # one compiled pass, the same bits (isac_cli.channel.output_kernels)
        yq, er, ei = np.empty_like(xf), np.empty(x.shape), np.empty(x.shape)
        clipped = int(kernel(xf, np.ascontiguousarray(g, np.float64), float(lim), yq, er, ei))
    else:
        gb = g[None, :, None]
        xs = np.multiply(xf, gb)  # [LSB]
        yq = np.rint(xs)
        np.abs(yq, out=mag)  # |y| > FS: above FS or below -FS (the word's -FS - 1 counts as clipped)
        clipped = int(np.count_nonzero(mag > lim))
        np.clip(yq, -lim - 1, lim, out=yq)
        np.subtract(xs, yq, out=xs)  # minus the rounding + clipping error [LSB]
        er, ei = np.ascontiguousarray(xs[..., 0::2]), np.ascontiguousarray(xs[..., 1::2])
        np.divide(yq, gb, out=yq)
    # per occasion [LSB^2], the in-phase sum plus the quadrature sum, each over a contiguous
    # component array (einsum's summation order depends on the strides)
    err = np.einsum("ros,ros->o", er, er) + np.einsum("ros,ros->o", ei, ei)
    q = float(np.sum(err / g**2) / x.size)
    return OutputResult(yq.view(complex), g, clipped, q, peak)


_KERNEL: list = []


def _quantise_kernel():
    """The compiled quantiser of the ``fast`` extra, or None (numpy) when numba does not load or
    ``$ISAC_CFAR_BACKEND`` is ``numpy`` (the compiled kernels go together: a run too small for
    numba to pay for its load, :func:`isac_cli.campaign.executor.cfar_backend_for`, loads none)."""
    if os.environ.get(BACKEND_ENV) == "numpy":
        return None
    if not _KERNEL:
        try:
            from .output_kernels import quantise
        except Exception:  # numba missing or broken: the numpy path gives the same bits
            quantise = None
        _KERNEL.append(quantise)
    return _KERNEL[0]


def output_stage(x: np.ndarray, stage: OutputStage) -> tuple[np.ndarray, float, int]:
    """Apply gain, quantise and return the rescaled signal, gain [dB] and clip count
    (:func:`output_stage_detail` without unseen samples)."""
    if stage.kind == "none":
        return x, 0.0, 0
    r = output_stage_detail(x, stage)
    return r.y, r.gain_db, r.clipped


@dataclass(frozen=True)
class SrsGrid:
    """One UE's SRS as the gNB's front end delivers it at waveform level: the demodulated
    resource grid and where that UE's symbols sit in it. The estimation (comb least squares) is
    the receiver's: :func:`isac_cli.phy.preprocess.srs_estimate`.

    grid : complex [rx, occasion, subcarrier], shared by the UEs of the CPI
    bins : int [tone], the grid indices of the UE's SRS tones
    reference : complex [tone], the transmitted SRS symbols, amplitude included
    """

    grid: np.ndarray
    bins: np.ndarray
    reference: np.ndarray


def ofdm_symbols(grid: np.ndarray, cp_len: int) -> np.ndarray:
    """OFDM symbols with cyclic prefix of ``grid : complex [..., fft_size]`` (orthonormal IFFT):
    complex [..., cp_len + fft_size] (TS 38.211 §5.3.1)."""
    fft_size = grid.shape[-1]
    x = np.empty((*grid.shape[:-1], cp_len + fft_size), complex)
    x[..., cp_len:] = np.fft.ifft(grid, axis=-1, norm="ortho")
    x[..., :cp_len] = x[..., fft_size:]
    return x


def add_thermal_noise(x: np.ndarray, rng: np.random.Generator, noise_var_mw: float) -> np.ndarray:
    """``x + sqrt(noise_var_mw / 2) (a + j b)`` in place, ``a`` then ``b`` standard normal draws of
    ``x``'s shape: complex Gaussian noise of variance ``noise_var_mw`` per sample [mW]. Added per
    component, so the sums are those of the complex expression, bit for bit. Returns ``x``."""
    s = np.sqrt(noise_var_mw / 2)
    a = rng.standard_normal(x.shape)
    a *= s
    x.real += a
    rng.standard_normal(x.shape, out=a)
    a *= s
    x.imag += a
    return x


@dataclass(frozen=True)
class SrsSamples:
    """The uplink samples of the UEs' SRS up to the gNB's output stage (RE mapping, OFDM with CP,
    thermal noise): what every output stage of one channel receives.

    x : complex [rx, occasion, cp_len + fft_size] [sqrt(mW)]
    bins : per UE, int [tone], the grid indices of its SRS tones
    references : per UE, complex [tone], the transmitted SRS symbols, amplitude included
    """

    x: np.ndarray
    bins: list
    references: list
    cp_len: int


def waveform_samples(h_true: list[np.ndarray], seqs: list[np.ndarray], subcarriers: list[np.ndarray],
                     tone_power_mw: float, noise_sc_mw: float, rng: np.random.Generator | None, *,
                     fft_size: int, cp_len: int, num_prb: int) -> SrsSamples:
    """RE mapping, OFDM with CP (TS 38.211 §5.3.1) and thermal noise of the UEs' SRS.

    h_true : per UE, complex [rx, occasion, tone] (single SRS port per UE)
    seqs, subcarriers : per UE, SRS sequence and carrier subcarrier indices [tone]
    tone_power_mw : transmitted power per SRS tone [mW]; noise_sc_mw : thermal noise per
    subcarrier [mW]. With ortho FFTs the per-sample noise variance equals ``noise_sc_mw``.
    fft_size, cp_len, num_prb : OFDM numerology (:class:`isac_cli.config.Numerology`)
    """
    n_rx, n_occ, _ = h_true[0].shape
    centre = num_prb * SC_PER_PRB // 2
    grid = np.zeros((n_rx, n_occ, fft_size), complex)
    bins = []
    amp = np.sqrt(tone_power_mw)
    used = np.zeros(fft_size, bool)  # the subcarriers a UE's SRS already occupies
    for h, s, sc in zip(h_true, seqs, subcarriers):
        b = (sc - centre) % fft_size
        if np.any(used[b]):
            raise ValueError("two UEs share SRS resource elements; use distinct comb offsets")
        used[b] = True
        grid[..., b] = h * (amp * s)
        bins.append(b)
    x = ofdm_symbols(grid, cp_len)
    if rng is not None and noise_sc_mw > 0:
        add_thermal_noise(x, rng, noise_sc_mw)
    return SrsSamples(x, bins, [amp * s for s in seqs], cp_len)


def demodulate(samples: SrsSamples, stage: OutputStage, other_peak: np.ndarray | None = None
               ) -> tuple[list[SrsGrid], OutputResult]:
    """The output stage (:func:`output_stage_detail`), then OFDM demodulation: one
    :class:`SrsGrid` per UE (one grid shared by all) and the stage's :class:`OutputResult`.
    ``samples`` is read, never written (several output stages may demodulate one channel)."""
    res = output_stage_detail(samples.x, stage, other_peak)
    yf = np.fft.fft(res.y[..., samples.cp_len:], axis=-1, norm="ortho")
    return [SrsGrid(yf, b, ref) for b, ref in zip(samples.bins, samples.references)], res


def waveform_grid(h_true: list[np.ndarray], seqs: list[np.ndarray], subcarriers: list[np.ndarray],
                  tone_power_mw: float, noise_sc_mw: float, rng: np.random.Generator | None,
                  stage: OutputStage, *, fft_size: int, cp_len: int, num_prb: int,
                  other_peak: np.ndarray | None = None) -> tuple[list[SrsGrid], OutputResult]:
    """Waveform-level SRS up to the received grid: :func:`waveform_samples` (RE mapping, OFDM
    with CP, noise), then :func:`demodulate` (output stage, OFDM demodulation).

    other_peak : per-occasion peak of the ungenerated samples the AGC sees (PUSCH symbols)
    Returns one :class:`SrsGrid` per UE (one grid shared by all) and the output stage's
    :class:`OutputResult`.
    """
    samples = waveform_samples(h_true, seqs, subcarriers, tone_power_mw, noise_sc_mw, rng,
                               fft_size=fft_size, cp_len=cp_len, num_prb=num_prb)
    return demodulate(samples, stage, other_peak)

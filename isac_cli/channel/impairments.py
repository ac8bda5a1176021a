"""Receiver impairment mechanisms of the SRS channel estimates (DESIGN.md, "Impairment profiles").

Each mechanism is a physical perturbation of the per-occasion estimate
``H[rx, tx, l, k]`` (occasion ``l`` at time ``t_l``, tone ``k`` at baseband frequency ``f_k``
from the carrier centre), applied by :meth:`isac_cli.channel.emulator.ChannelEmulator.cpi`
to the noise-free channel before the thermal noise, so it reaches both fidelity levels.
All draws come from ``rng_for(seed, "channel", <stream><pair>, cpi)``: a CPI's impairment
does not depend on how many CPIs were simulated before it.

Mechanisms (:class:`~isac_cli.config.ImpairmentConfig` fields; all zero in the ``ideal`` profile):

Timing (tone-dependent phase). The gNB measures every delay from its uplink timing
reference; an error ``delta_l`` of that reference at occasion ``l`` multiplies the estimate by

.. math:: H[l, k] \\leftarrow H[l, k]\\, e^{+j 2 \\pi f_k \\delta_l},

i.e. every excess range reads ``c delta_l`` short. It is common to all paths and all receive
chains of a pair, and is the sum of

* ``timing_offset_s`` -- the constant reference error (applied in the emulator's reference
  delay, ``ChannelEmulator._make_pair``);
* ``timing_cpi_sigma_s`` -- a per-CPI reference error ``N(0, sigma_cpi^2)``, held over the CPI
  (the reference is re-acquired once per CPI): a range error common to the CPI;
* ``sampling_clock_offset_ppm`` -- a sampling-clock offset ``epsilon``: the reference drifts
  by ``epsilon (t_l - t_mid)`` within the CPI (re-acquired at each CPI so the CPI mean is zero);
* ``timing_jitter_sigma_s`` -- white per-occasion jitter ``N(0, sigma_j^2)``.

Because the phase depends on the tone, a varying ``delta_l`` makes the static return
non-rank-1 across the CPI: with ``w_k = |a_k|^2`` the static tone powers, a rank-1 deflation
leaves the fraction (small-angle, :func:`jitter_residual_fraction`)

.. math:: \\rho = (2\\pi)^2\\, \\overline{(\\delta - \\bar\\delta)^2}\\, \\mathrm{Var}_w(f),
   \\qquad \\mathrm{Var}_w(f) = \\frac{\\sum_k w_k f_k^2}{\\sum_k w_k}
   - \\Big(\\frac{\\sum_k w_k f_k}{\\sum_k w_k}\\Big)^2 ,

and a linear drift gives a second singular value (:func:`drift_singular_value_ratio`)

.. math:: \\frac{s_2}{s_1} = 2\\pi\\, \\epsilon\\, T_{\\mathrm{SRS}}
   \\sqrt{\\frac{N^2 - 1}{12}}\\, \\sqrt{\\mathrm{Var}_w(f)} .

Carrier phase (tone-independent, common to all paths and chains, so the static return stays
rank-1 and only the moving echo is smeared in Doppler):

* ``phase_noise_sigma_deg`` -- white common phase error per occasion ``psi_l ~ N(0, sigma^2)``;
  the coherent peak of any return keeps the fraction ``exp(-sigma^2)`` of its power;
* ``cfo_jitter_sigma_hz`` -- a residual CFO redrawn per occasion ``nu_l ~ N(0, sigma_nu^2)``
  and held for one SRS period: the phase is the random walk
  ``phi_l = 2 pi T_SRS sum_{m < l} nu_m``.

Receive chains (static for the run, one draw per run seed): ``rx_gain_sigma_db`` and
``rx_phase_sigma_deg`` -- each gNB chain ``p`` has gain ``g_p = 10^{G_p/20} e^{j theta_p}``,
``G_p ~ N(0, sigma_G^2)`` [dB], ``theta_p ~ N(0, sigma_theta^2)``; the explicit list
``rx_phase_offsets_deg`` multiplies on top. Per-port deflation is blind to it; the bearing is
not (:func:`ula_bearing_with_phase_ramp`).

Static-return level (candidate ``cand_capture`` only, issue 23): ``static_return_loss_db``
attenuates the direct and ground taps of the estimate (``ChannelEmulator._make_pair``). With
``H = s a^H + e b^H`` (static and echo slow-time vectors ``s``, ``e``, tone responses ``a``,
``b``), the rank-1 deflation vector is the dominant eigenvector of ``H H^H`` on span{s, e}; it
takes a share of the echo only when ``|b| / |a|`` approaches 1 (:func:`rank1_echo_retained`).

Echo speckle (candidate ``cand_speckle`` only, issue 23): the paper's target is a ray-traced
diffuse sphere whose echo coefficients are re-solved at every simulation step; a coherent sum of
a few hundred Monte-Carlo diffuse rays per element pair is speckle that decorrelates between
solves 2 cm apart (one SRS period at 2 m/s). ``echo_diffuse_fraction`` ``f`` models it as a gain
per occasion, receive and transmit element (:func:`echo_speckle`)

.. math:: s = \\sqrt{1 - f} + \\sqrt{f}\\, w, \\qquad w \\sim \\mathcal{CN}(0, 1)\\ \\text{i.i.d.},

which keeps the echo's mean power (``E|s|^2 = 1``) and leaves ``1 - f`` of it coherent: the
diffuse share spreads over every Doppler bin at the echo's range and decorrelates the array.
With ``echo_speckle_period: cpi`` (candidate ``cand_speckle_cpi``, the echo re-solved once per CPI)
one draw per element holds over the CPI: the echo stays a slow-time tone (its Doppler and
echo-cell SNR kept) and only the array is decorrelated, a bearing error independent of geometry.

Whole-CPI loss: ``cpi_drop_probability`` (``ChannelEmulator.dropped``) loses a CPI before
sensing. None of the mechanisms above removes a CPI by itself; a CPI whose echo falls below
the clutter residual is lost in the detector, which is measured, not imposed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import ImpairmentConfig, rng_for
from ..constants import SPEED_OF_LIGHT

#: stream names of :func:`~isac_cli.config.rng_for` (stage "channel"); the pair index is appended
STREAMS = ("timing_cpi", "timing_jitter", "phase_noise", "cfo_jitter")
#: the echo speckle's stream: ``speckle<pair>_<target>`` (one per pair and target)
SPECKLE_STREAM = "speckle"


def echo_speckle(fraction: float, seed: int, pair: int, target: int, cpi: int, shape: tuple,
                 period: str = "occasion") -> np.ndarray:
    """Speckle gains ``sqrt(1 - f) + sqrt(f) w`` [shape], ``w`` i.i.d. CN(0, 1) drawn from
    ``rng_for(seed, "channel", "speckle<pair>_<target>", cpi)``; ``shape`` is the echo gain's
    ``[occasion, rx, tx]``. Mean power 1: the echo's RCS is unchanged on average.

    ``period``: ``"occasion"`` draws ``w`` per occasion and element; ``"cpi"`` draws it per
    element once and holds it over the CPI's occasions (shape ``[1, rx, tx]``, broadcast)."""
    rng = rng_for(seed, "channel", f"{SPECKLE_STREAM}{pair}_{target}", cpi)
    if period == "cpi":
        shape = (1, *shape[1:])
    elif period != "occasion":
        raise ValueError(f"echo speckle period {period!r}: expected 'occasion' or 'cpi'")
    w = rng.standard_normal((*shape, 2))
    return np.sqrt(1.0 - fraction) + np.sqrt(fraction / 2.0) * (w[..., 0] + 1j * w[..., 1])


@dataclass(frozen=True)
class OccasionState:
    """Per-occasion receiver state of one pair in one CPI.

    Attributes
    ----------
    timing_error_s : float [occasion]
        Error of the uplink timing reference beyond the constant ``timing_offset_s`` [s]:
        per-CPI error + clock drift + jitter. Positive: excess ranges read short.
    phase_rad : float [occasion]
        Common carrier phase [rad] (phase noise + residual-CFO random walk).
    """

    timing_error_s: np.ndarray
    phase_rad: np.ndarray

    @property
    def excess_range_shift_m(self) -> np.ndarray:
        """Shift of every reported excess range per occasion, ``-c delta_l`` [m]."""
        return excess_range_shift_m(self.timing_error_s)


def timing_active(imp: ImpairmentConfig) -> bool:
    return bool(imp.timing_cpi_sigma_s or imp.timing_jitter_sigma_s or imp.sampling_clock_offset_ppm)


def phase_active(imp: ImpairmentConfig) -> bool:
    return bool(imp.phase_noise_sigma_deg or imp.cfo_jitter_sigma_hz)


def chains_active(imp: ImpairmentConfig) -> bool:
    return bool(imp.rx_gain_sigma_db or imp.rx_phase_sigma_deg)


def active(imp: ImpairmentConfig) -> bool:
    """Whether any per-occasion or per-chain mechanism of this module is switched on."""
    return timing_active(imp) or phase_active(imp) or chains_active(imp)


def timing_error_s(imp: ImpairmentConfig, seed: int, pair: int, cpi: int, occasion_t_s: np.ndarray) -> np.ndarray:
    """Timing-reference error per occasion of one CPI [s], beyond ``timing_offset_s``.

    .. math:: \\delta_l = \\tau_c + \\epsilon\\,(t_l - \\bar t) + j_l,\\qquad
       \\tau_c \\sim N(0, \\sigma_{cpi}^2),\\; j_l \\sim N(0, \\sigma_j^2)

    with ``epsilon = sampling_clock_offset_ppm * 1e-6`` and ``t_bar`` the mean occasion time.

    Parameters
    ----------
    imp : the impairment configuration
    seed, pair, cpi : run seed, bistatic pair (UE) index and CPI index of the draws
    occasion_t_s : float [occasion], SRS occasion times of the CPI [s]
    """
    t = np.asarray(occasion_t_s, float)
    d = np.zeros(t.shape)
    if imp.timing_cpi_sigma_s:
        d += imp.timing_cpi_sigma_s * rng_for(seed, "channel", f"timing_cpi{pair}", cpi).standard_normal()
    if imp.sampling_clock_offset_ppm:
        d += imp.sampling_clock_offset_ppm * 1e-6 * (t - t.mean())
    if imp.timing_jitter_sigma_s:
        d += imp.timing_jitter_sigma_s * rng_for(seed, "channel", f"timing_jitter{pair}", cpi).standard_normal(t.shape)
    return d


def common_phase_rad(imp: ImpairmentConfig, seed: int, pair: int, cpi: int, num_occasions: int,
                     period_s: float) -> np.ndarray:
    """Common carrier phase per occasion [rad]: white phase error plus residual-CFO random walk.

    .. math:: \\phi_l = \\psi_l + 2\\pi T_{\\mathrm{SRS}} \\sum_{m<l} \\nu_m,\\qquad
       \\psi_l \\sim N(0, \\sigma_\\psi^2),\\; \\nu_m \\sim N(0, \\sigma_\\nu^2)

    The walk starts at zero at the CPI's first occasion (its absolute phase is the CPI's
    random common phase, ``cfo_random_phase``).
    """
    phi = np.zeros(num_occasions)
    if imp.phase_noise_sigma_deg:
        rng = rng_for(seed, "channel", f"phase_noise{pair}", cpi)
        phi += np.radians(imp.phase_noise_sigma_deg) * rng.standard_normal(num_occasions)
    if imp.cfo_jitter_sigma_hz:
        nu = imp.cfo_jitter_sigma_hz * rng_for(seed, "channel", f"cfo_jitter{pair}", cpi).standard_normal(num_occasions - 1)
        phi[1:] += 2 * np.pi * period_s * np.cumsum(nu)
    return phi


def occasion_state(imp: ImpairmentConfig, seed: int, pair: int, cpi: int, occasion_t_s: np.ndarray,
                   period_s: float) -> OccasionState:
    """Both per-occasion terms of one pair and CPI (:func:`timing_error_s`, :func:`common_phase_rad`)."""
    t = np.asarray(occasion_t_s, float)
    return OccasionState(timing_error_s(imp, seed, pair, cpi, t), common_phase_rad(imp, seed, pair, cpi, len(t), period_s))


def chain_response(imp: ImpairmentConfig, seed: int, num_rx: int) -> np.ndarray:
    """Complex response of each gNB receive chain, drawn once per run: complex [rx].

    .. math:: g_p = 10^{G_p/20} e^{j\\theta_p},\\quad G_p \\sim N(0, \\sigma_G^2)\\ \\mathrm{[dB]},\\;
       \\theta_p \\sim N(0, \\sigma_\\theta^2)

    (the explicit ``rx_phase_offsets_deg`` is applied by the emulator on top).
    """
    rng = rng_for(seed, "channel", "rx_chains", 0)
    gain_db = imp.rx_gain_sigma_db * rng.standard_normal(num_rx)
    phase = np.radians(imp.rx_phase_sigma_deg) * rng.standard_normal(num_rx)
    return 10 ** (gain_db / 20) * np.exp(1j * phase)


def apply_occasion_state(h: np.ndarray, state: OccasionState, tone_hz: np.ndarray) -> np.ndarray:
    """``H[rx, tx, l, k] exp(j (2 pi f_k delta_l + phi_l))`` (a new array).

    h : complex [rx, tx, occasion, tone]; tone_hz : float [tone] baseband tone frequencies [Hz].
    """
    arg = 2 * np.pi * state.timing_error_s[:, None] * np.asarray(tone_hz)[None, :] + state.phase_rad[:, None]
    return h * np.exp(1j * arg)[None, None]


def occasion_rotation(imp: ImpairmentConfig, seed: int, pair: int, cpi: int, occasion_t_s: np.ndarray,
                      period_s: float, tone_hz: np.ndarray, common_phase_rad: np.ndarray | None = None,
                      dtype=np.complex64) -> np.ndarray | None:
    """The factor every occasion-level term of one pair and CPI multiplies the channel by:

    .. math:: R[l, k] = e^{j (2\\pi f_k \\delta_l + \\phi_l + \\vartheta_l)}

    with :func:`timing_error_s` ``delta_l`` and :func:`common_phase_rad` ``phi_l`` (when their
    mechanisms are on) and ``common_phase_rad`` ``vartheta_l`` (the caller's own per-occasion
    phase: the emulator's CFO). One product for all of them, as :func:`apply_occasion_state`
    forms them one at a time.

    Returns ``dtype`` [occasion, tone], [occasion, 1] when no timing term is on (tone
    independent), or None when there is no phase at all. The argument is formed in double
    precision and wrapped to [-pi, pi) before the sine and cosine at the result's precision
    (complex64: phase error ~1e-7 rad, the precision of the channel it multiplies).
    """
    t = np.asarray(occasion_t_s, float)
    arg = np.zeros((len(t), 1)) if common_phase_rad is None else np.asarray(common_phase_rad, float)[:, None]
    on = common_phase_rad is not None
    if timing_active(imp) or phase_active(imp):
        st = occasion_state(imp, seed, pair, cpi, t, period_s)
        arg = st.phase_rad[:, None] + arg
        if timing_active(imp):  # the tone-dependent term (else a zero table: the same phases)
            arg = 2 * np.pi * st.timing_error_s[:, None] * np.asarray(tone_hz, float)[None, :] + arg
        on = True
    if not on:
        return None
    arg = np.mod(arg + np.pi, 2 * np.pi) - np.pi
    out = np.empty(arg.shape, dtype)
    a = arg.astype(np.finfo(dtype).dtype)
    np.cos(a, out=out.real)
    np.sin(a, out=out.imag)
    return out


def impair(h: np.ndarray, imp: ImpairmentConfig, seed: int, pair: int, cpi: int, occasion_t_s: np.ndarray,
           period_s: float, tone_hz: np.ndarray, common_phase_rad: np.ndarray | None = None) -> np.ndarray:
    """Every per-occasion and per-chain mechanism on one pair's noise-free channel of one CPI.

    h : complex [rx, tx, occasion, tone], impaired in place (the CPI's own array) and returned;
    untouched when no mechanism of this module is on and no ``common_phase_rad`` is given, so
    the ideal profile keeps its channel bit for bit. ``common_phase_rad`` : float [occasion], a
    further per-occasion phase folded into the same product (:func:`occasion_rotation`).
    """
    rot = occasion_rotation(imp, seed, pair, cpi, occasion_t_s, period_s, tone_hz, common_phase_rad, h.dtype)
    if rot is not None:
        h *= rot[None, None]
    if chains_active(imp):
        h *= chain_response(imp, seed, h.shape[0]).astype(h.dtype)[:, None, None, None]
    return h


# -- closed forms (tests, documentation) -----------------------------------------------------------

def excess_range_shift_m(timing_error_s) -> np.ndarray:
    """Excess-range shift of a timing-reference error: ``-c delta`` [m] (late reference reads short)."""
    return -SPEED_OF_LIGHT * np.asarray(timing_error_s, float)


def weighted_tone_variance_hz2(tone_hz: np.ndarray, weights: np.ndarray | None = None) -> float:
    """Power-weighted variance of the tone frequencies ``Var_w(f)`` [Hz^2] (flat weights by default)."""
    f = np.asarray(tone_hz, float)
    w = np.ones_like(f) if weights is None else np.asarray(weights, float)
    m = np.sum(w * f) / np.sum(w)
    return float(np.sum(w * (f - m) ** 2) / np.sum(w))


def jitter_residual_fraction(timing_error_s: np.ndarray, tone_hz: np.ndarray, weights: np.ndarray | None = None) -> float:
    """Small-angle fraction of a rank-1 static return's energy left by rank-1 deflation under
    per-occasion timing errors ``delta_l``:

    .. math:: \\rho = (2\\pi)^2\\, \\frac{1}{N}\\sum_l (\\delta_l - \\bar\\delta)^2\\, \\mathrm{Var}_w(f)

    (the CPI-mean error is a pure range shift and stays in the rank-1 term). For i.i.d. jitter
    its expectation is ``(2 pi sigma_j)^2 (N - 1)/N Var_w(f)``.
    """
    d = np.asarray(timing_error_s, float)
    return float((2 * np.pi) ** 2 * np.mean((d - d.mean()) ** 2) * weighted_tone_variance_hz2(tone_hz, weights))


def drift_singular_value_ratio(sampling_clock_offset_ppm: float, period_s: float, num_occasions: int,
                               tone_hz: np.ndarray, weights: np.ndarray | None = None) -> float:
    """Second-to-first singular value of a static return under a linear delay drift (small angle):

    .. math:: s_2 / s_1 = 2\\pi\\,\\epsilon\\, T\\, \\sqrt{(N^2-1)/12}\\, \\sqrt{\\mathrm{Var}_w(f)}
    """
    eps = sampling_clock_offset_ppm * 1e-6
    n = num_occasions
    return float(2 * np.pi * eps * period_s * np.sqrt((n * n - 1) / 12.0) * np.sqrt(weighted_tone_variance_hz2(tone_hz, weights)))


def phase_noise_peak_loss_db(phase_noise_sigma_deg: float) -> float:
    """Coherent-peak power loss of white Gaussian phase error: ``-10 log10 exp(-sigma^2)`` [dB]."""
    s = np.radians(phase_noise_sigma_deg)
    return float(10 * np.log10(np.e) * s * s)


def ula_bearing_with_phase_ramp(azimuth_rad, elevation_rad, ramp_rad: float, spacing_wavelengths: float = 0.5):
    """Interferometric ULA bearing when chain ``p`` carries an extra phase ``p * ramp``:

    .. math:: \\hat\\theta = \\arcsin\\big(\\sin(az)\\cos(el) + \\mathrm{ramp} / (2\\pi d/\\lambda)\\big)

    (gain mismatch alone leaves the single-source estimate unbiased).
    """
    u = np.sin(azimuth_rad) * np.cos(elevation_rad) + ramp_rad / (2 * np.pi * spacing_wavelengths)
    return np.arcsin(np.clip(u, -1, 1))


def rank1_echo_retained(amplitude_ratio: float, tone_correlation: complex) -> float:
    """Fraction of the echo's coherent power that a rank-1 deflation leaves (Sec. Clutter-Subspace
    Deflation, eq. defl_u / defl_H), for ``H = s a^H + e b^H`` with orthonormal slow-time vectors
    ``s`` (static), ``e`` (echo) and tone responses with ``|b| / |a| = amplitude_ratio`` and
    ``a^H b / (|a| |b|) = tone_correlation``.

    On span{s, e}, ``H H^H = |a|^2 [[1, r rho], [r rho*, r^2]]``; ``u_1 = alpha s + beta e`` is
    its dominant eigenvector, and the echo's matched amplitude ``e^H (I - u_1 u_1^H) H b / |b|``
    is ``|b| (1 - |beta|^2) - beta alpha* rho |a|``. Returns its power over ``|b|^2``. At
    ``r -> 0`` it is 1 (nothing captured); at ``r >> 1`` u_1 is the echo and it is ~0.
    """
    r, rho = float(amplitude_ratio), complex(tone_correlation)
    m = np.array([[1.0, r * rho], [r * np.conj(rho), r * r]], complex)
    v = np.linalg.eigh(m)[1]  # eigenvalues ascending: the last column is u_1
    alpha, beta = v[0, -1], v[1, -1]
    amp = r * (1 - abs(beta) ** 2) - beta * np.conj(alpha) * rho
    return float(abs(amp) ** 2 / (r * r)) if r > 0 else 1.0

"""Radio and SRS configuration, and the resolutions derived from them (TS 38.211 numerology).

Every resolution constant of the pipeline (tone spacing, range and Doppler bins and cells,
unambiguous range rate, OFDM FFT size and cyclic prefix) is a property of
:class:`Numerology`, computed from the configuration, so another carrier, SCS, comb, PRF or
CPI length is scored and encoded consistently.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from pydantic import Field

from ..constants import SC_PER_PRB, SPEED_OF_LIGHT
from .base import Strict


class RadioConfig(Strict):
    carrier_hz: float = Field(3319.68e6, gt=0)
    scs_hz: float = Field(30e3, gt=0)
    num_prb: int = Field(106, gt=0, le=275)
    ue_tx_power_dbm: float = 23.0
    gnb_noise_figure_db: float = Field(5.0, ge=0)
    noise_bandwidth_hz: float = Field(38.16e6, gt=0)
    interference_margin_db: float = Field(0.0, ge=0)


class SrsConfig(Strict):
    num_tones: int = Field(624, ge=36)  # Zadoff-Chu base sequences (TS 38.211 5.2.2.1)
    comb: Literal[2, 4] = 2
    period_s: float = Field(10e-3, gt=0)
    num_occasions: int = Field(64, gt=1)
    sequence_group: int = Field(0, ge=0, le=29)


def _fft_size(num_subcarriers: int, max_occupancy: float = 0.85) -> int:
    """Smallest ``2^k`` or ``3 * 2^k`` holding ``num_subcarriers`` at <= 85 % occupancy.

    This is the rule behind the sample rates NR implementations use (OpenAirInterface:
    106 PRB -> 1536, 51 PRB -> 768, 273 PRB at 30 kHz -> 4096).
    """
    need = num_subcarriers / max_occupancy
    cands = sorted({2**k for k in range(6, 17)} | {3 * 2**k for k in range(5, 16)})
    for n in cands:
        if n >= need:
            return n
    raise ValueError(f"{num_subcarriers} subcarriers exceed the largest FFT size")


@dataclass(frozen=True)
class Numerology:
    """Resolutions derived from the radio, SRS and transform sizes (all SI).

    Parameters
    ----------
    radio, srs : the run's configuration
    num_range_bins, num_doppler_bins : zero-padded transform sizes of the sensing stage
    """

    radio: RadioConfig
    srs: SrsConfig
    num_range_bins: int = 4096
    num_doppler_bins: int = 128

    @property
    def wavelength_m(self) -> float:
        return SPEED_OF_LIGHT / self.radio.carrier_hz

    @property
    def tone_spacing_hz(self) -> float:
        """Spacing of the comb tones ``k_TC * SCS`` [Hz]."""
        return self.srs.comb * self.radio.scs_hz

    @property
    def srs_bandwidth_hz(self) -> float:
        """``B_SRS = (M_SRS - 1) k_TC SCS`` [Hz] (37.4 MHz for 624 comb-2 tones at 30 kHz)."""
        return (self.srs.num_tones - 1) * self.tone_spacing_hz

    @property
    def range_resolution_m(self) -> float:
        """Bistatic range cell ``c / B_SRS`` [m] (no factor two: bistatic)."""
        return SPEED_OF_LIGHT / self.srs_bandwidth_hz

    @property
    def range_bin_m(self) -> float:
        """Zero-padded range bin ``c / (N_range * k_TC SCS)`` [m]."""
        return SPEED_OF_LIGHT / (self.num_range_bins * self.tone_spacing_hz)

    @property
    def cpi_s(self) -> float:
        return self.srs.period_s * self.srs.num_occasions

    @property
    def doppler_resolution_mps(self) -> float:
        """Range-rate cell ``lambda / T_CPI`` [m/s]."""
        return self.wavelength_m / self.cpi_s

    @property
    def doppler_bin_mps(self) -> float:
        """Zero-padded Doppler bin ``lambda / (N_doppler T_SRS)`` [m/s]."""
        return self.wavelength_m / (self.num_doppler_bins * self.srs.period_s)

    @property
    def range_rate_nyquist_mps(self) -> float:
        """Unambiguous range rate ``lambda PRF / 2`` [m/s] (PRF = 1 / SRS period)."""
        return self.wavelength_m / (2 * self.srs.period_s)

    @property
    def num_subcarriers(self) -> int:
        return self.radio.num_prb * SC_PER_PRB

    @property
    def fft_size(self) -> int:
        return _fft_size(self.num_subcarriers)

    @property
    def cp_length(self) -> int:
        """Normal CP in samples at :attr:`fft_size`: ``144 / 2048 * N`` (TS 38.211 clause 5.3.1)."""
        return int(round(144 * self.fft_size / 2048))

    @property
    def sample_rate_hz(self) -> float:
        return self.fft_size * self.radio.scs_hz

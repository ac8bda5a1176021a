"""Physical and NR constants used across the pipeline (SI units unless the name says otherwise)."""

SPEED_OF_LIGHT = 299_792_458.0  # [m/s]
BOLTZMANN = 1.380649e-23  # [J/K]
T0_K = 290.0  # reference noise temperature [K]
KT0_DBM_PER_HZ = -173.975  # 10 log10(k T0 / 1 mW) [dBm/Hz]
EPSILON_0 = 8.8541878128e-12  # vacuum permittivity [F/m]

CARRIER_HZ = 3319.68e6  # n78 carrier used by the paper [Hz]
SCS_HZ = 30e3  # subcarrier spacing, numerology 1 [Hz]
NUM_PRB = 106  # carrier bandwidth in PRBs
SC_PER_PRB = 12  # subcarriers per PRB
OCCUPIED_BANDWIDTH_HZ = NUM_PRB * SC_PER_PRB * SCS_HZ  # 38.16 MHz [Hz]
SRS_NUM_TONES = 624  # comb-2 tones over 104 PRBs
SRS_COMB = 2  # K_TC
SRS_PERIOD_S = 10e-3  # SRS periodicity [s]
NUM_OCCASIONS = 64  # SRS occasions per CPI
FFT_SIZE = 1536  # OFDM FFT size at 46.08 Msps for 40 MHz / 30 kHz
CP_LENGTH = 108  # normal CP length in samples at FFT_SIZE 1536 (144 * 1536 / 2048)

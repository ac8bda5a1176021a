"""Physical and NR constants (SI units unless the name says otherwise).

Configuration-dependent quantities (bandwidths, resolutions, FFT size, CP length) are not
constants: :class:`isac_cli.config.Numerology` derives them from the manifest.
"""

SPEED_OF_LIGHT = 299_792_458.0  # [m/s]
KT0_DBM_PER_HZ = -173.975  # 10 log10(k T0 / 1 mW) [dBm/Hz]
EPSILON_0 = 8.8541878128e-12  # vacuum permittivity [F/m]
SC_PER_PRB = 12  # subcarriers per PRB (TS 38.211 clause 4.4.4.1)

#: noise-free echoes a run process keeps for its next run of the same scenario (the next seed;
#: ``ChannelEmulator.echo_on_tones``), over all the scenarios it keeps, at most this many [bytes]
ECHO_SHARE_BYTES = 256 * 2**20
#: scenarios whose echoes a run process keeps at once (a multi-cell run alternates its cells'
#: scenarios) [scenarios]
ECHO_SHARE_SCENARIOS = 4

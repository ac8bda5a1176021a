# The output-stage trap (paper Appendix "Sensing on a Loaded Link"): the two arms of
# campaigns/load.yaml behind the emulator's running-peak AGC instead of the pinned gain. The weak
# idle waveform gets a large gain, the loaded one a small gain, so the arms sit at different
# quantiser operating points. Measured per arm: output gain, quantisation noise (against the
# thermal floor) and the effective SNR of the SRS estimate (against the true channel).
extends: load.yaml
campaign: load_agc
profile_twins: []   # the AGC trap is a property of the output stage, not of the receiver profile
description: Idle vs 10 Mbit/s uplink behind the running-peak AGC (16-bit and, as a sensitivity, 8-bit wire), 5 seeds.
notes:
  output_stage: >-
    Paper Sec. Sionna RT Channel Emulation: "applies a headroom-safe automatic gain, and quantizes
    to the wire's fixed-point (16-bit) IQ format", the gain "capped by a running estimate of the
    signal peak". Here the running peak of the CPI's uplink stream (the SRS symbols generated
    exactly, the PUSCH symbols through their peak law) sits 12 dB below full scale.
  crest_factor: >-
    The SRS (Zadoff-Chu) symbol has a low crest factor, CP-OFDM QAM a Gaussian one: with the
    full-band PUSCH's +3.1 dB the loaded stream's peak sits ~11.6 dB above the SRS symbol's, the
    idle stream's is the SRS symbol's own (its 5-PRB minimum grants peak ~2.6 dB below it).
  bits_sensitivity: >-
    idle_q8 / load_q8 are not the paper's configuration: the same arms on an 8-bit wire, where the
    quantisation noise reaches the thermal floor, to show the size and the sign of the trap once
    the quantiser matters.
  pinned_gain: not used here (output_stage.kind agc)
channel:
  output_stage: {kind: agc, headroom_db: 12.0, bits: 16}
configurations:
  idle: {}
  load:
    channel: {uplink: {offered_rate_mbps: 10.0}}
  idle_q8:
    channel: {output_stage: {bits: 8}}
  load_q8:
    channel: {output_stage: {bits: 8}, uplink: {offered_rate_mbps: 10.0}}

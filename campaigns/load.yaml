# Sensing on a loaded link (paper Appendix "Sensing on a Loaded Link", Table comms, Fig. comms):
# the flat-LOS evaluation repeated with the UE idle and carrying a 10 Mbit/s uplink flow, the
# emulator's output gain pinned to one value in both arms so the quantiser operating point cannot
# differ; same scene, seeds and pipeline, only the user-plane flow differs.
extends: flat_los.yaml
campaign: load
description: Idle vs 10 Mbit/s uplink flow, output gain pinned (150 dB, 16-bit wire), flat-LOS transit, 5 seeds.
seeds: [1001, 1002, 1003, 1004, 1005]
profile_twins: [testbed]   # every configuration again under the testbed profile as <name>_testbed (issue 23)
notes:
  pinned_gain: >-
    150 dB (LSB per sqrt(mW) of the orthonormal-IFFT sample units). The running-peak AGC of
    campaigns/load_agc.yaml put the loaded arm at 152.8-154.3 dB per CPI (its running peak 12 dB
    below full scale) and the idle arm at 164.8-165.0 dB; pinned 2.8 dB below the lowest loaded
    gain, the louder arm's peaks stay >= 14.8 dB below full scale and neither arm clips (checked:
    link family clipped_samples = 0 in every CPI of both arms).
  power: >-
    rfsimulator "transmits at a fixed digital amplitude regardless of configured power" (paper
    Table simtarget): every occupied RE carries the SRS EPRE (23 dBm over the 624 SRS tones), so a
    full-band PUSCH symbol (1272 REs) carries +3.1 dB over the SRS symbol; DM-RS REs +3 dB
    (TS 38.214 Table 6.2.2-1, two CDM groups without data).
  tdd: >-
    Paper Table params "DDDDDDSUU (7+2 per 5 ms)": 7 D + 1 S + 2 U = 10 slots of 0.5 ms (a 9-slot
    string is not a TS 38.331 periodicity; the "7+2 per 5 ms" fixes it). SRS in the last symbol of
    the last U slot of each 10 ms period; PUSCH on symbols 0-13 of the other U slots and 0-12 of
    the SRS slot (TS 38.214 6.2.1), DM-RS type A at symbols 2, 7, 11 (TS 38.331 default pos2).
  scheduler: >-
    Loaded: "it allocates the full 106 PRBs" (paper) - every PRB at the lowest MCS whose TBS
    carries the buffer, capped by the outer loop's MCS (BLER target 10 %, 64QAM table: mcs-Table
    absent). Idle: "the scheduler sits at MCS 0 on a minimum grant" - 5 PRB (OpenAirInterface
    min_grant_prb) every 100 ms (ulsch_max_frame_inactivity = 10 frames) carrying a short BSR.
  link_abstraction: >-
    No LDPC decoder: MIESM over the grant's REs (BICM information of the TS 38.211
    constellations) and the finite-blocklength normal approximation per code block
    (isac_cli/channel/link_abstraction.py) - the best code of that length, an optimistic bound on
    NR LDPC. The per-RE SINR here is ~44 dB, so the outer loop sits at MCS 28 and the BLER target
    never binds.
channel:
  fidelity: waveform
  output_stage: {kind: pinned, gain_db: 150.0, bits: 16}
  uplink:
    tdd_pattern: DDDDDDDSUU
    srs_symbol: 13
    dmrs_additional_position: 2
    mcs_table: qam64
    prb_policy: full_band
    bler_target: 0.1
    olla_step_db: 0.5          # choice: the outer loop's NACK step (not binding: the link is power-rich)
    min_grant_prb: 5
    min_grant_mcs: 0
    min_grant_period_s: 0.1
    packet_bytes: 1500         # iperf-style constant-bit-rate UDP packets
    offered_rate_mbps: 0.0
    pusch_samples: model
metrics:
  families: [measurement, link]
configurations:
  idle: {}
  load:
    channel: {uplink: {offered_rate_mbps: 10.0}}

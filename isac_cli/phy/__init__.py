"""The gNB sensing stage: comb-LS, CFO compensation, clutter deflation, range-Doppler, CFAR,
NMS, AoA and the detection report (paper Sec. UL-SRS Sensing Pipeline)."""

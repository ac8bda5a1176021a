"""Macro families of detector_numbers.tex
(paper App. Detector characterization). ``_pooled``: the campaign-level rows of the pooled
families (:mod:`isac_cli.campaign.pooled`)."""

from ...plugins import macro_family

macro_family("CAMPpfa", "detector_pfa", "baseline", doc="target-absent flat scene; learning + held-out seeds")
macro_family("CAMPpfaPooled", "detector_pfa", "_pooled", doc="pooled learning / held-out histograms")
macro_family("CAMPpdM20", "detector_pd", "rcs_m20", doc="RCS ladder, -20 dBsm")
macro_family("CAMPpdM10", "detector_pd", "rcs_m10", doc="RCS ladder, -10 dBsm")
macro_family("CAMPpdOp", "detector_pd", "rcs_0", doc="RCS ladder, +0 dBsm: the appendix's operating point (K_c = 1)")
macro_family("CAMPpdP10", "detector_pd", "rcs_p10", doc="RCS ladder, +10 dBsm (high-SNR level)")
macro_family("CAMPpdP20", "detector_pd", "rcs_p20", doc="RCS ladder, +20 dBsm (high-SNR level)")
macro_family("CAMPpdRankZero", "detector_pd", "rank0_rcs_0", doc="operating point at deflation rank K_c = 0")
macro_family("CAMPpdRankTwo", "detector_pd", "rank2_rcs_0", doc="operating point at deflation rank K_c = 2")

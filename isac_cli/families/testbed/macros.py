"""Macro families of the deflation-rank sweep under the testbed profile (campaigns/testbed_rank.yaml);
the ideal profile's are CAMPpdOp / CAMPpdRankZero / CAMPpdRankTwo of the detector family."""

from ...plugins import macro_family

macro_family("TBpdOp", "testbed_rank", "rcs_0", doc="testbed profile, +0 dBsm, K_c = 1")
macro_family("TBpdRankZero", "testbed_rank", "rank0_rcs_0", doc="testbed profile, +0 dBsm, K_c = 0")
macro_family("TBpdRankTwo", "testbed_rank", "rank2_rcs_0", doc="testbed profile, +0 dBsm, K_c = 2")

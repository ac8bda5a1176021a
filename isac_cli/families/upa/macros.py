"""Macro families of upa_numbers.tex: the live 2x4 UPA and its 4-element ULA reference, and the
ideal-channel offline study (campaigns/upa.yaml, upa_offline.yaml)."""

from ...plugins import macro_family

macro_family("UPA", "upa", "baseline", doc="2x4 UPA live transit, 3-D EKF, 5 seeds")
macro_family("UPAula", "upa", "ula", doc="4-element ULA reference, same stack")
macro_family("UPAoff", "upa_offline", "upa", doc="ideal-channel 2x4 UPA, wrong-altitude start")
macro_family("UPAoffT", "upa_offline", "transposed", doc="ideal-channel 4x2 (transposed) UPA")
macro_family("UPAclimb", "upa_offline", "climb", doc="ideal-channel 2x4 UPA, climbing target")

"""Macro families of cfar_numbers.tex and cfar_table.tex (campaigns/cfar_compare.yaml); ``_pooled``:
the pooled ROC."""

from ...plugins import macro_family

macro_family("CAMPcfarAbsCA", "cfar_compare", "absent_ca", doc="CA-CFAR, target absent")
macro_family("CAMPcfarAbsOS", "cfar_compare", "absent_os", doc="OS-CFAR, target absent")
macro_family("CAMPcfarAbsGO", "cfar_compare", "absent_go", doc="GO-CFAR, target absent")
macro_family("CAMPcfarCA", "cfar_compare", "present_ca", doc="CA-CFAR, +0 dBsm operating transit")
macro_family("CAMPcfarOS", "cfar_compare", "present_os", doc="OS-CFAR, +0 dBsm operating transit")
macro_family("CAMPcfarGO", "cfar_compare", "present_go", doc="GO-CFAR, +0 dBsm operating transit")
macro_family("CAMPcfarPooled", "cfar_compare", "_pooled", doc="pooled ROC: P_D at matched realized P_FA")

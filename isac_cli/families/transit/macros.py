"""Macro families of campaign_numbers.tex, campaign_bridge_numbers.tex and primary_accuracy.tex
(DESIGN.md, macro families): the flat-LOS transit, the street canyon and the tracker ablations."""

from ...plugins import macro_family

macro_family("CAMPflat", "flat_los", "baseline", doc="flat-LOS transit, 5 seeds")
macro_family("CAMPnlos", "nlos", "baseline", doc="street canyon, same seeds")
macro_family("CAMPhlow", "flat_los", "hlow", doc="height-prior ablation h = 15 m")
macro_family("CAMPsigold", "flat_los", "sigold", doc="sigma_R = c/2B ablation")
macro_family("CAMPflatBridge", "flat_los", "bridge", doc="coast-bridging on the flat-LOS detections")

"""Macro families of speed_numbers.tex: the crossing speeds (campaigns/detector_speed.yaml)."""

from ...plugins import macro_family

macro_family("CAMPspdA", "detector_speed", "v1p5", doc="crossing speed 1.5 m/s")
macro_family("CAMPspdB", "detector_speed", "v2", doc="crossing speed 2 m/s")
macro_family("CAMPspdC", "detector_speed", "v3", doc="crossing speed 3 m/s")
macro_family("CAMPspdD", "detector_speed", "v5", doc="crossing speed 5 m/s")

"""Macro families of the loaded link (campaign_numbers.tex: ``CAMPidle*``, ``CAMPload*``)."""

from ...plugins import macro_family

macro_family("CAMPidle", "load", "idle", doc="idle uplink, pinned output gain")
macro_family("CAMPload", "load", "load", doc="10 Mbit/s uplink load, pinned output gain")

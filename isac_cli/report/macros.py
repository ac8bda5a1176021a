"""Macro families: which campaign / configuration / pair / target each macro family reads.

A template selects a family by name (``{% set F = family("CAMPflat") %}``) and reads metrics
through it; adding a campaign's numbers file is a template plus one :func:`macro_family` line.
``configuration=None`` pools every configuration of the campaign (all their runs together).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..metrics.registry import POOLED_PAIR, POOLED_TARGET
from ..registry import Registry


@dataclass(frozen=True)
class MacroFamily:
    name: str
    campaign: str
    configuration: str | None = "baseline"
    pair: int = POOLED_PAIR
    target: str = POOLED_TARGET
    doc: str = ""


MACRO_FAMILIES: Registry[MacroFamily] = Registry("macro family")


def macro_family(name: str, campaign: str, configuration: str | None = "baseline", pair: int = POOLED_PAIR,
                 target: str = POOLED_TARGET, doc: str = "") -> MacroFamily:
    return MACRO_FAMILIES.register(name, MacroFamily(name, campaign, configuration, pair, target, doc))


# campaign_numbers.tex, campaign_bridge_numbers.tex, primary_accuracy.tex (DESIGN.md, macro families)
macro_family("CAMPflat", "flat_los", "baseline", doc="flat-LOS transit, 5 seeds")
macro_family("CAMPnlos", "nlos", "baseline", doc="street canyon, same seeds")
macro_family("CAMPhlow", "flat_los", "hlow", doc="height-prior ablation h = 15 m")
macro_family("CAMPsigold", "flat_los", "sigold", doc="sigma_R = c/2B ablation")
macro_family("CAMPflatBridge", "flat_los", "bridge", doc="coast-bridging on the flat-LOS detections")
macro_family("CAMPidle", "load", "idle", doc="idle uplink, pinned output gain")
macro_family("CAMPload", "load", "load", doc="10 Mbit/s uplink load, pinned output gain")
macro_family("CAMPlat", "latency", None, doc="per-stage latency, pooled over the campaign's runs")

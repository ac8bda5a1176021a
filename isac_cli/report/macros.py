"""Macro families: which campaign / configuration / pair / target each macro family reads.

A template selects a family by name (``{% set F = family("CAMPflat") %}``) and reads metrics
through it; adding a campaign's numbers file is a template plus one :func:`macro_family` line.
``configuration=None`` pools every configuration of the campaign (all their runs together).

Impairment profiles: a family names its configuration under the manifest's own impairments
(``ideal`` for the flat-LOS and canyon campaigns); rendering under another profile reads that
configuration's *profile twin* (:func:`profile_twin`): the configuration of the same campaign
whose resolved manifest is identical except ``impairments`` and whose ``impairments.profile``
is the one asked for (flat_los ``baseline`` -> ``testbed``, ``hlow`` -> ``hlow_testbed``, ...).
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


def configuration_profile(cfg: dict) -> str:
    """The impairment profile of a resolved configuration (``configs.yaml`` entry)."""
    return str((cfg.get("impairments") or {}).get("profile", "ideal"))


def profile_twin(configs: dict, campaign: str, configuration: str | None, profile: str) -> str | None:
    """The configuration of ``campaign`` that is ``configuration`` under ``profile``: identical
    outside ``impairments``, and whose impairments are ``configuration``'s with the profile's
    parameters (:func:`~isac_cli.config.scenario.impairment_profile`) put over them. Returns
    ``configuration`` itself when it already runs under ``profile``, None when the campaign has
    no such configuration (a configuration with only some of the profile's mechanisms is not a twin).

    configs : ``{campaign: {configuration: resolved config}}`` (``outputs/metrics/configs.yaml``).
    """
    from ..config.scenario import impairment_profile, impairment_profiles

    confs = configs.get(campaign, {})
    base = confs.get(configuration) if configuration is not None else None
    if base is None or profile not in impairment_profiles():
        return None
    if configuration_profile(base) == profile:
        return configuration
    rest = {k: v for k, v in base.items() if k != "impairments"}
    want = {**(base.get("impairments") or {}), **impairment_profile(profile)["parameters"], "profile": profile}
    for name, cfg in confs.items():
        if cfg.get("impairments") == want and {k: v for k, v in cfg.items() if k != "impairments"} == rest:
            return name
    return None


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
macro_family("CAMPlat", "latency", "_pooled", doc="per-stage latency over the pooled per-CPI samples of every run")

# detector_numbers.tex, cfar_numbers.tex, cfar_table.tex, speed_numbers.tex (paper Appendix
# Detector characterization; isac_cli.metrics.detector). "_pooled": campaign-level rows of the
# pooled families (isac_cli.metrics.pooled).
macro_family("CAMPpfa", "detector_pfa", "baseline", doc="target-absent flat scene; learning + held-out seeds")
macro_family("CAMPpfaPooled", "detector_pfa", "_pooled", doc="pooled learning / held-out histograms")
macro_family("CAMPpdM20", "detector_pd", "rcs_m20", doc="RCS ladder, -20 dBsm")
macro_family("CAMPpdM10", "detector_pd", "rcs_m10", doc="RCS ladder, -10 dBsm")
macro_family("CAMPpdOp", "detector_pd", "rcs_0", doc="RCS ladder, +0 dBsm: the appendix's operating point (K_c = 1)")
macro_family("CAMPpdP10", "detector_pd", "rcs_p10", doc="RCS ladder, +10 dBsm (high-SNR level)")
macro_family("CAMPpdP20", "detector_pd", "rcs_p20", doc="RCS ladder, +20 dBsm (high-SNR level)")
macro_family("CAMPpdRankZero", "detector_pd", "rank0_rcs_0", doc="operating point at deflation rank K_c = 0")
macro_family("CAMPpdRankTwo", "detector_pd", "rank2_rcs_0", doc="operating point at deflation rank K_c = 2")
macro_family("CAMPspdA", "detector_speed", "v1p5", doc="crossing speed 1.5 m/s")
macro_family("CAMPspdB", "detector_speed", "v2", doc="crossing speed 2 m/s")
macro_family("CAMPspdC", "detector_speed", "v3", doc="crossing speed 3 m/s")
macro_family("CAMPspdD", "detector_speed", "v5", doc="crossing speed 5 m/s")
macro_family("CAMPcfarAbsCA", "cfar_compare", "absent_ca", doc="CA-CFAR, target absent")
macro_family("CAMPcfarAbsOS", "cfar_compare", "absent_os", doc="OS-CFAR, target absent")
macro_family("CAMPcfarAbsGO", "cfar_compare", "absent_go", doc="GO-CFAR, target absent")
macro_family("CAMPcfarCA", "cfar_compare", "present_ca", doc="CA-CFAR, +0 dBsm operating transit")
macro_family("CAMPcfarOS", "cfar_compare", "present_os", doc="OS-CFAR, +0 dBsm operating transit")
macro_family("CAMPcfarGO", "cfar_compare", "present_go", doc="GO-CFAR, +0 dBsm operating transit")
macro_family("CAMPcfarPooled", "cfar_compare", "_pooled", doc="pooled ROC: P_D at matched realized P_FA")
from ..studies import reporting  # noqa: E402,F401  (altitude studies: UPA*, MS* macro families and figures)

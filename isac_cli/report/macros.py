"""Macro families: which campaign / configuration / pair / target each macro family reads.

A template selects a family by name (``{% set F = family("CAMPflat") %}``) and reads metrics
through it; a campaign family registers its macro families with
:func:`isac_cli.plugins.macro_family` (re-exported here with the registry for the renderer).
``configuration=None`` pools every configuration of the campaign (all their runs together).

Impairment profiles: a family names its configuration under the manifest's own impairments
(``ideal`` for the flat-LOS and canyon campaigns); rendering under another profile reads that
configuration's *profile twin* (:func:`profile_twin`): the configuration of the same campaign
whose resolved manifest is identical except ``impairments`` and whose ``impairments.profile``
is the one asked for (flat_los ``baseline`` -> ``testbed``, ``hlow`` -> ``hlow_testbed``, ...).
"""

from __future__ import annotations

from ..plugins import MACRO_FAMILIES, MacroFamily, macro_family, main_profile, pooled_name

__all__ = ["MACRO_FAMILIES", "MacroFamily", "configuration_profile", "macro_family", "main_profile", "pooled_name",
           "profile_twin"]


def configuration_profile(cfg: dict) -> str:
    """The impairment profile of a resolved configuration (``configs.yaml`` entry)."""
    return str((cfg.get("impairments") or {}).get("profile", "ideal"))


def profile_twin(configs: dict, campaign: str, configuration: str | None, profile: str) -> str | None:
    """The configuration of ``campaign`` that is ``configuration`` under ``profile``: identical
    outside ``impairments`` and the fields the profile's own calibration learns, and whose
    impairments are ``configuration``'s with the profile's parameters
    (:func:`~isac_cli.config.scenario.impairment_profile`) put over them. Returns
    ``configuration`` itself when it already runs under ``profile``, None when the campaign has
    no such configuration (a configuration with only some of the profile's mechanisms is not a twin).

    configs : ``{campaign: {configuration: resolved config}}`` (``outputs/metrics/configs.yaml``).
    """
    from ..config.scenario import ImpairmentConfig, impairment_profile, impairment_profiles

    confs = configs.get(campaign, {})
    base = confs.get(configuration) if configuration is not None else None
    if base is None or profile not in impairment_profiles():
        return None
    if configuration_profile(base) == profile:
        return configuration
    rest = _without_calibration(base)
    want = {**(base.get("impairments") or {}), **impairment_profile(profile)["parameters"], "profile": profile}
    norm = lambda d: ImpairmentConfig.model_validate(d or {}).model_dump(mode="json")  # noqa: E731
    want = norm(want)  # both sides as a resolved configuration dumps them
    named = f"{configuration}_{profile}"  # the name profile_twins gives it, looked at first
    for name, cfg in sorted(confs.items(), key=lambda kv: kv[0] != named):
        if _without_calibration(cfg) == rest and norm(cfg.get("impairments")) == want:
            return name
    return None


def _without_calibration(cfg: dict) -> dict:
    """``cfg`` without ``impairments`` and the fields a profile's own calibration learns
    (:data:`~isac_cli.config.scenario.TWIN_CALIBRATION_FIELDS`)."""
    from ..config.scenario import TWIN_CALIBRATION_FIELDS

    out = {k: v for k, v in cfg.items() if k != "impairments"}
    for path in TWIN_CALIBRATION_FIELDS:
        *head, leaf = path.split(".")
        d = out
        for k in head:  # copy the dicts on the path only
            if not isinstance(d.get(k), dict):
                break
            d[k] = dict(d[k])
            d = d[k]
        else:
            d.pop(leaf, None)
    return out

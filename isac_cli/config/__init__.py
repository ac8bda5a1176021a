"""The configuration layer: every model a manifest can set, and the seeded random streams.

It sits at the bottom of the package tree: every stage imports it, it imports no stage.
Each stage receives its slice (``RunConfig.scenario()`` for the channel, ``sensing``,
``tracker``, ``metrics``) rather than the whole run.
"""

from .base import Strict, Vec3
from .radio import Numerology, RadioConfig, SrsConfig
from .rng import rng_for
from .run import Gates, MetricsConfig, RunConfig, ScenarioConfig
from .scenario import (ArrayConfig, ChannelConfig, GnbConfig, HoverConfig, ImpairmentConfig, OutputStageConfig,
                       RcsConfig, TargetConfig, TransitConfig, UeConfig)
from .sensing import CfarConfig, SensingConfig
from .tracker import BridgingConfig, TrackerConfig

__all__ = [
    "ArrayConfig", "BridgingConfig", "CfarConfig", "ChannelConfig", "Gates", "GnbConfig", "HoverConfig", "ImpairmentConfig",
    "MetricsConfig", "Numerology", "OutputStageConfig", "RadioConfig", "RcsConfig", "RunConfig", "ScenarioConfig",
    "SensingConfig", "SrsConfig", "Strict", "TargetConfig", "TrackerConfig", "TransitConfig", "UeConfig", "Vec3",
    "rng_for",
]

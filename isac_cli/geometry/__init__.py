"""ENU geometry of bistatic pairs (paper Sec. System Model, eqs. az_conv, rbi, excess, vbi)."""

from .bistatic import (
    BistaticPair,
    azimuth,
    baseline,
    bistatic_angle,
    bistatic_range,
    elevation,
    excess_range,
    range_rate,
)
from .arrays import ArrayGeometry, element_positions, rotate_yaw

__all__ = [
    "ArrayGeometry",
    "BistaticPair",
    "azimuth",
    "baseline",
    "bistatic_angle",
    "bistatic_range",
    "element_positions",
    "elevation",
    "excess_range",
    "range_rate",
    "rotate_yaw",
]

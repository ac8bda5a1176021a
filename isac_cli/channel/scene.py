"""Scene model: a ground plane and axis-aligned box buildings, loaded from YAML."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from .materials import ITU_P2040


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _known_material(v: str) -> str:
    if v not in ITU_P2040:
        raise ValueError(f"unknown material {v!r}; expected one of {sorted(ITU_P2040)}")
    return v


class Building(_Strict):
    """Axis-aligned box standing on the ground."""

    name: str
    x_m: tuple[float, float]
    y_m: tuple[float, float]
    height_m: float = Field(gt=0)
    material: str

    _material = field_validator("material")(classmethod(lambda cls, v: _known_material(v)))

    @model_validator(mode="after")
    def _ordered(self):
        if self.x_m[0] >= self.x_m[1] or self.y_m[0] >= self.y_m[1]:
            raise ValueError("footprint bounds must be (min, max) with min < max")
        return self


class Ground(_Strict):
    material: str = "very_dry_ground"
    z_m: float = 0.0

    _material = field_validator("material")(classmethod(lambda cls, v: _known_material(v)))


class Scene(_Strict):
    """A scene file: boundary, ground and buildings."""

    name: str
    description: str = ""
    boundary_x_m: tuple[float, float] = (-100.0, 100.0)
    boundary_y_m: tuple[float, float] = (-60.0, 60.0)
    ground: Ground = Ground()
    buildings: list[Building] = []
    polarization: Literal["vertical"] = "vertical"

    def box_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Box bounds ``lo, hi : [num_buildings, 3]`` [m]."""
        if not self.buildings:
            return np.zeros((0, 3)), np.zeros((0, 3))
        lo = np.array([[b.x_m[0], b.y_m[0], self.ground.z_m] for b in self.buildings])
        hi = np.array([[b.x_m[1], b.y_m[1], self.ground.z_m + b.height_m] for b in self.buildings])
        return lo, hi


def load_scene(path: str | Path) -> Scene:
    """Read a scene YAML file (validation errors propagate as pydantic ValidationError)."""
    from ..yamlio import load_yaml

    with open(path) as fh:
        data = load_yaml(fh.read())
    return Scene.model_validate(data)

"""Antenna array element positions.

The gNB ULA lies along +y (boresight +x). A UPA adds rows stacked along +z. Element
positions are relative to the array phase centre (their mean is zero), in metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def element_positions(num_rows: int, num_cols: int, spacing_m: float, axis: str = "y") -> np.ndarray:
    """Element offsets from the phase centre, ``[num_rows * num_cols, 3]`` [m].

    Element index ``e = row * num_cols + col``; columns run along ``axis`` ("y" for the gNB,
    "x" for the UE), rows along +z. Row 0 is the lowest.
    """
    if num_rows < 1 or num_cols < 1:
        raise ValueError(f"array needs at least one row and column, got {num_rows}x{num_cols}")
    col = (np.arange(num_cols) - (num_cols - 1) / 2.0) * spacing_m
    row = (np.arange(num_rows) - (num_rows - 1) / 2.0) * spacing_m
    pos = np.zeros((num_rows, num_cols, 3))
    ax = {"x": 0, "y": 1}[axis]
    pos[:, :, ax] = col[None, :]
    pos[:, :, 2] = row[:, None]
    return pos.reshape(-1, 3)


def rotate_yaw(offsets_m: np.ndarray, yaw_rad: float) -> np.ndarray:
    """Element offsets ``[num_elements, 3]`` rotated by ``yaw_rad`` about +z (a gNB whose
    boresight points at azimuth ``yaw`` in the ENU frame); yaw 0 returns them unchanged."""
    if yaw_rad == 0.0:
        return offsets_m
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return offsets_m @ rot.T


@dataclass(frozen=True)
class ArrayGeometry:
    """An array: phase centre [m] plus element offsets ``[num_elements, 3]`` [m]."""

    centre_m: np.ndarray
    offsets_m: np.ndarray
    num_rows: int = 1
    num_cols: int = 1

    @property
    def num_elements(self) -> int:
        return self.offsets_m.shape[0]

    @property
    def positions_m(self) -> np.ndarray:
        """Absolute element positions ``[num_elements, 3]`` [m]."""
        return self.centre_m[None, :] + self.offsets_m

"""xApp tracker configuration (paper Table params, EKF rows; Sec. EKF xApp Integration)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .base import Strict


class BridgingConfig(Strict):
    enabled: bool = False
    period_s: float = Field(1.0, gt=0)
    horizon_s: float = Field(8.0, gt=0)


class TrackerConfig(Strict):
    """Tracker parameters (paper Table params, EKF rows; Sec. EKF xApp Integration)."""

    kind: Literal["2d", "3d"] = "2d"
    sigma_a_mps2: float = Field(0.5, gt=0)
    sigma_range_m: float = Field(8.0, gt=0)
    sigma_range_rate_mps: float = Field(0.89, gt=0)
    sigma_azimuth_deg: float = Field(9.0, gt=0)
    sigma_elevation_deg: float = Field(9.0, gt=0)
    use_elevation: bool = True
    azimuth_model: Literal["azimuth", "cone"] = "azimuth"
    height_prior_m: float = 55.0
    init_height_m: float | None = None
    init_height_std_m: float = Field(20.0, gt=0)
    init_velocity_std_mps: float = Field(3.0, gt=0)
    gate: float = Field(16.0, gt=0)
    snr_weight: float = Field(0.1, ge=0)
    snr_std_db: float = Field(6.0, gt=0)
    confirm_m: int = Field(1, ge=1)
    confirm_n: int = Field(1, ge=1)
    cluster: bool = False
    cluster_range_m: float = Field(8.0, gt=0)
    cluster_range_rate_mps: float = Field(0.5, gt=0)
    coast_limit: int = Field(5, ge=0)
    adaptive_coast: bool = False
    merge: bool = False
    merge_gate: float = Field(4.0, gt=0)
    id_policy: Literal["pool", "unique"] = "pool"
    id_pool_size: int = Field(3, ge=1)
    bridging: BridgingConfig = BridgingConfig()

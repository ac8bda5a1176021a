"""xApp tracker configuration (paper Table params, EKF rows; Sec. EKF xApp Integration).

The defaults are the paper's tracker (gated Hungarian assignment, 1-of-1 initiation, coast
limit 5, a pool of three identifier slots). The fields after ``bridging`` select the
components beyond it (issue 14 part 3; :mod:`isac_cli.tracking.jpda`,
:mod:`isac_cli.tracking.stitching`): each is off by default, so a manifest that does not state
them runs the paper's tracker exactly.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from .base import FieldError, Strict


class BridgingConfig(Strict):
    enabled: bool = False
    period_s: float = Field(1.0, gt=0)
    horizon_s: float = Field(8.0, gt=0)


class JPDAConfig(Strict):
    """Joint probabilistic data association (``associator: jpda``).

    detection_probability : ``P_D``, the probability that a track's target yields a detection
        in a CPI (the pair's report) [-]
    clutter_density : ``lambda``, false detections per unit measurement volume
        [1 / (m * m/s * rad)]; None: non-parametric, the cluster's gated detections over its
        tracks' gate volume (Bar-Shalom, Daum & Huang, IEEE CSM 2009, eq. 38)
    initiation : which detections may start a track: ``absorb`` (none that a track gated: a
        second return near the target is absorbed, never re-spawned) or ``map`` (those the
        cluster's most probable joint event leaves unassigned, as a multi-target JPDA tracker
        passes its unassociated detections to the initiator: a second target entering a
        track's gate gets its own track)
    """

    detection_probability: float = Field(0.9, gt=0, lt=1)
    clutter_density: float | None = Field(None, gt=0)
    initiation: Literal["absorb", "map"] = "absorb"


class StitchingConfig(Strict):
    """Fragment stitching: a newly confirmed track takes the identity of a coasting or recently
    deleted confirmed track whose prediction it matches (:mod:`isac_cli.tracking.stitching`).

    gate : threshold on the full-state squared Mahalanobis distance between the fragment and
        the predicted old track; None: the 99 % point of chi-square with the state's dimension
    horizon_s : how long a deleted track's identity stays available [s]
    """

    enabled: bool = False
    gate: float | None = Field(None, gt=0)
    horizon_s: float = Field(8.0, gt=0)


class FusionConfig(Strict):
    """How the cells of a multi-cell run are fused (:mod:`isac_cli.tracking.fusion`).

    kind : ``measurement`` (one tracker over every pair of every cell: each pair's measurement
        updates the track through its own model) or ``covariance_intersection`` (one tracker per
        cell; their confirmed tracks fused by covariance intersection, as per-cell trackers
        would be in a deployment)
    gate : track-to-track association gate on the squared Mahalanobis distance of the position
        [-]; None: the 99 % point of chi-square with the position's dimension (2 or 3)
    coast_s : how long a fused track without contributors is predicted and kept [s]
    """

    kind: Literal["measurement", "covariance_intersection"] = "measurement"
    gate: float | None = Field(None, gt=0)
    coast_s: float = Field(3.0, ge=0)


class TrackerConfig(Strict):
    """Tracker parameters (paper Table params, EKF rows; Sec. EKF xApp Integration).

    Beyond the paper's tracker (all off by default):

    associator : "hungarian" (the paper's gated GNN) or "jpda" (every gated detection of a
        pair updates a track, weighted by its association probability; gated detections never
        start tracks)
    spawn_suppression : a detection inside the validation gate of a live track's prediction
        (``d2 <= spawn_gate``) starts no track even when no track took it
    spawn_gate : that gate on ``d2``; None: ``gate``
    stitching : :class:`StitchingConfig` (requires ``id_policy: unique``: a pool slot is not an
        identity)
    fusion : :class:`FusionConfig`, read only when the run has several cells
    """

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
    associator: Literal["hungarian", "jpda"] = "hungarian"
    jpda: JPDAConfig = JPDAConfig()
    spawn_suppression: bool = False
    spawn_gate: float | None = Field(None, gt=0)
    stitching: StitchingConfig = StitchingConfig()
    fusion: FusionConfig = FusionConfig()

    @model_validator(mode="after")
    def _stitching_needs_unique_ids(self):
        if self.stitching.enabled and self.id_policy != "unique":
            raise FieldError("id_policy", self.id_policy, "'unique' when stitching.enabled (a reused pool slot "
                             "cannot carry an identity across a gap)")
        return self

"""The resolved configuration of one run, and the slices each stage receives."""

from __future__ import annotations

from pydantic import Field, model_validator

from .base import Strict
from .radio import Numerology, RadioConfig, SrsConfig
from .scenario import ChannelConfig, GnbConfig, ImpairmentConfig, TargetConfig, UeConfig
from .sensing import SensingConfig
from .tracker import TrackerConfig


class MetricsConfig(Strict):
    """What ``isac aggregate`` computes for the runs of a campaign.

    families : names in the metric-family registry (``isac_cli.metrics.registry``)
    on_target_range_cells, on_target_rate_cells : a detection is on target within this many
        range resolution cells ``c / B_SRS`` and range-rate cells ``lambda / T_CPI`` of truth
    ospa_cutoff_m : OSPA / GOSPA cut-off c [m]
    """

    families: list[str] = ["measurement", "tracking"]
    on_target_range_cells: float = Field(2.0, gt=0)
    on_target_rate_cells: float = Field(4.0, gt=0)
    ospa_cutoff_m: float = Field(20.0, gt=0)


class ScenarioConfig(Strict):
    """What the channel stage needs: radio, SRS, geometry, targets, channel and impairments."""

    radio: RadioConfig = RadioConfig()
    srs: SrsConfig = SrsConfig()
    gnb: GnbConfig = GnbConfig()
    ues: list[UeConfig] = Field(min_length=1)
    targets: list[TargetConfig] = []
    channel: ChannelConfig = ChannelConfig()
    impairments: ImpairmentConfig = ImpairmentConfig()
    num_cpi: int | None = Field(None, gt=0)
    blind_zone_bistatic_angle_deg: float = Field(150.0, gt=0, le=180)

    @model_validator(mode="after")
    def _phase_offsets_match_array(self):
        ph = self.impairments.rx_phase_offsets_deg
        n = self.gnb.array.num_rows * self.gnb.array.num_cols
        if ph is not None and len(ph) != n:
            raise ValueError(f"impairments.rx_phase_offsets_deg has {len(ph)} entries; the gNB array has {n} elements")
        return self

    @model_validator(mode="after")
    def _distinct_combs(self):
        offs = [u.comb_offset for u in self.ues]
        if any(o >= self.srs.comb for o in offs):
            raise ValueError(f"comb offsets {offs} must be below the comb size {self.srs.comb}")
        if len(set(offs)) != len(offs):
            raise ValueError(f"UEs share a comb offset {offs}; each pair needs its own comb")
        return self


SCENARIO_FIELDS = tuple(ScenarioConfig.model_fields)


class RunConfig(ScenarioConfig):
    """Everything one run needs apart from the seed (the resolved configuration)."""

    sensing: SensingConfig = SensingConfig()
    tracker: TrackerConfig = TrackerConfig()
    metrics: MetricsConfig = MetricsConfig()

    def scenario(self) -> ScenarioConfig:
        """The channel stage's slice."""
        return ScenarioConfig.model_validate(self.model_dump(include=set(SCENARIO_FIELDS)))

    def numerology(self) -> Numerology:
        return Numerology(self.radio, self.srs, self.sensing.num_range_bins, self.sensing.num_doppler_bins)

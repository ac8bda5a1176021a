"""The resolved configuration of one run, and the slices each stage receives."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import Field, model_validator

from ..constants import SC_PER_PRB
from .base import FieldError, Strict
from .c2 import C2Config
from .radio import Numerology, RadioConfig, SrsConfig
from .scenario import ChannelConfig, GnbConfig, ImpairmentConfig, TargetConfig, UeConfig
from .sensing import SensingConfig
from .tracker import TrackerConfig


class MetricsConfig(Strict):
    """Which metric families (and studies) score each run: one node per name, computed with the run.

    families : names in the metric-family registry (:data:`isac_cli.plugins.METRIC_FAMILIES`,
        declared by the campaign families)
    on_target_range_cells, on_target_rate_cells : a detection is on target within this many
        range resolution cells ``c / B_SRS`` and range-rate cells ``lambda / T_CPI`` of truth
    ospa_cutoff_m : OSPA / GOSPA cut-off c [m]
    """

    families: list[str] = ["measurement", "tracking"]
    on_target_range_cells: float = Field(2.0, gt=0)
    on_target_rate_cells: float = Field(4.0, gt=0)
    ospa_cutoff_m: float = Field(20.0, gt=0)


@dataclass(frozen=True)
class Gates:
    """Resolution-derived gates of the metrics (defaults: the paper's numerology).

    on_target_range_m, on_target_rate_mps : on-target window in excess range [m] and range
    rate [m/s]; sign_min_rate_mps : true |range rate| above which the sign is scored [m/s];
    ospa_cutoff_m : OSPA/GOSPA cut-off c [m].
    """

    on_target_range_m: float = 16.04
    on_target_rate_mps: float = 0.564
    sign_min_rate_mps: float = 0.0706
    ospa_cutoff_m: float = 20.0

    @classmethod
    def from_config(cls, cfg) -> "Gates":
        num, m = cfg.numerology(), cfg.metrics
        return cls(m.on_target_range_cells * num.range_resolution_m, m.on_target_rate_cells * num.doppler_resolution_mps,
                   num.doppler_bin_mps, m.ospa_cutoff_m)


class ScenarioConfig(Strict):
    """What the channel stage needs: radio, SRS, geometry, targets, channel and impairments.

    Derived values (properties; plain, not cached, so a ``model_copy(update=...)`` never
    carries a stale one): :attr:`resolved_num_cpi`, :attr:`bistatic_pairs`, :attr:`has_elevation`.
    """

    radio: RadioConfig = RadioConfig()
    srs: SrsConfig = SrsConfig()
    gnb: GnbConfig = GnbConfig()
    ues: list[UeConfig] = Field(min_length=1)
    targets: list[TargetConfig] = []
    channel: ChannelConfig = ChannelConfig()
    impairments: ImpairmentConfig = ImpairmentConfig()
    num_cpi: int | None = Field(None, gt=0)
    blind_zone_bistatic_angle_deg: float = Field(150.0, gt=0, le=180)

    @property
    def resolved_num_cpi(self) -> int | None:
        """CPIs of the run: ``num_cpi`` when given, else the shortest trajectory over T_CPI
        (None without targets: a target-absent run must state ``num_cpi``)."""
        if self.num_cpi is not None:
            return self.num_cpi
        if not self.targets:
            return None
        dur = min(t.trajectory.duration_s for t in self.targets)
        return int(np.floor(dur / (self.srs.period_s * self.srs.num_occasions) + 1e-9))

    @property
    def bistatic_pairs(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """``(p_gnb [3], p_ue [3])`` of every bistatic pair [m], indexed like ``pair``."""
        g = np.array(self.gnb.position_m, float)
        return [(g.copy(), np.array(u.position_m, float)) for u in self.ues]

    @property
    def has_elevation(self) -> bool:
        """Whether the gNB array has a vertical aperture (more than one row): elevation is measured."""
        return self.gnb.array.num_rows > 1

    @model_validator(mode="after")
    def _phase_offsets_match_array(self):
        ph = self.impairments.rx_phase_offsets_deg
        n = self.gnb.array.num_rows * self.gnb.array.num_cols
        if ph is not None and len(ph) != n:
            raise FieldError("impairments.rx_phase_offsets_deg", ph, f"{n} entries, one per gNB array element")
        return self

    @model_validator(mode="after")
    def _tones_fit_band(self):
        s, nprb = self.srs, self.radio.num_prb
        if s.num_tones * s.comb > nprb * SC_PER_PRB:
            raise FieldError("srs.num_tones", s.num_tones, f"at most {nprb * SC_PER_PRB // s.comb} comb-{s.comb} tones "
                             f"in radio.num_prb = {nprb} PRB")
        return self

    @model_validator(mode="after")
    def _distinct_combs(self):
        first: dict[int, int] = {}
        for j, u in enumerate(self.ues):
            if u.comb_offset >= self.srs.comb:
                raise FieldError(f"ues.{j}.comb_offset", u.comb_offset, f"an offset below the comb size srs.comb = "
                                 f"{self.srs.comb}")
            if u.comb_offset in first:
                i = first[u.comb_offset]
                raise FieldError(f"ues.{j}.comb_offset", u.comb_offset,
                                 f"a comb offset no other UE uses (ues.{i} {self.ues[i].name!r} has it; "
                                 "each pair needs its own comb)")
            first[u.comb_offset] = j
        return self

    @model_validator(mode="after")
    def _unique_names(self):
        for key, items in (("ues", self.ues), ("targets", self.targets)):
            seen: dict[str, int] = {}
            for j, it in enumerate(items):
                if it.name in seen:
                    raise FieldError(f"{key}.{j}.name", it.name, f"a unique name ({key}.{seen[it.name]} has it)")
                seen[it.name] = j
        return self


SCENARIO_FIELDS = tuple(ScenarioConfig.model_fields)


class RunConfig(ScenarioConfig):
    """Everything one run needs apart from the seed (the resolved configuration)."""

    sensing: SensingConfig = SensingConfig()
    tracker: TrackerConfig = TrackerConfig()
    metrics: MetricsConfig = MetricsConfig()
    c2: C2Config = C2Config()

    def scenario(self) -> ScenarioConfig:
        """The channel stage's slice."""
        return ScenarioConfig.model_validate(self.model_dump(include=set(SCENARIO_FIELDS)))

    def numerology(self) -> Numerology:
        return Numerology(self.radio, self.srs, self.sensing.num_range_bins, self.sensing.num_doppler_bins)

    @property
    def gates(self) -> Gates:
        """The metrics' on-target gates from this run's numerology (:class:`Gates`)."""
        return Gates.from_config(self)

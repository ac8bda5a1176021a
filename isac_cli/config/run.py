"""The resolved configuration of one run, and the slices each stage receives."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import Field, model_validator

from ..constants import SC_PER_PRB
from .base import FieldError, Strict
from .c2 import C2Config
from .radio import Numerology, RadioConfig, SrsConfig
from .scenario import CellConfig, ChannelConfig, GnbConfig, ImpairmentConfig, TargetConfig, UeConfig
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
    cells: list[CellConfig] = Field([], max_length=2)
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
    def cell_list(self) -> list[CellConfig]:
        """Every cell, the first (``gnb`` + ``ues``) then ``cells``; pairs are numbered through
        them in this order (cell 0's UEs, then cell 1's, ...)."""
        return [CellConfig(gnb=self.gnb, ues=self.ues), *self.cells]

    def cell_scenarios(self) -> list["ScenarioConfig"]:
        """One single-cell scenario per cell (its gNB and UEs; radio, targets, channel and
        impairments shared). The first is this scenario without ``cells``."""
        base = self.model_copy(update={"cells": []})
        return [base] + [base.model_copy(update={"gnb": c.gnb, "ues": c.ues}) for c in self.cells]

    @property
    def pair_cells(self) -> list[int]:
        """The cell of every pair, indexed like ``pair``."""
        return [i for i, c in enumerate(self.cell_list) for _ in c.ues]

    @property
    def bistatic_pairs(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """``(p_gnb [3], p_ue [3])`` of every bistatic pair [m], indexed like ``pair``."""
        return [(np.array(c.gnb.position_m, float), np.array(u.position_m, float))
                for c in self.cell_list for u in c.ues]

    @property
    def pair_yaw_rad(self) -> list[float]:
        """Boresight yaw of each pair's gNB [rad], indexed like ``pair``."""
        return [float(np.radians(c.gnb.yaw_deg)) for c in self.cell_list for _ in c.ues]

    @property
    def has_elevation(self) -> bool:
        """Whether the gNB array has a vertical aperture (more than one row): elevation is measured."""
        return self.gnb.array.num_rows > 1

    @model_validator(mode="after")
    def _cells_consistent(self):
        if not self.cells:
            return self
        names = {self.gnb.name: "gnb.name"}
        ue_names = {u.name: f"ues.{j}" for j, u in enumerate(self.ues)}
        for i, c in enumerate(self.cells):
            where = f"cells.{i}"
            if c.gnb.name in names:
                raise FieldError(f"{where}.gnb.name", c.gnb.name, f"a cell name of its own ({names[c.gnb.name]} has it)")
            names[c.gnb.name] = f"{where}.gnb.name"
            if (c.gnb.array.num_rows > 1) != self.has_elevation:
                raise FieldError(f"{where}.gnb.array.num_rows", c.gnb.array.num_rows,
                                 f"{'more than one row' if self.has_elevation else '1'} like gnb.array (every cell "
                                 "measures elevation, or none does)")
            ph = self.impairments.rx_phase_offsets_deg
            n = c.gnb.array.num_rows * c.gnb.array.num_cols
            if ph is not None and len(ph) != n:
                raise FieldError("impairments.rx_phase_offsets_deg", ph, f"{n} entries, one per element of every "
                                 f"cell's array ({where}.gnb.array has {n})")
            for j, u in enumerate(c.ues):
                if u.name in ue_names:
                    raise FieldError(f"{where}.ues.{j}.name", u.name, f"a unique UE name ({ue_names[u.name]} has it)")
                ue_names[u.name] = f"{where}.ues.{j}"
        if len(self.pair_cells) > 256:
            raise FieldError("cells", len(self.pair_cells), "at most 256 pairs in all (the report's u8 pair id)")
        if self.channel.tracer != "analytic" and any(c.gnb.yaw_deg for c in self.cell_list):
            raise FieldError("channel.tracer", self.channel.tracer, "tracer: analytic for a rotated gNB (yaw_deg "
                             "other than 0 is not passed to the other tracers' arrays)")
        return self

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
        # within each cell (its gNB hears only its own UEs): offsets below the comb, one per UE
        for where, ues in [("", self.ues)] + [(f"cells.{i}.", c.ues) for i, c in enumerate(self.cells)]:
            first: dict[int, int] = {}
            for j, u in enumerate(ues):
                if u.comb_offset >= self.srs.comb:
                    raise FieldError(f"{where}ues.{j}.comb_offset", u.comb_offset, f"an offset below the comb size "
                                     f"srs.comb = {self.srs.comb}")
                if u.comb_offset in first:
                    i = first[u.comb_offset]
                    raise FieldError(f"{where}ues.{j}.comb_offset", u.comb_offset,
                                     f"a comb offset no other UE uses ({where}ues.{i} {ues[i].name!r} has it; "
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

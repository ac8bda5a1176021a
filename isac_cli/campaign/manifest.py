"""Campaign manifest schema (pydantic v2).

A manifest names a scene file and seeds, gives the run configuration at top level (radio,
SRS, gNB array, UEs, targets, channel, impairments, sensing, tracker) and a set of named
configurations, each a (possibly empty) override merged over the top-level values. Unknown
keys are errors everywhere.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..channel.scene import Scene
from ..phy.pipeline import SensingConfig
from ..tracking.xapp import TrackerConfig

Vec3 = tuple[float, float, float]


class ManifestError(Exception):
    """A bad manifest: one line naming the file, field path, value and expectation."""


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class RadioConfig(Strict):
    carrier_hz: float = Field(3319.68e6, gt=0)
    scs_hz: float = Field(30e3, gt=0)
    num_prb: int = Field(106, gt=0)
    ue_tx_power_dbm: float = 23.0
    gnb_noise_figure_db: float = Field(5.0, ge=0)
    noise_bandwidth_hz: float = Field(38.16e6, gt=0)
    interference_margin_db: float = Field(0.0, ge=0)


class SrsConfig(Strict):
    num_tones: int = Field(624, gt=0)
    comb: Literal[2, 4] = 2
    period_s: float = Field(10e-3, gt=0)
    num_occasions: int = Field(64, gt=1)
    sequence_group: int = Field(0, ge=0, le=29)


class ArrayConfig(Strict):
    kind: Literal["ula", "upa"] = "ula"
    num_rows: int = Field(1, ge=1)
    num_cols: int = Field(4, ge=1)
    spacing_wavelengths: float = Field(0.5, gt=0)

    @model_validator(mode="after")
    def _shape(self):
        if self.kind == "ula" and self.num_rows != 1:
            raise ValueError("a ULA has num_rows = 1; use kind: upa for a planar array")
        return self


class GnbConfig(Strict):
    position_m: Vec3 = (-75.0, 0.0, 10.0)
    array: ArrayConfig = ArrayConfig()


class UeConfig(Strict):
    name: str
    position_m: Vec3
    comb_offset: int = Field(0, ge=0)
    cyclic_shift: int = Field(0, ge=0, le=7)
    num_tx_ports: int = Field(1, ge=1, le=4)


class TransitConfig(Strict):
    kind: Literal["transit"] = "transit"
    start_m: Vec3
    end_m: Vec3
    speed_mps: float = Field(gt=0)


class HoverConfig(Strict):
    kind: Literal["hover"] = "hover"
    centre_m: Vec3
    sigma_v_mps: float = Field(0.3, ge=0)
    tau_s: float = Field(2.0, gt=0)
    duration_s: float = Field(gt=0)
    seed: int = 0


class RcsConfig(Strict):
    """Target RCS: ``explicit`` (rcs_dbsm) or ``sphere`` (pi r^2 S^2)."""

    kind: Literal["explicit", "sphere"] = "explicit"
    rcs_dbsm: float | None = None
    radius_m: float | None = Field(None, gt=0)
    scattering_coefficient: float = Field(0.9, gt=0, le=1)
    note: str = ""

    @model_validator(mode="after")
    def _complete(self):
        if self.kind == "explicit" and self.rcs_dbsm is None:
            raise ValueError("kind: explicit needs rcs_dbsm")
        if self.kind == "sphere" and self.radius_m is None:
            raise ValueError("kind: sphere needs radius_m")
        return self


class TargetConfig(Strict):
    name: str
    trajectory: Annotated[Union[TransitConfig, HoverConfig], Field(discriminator="kind")]
    rcs: RcsConfig


class OutputStageConfig(Strict):
    kind: Literal["none", "agc", "pinned"] = "agc"
    headroom_db: float = Field(12.0, ge=0)
    gain_db: float = 0.0


class ChannelConfig(Strict):
    tracer: Literal["analytic", "sionna"] = "analytic"  # sionna: optional extra isac[sionna]
    fidelity: Literal["estimate", "waveform"] = "estimate"
    num_static_taps: int = Field(2, ge=0)
    output_stage: OutputStageConfig = OutputStageConfig()


class ImpairmentConfig(Strict):
    """Receiver impairments, all off by default; ``profile`` is a label recorded with the run.

    cfo_hz : residual carrier-frequency offset, a phase ramp over the occasions [Hz]
    cfo_random_phase : a random common phase per CPI and UE
    timing_offset_s : error of the uplink timing reference (the direct-path arrival the gNB
        locks to) [s]; every excess delay is measured short by this amount
    rx_phase_offsets_deg : static phase of each gNB receive chain (uncalibrated array) [deg]
    cpi_drop_probability : probability that a CPI's SRS estimates never reach the sensing
        stage (the whole CPI is lost), drawn per CPI from the run seed
    """

    profile: str = "ideal"
    cfo_hz: float = 0.0
    cfo_random_phase: bool = True
    timing_offset_s: float = 0.0
    rx_phase_offsets_deg: list[float] | None = None
    cpi_drop_probability: float = Field(0.0, ge=0.0, lt=1.0)


class RunConfig(Strict):
    """Everything one run needs apart from the seed (the resolved configuration)."""

    radio: RadioConfig = RadioConfig()
    srs: SrsConfig = SrsConfig()
    gnb: GnbConfig = GnbConfig()
    ues: list[UeConfig] = Field(min_length=1)
    targets: list[TargetConfig] = []
    channel: ChannelConfig = ChannelConfig()
    impairments: ImpairmentConfig = ImpairmentConfig()
    num_cpi: int | None = Field(None, gt=0)
    blind_zone_bistatic_angle_deg: float = Field(150.0, gt=0, le=180)
    sensing: SensingConfig = SensingConfig()
    tracker: TrackerConfig = TrackerConfig()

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


class CampaignHeader(Strict):
    campaign: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    scene: str
    seeds: list[int] = Field(min_length=1)
    configurations: dict[str, dict[str, Any] | None] = Field(min_length=1)
    notes: dict[str, str] = {}

    @field_validator("configurations")
    @classmethod
    def _names(cls, v):
        import re

        for k in v:
            if not re.fullmatch(r"[A-Za-z0-9_.-]+", k):
                raise ValueError(f"configuration name {k!r} must be [A-Za-z0-9_.-]+")
        return v


HEADER_KEYS = set(CampaignHeader.model_fields)


def deep_merge(base: dict, override: dict | None) -> dict:
    """Recursive dict merge; lists and scalars in ``override`` replace."""
    out = copy.deepcopy(base)
    for k, v in (override or {}).items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _first_error(path: Path, exc: ValidationError, prefix: str = "") -> ManifestError:
    e = exc.errors()[0]
    loc = ".".join(str(p) for p in e["loc"] if not str(p).startswith("function-after"))
    field = prefix + loc if loc else prefix.rstrip(".") or "(top level)"
    value = e.get("input")
    if isinstance(value, dict):
        value = "{...}"
    msg = e["msg"]
    if e["type"] == "extra_forbidden":
        msg = "no such field (unknown key)"
    return ManifestError(f"{path}: {field}: got {value!r}; expected: {msg}")


class Campaign:
    """A validated manifest: header, scene and one RunConfig per configuration."""

    def __init__(self, path: Path, header: CampaignHeader, scene: Scene, scene_path: Path,
                 configs: dict[str, RunConfig], raw: dict):
        self.path, self.header, self.scene, self.scene_path = path, header, scene, scene_path
        self.configs, self.raw = configs, raw

    @property
    def name(self) -> str:
        return self.header.campaign

    def runs(self):
        """(configuration, seed) pairs, configurations in manifest order."""
        return [(c, s) for c in self.configs for s in self.header.seeds]


def load_campaign(path: str | Path) -> Campaign:
    """Read and validate a campaign manifest; raise :class:`ManifestError` on any problem."""
    path = Path(path)
    if not path.is_file():
        raise ManifestError(f"{path}: file not found")
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ManifestError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(raw, dict):
        raise ManifestError(f"{path}: (top level): got {type(raw).__name__}; expected a mapping")
    head = {k: v for k, v in raw.items() if k in HEADER_KEYS}
    body = {k: v for k, v in raw.items() if k not in HEADER_KEYS}
    try:
        header = CampaignHeader.model_validate(head)
    except ValidationError as exc:
        raise _first_error(path, exc) from None
    scene_path = (path.parent / header.scene).resolve()
    if not scene_path.is_file():
        raise ManifestError(f"{path}: scene: got {header.scene!r}; expected an existing scene file "
                            f"(looked for {scene_path})")
    try:
        scene = Scene.model_validate(yaml.safe_load(scene_path.read_text()))
    except ValidationError as exc:
        raise _first_error(scene_path, exc) from None
    try:
        RunConfig.model_validate(body)
    except ValidationError as exc:
        raise _first_error(path, exc) from None
    configs = {}
    for name, override in header.configurations.items():
        try:
            configs[name] = RunConfig.model_validate(deep_merge(body, override))
        except ValidationError as exc:
            raise _first_error(path, exc, prefix=f"configurations.{name}.") from None
        if configs[name].channel.tracer == "sionna":
            from ..channel.sionna_backend import available

            ok, why = available()
            if not ok:
                raise ManifestError(f"{path}: configurations.{name}.channel.tracer: got 'sionna'; expected an "
                                    f"installed backend ({why})")
    return Campaign(path, header, scene, scene_path, configs, raw)

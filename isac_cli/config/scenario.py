"""Scenario configuration: gNB array, UEs, targets, channel and receiver impairments."""

from __future__ import annotations

import numpy as np

from functools import lru_cache
from pathlib import Path
from typing import Annotated, ClassVar, Literal, Union

from pydantic import Field, model_validator

from ..yamlio import load_yaml
from .base import FieldError, FiniteFloat, KeyNeutral, Seed, Strict, Vec3


class ArrayConfig(Strict):
    kind: Literal["ula", "upa"] = "ula"
    num_rows: int = Field(1, ge=1)
    num_cols: int = Field(4, ge=1)
    spacing_wavelengths: float = Field(0.5, gt=0)

    @model_validator(mode="after")
    def _shape(self):
        if self.kind == "ula" and self.num_rows != 1:
            raise FieldError("num_rows", self.num_rows, "1 for kind: ula (use kind: upa for a planar array)")
        return self


class GnbConfig(Strict):
    """One gNB: array phase centre [m], array, and boresight.

    yaw_deg : boresight azimuth in the ENU frame, from +x towards +y [deg]. The ULA's axis is
        boresight + 90 deg (yaw 0: boresight +x, ULA along +y, DESIGN.md's frame); the gNB reports
        azimuth in its own array frame, ``atan2`` of the direction rotated by ``-yaw``.
    name : the cell's name (its E2 node in ``isac live``)
    """

    position_m: Vec3 = (-75.0, 0.0, 10.0)
    array: ArrayConfig = ArrayConfig()
    yaw_deg: float = Field(0.0, ge=-180.0, le=180.0)
    name: str = "gnb1"


class UeConfig(Strict):
    name: str
    position_m: Vec3
    comb_offset: int = Field(0, ge=0)
    cyclic_shift: int = Field(0, ge=0, le=7)
    num_tx_ports: int = Field(1, ge=1, le=4)


class CellConfig(Strict):
    """A further cell beside the run's first (``gnb`` + ``ues``): its gNB and the UEs whose SRS it
    hears, each UE one more bistatic pair. Cells do not hear each other's UEs (their SRS
    resources are taken as orthogonal: no inter-cell interference is modelled)."""

    gnb: GnbConfig
    ues: list[UeConfig] = Field(min_length=1)


class TransitConfig(Strict):
    kind: Literal["transit"] = "transit"
    start_m: Vec3
    end_m: Vec3
    speed_mps: float = Field(gt=0)

    @property
    def duration_s(self) -> float:
        """Time from start to end [s]."""
        return float(np.linalg.norm(np.subtract(self.end_m, self.start_m)) / self.speed_mps)

    @model_validator(mode="after")
    def _has_length(self):
        if self.start_m == self.end_m:
            raise FieldError("end_m", list(self.end_m), "an end point other than start_m (a zero-length transit "
                             "has no direction and no duration)")
        return self


class HoverConfig(Strict):
    kind: Literal["hover"] = "hover"
    centre_m: Vec3
    sigma_v_mps: float = Field(0.3, ge=0)
    tau_s: float = Field(2.0, gt=0)
    duration_s: float = Field(gt=0)
    seed: Seed = 0


class WaypointsConfig(Strict):
    """Piecewise-linear path through ``points_m`` at constant ``speed_mps``: turns, climbs and
    descents (a leg's z may change). Past the last point the last leg continues, as a transit does."""

    kind: Literal["waypoints"] = "waypoints"
    points_m: list[Vec3] = Field(min_length=2, max_length=64)
    speed_mps: float = Field(gt=0)

    @property
    def length_m(self) -> float:
        return float(np.linalg.norm(np.diff(np.asarray(self.points_m, float), axis=0), axis=1).sum())

    @property
    def duration_s(self) -> float:
        """Time from the first point to the last [s]."""
        return self.length_m / self.speed_mps

    @model_validator(mode="after")
    def _legs_have_length(self):
        p = np.asarray(self.points_m, float)
        short = np.flatnonzero(np.linalg.norm(np.diff(p, axis=0), axis=1) == 0)
        if len(short):
            i = int(short[0])
            raise FieldError(f"points_m.{i + 1}", list(self.points_m[i + 1]), f"a point other than points_m.{i} (a "
                             "zero-length leg has no direction)")
        return self


class RandomPathConfig(Strict):
    """A seeded random waypoint path of fixed ``duration_s`` (its own seed stream, independent
    of the run's seed).

    ``num_turns + 2`` points drawn uniformly in the box ``area_m`` (x, y) x ``altitude_m`` (z),
    flown at the constant speed that takes ``duration_s``; a draw with a leg shorter than
    ``min_leg_m`` or a speed outside ``speed_mps`` is drawn again (:meth:`points`, SeedSequence
    ``(seed, attempt)``). ``min_separation_m``: the whole draw is repeated with the next attempt
    while the path comes closer than this to any target listed before it
    (:func:`isac_cli.channel.kinematics.make_trajectories`). ``isac validate`` checks that
    ``2 max(speed_mps)`` (the largest bistatic range rate any geometry gives) stays within the
    unambiguous range rate lambda PRF / 2. A fixed duration gives every draw the same CPIs.
    """

    kind: Literal["random"] = "random"
    seed: Seed = 0
    duration_s: float = Field(gt=0)
    area_m: tuple[tuple[FiniteFloat, FiniteFloat], tuple[FiniteFloat, FiniteFloat]]
    altitude_m: tuple[FiniteFloat, FiniteFloat] = (30.0, 120.0)
    speed_mps: tuple[FiniteFloat, FiniteFloat] = (1.0, 2.0)  # 2 x 2 m/s within the default +-4.5 m/s
    num_turns: int = Field(1, ge=0, le=8)
    min_leg_m: float = Field(10.0, gt=0)
    min_separation_m: float = Field(0.0, ge=0)

    MAX_DRAWS: ClassVar[int] = 10_000

    @model_validator(mode="after")
    def _ranges(self):
        for name in ("altitude_m", "speed_mps"):
            lo, hi = getattr(self, name)
            if not lo <= hi:
                raise FieldError(name, [lo, hi], "[low, high] with low <= high")
        if self.speed_mps[0] <= 0:
            raise FieldError("speed_mps", list(self.speed_mps), "speeds > 0 m/s")
        for i, (lo, hi) in enumerate(self.area_m):
            if not lo < hi:
                raise FieldError(f"area_m.{i}", [lo, hi], "[low, high] with low < high")
        box = np.array([hi - lo for lo, hi in (*self.area_m, self.altitude_m)])
        longest = float(np.linalg.norm(box)) * (self.num_turns + 1)
        if self.min_leg_m * (self.num_turns + 1) > self.speed_mps[1] * self.duration_s or \
                longest < self.speed_mps[0] * self.duration_s:
            raise FieldError("duration_s", self.duration_s, f"a duration a path of {self.num_turns + 1} leg(s) in the "
                             f"box can take at {list(self.speed_mps)} m/s (legs >= {self.min_leg_m:g} m, each at most "
                             f"the box diagonal {float(np.linalg.norm(box)):.4g} m)")
        return self

    def points(self, attempt: int = 0) -> tuple[np.ndarray, float]:
        """``(points [num_turns + 2, 3] [m], speed [m/s])`` of draw ``attempt``."""
        rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(0x7A7, attempt)))
        lo = np.array([self.area_m[0][0], self.area_m[1][0], self.altitude_m[0]])
        hi = np.array([self.area_m[0][1], self.area_m[1][1], self.altitude_m[1]])
        for _ in range(self.MAX_DRAWS):
            p = rng.uniform(lo, hi, size=(self.num_turns + 2, 3))
            legs = np.linalg.norm(np.diff(p, axis=0), axis=1)
            v = float(legs.sum() / self.duration_s)
            if legs.min() >= self.min_leg_m and self.speed_mps[0] <= v <= self.speed_mps[1]:
                return p, v
        raise ValueError(f"random path (seed {self.seed}): no draw in {self.MAX_DRAWS} with legs >= "
                         f"{self.min_leg_m:g} m and a speed in {list(self.speed_mps)} m/s over {self.duration_s:g} s; "
                         "widen speed_mps or the box, or shorten the duration")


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
            raise FieldError("rcs_dbsm", None, "a value [dBsm] for kind: explicit")
        if self.kind == "sphere" and self.radius_m is None:
            raise FieldError("radius_m", None, "a sphere radius [m] for kind: sphere")
        return self


class TargetConfig(Strict):
    name: str
    trajectory: Annotated[Union[TransitConfig, HoverConfig, WaypointsConfig, RandomPathConfig],
                          Field(discriminator="kind")]
    rcs: RcsConfig


class OutputStageConfig(Strict):
    """The emulator's analogue-to-wire step (paper Sec. Sionna RT Channel Emulation).

    kind : ``agc`` (headroom-safe gain capped by the running peak), ``pinned`` (fixed gain),
        ``none`` (no quantisation)
    headroom_db : AGC: the running peak sits this far below full scale [dB]
    gain_db : pinned gain [dB re 1 LSB per sqrt(mW) of the orthonormal-IFFT sample units]
    bits : I/Q word length of the wire format (the paper's 16-bit)
    """

    kind: Literal["none", "agc", "pinned"] = "agc"
    headroom_db: float = Field(12.0, ge=0)
    gain_db: float = 0.0
    bits: int = Field(16, ge=2, le=16)


class UplinkConfig(Strict):
    """The loaded link: TDD slot grid, PUSCH beside the SRS, scheduler and link adaptation.

    Carried by the first UE (``ues[0]``); see :mod:`isac_cli.channel.scheduler`.

    tdd_pattern : slots of one TDD periodicity (``D``/``S``/``U``); the paper's Table params
        "DDDDDDSUU (7+2 per 5 ms)" read as 7 D + 1 S + 2 U = 10 slots of 0.5 ms
    srs_slot : slot of the 10 ms SRS period carrying the SRS (None: its last ``U`` slot)
    srs_symbol : SRS symbol ``l0 = 13 - l_offset`` (TS 38.211 clause 6.4.1.4.1)
    dmrs_additional_position, dmrs_type_a_position : PUSCH DM-RS (TS 38.211 Table
        6.4.1.1.3-3); pos2 is TS 38.331's value when dmrs-AdditionalPosition is absent
    mcs_table : ``qam64`` (TS 38.214 Table 5.1.3.1-1, mcs-Table absent) or ``qam256`` (-2)
    offered_rate_mbps : constant-bit-rate user-plane flow (0: idle link) [Mbit/s]
    packet_bytes : its packet size [byte]
    prb_policy : ``full_band`` (all PRBs, lowest sufficient MCS) or ``buffer`` (outer-loop
        MCS, fewest PRBs)
    max_prb : PRBs a data grant may use (None: every PRB of the carrier)
    bler_target, olla_step_db : outer-loop link adaptation target and NACK step [dB]
    min_grant_prb, min_grant_mcs, min_grant_period_s : minimum grant after this long without
        one (OpenAirInterface defaults: 5 PRB, ulsch_max_frame_inactivity 10 frames; MCS 0
        as the paper reports for the idle link)
    signalling_bits : MAC control per TB (short BSR + subheader, TS 38.321 6.1.2 / 6.1.3.1)
    pusch_samples : ``model`` (peak of the PUSCH symbols drawn from the Gaussian law) or
        ``exact`` (the PUSCH symbols generated, QAM payload from the seeded stream; slow)
    """

    tdd_pattern: str = Field("DDDDDDDSUU", pattern=r"^[DSU]+$")
    srs_slot: int | None = Field(None, ge=0)
    srs_symbol: int = Field(13, ge=8, le=13)
    dmrs_additional_position: int = Field(2, ge=0, le=3)
    dmrs_type_a_position: Literal[2, 3] = 2
    mcs_table: Literal["qam64", "qam256"] = "qam64"
    offered_rate_mbps: float = Field(0.0, ge=0)
    packet_bytes: int = Field(1500, gt=0)
    prb_policy: Literal["full_band", "buffer"] = "full_band"
    max_prb: int | None = Field(None, gt=0)
    bler_target: float = Field(0.1, gt=0, lt=1)
    olla_step_db: float = Field(0.5, gt=0)
    min_grant_prb: int = Field(5, gt=0)
    min_grant_mcs: int = Field(0, ge=0)
    min_grant_period_s: float = Field(0.1, gt=0)
    signalling_bits: int = Field(16, ge=0, le=24)
    pusch_samples: Literal["model", "exact"] = "model"


class ChannelConfig(Strict):
    # a name in the tracer registry (isac_cli.channel.tracer.TRACERS); checked at manifest load.
    # "sionna" is the optional extra isac[sionna].
    tracer: str = "analytic"
    fidelity: Literal["estimate", "waveform"] = "estimate"
    num_static_taps: int = Field(2, ge=0)
    output_stage: OutputStageConfig = OutputStageConfig()
    uplink: UplinkConfig | None = None  # None: SRS only (no PUSCH, no link)


PROFILES_DIR = Path(__file__).with_name("profiles")


#: configuration fields (dotted) a profile twin may hold at its own value: what a receiver's own
#: calibration learns (the CFAR offset on the profile's target-absent seeds); a twin is otherwise
#: its configuration with only the profile's impairments put over it
TWIN_CALIBRATION_FIELDS = ("sensing.cfar.offset_db",)


def impairment_profiles() -> list[str]:
    """Names of the impairment profiles: the parameter sets ``isac_cli/config/profiles/<name>.yaml``."""
    return sorted(p.stem for p in PROFILES_DIR.glob("*.yaml"))


@lru_cache(maxsize=None)
def impairment_profile(name: str) -> dict:
    """A profile file: ``{"profile", "description", "parameters": {field: value}, "sources": {field: text}}``."""
    data = load_yaml((PROFILES_DIR / f"{name}.yaml").read_text()) or {}
    return {"profile": name, "description": data.get("description", ""),
            "parameters": dict(data.get("parameters") or {}), "sources": dict(data.get("sources") or {})}


#: ImpairmentConfig fields omitted from its dump (and so from every stage key) at their default
KEY_NEUTRAL_DEFAULTS = ("static_return_loss_db", "echo_diffuse_fraction", "echo_speckle_period")


class ImpairmentConfig(KeyNeutral):
    """Receiver impairments. ``profile`` names a parameter set (``ideal``: all off; ``testbed``: the
    receiver effects of the paper's text, :func:`impairment_profile`); the profile's parameters
    fill every field the manifest does not state, so explicit values override the profile.

    cfo_hz : residual carrier-frequency offset, a phase ramp over the occasions [Hz]
    cfo_random_phase : a random common phase per CPI and UE
    timing_offset_s : error of the uplink timing reference (the direct-path arrival the gNB
        locks to) [s]; every excess delay is measured short by this amount
    rx_phase_offsets_deg : static phase of each gNB receive chain (uncalibrated array) [deg]
    cpi_drop_probability : probability that a CPI's SRS estimates never reach the sensing
        stage (the whole CPI is lost), drawn per CPI from the run seed
    timing_cpi_sigma_s : std of a per-CPI timing-reference error, held over the CPI [s]
    timing_jitter_sigma_s : std of white per-occasion timing jitter [s]
    sampling_clock_offset_ppm : sampling-clock offset: the reference drifts by
        ``1e-6 ppm (t - t_mid)`` within each CPI [ppm]
    phase_noise_sigma_deg : std of a white common phase error per occasion [deg]
    cfo_jitter_sigma_hz : std of a residual CFO redrawn per occasion (random-walk phase) [Hz]
    static_return_loss_db : attenuation of the static return (direct path and ground taps) in the
        estimate [dB]; a candidate mechanism only (cand_capture, issue 23), 0 in every published
        profile
    echo_diffuse_fraction : share of each echo's power [0, 1] that is redrawn at every SRS
        occasion and receive element as zero-mean complex Gaussian speckle (the Monte-Carlo
        diffuse rays of a ray-traced diffuse sphere, re-solved per step); a candidate mechanism
        only (cand_speckle, cand_speckle_cpi; issue 23), 0 in every published profile
    echo_speckle_period : how long one speckle draw holds: ``occasion`` (redrawn every SRS
        occasion, cand_speckle) or ``cpi`` (one draw per element held over the CPI, the echo
        re-solved once per CPI: coherent in slow time, decorrelated across the array;
        cand_speckle_cpi)
    rx_gain_sigma_db, rx_phase_sigma_deg : std of each receive chain's static gain [dB] and
        phase [deg] error, drawn once per run
    (mechanisms and closed forms: :mod:`isac_cli.channel.impairments`)
    """

    profile: str = "ideal"
    cfo_hz: float = 0.0
    cfo_random_phase: bool = True
    timing_offset_s: float = 0.0
    rx_phase_offsets_deg: list[float] | None = None
    cpi_drop_probability: float = Field(0.0, ge=0.0, lt=1.0)
    timing_cpi_sigma_s: float = Field(0.0, ge=0.0)
    timing_jitter_sigma_s: float = Field(0.0, ge=0.0)
    sampling_clock_offset_ppm: float = 0.0
    phase_noise_sigma_deg: float = Field(0.0, ge=0.0)
    cfo_jitter_sigma_hz: float = Field(0.0, ge=0.0)
    rx_gain_sigma_db: float = Field(0.0, ge=0.0)
    rx_phase_sigma_deg: float = Field(0.0, ge=0.0)
    static_return_loss_db: float = Field(0.0, ge=0.0)
    echo_diffuse_fraction: float = Field(0.0, ge=0.0, le=1.0)
    echo_speckle_period: Literal["occasion", "cpi"] = "occasion"

    key_neutral_fields: ClassVar[tuple[str, ...]] = KEY_NEUTRAL_DEFAULTS

    @model_validator(mode="before")
    @classmethod
    def _expand_profile(cls, data):
        if not isinstance(data, dict):
            return data
        name = data.get("profile", "ideal")
        names = impairment_profiles()
        if name not in names:
            raise FieldError("profile", name, f"one of {names} (parameter sets in isac_cli/config/profiles/; "
                             "state other values as explicit impairments fields)")
        return {**impairment_profile(name)["parameters"], **data}

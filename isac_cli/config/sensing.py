"""gNB sensing configuration (paper Table params, sensing rows)."""

from __future__ import annotations

from typing import ClassVar

from pydantic import Field, field_validator

from .base import KeyNeutral, Strict

MAX_REPORTED_DETECTIONS = 16  # the detection report's count field (paper Table report)


class CfarConfig(Strict):
    """CFAR detector: ``kind`` names a detector in ``isac_cli.phy.cfar.DETECTORS`` (ca, os, go).

    threshold_mode : "empirical" (multiplier ``10^(offset_db/10)`` alone, the paper's tracking
    operating point), "closed_form" (analytic alpha for ``pfa``) or "calibrated" (analytic
    alpha times ``10^(offset_db/10)``, an offset learned on target-absent data).

    calibration_seeds : provenance of ``offset_db``: the target-absent seeds it was learned on
    (paper Appendix Detector characterization). In a target-absent campaign the
    ``detector_pfa`` metric family treats these runs as the learning set and every other seed
    as held out; elsewhere it only records where the offset came from.
    """

    kind: str = "os"
    percentile: float = Field(75.0, gt=0, lt=100)
    guard_cells: tuple[int, int] = (14, 5)
    training_cells: tuple[int, int] = (28, 8)
    pfa: float = Field(1e-4, gt=0, lt=1)
    threshold_mode: str = Field("empirical", pattern="^(empirical|closed_form|calibrated)$")
    offset_db: float = 0.0
    calibration_seeds: list[int] = []


class SensingConfig(KeyNeutral):
    """Sensing parameters. Gates are in report units: excess range [m], |range rate| [m/s]."""

    clutter_rank: int = Field(1, ge=0)
    cfo_compensation: bool = True
    num_range_bins: int = Field(4096, gt=0)
    num_doppler_bins: int = Field(128, gt=0)
    range_window: str = "none"
    doppler_window: str = "hann"
    cfar: CfarConfig = CfarConfig()
    range_gate_m: tuple[float, float] = (0.0, 85.0)
    # per-pair range gates (pair order), each inside range_gate_m (which bounds the report's
    # fields); None: every pair uses range_gate_m (issue 23 part 4: a far UE's longer path need not
    # open the near pair's gate)
    pair_range_gates_m: list[tuple[float, float]] | None = None
    # (min, max) |range rate|; max None = the unambiguous lambda PRF / 2 of the radio config
    doppler_gate_mps: tuple[float, float | None] = (0.0, None)
    nms_range_radius_bins: int = Field(18, ge=0)
    nms_doppler_radius_bins: int | None = Field(None, ge=0)  # None: all Doppler bins
    # a kept peak near zero Doppler also suppresses the canceller's zero-Doppler image of itself
    # in its range neighbourhood and half-power beam (isac_cli.phy.nms.canceller_image_band);
    # matters only with a finite nms_doppler_radius_bins (the paper's NMS spans every Doppler bin)
    nms_image_band: bool = False
    keep_within_db: float | None = Field(20.0, gt=0)  # keep-strongest selectivity
    max_detections: int = Field(16, ge=0, le=MAX_REPORTED_DETECTIONS)
    gated_map: bool = True  # Doppler-transform only the gated range bins (+ CFAR margin)
    export_margins: bool = False  # histogram of 10 log10(P / statistic) over every gated cell
    # per CPI and pair, the N gated cells of largest raw CFAR margin 10 log10(P / statistic) (before
    # alpha), as cpi.parquet list columns cand_range_bin / cand_doppler_bin / cand_margin_db: every
    # threshold of a ROC sweep is then evaluated from one pass (paper App. Detector characterization)
    export_candidates: int = Field(0, ge=0, le=65536)
    subbin: str = Field("none", pattern="^(none|parabolic)$")  # range/Doppler peak interpolation
    rd_snapshot_cpis: list[int] = []  # CPIs whose range-Doppler power map is stored (figures)

    key_neutral_fields: ClassVar[tuple[str, ...]] = ("nms_image_band",)

    # one field each, so a bad value is reported against its own field (sensing.range_gate_m)
    @field_validator("range_gate_m")
    @classmethod
    def _range_gate(cls, v):
        lo, hi = v
        if not (0.0 <= lo < hi <= 10_000.0):
            raise ValueError("(min, max) with 0 <= min < max <= 10 km")
        return v

    @field_validator("pair_range_gates_m")
    @classmethod
    def _pair_gates(cls, v, info):
        outer = info.data.get("range_gate_m")
        if outer is None:  # range_gate_m itself failed; reported there
            return v
        lo, hi = outer
        for j, (plo, phi) in enumerate(v or ()):
            if not (lo <= plo < phi <= hi):
                raise ValueError(f"gate {j} ({plo}, {phi}): each a (min, max) inside range_gate_m {outer}")
        return v

    @field_validator("doppler_gate_mps")
    @classmethod
    def _doppler_gate(cls, v):
        dlo, dhi = v
        if dlo < 0 or (dhi is not None and dhi < dlo):
            raise ValueError("(min, max) magnitudes with 0 <= min <= max")
        return v

"""Tracker data types shared by the role components: the track, one pair's measurements, the row.

Stone Soup keeps its data types in ``stonesoup.types``; these are the few the xApp's components
pass between each other (paper Sec. Bistatic EKF Tracker).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..phy.sm_sens import DetectionReport
from .ekf import BistaticEKF
from .models import BistaticModel

# Columns of the ``tracks`` table, in the order :func:`track_row` writes them.
TRACK_COLUMNS = ["cpi", "t_s", "track", "status", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "cov_xx",
                 "cov_xy", "cov_yy", "cov", "nis", "detection", "pair", "bridged"]


# eq=False: a track is an identity (a set member for the deleters), not a value.
@dataclass(eq=False)
class Track:
    """One track: its filter and the bookkeeping the manager and the associator read.

    ``hits`` is the 1/0 detection history since birth (one entry per CPI, for M-of-N),
    ``misses`` the consecutive CPIs without an update, ``snr_db`` the smoothed SNR of the
    detections assigned to it [dB]. ``nis``, ``detection`` (rank in the report), ``pair`` and
    ``updated_now`` describe the current CPI only.
    """

    id: int
    ekf: BistaticEKF
    born_cpi: int
    hits: list = field(default_factory=list)
    misses: int = 0
    confirmed: bool = False
    snr_db: float = np.nan
    last_update_t: float = 0.0
    updated_now: bool = False
    nis: float = np.nan
    detection: int = -1
    pair: int = -1
    num_updates: int = 0


@dataclass(frozen=True)
class PairMeasurements:
    """One pair's detections of one CPI in the filter's measurement space.

    Attributes
    ----------
    pair : int
        Pair index (the report's ``pair``).
    model : BistaticModel
        The pair's measurement model.
    z : ndarray [n, dim_z]
        ``[R_bi, v_bi, az(, el)]`` per detection: total bistatic path ``dR + L`` [m], range rate
        [m/s], azimuth (and elevation) [rad].
    snr_db : ndarray [n]
        Detection SNR [dB].
    rank : ndarray [n] of int
        Index of each row in the report's detection tuple (0 = strongest).
    """

    pair: int
    model: BistaticModel
    z: np.ndarray
    snr_db: np.ndarray
    rank: np.ndarray

    def __len__(self) -> int:
        return len(self.z)

    def subset(self, idx: np.ndarray) -> "PairMeasurements":
        """The rows ``idx`` (in that order)."""
        return PairMeasurements(self.pair, self.model, self.z[idx], self.snr_db[idx], self.rank[idx])

    @classmethod
    def from_report(cls, report: DetectionReport, model: BistaticModel) -> "PairMeasurements":
        """Restore the baseline (``R_bi = dR + L``, paper eq. h1) and convert the angles to radians.

        The report carries the excess range ``dR`` (what the range FFT measures), the model
        predicts the total path, so ``L = |p_G - p_U|`` is added here once. Elevation is read only
        when the model uses it (a ULA report carries NaN).
        """
        dets = report.detections
        dr_m = np.array([d.excess_range_m for d in dets], float)
        rr_mps = np.array([d.range_rate_mps for d in dets], float)
        az_deg = np.array([d.azimuth_deg for d in dets], float)
        cols = [dr_m + model.baseline_m, rr_mps, np.radians(az_deg)]
        if model.use_elevation:
            cols.append(np.radians(np.array([d.elevation_deg for d in dets], float)))
        z = np.column_stack(cols) if len(dets) else np.zeros((0, model.dim_z))
        snr_db = np.array([d.snr_db for d in dets], float)
        return cls(int(report.pair), model, z, snr_db, np.arange(len(dets)))


def track_row(cpi: int, t_s: float, tid: int, status: str, x: np.ndarray, P: np.ndarray, dim: int, height_m: float,
              nis: float, detection: int, pair: int, bridged: bool) -> dict:
    """One row of the ``tracks`` table (columns :data:`TRACK_COLUMNS`).

    ``x`` [n] and ``P`` [n, n] are the state and covariance (n = 4 in 2-D, 6 in 3-D); a 2-D
    track publishes the height prior ``height_m`` as ``z_m`` and ``vz = 0``. ``cov`` is the
    row-major flattened ``P`` (n * n values).
    """
    if dim == 2:
        pz, vz = height_m, 0.0
    else:
        pz, vz = x[4], x[5]
    return {"cpi": cpi, "t_s": t_s, "track": tid, "status": status, "x_m": x[0], "y_m": x[1], "z_m": pz,
            "vx_mps": x[2], "vy_mps": x[3], "vz_mps": vz, "cov_xx": P[0, 0], "cov_xy": P[0, 1], "cov_yy": P[1, 1],
            "cov": P.ravel().tolist(), "nis": nis, "detection": detection, "pair": pair, "bridged": bridged}

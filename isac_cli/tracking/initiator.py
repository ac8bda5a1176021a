"""Initiator role: a new track's Gaussian state from one unassigned detection.

Stone Soup layout: :class:`Initiator` is the base, :class:`MeasurementInversionInitiator` the
single-point initiator of the paper's xApp (1-of-1 initiation, Sec. EKF xApp Integration);
confirmation (M-of-N) is the manager's job, not the initiator's.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..config import TrackerConfig
from .models import BistaticModel


class Initiator(ABC):
    """Proposes an initial state for a detection no track claimed."""

    @abstractmethod
    def initiate(self, z: np.ndarray, model: BistaticModel) -> tuple[np.ndarray, np.ndarray] | None:
        """Initial ``(x0 [n], P0 [n, n])`` from measurement ``z`` [dim_z] of ``model``'s pair,
        or None when the detection cannot start a track."""


class MeasurementInversionInitiator(Initiator):
    """Initiation by inverting one bistatic measurement (paper Sec. Bistatic EKF Tracker).

    Position ``p = g(z)`` from :meth:`BistaticModel.invert` (bistatic ellipsoid ∩ azimuth ∩
    elevation or height); its covariance is the first-order propagation ``J R_s J^T`` with
    ``J = dg/dz_s`` the central-difference Jacobian over ``z_s = (R_bi, az(, el))`` and ``R_s``
    the matching block of R (first-order covariance propagation through a nonlinear map).
    Velocity starts at zero with std ``init_velocity_std_mps`` (range rate alone does not fix
    the 2-D velocity). In 3-D without elevation the altitude starts at ``init_height_m``
    and the position covariance gains ``sigma_h^2 j_h j_h^T`` with ``j_h = dp/dh`` of the
    inversion (std ``init_height_std_m``).

    Parameters
    ----------
    R : ndarray [dim_z, dim_z]
        Measurement noise ``diag(sigma_R^2, sigma_v^2, sigma_az^2(, sigma_el^2))`` [m^2, (m/s)^2, rad^2].
    dim : int
        2 or 3 (state dimension 4 or 6).
    init_height_m : float
        Altitude assumed by the inversion when there is no elevation [m].
    init_height_std_m, init_velocity_std_mps : float
        Prior stds of that altitude [m] and of each velocity component [m/s].
    """

    def __init__(self, R: np.ndarray, dim: int, init_height_m: float, init_height_std_m: float,
                 init_velocity_std_mps: float):
        self.R = R
        self.dim = dim
        self.init_height_m = init_height_m
        self.init_height_std_m = init_height_std_m
        self.init_velocity_std_mps = init_velocity_std_mps

    @classmethod
    def from_config(cls, cfg: TrackerConfig, R: np.ndarray, dim: int) -> "MeasurementInversionInitiator":
        h0 = cfg.init_height_m if cfg.init_height_m is not None else cfg.height_prior_m
        return cls(R, dim, h0, cfg.init_height_std_m, cfg.init_velocity_std_mps)

    def initiate(self, z: np.ndarray, model: BistaticModel) -> tuple[np.ndarray, np.ndarray] | None:
        m, h0 = model, self.init_height_m
        p = m.invert(z, h0)
        if p is None:
            return None
        idx = [0, 2] + ([3] if m.use_elevation else [])
        J = np.zeros((3, len(idx)))
        for j, k in enumerate(idx):
            dz = np.zeros(len(z))
            # 1 mm in R_bi, 0.1 mrad in an angle: small against the ellipsoid's curvature,
            # large against the bisection tolerance (1e-9) of the inversion
            eps = 1e-4 if k else 1e-3
            dz[k] = eps
            hi, lo = m.invert(z + dz, h0), m.invert(z - dz, h0)
            if hi is None or lo is None:
                return None
            J[:, j] = (hi - lo) / (2 * eps)
        Pp = J @ self.R[np.ix_(idx, idx)] @ J.T
        sv2 = self.init_velocity_std_mps**2
        if self.dim == 2:
            x0 = np.array([p[0], p[1], 0.0, 0.0])
            P0 = np.zeros((4, 4))
            # the 1e-6 m^2 floor keeps P0 positive definite when J R J^T is rank-deficient
            P0[:2, :2] = Pp[:2, :2] + np.eye(2) * 1e-6
            P0[2, 2] = P0[3, 3] = sv2
        else:
            x0 = np.array([p[0], p[1], 0.0, 0.0, p[2], 0.0])
            P0 = np.zeros((6, 6))
            pos = [0, 1, 4]
            P0[np.ix_(pos, pos)] = Pp + np.eye(3) * 1e-6
            if not m.use_elevation:
                # the assumed altitude is uncertain: add its sensitivity column dp/dh, which
                # also carries the ellipsoid's x-y-z correlation
                dh = 1e-3
                hi, lo = m.invert(z, h0 + dh), m.invert(z, h0 - dh)
                if hi is None or lo is None:
                    return None
                jh = (hi - lo) / (2 * dh)
                P0[np.ix_(pos, pos)] += self.init_height_std_m**2 * np.outer(jh, jh)
            P0[2, 2] = P0[3, 3] = P0[5, 5] = sv2
        return x0, P0

"""Constant-velocity bistatic EKF on filterpy's ExtendedKalmanFilter (paper eqs. kf_pred-kf_upd)."""

from __future__ import annotations

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter

from .models import BistaticModel


def cv_transition(dt: float, dim: int) -> np.ndarray:
    """F for [px, py, vx, vy(, pz, vz)]."""
    n = 4 if dim == 2 else 6
    F = np.eye(n)
    F[0, 2] = F[1, 3] = dt
    if dim == 3:
        F[4, 5] = dt
    return F


def cv_process_noise(dt: float, sigma_a: float, dim: int) -> np.ndarray:
    """Discrete white-noise acceleration: per axis ``sigma_a^2 [[dt^4/4, dt^3/2], [dt^3/2, dt^2]]``."""
    q = sigma_a**2 * np.array([[dt**4 / 4, dt**3 / 2], [dt**3 / 2, dt**2]])
    n = 4 if dim == 2 else 6
    Q = np.zeros((n, n))
    axes = [(0, 2), (1, 3)] + ([(4, 5)] if dim == 3 else [])
    for p, v in axes:
        Q[np.ix_([p, v], [p, v])] = q
    return Q


class BistaticEKF:
    """One track's filter. ``x`` is 1-D, ``P`` [n, n]."""

    def __init__(self, x0: np.ndarray, P0: np.ndarray, sigma_a: float, dim: int):
        self.dim = dim
        n = len(x0)
        self.f = ExtendedKalmanFilter(dim_x=n, dim_z=3)
        self.f.x = np.array(x0, float)
        self.f.P = np.array(P0, float)
        self.sigma_a = sigma_a
        self.last_nis = np.nan

    @property
    def x(self) -> np.ndarray:
        return self.f.x

    @property
    def P(self) -> np.ndarray:
        return self.f.P

    def predict(self, dt: float) -> None:
        self.f.F = cv_transition(dt, self.dim)
        self.f.Q = cv_process_noise(dt, self.sigma_a, self.dim)
        self.f.predict()

    def innovation(self, z: np.ndarray, model: BistaticModel, R: np.ndarray):
        """Residual y and its covariance S = H P H^T + R at the current (predicted) state."""
        H = model.jacobian_numeric(self.f.x)
        S = H @ self.f.P @ H.T + R
        y = model.residual(z, model.hx(self.f.x))
        return y, S

    def update(self, z: np.ndarray, model: BistaticModel, R: np.ndarray) -> float:
        """EKF update with the pair's model; returns the NIS ``y^T S^-1 y``."""
        self.f.update(np.asarray(z, float), model.jacobian_numeric, model.hx, R=R, residual=model.residual)
        self.last_nis = float(self.f.y @ self.f.SI @ self.f.y)
        return self.last_nis

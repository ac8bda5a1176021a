"""Constant-velocity bistatic EKF (paper eqs. kf_pred-kf_upd) on filterpy's ExtendedKalmanFilter steps.

The steps are :mod:`isac_cli.tracking.kalman`, filterpy's computation call for call (the same bits;
filterpy itself is the tests' reference, not a run-time import).

The predictor role (Stone Soup's ``predictor``) sits here with the filter: :class:`Predictor`
is the base, :class:`ConstantVelocityPredictor` the discrete white-noise-acceleration (DWNA)
model the xApp uses, both for the filter's own prediction and for the coast-bridge's
open-loop prediction of a stored posterior.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from functools import lru_cache

import numpy as np

from .kalman import ExtendedKalmanFilter
from .models import BistaticModel


def cv_transition(dt: float, dim: int) -> np.ndarray:
    """Constant-velocity transition ``F(dt)`` [n, n] for ``[px, py, vx, vy(, pz, vz)]``.

    Per axis ``[[1, dt], [0, 1]]`` (Bar-Shalom, Li & Kirubarajan, *Estimation with Applications
    to Tracking and Navigation*, 2001, Sec. 6.3.2); n = 4 (dim 2) or 6 (dim 3), dt [s].
    """
    n = 4 if dim == 2 else 6
    F = np.eye(n)
    F[0, 2] = F[1, 3] = dt
    if dim == 3:
        F[4, 5] = dt
    return F


def cv_process_noise(dt: float, sigma_a: float, dim: int) -> np.ndarray:
    """DWNA process noise ``Q(dt)`` [n, n]: per axis ``sigma_a^2 [[dt^4/4, dt^3/2], [dt^3/2, dt^2]]``.

    The acceleration is white, held constant over each interval, with std ``sigma_a`` [m/s^2]
    (Bar-Shalom et al. 2001, Sec. 6.3.2, ``Q = Gamma sigma_a^2 Gamma^T`` with
    ``Gamma = [dt^2/2, dt]^T``); dt [s].
    """
    q = sigma_a**2 * np.array([[dt**4 / 4, dt**3 / 2], [dt**3 / 2, dt**2]])
    n = 4 if dim == 2 else 6
    Q = np.zeros((n, n))
    axes = [(0, 2), (1, 3)] + ([(4, 5)] if dim == 3 else [])
    for p, v in axes:
        Q[np.ix_([p, v], [p, v])] = q
    return Q


@lru_cache(maxsize=64)
def _cached(fn, *args) -> np.ndarray:
    """``fn(*args)`` once per argument tuple, read-only (the CPI interval repeats every step, and
    filterpy only reads F and Q)."""
    out = fn(*args)
    out.setflags(write=False)
    return out


class Predictor(ABC):
    """Predictor role: propagates a Gaussian state over ``dt`` seconds."""

    @abstractmethod
    def predict(self, ekf: "BistaticEKF", dt: float) -> None:
        """Predict the filter ``ekf`` in place to ``dt`` [s] after its current time."""

    @abstractmethod
    def predict_moments(self, x: np.ndarray, P: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Predicted mean [n] and covariance [n, n] of ``(x [n], P [n, n])`` after ``dt`` [s]."""


class ConstantVelocityPredictor(Predictor):
    """CV/DWNA prediction ``x' = F x``, ``P' = F P F^T + Q(dt)`` (paper eq. kf_pred).

    Parameters
    ----------
    sigma_a_mps2 : float
        Process-noise acceleration std [m/s^2].
    dim : int
        2 (state [px, py, vx, vy]) or 3 (state [px, py, vx, vy, pz, vz]).
    """

    def __init__(self, sigma_a_mps2: float, dim: int):
        self.sigma_a_mps2 = sigma_a_mps2
        self.dim = dim

    def transition(self, dt: float) -> np.ndarray:
        return _cached(cv_transition, float(dt), self.dim)

    def process_noise(self, dt: float) -> np.ndarray:
        return _cached(cv_process_noise, float(dt), self.sigma_a_mps2, self.dim)

    def predict(self, ekf: "BistaticEKF", dt: float) -> None:
        ekf.f.F = self.transition(dt)
        ekf.f.Q = self.process_noise(dt)
        ekf.f.predict()

    def predict_moments(self, x: np.ndarray, P: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        F = self.transition(dt)
        return F @ x, F @ P @ F.T + self.process_noise(dt)


class BistaticEKF:
    """One track's filter. ``x`` is 1-D [n], ``P`` [n, n]; prediction by a CV predictor."""

    def __init__(self, x0: np.ndarray, P0: np.ndarray, sigma_a: float, dim: int):
        self.dim = dim
        n = len(x0)
        self.f = ExtendedKalmanFilter(dim_x=n, dim_z=3)
        self.f.x = np.array(x0, float)
        self.f.P = np.array(P0, float)
        self.sigma_a = sigma_a
        self.predictor = ConstantVelocityPredictor(sigma_a, dim)
        self.last_nis = np.nan

    @property
    def x(self) -> np.ndarray:
        return self.f.x

    @property
    def P(self) -> np.ndarray:
        return self.f.P

    def predict(self, dt: float) -> None:
        """``x = F x``, ``P = F P F^T + Q(dt)`` with the filter's own CV model, dt [s]."""
        self.predictor.predict(self, dt)

    def innovation(self, z: np.ndarray, model: BistaticModel, R: np.ndarray):
        """Residual ``y = z - h(x)`` [dim_z] and its covariance ``S = H P H^T + R`` [dim_z, dim_z]
        at the current (predicted) state (Bar-Shalom et al. 2001, Sec. 10.3)."""
        H = model.jacobian_numeric(self.f.x)
        S = H @ self.f.P @ H.T + R
        y = model.residual(z, model.hx_at(self.f.x))
        return y, S

    def update(self, z: np.ndarray, model: BistaticModel, R: np.ndarray) -> float:
        """EKF update with the pair's model (paper eq. kf_upd); returns the NIS ``y^T S^-1 y``."""
        self.f.update(np.asarray(z, float), model.jacobian_numeric, model.hx_at, R=R, residual=model.residual)
        self.last_nis = float(self.f.y @ self.f.SI @ self.f.y)
        return self.last_nis

"""The extended Kalman filter's predict and update, as filterpy's ``ExtendedKalmanFilter`` computes them.

filterpy (R. Labbe, ``filterpy.kalman.EKF``, version 2.0) is the reference implementation of the
paper's eqs. kf_pred-kf_upd; this module performs the same numpy / scipy calls in the same order,
so every state and covariance is the same to the last bit (tests/test_kalman.py runs both side by
side on random filters). It exists because importing filterpy is not free on a run's path:
``filterpy/__init__`` imports every subpackage, and ``filterpy.kalman.EKF`` imports
``filterpy.stats``, which imports ``scipy.stats`` (and ``discrete_bayes`` ``scipy.ndimage``),
~0.35 CPU-s of a run process's start-up for a likelihood the tracker never asks for.

Equations (Bar-Shalom, Li & Kirubarajan 2001, Secs. 5.2 and 10.3; Joseph form):

* predict: ``x = F x + B u``, ``P = F P F^T + Q``
* update: ``S = H P H^T + R``, ``K = P H^T S^-1``, ``y = r(z, h(x))``, ``x = x + K y``,
  ``P = (I - K H) P (I - K H)^T + K R K^T``, with ``H = H(x)`` the Jacobian at the prior.

Shapes: ``x`` [n] (or [n, 1]), ``P``, ``F``, ``Q`` [n, n], ``z`` [m], ``R`` [m, m], ``H`` [m, n].
"""

from __future__ import annotations

from copy import deepcopy
from typing import Callable

import numpy as np
import scipy.linalg as linalg
from numpy import dot


class ExtendedKalmanFilter:
    """Filter state and the two steps, attribute for attribute as filterpy's class.

    Parameters
    ----------
    dim_x : int
        State dimension n.
    dim_z : int
        Measurement dimension m.
    """

    def __init__(self, dim_x: int, dim_z: int):
        if dim_x < 1 or dim_z < 1:
            raise ValueError(f"dim_x and dim_z must be >= 1, got {dim_x} and {dim_z}")
        self.dim_x, self.dim_z = dim_x, dim_z
        self.x = np.zeros((dim_x, 1))
        self.P = np.eye(dim_x)
        self.B = 0  # no control input (filterpy's default: dot(0, 0) adds an integer 0)
        self.F = np.eye(dim_x)
        self.R = np.eye(dim_z)
        self.Q = np.eye(dim_x)
        self.y = np.zeros((dim_z, 1))
        self.K = np.zeros(self.x.shape)
        self.S = np.zeros((dim_z, dim_z))
        self.SI = np.zeros((dim_z, dim_z))
        self.z = None
        self._I = np.eye(dim_x)
        self.x_prior, self.P_prior = self.x.copy(), self.P.copy()
        self.x_post, self.P_post = self.x.copy(), self.P.copy()

    def predict(self, u=0) -> None:
        """``x = F x + B u``, ``P = F P F^T + Q``; keeps the prior in ``x_prior`` / ``P_prior``."""
        self.x = dot(self.F, self.x) + dot(self.B, u)
        self.P = dot(self.F, self.P).dot(self.F.T) + self.Q
        self.x_prior = np.copy(self.x)
        self.P_prior = np.copy(self.P)

    def update(self, z, HJacobian: Callable, Hx: Callable, R=None, args=(), hx_args=(),
               residual: Callable = np.subtract) -> None:
        """Joseph-form EKF update with the Jacobian ``HJacobian(x, *args)`` [m, n] and the
        measurement function ``Hx(x, *hx_args)`` [m] at the prior; ``R`` [m, m] (a scalar is
        ``R I``, None the filter's own). ``z=None`` keeps the prior as the posterior."""
        if z is None:
            self.z = np.array([[None] * self.dim_z]).T
            self.x_post, self.P_post = self.x.copy(), self.P.copy()
            return
        if not isinstance(args, tuple):
            args = (args,)
        if not isinstance(hx_args, tuple):
            hx_args = (hx_args,)
        if R is None:
            R = self.R
        elif np.isscalar(R):
            R = np.eye(self.dim_z) * R
        if np.isscalar(z) and self.dim_z == 1:
            z = np.asarray([z], float)

        H = HJacobian(self.x, *args)
        PHT = dot(self.P, H.T)
        self.S = dot(H, PHT) + R
        self.SI = linalg.inv(self.S)
        self.K = PHT.dot(self.SI)
        self.y = residual(z, Hx(self.x, *hx_args))
        self.x = self.x + dot(self.K, self.y)
        I_KH = self._I - dot(self.K, H)
        self.P = dot(I_KH, self.P).dot(I_KH.T) + dot(self.K, R).dot(self.K.T)
        self.z = deepcopy(z)
        self.x_post, self.P_post = self.x.copy(), self.P.copy()

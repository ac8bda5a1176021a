"""UAV kinematics: constant-velocity transit and Gauss-Markov hover.

Trajectories are deterministic functions of their own configuration (a hover carries its own
seed), so the ray-traced channel trace does not depend on the run's noise seed.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..registry import Registry

# trajectory kind (``targets[].trajectory.kind``) -> factory from its config model
TRAJECTORIES: Registry = Registry("trajectory kind")


@dataclass(frozen=True)
class Transit:
    """Straight line from ``start_m`` to ``end_m`` at ``speed_mps``."""

    start_m: np.ndarray
    end_m: np.ndarray
    speed_mps: float

    @property
    def duration_s(self) -> float:
        return float(np.linalg.norm(self.end_m - self.start_m) / self.speed_mps)

    @property
    def velocity_mps(self) -> np.ndarray:
        d = self.end_m - self.start_m
        return d / np.linalg.norm(d) * self.speed_mps

    def state(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity ``[len(t), 3]`` at times ``t_s`` [s]."""
        t = np.asarray(t_s, float)[:, None]
        v = self.velocity_mps
        return self.start_m + v * t, np.broadcast_to(v, (t.shape[0], 3)).copy()


@dataclass(frozen=True)
class GaussMarkovHover:
    """Hover about ``centre_m`` with first-order Gauss-Markov velocity.

    ``v[k+1] = a v[k] + sqrt(1 - a^2) sigma_v w[k]``, ``a = exp(-dt / tau)``, w ~ N(0, I),
    integrated on a ``dt_s`` grid and linearly interpolated. Vertical motion is scaled by
    ``vertical_fraction``.
    """

    centre_m: np.ndarray
    sigma_v_mps: float
    tau_s: float
    duration_s: float
    seed: int
    dt_s: float = 0.01
    vertical_fraction: float = 0.2

    @cached_property
    def _grid(self):
        """Velocity and position on the ``dt_s`` grid (computed once per trajectory)."""
        n = int(np.ceil(self.duration_s / self.dt_s)) + 2
        rng = np.random.default_rng(np.random.SeedSequence(self.seed))
        a = np.exp(-self.dt_s / self.tau_s)
        w = rng.standard_normal((n, 3)) * np.array([1.0, 1.0, self.vertical_fraction])
        drive = np.sqrt(1 - a**2) * self.sigma_v_mps * w
        # AR(1) v[k] = a v[k-1] + drive[k], started from the stationary draw v[0] = sigma_v w[0]
        v0 = self.sigma_v_mps * w[0]
        from scipy.signal import lfilter  # here: importing scipy.signal costs ~0.7 s, and only a hover needs it

        v = lfilter([1.0], [1.0, -a], drive[1:], axis=0, zi=(a * v0)[None, :])[0]
        v = np.vstack([v0, v])
        p = self.centre_m + np.vstack([np.zeros(3), np.cumsum(v[:-1] * self.dt_s, axis=0)])
        return np.arange(n) * self.dt_s, p, v

    def state(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        tg, p, v = self._grid
        t = np.asarray(t_s, float)
        pos = np.stack([np.interp(t, tg, p[:, i]) for i in range(3)], axis=-1)
        vel = np.stack([np.interp(t, tg, v[:, i]) for i in range(3)], axis=-1)
        return pos, vel


@TRAJECTORIES.register("transit")
def _transit(cfg) -> Transit:
    return Transit(np.array(cfg.start_m, float), np.array(cfg.end_m, float), cfg.speed_mps)


@TRAJECTORIES.register("hover")
def _hover(cfg) -> GaussMarkovHover:
    return GaussMarkovHover(np.array(cfg.centre_m, float), cfg.sigma_v_mps, cfg.tau_s, cfg.duration_s, cfg.seed)


def make_trajectory(cfg):
    """Trajectory object of a ``TransitConfig`` / ``HoverConfig`` (or any registered kind)."""
    return TRAJECTORIES.get(cfg.kind)(cfg)

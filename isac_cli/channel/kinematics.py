"""UAV kinematics: constant-velocity transit, waypoint paths (turns, climbs, descents), seeded
random paths and Gauss-Markov hover.

Trajectories are deterministic functions of the target list (a hover and a random path carry
their own seed; a random path's minimum separation reads the targets before it), so the
ray-traced channel trace does not depend on the run's noise seed.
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


@dataclass(frozen=True)
class Waypoints:
    """Piecewise-linear path through ``points_m`` [n, 3] at constant ``speed_mps``.

    Position at arc length ``s = v t``: ``p_i + (s - S_i) u_i`` on leg i (``S_i`` the length
    before it, ``u_i`` its unit vector); velocity ``v u_i``, constant per leg. Before the start
    and past the end the first and last legs extend (as :class:`Transit` does)."""

    points_m: np.ndarray
    speed_mps: float

    @cached_property
    def _legs(self):
        d = np.diff(self.points_m, axis=0)
        n = np.linalg.norm(d, axis=1)
        return np.concatenate([[0.0], np.cumsum(n)]), d / n[:, None]

    @property
    def duration_s(self) -> float:
        return float(self._legs[0][-1] / self.speed_mps)

    def state(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity ``[len(t), 3]`` at times ``t_s`` [s]."""
        cum, u = self._legs
        s = np.asarray(t_s, float) * self.speed_mps
        i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(u) - 1)
        pos = self.points_m[i] + (s - cum[i])[:, None] * u[i]
        return pos, u[i] * self.speed_mps


@TRAJECTORIES.register("transit")
def _transit(cfg) -> Transit:
    return Transit(np.array(cfg.start_m, float), np.array(cfg.end_m, float), cfg.speed_mps)


@TRAJECTORIES.register("hover")
def _hover(cfg) -> GaussMarkovHover:
    return GaussMarkovHover(np.array(cfg.centre_m, float), cfg.sigma_v_mps, cfg.tau_s, cfg.duration_s, cfg.seed)


@TRAJECTORIES.register("waypoints")
def _waypoints(cfg) -> Waypoints:
    return Waypoints(np.array(cfg.points_m, float), cfg.speed_mps)


@TRAJECTORIES.register("random")
def _random(cfg, attempt: int = 0) -> Waypoints:
    p, v = cfg.points(attempt)
    return Waypoints(p, v)


SEPARATION_STEP_S = 0.1  # time grid of the minimum-separation test [s]
MAX_SEPARATION_ATTEMPTS = 1000


def make_trajectory(cfg):
    """Trajectory object of one trajectory config (any registered kind), on its own (a random
    path's first draw: see :func:`make_trajectories` for the separation rule)."""
    return TRAJECTORIES.get(cfg.kind)(cfg)


def min_separation_m(a, b, duration_s: float) -> float:
    """Closest 3-D approach of two trajectories over ``[0, duration_s]`` on a 0.1 s grid [m]."""
    t = np.arange(0.0, duration_s + SEPARATION_STEP_S / 2, SEPARATION_STEP_S)
    return float(np.linalg.norm(a.state(t)[0] - b.state(t)[0], axis=1).min())


class TrajectoryError(ValueError):
    """Target ``index`` (named ``name``) has no trajectory to fly: ``detail`` says why."""

    def __init__(self, index: int, name: str, detail: str):
        self.index, self.name, self.detail = index, name, detail
        super().__init__(f"target {name!r}: {detail}")


def make_trajectories(targets) -> list:
    """Trajectories of a target list (``TargetConfig``), in order; :class:`TrajectoryError`
    names the target whose random path cannot be drawn.

    A ``random`` path with ``min_separation_m > 0`` is drawn again (attempt 1, 2, ...) while it
    comes closer than that to any target before it, over their common duration."""
    out = []
    for i, tc in enumerate(targets):
        cfg = tc.trajectory
        try:
            if cfg.kind != "random" or cfg.min_separation_m <= 0 or not out:
                out.append(make_trajectory(cfg))
                continue
            for attempt in range(MAX_SEPARATION_ATTEMPTS):
                tr = _random(cfg, attempt)
                if all(min_separation_m(tr, o, min(tr.duration_s, o.duration_s)) >= cfg.min_separation_m for o in out):
                    break
            else:
                raise TrajectoryError(i, tc.name, f"no random path in {MAX_SEPARATION_ATTEMPTS} draws keeps "
                                      f"{cfg.min_separation_m:g} m from the targets before it; widen the box or "
                                      "lower min_separation_m")
        except TrajectoryError:
            raise
        except ValueError as exc:  # a random path without an admissible draw (RandomPathConfig.points)
            raise TrajectoryError(i, tc.name, str(exc)) from None
        out.append(tr)
    return out

"""Ray tracers: the interface and the built-in analytic (image-method) backend.

A tracer returns, per bistatic pair, the static channel (direct path, ground bounce,
first-order specular wall reflections, each occlusion-checked) and the UAV echo as one tap
per evaluation time (bistatic radar equation). Gains and delays are given per gNB receive
element and per UE transmit element from exact per-element path lengths; gains exclude the
carrier term ``exp(-j 2 pi f_c tau)``, which the SRS emulator applies.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..constants import SPEED_OF_LIGHT
from ..registry import Registry
from .link_budget import echo_amplitude, wavelength_m
from .materials import complex_permittivity, fresnel_te, fresnel_tm
from .scene import Scene


@dataclass
class StaticPaths:
    """Time-invariant paths between one UE and the gNB.

    Attributes
    ----------
    delay_s : float array [path, rx, tx]
    gain : complex array [path, rx, tx]
    kind : list[str], one label per path ("direct", "ground", "wall:<building>:<face>")
    """

    delay_s: np.ndarray
    gain: np.ndarray
    kind: list[str]

    @property
    def num_paths(self) -> int:
        return len(self.kind)

    def power(self) -> np.ndarray:
        """Mean power gain per path over element pairs, ``[path]``."""
        return np.mean(np.abs(self.gain) ** 2, axis=(1, 2)) if self.num_paths else np.zeros(0)

    def subset(self, idx) -> "StaticPaths":
        idx = np.asarray(idx, int)
        return StaticPaths(self.delay_s[idx], self.gain[idx], [self.kind[i] for i in idx])


@dataclass
class EchoPaths:
    """One point-scatterer echo tap per evaluation time.

    Attributes
    ----------
    delay_s : float array [time, rx, tx]
    gain : complex array [time, rx, tx]
    visible : bool array [time]; False where either leg is occluded (gain is then zero)
    """

    delay_s: np.ndarray
    gain: np.ndarray
    visible: np.ndarray


class RayTracer(Protocol):
    """Backend interface; a Sionna RT backend implements the same two methods."""

    def static_paths(self, tx_m: np.ndarray, rx_m: np.ndarray, tx_centre_m, rx_centre_m) -> StaticPaths: ...

    def echo_paths(self, tx_m, rx_m, tx_centre_m, rx_centre_m, target_m: np.ndarray, rcs_m2) -> EchoPaths: ...


# name -> tracer class ``(scene, carrier_hz) -> RayTracer``; picked by ``channel.tracer``
TRACERS: Registry = Registry("ray tracer")
register_tracer = TRACERS.register
# optional extra isac[sionna]: known by name, imported only when a manifest picks it
TRACERS.register_lazy("sionna", "isac_cli.channel.sionna_backend:SionnaTracer")


def segments_blocked(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                     exclude: np.ndarray | None = None, eps: float = 1e-9) -> np.ndarray:
    """Whether segments ``a -> b`` ``[S, 3]`` pass through any box ``[B, 3]`` (slab test).

    ``exclude`` : optional int array [S] of a box index to ignore per segment (-1 for none).
    Touching a box only at a segment end point does not count as blocking.
    """
    a = np.atleast_2d(a)
    b = np.atleast_2d(b)
    if lo.shape[0] == 0:
        return np.zeros(a.shape[0], bool)
    d = (b - a)[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1 = (lo[None] - a[:, None, :]) * inv
        t2 = (hi[None] - a[:, None, :]) * inv
    # Axis-parallel segments: inside the slab -> [-inf, inf], outside -> empty.
    par = d == 0
    inside = (a[:, None, :] >= lo[None]) & (a[:, None, :] <= hi[None])
    tlo = np.where(par, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    thi = np.where(par, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    tmin = np.max(tlo, axis=-1)
    tmax = np.min(thi, axis=-1)
    hit = (tmax > np.maximum(tmin, eps)) & (tmin < 1 - eps) & (tmax > eps)
    if exclude is not None:
        hit[np.arange(a.shape[0]), np.clip(exclude, 0, None)] &= exclude < 0
    return hit.any(axis=1)


@register_tracer("analytic")
class AnalyticTracer:
    """Image-method tracer over a ground plane and axis-aligned boxes.

    Static paths: LOS, ground bounce (TM Fresnel coefficient of the ground material, vertical
    polarisation), first-order specular reflection off every vertical building face (TE
    coefficient: a vertically polarised field is normal to a horizontal plane of incidence).
    Validity (reflection point on the face, occlusion of each leg) is decided at the phase
    centres; per-element lengths come from the images of each element.
    """

    def __init__(self, scene: Scene, carrier_hz: float):
        self.scene = scene
        self.carrier_hz = carrier_hz
        self.lam = wavelength_m(carrier_hz)
        self.lo, self.hi = scene.box_arrays()
        self.eps_ground = complex_permittivity(scene.ground.material, carrier_hz)
        self.eps_walls = [complex_permittivity(b.material, carrier_hz) for b in scene.buildings]

    # -- static -----------------------------------------------------------------------------
    def _faces(self):
        """Yield (box index, axis, plane coordinate, outward sign, label)."""
        for i, b in enumerate(self.scene.buildings):
            yield i, 0, b.x_m[0], -1.0, f"wall:{b.name}:xmin"
            yield i, 0, b.x_m[1], +1.0, f"wall:{b.name}:xmax"
            yield i, 1, b.y_m[0], -1.0, f"wall:{b.name}:ymin"
            yield i, 1, b.y_m[1], +1.0, f"wall:{b.name}:ymax"

    def static_paths(self, tx_m, rx_m, tx_centre_m, rx_centre_m) -> StaticPaths:
        tx_m, rx_m = np.atleast_2d(tx_m), np.atleast_2d(rx_m)
        tc, rc = np.asarray(tx_centre_m, float), np.asarray(rx_centre_m, float)
        delays, gains, kinds = [], [], []

        def add(d_elem, gamma, kind):
            delays.append(d_elem / SPEED_OF_LIGHT)
            gains.append(gamma * self.lam / (4 * np.pi * d_elem))
            kinds.append(kind)

        # Direct path.
        if not segments_blocked(tc[None], rc[None], self.lo, self.hi)[0]:
            d = np.linalg.norm(rx_m[:, None, :] - tx_m[None, :, :], axis=-1)
            add(d, 1.0 + 0j, "direct")

        # Ground bounce (image in z = z_g).
        zg = self.scene.ground.z_m
        img_c = tc.copy()
        img_c[2] = 2 * zg - tc[2]
        t = (zg - img_c[2]) / (rc[2] - img_c[2])
        p_ref = img_c + t * (rc - img_c)
        legs_ok = ~segments_blocked(np.array([tc, p_ref]), np.array([p_ref, rc]), self.lo, self.hi).any()
        if legs_ok:
            img = tx_m.copy()
            img[:, 2] = 2 * zg - tx_m[:, 2]
            d = np.linalg.norm(rx_m[:, None, :] - img[None, :, :], axis=-1)
            cos_i = (tc[2] + rc[2] - 2 * zg) / np.linalg.norm(rc - img_c)
            add(d, complex(fresnel_tm(cos_i, self.eps_ground)), "ground")

        # First-order specular wall reflections.
        for ib, ax, c, sgn, label in self._faces():
            if sgn * (tc[ax] - c) <= 0 or sgn * (rc[ax] - c) <= 0:
                continue
            img_c = tc.copy()
            img_c[ax] = 2 * c - tc[ax]
            t = (c - img_c[ax]) / (rc[ax] - img_c[ax])
            p_ref = img_c + t * (rc - img_c)
            other = 1 - ax
            b = self.scene.buildings[ib]
            ext = b.y_m if ax == 0 else b.x_m
            if not (ext[0] <= p_ref[other] <= ext[1] and zg <= p_ref[2] <= zg + b.height_m):
                continue
            blocked = segments_blocked(np.array([tc, p_ref]), np.array([p_ref, rc]), self.lo, self.hi,
                                       exclude=np.array([ib, ib]))
            if blocked.any():
                continue
            img = tx_m.copy()
            img[:, ax] = 2 * c - tx_m[:, ax]
            d = np.linalg.norm(rx_m[:, None, :] - img[None, :, :], axis=-1)
            cos_i = abs(rc[ax] - img_c[ax]) / np.linalg.norm(rc - img_c)
            add(d, complex(fresnel_te(cos_i, self.eps_walls[ib])), label)

        if not kinds:
            n_r, n_t = rx_m.shape[0], tx_m.shape[0]
            return StaticPaths(np.zeros((0, n_r, n_t)), np.zeros((0, n_r, n_t), complex), [])
        return StaticPaths(np.stack(delays), np.stack(gains).astype(complex), kinds)

    # -- echo -------------------------------------------------------------------------------
    def echo_paths(self, tx_m, rx_m, tx_centre_m, rx_centre_m, target_m, rcs_m2) -> EchoPaths:
        """Point-scatterer echo at target positions ``[time, 3]``; ``rcs_m2`` scalar or [time]."""
        tgt = np.atleast_2d(target_m)
        r_rx = np.linalg.norm(tgt[:, None, :] - np.atleast_2d(rx_m)[None], axis=-1)  # [T, rx]
        r_tx = np.linalg.norm(tgt[:, None, :] - np.atleast_2d(tx_m)[None], axis=-1)  # [T, tx]
        delay = (r_rx[:, :, None] + r_tx[:, None, :]) / SPEED_OF_LIGHT
        n = tgt.shape[0]
        rc = np.broadcast_to(np.asarray(rx_centre_m, float), (n, 3))
        tc = np.broadcast_to(np.asarray(tx_centre_m, float), (n, 3))
        blocked = segments_blocked(rc, tgt, self.lo, self.hi) | segments_blocked(tc, tgt, self.lo, self.hi)
        visible = ~blocked & (tgt[:, 2] > self.scene.ground.z_m)
        amp = echo_amplitude(np.broadcast_to(np.asarray(rcs_m2, float), (n,))[:, None, None],
                             r_rx[:, :, None], r_tx[:, None, :], self.carrier_hz)
        gain = (amp * visible[:, None, None]).astype(complex)
        return EchoPaths(delay, gain, visible)


def truncate_static(paths: StaticPaths, num_taps: int) -> tuple[StaticPaths, dict[str, float]]:
    """Keep the ``num_taps`` strongest static paths and audit what was discarded.

    Returns the kept paths and an audit: ``static_energy_discarded`` (fraction of static
    power dropped), ``strongest_dropped_vs_weakest_kept_db`` (NaN when nothing is dropped).
    """
    p = paths.power()
    order = np.argsort(p)[::-1]
    keep = np.sort(order[:num_taps])
    drop = order[num_taps:]
    total = p.sum()
    audit = {
        "static_paths_found": float(len(p)),
        "static_energy_discarded": float(p[drop].sum() / total) if total > 0 else 0.0,
        "strongest_dropped_vs_weakest_kept_db": (
            float(10 * np.log10(p[drop].max() / p[keep].min())) if len(drop) and len(keep) else float("nan")
        ),
    }
    return paths.subset(keep), audit

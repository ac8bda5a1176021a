"""Optional Sionna RT backend (``channel.tracer: sionna``; extra ``isac[sionna]``).

Static paths come from Sionna RT's PathSolver on a scene built from the same scene file (a
ground rectangle over the scene boundary, one box mesh per building, ITU-R P.2040 materials),
per element pair (``synthetic_array=False``), grouped across element pairs by their
interaction signature (Sionna's path index is not the same path across pairs). The UAV echo
stays the point-scatterer tap of the bistatic radar equation (inherited from the analytic
tracer): Sionna RT's own constant-RCS sensing target reproduces that equation, while its
diffuse-sphere echo is speckle that changes between solves centimetres apart.

Needs Dr.Jit's LLVM backend with a recent libLLVM (Debian ``libllvm19``); ``DRJIT_LIBLLVM_PATH``
is set to it when unset.
"""

from __future__ import annotations

import glob
import os

import numpy as np

from .scene import Scene
from .tracer import AnalyticTracer, StaticPaths, register_tracer


def _import_sionna():
    if "DRJIT_LIBLLVM_PATH" not in os.environ:
        libs = sorted(glob.glob("/usr/lib/*/libLLVM.so.19*") + glob.glob("/usr/lib/llvm-19/lib/libLLVM*.so*"))
        if libs:
            os.environ["DRJIT_LIBLLVM_PATH"] = libs[0]
    import mitsuba as mi

    if mi.variant() != "llvm_ad_mono_polarized":
        mi.set_variant("llvm_ad_mono_polarized")
    import sionna.rt as rt

    return mi, rt


def available() -> tuple[bool, str]:
    """Whether the backend can run here, and why not."""
    try:
        _import_sionna()
    except Exception as exc:  # ImportError, or Dr.Jit failing to load LLVM
        return False, (f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''} — install the "
                       "'sionna' extra (pip install 'isac[sionna]') and Debian's libllvm19")
    return True, ""


def rotation_matrix(yaw_rad: float, pitch_rad: float = 0.0, roll_rad: float = 0.0) -> np.ndarray:
    """Sionna RT's device rotation, ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``, ``[3, 3]``.

    Sionna places element ``k`` of a device with ``orientation=(yaw, pitch, roll)`` at
    ``position + R @ p_k`` (column vectors; ``AntennaArray.rotate``, ``Scene._endpoints``),
    with ``R`` the closed form of 3GPP TR 38.901 eq. (7.1-4) (``sionna.rt.utils.rotation_matrix``).
    For row-vector arrays ``p [n, 3]`` the world offsets are therefore ``p @ R.T``.
    """
    sa, ca = np.sin(yaw_rad), np.cos(yaw_rad)
    sb, cb = np.sin(pitch_rad), np.cos(pitch_rad)
    sc, cc = np.sin(roll_rad), np.cos(roll_rad)
    return np.array([[ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc],
                     [sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc],
                     [-sb, cb * sc, cb * cc]])


def _match_elements(ours_m: np.ndarray, theirs_m: np.ndarray, tol_m: float) -> list[int]:
    """Index into ``theirs_m`` of the element at each of ``ours_m`` (offsets ``[n, 3]`` [m]).

    Raises ``ValueError`` unless the two sets coincide one-to-one within ``tol_m``.
    """
    perm = [int(np.argmin(np.linalg.norm(theirs_m - o, axis=1))) for o in ours_m]
    if (len(set(perm)) != len(perm) or len(perm) != theirs_m.shape[0]
            or np.max(np.linalg.norm(theirs_m[perm] - ours_m, axis=1)) > tol_m):
        raise ValueError("Sionna arrays do not reproduce the element positions (half-wavelength arrays only)")
    return perm


@register_tracer("sionna")
class SionnaTracer(AnalyticTracer):
    """Sionna RT static paths (specular, ``max_depth`` bounces) + analytic point-target echo."""

    max_depth = 1
    samples_per_src = 10**6
    # Thick walls make Sionna's layered material the half-space Fresnel reflector the analytic
    # tracer uses, so the two backends are comparable path by path.
    wall_thickness_m = 10.0

    def __init__(self, scene: Scene, carrier_hz: float):
        super().__init__(scene, carrier_hz)
        self.mi, self.rt = _import_sionna()

    def _build(self):
        mi, rt = self.mi, self.rt
        sc = rt.load_scene()
        sc.frequency = self.carrier_hz
        objs = []
        (x0, x1), (y0, y1) = self.scene.boundary_x_m, self.scene.boundary_y_m
        g = self.scene.ground
        # a 10 m thick ground slab gives the half-space Fresnel result (thin slabs do not)
        ground_mat = rt.ITURadioMaterial("mat-ground", g.material, thickness=10.0)
        to_world = mi.ScalarTransform4f().translate([(x0 + x1) / 2, (y0 + y1) / 2, g.z_m]).scale(
            [(x1 - x0) / 2, (y1 - y0) / 2, 1.0])
        objs.append(rt.SceneObject(mi_mesh=mi.load_dict({"type": "rectangle", "to_world": to_world}),
                                   name="floor", radio_material=ground_mat))
        mats = {}
        for b in self.scene.buildings:
            if b.material not in mats:
                mats[b.material] = rt.ITURadioMaterial(f"mat-{b.material}", b.material, thickness=self.wall_thickness_m)
            c = [(b.x_m[0] + b.x_m[1]) / 2, (b.y_m[0] + b.y_m[1]) / 2, g.z_m + b.height_m / 2]
            h = [(b.x_m[1] - b.x_m[0]) / 2, (b.y_m[1] - b.y_m[0]) / 2, b.height_m / 2]
            tw = mi.ScalarTransform4f().translate(c).scale(h)
            objs.append(rt.SceneObject(mi_mesh=mi.load_dict({"type": "cube", "to_world": tw}), name=b.name,
                                       radio_material=mats[b.material]))
        sc.edit(add=objs)
        return sc

    def static_paths(self, tx_m, rx_m, tx_centre_m, rx_centre_m) -> StaticPaths:
        rt = self.rt
        tx_m, rx_m = np.atleast_2d(tx_m), np.atleast_2d(rx_m)
        sc = self._build()
        sp = self.lam / 2  # element spacing of the arrays handed in (validated below)
        n_rx, n_tx = rx_m.shape[0], tx_m.shape[0]
        rx_off = rx_m - np.asarray(rx_centre_m)
        tx_off = tx_m - np.asarray(tx_centre_m)
        rows = len(np.unique(np.round(rx_off[:, 2], 6)))
        sc.rx_array = rt.PlanarArray(num_rows=rows, num_cols=n_rx // rows, vertical_spacing=0.5,
                                     horizontal_spacing=0.5, pattern="iso", polarization="V")
        sc.tx_array = rt.PlanarArray(num_rows=1, num_cols=n_tx, horizontal_spacing=0.5, pattern="iso",
                                     polarization="V")
        # The UE's ports lie along +x, Sionna's array columns along its local +y: yaw -90 deg
        # (Rz(-90 deg) maps local +y onto world +x).
        tx_yaw_rad = -np.pi / 2
        sc.add(rt.Transmitter(name="ue", position=[float(v) for v in tx_centre_m], orientation=[tx_yaw_rad, 0.0, 0.0]))
        sc.add(rt.Receiver(name="gnb", position=[float(v) for v in rx_centre_m]))
        paths = rt.PathSolver()(sc, max_depth=self.max_depth, samples_per_src=self.samples_per_src,
                                synthetic_array=False, los=True, specular_reflection=True,
                                diffuse_reflection=False, refraction=False)
        a_re, a_im = paths.a
        a = (np.array(a_re) + 1j * np.array(a_im))[0, :, 0, :, :]  # [rx_ant, tx_ant, path]
        tau = np.array(paths.tau)[0, :, 0, :, :]
        valid = np.array(paths.valid)[0, :, 0, :, :]
        objects = np.array(paths.objects)[:, 0, :, 0, :, :]  # [depth, rx_ant, tx_ant, path]
        # Map Sionna's element order onto ours by position. The offsets Sionna's arrays imply
        # (local positions rotated by the device orientation, in float64) must match ours
        # exactly; but a centred array also matches as a set when mirrored (inverse rotation),
        # silently swapping elements, so the offsets are also checked against the element
        # positions Sionna actually traced from (float32 world coordinates).
        s_rx = np.array(paths.rx_array.positions(self.lam), float).T  # mitsuba Point3f -> [n, 3]
        s_tx = np.array(paths.tx_array.positions(self.lam), float).T @ rotation_matrix(tx_yaw_rad).T
        perm_rx = _match_elements(rx_off, s_rx, 1e-4 * sp)
        perm_tx = _match_elements(tx_off, s_tx, 1e-4 * sp)
        traced_rx = np.array(paths.targets, float).T - np.asarray(rx_centre_m, float)
        traced_tx = np.array(paths.sources, float).T - np.asarray(tx_centre_m, float)
        # float32 resolution of a world coordinate, with margin; far below the element spacing
        tol_m = 1e-4 * sp + 8 * np.finfo(np.float32).eps * float(np.max(np.abs(np.r_[rx_centre_m, tx_centre_m])))
        if (np.max(np.linalg.norm(traced_rx - s_rx, axis=1)) > tol_m
                or np.max(np.linalg.norm(traced_tx - s_tx, axis=1)) > tol_m):
            raise ValueError("Sionna traced from other element positions than its arrays imply "
                             "(orientation convention changed?)")
        names = {o.object_id: name for name, o in sc.objects.items()}
        groups: dict[tuple, dict] = {}
        for i, si in enumerate(perm_rx):
            for j, sj in enumerate(perm_tx):
                for k in np.flatnonzero(valid[si, sj]):
                    sig = tuple(int(v) for v in objects[:, si, sj, k])
                    g = groups.setdefault(sig, {"a": np.zeros((n_rx, n_tx), complex),
                                                "tau": np.full((n_rx, n_tx), np.nan)})
                    g["a"][i, j] = a[si, sj, k]
                    g["tau"][i, j] = tau[si, sj, k]
        delays, gains, kinds = [], [], []
        for sig, g in groups.items():
            hit = [names.get(o, "?") for o in sig if o != 2**32 - 1 and o in names]
            kind = "direct" if not hit else ("ground" if hit == ["floor"] else "specular:" + "+".join(hit))
            t = g["tau"]
            t[np.isnan(t)] = np.nanmean(t)
            delays.append(t)
            gains.append(g["a"])
            kinds.append(kind)
        if not kinds:
            return StaticPaths(np.zeros((0, n_rx, n_tx)), np.zeros((0, n_rx, n_tx), complex), [])
        return StaticPaths(np.stack(delays), np.stack(gains), kinds)

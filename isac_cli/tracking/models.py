"""Bistatic measurement models per pair (paper eqs. h1-h3) and their inversion.

State layout: 2-D ``x = [px, py, vx, vy]`` with the height prior as ``pz`` and ``vz = 0``;
3-D ``x = [px, py, vx, vy, pz, vz]`` (the 2-D state is a prefix). Measurement
``z = [R_bi, v_bi, az(, el)]``: total bistatic path [m] (the tracker restores ``dR + L``),
radar-sign range rate [m/s], azimuth and elevation at the gNB phase centre [rad].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq, minimize_scalar


def wrap_angle(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


@dataclass(frozen=True)
class BistaticModel:
    """Measurement model of one bistatic pair.

    dim : 2 or 3 (state dimension 4 or 6); height_m : the 2-D height prior;
    use_elevation : whether z carries an elevation; azimuth_model : "azimuth" (paper eq. h3,
    atan2) or "cone" (``asin(u_y)``, what a ULA along y actually measures); yaw_rad : the gNB's
    boresight azimuth [rad]: angles are in its array frame, the direction rotated by ``-yaw``
    (0: DESIGN.md's frame, boresight +x).
    """

    p_gnb_m: np.ndarray
    p_ue_m: np.ndarray
    dim: int = 2
    height_m: float = 55.0
    use_elevation: bool = False
    azimuth_model: str = "azimuth"
    yaw_rad: float = 0.0
    # the linearisation at a state, kept for the few states of one CPI: association, the update
    # and filterpy's own update ask for the same h(x) and H(x) of one predicted state
    _memo: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def _memoised(self, kind, x: np.ndarray, compute):
        out = self._memo.get((kind, x.tobytes()))
        return self._store(kind, x, compute()) if out is None else out

    def _store(self, kind, x: np.ndarray, out: np.ndarray) -> np.ndarray:
        if len(self._memo) >= 256:
            self._memo.clear()
        out.setflags(write=False)  # shared between callers: nobody may change it
        self._memo[(kind, x.tobytes())] = out
        return out

    def __getstate__(self):  # the memo is a cache, not state
        return {**self.__dict__, "_memo": {}}

    def _world(self, d: np.ndarray) -> np.ndarray:
        """A direction of the array frame in the ENU frame (rotated by ``+yaw``)."""
        if self.yaw_rad == 0.0:
            return d
        c, s = np.cos(self.yaw_rad), np.sin(self.yaw_rad)
        return np.array([c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]])

    @property
    def baseline_m(self) -> float:
        return float(np.linalg.norm(self.p_gnb_m - self.p_ue_m))

    @property
    def dim_z(self) -> int:
        return 4 if self.use_elevation else 3

    def position_velocity(self, x: np.ndarray):
        if self.dim == 2:
            return np.array([x[0], x[1], self.height_m]), np.array([x[2], x[3], 0.0])
        return np.array([x[0], x[1], x[4]]), np.array([x[2], x[3], x[5]])

    def hx(self, x: np.ndarray) -> np.ndarray:
        """Predicted measurement ``[R_bi, v_bi, az(, el)]`` of state ``x`` (:meth:`hx_rows` of one row)."""
        return self.hx_rows(np.asarray(x, float)[None])[0]

    def hx_rows(self, X: np.ndarray) -> np.ndarray:
        """Predicted measurement ``[R_bi, v_bi, az(, el)]`` of each row of ``X`` [num, n] -> [num, dim_z].

        Element-wise arithmetic and ``np.vecdot`` (the kernel of ``ndarray.dot``), so a row gives the
        same bits alone or in a stack (``tests/test_tracking.py`` checks it over random states of
        every model variant), and the same bits as the per-state loop it replaced.
        """
        X = np.asarray(X, float)
        m = len(X)
        if self.dim == 2:
            P = np.empty((m, 3))
            P[:, :2] = X[:, :2]
            P[:, 2] = self.height_m
            V = np.zeros((m, 3))
            V[:, :2] = X[:, 2:4]
        else:
            P, V = X[:, [0, 1, 4]], X[:, [2, 3, 5]]
        DG, DU = P - self.p_gnb_m, P - self.p_ue_m
        rg, ru = np.sqrt(np.vecdot(DG, DG)), np.sqrt(np.vecdot(DU, DU))
        out = np.empty((m, self.dim_z))  # filled column by column: the same values as a column stack
        out[:, 0] = rg + ru
        out[:, 1] = np.vecdot(-V, DG / rg[:, None] + DU / ru[:, None])
        if self.yaw_rad == 0.0:
            l0, l1 = DG[:, 0], DG[:, 1]
        else:
            c, s = np.cos(self.yaw_rad), np.sin(self.yaw_rad)
            l0, l1 = c * DG[:, 0] + s * DG[:, 1], -s * DG[:, 0] + c * DG[:, 1]
        if self.azimuth_model == "cone":
            out[:, 2] = np.arcsin(np.clip(l1 / rg, -1, 1))
        else:
            out[:, 2] = np.arctan2(l1, l0)
        if self.use_elevation:
            out[:, 3] = np.arctan2(DG[:, 2], np.hypot(DG[:, 0], DG[:, 1]))
        return out

    def linearise(self, states, step: float = 1e-6) -> None:
        """Compute :meth:`hx_at` and :meth:`jacobian_numeric` of several states [n] in one
        :meth:`hx_rows` call (each state and its 2n perturbations stacked) and keep them in the
        memo; rows are independent in :meth:`hx_rows`, so each result has the bits of its own call.
        """
        todo = [x for x in (np.asarray(v, float) for v in states)
                if ("hx", x.tobytes()) not in self._memo or (("J", step), x.tobytes()) not in self._memo]
        if not todo:
            return
        if len(self._memo) + 2 * len(todo) > 256:  # room for the whole batch
            self._memo.clear()
        rows = [self._perturbed(x, step) for x in todo]
        Z = self.hx_rows(np.concatenate([np.concatenate([x[None], X]) for x, (_, X) in zip(todo, rows)]))
        b = 2 * len(todo[0]) + 1
        for k, (x, (d, _)) in enumerate(zip(todo, rows)):
            z = Z[k * b:(k + 1) * b]
            self._store("hx", x, z[0].copy())
            self._store(("J", step), x, self._central_difference(z[1:], d))

    def hx_at(self, x: np.ndarray) -> np.ndarray:
        """:meth:`hx` of ``x``, computed once per state (read-only result)."""
        x = np.asarray(x, float)
        return self._memoised("hx", x, lambda: self.hx(x))

    def residual(self, z, hx):
        """``z - h(x)`` with angle components wrapped to (-pi, pi]; z : [dim_z] or [num, dim_z]."""
        y = np.asarray(z, float) - hx
        y[..., 2:] = wrap_angle(y[..., 2:])
        return y

    def jacobian_numeric(self, x: np.ndarray, step: float = 1e-6) -> np.ndarray:
        """Central-difference Jacobian ``dh/dx`` (what the paper's xApp uses) [dim_z, n];
        computed once per state and step (read-only result)."""
        x = np.asarray(x, float)
        return self._memoised(("J", step), x, lambda: self._jacobian_numeric(x, step))

    def _jacobian_numeric(self, x: np.ndarray, step: float) -> np.ndarray:
        d, X = self._perturbed(x, step)
        return self._central_difference(self.hx_rows(X), d)

    @staticmethod
    def _perturbed(x: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
        """Steps ``d_i = step max(1, |x_i|)`` [n] and the 2n states ``[x + d_i e_i; x - d_i e_i]``
        [2n, n], for one :meth:`hx_rows` call (the same bits as n pairs of hx calls)."""
        d = step * np.maximum(1.0, np.abs(x))
        E = np.diag(d)
        return d, np.concatenate([x + E, x - E])

    def _central_difference(self, Z: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Column i of ``dh/dx`` [dim_z, n]: ``(h(x + d_i e_i) - h(x - d_i e_i)) / (2 d_i)`` from
        the :meth:`_perturbed` rows' measurements ``Z`` [2n, dim_z]."""
        n = len(d)
        return (self.residual(Z[:n], Z[n:]) / (2 * d)[:, None]).T

    def jacobian_analytic(self, x: np.ndarray) -> np.ndarray:
        """Closed-form ``dh/dx`` for either azimuth model.

        "azimuth": ``d atan2(dy, dx)/dp = (-dy, dx, 0) / rho^2``; "cone": with ``u = d / r`` the
        unit vector from the gNB and ``c = asin(u_y)``, ``d c/dp = (e_y - u_y u) / (r cos c)``
        (``d u/dp = (I - u u^T) / r``), singular only at endfire ``|u_y| = 1``.
        """
        p, v = self.position_velocity(x)
        dg, du = p - self.p_gnb_m, p - self.p_ue_m
        rg, ru = np.linalg.norm(dg), np.linalg.norm(du)
        ug, uu = dg / rg, du / ru
        dR_dp = ug + uu
        # d(u)/dp = (I - u u^T) / r
        Mg = (np.eye(3) - np.outer(ug, ug)) / rg
        Mu = (np.eye(3) - np.outer(uu, uu)) / ru
        dv_dp = -(Mg + Mu) @ v
        dv_dv = -(ug + uu)
        rho2 = dg[0] ** 2 + dg[1] ** 2
        if self.azimuth_model == "cone":
            # the array axis e_y of the array frame, in ENU; the azimuth model's atan2 is
            # rotation-invariant up to the constant yaw, so its gradient is the ENU one
            ey = self._world(np.array([0.0, 1.0, 0.0]))
            uy = ey @ ug
            cos_c = np.sqrt(max(1.0 - uy ** 2, 1e-300))
            daz_dp = (ey - uy * ug) / (rg * cos_c)
        else:
            daz_dp = np.array([-dg[1] / rho2, dg[0] / rho2, 0.0])
        rows = [(dR_dp, np.zeros(3)), (dv_dp, dv_dv), (daz_dp, np.zeros(3))]
        if self.use_elevation:
            rho = np.sqrt(rho2)
            r2 = rg**2
            del_dp = np.array([-dg[0] * dg[2] / (rho * r2), -dg[1] * dg[2] / (rho * r2), rho / r2])
            rows.append((del_dp, np.zeros(3)))
        J = np.zeros((self.dim_z, 4 if self.dim == 2 else 6))
        for k, (gp, gv) in enumerate(rows):
            J[k, 0:2], J[k, 2:4] = gp[:2], gv[:2]
            if self.dim == 3:
                J[k, 4], J[k, 5] = gp[2], gv[2]
        return J

    def invert(self, z: np.ndarray, height_m: float | None = None) -> np.ndarray | None:
        """Position from one measurement: bistatic ellipsoid ∩ azimuth ∩ (elevation or height).

        With an elevation the ray from the gNB is fixed and ``r = (R^2 - |d|^2) / (2 (R + u.d))``
        with ``d = p_G - p_U``; otherwise the point on the azimuth half-plane at height
        ``height_m`` (default: the prior) whose path sum equals ``R_bi`` (beyond the path's minimum on that ray) is found by bisection;
        None when no such point exists.
        """
        R, az = float(z[0]), float(z[2])
        g = self.p_gnb_m
        if self.use_elevation and len(z) > 3 and np.isfinite(z[3]):
            el = float(z[3])
            u = self._world(np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)]))
            d = g - self.p_ue_m
            r = (R**2 - d @ d) / (2 * (R + u @ d))
            return g + r * u
        h = self.height_m if height_m is None else height_m
        if self.azimuth_model == "cone":
            return self._invert_cone(R, az, h)
        hor = self._world(np.array([np.cos(az), np.sin(az), 0.0]))

        def path(rho):
            p = np.array([g[0], g[1], h]) + rho * hor
            return np.linalg.norm(p - g) + np.linalg.norm(p - self.p_ue_m) - R

        # path(rho) is convex (a sum of norms of affine maps): take the root beyond its minimum
        top = 2 * max(R, 1.0)
        rho_min = minimize_scalar(path, bounds=(0.0, top), method="bounded", options={"xatol": 1e-9}).x
        if path(rho_min) >= 0:
            return None  # the ellipsoid does not reach the prior's height on this bearing
        rho = brentq(path, rho_min, top, xtol=1e-9)
        return np.array([g[0], g[1], h]) + rho * hor

    def _invert_cone(self, R: float, cone: float, h: float) -> np.ndarray | None:
        """The point at height ``h`` on the cone ``asin(u_y) = cone`` in front of the array
        (``dx > 0``) whose path sum equals ``R``; None when there is none.

        Parametrised by the gNB range ``r``: ``dy = r sin c``, ``dz = h - z_G``,
        ``dx = sqrt(r^2 cos^2 c - dz^2)`` (real for ``r >= |dz| / cos c``). The path
        ``r + |p(r) - p_U|`` is searched beyond its minimum, as for the azimuth model.
        """
        g = self.p_gnb_m
        s, cc = np.sin(cone), np.cos(cone)
        dz = h - g[2]
        if cc <= 1e-9:
            return None
        r0 = abs(dz) / cc

        def point(r):
            return g + self._world(np.array([np.sqrt(max(r * r * cc * cc - dz * dz, 0.0)), r * s, dz]))

        def path(r):
            return r + np.linalg.norm(point(r) - self.p_ue_m) - R

        top = r0 + 2 * max(R, 1.0)
        r_min = minimize_scalar(path, bounds=(r0, top), method="bounded", options={"xatol": 1e-9}).x
        if path(r_min) >= 0:
            return None
        return point(brentq(path, r_min, top, xtol=1e-9))

"""ITU-R P.2040-3 material parameters and Fresnel reflection coefficients.

Relative permittivity ``eps' = a f^b`` and conductivity ``sigma = c f^d`` [S/m] with f in GHz
(ITU-R P.2040-3 Table 3). The complex permittivity is ``eps = eps' - j sigma / (2 pi f eps0)``.
"""

from __future__ import annotations

import numpy as np

from ..constants import EPSILON_0

# name: (a, b, c, d)
ITU_P2040: dict[str, tuple[float, float, float, float]] = {
    "vacuum": (1.0, 0.0, 0.0, 0.0),
    "concrete": (5.24, 0.0, 0.0462, 0.7822),
    "brick": (3.91, 0.0, 0.0238, 0.16),
    "plasterboard": (2.73, 0.0, 0.0085, 0.9395),
    "wood": (1.99, 0.0, 0.0047, 1.0718),
    "glass": (6.31, 0.0, 0.0036, 1.3394),
    "ceiling_board": (1.48, 0.0, 0.0011, 1.0750),
    "chipboard": (2.58, 0.0, 0.0217, 0.7800),
    "floorboard": (3.66, 0.0, 0.0044, 1.3515),
    "marble": (7.074, 0.0, 0.0055, 0.9262),
    "metal": (1.0, 0.0, 1e7, 0.0),
    "very_dry_ground": (3.0, 0.0, 0.00015, 2.52),
    "medium_dry_ground": (15.0, -0.1, 0.035, 1.63),
    "wet_ground": (30.0, -0.4, 0.15, 1.30),
}


def complex_permittivity(material: str, freq_hz: float) -> complex:
    """Complex relative permittivity of an ITU-R P.2040 material at ``freq_hz``."""
    if material not in ITU_P2040:
        raise ValueError(f"unknown material {material!r}; expected one of {sorted(ITU_P2040)}")
    a, b, c, d = ITU_P2040[material]
    f_ghz = freq_hz / 1e9
    eps_r = a * f_ghz**b
    sigma = c * f_ghz**d
    return complex(eps_r, -sigma / (2 * np.pi * freq_hz * EPSILON_0))


def fresnel_te(cos_theta_i: np.ndarray, eps: complex) -> np.ndarray:
    """Perpendicular (TE, E normal to the plane of incidence) reflection coefficient.

    ``Gamma_TE = (cos t - sqrt(eps - sin^2 t)) / (cos t + sqrt(eps - sin^2 t))``, t from normal.
    """
    c = np.asarray(cos_theta_i, float)
    root = np.sqrt(eps - (1.0 - c**2))
    return (c - root) / (c + root)


def fresnel_tm(cos_theta_i: np.ndarray, eps: complex) -> np.ndarray:
    """Parallel (TM, E in the plane of incidence) reflection coefficient.

    ``Gamma_TM = (eps cos t - sqrt(eps - sin^2 t)) / (eps cos t + sqrt(eps - sin^2 t))``.
    A vertically polarised wave over flat ground is TM; off a vertical wall it is TE.
    """
    c = np.asarray(cos_theta_i, float)
    root = np.sqrt(eps - (1.0 - c**2))
    return (eps * c - root) / (eps * c + root)

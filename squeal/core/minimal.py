"""Minimal models with closed-form answers, for verification (docs/formulation.md, 'The 2-DOF model')."""

from __future__ import annotations

import numpy as np

from ..checks import nonnegative, positive
from ..affine import AffineOperator
from .parametric import FRICTION, ParametricSystem

__all__ = ["two_dof", "two_dof_threshold"]


def two_dof(m: float = 1.0, k11: float = 1.0e6, k22: float = 1.3e6, k12: float = 2.0e5, k3: float = 1.0e6,
            c: float = 0.0) -> ParametricSystem:
    """The 2-DOF mode-coupling model: M = m I, C = c I, K = [[k11, k12 - mu k3], [k12, k22]].

    Units: kg, N s/m, N/m. The friction term is the only non-symmetric one; it carries
    the coefficient ``mu * direction(Omega)`` (d mu, so Omega >= 0 gives +mu).
    """
    m = positive("m", m)
    for name, v in (("k11", k11), ("k22", k22), ("k3", k3)):
        positive(name, v)
    positive("k12", k12)
    nonnegative("c", c)
    eye = np.eye(2)
    K0 = np.array([[k11, k12], [k12, k22]], dtype=float)
    K1 = np.array([[0.0, -k3], [0.0, 0.0]])
    return ParametricSystem(("x1", "x2"), AffineOperator.single(m * eye), AffineOperator.single(c * eye),
                            AffineOperator((K0, K1), (1.0, FRICTION)))


def two_dof_threshold(k11: float = 1.0e6, k22: float = 1.3e6, k12: float = 2.0e5, k3: float = 1.0e6) -> float:
    """Closed-form flutter threshold of the undamped model: mu_c = ((k11-k22)^2 + 4 k12^2) / (4 k12 k3)."""
    return ((k11 - k22) ** 2 + 4 * k12**2) / (4 * k12 * k3)

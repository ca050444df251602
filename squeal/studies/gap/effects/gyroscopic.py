"""``gyroscopic``: speed terms the paper neglects, here the centrifugal stiffening of the spinning disc, on squeal rows.

``g lambda_kl Omega^2`` on each disc mode's modal stiffness, lambda_kl the Southwell coefficient of
the plate's membrane prestress (Lame's spinning annulus held at the hub, first-order geometric
stiffness of the Kirchhoff shapes: :func:`southwell_coefficients`); g = 1 is the physical value,
g in [0, 3]; absent 0. Acts on squeal rows only.

On the projected system (:meth:`~squeal.studies.gap.model.GapModel.system`) it adds the K term
``g Omega^2 V^T D V`` with the Southwell coefficients D on the disc's modal coordinates
(parameter ``gyroscopic``, dimensionless, the brake change of the effect; 0 when absent).
"""

from __future__ import annotations

import math

import numpy as np

from ....affine import AffineOperator, Parameter as SystemParameter
from ....core.coupling import disc_kinds
from .base import Effect, Parameter

__all__ = ["Gyroscopic", "EFFECT", "spin_prestress", "southwell_coefficients"]


class Gyroscopic(Effect):
    """The scaled centrifugal stiffening (see the module docstring)."""

    rank = 8
    change = "gyroscopic"

    def add_terms(self, system, analysis, model):
        """The K term ``gyroscopic * Omega ** 2`` times the projected Southwell coefficients of the variant's disc."""
        brake = analysis.brake
        V = analysis.projected.basis
        n = brake.n
        D = np.zeros((n, n))
        sy = brake.disc_slice
        # the same coefficient for +-l: the real form stays real
        D[sy, sy] = np.diag(southwell_coefficients(model.plate, brake.disc))
        return system.add_terms(K=AffineOperator.single(V.T @ D @ V, "gyroscopic * Omega ** 2"),
                                parameters=(SystemParameter("gyroscopic", 0.0, "1", "scale of the spin stiffening"),))


EFFECT = Gyroscopic("gyroscopic", "brake", Parameter("southwell_scale", "1", 0.0, 3.0, 0.0),
                    ("squeal",), "centrifugal stiffening of the spinning disc (speed terms), scale on the physical value", grid=7)


def spin_prestress(plate, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Radial and hoop membrane stress per unit rho Omega^2 (m^2) of the spinning annulus (plane stress).

    Lame's solution u = A r + B / r - (1 - nu^2) rho Omega^2 r^3 / (8 E) with u(a) = 0 (held at the
    hub) and sigma_r(b) = 0 (free rim).
    """
    a, b, nu = plate.inner_radius, plate.outer_radius, plate.poissons_ratio
    # unknowns x = E/(1-nu^2) A (1+nu), y = E/(1-nu^2) B (1-nu), per unit rho Omega^2
    lhs = np.array([[a / (1 + nu), 1 / (a * (1 - nu))], [1.0, -1 / b**2]])
    rhs = np.array([a**3 / 8, (3 + nu) * b**2 / 8])
    x, y = np.linalg.solve(lhs, rhs)
    sr = x - y / r**2 - (3 + nu) * r**2 / 8
    st = x + y / r**2 - (1 + 3 * nu) * r**2 / 8
    return sr, st


def southwell_coefficients(plate, disc) -> np.ndarray:
    """lambda_m = d(omega_m^2)/d(Omega^2) of the centrifugal stiffening of each disc mode (1).

    First-order (Rayleigh) geometric stiffness of the membrane prestress :func:`spin_prestress`
    on the Kirchhoff shapes of *plate*: ``lambda = 2 pi h int (s_r R'^2 + s_t l^2 R^2 / r^2) r dr``
    for mass-normalised modes (psi = R e^{il theta} / sqrt(rho h b^2)). Out-of-plane modes of other
    disc models take the plate's value of their (k, l); in-plane modes 0.
    """
    r, w = np.polynomial.legendre.leggauss(200)
    r = plate.inner_radius + 0.5 * (r + 1) * (plate.outer_radius - plate.inner_radius)
    w = 0.5 * (plate.outer_radius - plate.inner_radius) * w
    sr, st = spin_prestress(plate, r)
    kinds = disc_kinds(disc)
    ks = sorted({int(k) for k, t in zip(disc.k, kinds) if t == "out_of_plane"}) or [0]
    L = int(max(abs(int(l)) for l in disc.l)) if len(disc.l) else 0
    ref = plate.modes(nodal_circles=ks, max_nodal_diameters=L)
    R, dR = ref.radial(r), ref.radial(r, derivative=1)
    scale = 2 * math.pi / plate.outer_radius**2  # rho h (integral) / (rho h b^2) of the mass-normalised shapes
    lam_ref = scale * ((sr * dR**2 + st * (ref.l[:, None] ** 2) * R**2 / r**2) * r * w).sum(axis=1)
    table = {(int(k), int(l)): v for k, l, v in zip(ref.k, ref.l, lam_ref)}
    return np.array([table.get((int(k), int(l)), 0.0) if t == "out_of_plane" else 0.0
                     for k, l, t in zip(disc.k, disc.l, kinds)])

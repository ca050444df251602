"""The spinning disc of the virtual rig: centrifugal prestress and its geometric stiffness.

The truth of ``gyroscopic`` (speed terms the paper neglects), written from the plane-stress
elasticity of a rotating annulus and the rig's own Legendre-Ritz plate, nothing of the diagnosis.

Prestress (plane stress, thin annulus a <= r <= b spinning at Omega, body force rho Omega^2 r):
the radial displacement ``u = r/E [(1 - nu) C1 + (1 + nu) C2 / r^2 - (1 - nu^2) q r^2 / 8]``
with ``q = rho Omega^2`` gives the Lame-type stresses::

    sigma_r     = C1 - C2 / r^2 - (3 + nu) q r^2 / 8
    sigma_theta = C1 + C2 / r^2 - (1 + 3 nu) q r^2 / 8

which satisfy the radial equilibrium ``d(r sigma_r)/dr - sigma_theta + q r^2 = 0``. The disc is
fixed at the hub (u(a) = 0) and free at the rim (sigma_r(b) = 0): two linear equations for C1, C2,
both proportional to q.

Geometric stiffness (rotating frame): the membrane prestress adds the strain energy
``U_g = h/2 int int (sigma_r w_r^2 + sigma_theta (w_theta / r)^2) r dr dtheta``; for
``w = W(r) cos n theta`` and per unit angle factor (the convention of
:class:`~squeal.bench.rig.ritz.RitzPlate`) the Ritz matrix is::

    K_g = h int (sigma_r W' W'^T + sigma_theta n^2 W W^T / r^2) r dr

proportional to Omega^2. The plate spinning at Omega (``RitzPlate(spin_rad_s=Omega)``) solves
``(K + K_g(Omega)) c = omega^2 M c``: the natural frequencies in the rotating frame,
``omega_kn(Omega)^2 = omega_kn(0)^2 + lambda_kn Omega^2 + O(Omega^4)`` (the Southwell form; the
mode shapes adapt to the prestress, so the full Ritz solve is exact beyond first order).

The brake truth: the rig's coarse reference brake (Eq. 24, unprojected, its own eigen solve) with
the disc modal stiffness of every disc mode (k, l) raised by
``omega_k|l|(Omega)^2 - omega_k|l|(0)^2`` of the spinning Ritz plate (the rotating-frame stiffening;
the kinematic -l^2 Omega^2 and Coriolis 2 l Omega terms of the moving-load formulation are already
in the brake), at squeal tests at several disc speeds: the unstable modes in the band become
squeal rows with frequency and growth rate (the eigenvalue; no time-domain record: the rig hears
every mode that grows).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ...checks import positive
from ...errors import ParameterError
from .legendre import legendre_table
from .measure import Row
from dataclasses import replace
from ...core.system import SecondOrderSystem
from .friction import rig_brake
from ...core.eigen import solve_standard, spectrum

__all__ = ["CentrifugalPrestress", "geometric_stiffness", "stiffening", "spinning_squeal_rows"]

_BAND_HZ = (500.0, 10000.0)


@dataclass(frozen=True)
class CentrifugalPrestress:
    """Plane-stress prestress of an annulus a <= r <= b spinning at *spin_rad_s*, u(a) = 0, sigma_r(b) = 0.

    Parameters
    ----------
    inner_radius, outer_radius : float
        a, b (m).
    youngs_modulus, poissons_ratio, density : float
        E (Pa), nu, rho (kg/m^3).
    spin_rad_s : float
        Omega (rad/s); the stresses scale with Omega^2.
    """

    inner_radius: float
    outer_radius: float
    youngs_modulus: float
    poissons_ratio: float
    density: float
    spin_rad_s: float = 0.0

    def __post_init__(self):
        for name in ("inner_radius", "outer_radius", "youngs_modulus", "density"):
            positive(name, getattr(self, name))
        if not self.inner_radius < self.outer_radius:
            raise ParameterError(f"inner_radius must be < outer_radius but found {self.inner_radius} >= {self.outer_radius}")
        if not -1.0 < self.poissons_ratio < 0.5:
            raise ParameterError(f"poissons_ratio must lie in (-1, 0.5) but found {self.poissons_ratio}")
        if not math.isfinite(self.spin_rad_s):
            raise ParameterError(f"spin_rad_s must be finite but found {self.spin_rad_s}")

    @classmethod
    def of(cls, plate, spin_rad_s: float) -> "CentrifugalPrestress":
        """The prestress of a :class:`~squeal.bench.rig.ritz.RitzPlate`'s annulus at *spin_rad_s*."""
        return cls(plate.inner_radius, plate.outer_radius, plate.youngs_modulus, plate.poissons_ratio, plate.density,
                   float(spin_rad_s))

    @property
    def constants(self) -> tuple[float, float]:
        """(C1 (Pa), C2 (Pa m^2)) from u(a) = 0 and sigma_r(b) = 0."""
        a, b, nu = self.inner_radius, self.outer_radius, self.poissons_ratio
        q = self.density * self.spin_rad_s**2
        A = np.array([[1.0 - nu, (1.0 + nu) / a**2], [1.0, -1.0 / b**2]])
        rhs = np.array([(1.0 - nu**2) * q * a**2 / 8.0, (3.0 + nu) * q * b**2 / 8.0])
        c1, c2 = np.linalg.solve(A, rhs)
        return float(c1), float(c2)

    def sigma_r(self, r) -> np.ndarray:
        """Radial stress (Pa) at radii *r* (m)."""
        r = np.asarray(r, dtype=float)
        c1, c2 = self.constants
        return c1 - c2 / r**2 - (3.0 + self.poissons_ratio) * self.density * self.spin_rad_s**2 * r**2 / 8.0

    def sigma_theta(self, r) -> np.ndarray:
        """Hoop stress (Pa) at radii *r* (m)."""
        r = np.asarray(r, dtype=float)
        c1, c2 = self.constants
        return c1 + c2 / r**2 - (1.0 + 3.0 * self.poissons_ratio) * self.density * self.spin_rad_s**2 * r**2 / 8.0

    def displacement(self, r) -> np.ndarray:
        """Radial displacement u (m) at radii *r* (m)."""
        r = np.asarray(r, dtype=float)
        nu = self.poissons_ratio
        c1, c2 = self.constants
        q = self.density * self.spin_rad_s**2
        return r / self.youngs_modulus * ((1 - nu) * c1 + (1 + nu) * c2 / r**2 - (1 - nu**2) * q * r**2 / 8.0)


def geometric_stiffness(plate, n: int, prestress: CentrifugalPrestress) -> np.ndarray:
    """Ritz geometric-stiffness matrix of order *n* (per unit angle factor) of *plate* under *prestress*.

    ``K_g = h int (sigma_r W' W'^T + sigma_theta n^2 W W^T / r^2) r dr`` on the plate's Gauss
    rule and basis (:meth:`~squeal.bench.rig.ritz.RitzPlate.matrices` adds it when ``spin_rad_s != 0``).
    """
    a, b = plate.inner_radius, plate.outer_radius
    x, wx, _ = legendre_table(plate.degree, plate.degree + 40)
    r = a + 0.5 * (b - a) * (x + 1)
    w = wx * 0.5 * (b - a) * r
    W0, W1, _ = plate._basis("gauss")
    sr, st = prestress.sigma_r(r), prestress.sigma_theta(r)
    return plate.thickness * ((W1 * (w * sr)) @ W1.T + n**2 * (W0 * (w * st / r**2)) @ W0.T)


@functools.lru_cache(maxsize=64)
def _family_omega2(plate, n: int, spin: float, count: int) -> np.ndarray:
    w2, _ = replace(plate, spin_rad_s=float(spin)).omega2(n)
    return w2[:count]


def stiffening(plate, spin_rad_s: float, k, n) -> np.ndarray:
    """``omega_kn(Omega)^2 - omega_kn(0)^2`` (rad^2/s^2) of the spinning Ritz *plate* for each (k, n) (clamped edge)."""
    k = np.asarray(k, dtype=int)
    n = np.abs(np.asarray(n, dtype=int))
    count = int(k.max()) + 1 if k.size else 1
    out = np.empty(k.size)
    for i, (kk, nn) in enumerate(zip(k, n)):
        out[i] = _family_omega2(plate, int(nn), float(spin_rad_s), count)[kk] - _family_omega2(plate, int(nn), 0.0, count)[kk]
    return out


def spinning_system(plate, spin_rad_s: float, *, mu: float, pressure: float):
    """Eq. 24 of the rig's coarse brake at (mu, Omega) with the disc's rotating-frame stiffening added."""
    brake = rig_brake(pressure=pressure).brake
    point = brake.system.point(float(mu), float(spin_rad_s))
    sys0 = brake.system.at(point)
    K = np.array(sys0.K, dtype=complex if np.iscomplexobj(sys0.K) else float)
    idx = np.arange(brake.n)[brake.disc_slice]
    # l^2-independent of the sign of l: the same value on the cos and sin coordinates of the real form
    K[idx, idx] += stiffening(plate, spin_rad_s, brake.disc_k, brake.disc_l)
    return SecondOrderSystem(sys0.M, sys0.C, K, sys0.labels)


def spinning_squeal_rows(plate, speeds, *, mu: float = 0.7, pressure: float = 1.0e6, max_modes: int = 8,
                         band_hz=_BAND_HZ) -> list[Row]:
    """Squeal rows of the spinning-disc brake: the *max_modes* fastest-growing unstable modes per speed.

    Each row: frequency (Hz), growth rate sigma_per_s (1/s) of the eigenvalue, the speed and mu.
    """
    rows = []
    for spin in speeds:
        spec = spectrum(spinning_system(plate, float(spin), mu=mu, pressure=pressure), solve_standard).band(*band_hz)
        cand = [i for i in np.argsort(-spec.sigma) if spec.sigma[i] > 0][:max_modes]
        for i in sorted(cand, key=lambda j: spec.frequency_hz[j]):
            rows.append(Row("squeal", float(spec.frequency_hz[i]), omega_rad_s=float(spin), friction_coefficient=float(mu),
                            line_pressure_pa=float(pressure), sigma_per_s=float(spec.sigma[i])))
    return rows

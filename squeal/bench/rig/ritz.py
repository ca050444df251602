"""The rig's own Kirchhoff annular plate: Legendre-Ritz from the energy functional.

This is the virtual rig's truth for the thin disc. It is written from the energy functional
alone and shares no code with the exact Bessel solver of :mod:`squeal.disc.plate` (which the
diagnosis uses), so a diagnosis that agrees with it agrees with physics, not with itself.
For ``w = W(r) cos(n theta)`` the energies per unit angle factor are::

    U = D/2 int [ (W'' + W'/r - n^2 W/r^2)^2
                  - 2(1-nu) ( W''(W'/r - n^2 W/r^2) - n^2 (W'/r - W/r^2)^2 ) ] r dr
        + k_w a W(a)^2/2 + k_phi a W'(a)^2/2
    T = rho h omega^2/2 int W^2 r dr

Ritz basis: orthonormal Legendre polynomials P_j(x), x in [-1, 1] mapped onto [a, b],
multiplied by (1 + x)^2 for a clamped edge; the full basis plus the spring energy for an
elastic or free edge. The generalised eigenproblem is solved in shift-inverted form
``M c = mu (K + s M) c``, ``omega^2 = 1/mu - s``, which keeps the low modes accurate to ~1e-12.

:class:`AsymmetricDisc` couples the symmetric modes through lumped masses (balancing masses
at given radii and angles): a Rayleigh-Ritz solve on the basis of the symmetric plate's cos and
sin modes, which splits every doublet whose shape moves at a mass and reduces exactly to the
symmetric disc when the masses vanish.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.polynomial import legendre as npleg

from ...checks import nonnegative, positive
from ...errors import ParameterError
from .legendre import legendre_table
from .rotating import CentrifugalPrestress, geometric_stiffness

__all__ = ["RitzPlate", "RitzModes", "AsymmetricDisc", "PointMass", "HarmonicDisc"]

_SHIFT = 1.0e4  # rad^2/s^2 (~16 Hz): shift of the inverted eigenproblem


@dataclass(frozen=True)
class RitzModes:
    """Out-of-plane modes of the rig's Ritz plate: one row per (k, n), n >= 0 (cos family).

    Attributes
    ----------
    k, n : ndarray of int
        Radial index (ascending frequency within an order) and nodal diameters.
    omega : ndarray
        Natural circular frequencies (rad/s).
    coef : tuple of ndarray
        Ritz coefficients per mode (mass-normalised over the full disc, cos n theta shape).
    plate : RitzPlate
    """

    k: np.ndarray
    n: np.ndarray
    omega: np.ndarray
    coef: tuple
    plate: "RitzPlate"

    def __post_init__(self):
        m = self.k.shape[0]
        for name in ("n", "omega"):
            if getattr(self, name).shape != (m,):
                raise ParameterError(f"RitzModes.{name}: expected ({m},) but found {getattr(self, name).shape}")
        if len(self.coef) != m:
            raise ParameterError(f"RitzModes.coef: expected {m} coefficient vectors but found {len(self.coef)}")

    def __len__(self) -> int:
        return self.k.size

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.omega / (2 * math.pi)

    def radial(self, r) -> np.ndarray:
        """W(r) of every mode at radii *r*: shape (modes, len r)."""
        r = np.atleast_1d(np.asarray(r, dtype=float))
        return np.array([self.plate.radial(c, r) for c in self.coef])


@dataclass(frozen=True)
class RitzPlate:
    """Kirchhoff annular plate a <= r <= b, free outer edge, inner edge on springs (SI units).

    Parameters
    ----------
    inner_radius, outer_radius, thickness : float
        a, b, h (m).
    youngs_modulus, poissons_ratio, density : float
        E (Pa), nu, rho (kg/m^3).
    k_w, k_phi : float
        Distributed translational (N/m^2) and rotational (N/rad) stiffness of the inner edge;
        ``inf`` for both is the clamped edge (mixed rigid/elastic is not supported).
    degree : int
        Legendre degree of the radial basis (40: converged to ~1e-9 for the first 7 modes of
        orders 0..20, see the tests).
    spin_rad_s : float
        Disc speed Omega (rad/s): the centrifugal prestress's geometric stiffness
        (:mod:`squeal.bench.rig.rotating`, hub fixed in-plane, rim free) joins the stiffness, and the
        frequencies are those of the rotating frame; 0 is the plate at rest.
    """

    inner_radius: float = 0.045
    outer_radius: float = 0.133
    thickness: float = 0.012
    youngs_modulus: float = 1.2e11
    poissons_ratio: float = 0.211
    density: float = 7200.0
    k_w: float = math.inf
    k_phi: float = math.inf
    degree: int = 40
    spin_rad_s: float = 0.0

    def __post_init__(self):
        for name in ("inner_radius", "outer_radius", "thickness", "youngs_modulus", "density"):
            positive(name, getattr(self, name))
        if not self.inner_radius < self.outer_radius:
            raise ParameterError(f"inner_radius must be < outer_radius but found {self.inner_radius} >= {self.outer_radius}")
        if not -1.0 < self.poissons_ratio < 0.5:
            raise ParameterError(f"poissons_ratio must lie in (-1, 0.5) but found {self.poissons_ratio}")
        kw = nonnegative("k_w", self.k_w, allow_inf=True)
        kp = nonnegative("k_phi", self.k_phi, allow_inf=True)
        if math.isinf(kw) != math.isinf(kp):
            raise ParameterError("k_w and k_phi must be both inf (clamped) or both finite (elastic edge)")
        if not 4 <= int(self.degree) <= 80:
            raise ParameterError(f"degree must lie in [4, 80] but found {self.degree}")

    @property
    def clamped(self) -> bool:
        return math.isinf(self.k_w)

    @property
    def flexural_rigidity(self) -> float:
        return self.youngs_modulus * self.thickness**3 / (12.0 * (1.0 - self.poissons_ratio**2))

    @property
    def mass(self) -> float:
        """Total disc mass (kg)."""
        return self.density * self.thickness * math.pi * (self.outer_radius**2 - self.inner_radius**2)

    def _basis(self, which: str):
        """Basis and r-derivatives 0..2 at the Gauss radii ('gauss') or at r = a ('edge')."""
        x, _, p = legendre_table(self.degree, self.degree + 40)
        p = p[:, :, :-1] if which == "gauss" else p[:, :, -1:]
        xs = x if which == "gauss" else np.array([-1.0])
        if self.clamped:
            s0, s1 = (1 + xs) ** 2, 2 * (1 + xs)
            p = np.array([s0 * p[0], s1 * p[0] + s0 * p[1], 2.0 * p[0] + 2 * s1 * p[1] + s0 * p[2]])
        jac = 0.5 * (self.outer_radius - self.inner_radius)
        return p / jac ** np.arange(3)[:, None, None]

    def radial(self, coef: np.ndarray, r: np.ndarray) -> np.ndarray:
        """W(r) for Ritz coefficients *coef* at radii *r* (inside [a, b])."""
        a, b = self.inner_radius, self.outer_radius
        x = 2 * (np.asarray(r, dtype=float) - a) / (b - a) - 1
        vals = np.zeros((self.degree + 1, x.size))
        for j in range(self.degree + 1):
            c = np.zeros(j + 1)
            c[j] = math.sqrt(j + 0.5)
            vals[j] = npleg.legval(x, c)
        if self.clamped:
            vals = vals * (1 + x) ** 2
        return coef @ vals

    def matrices(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Ritz stiffness and mass matrices of order *n* (per unit angle factor)."""
        a, b, nu = self.inner_radius, self.outer_radius, self.poissons_ratio
        x, wx, _ = legendre_table(self.degree, self.degree + 40)
        r = a + 0.5 * (b - a) * (x + 1)
        w = wx * 0.5 * (b - a) * r
        W0, W1, W2 = self._basis("gauss")
        kap_t = W1 / r - n**2 * W0 / r**2
        twist = W1 / r - W0 / r**2
        K = self.flexural_rigidity * (
            ((W2 + kap_t) * w) @ (W2 + kap_t).T
            - (1 - nu) * ((W2 * w) @ kap_t.T + (kap_t * w) @ W2.T)
            + 2 * (1 - nu) * n**2 * (twist * w) @ twist.T
        )
        M = self.density * self.thickness * (W0 * w) @ W0.T
        if not self.clamped:
            e0, e1, _ = self._basis("edge")[:, :, 0]
            K = K + self.k_w * a * np.outer(e0, e0) + self.k_phi * a * np.outer(e1, e1)
        if self.spin_rad_s != 0.0:
            K = K + geometric_stiffness(self, n, CentrifugalPrestress.of(self, self.spin_rad_s))
        return K, M

    def omega2(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Ascending omega^2 (rad^2/s^2) of order *n* and the coefficient vectors (columns).

        Coefficients are normalised to ``c^T M c = 1`` for the per-unit-angle mass; the
        full-disc normalisation of a ``cos n theta`` shape divides by ``sqrt(pi)`` (n > 0) or
        ``sqrt(2 pi)`` (n = 0).
        """
        K, M = self.matrices(n)
        mu, vec = scipy.linalg.eigh(M, K + _SHIFT * M)
        order = np.argsort(mu)[::-1]
        mu, vec = mu[order], vec[:, order]
        vec = vec / np.sqrt(np.einsum("ij,ij->j", vec, M @ vec))
        return 1.0 / mu - _SHIFT, vec

    def modes(self, max_nodal_circles: int = 0, max_nodal_diameters: int = 9) -> RitzModes:
        """Modes k = 0..K, n = 0..N (one per (k, n); the sin twin of n > 0 has the same frequency).

        Rigid-body modes of a free edge come out with omega ~ 0 and are dropped.
        """
        ks, ns, om, coef = [], [], [], []
        for n in range(max_nodal_diameters + 1):
            w2, vec = self.omega2(n)
            keep = np.flatnonzero(w2 > 1.0)[: max_nodal_circles + 1]
            norm = math.sqrt(2 * math.pi if n == 0 else math.pi)
            for k, i in enumerate(keep):
                ks.append(k)
                ns.append(n)
                om.append(math.sqrt(w2[i]))
                c = vec[:, i] / norm
                s = np.sign(self.radial(c, np.array([self.outer_radius]))[0]) or 1.0
                coef.append(s * c)
        return RitzModes(np.array(ks), np.array(ns), np.array(om), tuple(coef), self)


@dataclass(frozen=True)
class PointMass:
    """A lumped mass (kg) on the disc at radius (m) and angle (rad)."""

    mass: float
    radius: float
    angle: float

    def __post_init__(self):
        nonnegative("mass", self.mass)
        positive("radius", self.radius)


@dataclass(frozen=True)
class AsymmetricDisc:
    """The Ritz plate with lumped masses: doublets split.

    Rayleigh-Ritz on the basis of the symmetric plate's modes ``W_kn(r) cos n theta`` and
    ``W_kn(r) sin n theta`` (k = 0..K, n = 0..N; mass-normalised). With point masses m_p at
    (r_p, theta_p)::

        K = diag(omega_kn^2),   M = I + sum_p m_p phi(r_p, theta_p) phi(r_p, theta_p)^T

    The modes returned are the lowest ones of that problem; each keeps the label (k, n) of the
    basis mode with the largest share (the split pair of a doublet shares (k, n)).
    """

    plate: RitzPlate
    masses: tuple = field(default_factory=tuple)
    basis_circles: int = 3
    basis_diameters: int = 16

    def __post_init__(self):
        for m in self.masses:
            if not isinstance(m, PointMass):
                raise ParameterError(f"masses: expected PointMass entries but found {type(m).__name__}")
            if not self.plate.inner_radius <= m.radius <= self.plate.outer_radius:
                raise ParameterError(f"PointMass.radius must lie in [a, b] but found {m.radius}")

    def modes(self, max_nodal_circles: int = 0, max_nodal_diameters: int = 9):
        """(k, n, frequency_hz) arrays of the modes with labels k <= K, n <= N, ascending."""
        sym = self.plate.modes(max(self.basis_circles, max_nodal_circles), max(self.basis_diameters, max_nodal_diameters + 4))
        cols = []  # (k, n, trig, omega, coefficient)
        for i in range(len(sym)):
            cols.append((sym.k[i], sym.n[i], "cos", sym.omega[i]))
            if sym.n[i] > 0:
                cols.append((sym.k[i], sym.n[i], "sin", sym.omega[i]))
        m = len(cols)
        M = np.eye(m)
        for pm in self.masses:
            W = sym.radial(np.array([pm.radius]))[:, 0]
            phi = np.empty(m)
            idx = {}
            for j, (k, n, trig, _) in enumerate(cols):
                i = idx.setdefault((k, n), int(np.flatnonzero((sym.k == k) & (sym.n == n))[0]))
                phi[j] = W[i] * (math.cos(n * pm.angle) if trig == "cos" else math.sin(n * pm.angle))
            M += pm.mass * np.outer(phi, phi)
        K = np.diag([c[3] ** 2 for c in cols])
        w2, vec = scipy.linalg.eigh(K, M)
        k, n = _family_labels(vec, np.array([c[0] for c in cols]), np.array([c[1] for c in cols]))
        keep = (k <= max_nodal_circles) & (n <= max_nodal_diameters)
        return k[keep], n[keep], np.sqrt(np.clip(w2[keep], 0.0, None)) / (2 * math.pi)


def _family_labels(vec: np.ndarray, k: np.ndarray, n: np.ndarray) -> tuple:
    """(k, n) of every Ritz mode (column of *vec*, M-orthonormal over the symmetric modes' functions labelled *k*, *n*).

    Each family (k, n) keeps as many modes as it has functions (one for n = 0, two for a doublet):
    the modes are assigned to the families' slots by the largest total share, the sum of the squared
    coefficients over the family's functions (one-to-one). Labelling each mode by its largest
    coefficient alone gave two (0,0) modes and one (0,1) where a mass mixes the two (they lie 1 %
    apart on the paper's disc), and the rows then stood at their mean, a frequency no mode has.
    """
    fams = sorted(set(zip(k.tolist(), n.tolist())))
    share = np.stack([np.sum(vec[(k == a) & (n == b)] ** 2, axis=0) for a, b in fams], axis=1)  # (modes, families)
    slots = np.concatenate([[c] * int(np.sum((k == a) & (n == b))) for c, (a, b) in enumerate(fams)])
    rows, cols = scipy.optimize.linear_sum_assignment(-share[:, slots])
    fam = np.empty(vec.shape[1], dtype=int)
    fam[rows] = slots[cols]
    return np.array([fams[c][0] for c in fam]), np.array([fams[c][1] for c in fam])


@dataclass(frozen=True)
class HarmonicDisc:
    """The Ritz plate with a circumferential density variation ``rho(theta) = rho0 (1 + sum_n eps_n cos n (theta - theta_n))``.

    Rayleigh-Ritz on the basis of the symmetric plate's modes ``W_kn(r) cos n theta`` and
    ``W_kn(r) sin n theta`` (mass-normalised), exactly as :class:`AsymmetricDisc` does for point
    masses: ``K = diag(omega_kn^2)``, ``M = I + dM`` with
    ``dM_ij = [rho h int W_i W_j r dr] [int eps(theta) t_i(theta) t_j(theta) dtheta]`` (the variation
    is uniform in r), both integrals by quadrature (Gauss-Legendre in r, the trapezoidal rule in
    theta, exact for these trigonometric polynomials). No perturbation theory: every coupling
    the harmonics make between families is kept.

    Parameters
    ----------
    plate : RitzPlate
    harmonics : tuple of (order n, amplitude eps_n, phase theta_n in rad)
    """

    plate: RitzPlate
    harmonics: tuple = ()
    basis_circles: int = 2
    basis_diameters: int = 16

    def __post_init__(self):
        for h in self.harmonics:
            if len(h) != 3 or int(h[0]) != h[0] or h[0] < 0 or not abs(h[1]) < 0.5:
                raise ParameterError(f"harmonics: expected (order >= 0, |eps| < 0.5, phase) but found {h}")

    def modes(self, max_nodal_circles: int = 0, max_nodal_diameters: int = 9):
        """(k, n, frequency_hz) arrays of the modes with labels k <= K, n <= N, ascending."""
        p = self.plate
        sym = p.modes(max(self.basis_circles, max_nodal_circles), max(self.basis_diameters, max_nodal_diameters + 4))
        cols = []
        for i in range(len(sym)):
            cols.append((i, "cos"))
            if sym.n[i] > 0:
                cols.append((i, "sin"))
        x, wx = npleg.leggauss(80)
        r = p.inner_radius + 0.5 * (p.outer_radius - p.inner_radius) * (x + 1)
        wr = wx * 0.5 * (p.outer_radius - p.inner_radius) * r
        W = sym.radial(r)  # (modes, radii), mass-normalised over the full disc
        radial = p.density * p.thickness * (W * wr) @ W.T
        nt = 512
        th = 2 * math.pi * np.arange(nt) / nt
        eps = np.zeros(nt)
        for n, e, ph in self.harmonics:
            eps += e * np.cos(n * (th - ph))
        T = np.array([np.cos(sym.n[i] * th) if t == "cos" else np.sin(sym.n[i] * th) for i, t in cols])
        ang = (T * eps * (2 * math.pi / nt)) @ T.T
        idx = np.array([i for i, _ in cols])
        M = np.eye(len(cols)) + radial[np.ix_(idx, idx)] * ang
        K = np.diag(sym.omega[idx] ** 2)
        w2, vec = scipy.linalg.eigh(K, M)
        k, n = _family_labels(vec, sym.k[idx], sym.n[idx])
        keep = (k <= max_nodal_circles) & (n <= max_nodal_diameters)
        return k[keep], n[keep], np.sqrt(np.clip(w2[keep], 0.0, None)) / (2 * math.pi)

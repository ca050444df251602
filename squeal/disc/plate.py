"""The disc as a Kirchhoff annular plate: exact Bessel modes with an elastic inner edge (paper section 2).

The plate occupies a <= r <= b, thickness h. The outer edge is free. The inner edge is clamped,
free, or held by distributed springs: k_w (N/m per metre of edge, i.e. N/m^2) against
deflection and k_phi (N m/rad per metre of edge, i.e. N/rad) against slope. For ``n = |l|``
nodal diameters the radial function is::

    R(r) = A J_n(beta r) + B Y_n(beta r) + C I_n(beta r) + D K_n(beta r),  beta^4 = rho h omega^2 / D

and the four edge conditions give a 4 x 4 frequency determinant. Natural boundary conditions
(derived from the energy of :mod:`squeal.disc.radial_fe`)::

    r = b:  W'' + nu (W'/r - n^2 W/r^2) = 0,      (nabla^2 W)' - (1-nu) n^2/r^2 (W' - W/r) = 0
    r = a:  D [W'' + nu (W'/r - n^2 W/r^2)] = k_phi W',
            D [(nabla^2 W)' - (1-nu) n^2/r^2 (W' - W/r)] + k_w W = 0

Scaling: the four basis functions are divided by continuous positive scales (I_n by I_n(beta b),
K_n by K_n(beta a), J_n and Y_n by their edge magnitudes) and each row by its leading
magnitude, so the determinant is O(1), continuous, and free of the overflow of I_n and K_n.
Roots are bracketed one by one below the conforming finite-element upper bounds of
:func:`squeal.disc.radial_fe.radial_fe_eigenvalues`, so none is missed or counted twice.

Modes are normalised as in Eq. 5-6: ``psi = R e^{i l theta} / sqrt(rho h b^2)`` with
``int int rho h conj(psi_k) psi_m r dr dtheta = delta_km``, i.e. ``int R^2 r dr = b^2/(2 pi)``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.special as sp

from ..checks import in_open_interval, nonnegative, positive
from ..errors import ParameterError
from .radial_fe import radial_fe_eigenvalues

__all__ = ["Annulus", "InnerEdge", "AnnularPlate", "PlateModes"]

_QUAD_X, _QUAD_W = np.polynomial.legendre.leggauss(160)


@dataclass(frozen=True)
class InnerEdge:
    """Elastic support of the plate's inner edge, per metre of edge length.

    Parameters
    ----------
    translational_stiffness : float
        k_w in N/m^2 (N/m of deflection per metre of edge); ``inf`` is rigid.
    rotational_stiffness : float
        k_phi in N/rad (N m/rad per metre of edge); ``inf`` is rigid.
    """

    translational_stiffness: float = math.inf
    rotational_stiffness: float = math.inf

    def __post_init__(self):
        object.__setattr__(
            self, "translational_stiffness", nonnegative("translational_stiffness", self.translational_stiffness, allow_inf=True)
        )
        object.__setattr__(
            self, "rotational_stiffness", nonnegative("rotational_stiffness", self.rotational_stiffness, allow_inf=True)
        )

    @classmethod
    def clamped(cls) -> "InnerEdge":
        """Rigid inner edge (the paper's 'rigid boundary')."""
        return cls(math.inf, math.inf)

    @classmethod
    def free(cls) -> "InnerEdge":
        """No support: the free annular plate, with rigid-body modes at 0 Hz."""
        return cls(0.0, 0.0)

    @property
    def is_clamped(self) -> bool:
        return math.isinf(self.translational_stiffness) and math.isinf(self.rotational_stiffness)

    def describe(self) -> str:
        if self.is_clamped:
            return "clamped"
        return f"elastic (k_w = {self.translational_stiffness:.4g} N/m^2, k_phi = {self.rotational_stiffness:.4g} N/rad)"


def check_annulus(obj, edge_type: type, positive_names=()) -> None:
    """Validate (and normalise) the annulus fields of a frozen disc dataclass in place.

    Shared by the plate models: a < b, h, E, rho (and *positive_names*) > 0, nu in (-1, 0.5),
    damping ratio >= 0, and ``obj.edge`` an instance of *edge_type*.
    """
    for name in ("inner_radius", "outer_radius", "thickness", "youngs_modulus", "density", *positive_names):
        object.__setattr__(obj, name, positive(name, getattr(obj, name)))
    object.__setattr__(obj, "poissons_ratio", in_open_interval("poissons_ratio", obj.poissons_ratio, -1.0, 0.5))
    object.__setattr__(obj, "damping_ratio", nonnegative("damping_ratio", obj.damping_ratio))
    if obj.inner_radius >= obj.outer_radius:
        raise ParameterError(f"inner_radius must be < outer_radius but found a = {obj.inner_radius} >= b = {obj.outer_radius}")
    if not isinstance(obj.edge, edge_type):
        raise ParameterError(f"edge must be an {edge_type.__name__} but found {type(obj.edge).__name__}")


@dataclass(frozen=True)
class Annulus:
    """Geometry and material of an annular disc a <= r <= b, shared by the disc models.

    Parameters
    ----------
    inner_radius, outer_radius : float
        a and b (m), 0 < a < b.
    thickness : float
        h (m).
    youngs_modulus : float
        E (Pa).
    poissons_ratio : float
        nu, in (-1, 0.5).
    density : float
        rho (kg/m^3).
    """

    inner_radius: float
    outer_radius: float
    thickness: float
    youngs_modulus: float
    poissons_ratio: float
    density: float

    def annulus(self) -> dict:
        """The six geometry and material fields as keyword arguments (for another disc model)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(Annulus)}

    @property
    def flexural_rigidity(self) -> float:
        """D = E h^3 / (12 (1 - nu^2)) in N m."""
        return self.youngs_modulus * self.thickness**3 / (12.0 * (1.0 - self.poissons_ratio**2))

    @property
    def membrane_stiffness(self) -> float:
        """A = E h / (1 - nu^2) in N/m."""
        return self.youngs_modulus * self.thickness / (1.0 - self.poissons_ratio**2)

    @property
    def mass_per_area(self) -> float:
        """rho h in kg/m^2."""
        return self.density * self.thickness


@dataclass(frozen=True)
class AnnularPlate(Annulus):
    """A Kirchhoff annular plate, free at r = b, supported by :class:`InnerEdge` at r = a.

    Parameters
    ----------
    inner_radius, outer_radius, thickness, youngs_modulus, poissons_ratio, density
        Geometry and material (:class:`Annulus`).
    edge : InnerEdge
        Inner-edge support; clamped by default.
    damping_ratio : float
        Modal damping ratio xi of every disc mode (the paper uses 0).
    """

    edge: InnerEdge = field(default_factory=InnerEdge.clamped)
    damping_ratio: float = 0.0

    def __post_init__(self):
        check_annulus(self, InnerEdge)

    def beta(self, omega: float | np.ndarray) -> np.ndarray:
        """Wave number beta (1/m) of angular frequency omega (rad/s): beta^4 = rho h omega^2 / D."""
        return (self.mass_per_area * np.asarray(omega, dtype=float) ** 2 / self.flexural_rigidity) ** 0.25

    def omega(self, beta: float | np.ndarray) -> np.ndarray:
        """Angular frequency (rad/s) of wave number beta (1/m)."""
        return np.asarray(beta, dtype=float) ** 2 * math.sqrt(self.flexural_rigidity / self.mass_per_area)

    # ------------------------------------------------------------------ frequency determinant
    def boundary_matrix(self, n: int, beta: float) -> np.ndarray:
        """The scaled 4 x 4 edge-condition matrix of order *n* at wave number *beta* (1/m).

        Rows: inner moment, inner shear, outer moment, outer shear. Columns: the scaled
        J, Y, I, K basis. Its determinant vanishes at the natural frequencies.
        """
        a, b = self.inner_radius, self.outer_radius
        Wa = _basis(n, beta, np.array([a]), a, b)[:, :, 0]  # (4 derivatives, 4 functions)
        Wb = _basis(n, beta, np.array([b]), a, b)[:, :, 0]
        D = self.flexural_rigidity
        kw, kp = self.edge.translational_stiffness, self.edge.rotational_stiffness
        nu = self.poissons_ratio
        rows = np.empty((4, 4))
        ma, va = _moment(Wa, a, n, nu), _shear(Wa, a, n, nu)
        if math.isinf(kp):
            rows[0] = Wa[1] / beta
        else:
            rows[0] = (D * ma - kp * Wa[1]) / (D * beta**2 + kp * beta)
        if math.isinf(kw):
            rows[1] = Wa[0]
        else:
            rows[1] = (D * va + kw * Wa[0]) / (D * beta**3 + kw)
        rows[2] = _moment(Wb, b, n, nu) / beta**2
        rows[3] = _shear(Wb, b, n, nu) / beta**3
        return rows

    def frequency_determinant(self, n: int, beta: float) -> float:
        """det of :meth:`boundary_matrix` (dimensionless, continuous in beta)."""
        return float(np.linalg.det(self.boundary_matrix(n, beta)))

    def _rigid_body_orders(self) -> set[int]:
        kw, kp = self.edge.translational_stiffness, self.edge.rotational_stiffness
        out = set()
        if kw == 0.0:
            out.add(0)  # translation
            if kp == 0.0:
                out.add(1)  # tilt about a diameter
        return out

    def _roots(self, n: int, count: int) -> tuple[np.ndarray, np.ndarray]:
        """The first *count* roots beta (1/m) of order *n*, with a flag marking rigid-body modes."""
        rigid = n in self._rigid_body_orders()
        elements = 48 + 12 * count + 2 * n
        lam = radial_fe_eigenvalues(
            n,
            self.inner_radius,
            self.outer_radius,
            self.flexural_rigidity,
            self.mass_per_area,
            self.poissons_ratio,
            self.edge.translational_stiffness,
            self.edge.rotational_stiffness,
            elements,
            count=count + 2,
        )
        quasi = False
        if rigid:
            lam = lam[1:]
        elif n in (0, 1) and np.isfinite(self.edge.translational_stiffness) and np.isfinite(self.edge.rotational_stiffness):
            # Soft springs: the lowest mode is the rigid-body shape on the springs. Its Rayleigh
            # quotient is exact to first order in k / (plate stiffness); below a ratio of 1e-6
            # to the first elastic mode it is accurate to ~1e-6, where the Bessel determinant
            # (entries of order (beta b)^8 ~ 1e-12 apart) no longer resolves the root.
            lam_r = self._quasi_rigid_lambda(n)
            if lam_r < 1e-6 * lam[1]:
                quasi = True
                lam = lam[1:]
        lam = lam[: count + 1]
        # beta of the estimates; a (rounding-level) negative estimate of a near-rigid mode
        # maps to a small positive beta, never to zero
        fe_beta = self.beta(np.sqrt(np.abs(lam)))
        floor = 1e-6 / self.outer_radius
        fe_beta = np.maximum(fe_beta, floor)
        betas = []
        for j in range(count - (1 if (rigid or quasi) else 0)):
            low = 0.5 * (fe_beta[j - 1] + fe_beta[j]) if j > 0 else 0.0
            high = 0.5 * (fe_beta[j] + fe_beta[j + 1]) if j + 1 < fe_beta.size else 1.5 * fe_beta[j]
            betas.append(self._bracketed_root(n, fe_beta[j], low, high, j))
        if rigid or quasi:
            betas = betas[: count - 1]
        flags = [True] + [False] * len(betas) if (rigid or quasi) else [False] * len(betas)
        first = [float(self.beta(math.sqrt(lam_r)))] if quasi else [0.0]
        values = first + betas if (rigid or quasi) else betas
        return np.array(values), np.array(flags)

    def _quasi_rigid_lambda(self, n: int) -> float:
        """omega^2 of the rigid shape (1 for n = 0, r for n = 1) on the edge springs (Rayleigh quotient)."""
        a, b = self.inner_radius, self.outer_radius
        kw, kp = self.edge.translational_stiffness, self.edge.rotational_stiffness
        if n == 0:
            return kw * a / (self.mass_per_area * (b**2 - a**2) / 2)
        return (kw * a**3 + kp * a) / (self.mass_per_area * (b**4 - a**4) / 4)

    def _bracketed_root(self, n: int, estimate: float, low: float, high: float, j: int) -> float:
        """The root of the frequency determinant nearest the FE *estimate*, within (low, high).

        The estimate is a Rayleigh-Ritz upper bound up to rounding, so the window grows from a
        narrow one around it, mostly downwards, until the determinant changes sign; it never
        passes the midpoints to the neighbouring estimates, so each root is found once.
        """
        f = lambda x: self.frequency_determinant(n, x)  # noqa: E731
        xtol = max(1e-14 * estimate, 1e-300)
        width = 1e-7 * estimate
        tiny = 1e-9 * estimate
        while True:
            lo = max(estimate - width, low + tiny)
            hi = min(estimate + 0.1 * width + tiny, high - tiny)
            f_lo, f_hi = f(lo), f(hi)
            if f_lo == 0.0:
                return lo
            if f_hi == 0.0:
                return hi
            if np.sign(f_lo) != np.sign(f_hi):
                return scipy.optimize.brentq(f, lo, hi, xtol=xtol, rtol=1e-15, maxiter=200)
            if lo <= low + tiny and hi >= high - tiny:
                raise ParameterError(
                    f"no root of the frequency determinant found for n = {n}, mode {j} near "
                    f"{self.omega(estimate) / (2 * math.pi):.6g} Hz (edge {self.edge.describe()})"
                )
            width *= 8.0

    def modes(self, nodal_circles=range(0, 1), max_nodal_diameters: int = 9) -> "PlateModes":
        """Natural modes for k in *nodal_circles* and l = -L..L with L = *max_nodal_diameters*.

        k counts the modes of each family in ascending frequency (k = 0 is the lowest), so for
        a free or soft edge the rigid-body modes of l = 0 and l = +-1 take k = 0.

        Returns
        -------
        PlateModes
            Ordered by |l|, then k, then l (negative first).
        """
        ks = sorted({int(k) for k in nodal_circles})
        if not ks or ks[0] < 0:
            raise ParameterError(f"nodal_circles must be non-negative integers but found {list(nodal_circles)}")
        L = int(max_nodal_diameters)
        if L < 0:
            raise ParameterError(f"max_nodal_diameters must be >= 0 but found {max_nodal_diameters}")
        k_out, l_out, beta_out, coef_out, rigid_out = [], [], [], [], []
        for n in range(L + 1):
            betas, rigid = self._roots(n, ks[-1] + 1)
            for k in ks:
                coef = self._coefficients(n, betas[k], rigid[k])
                for l in ((0,) if n == 0 else (-n, n)):
                    rigid_out.append(bool(rigid[k]))
                    k_out.append(k)
                    l_out.append(l)
                    beta_out.append(betas[k])
                    coef_out.append(coef)
        return PlateModes(
            plate=self,
            k=np.array(k_out, dtype=int),
            l=np.array(l_out, dtype=int),
            beta=np.array(beta_out),
            coefficients=np.array(coef_out),
            rigid_shape=np.array(rigid_out, dtype=bool),
        )

    def _coefficients(self, n: int, beta: float, rigid: bool) -> np.ndarray:
        """Basis coefficients of the mass-normalised radial function (sign: R(b) > 0)."""
        if rigid:
            coef = np.array([1.0, 0.0, 0.0, 0.0])
        else:
            _, _, vt = scipy.linalg.svd(self.boundary_matrix(n, beta))
            coef = vt[-1]
        r = self._quadrature_points()
        w = self._quadrature_weights()
        R = _radial(n, beta, rigid, coef, r, 0, self.inner_radius, self.outer_radius)
        norm = math.sqrt(np.sum(w * R**2 * r) * 2.0 * math.pi) / self.outer_radius
        coef = coef / norm
        Rb = _radial(n, beta, rigid, coef, np.array([self.outer_radius]), 0, self.inner_radius, self.outer_radius)[0]
        return -coef if Rb < 0 else coef

    def _quadrature_points(self) -> np.ndarray:
        a, b = self.inner_radius, self.outer_radius
        return 0.5 * (b - a) * _QUAD_X + 0.5 * (b + a)

    def _quadrature_weights(self) -> np.ndarray:
        return 0.5 * (self.outer_radius - self.inner_radius) * _QUAD_W


@dataclass(frozen=True)
class PlateModes:
    """Mass-normalised modes of an :class:`AnnularPlate` (Eq. 5-6), the disc input of the coupling.

    A :class:`~squeal.disc.protocol.DiscModes`, every mode out of plane.

    Attributes
    ----------
    plate : AnnularPlate
    k, l : ndarray of int
        Nodal circles and signed nodal diameters of each mode.
    beta : ndarray
        Wave numbers (1/m); 0 for a rigid-body mode of a free edge.
    coefficients : ndarray, shape (n_modes, 4)
        Coefficients of the scaled J, Y, I, K basis (for a rigid-body mode: the coefficient of
        the exact shape 1 for l = 0 or r for |l| = 1 in column 0).
    rigid_shape : ndarray of bool, optional
        Modes whose shape is the rigid-body shape: exactly (free edge, beta = 0) or to first
        order in the edge stiffness (springs so soft that the mode sits below 1e-6 of the first
        elastic one; beta from the Rayleigh quotient). Default: beta == 0.
    """

    plate: AnnularPlate
    k: np.ndarray
    l: np.ndarray
    beta: np.ndarray
    coefficients: np.ndarray
    rigid_shape: np.ndarray | None = None

    def __post_init__(self):
        n = len(self.k)
        for name in ("l", "beta"):
            if len(getattr(self, name)) != n:
                raise ParameterError(f"{name}: expected ({n},) but found {np.shape(getattr(self, name))}")
        if np.shape(self.coefficients) != (n, 4):
            raise ParameterError(f"coefficients: expected ({n}, 4) but found {np.shape(self.coefficients)}")

    def __len__(self) -> int:
        return len(self.k)

    @property
    def omega(self) -> np.ndarray:
        """Natural frequencies omega_kl (rad/s)."""
        return self.plate.omega(self.beta)

    @property
    def frequency_hz(self) -> np.ndarray:
        """Natural frequencies in Hz (display only)."""
        return self.omega / (2.0 * math.pi)

    @property
    def damping_ratio(self) -> np.ndarray:
        """Modal damping ratio xi_kl of each mode."""
        return np.full(len(self), self.plate.damping_ratio)

    @property
    def kind(self) -> np.ndarray:
        """'out_of_plane' for every mode."""
        return np.array(["out_of_plane"] * len(self), dtype=object)

    @property
    def rigid(self) -> np.ndarray:
        """Rigid-body modes at exactly 0 Hz (free edge)."""
        return self.beta == 0.0

    @property
    def _shape_is_rigid(self) -> np.ndarray:
        return self.rigid if self.rigid_shape is None else self.rigid_shape

    def labels(self) -> list[str]:
        """'(k,l)' strings, e.g. '(0,-3)'."""
        return [f"({k},{l})" for k, l in zip(self.k, self.l)]

    def radial(self, r, derivative: int = 0) -> np.ndarray:
        """R_kl(r) or its r-derivative (order 0..3, units 1/m^d); shape (n_modes, len(r))."""
        r = np.atleast_1d(np.asarray(r, dtype=float))
        p = self.plate
        if np.any((r < p.inner_radius * (1 - 1e-12)) | (r > p.outer_radius * (1 + 1e-12))):
            raise ParameterError(f"r must lie in [a, b] = [{p.inner_radius}, {p.outer_radius}] m")
        if derivative not in (0, 1, 2, 3):
            raise ParameterError(f"derivative must be 0..3 but found {derivative}")
        out = np.empty((len(self), r.size))
        for i in range(len(self)):
            out[i] = _radial(
                abs(int(self.l[i])), self.beta[i], bool(self._shape_is_rigid[i]), self.coefficients[i], r, derivative,
                p.inner_radius, p.outer_radius,
            )
        return out

    def shape(self, r, theta) -> np.ndarray:
        """psi_kl(r, theta) = R e^{i l theta} / sqrt(rho h b^2) (1/sqrt(kg)); shape (n_modes, n_points)."""
        r, theta = np.broadcast_arrays(np.atleast_1d(np.asarray(r, float)), np.atleast_1d(np.asarray(theta, float)))
        p = self.plate
        scale = 1.0 / math.sqrt(p.mass_per_area * p.outer_radius**2)
        return self.radial(r) * np.exp(1j * np.outer(self.l, theta)) * scale

    def surface_displacements(self, r, theta, side) -> tuple[np.ndarray, np.ndarray]:
        """Normal and tangential displacement of each mode at surface points (Kirchhoff kinematics).

        At the surface z = side h/2 a Kirchhoff plate moves by ``w = psi`` normal to it and by
        ``u_theta = -z (1/r) d psi/d theta = -side (h/2) (i l / r) psi`` along theta.

        Returns
        -------
        normal, tangential : ndarray, shape (n_points, n_modes)
            Rows are points, so ``normal`` is the matrix S of Eq. 18.
        """
        r, theta, side = np.broadcast_arrays(
            np.atleast_1d(np.asarray(r, float)), np.atleast_1d(np.asarray(theta, float)), np.atleast_1d(np.asarray(side, float))
        )
        psi = self.shape(r, theta).T
        z = side * self.plate.thickness / 2.0
        tangential = -(z / r)[:, None] * 1j * self.l[None, :] * psi
        return psi, tangential

    def select(self, mask) -> "PlateModes":
        """The subset of modes where *mask* is true (a boolean array or index array)."""
        idx = np.arange(len(self))[mask]
        return dataclasses.replace(self, k=self.k[idx], l=self.l[idx], beta=self.beta[idx], coefficients=self.coefficients[idx],
                                   rigid_shape=self._shape_is_rigid[idx])


# ---------------------------------------------------------------------- Bessel basis
def _scales(n: int, beta: float, a: float, b: float):
    """Continuous positive scales of the J, Y columns (edge magnitudes) and exponents for I, K."""
    xa, xb = beta * a, beta * b
    sj = math.sqrt(sp.jv(n, xa) ** 2 + sp.jvp(n, xa) ** 2 + sp.jv(n, xb) ** 2 + sp.jvp(n, xb) ** 2)
    sy = math.sqrt(sp.yv(n, xa) ** 2 + sp.yvp(n, xa) ** 2 + sp.yv(n, xb) ** 2 + sp.yvp(n, xb) ** 2)
    return sj, sy, float(sp.ive(n, xb)), float(sp.kve(n, xa))


def _basis(n: int, beta: float, r: np.ndarray, a: float, b: float) -> np.ndarray:
    """Scaled basis J_n/s_J, Y_n/s_Y, I_n/I_n(beta b), K_n/K_n(beta a) at r, r-derivatives 0..3.

    Returns shape (4 derivatives, 4 functions, len(r)). I and K are formed from the
    exponentially scaled ``ive``, ``kve`` so that nothing overflows.
    """
    x = beta * r
    sj, sy, ib, ka = _scales(n, beta, a, b)
    eI = np.exp(beta * (r - b)) / ib
    eK = np.exp(-beta * (r - a)) / ka
    z = np.empty((4, 4, r.size))
    # value and first x-derivative
    z[0, 0] = sp.jv(n, x) / sj
    z[1, 0] = (-sp.jv(n + 1, x) + n / x * sp.jv(n, x)) / sj
    z[0, 1] = sp.yv(n, x) / sy
    z[1, 1] = (-sp.yv(n + 1, x) + n / x * sp.yv(n, x)) / sy
    z[0, 2] = sp.ive(n, x) * eI
    z[1, 2] = (sp.ive(n + 1, x) + n / x * sp.ive(n, x)) * eI
    z[0, 3] = sp.kve(n, x) * eK
    z[1, 3] = (-sp.kve(n + 1, x) + n / x * sp.kve(n, x)) * eK
    # higher derivatives from Bessel's equation: Z'' = -Z'/x + (s + n^2/x^2) Z, s = -1 (J, Y), +1 (I, K)
    s = np.array([-1.0, -1.0, 1.0, 1.0])[:, None]
    q = s + n**2 / x**2
    z[2] = -z[1] / x + q * z[0]
    z[3] = -z[2] / x + z[1] / x**2 + q * z[1] - 2 * n**2 / x**3 * z[0]
    scale = beta ** np.arange(4)
    return z * scale[:, None, None]


def _moment(W: np.ndarray, r: float, n: int, nu: float) -> np.ndarray:
    """W'' + nu (W'/r - n^2 W/r^2): the radial bending moment over D (sign as curvature)."""
    return W[2] + nu * (W[1] / r - n**2 * W[0] / r**2)


def _shear(W: np.ndarray, r: float, n: int, nu: float) -> np.ndarray:
    """(nabla^2 W)' - (1-nu) n^2/r^2 (W' - W/r): the Kirchhoff edge shear over D."""
    lap_prime = W[3] + W[2] / r - W[1] / r**2 - n**2 * W[1] / r**2 + 2 * n**2 * W[0] / r**3
    return lap_prime - (1 - nu) * n**2 / r**2 * (W[1] - W[0] / r)


def _radial(n: int, beta: float, rigid: bool, coef: np.ndarray, r: np.ndarray, d: int, a: float, b: float) -> np.ndarray:
    """Radial function (or its d-th derivative) from basis coefficients."""
    if rigid:
        if n == 0:
            shape = [np.ones_like(r), np.zeros_like(r), np.zeros_like(r), np.zeros_like(r)][d]
        else:
            shape = [r, np.ones_like(r), np.zeros_like(r), np.zeros_like(r)][d]
        return coef[0] * shape
    return coef @ _basis(n, beta, r, a, b)[d]

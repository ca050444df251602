"""The disc as a Mindlin (thick) annular plate: shear deformation and rotary inertia.

The plate occupies a <= r <= b, thickness h, free at r = b and held at r = a by an
:class:`~squeal.disc.plate.InnerEdge`. Mindlin kinematics (Mindlin 1951; Leissa, *Vibration of
Plates*, ch. 10)::

    u_r = z psi_r(r, theta, t),   u_theta = z psi_theta(r, theta, t),   u_z = w(r, theta, t)

with the bending curvatures and transverse shear strains::

    kappa_rr = d psi_r/dr,  kappa_tt = psi_r/r + (1/r) d psi_theta/d theta,
    kappa_rt = d psi_theta/dr - psi_theta/r + (1/r) d psi_r/d theta,
    gamma_r  = psi_r + dw/dr,  gamma_theta = psi_theta + (1/r) dw/d theta

and the energies::

    U = 1/2 int [ D (kappa_rr^2 + kappa_tt^2 + 2 nu kappa_rr kappa_tt + (1-nu)/2 kappa_rt^2)
                  + kappa G h (gamma_r^2 + gamma_theta^2) ] dA
        + 1/2 int_{r=a} (k_w w^2 + k_phi psi_r^2) a dtheta
    T = 1/2 int [ rho h w_t^2 + (rho h^3/12) (psi_r,t^2 + psi_theta,t^2) ] dA

(the rotary-inertia term is dropped when ``rotary_inertia=False``). In the Kirchhoff limit
``psi_r -> -dw/dr`` and ``psi_theta -> -(1/r) dw/dtheta``, so the surface tangential displacement
``u_theta = z psi_theta`` tends to the ``-z (1/r) dw/dtheta`` of :class:`~squeal.disc.PlateModes`.

Each nodal-diameter family ``n = |l|`` separates exactly in theta: ``w = W(r) cos n theta``,
``psi_r = Psi_r(r) cos n theta``, ``psi_theta = Psi_t(r) sin n theta``. The radial functions are
discretised by spectral elements: Lagrange polynomials of order p (default 8) on
Gauss-Lobatto-Legendre nodes, equal order for W, Psi_r and Psi_t, on elements graded towards
both edges (where the shear boundary layers sit), at least 8 and more for thin plates
(:meth:`MindlinPlate.default_elements`). High order keeps shear locking small: the Kirchhoff
constraint ``Psi_r = -W'`` is representable to order p-1, so the locking error decays with the
order like a power (element size)^(2p) times a factor growing like (element size / h)^2.
``tests/test_mindlin.py`` checks the frequencies against the exact Mindlin determinant from
thick to very thin plates (its tolerances state the errors found).
``modes`` reports that estimate per mode, the relative change of the frequency from order
p-2 to p (an upper estimate for the exponentially converging order-p value).

Edge conditions at r = a:

* ``k_w = inf`` (rigidly supported edge): W(a) = 0 and Psi_t(a) = 0 (the "hard" support: a
  rigid edge ring cannot rotate about the radial line, exactly as w(a, theta) = 0 implies for a
  Kirchhoff plate); finite ``k_w``: a distributed spring on W(a), Psi_t(a) free (M_rt = 0).
* ``k_phi = inf``: Psi_r(a) = 0; finite: a distributed spring ``k_phi`` on psi_r(a).
* Clamped (both infinite): W = Psi_r = Psi_t = 0 at r = a.

Shear correction factor: ``kappa = pi^2/12`` by default, Mindlin's own choice, which makes the
cut-off of the first thickness-shear branch equal the exact (3-D) one; 5/6 (Reissner's) is an
accepted alternative and may be passed as ``shear_factor``.

Modes are mass-normalised with the full Mindlin mass (rotary inertia included):
``2 pi int [rho h W^2 + rho h^3/12 (Psi_r^2 + Psi_t^2)] r dr = 1``; the complex modes are
``w = W e^{i l theta}``, ``psi_r = Psi_r e^{i l theta}``, ``psi_theta = -i sgn(l) Psi_t e^{i l theta}``
(the cos-family plus i times the sin-family), so modes +l and -l are complex conjugates, as
in :class:`~squeal.disc.PlateModes`. Sign: W(b) > 0.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
from numpy.polynomial import legendre as npleg

from ..errors import ParameterError
from .plate import AnnularPlate, Annulus, InnerEdge, check_annulus

__all__ = ["MindlinPlate", "MindlinModes", "DEFAULT_SHEAR_FACTOR"]

DEFAULT_SHEAR_FACTOR = math.pi**2 / 12.0
_DEFAULT_ELEMENTS = 8
_DEFAULT_ORDER = 8


# ---------------------------------------------------------------------- radial spectral elements
class RadialMesh:
    """Spectral elements of order *order* on [a, b], graded towards both ends.

    Element boundaries ``r_j = a + (b - a) (1 - cos(pi j / elements)) / 2``; nodes of each
    element at its Gauss-Lobatto-Legendre points; Gauss quadrature with ``order + 4`` points
    (the integrands carry 1/r factors, so they are not polynomials; r >= a > 0 keeps them smooth).
    Shared by :mod:`squeal.disc.mindlin` and :mod:`squeal.disc.inplane`.
    """

    def __init__(self, a: float, b: float, elements: int, order: int):
        if int(elements) != elements or elements < 1:
            raise ParameterError(f"elements must be an integer >= 1 but found {elements}")
        if int(order) != order or order < 2:
            raise ParameterError(f"order must be an integer >= 2 but found {order}")
        self.a, self.b, self.elements, self.order = float(a), float(b), int(elements), int(order)
        p = self.order
        inner = npleg.Legendre.basis(p).deriv().roots()
        self.reference_nodes = np.concatenate([[-1.0], np.sort(inner.real), [1.0]])
        self._inv_vander = np.linalg.inv(npleg.legvander(self.reference_nodes, p))
        self.edges = a + (b - a) * 0.5 * (1.0 - np.cos(np.pi * np.arange(self.elements + 1) / self.elements))
        self.edges[0], self.edges[-1] = a, b
        xq, wq = npleg.leggauss(p + 4)
        self.N, dN = self._reference_basis(xq)  # (q, p+1)
        half = 0.5 * np.diff(self.edges)  # (e,)
        mid = 0.5 * (self.edges[1:] + self.edges[:-1])
        self.r = mid[:, None] + half[:, None] * xq[None, :]  # (e, q)
        self.dN = dN[None, :, :] / half[:, None, None]  # (e, q, p+1)
        self.weights = half[:, None] * wq[None, :] * self.r  # includes the r of r dr
        self.connectivity = p * np.arange(self.elements)[:, None] + np.arange(p + 1)[None, :]
        self.n_nodes = p * self.elements + 1
        self.node_r = np.concatenate(
            [mid[e] + half[e] * self.reference_nodes[:-1] for e in range(self.elements)] + [[b]]
        )

    def _reference_basis(self, x: np.ndarray):
        """Lagrange basis on the reference element and its x-derivative at x: (len x, p+1) each."""
        p = self.order
        V = npleg.legvander(x, p)
        dV = np.stack([npleg.legval(x, npleg.legder(np.eye(p + 1)[j])) for j in range(p + 1)], axis=1)
        return V @ self._inv_vander, dV @ self._inv_vander

    def evaluate(self, nodal: np.ndarray, r: np.ndarray, derivative: int = 0) -> np.ndarray:
        """Interpolate nodal values (..., n_nodes) at radii r (m); d/dr if *derivative* = 1."""
        r = np.atleast_1d(np.asarray(r, dtype=float))
        if np.any((r < self.a * (1 - 1e-12)) | (r > self.b * (1 + 1e-12))):
            raise ParameterError(f"r must lie in [a, b] = [{self.a}, {self.b}] m")
        if derivative not in (0, 1):
            raise ParameterError(f"derivative must be 0 or 1 but found {derivative}")
        e = np.clip(np.searchsorted(self.edges, r, side="right") - 1, 0, self.elements - 1)
        half = 0.5 * (self.edges[e + 1] - self.edges[e])
        x = np.clip((r - 0.5 * (self.edges[e + 1] + self.edges[e])) / half, -1.0, 1.0)
        N, dN = self._reference_basis(x)
        basis = N if derivative == 0 else dN / half[:, None]
        vals = np.asarray(nodal)[..., self.connectivity[e]]  # (..., len r, p+1)
        return np.einsum("...ij,ij->...i", vals, basis)

    def assemble(self, ke: np.ndarray, fields: int) -> np.ndarray:
        """Global matrix from element matrices (e, fields (p+1), fields (p+1)); DOF f*n_nodes + node."""
        P = self.order + 1
        idx = (np.arange(fields)[:, None] * self.n_nodes)[None, :, :] + self.connectivity[:, None, :]  # (e, f, P)
        idx = idx.reshape(self.elements, fields * P)
        n = fields * self.n_nodes
        K = np.zeros((n, n))
        np.add.at(K, (idx[:, :, None], idx[:, None, :]), ke)
        return K

    def polar_strains(self, n: int, fields: int, first: int) -> np.ndarray:
        """Rows [e_rr, e_tt, g_rt] of the plane polar strain of a (cos, sin) field pair.

        For ``u = U cos n theta``, ``v = V sin n theta`` (U the field *first*, V the field
        *first* + 1 of *fields*): ``e_rr = U'``, ``e_tt = (U + n V)/r``,
        ``g_rt = V' - V/r - n U/r``. Shape (e, q, 3, fields (p+1)).
        """
        P = self.order + 1
        e, q = self.r.shape
        B = np.zeros((e, q, 3, fields * P))
        N = np.broadcast_to(self.N, (e, q, P))
        rinv = 1.0 / self.r[:, :, None]
        u, v = slice(first * P, (first + 1) * P), slice((first + 1) * P, (first + 2) * P)
        B[:, :, 0, u] = self.dN
        B[:, :, 1, u] = N * rinv
        B[:, :, 1, v] = n * N * rinv
        B[:, :, 2, u] = -n * N * rinv
        B[:, :, 2, v] = self.dN - N * rinv
        return B

    def element_stiffness(self, B: np.ndarray, C: np.ndarray) -> np.ndarray:
        """sum_q w_q B_q^T C B_q per element."""
        return np.einsum("eq,eqai,ab,eqbj->eij", self.weights, B, C, B, optimize=True)

    def element_mass(self, densities) -> np.ndarray:
        """Block-diagonal element mass with one density per field."""
        P = self.order + 1
        m = np.einsum("eq,qi,qj->eij", self.weights, self.N, self.N)
        f = len(densities)
        out = np.zeros((self.elements, f * P, f * P))
        for i, d in enumerate(densities):
            out[:, i * P:(i + 1) * P, i * P:(i + 1) * P] = d * m
        return out


def solve_family(K: np.ndarray, M: np.ndarray, keep: np.ndarray, count: int, shift: float):
    """Lowest *count* eigenpairs of K x = lambda M x on the kept DOFs (shift-inverted).

    ``eigh(M, K + s M)`` gives theta = 1/(lambda + s), accurate to ~eps relative for the modes
    near s even when the stiffest DOFs (thickness shear, fine elements) are 1e12 times stiffer;
    a singular M (no rotary inertia) gives theta = 0, i.e. lambda = inf, which is dropped.
    Returns lambda (ascending) and full-length vectors (zeros on removed DOFs).
    """
    Kk = K[np.ix_(keep, keep)]
    Mk = M[np.ix_(keep, keep)]
    theta, vec = scipy.linalg.eigh(Mk, Kk + shift * Mk)
    order = np.argsort(theta)[::-1]
    theta, vec = theta[order], vec[:, order]
    good = theta > 1e-14 * theta[0]
    theta, vec = theta[good][:count], vec[:, good][:, :count]
    lam = 1.0 / theta - shift
    full = np.zeros((K.shape[0], lam.size))
    full[keep] = vec
    return lam, full


# ---------------------------------------------------------------------- the plate
@dataclass(frozen=True)
class MindlinPlate(Annulus):
    """A Mindlin annular plate, free at r = b, supported by :class:`InnerEdge` at r = a.

    Parameters
    ----------
    inner_radius, outer_radius, thickness, youngs_modulus, poissons_ratio, density
        Geometry and material (:class:`Annulus`).
    edge : InnerEdge
        Inner-edge support (k_w on w, k_phi on psi_r); clamped by default.
    damping_ratio : float
        Modal damping ratio of every mode.
    shear_factor : float
        Shear correction factor kappa; default pi^2/12 (Mindlin's).
    rotary_inertia : bool
        Include the rotary inertia rho h^3/12 of psi_r, psi_theta (default True).
    """

    edge: InnerEdge = field(default_factory=InnerEdge.clamped)
    damping_ratio: float = 0.0
    shear_factor: float = DEFAULT_SHEAR_FACTOR
    rotary_inertia: bool = True

    def __post_init__(self):
        check_annulus(self, InnerEdge, ("shear_factor",))
        if not isinstance(self.rotary_inertia, (bool, np.bool_)):
            raise ParameterError(f"rotary_inertia must be True or False but found {self.rotary_inertia!r}")

    @classmethod
    def from_plate(cls, plate: AnnularPlate, **kwargs) -> "MindlinPlate":
        """The Mindlin counterpart of a Kirchhoff :class:`AnnularPlate` (same geometry, material, edge)."""
        return cls(**{**plate.annulus(), "edge": plate.edge, "damping_ratio": plate.damping_ratio, **kwargs})

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)) in Pa."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poissons_ratio))

    @property
    def rotary_inertia_per_area(self) -> float:
        """rho h^3 / 12 in kg (0 without rotary inertia)."""
        return self.density * self.thickness**3 / 12.0 if self.rotary_inertia else 0.0

    def _rigid_body_orders(self) -> set[int]:
        kw, kp = self.edge.translational_stiffness, self.edge.rotational_stiffness
        out = set()
        if kw == 0.0:
            out.add(0)
            if kp == 0.0:
                out.add(1)
        return out

    def default_elements(self) -> int:
        """Number of radial elements: 8, or more for a thin plate.

        The cosine grading makes the edge elements ~ (b - a) pi^2 / (4 elements^2) wide; they are
        kept below ~2 h so that the shear boundary layers (width ~ h) at the edges are resolved.
        """
        span = self.outer_radius - self.inner_radius
        return max(_DEFAULT_ELEMENTS, int(math.ceil(math.pi * math.sqrt(span / (8.0 * self.thickness)))))

    def family(self, n: int, count: int, elements: int | None = None, order: int = _DEFAULT_ORDER):
        """Lowest *count* modes of nodal-diameter order *n* (>= 0).

        Returns
        -------
        omega : ndarray (count,)
            rad/s, ascending; exactly 0 for the rigid-body mode of a free edge.
        vectors : ndarray (count, 3, n_nodes)
            Nodal values of W, Psi_r, Psi_t, mass-normalised (see module docstring), W(b) > 0.
        mesh : RadialMesh
        """
        n = int(n)
        if n < 0:
            raise ParameterError(f"n must be >= 0 but found {n}")
        elements = self.default_elements() if elements is None else elements
        mesh = RadialMesh(self.inner_radius, self.outer_radius, elements, order)
        P = mesh.order + 1
        nu, D = self.poissons_ratio, self.flexural_rigidity
        kgh = self.shear_factor * self.shear_modulus * self.thickness
        B = np.zeros(mesh.r.shape + (5, 3 * P))
        B[:, :, :3] = mesh.polar_strains(n, 3, first=1)  # curvatures of (psi_r, psi_theta)
        Nb = np.broadcast_to(mesh.N, mesh.r.shape + (P,))
        B[:, :, 3, :P] = mesh.dN  # gamma_r = Psi_r + W'
        B[:, :, 3, P:2 * P] = Nb
        B[:, :, 4, :P] = -n * Nb / mesh.r[:, :, None]  # gamma_theta = Psi_t - n W / r
        B[:, :, 4, 2 * P:] = Nb
        C = np.zeros((5, 5))
        C[:2, :2] = D * np.array([[1.0, nu], [nu, 1.0]])
        C[2, 2] = D * (1.0 - nu) / 2.0
        C[3, 3] = C[4, 4] = kgh
        K = mesh.assemble(mesh.element_stiffness(B, C), 3)
        J = self.rotary_inertia_per_area
        M = mesh.assemble(mesh.element_mass([self.mass_per_area, J, J]), 3)
        nn = mesh.n_nodes
        keep = np.ones(3 * nn, dtype=bool)
        kw, kp = self.edge.translational_stiffness, self.edge.rotational_stiffness
        a = self.inner_radius
        if math.isinf(kw):
            keep[0] = keep[2 * nn] = False  # W(a) = 0 and Psi_t(a) = 0 (hard support)
        else:
            K[0, 0] += kw * a
        if math.isinf(kp):
            keep[nn] = False
        else:
            K[nn, nn] += kp * a
        shift = D / (self.mass_per_area * self.outer_radius**4)
        lam, vec = solve_family(K, M, keep, count, shift)
        if lam.size < count:
            raise ParameterError(f"count = {count} exceeds the {lam.size} modes of the radial mesh; raise elements or order")
        omega = np.sqrt(np.maximum(lam, 0.0))
        if n in self._rigid_body_orders():
            omega[0] = 0.0
        vec = vec.T.reshape(count, 3, nn)
        norm = np.sqrt(2.0 * np.pi * np.einsum("mi,ij,mj->m", vec.reshape(count, -1), M, vec.reshape(count, -1)))
        vec = vec / norm[:, None, None]
        vec *= _sign_at_outer_edge(vec)[:, None, None]
        return omega, vec, mesh

    def modes(self, nodal_circles=range(0, 1), max_nodal_diameters: int = 9, *, elements: int | None = None,
              order: int = _DEFAULT_ORDER) -> "MindlinModes":
        """Natural modes for k in *nodal_circles* and l = -L..L (L = *max_nodal_diameters*).

        k counts the modes of each family in ascending frequency. Ordered as
        :meth:`AnnularPlate.modes`: by |l|, then k, then l (negative first). *elements* defaults
        to :meth:`default_elements`, *order* (>= 4) to 8. The error estimate
        of each frequency is the relative change from radial order ``order - 2`` to ``order``.
        """
        ks, L = _check_mode_request(nodal_circles, max_nodal_diameters)
        if int(order) != order or order < 4:
            raise ParameterError(f"order must be an integer >= 4 (the error estimate uses order - 2) but found {order}")
        out = _FamilyCollector()
        for n in range(L + 1):
            omega, vec, mesh = self.family(n, ks[-1] + 1, elements, order)
            coarse, _, _ = self.family(n, ks[-1] + 1, elements, order - 2)
            est = np.abs(coarse - omega) / np.where(omega > 0, omega, 1.0)
            for k in ks:
                out.add(n, k, omega[k], vec[k], est[k])
        return MindlinModes(plate=self, mesh=mesh, **out.arrays())


def _sign_at_outer_edge(vec: np.ndarray) -> np.ndarray:
    """+-1 per mode so that the first field with a non-negligible value at r = b is positive there."""
    out = np.ones(vec.shape[0])
    for m in range(vec.shape[0]):
        end = vec[m, :, -1]
        big = np.flatnonzero(np.abs(end) > 1e-6 * np.max(np.abs(vec[m])))
        j = big[0] if big.size else int(np.argmax(np.abs(end)))
        out[m] = -1.0 if end[j] < 0 else 1.0
    return out


def _check_mode_request(nodal_circles, max_nodal_diameters):
    ks = sorted({int(k) for k in nodal_circles})
    if not ks or ks[0] < 0:
        raise ParameterError(f"nodal_circles must be non-negative integers but found {list(nodal_circles)}")
    L = int(max_nodal_diameters)
    if L < 0:
        raise ParameterError(f"max_nodal_diameters must be >= 0 but found {max_nodal_diameters}")
    return ks, L


class _FamilyCollector:
    """Collects (n, k) family modes into the signed-l arrays (l = 0 once, else -n then +n)."""

    def __init__(self):
        self.k, self.l, self.omega, self.vectors, self.err = [], [], [], [], []

    def add(self, n, k, omega, vector, err):
        for l in ((0,) if n == 0 else (-n, n)):
            self.k.append(k)
            self.l.append(l)
            self.omega.append(omega)
            self.vectors.append(vector)
            self.err.append(err)

    def arrays(self):
        return dict(k=np.array(self.k, dtype=int), l=np.array(self.l, dtype=int), omega=np.array(self.omega, dtype=float),
                    vectors=np.array(self.vectors), error_estimate=np.array(self.err, dtype=float))


class _RadialModesBase:
    """Shared protocol of the spectral-element disc modes (Mindlin and in-plane)."""

    def _check(self, fields: int):
        n = len(self.k)
        for name in ("l", "omega", "error_estimate"):
            if np.shape(getattr(self, name)) != (n,):
                raise ParameterError(f"{name}: expected ({n},) but found {np.shape(getattr(self, name))}")
        want = (n, fields, self.mesh.n_nodes)
        if np.shape(self.vectors) != want:
            raise ParameterError(f"vectors: expected {want} but found {np.shape(self.vectors)}")

    def __len__(self) -> int:
        return len(self.k)

    @property
    def frequency_hz(self) -> np.ndarray:
        """Natural frequencies in Hz (display only)."""
        return self.omega / (2.0 * math.pi)

    @property
    def damping_ratio(self) -> np.ndarray:
        """Modal damping ratio of each mode."""
        return np.full(len(self), self._model().damping_ratio)

    @property
    def rigid(self) -> np.ndarray:
        """Rigid-body modes at exactly 0 Hz (free edge)."""
        return self.omega == 0.0

    def labels(self) -> list[str]:
        """'(k,l)' strings, e.g. '(0,-3)'."""
        return [f"({k},{l})" for k, l in zip(self.k, self.l)]

    def radial(self, r, derivative: int = 0) -> np.ndarray:
        """Radial functions (or d/dr) at r: shape (n_modes, n_fields, len(r))."""
        return self.mesh.evaluate(self.vectors, r, derivative)

    def select(self, mask):
        """The subset of modes where *mask* is true (a boolean array or index array)."""
        idx = np.arange(len(self))[mask]
        return dataclasses.replace(self, k=self.k[idx], l=self.l[idx], omega=self.omega[idx], vectors=self.vectors[idx],
                                   error_estimate=self.error_estimate[idx])

    def _complex_fields(self, r, theta):
        """Complex fields (n_modes, n_fields, n_points): cos fields times e^{il theta}, sin fields
        times -i sgn(l) e^{il theta} (real for l = 0)."""
        R = self.radial(r)
        phase = np.exp(1j * np.outer(self.l, theta))[:, None, :]
        factor = np.where(self.l == 0, 1.0 + 0j, -1j * np.sign(self.l))
        out = R * phase
        out[:, self._sin_field] *= factor[:, None]
        return out


def _points(r, theta, side):
    r, theta, side = np.broadcast_arrays(
        np.atleast_1d(np.asarray(r, float)), np.atleast_1d(np.asarray(theta, float)), np.atleast_1d(np.asarray(side, float))
    )
    return r, theta, side


@dataclass(frozen=True, eq=False)
class MindlinModes(_RadialModesBase):
    """Mass-normalised modes of a :class:`MindlinPlate`, the disc input of the coupling.

    A :class:`~squeal.disc.protocol.DiscModes`, every mode out of plane.

    Attributes
    ----------
    plate : MindlinPlate
    mesh : RadialMesh
        The radial discretisation of the vectors.
    k, l : ndarray of int
        Mode index in the family (ascending frequency) and signed nodal diameters.
    omega : ndarray
        Natural frequencies (rad/s).
    vectors : ndarray (n_modes, 3, n_nodes)
        Nodal values of W, Psi_r, Psi_t (mass-normalised, W(b) > 0).
    error_estimate : ndarray
        Relative frequency change from radial order p-2 to p.
    """

    plate: MindlinPlate
    mesh: RadialMesh
    k: np.ndarray
    l: np.ndarray
    omega: np.ndarray
    vectors: np.ndarray
    error_estimate: np.ndarray

    _sin_field = 2

    def __post_init__(self):
        self._check(3)

    def _model(self):
        return self.plate

    @property
    def kind(self) -> np.ndarray:
        """'out_of_plane' for every mode."""
        return np.array(["out_of_plane"] * len(self), dtype=object)

    def fields(self, r, theta) -> np.ndarray:
        """Complex w (m/sqrt(kg)), psi_r, psi_theta (rad/sqrt(kg)) at points: (n_modes, 3, n_points)."""
        r, theta = np.broadcast_arrays(np.atleast_1d(np.asarray(r, float)), np.atleast_1d(np.asarray(theta, float)))
        return self._complex_fields(r, theta)

    def surface_displacements(self, r, theta, side) -> tuple[np.ndarray, np.ndarray]:
        """Normal and tangential displacement at surface points z = side h/2 (Mindlin kinematics).

        ``u_z = w`` (constant through the thickness) and ``u_theta = z psi_theta``.

        Returns
        -------
        normal, tangential : ndarray, shape (n_points, n_modes)
        """
        r, theta, side = _points(r, theta, side)
        f = self._complex_fields(r, theta)
        z = side * self.plate.thickness / 2.0
        return f[:, 0].T, z[:, None] * f[:, 2].T

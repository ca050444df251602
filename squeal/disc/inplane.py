"""In-plane (membrane) vibration of the annular disc: the modes the thin plate leaves out.

Plane stress in the annulus a <= r <= b, thickness h, free at r = b, held at r = a by
distributed radial and tangential springs (:class:`InPlaneEdge`, per metre of edge) or
clamped. For ``u_r = U(r) cos n theta``, ``u_theta = V(r) sin n theta``::

    e_rr = U',   e_tt = (U + n V)/r,   g_rt = V' - V/r - n U/r
    U_el = 1/2 int A (e_rr^2 + e_tt^2 + 2 nu e_rr e_tt + (1-nu)/2 g_rt^2) dA
           + 1/2 int_{r=a} (k_r u_r^2 + k_t u_theta^2) a dtheta,     A = E h / (1 - nu^2)
    T = 1/2 int rho h (u_r,t^2 + u_theta,t^2) dA

discretised in r by the spectral elements of :mod:`squeal.disc.mindlin` (the same form as
Mindlin's bending energy with D -> A). For n = 0 the radial (U) and torsional (V) motions
separate; both are l = 0 modes, counted together by k in ascending frequency.

Complex modes: ``u_r = U e^{i l theta}``, ``u_theta = -i sgn(l) V e^{i l theta}`` (real V for
l = 0), mass-normalised ``2 pi int rho h (U^2 + V^2) r dr = 1``; sign: the first of U(b), V(b)
that is not negligible is positive.

Surface displacements at z = side h/2: tangential ``u_theta``; normal the Poisson thickness
change of plane stress, ``e_zz = -nu/(1-nu) (e_rr + e_tt)``, so::

    u_z = -side (h/2) nu/(1-nu) (du_r/dr + u_r/r + (1/r) du_theta/dtheta)

Modes are classed ``in_plane_radial`` or ``in_plane_tangential`` by the larger share of
kinetic energy (u_r or u_theta).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..checks import nonnegative, positive
from ..errors import ParameterError
from .mindlin import (
    _DEFAULT_ORDER,
    RadialMesh,
    _check_mode_request,
    _FamilyCollector,
    _points,
    _RadialModesBase,
    _sign_at_outer_edge,
    solve_family,
)
from .plate import Annulus, check_annulus

__all__ = ["InPlaneEdge", "InPlaneDisc", "InPlaneModes"]


@dataclass(frozen=True)
class InPlaneEdge:
    """In-plane support of the inner edge r = a, per metre of edge length.

    Parameters
    ----------
    radial_stiffness : float
        k_r in N/m^2 (N/m of radial displacement per metre of edge); ``inf`` is rigid.
    tangential_stiffness : float
        k_t in N/m^2 against u_theta; ``inf`` is rigid.
    """

    radial_stiffness: float = math.inf
    tangential_stiffness: float = math.inf

    def __post_init__(self):
        for name in ("radial_stiffness", "tangential_stiffness"):
            object.__setattr__(self, name, nonnegative(name, getattr(self, name), allow_inf=True))

    @classmethod
    def clamped(cls) -> "InPlaneEdge":
        return cls(math.inf, math.inf)

    @classmethod
    def free(cls) -> "InPlaneEdge":
        return cls(0.0, 0.0)

    @property
    def is_clamped(self) -> bool:
        return math.isinf(self.radial_stiffness) and math.isinf(self.tangential_stiffness)

    def describe(self) -> str:
        if self.is_clamped:
            return "clamped"
        return f"elastic (k_r = {self.radial_stiffness:.4g} N/m^2, k_t = {self.tangential_stiffness:.4g} N/m^2)"


@dataclass(frozen=True)
class InPlaneDisc(Annulus):
    """Plane-stress annulus a..b, free at b, on :class:`InPlaneEdge` at a.

    Parameters
    ----------
    inner_radius, outer_radius, thickness, youngs_modulus, poissons_ratio, density
        Geometry and material (:class:`Annulus`).
    edge : InPlaneEdge
        Inner-edge support; clamped by default.
    damping_ratio : float
        Modal damping ratio of every mode.
    """

    edge: InPlaneEdge = field(default_factory=InPlaneEdge.clamped)
    damping_ratio: float = 0.0

    def __post_init__(self):
        check_annulus(self, InPlaneEdge)

    @classmethod
    def from_plate(cls, plate, edge: InPlaneEdge | None = None, **kwargs) -> "InPlaneDisc":
        """The in-plane model of a plate's annulus (geometry, material, damping); clamped by default."""
        return cls(**{**plate.annulus(), "edge": InPlaneEdge.clamped() if edge is None else edge,
                      "damping_ratio": plate.damping_ratio, **kwargs})

    def _rigid_body_orders(self) -> set[int]:
        kr, kt = self.edge.radial_stiffness, self.edge.tangential_stiffness
        out = set()
        if kt == 0.0:
            out.add(0)  # rotation about the axis
            if kr == 0.0:
                out.add(1)  # translation in the plane
        return out

    def family(self, n: int, count: int, elements: int = 8, order: int = _DEFAULT_ORDER):
        """Lowest *count* in-plane modes of order *n* (>= 0).

        Returns omega (rad/s, ascending), vectors (count, 2, n_nodes) of U, V (mass-normalised)
        and the :class:`~squeal.disc.mindlin.RadialMesh`.
        """
        n = int(n)
        if n < 0:
            raise ParameterError(f"n must be >= 0 but found {n}")
        mesh = RadialMesh(self.inner_radius, self.outer_radius, elements, order)
        nu, A = self.poissons_ratio, self.membrane_stiffness
        B = mesh.polar_strains(n, 2, first=0)
        C = A * np.array([[1.0, nu, 0.0], [nu, 1.0, 0.0], [0.0, 0.0, (1.0 - nu) / 2.0]])
        K = mesh.assemble(mesh.element_stiffness(B, C), 2)
        M = mesh.assemble(mesh.element_mass([self.mass_per_area] * 2), 2)
        nn = mesh.n_nodes
        keep = np.ones(2 * nn, dtype=bool)
        a = self.inner_radius
        for dof, k in ((0, self.edge.radial_stiffness), (nn, self.edge.tangential_stiffness)):
            if math.isinf(k):
                keep[dof] = False
            else:
                K[dof, dof] += k * a
        shift = A / (self.mass_per_area * self.outer_radius**2)
        lam, vec = solve_family(K, M, keep, count, shift)
        if lam.size < count:
            raise ParameterError(f"count = {count} exceeds the {lam.size} modes of the radial mesh; raise elements or order")
        omega = np.sqrt(np.maximum(lam, 0.0))
        if n in self._rigid_body_orders():
            omega[0] = 0.0
        vec = vec.T.reshape(count, 2, nn)
        flat = vec.reshape(count, -1)
        vec = vec / np.sqrt(2.0 * np.pi * np.einsum("mi,ij,mj->m", flat, M, flat))[:, None, None]
        vec *= _sign_at_outer_edge(vec)[:, None, None]
        return omega, vec, mesh

    def modes(self, nodal_circles=range(0, 1), max_nodal_diameters: int = 9, *, elements: int = 8,
              order: int = _DEFAULT_ORDER) -> "InPlaneModes":
        """In-plane modes for k in *nodal_circles* (ascending index within each family) and l = -L..L.

        Ordered by |l|, then k, then l (negative first). The error estimate is the relative
        frequency change from radial order ``order - 2`` to ``order`` (order >= 4).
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
        return InPlaneModes(disc=self, mesh=mesh, **out.arrays())

    def modes_below(self, frequency_hz: float, max_nodal_diameters: int = 30, **kwargs) -> "InPlaneModes":
        """All modes below *frequency_hz* (Hz) with |l| <= *max_nodal_diameters*."""
        f_max = positive("frequency_hz", frequency_hz)
        count = 1
        while True:
            m = self.modes(range(count), max_nodal_diameters, **kwargs)
            top = m.select(m.k == count - 1)
            if np.all(top.frequency_hz >= f_max):
                return m.select(m.frequency_hz < f_max)
            count += 1


@dataclass(frozen=True, eq=False)
class InPlaneModes(_RadialModesBase):
    """Mass-normalised in-plane modes of an :class:`InPlaneDisc`, usable as the disc of the coupling.

    A :class:`~squeal.disc.protocol.DiscModes`.

    Attributes
    ----------
    disc : InPlaneDisc
    mesh : RadialMesh
    k, l : ndarray of int
        Mode index in the in-plane family of |l| (ascending frequency, radial and tangential
        modes counted together, so (k, l) is unique) and signed nodal diameters.
    omega : ndarray
        rad/s.
    vectors : ndarray (n_modes, 2, n_nodes)
        Nodal values of U (radial) and V (tangential).
    error_estimate : ndarray
        Relative frequency change from radial order p-2 to p.
    """

    disc: InPlaneDisc
    mesh: RadialMesh
    k: np.ndarray
    l: np.ndarray
    omega: np.ndarray
    vectors: np.ndarray
    error_estimate: np.ndarray

    _sin_field = 1

    def __post_init__(self):
        self._check(2)

    def _model(self):
        return self.disc

    @property
    def radial_energy_share(self) -> np.ndarray:
        """Share of the kinetic energy in u_r: 2 pi int rho h U^2 r dr (the modes are mass-normalised)."""
        mesh = self.mesh
        U = self.vectors[:, 0, mesh.connectivity]  # (m, e, P)
        Uq = np.einsum("mep,qp->meq", U, mesh.N)
        return 2.0 * np.pi * self.disc.mass_per_area * np.einsum("meq,eq->m", Uq**2, mesh.weights)

    @property
    def kind(self) -> np.ndarray:
        """'in_plane_radial' or 'in_plane_tangential' by the larger kinetic-energy share."""
        return np.where(self.radial_energy_share >= 0.5, "in_plane_radial", "in_plane_tangential").astype(object)

    def fields(self, r, theta) -> np.ndarray:
        """Complex u_r, u_theta (m/sqrt(kg)) at points: (n_modes, 2, n_points)."""
        r, theta = np.broadcast_arrays(np.atleast_1d(np.asarray(r, float)), np.atleast_1d(np.asarray(theta, float)))
        return self._complex_fields(r, theta)

    def dilatation(self, r, theta) -> np.ndarray:
        """e_rr + e_tt = du_r/dr + u_r/r + (1/r) du_theta/dtheta (1/sqrt(kg)): (n_modes, n_points)."""
        r, theta = np.broadcast_arrays(np.atleast_1d(np.asarray(r, float)), np.atleast_1d(np.asarray(theta, float)))
        R = self.radial(r)
        dU = self.radial(r, 1)[:, 0]
        n = np.abs(self.l)[:, None]
        # (1/r) d/dtheta of -i sgn(l) V e^{il theta} = |l| V / r e^{il theta}; zero for l = 0
        real = dU + (R[:, 0] + n * R[:, 1]) / r
        return real * np.exp(1j * np.outer(self.l, theta))

    def surface_displacements(self, r, theta, side) -> tuple[np.ndarray, np.ndarray]:
        """Normal (Poisson thickness change) and tangential displacement at z = side h/2.

        Returns
        -------
        normal, tangential : ndarray, shape (n_points, n_modes)
        """
        r, theta, side = _points(r, theta, side)
        nu, h = self.disc.poissons_ratio, self.disc.thickness
        normal = -(side * h / 2.0 * nu / (1.0 - nu))[:, None] * self.dilatation(r, theta).T
        return normal, self._complex_fields(r, theta)[:, 1].T

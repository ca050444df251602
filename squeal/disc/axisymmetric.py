"""The disc as an axisymmetric solid: a top-hat brake disc with out-of-plane and in-plane modes.

The r-z cross-section of the disc is meshed with 9-node (biquadratic Lagrange) quadrilaterals.
For ``n = |l|`` nodal diameters the displacement is taken in the real Fourier form::

    u_r = U(r, z) cos n theta,   u_theta = V(r, z) sin n theta,   u_z = W(r, z) cos n theta

(for n = 0: ``u_theta = V(r, z)``, the torsional part), so every family n is one exact
two-dimensional symmetric eigenproblem ``K_n x = omega^2 M x``. The strains of the family are
(engineering shears, Voigt order rr, theta-theta, zz, rz, r-theta, theta-z)::

    e_rr = U_r,  e_tt = (U + n V)/r,  e_zz = W_z,  g_rz = U_z + W_r,
    g_rt = V_r - V/r - n U/r,  g_tz = V_z - n W/r

times cos or sin, so ``K_n = K0 + n K1 + n^2 K2`` is assembled once per mesh. The complex
modes of the coupling (``psi ~ e^{i l theta}``, as :class:`~squeal.disc.PlateModes`) are::

    psi_l = (U, -i sgn(l) V, W) e^{i l theta}         (l != 0),     psi_0 = (U, V, W)

and ``psi_{-l} = conj(psi_l)``; they are mass-normalised in the physical sense,
``int rho conj(psi_k) . psi_m dV = 2 pi int int rho (U_k U_m + V_k V_m + W_k W_m) r dr dz
= delta_km``.

Geometry (:class:`TopHatDisc`; z along the axis, ring mid-plane at z = 0)::

    friction ring  a_r <= r <= b,                 -h/2 <= z <= h/2
    hat wall       r_w <= r <= r_w + t_w,         -h/2 <= z <= h/2 + H
    flange         r_f <= r <= r_w + t_w,         h/2 + H - t_f <= z <= h/2 + H

with r_w the hat wall's inner radius (the ring's inner radius unless given). The bolt circle
(radius r_bolt on the flange) is held over the flange thickness, the cylinder r = r_bolt,
h/2 + H - t_f <= z <= h/2 + H, fixed or on distributed springs (:class:`HubSupport`,
stiffness per metre of bolt circle). Without a hat (``hat_height = 0``, see
:meth:`TopHatDisc.annulus`) the support acts on the inner edge face r = a_r of the ring.

The mesh is a tensor grid of the breakpoints of the geometry with the active cells marked, so
neighbouring parts always share nodes. Its re-entrant corners (ring-wall, wall-flange) carry
the usual elastic corner singularity: there the frequencies converge more slowly than the
h^4 of smooth modes, which a plain annulus shows.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from ..checks import in_open_interval, nonnegative, positive
from ..errors import ParameterError, nearest
from .protocol import MODE_KINDS

__all__ = ["HubSupport", "TopHatDisc", "AxisymmetricMesh", "AxisymmetricModes", "KINDS", "solid_3d_frequencies",
           "solid_3d_comparison"]

#: Mode kinds, by the largest share of kinetic energy in u_z, u_r or u_theta (the kinds of
#: :class:`~squeal.disc.protocol.DiscModes`).
KINDS = MODE_KINDS

_KIND_COMPONENT = {"out_of_plane": 2, "in_plane_radial": 0, "in_plane_tangential": 1}
_GX, _GW = np.polynomial.legendre.leggauss(4)


@dataclass(frozen=True)
class HubSupport:
    """Distributed springs on the bolt circle (or the inner edge of a plain annulus).

    Parameters
    ----------
    axial, radial, tangential : float
        Stiffness per metre of bolt circle against u_z, u_r and u_theta (N/m per m, i.e.
        N/m^2), spread evenly over the support line of the cross-section. ``inf`` fixes the
        component, 0 leaves it free.
    """

    axial: float = math.inf
    radial: float = math.inf
    tangential: float = math.inf

    def __post_init__(self):
        for name in ("axial", "radial", "tangential"):
            object.__setattr__(self, name, nonnegative(name, getattr(self, name), allow_inf=True))

    @classmethod
    def clamped(cls) -> "HubSupport":
        """All three components fixed."""
        return cls(math.inf, math.inf, math.inf)

    @classmethod
    def free(cls) -> "HubSupport":
        """No support: rigid-body modes at 0 Hz (l = 0 axial and torsion, l = 1)."""
        return cls(0.0, 0.0, 0.0)

    def stiffness(self) -> tuple[float, float, float]:
        """(radial, tangential, axial): the order of the DOFs (U, V, W)."""
        return (self.radial, self.tangential, self.axial)

    def describe(self) -> str:
        if all(math.isinf(k) for k in self.stiffness()):
            return "clamped"
        return f"springs (axial {self.axial:.4g}, radial {self.radial:.4g}, tangential {self.tangential:.4g} N/m^2)"


@dataclass(frozen=True)
class TopHatDisc:
    """A top-hat brake disc (friction ring, cylindrical hat wall, flange) as an axisymmetric solid.

    The defaults are a plausible solid passenger-car front disc of 266 mm diameter whose
    friction ring is the paper's (outer radius 133 mm, thickness 12 mm, grey cast iron
    E = 1.2e11 Pa, nu = 0.211, rho = 7200 kg/m^3): ring inner radius 80 mm (a 53 mm friction
    band, typical for a 54 mm pad), hat wall 7 mm thick rising 35 mm from the ring's face to the
    top of the flange (the disc offset), flange 8 mm thick from the 32.5 mm centre bore
    (65 mm diameter) to the wall, bolt circle radius 50 mm (PCD 100 mm), fixed.

    Parameters
    ----------
    ring_inner_radius, ring_outer_radius : float
        a_r and b of the friction ring (m).
    ring_thickness : float
        h (m); the friction faces are z = +h/2 (side +1) and z = -h/2 (side -1).
    hat_height : float
        H (m), from the ring face z = h/2 to the top of the flange; 0: no hat (plain annulus
        supported on its inner edge).
    hat_wall_thickness : float
        t_w (m).
    hat_radius : float or None
        Inner radius r_w of the hat wall (m); None: the ring's inner radius.
    flange_inner_radius : float
        r_f (m), the centre bore.
    flange_thickness : float
        t_f (m).
    bolt_circle_radius : float
        r_bolt (m), in (r_f, r_w).
    youngs_modulus, poissons_ratio, density : float
        E (Pa), nu, rho (kg/m^3).
    support : HubSupport
        The bolt-circle support (clamped by default).
    damping_ratio : float
        Modal damping ratio of every mode.
    """

    ring_inner_radius: float = 0.080
    ring_outer_radius: float = 0.133
    ring_thickness: float = 0.012
    hat_height: float = 0.035
    hat_wall_thickness: float = 0.007
    hat_radius: float | None = None
    flange_inner_radius: float = 0.0325
    flange_thickness: float = 0.008
    bolt_circle_radius: float = 0.050
    youngs_modulus: float = 1.2e11
    poissons_ratio: float = 0.211
    density: float = 7200.0
    support: HubSupport = field(default_factory=HubSupport.clamped)
    damping_ratio: float = 0.0

    def __post_init__(self):
        for name in ("ring_inner_radius", "ring_outer_radius", "ring_thickness", "youngs_modulus", "density"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        object.__setattr__(self, "poissons_ratio", in_open_interval("poissons_ratio", self.poissons_ratio, -1.0, 0.5))
        object.__setattr__(self, "damping_ratio", nonnegative("damping_ratio", self.damping_ratio))
        object.__setattr__(self, "hat_height", nonnegative("hat_height", self.hat_height))
        if not isinstance(self.support, HubSupport):
            raise ParameterError(f"support must be a HubSupport but found {type(self.support).__name__}")
        a, b = self.ring_inner_radius, self.ring_outer_radius
        if a >= b:
            raise ParameterError(f"ring_inner_radius must be < ring_outer_radius but found {a} >= {b}")
        if not self.has_hat:
            return
        for name in ("hat_wall_thickness", "flange_inner_radius", "flange_thickness", "bolt_circle_radius"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        if self.hat_radius is not None:
            object.__setattr__(self, "hat_radius", positive("hat_radius", self.hat_radius))
        rw, tw = self.wall_inner_radius, self.hat_wall_thickness
        if rw < a or rw + tw >= b:
            raise ParameterError(
                f"hat_radius: the hat wall [{rw}, {rw + tw}] m must stand on the ring [{a}, {b}) m "
                f"(ring_inner_radius <= hat_radius and hat_radius + hat_wall_thickness < ring_outer_radius)"
            )
        if self.flange_thickness >= self.hat_height:
            raise ParameterError(
                f"flange_thickness must be < hat_height but found {self.flange_thickness} >= {self.hat_height}"
            )
        if self.flange_inner_radius >= rw:
            raise ParameterError(
                f"flange_inner_radius must be < the hat wall's inner radius {rw} but found {self.flange_inner_radius}"
            )
        if not self.flange_inner_radius < self.bolt_circle_radius < rw:
            raise ParameterError(
                f"bolt_circle_radius must lie in (flange_inner_radius, hat wall inner radius) = "
                f"({self.flange_inner_radius}, {rw}) but found {self.bolt_circle_radius}"
            )

    @classmethod
    def annulus(cls, inner_radius: float, outer_radius: float, thickness: float, youngs_modulus: float = 1.2e11,
                poissons_ratio: float = 0.211, density: float = 7200.0, support: HubSupport | None = None,
                damping_ratio: float = 0.0) -> "TopHatDisc":
        """A plain annular disc (no hat), supported on its inner edge face r = inner_radius."""
        return cls(inner_radius, outer_radius, thickness, 0.0, youngs_modulus=youngs_modulus,
                   poissons_ratio=poissons_ratio, density=density,
                   support=HubSupport.clamped() if support is None else support, damping_ratio=damping_ratio)

    @property
    def has_hat(self) -> bool:
        return self.hat_height > 0.0

    @property
    def wall_inner_radius(self) -> float:
        """r_w (m): ``hat_radius``, or the ring's inner radius."""
        return self.ring_inner_radius if self.hat_radius is None else self.hat_radius

    def rectangles(self) -> list[tuple[float, float, float, float]]:
        """The parts of the cross-section as (r0, r1, z0, z1) rectangles (m)."""
        a, b, h = self.ring_inner_radius, self.ring_outer_radius, self.ring_thickness
        out = [(a, b, -h / 2, h / 2)]
        if self.has_hat:
            rw, tw, top = self.wall_inner_radius, self.hat_wall_thickness, h / 2 + self.hat_height
            out.append((rw, rw + tw, -h / 2, top))
            out.append((self.flange_inner_radius, rw + tw, top - self.flange_thickness, top))
        return out

    def support_line(self) -> tuple[float, float, float]:
        """The support of the cross-section: (r, z0, z1), a segment at constant r (m)."""
        h = self.ring_thickness
        if not self.has_hat:
            return self.ring_inner_radius, -h / 2, h / 2
        top = h / 2 + self.hat_height
        return self.bolt_circle_radius, top - self.flange_thickness, top

    def mass(self) -> float:
        """Mass of the disc (kg), from the rectangles (overlaps counted once)."""
        mesh = self.mesh(element_size=self.ring_thickness)
        return float(self.density * 2 * math.pi * mesh.cell_moments().sum())

    def mesh(self, element_size: float | None = None, min_elements: int = 2) -> "AxisymmetricMesh":
        """The biquadratic mesh of the cross-section.

        Parameters
        ----------
        element_size : float, optional
            Target element edge (m); default ring_thickness / 6 (2 mm for the paper's ring).
        min_elements : int
            Least number of elements across every interval of the grid (every thickness).
        """
        size = self.ring_thickness / 6.0 if element_size is None else positive("element_size", element_size)
        if int(min_elements) < 1:
            raise ParameterError(f"min_elements must be >= 1 but found {min_elements}")
        rects = self.rectangles()
        rs, z0, z1 = self.support_line()
        r_breaks = sorted({round(x, 12) for rc in rects for x in rc[:2]} | {round(rs, 12)})
        z_breaks = sorted({round(x, 12) for rc in rects for x in rc[2:]})
        r_edges = _subdivide(r_breaks, size, int(min_elements))
        z_edges = _subdivide(z_breaks, size, int(min_elements))
        return AxisymmetricMesh.from_grid(r_edges, z_edges, rects, (rs, z0, z1))

    def modes(self, max_nodal_diameters: int | None = 9, modes_per_family: int | None = 6, max_frequency: float | None = None,
              element_size: float | None = None, mesh: "AxisymmetricMesh | None" = None) -> "AxisymmetricModes":
        """Mass-normalised complex modes, l = -L..L.

        Parameters
        ----------
        max_nodal_diameters : int or None
            L. None (only with *max_frequency*): every family that has a mode below it.
        modes_per_family : int or None
            Lowest modes of each family n (each gives one mode for l = 0, two for +-n).
            None: all below *max_frequency*.
        max_frequency : float, optional
            Keep only modes with omega below this (rad/s).
        element_size : float, optional
            See :meth:`mesh`.
        mesh : AxisymmetricMesh, optional
            A mesh of this disc made beforehand (then *element_size* is ignored).

        Returns
        -------
        AxisymmetricModes
            Ordered by |l|, then frequency, then l (negative first).
        """
        if max_nodal_diameters is None and max_frequency is None:
            raise ParameterError("max_nodal_diameters may be None only with max_frequency")
        if modes_per_family is None and max_frequency is None:
            raise ParameterError("modes_per_family may be None only with max_frequency")
        if modes_per_family is not None and int(modes_per_family) < 1:
            raise ParameterError(f"modes_per_family must be >= 1 but found {modes_per_family}")
        if max_frequency is not None:
            max_frequency = positive("max_frequency", max_frequency)
        mesh = self.mesh(element_size) if mesh is None else mesh
        ops = mesh.operators(self)
        cols = {"l": [], "k": [], "kind": [], "omega": [], "amp": []}
        n = 0
        while True:
            if max_nodal_diameters is not None and n > int(max_nodal_diameters):
                break
            w2, X = ops.family(n, None if modes_per_family is None else int(modes_per_family), max_frequency)
            if max_frequency is not None:
                keep = np.sqrt(np.maximum(w2, 0.0)) < max_frequency
                w2, X = w2[keep], X[keep]
            if w2.size == 0 and max_nodal_diameters is None and n >= 2:
                break
            kinds = ops.classify(X)
            order = np.zeros(w2.size, dtype=int)
            for kd in KINDS:
                idx = np.flatnonzero(kinds == kd)
                order[idx] = np.arange(idx.size)
            for j in range(w2.size):
                for l in ((0,) if n == 0 else (-n, n)):
                    cols["l"].append(l)
                    cols["k"].append(order[j])
                    cols["kind"].append(kinds[j])
                    cols["omega"].append(math.sqrt(max(w2[j], 0.0)))
                    cols["amp"].append(X[j])
            n += 1
        amp = np.array(cols["amp"]) if cols["amp"] else np.zeros((0, mesh.n_nodes, 3))
        return AxisymmetricModes(self, mesh, np.array(cols["l"], dtype=int), np.array(cols["k"], dtype=int),
                                 np.array(cols["kind"], dtype="<U19"), np.array(cols["omega"], dtype=float), amp)


def _subdivide(breaks: list[float], size: float, min_elements: int) -> np.ndarray:
    """Element edges: each interval of *breaks* cut into max(min_elements, ceil(length / size)) equal parts."""
    edges = [breaks[0]]
    for x0, x1 in zip(breaks[:-1], breaks[1:]):
        m = max(min_elements, int(math.ceil((x1 - x0) / size - 1e-9)))
        edges.extend(np.linspace(x0, x1, m + 1)[1:])
    return np.array(edges)


def _lagrange2(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """1-D quadratic Lagrange functions on nodes -1, 0, 1 and their derivatives: (3, len x) each."""
    x = np.asarray(x, dtype=float)
    L = np.array([0.5 * x * (x - 1.0), 1.0 - x**2, 0.5 * x * (x + 1.0)])
    dL = np.array([x - 0.5, -2.0 * x, x + 0.5])
    return L, dL


@dataclass(frozen=True)
class AxisymmetricMesh:
    """Biquadratic (9-node) mesh of a cross-section on a tensor grid.

    Attributes
    ----------
    r_edges, z_edges : ndarray
        Element edges of the grid (m); node lines are these and their midpoints.
    active : ndarray of bool, shape (len(r_edges) - 1, len(z_edges) - 1)
        Cells of the cross-section.
    node_id : ndarray of int, shape (2 nr + 1, 2 nz + 1)
        Node number at each grid node line pair, -1 where unused.
    r, z : ndarray
        Node coordinates (m).
    elements : ndarray of int, shape (n_elements, 9)
        Nodes of each element, local order 3 i + j for r-index i and z-index j (0, 1, 2).
    support_nodes : ndarray of int
        Nodes on the support segment, ordered in z.
    support : tuple
        (r, z0, z1) of the support segment (m).
    """

    r_edges: np.ndarray
    z_edges: np.ndarray
    active: np.ndarray
    node_id: np.ndarray
    r: np.ndarray
    z: np.ndarray
    elements: np.ndarray
    support_nodes: np.ndarray
    support: tuple

    @classmethod
    def from_grid(cls, r_edges, z_edges, rects, support) -> "AxisymmetricMesh":
        r_edges, z_edges = np.asarray(r_edges, float), np.asarray(z_edges, float)
        rc, zc = 0.5 * (r_edges[1:] + r_edges[:-1]), 0.5 * (z_edges[1:] + z_edges[:-1])
        active = np.zeros((rc.size, zc.size), dtype=bool)
        for r0, r1, z0, z1 in rects:
            active |= ((rc > r0) & (rc < r1))[:, None] & ((zc > z0) & (zc < z1))[None, :]
        rn = np.empty(2 * rc.size + 1)
        rn[0::2], rn[1::2] = r_edges, rc
        zn = np.empty(2 * zc.size + 1)
        zn[0::2], zn[1::2] = z_edges, zc
        ci, cj = np.nonzero(active)
        li, lj = np.divmod(np.arange(9), 3)
        gi = 2 * ci[:, None] + li[None, :]
        gj = 2 * cj[:, None] + lj[None, :]
        used = np.zeros((rn.size, zn.size), dtype=bool)
        used[gi, gj] = True
        node_id = -np.ones(used.shape, dtype=int)
        node_id[used] = np.arange(int(used.sum()))
        ii, jj = np.nonzero(used)
        elements = node_id[gi, gj]
        rs, z0, z1 = support
        col = int(np.argmin(np.abs(rn - rs)))
        rows = np.flatnonzero((zn >= z0 - 1e-12) & (zn <= z1 + 1e-12))
        sup = node_id[col, rows]
        if np.any(sup < 0) or abs(rn[col] - rs) > 1e-9:
            raise ParameterError(f"support line r = {rs} m is not a node line of the mesh")
        return cls(r_edges, z_edges, active, node_id, rn[ii], zn[jj], elements, sup, (float(rs), float(z0), float(z1)))

    @property
    def n_nodes(self) -> int:
        return self.r.size

    @property
    def n_elements(self) -> int:
        return self.elements.shape[0]

    def cell_moments(self) -> np.ndarray:
        """int r dr dz of every active cell (m^3 / rad)."""
        ci, cj = np.nonzero(self.active)
        dr, dz = np.diff(self.r_edges)[ci], np.diff(self.z_edges)[cj]
        rc = 0.5 * (self.r_edges[ci] + self.r_edges[ci + 1])
        return rc * dr * dz

    def refined(self, disc: TopHatDisc) -> "AxisymmetricMesh":
        """Every element split in four (the mesh of half the size, same topology)."""
        def halve(e):
            out = np.empty(2 * e.size - 1)
            out[0::2], out[1::2] = e, 0.5 * (e[1:] + e[:-1])
            return out
        return AxisymmetricMesh.from_grid(halve(self.r_edges), halve(self.z_edges), disc.rectangles(), disc.support_line())

    def locate(self, r, z) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Element node lists and local coordinates (xi, eta) of points (r, z) in the cross-section."""
        r, z = np.broadcast_arrays(np.atleast_1d(np.asarray(r, float)), np.atleast_1d(np.asarray(z, float)))
        tol = 1e-9 * (self.r_edges[-1] - self.r_edges[0])
        if np.any((r < self.r_edges[0] - tol) | (r > self.r_edges[-1] + tol) | (z < self.z_edges[0] - tol) | (z > self.z_edges[-1] + tol)):
            raise ParameterError("points (r, z) must lie in the disc's cross-section")
        ci = np.clip(np.searchsorted(self.r_edges, r, side="right") - 1, 0, self.r_edges.size - 2)
        cj = np.clip(np.searchsorted(self.z_edges, z, side="right") - 1, 0, self.z_edges.size - 2)
        # on a cell boundary next to an inactive cell, take the active neighbour
        for _ in range(2):
            bad = ~self.active[ci, cj]
            if not bad.any():
                break
            for di, dj in ((-1, 0), (0, -1), (-1, -1)):
                ti, tj = np.clip(ci + di, 0, None), np.clip(cj + dj, 0, None)
                near_r = np.isclose(r, self.r_edges[ci], atol=tol) if di else True
                near_z = np.isclose(z, self.z_edges[cj], atol=tol) if dj else True
                swap = bad & near_r & near_z & self.active[ti, tj]
                ci, cj = np.where(swap, ti, ci), np.where(swap, tj, cj)
                bad = ~self.active[ci, cj]
        if np.any(~self.active[ci, cj]):
            raise ParameterError("points (r, z) must lie in the disc's cross-section")
        xi = 2 * (r - self.r_edges[ci]) / (self.r_edges[ci + 1] - self.r_edges[ci]) - 1
        eta = 2 * (z - self.z_edges[cj]) / (self.z_edges[cj + 1] - self.z_edges[cj]) - 1
        li, lj = np.divmod(np.arange(9), 3)
        nodes = self.node_id[2 * ci[:, None] + li[None, :], 2 * cj[:, None] + lj[None, :]]
        return nodes, xi, eta

    def shape_functions(self, xi, eta) -> np.ndarray:
        """The 9 biquadratic functions at local points: shape (n_points, 9)."""
        Lx, _ = _lagrange2(xi)
        Ly, _ = _lagrange2(eta)
        li, lj = np.divmod(np.arange(9), 3)
        return (Lx[li] * Ly[lj]).T

    def operators(self, disc: TopHatDisc) -> "_Operators":
        """The assembled matrices of *disc* on this mesh."""
        return _Operators.build(self, disc)

    def gauss_points(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(element index, xi, eta, weight * |J| * r) of a 4 x 4 Gauss rule per element (for int f r dr dz)."""
        ci, cj = np.nonzero(self.active)
        dr, dz = np.diff(self.r_edges)[ci], np.diff(self.z_edges)[cj]
        xg, yg = np.meshgrid(_GX, _GX, indexing="ij")
        wg = np.outer(_GW, _GW).ravel()
        xg, yg = xg.ravel(), yg.ravel()
        rq = self.r_edges[ci][:, None] + 0.5 * (xg[None, :] + 1) * dr[:, None]
        w = wg[None, :] * (0.25 * dr * dz)[:, None] * rq
        e = np.repeat(np.arange(ci.size), xg.size)
        return e, np.tile(xg, ci.size), np.tile(yg, ci.size), w.ravel()


@dataclass(frozen=True)
class _Operators:
    """K_n = K0 + n K1 + n^2 K2 and M on the free DOFs (node-interleaved U, V, W)."""

    mesh: AxisymmetricMesh
    K0: sps.csr_matrix
    K1: sps.csr_matrix
    K2: sps.csr_matrix
    M: sps.csr_matrix
    Ms: sps.csr_matrix  # scalar mass (per node), full
    free: np.ndarray
    scale: float

    @classmethod
    def build(cls, mesh: AxisymmetricMesh, disc: TopHatDisc) -> "_Operators":
        E, nu, rho = disc.youngs_modulus, disc.poissons_ratio, disc.density
        lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
        D = np.zeros((6, 6))
        D[:3, :3] = lam
        D[np.arange(3), np.arange(3)] += 2 * mu
        D[3, 3] = D[4, 4] = D[5, 5] = mu
        ci, cj = np.nonzero(mesh.active)
        ne = ci.size
        dr, dz = np.diff(mesh.r_edges)[ci], np.diff(mesh.z_edges)[cj]
        Lx, dLx = _lagrange2(_GX)
        li, lj = np.divmod(np.arange(9), 3)
        # (9, q) on the 4 x 4 grid, q = 4 a + b
        N = (Lx[li][:, :, None] * Lx[lj][:, None, :]).reshape(9, -1)
        Nx = (dLx[li][:, :, None] * Lx[lj][:, None, :]).reshape(9, -1)
        Ny = (Lx[li][:, :, None] * dLx[lj][:, None, :]).reshape(9, -1)
        wq = np.outer(_GW, _GW).ravel()
        xq = np.repeat(_GX, 4)
        rq = mesh.r_edges[ci][:, None] + 0.5 * (xq[None, :] + 1) * dr[:, None]  # (e, q)
        Nr = Nx[None] * (2 / dr)[:, None, None]  # (e, 9, q)
        Nz = Ny[None] * (2 / dz)[:, None, None]
        Nor = N[None] / rq[:, None, :]
        B0 = np.zeros((ne, 16, 6, 27))
        B1 = np.zeros((ne, 16, 6, 27))
        U, V, W = slice(0, 27, 3), slice(1, 27, 3), slice(2, 27, 3)
        tq = lambda a: np.transpose(a, (0, 2, 1))  # noqa: E731 - (e, 9, q) -> (e, q, 9)
        B0[:, :, 0, U] = tq(Nr)
        B0[:, :, 1, U] = tq(Nor)
        B1[:, :, 1, V] = tq(Nor)
        B0[:, :, 2, W] = tq(Nz)
        B0[:, :, 3, U] = tq(Nz)
        B0[:, :, 3, W] = tq(Nr)
        B1[:, :, 4, U] = -tq(Nor)
        B0[:, :, 4, V] = tq(Nr) - tq(Nor)
        B0[:, :, 5, V] = tq(Nz)
        B1[:, :, 5, W] = -tq(Nor)
        wt = wq[None, :] * (0.25 * dr * dz)[:, None] * rq  # (e, q)
        DB0 = np.einsum("ij,eqjk->eqik", D, B0)
        DB1 = np.einsum("ij,eqjk->eqik", D, B1)
        k0 = np.einsum("eq,eqia,eqib->eab", wt, B0, DB0)
        k1 = np.einsum("eq,eqia,eqib->eab", wt, B0, DB1)
        k1 = k1 + np.transpose(k1, (0, 2, 1))
        k2 = np.einsum("eq,eqia,eqib->eab", wt, B1, DB1)
        ms = rho * np.einsum("eq,iq,jq->eij", wt, N, N)  # (e, 9, 9) scalar
        nn = mesh.n_nodes
        dofs = (3 * mesh.elements[:, :, None] + np.arange(3)[None, None, :]).reshape(ne, 27)
        rows = np.repeat(dofs, 27, axis=1).ravel()
        cols = np.tile(dofs, (1, 27)).ravel()
        def asm(ke):
            return sps.csr_matrix((ke.ravel(), (rows, cols)), shape=(3 * nn, 3 * nn))
        K0, K1, K2 = asm(k0), asm(k1), asm(k2)
        er = np.repeat(mesh.elements, 9, axis=1).ravel()
        ec = np.tile(mesh.elements, (1, 9)).ravel()
        Ms = sps.csr_matrix((ms.ravel(), (er, ec)), shape=(nn, nn))
        M = sps.kron(Ms, sps.identity(3), format="csr")
        # springs on the support segment: (k / L) r_s int N_i N_j dz per component
        rs, z0, z1 = mesh.support
        sn = mesh.support_nodes
        free = np.ones(3 * nn, dtype=bool)
        Ks = sps.csr_matrix((3 * nn, 3 * nn))
        edge_mass = np.zeros((sn.size, sn.size))
        Lg, _ = _lagrange2(_GX)
        m1 = np.einsum("q,iq,jq->ij", _GW, Lg, Lg)
        zs = mesh.z[sn]
        for s in range(0, sn.size - 2, 2):
            edge_mass[s:s + 3, s:s + 3] += 0.5 * (zs[s + 2] - zs[s]) * m1
        for c, k in enumerate(disc.support.stiffness()):
            if math.isinf(k):
                free[3 * sn + c] = False
            elif k > 0:
                d = 3 * sn + c
                Ks = Ks + sps.csr_matrix((((k / (z1 - z0)) * rs * edge_mass).ravel(),
                                          (np.repeat(d, sn.size), np.tile(d, sn.size))), shape=(3 * nn, 3 * nn))
        K0 = K0 + Ks
        sel = np.flatnonzero(free)
        pick = lambda A: A[sel][:, sel].tocsc()  # noqa: E731
        # frequency scale of the disc: omega^2 of a wave of the ring's size
        scale = E / (rho * disc.ring_outer_radius**2)
        return cls(mesh, pick(K0), pick(K1), pick(K2), pick(M), Ms, free, scale)

    def stiffness(self, n: int):
        return self.K0 + n * self.K1 + (n * n) * self.K2

    def family(self, n: int, count: int | None, max_frequency: float | None) -> tuple[np.ndarray, np.ndarray]:
        """omega^2 (ascending) and mass-normalised nodal amplitudes (modes, nodes, 3) of family n."""
        K, M = self.stiffness(n), self.M
        ndof = K.shape[0]
        # shift below zero: K - s M is positive definite even with rigid-body modes (free support)
        shift = -1e-4 * self.scale
        want = count if count is not None else 12
        inv = None
        while True:
            if ndof <= 400 or want >= ndof - 1:
                w2, Y = scipy.linalg.eigh(K.toarray(), M.toarray())
                w2, Y = w2[: min(want, ndof)], Y[:, : min(want, ndof)]
                done = True
            else:
                if inv is None:  # one factorisation per family, reused when more modes are wanted
                    op = spla.splu((K - shift * M).tocsc())
                    inv = spla.LinearOperator(K.shape, matvec=op.solve, dtype=float)
                w2, Y = spla.eigsh(K, k=want, M=M, sigma=shift, OPinv=inv, which="LM")
                o = np.argsort(w2)
                w2, Y = w2[o], Y[:, o]
                done = False
            if count is not None or max_frequency is None or w2[-1] >= max_frequency**2 or done:
                break
            want = min(2 * want, ndof - 1)
        X = np.zeros((w2.size, 3 * self.mesh.n_nodes))
        X[:, self.free] = Y.T
        # physical normalisation: 2 pi x^T M x = 1
        norms = np.einsum("mi,mi->m", X[:, self.free], (M @ Y).T)
        X /= np.sqrt(2 * math.pi * norms)[:, None]
        X = X.reshape(w2.size, self.mesh.n_nodes, 3)
        kinds = self.classify(X)
        for j in range(w2.size):
            c = _KIND_COMPONENT[kinds[j]]
            edge = np.isclose(self.mesh.r, self.mesh.r.max())
            s = X[j, edge, c].sum()
            if abs(s) < 1e-6 * np.abs(X[j, :, c]).max() * edge.sum():
                s = X[j, np.argmax(np.abs(X[j, :, c])), c]
            if s < 0:
                X[j] = -X[j]
        return w2, X

    def energy_shares(self, X: np.ndarray) -> np.ndarray:
        """Kinetic-energy shares of u_r, u_theta, u_z of modes X (modes, nodes, 3): (modes, 3)."""
        e = np.einsum("mnc,mnc->mc", X, np.stack([(self.Ms @ X[:, :, c].T).T for c in range(3)], axis=2))
        return e / e.sum(axis=1, keepdims=True)

    def classify(self, X: np.ndarray) -> np.ndarray:
        shares = self.energy_shares(X)
        names = np.array(["in_plane_radial", "in_plane_tangential", "out_of_plane"], dtype="<U19")
        return names[np.argmax(shares, axis=1)] if len(X) else np.zeros(0, dtype="<U19")


@dataclass(frozen=True)
class AxisymmetricModes:
    """Mass-normalised complex modes of a :class:`TopHatDisc`, the disc input of the coupling.

    A :class:`~squeal.disc.protocol.DiscModes`; (kind, k, l) is unique, (k, l) alone is not.

    Attributes
    ----------
    disc : TopHatDisc
    mesh : AxisymmetricMesh
    l : ndarray of int
        Signed nodal diameters; each family |l| >= 1 appears as -l and +l.
    k : ndarray of int
        Order of the mode among the modes of its kind in its family (0 = lowest; for
        out-of-plane plate-like modes the number of nodal circles).
    kind : ndarray of str
        'out_of_plane', 'in_plane_radial' or 'in_plane_tangential': the largest share of the
        kinetic energy in u_z, u_r or u_theta.
    omega : ndarray
        Natural frequencies (rad/s).
    amplitudes : ndarray, shape (n_modes, n_nodes, 3)
        Real nodal amplitudes (U, V, W) of the cross-section (1/sqrt(kg)), normalised so that
        ``2 pi int int rho (U^2 + V^2 + W^2) r dr dz = 1``; sign: the dominant component summed
        over the outer-edge nodes is positive.
    """

    disc: TopHatDisc
    mesh: AxisymmetricMesh
    l: np.ndarray
    k: np.ndarray
    kind: np.ndarray
    omega: np.ndarray
    amplitudes: np.ndarray

    def __post_init__(self):
        n = len(self.l)
        for name in ("k", "kind", "omega"):
            if np.shape(getattr(self, name)) != (n,):
                raise ParameterError(f"{name}: expected ({n},) but found {np.shape(getattr(self, name))}")
        if np.shape(self.amplitudes) != (n, self.mesh.n_nodes, 3):
            raise ParameterError(f"amplitudes: expected ({n}, {self.mesh.n_nodes}, 3) but found {np.shape(self.amplitudes)}")
        bad = set(np.unique(self.kind)) - set(KINDS)
        if bad:
            b = sorted(bad)[0]
            raise ParameterError(f"kind: unknown '{b}'{nearest(b, KINDS)}")

    def __len__(self) -> int:
        return len(self.l)

    @property
    def frequency_hz(self) -> np.ndarray:
        """Natural frequencies in Hz (display only)."""
        return self.omega / (2.0 * math.pi)

    @property
    def damping_ratio(self) -> np.ndarray:
        return np.full(len(self), self.disc.damping_ratio)

    def labels(self) -> list[str]:
        """'(k,l)' for out-of-plane modes, '(k,l)R' / '(k,l)T' for in-plane radial / tangential, k the order."""
        tag = {"out_of_plane": "", "in_plane_radial": "R", "in_plane_tangential": "T"}
        return [f"({k},{l}){tag[s]}" for k, l, s in zip(self.k, self.l, self.kind)]

    def displacements(self, r, z, theta) -> np.ndarray:
        """Complex displacement (u_r, u_theta, u_z) of each mode at points: shape (n_points, n_modes, 3)."""
        r, z, theta = np.broadcast_arrays(np.atleast_1d(np.asarray(r, float)), np.atleast_1d(np.asarray(z, float)),
                                          np.atleast_1d(np.asarray(theta, float)))
        nodes, xi, eta = self.mesh.locate(r.ravel(), z.ravel())
        Nf = self.mesh.shape_functions(xi, eta)  # (p, 9)
        real = np.einsum("pa,mpac->pmc", Nf, self.amplitudes[:, nodes, :])
        phase = np.exp(1j * np.outer(theta.ravel(), self.l))  # (p, m)
        ct = np.where(self.l == 0, 1.0 + 0j, -1j * np.sign(self.l))
        out = real * phase[:, :, None]
        out[:, :, 1] *= ct[None, :]
        return out

    def surface_displacements(self, r, theta, side) -> tuple[np.ndarray, np.ndarray]:
        """Normal (u_z) and tangential (u_theta) displacement at friction-face points.

        Parameters
        ----------
        r, theta : array_like
            Points of the friction ring (m, rad); r in [ring_inner_radius, ring_outer_radius].
        side : array_like
            +1 for the face z = +h/2, -1 for z = -h/2.

        Returns
        -------
        normal, tangential : ndarray, shape (n_points, n_modes)
        """
        r, theta, side = np.broadcast_arrays(np.atleast_1d(np.asarray(r, float)), np.atleast_1d(np.asarray(theta, float)),
                                             np.atleast_1d(np.asarray(side, float)))
        d = self.disc
        if np.any((r < d.ring_inner_radius * (1 - 1e-12)) | (r > d.ring_outer_radius * (1 + 1e-12))):
            raise ParameterError(f"r must lie on the friction ring [{d.ring_inner_radius}, {d.ring_outer_radius}] m")
        if np.any(np.abs(side) != 1):
            raise ParameterError("side must be +1 or -1")
        u = self.displacements(r, side * d.ring_thickness / 2, theta)
        return u[:, :, 2], u[:, :, 1]

    def select(self, mask) -> "AxisymmetricModes":
        """The subset of modes where *mask* is true (a boolean array or index array)."""
        idx = np.arange(len(self))[mask]
        return dataclasses.replace(self, l=self.l[idx], k=self.k[idx], kind=self.kind[idx], omega=self.omega[idx],
                                   amplitudes=self.amplitudes[idx])


# ---------------------------------------------------------------------- 3-D cross-check
def solid_3d_frequencies(disc: TopHatDisc, element_size: float = 0.004, sectors: int = 16,
                         count: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies (Hz) and nodal-diameter numbers l of a 3-D solid model of *disc* (scikit-fem).

    An independent check of the Fourier decomposition: no harmonic is assumed. The
    cross-section grid of :meth:`TopHatDisc.mesh` (cells of *element_size*) is revolved into
    *sectors* hexahedra per ring, the seam merged, the geometry made quadratic (MeshHex2) with
    the mid-angle nodes moved onto the circles, and 20-node serendipity hexahedra with full
    3 x 3 x 3 Gauss integration are used; the bolt-circle cylinder (or the inner face) is
    fixed as in the axisymmetric model. Each mode's l is the harmonic of largest energy over
    the rings of vertices (``sectors`` samples per ring separate l from every l' < sectors - l).
    Needs scikit-fem (the ``test`` extra). Supports other than clamped are not modelled.
    """
    from skfem import Basis, BilinearForm, ElementHexS2, ElementVector, MeshHex, MeshHex2, asm, condense
    from skfem.helpers import ddot, dot, sym_grad, trace

    if not all(math.isinf(k) for k in disc.support.stiffness()):
        raise ParameterError(f"solid_3d_frequencies models a clamped support only, not {disc.support.describe()}")
    two_pi = 2 * math.pi
    cs = disc.mesh(element_size, min_elements=1)
    th = np.linspace(0.0, two_pi, int(sectors) + 1)
    m = MeshHex.init_tensor(cs.r_edges, th, cs.z_edges)
    c = m.p[:, m.t].mean(axis=1)
    inside = np.zeros(m.t.shape[1], dtype=bool)
    for r0, r1, z0, z1 in disc.rectangles():
        inside |= (c[0] > r0) & (c[0] < r1) & (c[2] > z0) & (c[2] < z1)
    p, t = m.p, m.t[:, inside]
    first = {(round(a, 12), round(b, 12)): i for i, (a, b) in enumerate(zip(p[0], p[2])) if abs(p[1, i]) < 1e-12}
    remap = np.arange(p.shape[1])
    for i in np.flatnonzero(np.isclose(p[1], two_pi)):
        remap[i] = first[(round(p[0, i], 12), round(p[2, i], 12))]
    t = remap[t]
    used = np.unique(t)
    new = -np.ones(p.shape[1], dtype=int)
    new[used] = np.arange(used.size)
    t, p = new[t], p[:, used]
    quad = MeshHex2.from_mesh(MeshHex(np.array([p[0] * np.cos(p[1]), p[0] * np.sin(p[1]), p[2]]), t))
    d = quad.doflocs.copy()
    dth = two_pi / sectors
    frac = np.mod(np.arctan2(d[1], d[0]), two_pi) / dth
    mid = np.abs(frac - np.floor(frac) - 0.5) < 0.25
    d[:2, mid] /= math.cos(dth / 2)  # chord midpoints -> arc midpoints
    mesh = MeshHex2(d, quad.t)
    basis = Basis(mesh, ElementVector(ElementHexS2()), intorder=3)
    E, nu, rho = disc.youngs_modulus, disc.poissons_ratio, disc.density
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))

    @BilinearForm
    def stiffness(u, v, w):
        return 2 * mu * ddot(sym_grad(u), sym_grad(v)) + lam * trace(sym_grad(u)) * trace(sym_grad(v))

    @BilinearForm
    def mass(u, v, w):
        return rho * dot(u, v)

    K, M = asm(stiffness, basis), asm(mass, basis)
    x = basis.doflocs
    rs, z0, z1 = disc.support_line()
    fixed = np.flatnonzero((np.abs(np.hypot(x[0], x[1]) - rs) < 1e-9) & (x[2] > z0 - 1e-9) & (x[2] < z1 + 1e-9))
    Kc, Mc, _, free = condense(K, M, D=fixed)
    shift = -1e-4 * E / (rho * disc.ring_outer_radius**2)
    w2, Y = spla.eigsh(Kc.tocsc(), k=int(count), M=Mc.tocsc(), sigma=shift, which="LM")
    o = np.argsort(w2)
    w2, Y = w2[o], Y[:, o]
    full = np.zeros((K.shape[0], w2.size))
    full[free] = Y
    nv = basis.nodal_dofs.shape[1]
    pv = mesh.p[:, :nv]
    r, phi, z = np.hypot(pv[0], pv[1]), np.mod(np.arctan2(pv[1], pv[0]), two_pi), pv[2]
    j = np.rint(phi / dth).astype(int) % sectors
    rings: dict = {}
    for i, key in enumerate(zip(np.round(r, 9), np.round(z, 9))):
        rings.setdefault(key, np.full(sectors, -1))[j[i]] = i
    ring_nodes = np.array([v for v in rings.values() if np.all(v >= 0)])  # (n_rings, sectors)
    ux, uy, uz = (full[basis.nodal_dofs[k][ring_nodes]] for k in range(3))  # (rings, sectors, modes)
    ang = (j[ring_nodes] * dth)[:, :, None]
    ur, ut = ux * np.cos(ang) + uy * np.sin(ang), -ux * np.sin(ang) + uy * np.cos(ang)
    power = sum(np.abs(np.fft.fft(u, axis=1)) ** 2 for u in (ur, ut, uz)).sum(axis=0)  # (sectors, modes)
    folded = np.array([power[0]] + [power[n] + power[sectors - n] for n in range(1, (sectors + 1) // 2)]
                      + ([power[sectors // 2]] if sectors % 2 == 0 else []))
    return np.sqrt(np.maximum(w2, 0.0)) / two_pi, np.argmax(folded, axis=0)


def solid_3d_comparison(disc: TopHatDisc, families=range(5), band_hz: float = 9000.0, element_size: float = 0.004,
                        sectors: int = 16, modes: "AxisymmetricModes | None" = None) -> list[tuple]:
    """Pair the axisymmetric modes of *families* below *band_hz* with the 3-D solid's modes of the same l.

    Returns
    -------
    list of (label, kind, f_axisymmetric_hz, f_3d_hz)
        ``f_3d_hz`` holds one frequency for l = 0 and the two of the split-free pair for
        l >= 1 (the i-th axisymmetric mode of a family against the i-th of the 3-D ones).

    Raises
    ------
    ParameterError
        When the 3-D model has fewer modes of a family than the axisymmetric one in the band.
    """
    families = [int(l) for l in families]
    ax = disc.modes(max(families), 8) if modes is None else modes
    n_band = sum((1 if l == 0 else 2) * int(np.sum((ax.l == l) & (ax.frequency_hz < band_hz))) for l in families)
    f3, l3 = solid_3d_frequencies(disc, element_size, sectors, count=max(40, int(1.5 * n_band) + 10))
    labels = np.array(ax.labels())
    rows = []
    for l in families:
        sel = (ax.l == l) & (ax.frequency_hz < band_hz)
        o = np.argsort(ax.frequency_hz[sel])
        fb = np.sort(f3[l3 == l])
        per = 1 if l == 0 else 2
        if fb.size < per * o.size:
            raise ParameterError(f"the 3-D model has {fb.size} modes of l = {l}, fewer than {per * o.size}: raise count")
        for i, (f, lab, kd) in enumerate(zip(ax.frequency_hz[sel][o], labels[sel][o], ax.kind[sel][o])):
            rows.append((str(lab), str(kd), float(f), fb[per * i: per * i + per]))
    return rows

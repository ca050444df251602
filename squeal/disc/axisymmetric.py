"""The disc as an axisymmetric solid: a top-hat brake disc with out-of-plane and in-plane modes.

For ``n = |l|`` nodal diameters the displacement of the r-z cross-section is taken in the real
Fourier form::

    u_r = U(r, z) cos n theta,   u_theta = V(r, z) sin n theta,   u_z = W(r, z) cos n theta

(for n = 0: ``u_theta = V(r, z)``, the torsional part), so every family n is one exact
two-dimensional symmetric eigenproblem ``K_n x = omega^2 M x``, solved on the 9-node mesh of
:mod:`squeal.disc.axisymmetric_mesh` (which holds the strains and ``K_n = K0 + n K1 + n^2 K2``).
The complex modes of the coupling (``psi ~ e^{i l theta}``, as :class:`~squeal.disc.PlateModes`) are::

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

The module holds the disc (:class:`HubSupport`, :class:`TopHatDisc`) and its mode set
(:class:`AxisymmetricModes`); the independent 3-D check is :mod:`squeal.disc.solid3d`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..checks import in_open_interval, nonnegative, positive
from ..errors import ParameterError, nearest
from .axisymmetric_mesh import AxisymmetricMesh, subdivide
from .protocol import MODE_KINDS

__all__ = ["HubSupport", "TopHatDisc", "AxisymmetricModes", "KINDS"]

#: Mode kinds, by the largest share of kinetic energy in u_z, u_r or u_theta (the kinds of
#: :class:`~squeal.disc.protocol.DiscModes`).
KINDS = MODE_KINDS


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
        r_edges = subdivide(r_breaks, size, int(min_elements))
        z_edges = subdivide(z_breaks, size, int(min_elements))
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


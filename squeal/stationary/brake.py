"""The parametric reference brake: a floating-calliper brake of 3-D hexahedral solids.

Sized for the seed paper's disc (a = 45 mm, b = 133 mm, h = 12 mm, mid-plane z = 0) and meshed
with real solid elements (:mod:`squeal.stationary.solid`, incompatible-mode hex8 by default).
Everything is in SI units; below, lengths in mm and angles in degrees for readability.

Frame and sides
---------------
Cylindrical (r, theta, z) about the disc axis; the pads are centred on theta = 0 (the +x axis).
The **outboard** pad sits above the disc, touching z = +h/2 (contact side +1); the **inboard**
pad (the piston side) sits below, touching z = -h/2 (side -1). The disc is not part of this
model. For a disc spinning at Omega > 0 (about +z) the disc surface enters under the pads at
theta = -36 deg (the **leading** end, leading abutment) and leaves at theta = +36 deg (the
**trailing** end); the friction drag pushes the pads onto the trailing abutment.

Geometry (defaults of :class:`BrakeGeometry`)
---------------------------------------------
=====================  ================================================================
pads (each)            friction material r 85..130, theta -30..30, 10 mm thick, of which
                       the 1 mm next to the disc is the *friction layer*
back plates (each)     steel, r 85..130, theta -36..36 (the ears beyond +-30 engage the
                       carrier abutments), 5 mm: z 16..21 (outboard), -21..-16 (inboard)
piston                 steel cup, centred at r = 107.5, theta = 0; outer radius 21, inner 15,
                       z -52..-21 (rim on the inboard back plate), bottom 6 mm thick
calliper               housing r 72..149, theta -22..22, z -60..-23 with a bore of radius
                       21 for the piston (bore bottom at z = -52); bridge over the disc rim
                       r 137..149, z -23..29; two fingers theta +-(16..22), r 85..137,
                       z 21..29 on the outboard back plate; two lugs r 100..124,
                       theta +-(22..50), z -60..-52 carrying the guide pins
guide pins             steel, radius 6, axis at r = 112, theta = +-43, z -60..-23; bonded to
                       the lugs (shared nodes) over z -60..-52, sliding in blind bores of the
                       carrier over z -46..-23
carrier bracket        two arms theta +-(36..50): base r 72..149, z -36..-16 with a boss
                       around the pin bore down to z = -46, a bridge over the disc rim
                       r 137..149, z -16..16, and the outboard abutment r 85..149, z 16..29.
                       The faces theta = +-36 are the abutments of both back plates. The
                       feet (base bottom z = -36, r <= 100) are bolted to the knuckle: their
                       nodes are fixed and their DOFs eliminated.
=====================  ================================================================

Two plan grids are extruded along z. The calliper, piston, carrier and pins share one (O-grids
around the piston and the pins), so the bore walls, the piston bottom and the pin surfaces join
coincident nodes of the two solids. The pads with their back plates have their own structured
(r, theta) grid with ``pad_divisions = (n_r, n_theta)`` elements across the friction face (the
ears beyond +-30 deg at the same angular spacing): the contact-face density is a parameter of its
own, independent of the element size elsewhere. Their faces towards the piston rim, the fingers
and the abutments therefore do not match the other solids' nodes; the averaged interface springs
below do not need matching nodes.

Materials
---------
Table II of the paper: calliper 187.63 GPa, 0.3, 7100 kg/m^3; carrier 170 GPa, 0.3, 7564;
back plates and pins 210 GPa, 0.3, 7850. The piston (not in Table II) is steel like the back
plates. The friction material is orthotropic in the cylindrical axes: E_r = E_theta =
``pad_modulus`` (default 8 GPa, the paper's range is 5.4-10.8 GPa), E_z = ``pad_anisotropy``
x that (default 0.5), nu_rtheta = 0.25, nu_rz = nu_thetaz = 0.15, G_rtheta = E_r / 2.5,
G_rz = G_thetaz = E_z / 2.3, density 2500. The friction layer is orthotropic with a high normal
and low tangential stiffness: E_z = 20 GPa, E_r = E_theta = 1 GPa, G_rz = G_thetaz = 0.4 GPa,
G_rtheta = 1/2.6 GPa, nu_rtheta = 0.3, nu_rz = nu_thetaz = 0.015, density 2500, **all moduli
multiplied by one factor** (Table III, first row: "Factor for Young's moduli of the elements
for friction layer"), optionally times a per-element factor from the static contact pressure
(:func:`squeal.stationary.contact.rebuild_with_layer_law`).

Parametric terms (``K = K0 + sum_j k_j K_j``)
----------------------------------------------
Each interface spring ties the **area-averaged motion** of the two faces of each of its patches
(RBE3-like), not node pairs. For a patch with faces a and b the relative displacement field
``Delta = u_a - u_b`` (the spring's directions only, cylindrical components treated as Cartesian
in the patch frame: a patch spans a few degrees) is projected, in the area-weighted L2 sense, on
the rigid-body fields of the patch restricted to those directions (translation; rotations about
the patch centroid, i.e. the first moments); the spring energy is ``k_j |P Delta|^2``. With
orthonormal coordinates ``g_k . u`` of that projection (``g_k`` holds the consistent area and
first-moment weights of face a minus those of face b, each integrated by 2x2 Gauss points; where
the meshes do not match, face b's weights are its shape functions at face a's points: a mortar
projection) the unit matrix is ``K_j = sum_k g_k g_k^T``. For a rigid relative motion of the two
faces this is exactly the energy of uniformly distributed springs of total stiffness k_j, and it
does not depend on the meshes; the faces' own deformation is not restrained. The value is still
the *total* stiffness of one interface (one pad's ear, one pin, both fingers together; a patch
split into sub-patches shares it by area), and ``K_j`` is symmetric positive semi-definite of
small rank, so a reduction can use its range (:func:`low_rank_factor`, :func:`spring_factor`,
``ReferenceBrake.spring_factors``) instead of all patch DOFs.

=============================  =========  ====  =====================================================
name                           default    rank  connects (directions in the local cylindrical frame)
=============================  =========  ====  =====================================================
``brake_fluid``                1e8 N/m       3  piston bottom to the bore bottom of the housing, z
``piston_seal_lateral``        5e7 N/m       5  piston wall to the bore wall, z -36..-23, r and theta
``piston_backplate_z``         1e9 N/m      12  piston rim (4 quadrants) to the inboard back plate, z
``piston_backplate_theta``     1e7 N/m       8  same faces, theta
``fingers_backplate_z``        1e9 N/m      12  calliper fingers (2 x 2 halves) to the outboard back plate, z
``fingers_backplate_theta``    1e7 N/m       8  same faces, theta
``trailing_abutment_theta``    1e8 N/m       6  each back plate's trailing ear (theta = +36) to the carrier, theta
``leading_abutment_theta``     1e7 N/m       6  each back plate's leading ear (theta = -36) to the carrier, theta
``leading_abutment_r``         1e7 N/m       4  same faces, r
``guide_pin_z``                1e7 N/m       6  each guide pin to its carrier bore, z
``guide_pin_lateral``          1e8 N/m      10  same faces, r and theta
``friction_layer_factor``      1.0 (1)       -  the friction-layer elements: value = the modulus factor,
                                                matrix = their stiffness at factor 1 (not low rank)
=============================  =========  ====  =====================================================

The rank of a patch is the number of independent rigid fields in its directions: 3 for a normal
direction on a flat face (translation, two tilts), 2 for one in-plane direction on a flat face
(translation, in-plane rotation), 3 for theta and 2 for r on the abutment faces theta = const,
3 for z and 5 for r and theta on a cylinder (two translations, spin, two tilts). The ranks do not
depend on the mesh.

Why rigid fields and these sub-patches: with translations alone (even with the sub-patches
below) the piston spinning on the inboard back plate and the calliper rocking on the fingers
are held only through the small angles the patches span (the coarse brake's first modes drop
to 52 and 87 Hz), and the tilt stiffness of every patch is lost. With the rigid fields, every
patch restrains the relative rigid-body motion of its faces exactly as distributed springs of
the same total stiffness would. The brake fluid keeps its tilt terms as well (a pure volume coupling, rank 1, would be
closer to a fluid but leaves the piston and inboard pad rocking on the seal alone, ~250 Hz,
where the previous model had the fluid's distributed springs). What is lost is the restraint
of each face's own deformation within a patch. That matters for the two large patches on the
thin back plates only: with one patch each, the back-plate bending under the piston rim and
the fingers was free and a few modes between 2 and 8 kHz came out several per cent lower than
with distributed springs. So the piston rim is split into four quadrants about the piston axis
and each finger into an inner and an outer half (r < or > 107.5 mm). With these the low modes
agree with consistently integrated distributed springs of the same total stiffness to well
under 1 % (checked once on an earlier, all-conforming mesh); node-pair springs lumped by nodal
area overrate the tilt stiffness of a patch a few elements wide. The seal band,
the pin bores and the abutment ears are compact or small, and splitting them changes nothing
(checked for the pins: two halves along z or four sectors around them move no frequency).

The seven springs of Table III (``brake_fluid`` ... ``guide_pin_z``) and the layer factor are
the paper's tuned parameters; the fingers, seal and pin-lateral springs are not in Table III
but are needed so that no component floats. The defaults are engineering estimates, not
values from the paper (which gives none): hydraulic stiffness K_fluid A^2 / V with an
effective bulk modulus of ~1.5 GPa and ~20 cm^3 of fluid, steel-on-steel contact through a
shim, stiff trailing abutment (the pad is pushed onto it), soft leading abutment, greased pins.
Because the friction layer is stored as a term, ``model.stiffness_matrix({"friction_layer_factor": f})``
is exactly the model built with factor f. The friction material of both pads is a term too,
``pad_modulus`` (value: the in-plane modulus E in Pa, matrix: the pad elements' stiffness per
pascal; every modulus of the orthotropic material scales with E at fixed ``pad_anisotropy`` and
Poisson ratios, so the stiffness is exactly linear in E): a pad-modulus change (the paper's
5.4-10.8 GPa scatter) needs no rebuild.

DOFs and components
-------------------
Every node has r, theta, z displacement DOFs (the Cartesian element matrices are rotated to
the nodal cylindrical frames, ``K_cyl = T^T K T``). Per-DOF component names:
``pad_inboard``, ``pad_outboard`` (friction material and layer), ``backplate_inboard``,
``backplate_outboard``, ``piston``, ``calliper``, ``carrier``, ``pins``. Nodes shared by a
bonded pair belong to the pad (friction material / back plate interface) and to the pins
(pin / lug interface). Contact nodes: the ``(n_r + 1)(n_theta + 1)`` nodes of each
friction-layer face on z = +-h/2, ``pad_outboard`` (side +1) and ``pad_inboard`` (side -1).

Mesh density
------------
``mesh="coarse"`` (target element size 15 mm, for tests), ``"default"`` (7 mm), ``"fine"`` (2.6 mm,
pad grid 10 x 20, for benchmarks), or a target element size in metres, sets the element size of
everything but the pads and back plates; ``pad_divisions`` sets their (r, theta) grid
(:data:`PAD_DIVISIONS`: coarse (3, 7), default (5, 10), fine and sizes given in metres: from the
element size). Every thin feature keeps at least one element through its thickness and the
friction layer exactly one (1 mm: its elements are flat by design; the other pad and
back-plate elements have aspect ratios below 4).

=========  =========  ====================
mesh       DOFs       contact nodes
=========  =========  ====================
coarse         5,910  64 (2 x 4 x 8)
default       22,596  132 (2 x 6 x 11)
fine         217,821  462 (2 x 11 x 21)
=========  =========  ====================

(contact nodes: 2 faces x (n_r + 1) x (n_theta + 1)). Build and reduction times and peak
memory are measured by ``squeal bench stationary`` (README, "Performance").

The default pad grid is coarser than the 7 mm grid of the rest; against pads on that grid it
stiffens the brake slightly, most in the pad-bending modes above 7 kHz (a few per cent).

Under a line pressure the outboard pad touches the disc mainly along its outer radius (the
fingers, cantilevered from the bridge, tilt: the familiar calliper opening); the inboard pad,
pushed by the piston rim, keeps most of its face in contact (:mod:`squeal.stationary.contact`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sps

from ..checks import nonnegative, positive
from ..errors import ParameterError, nearest
from . import solid
from .model import Contacts, Damping, Nodes, SpringTerm, StationaryModel, spring
from . import reduction

__all__ = [
    "BrakeGeometry",
    "BrakeMesh",
    "ReferenceBrake",
    "COMPONENTS",
    "MESH_SIZES",
    "PAD_DIVISIONS",
    "InterfacePatch",
    "low_rank_factor",
    "spring_factor",
    "DEFAULT_SPRINGS",
    "TABLE_III_SPRINGS",
    "build_reference_brake",
    "reference_brake",
    "brake_mesh",
]

#: Component names, in the order of their integer codes in :class:`BrakeMesh`.
COMPONENTS = (
    "pad_inboard",
    "pad_outboard",
    "backplate_inboard",
    "backplate_outboard",
    "piston",
    "calliper",
    "carrier",
    "pins",
)
_C = {name: i for i, name in enumerate(COMPONENTS)}

#: Target element sizes (m) of the named mesh densities.
MESH_SIZES = {"coarse": 0.015, "default": 0.007, "fine": 0.0026}

#: Elements (n_r, n_theta) across each pad's friction face of the named mesh densities (None:
#: from the element size). The contact nodes are the (n_r + 1)(n_theta + 1) nodes of each face.
PAD_DIVISIONS = {"coarse": (3, 7), "default": (5, 10), "fine": (10, 20)}

#: Default interface-spring values (N/m; the layer factor is dimensionless and set separately).
DEFAULT_SPRINGS = {
    "brake_fluid": 1.0e8,
    "piston_seal_lateral": 5.0e7,
    "piston_backplate_z": 1.0e9,
    "piston_backplate_theta": 1.0e7,
    "fingers_backplate_z": 1.0e9,
    "fingers_backplate_theta": 1.0e7,
    "trailing_abutment_theta": 1.0e8,
    "leading_abutment_theta": 1.0e7,
    "leading_abutment_r": 1.0e7,
    "guide_pin_z": 1.0e7,
    "guide_pin_lateral": 1.0e8,
}

#: The tuned parameters of Table III, in the paper's order.
TABLE_III_SPRINGS = (
    "friction_layer_factor",
    "brake_fluid",
    "piston_backplate_z",
    "piston_backplate_theta",
    "trailing_abutment_theta",
    "leading_abutment_theta",
    "leading_abutment_r",
    "guide_pin_z",
)

_SPRING_DESCRIPTIONS = {
    "brake_fluid": "piston bottom to calliper bore bottom (brake fluid), z",
    "piston_seal_lateral": "piston wall to calliper bore wall (seal), r and theta",
    "piston_backplate_z": "piston rim to inboard back plate, z",
    "piston_backplate_theta": "piston rim to inboard back plate, theta",
    "fingers_backplate_z": "calliper fingers to outboard back plate, z",
    "fingers_backplate_theta": "calliper fingers to outboard back plate, theta",
    "trailing_abutment_theta": "trailing ears (theta = +36 deg) of both back plates to the carrier, theta (per pad)",
    "leading_abutment_theta": "leading ears (theta = -36 deg) of both back plates to the carrier, theta (per pad)",
    "leading_abutment_r": "leading ears (theta = -36 deg) of both back plates to the carrier, r (per pad)",
    "guide_pin_z": "guide pins to carrier bores, z (per pin)",
    "guide_pin_lateral": "guide pins to carrier bores, r and theta (per pin)",
}

_GROUPS = ("inboard_pad", "outboard_pad", "piston", "calliper", "carrier")
_GROUP_OF = {
    "pad_inboard": 0,
    "backplate_inboard": 0,
    "pad_outboard": 1,
    "backplate_outboard": 1,
    "piston": 2,
    "calliper": 3,
    "pins": 3,
    "carrier": 4,
}
# Which component a node shared by two bonded components belongs to (lower wins).
_NODE_PRIORITY = {"pad_inboard": 0, "pad_outboard": 0, "pins": 1, "backplate_inboard": 2, "backplate_outboard": 2,
                  "piston": 3, "calliper": 3, "carrier": 3}

_MM = 1e-3


@dataclass(frozen=True)
class BrakeGeometry:
    """Dimensions of the reference brake (m, degrees). See the module docstring for the layout."""

    disc_inner_radius: float = 0.045
    disc_outer_radius: float = 0.133
    disc_thickness: float = 0.012
    pad_inner_radius: float = 0.085
    pad_outer_radius: float = 0.130
    pad_half_angle: float = 30.0
    friction_thickness: float = 0.010
    layer_thickness: float = 0.001
    backplate_half_angle: float = 36.0
    backplate_thickness: float = 0.005
    piston_radius: float = 0.021
    piston_inner_radius: float = 0.015
    piston_length: float = 0.031
    piston_bottom_thickness: float = 0.006
    piston_window_half_angle: float = 16.0
    housing_inner_radius: float = 0.072
    housing_half_angle: float = 22.0
    housing_gap: float = 0.002
    housing_bottom_thickness: float = 0.008
    bridge_inner_radius: float = 0.137
    bridge_outer_radius: float = 0.149
    finger_thickness: float = 0.008
    pin_radius_position: float = 0.112
    pin_angle: float = 43.0
    pin_radius: float = 0.006
    pin_window_radial_half_width: float = 0.012
    carrier_outer_angle: float = 50.0
    carrier_base_bottom: float = -0.036
    carrier_boss_bottom: float = -0.046
    carrier_foot_outer_radius: float = 0.100
    seal_band: tuple[float, float] = (-0.036, -0.023)

    # ---- derived levels
    @property
    def z_surface(self) -> float:
        return 0.5 * self.disc_thickness

    @property
    def piston_centre_radius(self) -> float:
        return 0.5 * (self.pad_inner_radius + self.pad_outer_radius)

    def levels(self) -> dict:
        zs = self.z_surface
        bp_top = zs + self.friction_thickness + self.backplate_thickness
        rim = -bp_top
        piston_bottom = rim - self.piston_length
        housing_top = rim - self.housing_gap
        housing_bottom = piston_bottom - self.housing_bottom_thickness
        return {
            "zs": zs,
            "layer": zs + self.layer_thickness,
            "pad_top": zs + self.friction_thickness,
            "bp_top": bp_top,
            "finger_top": bp_top + self.finger_thickness,
            "rim": rim,
            "piston_bottom": piston_bottom,
            "cup_bottom": piston_bottom + self.piston_bottom_thickness,
            "housing_top": housing_top,
            "housing_bottom": housing_bottom,
            "lug_top": piston_bottom,
            "pin_top": housing_top,
            "carrier_base_bottom": self.carrier_base_bottom,
            "carrier_boss_bottom": self.carrier_boss_bottom,
        }

    def check(self) -> None:
        L = self.levels()
        if self.disc_outer_radius >= self.bridge_inner_radius:
            raise ParameterError("geometry: the calliper and carrier bridges must clear the disc rim")
        if not (self.disc_inner_radius < self.pad_inner_radius < self.pad_outer_radius <= self.disc_outer_radius):
            raise ParameterError("geometry: the pads must lie on the disc's friction ring")
        if not (self.piston_inner_radius < self.piston_radius < 0.5 * (self.pad_outer_radius - self.pad_inner_radius)):
            raise ParameterError("geometry: the piston must fit radially on the pad")
        if not (self.piston_window_half_angle < self.housing_half_angle < self.pad_half_angle < self.backplate_half_angle
                < self.carrier_outer_angle):
            raise ParameterError("geometry: angles must increase: piston window < housing < pad < back plate < carrier")
        rc = self.piston_centre_radius
        if self.piston_radius >= rc * math.sin(math.radians(self.piston_window_half_angle)) * 0.98:
            raise ParameterError("geometry: the piston does not fit in its angular window")
        pw = self.pin_window_radial_half_width
        if not self.pad_inner_radius < self.pin_radius_position - pw < self.pin_radius_position + pw < self.pad_outer_radius:
            raise ParameterError("geometry: the pin window must lie within the pad's radial range")
        if not (self.backplate_half_angle < self.pin_angle < self.carrier_outer_angle):
            raise ParameterError("geometry: the pins must lie in the carrier arms")
        if not L["housing_bottom"] < L["lug_top"] < self.carrier_boss_bottom:
            raise ParameterError("geometry: the lugs must lie below the carrier bosses")
        if not (self.carrier_boss_bottom < self.carrier_base_bottom < L["pin_top"] < L["rim"]):
            raise ParameterError("geometry: carrier boss < base bottom < pin top < piston rim must hold")


# =============================================================================== 2-D plan mesh
@dataclass
class _Plan:
    xy: np.ndarray  # (n2d, 2)
    quads: np.ndarray  # (nc, 4) CCW
    rc: np.ndarray  # zone centre radius (m)
    tc: np.ndarray  # zone centre angle (deg)
    incl: np.ndarray  # inclusion id or -1
    region: np.ndarray  # 0 inside the first circle, 1 between circles 1 and 2, ...


def _divisions(breaks: np.ndarray, length: np.ndarray, size: float) -> np.ndarray:
    """Node coordinates subdividing each interval of *breaks* into ceil(length / size) parts."""
    out = [breaks[:1]]
    for i in range(len(breaks) - 1):
        n = max(1, int(math.ceil(length[i] / size - 1e-6)))
        out.append(np.linspace(breaks[i], breaks[i + 1], n + 1)[1:])
    return np.concatenate(out)


def _uniq(values) -> np.ndarray:
    v = np.unique(np.round(np.asarray(values, dtype=float), 12))
    return v


def _plan(g: BrakeGeometry, size: float) -> tuple[_Plan, dict]:
    rp = g.piston_centre_radius
    pw = g.pin_window_radial_half_width
    rb = _uniq([g.housing_inner_radius, g.pad_inner_radius, g.pin_radius_position - pw, g.pin_radius_position + pw,
                g.pad_outer_radius, g.bridge_inner_radius, g.bridge_outer_radius])
    angles = [g.carrier_outer_angle, g.backplate_half_angle, g.pad_half_angle, g.housing_half_angle,
              g.piston_window_half_angle]
    tb = _uniq([s * a for a in angles for s in (-1, 1)])
    r_nodes = _divisions(rb, np.diff(rb), size)
    t_nodes = _divisions(tb, np.radians(np.diff(tb)) * 0.5 * (g.pad_inner_radius + g.pad_outer_radius), size)
    nr, nt = r_nodes.size, t_nodes.size
    R, T = np.meshgrid(r_nodes, np.radians(t_nodes), indexing="ij")  # (nr, nt)
    xy_t = np.stack([R * np.cos(T), R * np.sin(T)], axis=-1)  # (nr, nt, 2)
    tid = np.arange(nr * nt).reshape(nr, nt)  # tensor node ids: ir * nt + it
    xy = [xy_t.reshape(-1, 2)]
    n_next = nr * nt

    def idx(arr, v):
        i = int(np.argmin(np.abs(arr - v)))
        if abs(arr[i] - v) > 1e-9:
            raise ParameterError(f"mesh: break {v} not on the grid")
        return i

    # inclusions: (r range, theta range, centre, radii of the circles)
    incls = [
        ((g.pad_inner_radius, g.pad_outer_radius), (-g.piston_window_half_angle, g.piston_window_half_angle),
         (rp, 0.0), (g.piston_inner_radius, g.piston_radius)),
        ((g.pin_radius_position - pw, g.pin_radius_position + pw), (g.backplate_half_angle, g.carrier_outer_angle),
         (g.pin_radius_position, g.pin_angle), (g.pin_radius,)),
        ((g.pin_radius_position - pw, g.pin_radius_position + pw), (-g.carrier_outer_angle, -g.backplate_half_angle),
         (g.pin_radius_position, -g.pin_angle), (g.pin_radius,)),
    ]
    covered = np.zeros((nr - 1, nt - 1), dtype=bool)
    quads, rc, tc, inc, reg = [], [], [], [], []
    for k, ((r0, r1), (t0, t1), (cr, ct), radii) in enumerate(incls):
        i0, i1, j0, j1 = idx(r_nodes, r0), idx(r_nodes, r1), idx(t_nodes, t0), idx(t_nodes, t1)
        covered[i0:i1, j0:j1] = True
        c = np.array([cr * math.cos(math.radians(ct)), cr * math.sin(math.radians(ct))])
        # perimeter, counter-clockwise in (r, theta)
        per = ([(i, j0) for i in range(i0, i1)] + [(i1, j) for j in range(j0, j1)]
               + [(i, j1) for i in range(i1, i0, -1)] + [(i0, j) for j in range(j1, j0, -1)])
        per_ids = np.array([tid[i, j] for i, j in per])
        P = xy_t[tuple(np.array(per).T)]  # (np, 2)
        d = P - c
        dist = np.linalg.norm(d, axis=1)
        if np.any(dist <= radii[-1] * 1.02):
            raise ParameterError("mesh: a circle does not fit in its window")
        s = 0.7 * radii[0] / dist.max()
        # core: the window's tensor nodes scaled towards c
        core_xy = c + s * (xy_t[i0:i1 + 1, j0:j1 + 1] - c)  # (ni+1, nj+1, 2)
        ni, nj = i1 - i0, j1 - j0
        core_ids = n_next + np.arange((ni + 1) * (nj + 1)).reshape(ni + 1, nj + 1)
        n_next += core_ids.size
        xy.append(core_xy.reshape(-1, 2))
        for a in range(ni):
            for b in range(nj):
                quads.append([core_ids[a, b], core_ids[a + 1, b], core_ids[a + 1, b + 1], core_ids[a, b + 1]])
                rc.append(0.5 * (r0 + r1)); tc.append(0.5 * (t0 + t1)); inc.append(k); reg.append(0)
        core_per = np.array([core_ids[i - i0, j - j0] for i, j in per])
        # contours along the rays: core boundary, circles, perimeter
        u = d / dist[:, None]
        contours = [c + s * d] + [c + rho * u for rho in radii] + [P]
        ring = [core_per]
        ring_region = []
        for q in range(len(contours) - 1):
            A, B = contours[q], contours[q + 1]
            gap = np.linalg.norm(B - A, axis=1).mean()
            m = max(1, int(math.ceil(gap / size - 1e-6)))
            for l in range(1, m + 1):
                if l == m and q == len(contours) - 2:
                    ring.append(per_ids)
                else:
                    pts = A + (B - A) * (l / m)
                    ids = n_next + np.arange(len(pts))
                    n_next += len(pts)
                    xy.append(pts)
                    ring.append(ids)
                ring_region.append(q)
        npr = len(per_ids)
        for l in range(len(ring) - 1):
            a, b = ring[l], ring[l + 1]
            for p in range(npr):
                p1 = (p + 1) % npr
                quads.append([a[p], a[p1], b[p1], b[p]])
                rc.append(0.5 * (r0 + r1)); tc.append(0.5 * (t0 + t1)); inc.append(k); reg.append(ring_region[l])
    for i in range(nr - 1):
        for j in range(nt - 1):
            if not covered[i, j]:
                quads.append([tid[i, j], tid[i + 1, j], tid[i + 1, j + 1], tid[i, j + 1]])
                rc.append(0.5 * (r_nodes[i] + r_nodes[i + 1])); tc.append(0.5 * (t_nodes[j] + t_nodes[j + 1]))
                inc.append(-1); reg.append(-1)
    xy = np.concatenate(xy)
    quads = np.array(quads, dtype=np.int64)
    # counter-clockwise orientation in the x-y plane
    p = xy[quads]
    area2 = ((p[:, 2, 0] - p[:, 0, 0]) * (p[:, 3, 1] - p[:, 1, 1]) - (p[:, 3, 0] - p[:, 1, 0]) * (p[:, 2, 1] - p[:, 0, 1]))
    flip = area2 < 0
    quads[flip] = quads[flip][:, ::-1]
    plan = _Plan(xy, quads, np.array(rc), np.array(tc), np.array(inc), np.array(reg))
    return plan, {"r_nodes": r_nodes, "t_nodes": t_nodes}


def _pad_plan(g: BrakeGeometry, divisions: tuple[int, int]):
    """The (r, theta) tensor grid of the pads and back plates: ``n_r`` x ``n_theta`` elements on the
    friction face (r pad_inner..pad_outer, theta -pad_half..pad_half) plus the back-plate ears
    at the same angular spacing. Returns (xy (n2d, 2), quads (nq, 4), rc, tc (deg), r_nodes,
    t_nodes (deg)); node ``ir * nt + it`` sits at (r_nodes[ir], t_nodes[it])."""
    n_r, n_t = divisions
    r_nodes = np.linspace(g.pad_inner_radius, g.pad_outer_radius, n_r + 1)
    dt = 2.0 * g.pad_half_angle / n_t
    n_e = max(1, math.ceil((g.backplate_half_angle - g.pad_half_angle) / dt - 1e-6))
    ear = np.linspace(g.pad_half_angle, g.backplate_half_angle, n_e + 1)
    t_nodes = np.concatenate([-ear[::-1], np.linspace(-g.pad_half_angle, g.pad_half_angle, n_t + 1)[1:-1], ear])
    nr, nt = r_nodes.size, t_nodes.size
    R, T = np.meshgrid(r_nodes, np.radians(t_nodes), indexing="ij")
    xy = np.column_stack([(R * np.cos(T)).ravel(), (R * np.sin(T)).ravel()])
    tid = np.arange(nr * nt).reshape(nr, nt)
    quads = np.stack([tid[:-1, :-1], tid[1:, :-1], tid[1:, 1:], tid[:-1, 1:]], axis=-1).reshape(-1, 4)  # CCW
    rc = np.repeat(0.5 * (r_nodes[:-1] + r_nodes[1:]), nt - 1)
    tc = np.tile(0.5 * (t_nodes[:-1] + t_nodes[1:]), nr - 1)
    return xy, quads, rc, tc, r_nodes, t_nodes


def _pad_divisions(mesh, size: float, g: BrakeGeometry, pad_divisions) -> tuple[int, int]:
    """The pad-face divisions (n_r, n_theta): given, the preset's, or from the element size."""
    if pad_divisions is None:
        if isinstance(mesh, str) and PAD_DIVISIONS.get(mesh) is not None:
            return PAD_DIVISIONS[mesh]
        rm = 0.5 * (g.pad_inner_radius + g.pad_outer_radius)
        return (max(1, math.ceil((g.pad_outer_radius - g.pad_inner_radius) / size - 1e-6)),
                max(2, math.ceil(math.radians(2 * g.pad_half_angle) * rm / size - 1e-6)))
    try:
        n_r, n_t = (int(v) for v in pad_divisions)
        ok = not isinstance(pad_divisions, str) and all(float(v) == int(v) for v in pad_divisions)
    except (TypeError, ValueError):
        ok = False
    if not ok or not (1 <= n_r <= 200 and 2 <= n_t <= 400):
        raise ParameterError("pad_divisions must be two integers (n_r, n_theta), 1 <= n_r <= 200 and "
                             f"2 <= n_theta <= 400, but found {pad_divisions!r}")
    return n_r, n_t


# =============================================================================== interface patches
_GQ = 1.0 / math.sqrt(3.0)
_FACE_GAUSS = np.array([[-_GQ, -_GQ], [_GQ, -_GQ], [_GQ, _GQ], [-_GQ, _GQ]])
_FACE_CORNERS = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)


def _face_quadrature(xyz: np.ndarray, quads: np.ndarray):
    """2x2 Gauss rule on bilinear quadrilaterals: points (nq, 3), weights dA (nq,), the corner nodes
    (nq, 4) and their shape-function values (nq, 4) at each point (nq = 4 per quad)."""
    f = 1.0 + _FACE_GAUSS[:, None, :] * _FACE_CORNERS[None, :, :]
    N = 0.25 * f.prod(axis=2)  # (4, 4): point, corner
    dN = np.stack([0.25 * _FACE_CORNERS[:, 0] * f[..., 1], 0.25 * _FACE_CORNERS[:, 1] * f[..., 0]], axis=2)
    P = xyz[quads]  # (nf, 4, 3)
    pts = np.einsum("ga,fai->fgi", N, P).reshape(-1, 3)
    t = np.einsum("gak,fai->fgki", dN, P)  # (nf, g, 2, 3)
    dA = np.linalg.norm(np.cross(t[:, :, 0], t[:, :, 1]), axis=2).ravel()
    nodes = np.repeat(quads, 4, axis=0)
    shape = np.tile(N, (quads.shape[0], 1))
    return pts, dA, nodes, shape


@dataclass(frozen=True)
class InterfacePatch:
    """One face pair of an interface, as the moments the averaged springs are built from.

    Face a (a set of element faces of one solid) and face b (the facing surface of the other
    solid) cover the same region. For node i of a face, ``moments_*[i] = integral of
    N_i(x) (1, rho/L, s/L, zeta/L) dA / area``: the consistent nodal area fractions (column 0,
    summing to 1 over the face) and first moments about the area centroid of face a, in the
    patch frame (rho along e_r, s along e_theta at the centroid angle, zeta along z; L the rms
    radius of face a). Face b is integrated either over its own element faces (same region) or,
    when the two meshes do not match, at the quadrature points of face a with face b's shape
    functions (a mortar projection; the points are placed on face b by face a's own interpolation
    of r and theta, so that a rotation about the disc axis moves both faces alike).
    ``second_moments`` are ``integral of mu nu dA / area`` over face a for mu, nu in
    (1, rho/L, s/L, zeta/L). ``fraction`` is this patch's share of the interface's total stiffness
    (1, or its area share when an interface is split into sub-patches). ``faces_a``: the element
    faces (nf, 4) of face a; ``centre`` (xyz), ``frame_theta`` (rad), ``length`` L and ``area``
    of face a.
    """

    nodes_a: np.ndarray
    moments_a: np.ndarray
    nodes_b: np.ndarray
    moments_b: np.ndarray
    second_moments: np.ndarray
    fraction: float
    centre: np.ndarray
    frame_theta: float
    length: float
    area: float
    faces_a: np.ndarray

    @property
    def weights_a(self) -> np.ndarray:
        """Area weights of face a (sum 1)."""
        return self.moments_a[:, 0]

    @property
    def weights_b(self) -> np.ndarray:
        """Area weights of face b (sum 1)."""
        return self.moments_b[:, 0]


def _side_moments(nodes_q, shape_q, w, loc, length):
    mono = np.column_stack([np.ones(len(w)), loc / length])  # (nq, 4)
    vals = (w[:, None, None] * shape_q[:, :, None] * mono[:, None, :]) / w.sum()  # (nq, 4 corners, 4)
    uniq, inv = np.unique(nodes_q.ravel(), return_inverse=True)
    mom = np.zeros((uniq.size, 4))
    np.add.at(mom, inv.ravel(), vals.reshape(-1, 4))
    return uniq, mom


def _local(pts, centre, theta):
    er = np.array([math.cos(theta), math.sin(theta), 0.0])
    et = np.array([-math.sin(theta), math.cos(theta), 0.0])
    d = pts - centre
    return np.column_stack([d @ er, d @ et, d[:, 2]])


def _make_patch(xyz, quads_a, side_b, fraction=1.0) -> InterfacePatch:
    """Moments of face a (``quads_a``) and face b: ``side_b`` is either the quads of face b (their own
    quadrature) or a callable ``(r, theta) of face a's points -> (nodes (nq, 4), shape values
    (nq, 4))`` of face b there (mortar)."""
    pts, w, nq, sq = _face_quadrature(xyz, quads_a)
    area = float(w.sum())
    centre = (w[:, None] * pts).sum(axis=0) / area
    theta = math.atan2(centre[1], centre[0])
    loc = _local(pts, centre, theta)
    length = math.sqrt(float((w[:, None] * loc ** 2).sum()) / area)
    na, ma = _side_moments(nq, sq, w, loc, length)
    mono = np.column_stack([np.ones(len(w)), loc / length])
    S = (mono * w[:, None]).T @ mono / area
    if callable(side_b):
        # face b's shape functions where face a's own interpolation of (r, theta) puts its points:
        # then a field linear in (r, theta) (a rotation about the disc axis, an axial
        # translation) moves both faces' coordinates alike, although face a is straight-sided in x-y
        P = xyz[nq]
        r_q = np.einsum("qa,qa->q", sq, np.hypot(P[..., 0], P[..., 1]))
        t_q = np.einsum("qa,qa->q", sq, np.arctan2(P[..., 1], P[..., 0]))
        nb_q, sb_q = side_b(r_q, t_q)
        nb, mb = _side_moments(nb_q, sb_q, w, loc, length)
    else:
        pb, wb, nb_q, sb_q = _face_quadrature(xyz, np.asarray(side_b))
        nb, mb = _side_moments(nb_q, sb_q, wb, _local(pb, centre, theta), length)
    return InterfacePatch(na, ma, nb, mb, 0.5 * (S + S.T), float(fraction), centre, theta, length, area,
                          np.asarray(quads_a))


#: The six rigid-body fields in a patch frame: for each, direction (0 r, 1 theta, 2 z) -> its
#: coefficients on the monomials (1, rho/L, s/L, zeta/L). T* translations, R* rotations about
#: the patch axes (R_r: u = e_r x x, ...).
_RIGID_FIELDS = {
    "Tr": {0: (1, 0, 0, 0)},
    "Tt": {1: (1, 0, 0, 0)},
    "Tz": {2: (1, 0, 0, 0)},
    "Rr": {1: (0, 0, 0, -1), 2: (0, 0, 1, 0)},
    "Rt": {0: (0, 0, 0, 1), 2: (0, -1, 0, 0)},
    "Rz": {0: (0, 0, -1, 0), 1: (0, 1, 0, 0)},
}
_RIGID = tuple(_RIGID_FIELDS)


def _patch_columns(patch: InterfacePatch, directions, fields, n_full: int, tol: float = 1e-9) -> sps.csc_matrix:
    """The columns g_k (n_full x rank) of one patch's averaged spring, ``K_patch = sum_k g_k g_k^T``.

    The relative displacement field (face a minus face b) restricted to *directions* is projected
    (area-weighted L2) onto the span of the rigid *fields* restricted to those directions; g_k are the
    orthonormal coordinates of that projection on face a minus those on face b, times
    sqrt(fraction). For a rigid relative motion the energy is exactly that of uniformly
    distributed springs of the same total stiffness.
    """
    C = np.zeros((len(fields), 3, 4))
    for m, name in enumerate(fields):
        for d, coef in _RIGID_FIELDS[name].items():
            if d in directions:
                C[m, d] = coef
    gram = np.einsum("mdi,ij,ndj->mn", C, patch.second_moments, C)
    lam, V = np.linalg.eigh(gram)
    keep = lam > tol * max(lam.max(), 1e-300)
    B = V[:, keep] / np.sqrt(lam[keep])
    Ck = np.einsum("mk,mdi->kdi", B, C)  # orthonormal fields: (rank, 3, 4)
    rows, cols, vals = [], [], []
    scale = math.sqrt(patch.fraction)
    for nodes, mom, sign in ((patch.nodes_a, patch.moments_a, 1.0), (patch.nodes_b, patch.moments_b, -1.0)):
        v = np.einsum("ni,kdi->kdn", mom, Ck)
        for k in range(Ck.shape[0]):
            for d in directions:
                rows.append(3 * nodes + d)
                cols.append(np.full(nodes.size, k))
                vals.append(sign * scale * v[k, d])
    rows, cols, vals = (np.concatenate(x) for x in (rows, cols, vals))
    return sps.csc_matrix((vals, (rows, cols)), shape=(n_full, Ck.shape[0]))


def low_rank_factor(matrix, tol: float = 1e-10, max_block: int = 8000):
    """``(G, w)`` with ``matrix ~= G diag(w) G^T`` for a positive semi-definite spring matrix: G sparse
    (n x r) with orthonormal columns, w > 0. The factor of :mod:`squeal.stationary.reduction`
    (dense ``eigh`` per connected block of the nonzero rows), with blocks up to *max_block* rows.
    """
    return reduction.low_rank_factor(matrix, tol=tol, max_support=max_block)


def spring_factor(spring: SpringTerm, tol: float = 1e-10):
    """``(G, w)`` with ``spring.matrix ~= G diag(w) G^T`` (:func:`low_rank_factor` of its matrix)."""
    return low_rank_factor(spring.matrix, tol)


# =============================================================================== the 3-D mesh
@dataclass(frozen=True)
class BrakeMesh:
    """The hexahedral mesh of the reference brake (all nodes, before eliminating the fixed ones).

    Attributes
    ----------
    xyz : (N, 3) Cartesian node coordinates (m); ``cyl`` (N, 3): r, theta, z.
    elements : (ne, 8) node indices (local order of :mod:`solid`).
    element_component : (ne,) codes into :data:`COMPONENTS`.
    node_component : (N,) codes into :data:`COMPONENTS`.
    layer_elements : indices of the friction-layer elements (pads, next to the disc).
    layer_faces : (n_layer, 4) their nodes on the disc surface.
    contact_nodes, contact_side, contact_pad : the friction-surface nodes (side +1 outboard).
    contact_areas : consistent nodal areas of the contact nodes (m^2).
    fixed_nodes : the carrier feet nodes bolted to the knuckle.
    interfaces : name -> list of :class:`InterfacePatch` (face a, face b, their area and first-moment
        weights, the patch's share of the interface stiffness).
    z_levels : the z coordinates of the node layers.
    pad_divisions : (n_r, n_theta) elements across each pad's friction face.
    """

    xyz: np.ndarray
    cyl: np.ndarray
    elements: np.ndarray
    element_component: np.ndarray
    node_component: np.ndarray
    layer_elements: np.ndarray
    layer_faces: np.ndarray
    contact_nodes: np.ndarray
    contact_side: np.ndarray
    contact_pad: tuple
    contact_areas: np.ndarray
    fixed_nodes: np.ndarray
    interfaces: dict
    geometry: BrakeGeometry
    element_size: float
    z_levels: np.ndarray
    pad_divisions: tuple = (0, 0)

    @property
    def n_nodes(self) -> int:
        return self.xyz.shape[0]

    @property
    def n_elements(self) -> int:
        return self.elements.shape[0]

    def component_elements(self, name: str) -> np.ndarray:
        return np.nonzero(self.element_component == _C[name])[0]


def _element_size(mesh) -> float:
    if isinstance(mesh, str):
        if mesh not in MESH_SIZES:
            raise ParameterError(f"mesh '{mesh}' is not one of {list(MESH_SIZES)}{nearest(mesh, MESH_SIZES)} "
                                 "(or give an element size in m)")
        return MESH_SIZES[mesh]
    size = positive("mesh element size", mesh)
    if not 5e-4 <= size <= 0.05:
        raise ParameterError(f"mesh element size must lie in [0.5 mm, 50 mm] but found {size} m")
    return size


def brake_mesh(mesh="default", geometry: BrakeGeometry | None = None, pad_divisions=None) -> BrakeMesh:
    """Generate the hexahedral mesh of the reference brake (see the module docstring).

    *pad_divisions* ``(n_r, n_theta)``: elements across each pad's friction face (radially and over
    its angle); default :data:`PAD_DIVISIONS` of the preset, or from the element size.
    """
    g = geometry or BrakeGeometry()
    g.check()
    size = _element_size(mesh)
    divisions = _pad_divisions(mesh, size, g, pad_divisions)
    plan, _ = _plan(g, size)
    # the pads and back plates have their own (r, theta) grid, appended to the plan
    pxy, pquads, prc, ptc, pr_nodes, pt_nodes = _pad_plan(g, divisions)
    n_main2d, n_mainq = plan.xy.shape[0], plan.quads.shape[0]
    plan = _Plan(np.concatenate([plan.xy, pxy]), np.concatenate([plan.quads, pquads + n_main2d]),
                 np.concatenate([plan.rc, prc]), np.concatenate([plan.tc, ptc]),
                 np.concatenate([plan.incl, np.full(len(prc), -1)]), np.concatenate([plan.region, np.full(len(prc), -1)]))
    on_pad_plan = np.arange(plan.quads.shape[0])[:, None] >= n_mainq
    L = g.levels()
    zb = _uniq([v for k, v in L.items()] + [-L["zs"], -L["layer"], -L["pad_top"], -L["bp_top"],
                                               g.seal_band[0], g.seal_band[1]])
    zb = zb[(zb >= L["housing_bottom"] - 1e-12) & (zb <= L["finger_top"] + 1e-12)]
    lengths = np.diff(zb)
    mid = 0.5 * (zb[:-1] + zb[1:])
    lengths[np.abs(np.abs(mid) - 0.5 * (L["zs"] + L["layer"])) < 1e-9] = 0.0  # one element through the layer
    z_nodes = _divisions(zb, lengths, size)
    nzn = z_nodes.size
    zc = 0.5 * (z_nodes[:-1] + z_nodes[1:])  # interval centres

    # ---------------------------------------------------------------- component membership
    rc, tc, inc, reg = plan.rc[:, None], plan.tc[:, None], plan.incl[:, None], plan.region[:, None]
    at = np.abs(tc)
    z = zc[None, :]
    eps = 1e-9

    def within(v, a, b):
        return (v > a + eps) & (v < b - eps)

    r_pad = within(rc, g.pad_inner_radius, g.pad_outer_radius)
    zs, lay, ptop, bpt = L["zs"], L["layer"], L["pad_top"], L["bp_top"]
    comp = np.full((plan.quads.shape[0], zc.size), -1, dtype=int)

    def put(name, mask):
        mask = np.broadcast_to(mask, comp.shape)
        mask = mask & (on_pad_plan if name.startswith(("pad_", "backplate_")) else ~on_pad_plan)
        clash = mask & (comp >= 0)
        if np.any(clash):
            other = COMPONENTS[comp[clash][0]]
            raise ParameterError(f"mesh: components '{name}' and '{other}' overlap")
        comp[mask] = _C[name]

    pad_plan = r_pad & (at < g.pad_half_angle - eps)
    bp_plan = r_pad & (at < g.backplate_half_angle - eps)
    put("pad_outboard", pad_plan & within(z, zs, ptop))
    put("pad_inboard", pad_plan & within(z, -ptop, -zs))
    put("backplate_outboard", bp_plan & within(z, ptop, bpt))
    put("backplate_inboard", bp_plan & within(z, -bpt, -ptop))
    piston_incl = inc == 0
    put("piston", piston_incl & (((reg <= 1) & within(z, L["piston_bottom"], L["cup_bottom"]))
                                 | ((reg == 1) & within(z, L["cup_bottom"], L["rim"]))))
    housing_plan = within(rc, g.housing_inner_radius, g.bridge_outer_radius) & (at < g.housing_half_angle - eps)
    bore = piston_incl & (reg <= 1)
    housing = housing_plan & ((~bore & within(z, L["housing_bottom"], L["housing_top"]))
                              | (bore & within(z, L["housing_bottom"], L["piston_bottom"])))
    bridge = within(rc, g.bridge_inner_radius, g.bridge_outer_radius) & (at < g.housing_half_angle - eps) \
        & within(z, L["housing_top"], L["finger_top"])
    fingers = within(rc, g.pad_inner_radius, g.bridge_inner_radius) \
        & within(at, g.piston_window_half_angle, g.housing_half_angle) \
        & within(z, bpt, L["finger_top"])
    pin_incl = inc >= 1
    pin_win_r = within(rc, g.pin_radius_position - g.pin_window_radial_half_width,
                       g.pin_radius_position + g.pin_window_radial_half_width)
    lugs = pin_win_r & within(at, g.housing_half_angle, g.carrier_outer_angle) & ~(pin_incl & (reg == 0)) \
        & within(z, L["housing_bottom"], L["lug_top"])
    put("calliper", housing | bridge | fingers | lugs)
    put("pins", pin_incl & (reg == 0) & within(z, L["housing_bottom"], L["pin_top"]))
    arm = within(at, g.backplate_half_angle, g.carrier_outer_angle)
    base = arm & within(rc, g.housing_inner_radius, g.bridge_outer_radius) & within(z, g.carrier_base_bottom, -ptop) \
        & ~(pin_incl & (reg == 0) & (z < L["pin_top"]))
    boss = arm & pin_incl & (reg >= 1) & within(z, g.carrier_boss_bottom, g.carrier_base_bottom)
    cbridge = arm & within(rc, g.bridge_inner_radius, g.bridge_outer_radius) & within(z, -ptop, ptop)
    cabut = arm & within(rc, g.pad_inner_radius, g.bridge_outer_radius) & within(z, ptop, L["finger_top"])
    put("carrier", base | boss | cbridge | cabut)

    # ---------------------------------------------------------------- hexahedra and nodes
    ci, zi = np.nonzero(comp >= 0)
    ecomp = comp[ci, zi]
    q = plan.quads[ci]
    keys = np.concatenate([q * nzn + zi[:, None], q * nzn + zi[:, None] + 1], axis=1)  # (ne, 8)
    egroup = np.array([_GROUP_OF[c] for c in COMPONENTS])[ecomp]
    elements = np.empty_like(keys)
    node_key, node_group = [], []
    offset = 0
    for grp in range(len(_GROUPS)):
        sel = egroup == grp
        uk, inv = np.unique(keys[sel], return_inverse=True)
        elements[sel] = offset + inv.reshape(-1, 8)
        node_key.append(uk)
        node_group.append(np.full(uk.size, grp))
        offset += uk.size
    node_key = np.concatenate(node_key)
    node_group = np.concatenate(node_group)
    n2d, kz = node_key // nzn, node_key % nzn
    xyz = np.column_stack([plan.xy[n2d], z_nodes[kz]])
    N = xyz.shape[0]
    cyl = np.column_stack([np.hypot(xyz[:, 0], xyz[:, 1]), np.arctan2(xyz[:, 1], xyz[:, 0]), xyz[:, 2]])
    # node components by priority
    prio = np.array([_NODE_PRIORITY[c] for c in COMPONENTS])
    node_component = np.full(N, -1)
    for level in sorted(set(prio.tolist()), reverse=True):  # lower priority values overwrite
        sel = prio[ecomp] == level
        node_component[elements[sel].ravel()] = np.repeat(ecomp[sel], 8)
    # lookup of the node of a group at a key
    lookup = np.full((len(_GROUPS), plan.xy.shape[0] * nzn), -1, dtype=np.int64)
    lookup[node_group, node_key] = np.arange(N)

    # ---------------------------------------------------------------- friction surfaces
    layer_mask = np.isin(ecomp, [_C["pad_outboard"], _C["pad_inboard"]]) & (np.abs(zc[zi]) < lay)
    layer_elements = np.nonzero(layer_mask)[0]
    out = zc[zi[layer_elements]] > 0
    # face on the disc: bottom face (local 0..3) for the outboard pad, top face (4..7) below the disc
    layer_faces = np.where(out[:, None], elements[layer_elements][:, [0, 3, 2, 1]], elements[layer_elements][:, 4:])
    contact_nodes = np.unique(layer_faces)
    areas_all = solid.face_nodal_areas(xyz, layer_faces, N)
    contact_side = np.where(xyz[contact_nodes, 2] > 0, 1, -1)
    contact_pad = tuple("pad_outboard" if s > 0 else "pad_inboard" for s in contact_side)
    if not np.allclose(np.abs(xyz[contact_nodes, 2]), zs, atol=1e-12):
        raise ParameterError("mesh: contact nodes off the disc surfaces")

    fixed = np.nonzero((node_group == _GROUPS.index("carrier")) & (np.abs(xyz[:, 2] - g.carrier_base_bottom) < 1e-9)
                       & (cyl[:, 0] <= g.carrier_foot_outer_radius + 1e-9))[0]

    # ---------------------------------------------------------------- interfaces
    faces_by_group = {}
    for grp in range(len(_GROUPS)):
        sel = np.nonzero(egroup == grp)[0]
        f, _ = solid.boundary_faces(elements[sel])
        faces_by_group[grp] = f

    def select(grp, pred):
        f = faces_by_group[_GROUPS.index(grp)]
        P = xyz[f]
        cen = P.mean(axis=1)
        nrm = np.cross(P[:, 2] - P[:, 0], P[:, 3] - P[:, 1])
        nrm /= np.linalg.norm(nrm, axis=1)[:, None]
        ccyl = np.column_stack([np.hypot(cen[:, 0], cen[:, 1]), np.degrees(np.arctan2(cen[:, 1], cen[:, 0])), cen[:, 2]])
        return f, pred(ccyl, nrm)

    def patch(ga, pred, side_b, split=None):
        """Patches on the faces of group *ga* where *pred* holds, facing *side_b*: ``("partner", gb)``
        (coincident nodes of group gb), ``("faces", gb, pred_b)`` (gb's own faces over the same
        region) or ``("grid", group, z)`` (the pad grid of a pad group at height z, by mortar)."""
        if split is not None and side_b[0] == "faces":
            raise ParameterError("mesh: sub-patches need a partner or grid side")
        fa, ok = select(ga, pred)
        if side_b[0] == "partner":
            partner = lookup[_GROUPS.index(side_b[1]), node_key[fa]]  # (nf, 4)
            ok &= np.all(partner >= 0, axis=1)
            partner = partner[ok]
        if not np.any(ok):
            raise ParameterError(f"mesh: empty interface between {ga} and {side_b[1]}")
        fa = fa[ok]
        cen = xyz[fa].mean(axis=1)
        parts = [np.ones(len(fa), dtype=bool)] if split is None else [s_ for s_ in split(cen) if s_.any()]
        areas = [solid.face_nodal_areas(xyz, fa[s_]).sum() for s_ in parts]
        out = []
        for s_, area in zip(parts, areas):
            if side_b[0] == "partner":
                b_ = partner[s_]
            elif side_b[0] == "faces":
                fb, okb = select(side_b[1], side_b[2])
                b_ = fb[okb]
                if not len(b_):
                    raise ParameterError(f"mesh: empty interface face on {side_b[1]}")
            else:
                b_ = grid_side(*side_b[1:])
            out.append(_make_patch(xyz, fa[s_], b_, area / sum(areas)))
        return out

    kz_of = {round(float(v), 12): k for k, v in enumerate(z_nodes)}
    nt_p = pt_nodes.size

    def grid_side(grp, zlev):
        """Mortar side on the pad grid of *grp* at height *zlev*: nodes and bilinear (r, theta) shape
        values at given points."""
        kz = kz_of[round(float(zlev), 12)]

        def locate(r, t):
            t = np.degrees(t)
            tol = 1e-9
            if np.any((r < pr_nodes[0] - tol) | (r > pr_nodes[-1] + tol) | (t < pt_nodes[0] - tol) | (t > pt_nodes[-1] + tol)):
                raise ParameterError("mesh: an interface face lies outside the back plate")
            i = np.clip(np.searchsorted(pr_nodes, r) - 1, 0, pr_nodes.size - 2)
            j = np.clip(np.searchsorted(pt_nodes, t) - 1, 0, nt_p - 2)
            u = (r - pr_nodes[i]) / (pr_nodes[i + 1] - pr_nodes[i])
            v = (t - pt_nodes[j]) / (pt_nodes[j + 1] - pt_nodes[j])
            ids2d = n_main2d + np.stack([i * nt_p + j, (i + 1) * nt_p + j, (i + 1) * nt_p + j + 1, i * nt_p + j + 1], 1)
            nodes = lookup[_GROUPS.index(grp), ids2d * nzn + kz]
            if np.any(nodes < 0):
                raise ParameterError("mesh: an interface face lies outside the back plate")
            shape = np.stack([(1 - u) * (1 - v), u * (1 - v), u * v, (1 - u) * v], axis=1)
            return nodes, shape

        return locate

    horiz = lambda n: np.abs(n[:, 2]) > 0.99  # noqa: E731
    vert = lambda n: np.abs(n[:, 2]) < 0.01  # noqa: E731
    near = lambda v, x: np.abs(v - x) < 1e-7  # noqa: E731
    pb = L["piston_bottom"]

    def finger_halves(c):
        """Each finger (theta > 0, theta < 0) in an inner and an outer half (r)."""
        r = np.hypot(c[:, 0], c[:, 1])
        mid = 0.5 * (g.pad_inner_radius + g.pad_outer_radius)
        return [(c[:, 1] * sd > 0) & ((r >= mid) == outer) for sd in (1, -1) for outer in (False, True)]

    def rim_sectors(c):
        """The piston rim in four quadrants about the piston axis, centred on +-r and +-theta."""
        ang = np.arctan2(c[:, 1], c[:, 0] - g.piston_centre_radius) + np.pi / 4
        k = np.floor((ang % (2 * np.pi)) / (np.pi / 2)).astype(int)
        return [k == i for i in range(4)]

    bpa = g.backplate_half_angle

    def ear(sign):
        return lambda c, n: vert(n) & (np.abs(c[:, 1] - sign * bpa) < 1e-6)

    def abutment(sign, zlo, zhi):
        return lambda c, n: (ear(sign)(c, n) & (c[:, 2] > zlo) & (c[:, 2] < zhi)
                             & (c[:, 0] > g.pad_inner_radius) & (c[:, 0] < g.pad_outer_radius))

    def abutments(sign):
        return (patch("inboard_pad", ear(sign), ("faces", "carrier", abutment(sign, -bpt, -ptop)))
                + patch("outboard_pad", ear(sign), ("faces", "carrier", abutment(sign, ptop, bpt))))

    interfaces = {
        "brake_fluid": patch("piston", lambda c, n: horiz(n) & near(c[:, 2], pb), ("partner", "calliper")),
        "piston_seal": patch("piston", lambda c, n: vert(n) & (c[:, 2] > g.seal_band[0]) & (c[:, 2] < g.seal_band[1]),
                             ("partner", "calliper")),
        "piston_backplate": patch("piston", lambda c, n: horiz(n) & near(c[:, 2], L["rim"]),
                                  ("grid", "inboard_pad", -bpt), split=rim_sectors),
        "fingers_backplate": patch("calliper", lambda c, n: horiz(n) & near(c[:, 2], bpt) & (c[:, 0] < g.pad_outer_radius),
                                   ("grid", "outboard_pad", bpt), split=finger_halves),
        "trailing_abutment": abutments(1),
        "leading_abutment": abutments(-1),
        "guide_pin": [p_ for s in (1, -1)
                      for p_ in patch("calliper", lambda c, n, s=s: vert(n) & (s * c[:, 1] > 0), ("partner", "carrier"))],
    }
    return BrakeMesh(
        xyz=xyz, cyl=cyl, elements=elements, element_component=ecomp, node_component=node_component,
        layer_elements=layer_elements, layer_faces=layer_faces, contact_nodes=contact_nodes,
        contact_side=contact_side, contact_pad=contact_pad, contact_areas=areas_all[contact_nodes],
        fixed_nodes=fixed, interfaces=interfaces, geometry=g, element_size=size, z_levels=z_nodes,
        pad_divisions=tuple(divisions),
    )


# =============================================================================== materials
def _materials(pad_modulus: float, pad_anisotropy: float):
    steel = (solid.isotropic(210e9, 0.3), 7850.0)
    Ez = pad_anisotropy * pad_modulus
    pad = solid.orthotropic(pad_modulus, pad_modulus, Ez, 0.25, 0.15, 0.15, pad_modulus / 2.5, Ez / 2.3, Ez / 2.3)
    layer = solid.orthotropic(1.0e9, 1.0e9, 20.0e9, 0.3, 0.015, 0.015, 1.0e9 / 2.6, 0.4e9, 0.4e9)
    return {
        "calliper": (solid.isotropic(187.63e9, 0.3), 7100.0),
        "carrier": (solid.isotropic(170e9, 0.3), 7564.0),
        "backplate_inboard": steel,
        "backplate_outboard": steel,
        "pins": steel,
        "piston": steel,
        "pad": (pad, 2500.0),
        "layer": (layer, 2500.0),
    }


# =============================================================================== the model
@dataclass(frozen=True)
class ReferenceBrake:
    """The reference brake: its mesh, its stationary model and the options it was built with.

    ``model`` has all DOFs but those of the fixed carrier feet; ``dof_of_node`` maps a mesh node
    and direction (0 r, 1 theta, 2 z) to the model DOF (-1 where fixed). ``spring_factors``: for
    each interface spring, ``(G, w)`` with ``spring.matrix == G diag(w) G^T`` up to rounding, as
    built (G sparse n x rank, its columns the averaged-motion vectors g_k, not orthonormal; w ones);
    :func:`spring_factor` gives an orthonormal factor of any spring matrix.
    """

    model: StationaryModel
    mesh: BrakeMesh
    options: dict
    dof_of_node: np.ndarray = field(repr=False)
    spring_factors: dict = field(default_factory=dict, repr=False)

    @property
    def piston_area(self) -> float:
        """pi R_p^2 (m^2)."""
        return math.pi * self.mesh.geometry.piston_radius ** 2

    def pressure_load(self, line_pressure: float) -> np.ndarray:
        """Nodal forces (N) of the brake-line pressure: ``p pi R_p^2`` on the piston bottom (+z, towards
        the inboard pad) and the same on the bore bottom of the housing (-z), distributed by
        consistent nodal area."""
        p = nonnegative("line pressure", line_pressure)
        patch = self.mesh.interfaces["brake_fluid"][0]
        f = np.zeros(self.model.n)
        F = p * self.piston_area
        np.add.at(f, self.dof_of_node[patch.nodes_a, 2], patch.weights_a * F)
        np.add.at(f, self.dof_of_node[patch.nodes_b, 2], -patch.weights_b * F)
        return f

    def rebuild(self, **changes) -> "ReferenceBrake":
        """Build again with some options changed (e.g. ``layer_element_factors``)."""
        opts = dict(self.options)
        opts.update(changes)
        return build_reference_brake(**opts)


def _spring_factor_columns(patches, directions, fields, n_full) -> sps.csc_matrix:
    return sps.hstack([_patch_columns(p, directions, fields, n_full) for p in patches]).tocsc()


#: The springs: interface, directions (0 r, 1 theta, 2 z) and the fields their patches are tied by.
_SPRING_LAYOUT = {
    "brake_fluid": ("brake_fluid", (2,), _RIGID),
    "piston_seal_lateral": ("piston_seal", (0, 1), _RIGID),
    "piston_backplate_z": ("piston_backplate", (2,), _RIGID),
    "piston_backplate_theta": ("piston_backplate", (1,), _RIGID),
    "fingers_backplate_z": ("fingers_backplate", (2,), _RIGID),
    "fingers_backplate_theta": ("fingers_backplate", (1,), _RIGID),
    "trailing_abutment_theta": ("trailing_abutment", (1,), _RIGID),
    "leading_abutment_theta": ("leading_abutment", (1,), _RIGID),
    "leading_abutment_r": ("leading_abutment", (0,), _RIGID),
    "guide_pin_z": ("guide_pin", (2,), _RIGID),
    "guide_pin_lateral": ("guide_pin", (0, 1), _RIGID),
}


def build_reference_brake(
    mesh="default",
    pad_modulus: float = 8e9,
    friction_layer_factor: float = 1.0,
    springs: Mapping[str, float] | None = None,
    damping: Damping = Damping("modal", 0.001),
    *,
    pad_anisotropy: float = 0.5,
    layer_element_factors=None,
    element: str = "hex8i",
    geometry: BrakeGeometry | None = None,
    pad_divisions=None,
) -> ReferenceBrake:
    """Build the reference brake and return it with its mesh (see :func:`reference_brake`)."""
    options = dict(mesh=mesh, pad_modulus=pad_modulus, friction_layer_factor=friction_layer_factor,
                   springs=dict(springs or {}), damping=damping, pad_anisotropy=pad_anisotropy,
                   layer_element_factors=layer_element_factors, element=element, geometry=geometry,
                   pad_divisions=pad_divisions)
    pad_modulus = positive("pad_modulus", pad_modulus)
    if not 1e8 <= pad_modulus <= 1e12:
        raise ParameterError(f"pad_modulus must be a Young's modulus in Pa (e.g. 8e9) but found {pad_modulus}")
    factor = nonnegative("friction_layer_factor", friction_layer_factor)
    pad_anisotropy = positive("pad_anisotropy", pad_anisotropy)
    values = dict(DEFAULT_SPRINGS)
    for name, v in (springs or {}).items():
        if name in ("friction_layer_factor", "pad_modulus"):
            raise ParameterError(f"give {name} as {name}=..., not in springs")
        if name not in DEFAULT_SPRINGS:
            raise ParameterError(f"unknown spring '{name}'{nearest(name, DEFAULT_SPRINGS)}; valid: {list(DEFAULT_SPRINGS)}")
        values[name] = nonnegative(f"spring '{name}'", v)
    if not isinstance(damping, Damping):
        raise ParameterError(f"damping must be a Damping but found {type(damping).__name__}")

    m = brake_mesh(mesh, geometry, pad_divisions)
    ne, N = m.n_elements, m.n_nodes
    lf = np.ones(m.layer_elements.size)
    if layer_element_factors is not None:
        lf = np.asarray(layer_element_factors, dtype=float)
        if lf.shape != (m.layer_elements.size,):
            raise ParameterError(f"layer_element_factors: expected ({m.layer_elements.size},) but found {lf.shape}")
        if not np.all(np.isfinite(lf)) or np.any(lf < 0):
            raise ParameterError("layer_element_factors must be finite and >= 0")

    mats = _materials(pad_modulus, pad_anisotropy)
    X = m.xyz[m.elements]
    centre_theta = np.arctan2(X[:, :, 1].mean(1), X[:, :, 0].mean(1))
    D = np.empty((ne, 6, 6))
    rho = np.empty(ne)
    is_pad = np.isin(m.element_component, [_C["pad_inboard"], _C["pad_outboard"]])
    is_layer = np.zeros(ne, dtype=bool)
    is_layer[m.layer_elements] = True
    for name in COMPONENTS:
        sel = m.element_component == _C[name]
        if name.startswith("pad_"):
            continue
        D[sel], rho[sel] = mats[name]
    axes = solid.cylindrical_axes(centre_theta)
    for key, sel in (("pad", is_pad & ~is_layer), ("layer", is_layer)):
        Dm, r = mats[key]
        D[sel] = solid.rotate_constitutive(Dm, axes[sel])
        rho[sel] = r
    Ke, Me = solid.element_matrices(X, D, rho, element)
    Ke[m.layer_elements] *= lf[:, None, None]
    theta_nodes = m.cyl[m.elements, 1]
    Ke = solid.rotate_to_cylindrical(Ke, theta_nodes)
    Me = solid.rotate_to_cylindrical(Me, theta_nodes)
    bulk = is_pad & ~is_layer  # friction-material elements: stiffness linear in pad_modulus
    rest = ~is_layer & ~bulk
    K_rest = solid.assemble(m.elements[rest], Ke[rest], N)
    K_layer = solid.assemble(m.elements[is_layer], Ke[is_layer], N)
    K_pad = solid.assemble(m.elements[bulk], Ke[bulk] / pad_modulus, N)
    M = solid.assemble(m.elements, Me, N)

    # DOF map: eliminate the fixed carrier feet
    free_node = np.ones(N, dtype=bool)
    free_node[m.fixed_nodes] = False
    free = np.repeat(free_node, 3)
    dof_of_node = np.full(3 * N, -1, dtype=np.int64)
    dof_of_node[free] = np.arange(free.sum())
    dof_of_node = dof_of_node.reshape(N, 3)

    n_full = 3 * N

    def restrict(A):
        A = A.tocsr()
        A = A[free][:, free].tocsr()
        return (0.5 * (A + A.T)).tocsr()  # exactly symmetric (the rotations leave rounding asymmetry)

    spring_terms = [spring("friction_layer_factor", factor, restrict(K_layer), unit="1",
                           description="friction-layer elements at unit modulus factor (Table III, first row)"),
                    spring("pad_modulus", pad_modulus, restrict(K_pad), unit="Pa",
                           description="friction-material elements per pascal of in-plane modulus (E_z/E fixed)")]
    factors = {}
    for name, (iface, dirs, fields) in _SPRING_LAYOUT.items():
        G = _spring_factor_columns(m.interfaces[iface], dirs, fields, n_full)
        factors[name] = G[free].tocsc()
        spring_terms.append(spring(name, values[name], restrict(G @ G.T), unit="N/m",
                                   description=_SPRING_DESCRIPTIONS[name]))

    node_ids = np.nonzero(free_node)[0]
    nodes = Nodes(node_ids, m.cyl[node_ids, 0], m.cyl[node_ids, 1], m.cyl[node_ids, 2])
    dof_node = np.repeat(node_ids, 3)
    dof_direction = ("r", "theta", "z") * node_ids.size
    dof_component = tuple(COMPONENTS[c] for c in np.repeat(m.node_component[node_ids], 3))
    contacts = Contacts(m.contact_nodes, m.contact_side, m.contact_pad)
    size_name = mesh if isinstance(mesh, str) else f"{1e3 * float(mesh):g}mm"
    model = StationaryModel(
        mass=restrict(M), stiffness=restrict(K_rest), parameters=tuple(spring_terms), damping=damping,
        nodes=nodes, dof_node=dof_node, dof_direction=dof_direction, contacts=contacts,
        dof_component=dof_component, name=f"reference_brake({size_name})",
    )
    return ReferenceBrake(model=model, mesh=m, options=options, dof_of_node=dof_of_node,
                          spring_factors={k: (G, np.ones(G.shape[1])) for k, G in factors.items()})


def reference_brake(
    mesh="default",
    pad_modulus: float = 8e9,
    friction_layer_factor: float = 1.0,
    springs: Mapping[str, float] | None = None,
    damping: Damping = Damping("modal", 0.001),
    **kwargs,
) -> StationaryModel:
    """The reference floating-calliper brake as a :class:`StationaryModel` (module docstring).

    Parameters
    ----------
    mesh : ``"coarse"``, ``"default"``, ``"fine"`` or a target element size (m).
    pad_modulus : in-plane Young's modulus of the friction material (Pa), 5.4e9..10.8e9 in the paper.
    friction_layer_factor : the Table III factor on all friction-layer moduli; kept as the term
        ``friction_layer_factor`` (value = factor, matrix = the layer stiffness at factor 1).
    springs : overrides of :data:`DEFAULT_SPRINGS` (N/m).
    damping : default ``Damping("modal", 0.001)`` (the paper's 0.1 %).
    **kwargs : ``pad_anisotropy`` (E_z / E_r of the friction material, 0.5), ``layer_element_factors``
        (per layer element, in the order of ``BrakeMesh.layer_elements``), ``element``
        (``"hex8i"`` or ``"hex8"``), ``geometry`` (:class:`BrakeGeometry`), ``pad_divisions``
        ``(n_r, n_theta)``: elements across each pad's friction face, radially and over its 60
        degrees, independent of the element size elsewhere; the contact nodes are the
        ``(n_r + 1)(n_theta + 1)`` nodes of each face. Default :data:`PAD_DIVISIONS` of the preset
        (coarse (3, 7): 64 contact nodes, default (5, 10): 132, fine: from the element size, 1,512),
        or from the element size when *mesh* is a size.
    """
    return build_reference_brake(mesh, pad_modulus, friction_layer_factor, springs, damping, **kwargs).model

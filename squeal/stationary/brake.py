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

The bore walls, the pin surfaces and the back-plate faces are meshed conformingly (O-grids
around the piston and the pins), so every interface below joins coincident node pairs of two
separate solids.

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
Each interface is a set of distributed zero-length springs between coincident node pairs,
weighted by the consistent nodal area of the interface face and normalised so that the
weights of one patch sum to 1: the value is the *total* stiffness of one interface (one pad's
ear, one pin, ...). Each unit matrix is ``sum_p w_p (e_a - e_b)(e_a - e_b)^T`` per direction
(symmetric positive semi-definite).

=============================  =========  ==========================================================
name                           default    connects (directions in the local cylindrical frame)
=============================  =========  ==========================================================
``brake_fluid``                1e8 N/m    piston bottom to the bore bottom of the housing, z
``piston_seal_lateral``        5e7 N/m    piston wall to the bore wall, z -36..-23, r and theta
``piston_backplate_z``         1e9 N/m    piston rim to the inboard back plate, z
``piston_backplate_theta``     1e7 N/m    same faces, theta
``fingers_backplate_z``        1e9 N/m    calliper fingers to the outboard back plate, z
``fingers_backplate_theta``    1e7 N/m    same faces, theta
``trailing_abutment_theta``    1e8 N/m    each back plate's trailing ear (theta = +36) to the carrier, theta
``leading_abutment_theta``     1e7 N/m    each back plate's leading ear (theta = -36) to the carrier, theta
``leading_abutment_r``         1e7 N/m    same faces, r
``guide_pin_z``                1e7 N/m    each guide pin to its carrier bore, z
``guide_pin_lateral``          1e8 N/m    same faces, r and theta
``friction_layer_factor``      1.0 (1)    the friction-layer elements: value = the modulus factor,
                                          matrix = their stiffness at factor 1
=============================  =========  ==========================================================

The seven springs of Table III (``brake_fluid`` ... ``guide_pin_z``) and the layer factor are
the paper's tuned parameters; the fingers, seal and pin-lateral springs are not in Table III
but are needed so that no component floats. The defaults are engineering estimates, not
values from the paper (which gives none): hydraulic stiffness K_fluid A^2 / V with an
effective bulk modulus of ~1.5 GPa and ~20 cm^3 of fluid, steel-on-steel contact through a
shim, stiff trailing abutment (the pad is pushed onto it), soft leading abutment, greased pins.
Because the friction layer is stored as a term, ``model.stiffness_matrix({"friction_layer_factor": f})``
is exactly the model built with factor f.

DOFs and components
-------------------
Every node has r, theta, z displacement DOFs (the Cartesian element matrices are rotated to
the nodal cylindrical frames, ``K_cyl = T^T K T``). Per-DOF component names:
``pad_inboard``, ``pad_outboard`` (friction material and layer), ``backplate_inboard``,
``backplate_outboard``, ``piston``, ``calliper``, ``carrier``, ``pins``. Nodes shared by a
bonded pair belong to the pad (friction material / back plate interface) and to the pins
(pin / lug interface). Contact nodes: the nodes of the friction-layer faces on z = +-h/2,
``pad_outboard`` (side +1) and ``pad_inboard`` (side -1).

Mesh density
------------
``mesh="coarse"`` (target element size 15 mm: 7,902 DOF, for tests), ``"default"`` (7 mm:
31,404 DOF), ``"fine"`` (2.8 mm: 252,174 DOF, for benchmarks), or a target element size in
metres. Every thin feature keeps at least one element through its thickness and the friction
layer exactly one. Build times on the 2-core development machine: coarse 0.2-0.3 s,
default 1.6-2.4 s, fine 13-21 s (1.8 GB peak memory).

Under a line pressure the outboard pad touches the disc mainly along its outer radius (the
fingers, cantilevered from the bridge, tilt: the familiar calliper opening); the inboard pad,
pushed by the piston rim, keeps about 70 % contact (:mod:`squeal.stationary.contact`).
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
from .model import Contacts, Damping, Nodes, Spring, StationaryModel

__all__ = [
    "BrakeGeometry",
    "BrakeMesh",
    "ReferenceBrake",
    "COMPONENTS",
    "MESH_SIZES",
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
MESH_SIZES = {"coarse": 0.015, "default": 0.007, "fine": 0.0028}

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
    interfaces : name -> list of patches ``(nodes_a, nodes_b, weights)`` (weights sum to 1 per patch).
    z_levels : the z coordinates of the node layers.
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


def brake_mesh(mesh="default", geometry: BrakeGeometry | None = None) -> BrakeMesh:
    """Generate the hexahedral mesh of the reference brake (see the module docstring)."""
    g = geometry or BrakeGeometry()
    g.check()
    size = _element_size(mesh)
    plan, _ = _plan(g, size)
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

    def patch(ga, gb, pred):
        fa = faces_by_group[_GROUPS.index(ga)]
        partner = lookup[_GROUPS.index(gb), node_key[fa]]  # (nf, 4)
        ok = np.all(partner >= 0, axis=1)
        P = xyz[fa]
        cen = P.mean(axis=1)
        nrm = np.cross(P[:, 2] - P[:, 0], P[:, 3] - P[:, 1])
        nrm /= np.linalg.norm(nrm, axis=1)[:, None]
        ccyl = np.column_stack([np.hypot(cen[:, 0], cen[:, 1]), np.degrees(np.arctan2(cen[:, 1], cen[:, 0])), cen[:, 2]])
        ok &= pred(ccyl, nrm)
        if not np.any(ok):
            raise ParameterError(f"mesh: empty interface between {ga} and {gb}")
        fa, partner = fa[ok], partner[ok]
        area = solid.face_nodal_areas(xyz, fa, N)
        a = np.unique(fa)
        m = dict(zip(fa.ravel().tolist(), partner.ravel().tolist()))
        b = np.array([m[i] for i in a.tolist()])
        w = area[a] / area[a].sum()
        return a, b, w

    horiz = lambda n: np.abs(n[:, 2]) > 0.99  # noqa: E731
    vert = lambda n: np.abs(n[:, 2]) < 0.01  # noqa: E731
    near = lambda v, x: np.abs(v - x) < 1e-7  # noqa: E731
    pb = L["piston_bottom"]
    pads = ("inboard_pad", "outboard_pad")
    interfaces = {
        "brake_fluid": [patch("piston", "calliper", lambda c, n: horiz(n) & near(c[:, 2], pb))],
        "piston_seal": [patch("piston", "calliper",
                              lambda c, n: vert(n) & (c[:, 2] > g.seal_band[0]) & (c[:, 2] < g.seal_band[1]))],
        "piston_backplate": [patch("piston", "inboard_pad", lambda c, n: horiz(n) & near(c[:, 2], L["rim"]))],
        "fingers_backplate": [patch("calliper", "outboard_pad", lambda c, n: horiz(n) & near(c[:, 2], bpt))],
        "trailing_abutment": [patch(p, "carrier", lambda c, n: vert(n) & (c[:, 1] > 0)) for p in pads],
        "leading_abutment": [patch(p, "carrier", lambda c, n: vert(n) & (c[:, 1] < 0)) for p in pads],
        "guide_pin": [patch("calliper", "carrier", lambda c, n, s=s: vert(n) & (s * c[:, 1] > 0)) for s in (1, -1)],
    }
    return BrakeMesh(
        xyz=xyz, cyl=cyl, elements=elements, element_component=ecomp, node_component=node_component,
        layer_elements=layer_elements, layer_faces=layer_faces, contact_nodes=contact_nodes,
        contact_side=contact_side, contact_pad=contact_pad, contact_areas=areas_all[contact_nodes],
        fixed_nodes=fixed, interfaces=interfaces, geometry=g, element_size=size, z_levels=z_nodes,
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
    and direction (0 r, 1 theta, 2 z) to the model DOF (-1 where fixed).
    """

    model: StationaryModel
    mesh: BrakeMesh
    options: dict
    dof_of_node: np.ndarray = field(repr=False)

    @property
    def piston_area(self) -> float:
        """pi R_p^2 (m^2)."""
        return math.pi * self.mesh.geometry.piston_radius ** 2

    def pressure_load(self, line_pressure: float) -> np.ndarray:
        """Nodal forces (N) of the brake-line pressure: ``p pi R_p^2`` on the piston bottom (+z, towards
        the inboard pad) and the same on the bore bottom of the housing (-z), distributed by
        consistent nodal area."""
        p = nonnegative("line pressure", line_pressure)
        a, b, w = self.mesh.interfaces["brake_fluid"][0]
        f = np.zeros(self.model.n)
        F = p * self.piston_area
        np.add.at(f, self.dof_of_node[a, 2], w * F)
        np.add.at(f, self.dof_of_node[b, 2], -w * F)
        return f

    def rebuild(self, **changes) -> "ReferenceBrake":
        """Build again with some options changed (e.g. ``layer_element_factors``)."""
        opts = dict(self.options)
        opts.update(changes)
        return build_reference_brake(**opts)


def _spring_matrix(patches, directions, dof_full, n_full) -> sps.csr_matrix:
    rows, cols, vals = [], [], []
    for a, b, w in patches:
        for d in directions:
            ia, ib = dof_full(a, d), dof_full(b, d)
            rows += [ia, ia, ib, ib]
            cols += [ia, ib, ia, ib]
            vals += [w, -w, -w, w]
    rows, cols, vals = (np.concatenate(v) for v in (rows, cols, vals))
    return sps.csr_matrix((vals, (rows, cols)), shape=(n_full, n_full))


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
) -> ReferenceBrake:
    """Build the reference brake and return it with its mesh (see :func:`reference_brake`)."""
    options = dict(mesh=mesh, pad_modulus=pad_modulus, friction_layer_factor=friction_layer_factor,
                   springs=dict(springs or {}), damping=damping, pad_anisotropy=pad_anisotropy,
                   layer_element_factors=layer_element_factors, element=element, geometry=geometry)
    pad_modulus = positive("pad_modulus", pad_modulus)
    if not 1e8 <= pad_modulus <= 1e12:
        raise ParameterError(f"pad_modulus must be a Young's modulus in Pa (e.g. 8e9) but found {pad_modulus}")
    factor = nonnegative("friction_layer_factor", friction_layer_factor)
    pad_anisotropy = positive("pad_anisotropy", pad_anisotropy)
    values = dict(DEFAULT_SPRINGS)
    for name, v in (springs or {}).items():
        if name == "friction_layer_factor":
            raise ParameterError("give the friction-layer factor as friction_layer_factor=..., not in springs")
        if name not in DEFAULT_SPRINGS:
            raise ParameterError(f"unknown spring '{name}'{nearest(name, DEFAULT_SPRINGS)}; valid: {list(DEFAULT_SPRINGS)}")
        values[name] = nonnegative(f"spring '{name}'", v)
    if not isinstance(damping, Damping):
        raise ParameterError(f"damping must be a Damping but found {type(damping).__name__}")

    m = brake_mesh(mesh, geometry)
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
    rest = ~is_layer
    K_rest = solid.assemble(m.elements[rest], Ke[rest], N)
    K_layer = solid.assemble(m.elements[is_layer], Ke[is_layer], N)
    M = solid.assemble(m.elements, Me, N)

    # DOF map: eliminate the fixed carrier feet
    free_node = np.ones(N, dtype=bool)
    free_node[m.fixed_nodes] = False
    free = np.repeat(free_node, 3)
    dof_of_node = np.full(3 * N, -1, dtype=np.int64)
    dof_of_node[free] = np.arange(free.sum())
    dof_of_node = dof_of_node.reshape(N, 3)

    def dof_full(nodes, d):
        return 3 * np.asarray(nodes) + d

    n_full = 3 * N
    sp_dirs = {
        "brake_fluid": ("brake_fluid", (2,)),
        "piston_seal_lateral": ("piston_seal", (0, 1)),
        "piston_backplate_z": ("piston_backplate", (2,)),
        "piston_backplate_theta": ("piston_backplate", (1,)),
        "fingers_backplate_z": ("fingers_backplate", (2,)),
        "fingers_backplate_theta": ("fingers_backplate", (1,)),
        "trailing_abutment_theta": ("trailing_abutment", (1,)),
        "leading_abutment_theta": ("leading_abutment", (1,)),
        "leading_abutment_r": ("leading_abutment", (0,)),
        "guide_pin_z": ("guide_pin", (2,)),
        "guide_pin_lateral": ("guide_pin", (0, 1)),
    }

    def restrict(A):
        A = A.tocsr()
        A = A[free][:, free].tocsr()
        return (0.5 * (A + A.T)).tocsr()  # exactly symmetric (the rotations leave rounding asymmetry)

    spring_terms = [Spring("friction_layer_factor", factor, restrict(K_layer), unit="1",
                           description="friction-layer elements at unit modulus factor (Table III, first row)")]
    for name, (iface, dirs) in sp_dirs.items():
        Kj = _spring_matrix(m.interfaces[iface], dirs, dof_full, n_full)
        spring_terms.append(Spring(name, values[name], restrict(Kj), unit="N/m", description=_SPRING_DESCRIPTIONS[name]))

    node_ids = np.nonzero(free_node)[0]
    nodes = Nodes(node_ids, m.cyl[node_ids, 0], m.cyl[node_ids, 1], m.cyl[node_ids, 2])
    dof_node = np.repeat(node_ids, 3)
    dof_direction = ("r", "theta", "z") * node_ids.size
    dof_component = tuple(COMPONENTS[c] for c in np.repeat(m.node_component[node_ids], 3))
    contacts = Contacts(m.contact_nodes, m.contact_side, m.contact_pad)
    size_name = mesh if isinstance(mesh, str) else f"{1e3 * float(mesh):g}mm"
    model = StationaryModel(
        mass=restrict(M), stiffness=restrict(K_rest), springs=tuple(spring_terms), damping=damping,
        nodes=nodes, dof_node=dof_node, dof_direction=dof_direction, contacts=contacts,
        dof_component=dof_component, name=f"reference_brake({size_name})",
    )
    return ReferenceBrake(model=model, mesh=m, options=options, dof_of_node=dof_of_node)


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
        (``"hex8i"`` or ``"hex8"``), ``geometry`` (:class:`BrakeGeometry`).
    """
    return build_reference_brake(mesh, pad_modulus, friction_layer_factor, springs, damping, **kwargs).model

"""The parametric reference brake: a floating-calliper brake of 3-D hexahedral solids.

Sized for the seed paper's disc (a = 45 mm, b = 133 mm, h = 12 mm, mid-plane z = 0) and meshed
with real solid elements (:mod:`squeal.stationary.solid`, incompatible-mode hex8 by default).
Everything is in SI units; below, lengths in mm and angles in degrees for readability.

This module holds the interface-spring values and their layout, the materials, the assembly of
the stationary model (:class:`ReferenceBrake`, :func:`build_reference_brake`) and the entry point
:func:`reference_brake`. The dimensions and plan grids are in
:mod:`squeal.stationary.brake_geometry`, the hexahedral mesh and its densities in
:mod:`squeal.stationary.brake_mesh`, the interface patches and the averaged springs on them in
:mod:`squeal.stationary.interface`.

Frame and sides
---------------
Cylindrical (r, theta, z) about the disc axis; the pads are centred on theta = 0 (the +x axis).
The **outboard** pad sits above the disc, touching z = +h/2 (contact side +1); the **inboard**
pad (the piston side) sits below, touching z = -h/2 (side -1). The disc is not part of this
model. For a disc spinning at Omega > 0 (about +z) the disc surface enters under the pads at
theta = -36 deg (the **leading** end, leading abutment) and leaves at theta = +36 deg (the
**trailing** end); the friction drag pushes the pads onto the trailing abutment.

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
(RBE3-like), not node pairs: the relative displacement of the faces in the spring's directions,
projected on the rigid-body fields of the patch (:mod:`squeal.stationary.interface`). For a rigid
relative motion of the two faces this is exactly the energy of uniformly distributed springs of
total stiffness k_j, and it does not depend on the meshes; the faces' own deformation is not
restrained. The value is the *total* stiffness of one interface (one pad's ear, one pin, both
fingers together; a patch split into sub-patches shares it by area), and ``K_j`` is symmetric
positive semi-definite of small rank, so a reduction can use its range
(:func:`~squeal.stationary.interface.spring_factor`, ``ReferenceBrake.spring_factors``) instead
of all patch DOFs.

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

Under a line pressure the outboard pad touches the disc mainly along its outer radius (the
fingers, cantilevered from the bridge, tilt: the familiar calliper opening); the inboard pad,
pushed by the piston rim, keeps most of its face in contact (:mod:`squeal.stationary.contact`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..checks import nonnegative, positive
from ..errors import ParameterError, nearest
from . import solid
from .brake_geometry import BrakeGeometry
from .brake_mesh import _C, COMPONENTS, BrakeMesh, brake_mesh
from .interface import _RIGID, _spring_factor_columns
from .model import Contacts, Damping, Nodes, StationaryModel, spring

__all__ = [
    "ReferenceBrake",
    "DEFAULT_SPRINGS",
    "TABLE_III_SPRINGS",
    "build_reference_brake",
    "reference_brake",
]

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
    :func:`~squeal.stationary.interface.spring_factor` gives an orthonormal factor of any spring
    matrix.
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
        (per layer element, in the order of
        ``squeal.stationary.brake_mesh.BrakeMesh.layer_elements``), ``element``
        (``"hex8i"`` or ``"hex8"``), ``geometry``
        (:class:`~squeal.stationary.brake_geometry.BrakeGeometry`), ``pad_divisions``
        ``(n_r, n_theta)``: elements across each pad's friction face, radially and over its 60
        degrees, independent of the element size elsewhere; the contact nodes are the
        ``(n_r + 1)(n_theta + 1)`` nodes of each face. Default
        :data:`~squeal.stationary.brake_mesh.PAD_DIVISIONS` of the preset
        (coarse (3, 7): 64 contact nodes, default (5, 10): 132, fine: from the element size, 1,512),
        or from the element size when *mesh* is a size.
    """
    return build_reference_brake(mesh, pad_modulus, friction_layer_factor, springs, damping, **kwargs).model

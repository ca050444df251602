"""The hexahedral mesh of the reference brake: its components, mesh densities and interface patches.

This module holds the component names and codes (:data:`COMPONENTS`), the mesh-density presets
(:data:`MESH_SIZES`, :data:`PAD_DIVISIONS`), :class:`BrakeMesh` and :func:`brake_mesh`, which
extrudes the plan grids of :mod:`squeal.stationary.brake_geometry` along z, assigns the
elements to the components, merges the nodes of bonded components, finds the friction surfaces
and the fixed carrier feet, and cuts the interface patches (:mod:`squeal.stationary.interface`)
of the springs of :mod:`squeal.stationary.brake`.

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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..checks import positive
from ..errors import ParameterError, nearest
from . import solid
from .brake_geometry import BrakeGeometry, _divisions, _pad_plan, _Plan, _plan, _uniq
from .interface import _make_patch

__all__ = ["BrakeMesh", "COMPONENTS", "MESH_SIZES", "PAD_DIVISIONS", "brake_mesh"]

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
    """Generate the hexahedral mesh of the reference brake (the module docstring; the layout:
    :mod:`squeal.stationary.brake_geometry`).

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

"""Pictures of the stationary model: the reference-brake mesh in 3-D, components coloured.

matplotlib is imported inside the functions only (it is not needed for computing).
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from . import solid
from .brake_mesh import COMPONENTS, _GROUP_OF, BrakeMesh
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from .brake import ReferenceBrake
from .model import StationaryModel

__all__ = ["COMPONENT_COLOURS", "plot_mesh"]

#: Colour of each component (RGB hex).
COMPONENT_COLOURS = {
    "pad_inboard": "#8c5a3c",
    "pad_outboard": "#a86a44",
    "backplate_inboard": "#5b6f82",
    "backplate_outboard": "#6d8399",
    "piston": "#c9ccd1",
    "calliper": "#c0392b",
    "carrier": "#3b4a5a",
    "pins": "#e2b43b",
    "friction_layer": "#3b2a1e",
}

_LABELS = {
    "pad_inboard": "friction material (inboard)",
    "pad_outboard": "friction material (outboard)",
    "friction_layer": "friction layer",
    "backplate_inboard": "back plate (inboard)",
    "backplate_outboard": "back plate (outboard)",
    "piston": "piston",
    "calliper": "calliper",
    "carrier": "carrier bracket",
    "pins": "guide pins",
}


def _rgb(hexcolour: str) -> np.ndarray:
    h = hexcolour.lstrip("#")
    return np.array([int(h[i:i + 2], 16) / 255.0 for i in (0, 2, 4)])


def _faces_of(mesh):
    """Boundary quads of each node group with the component of the owning element and the group."""
    comp_names = np.array(COMPONENTS, dtype=object)
    groups = np.array([_GROUP_OF[c] for c in COMPONENTS])[mesh.element_component]
    layer = np.zeros(mesh.n_elements, dtype=bool)
    layer[mesh.layer_elements] = True
    quads, names, owners = [], [], []
    for g in np.unique(groups):
        sel = np.nonzero(groups == g)[0]
        f, owner = solid.boundary_faces(mesh.elements[sel])
        e = sel[owner]
        nm = comp_names[mesh.element_component[e]].astype(object)
        nm[layer[e]] = "friction_layer"
        quads.append(f)
        names.append(nm)
        owners.append(np.full(len(f), g))
    return np.concatenate(quads), np.concatenate(names), np.concatenate(owners)


def _touching_faces(P: np.ndarray, group: np.ndarray) -> np.ndarray:
    """Faces (P: (nf, 4, 3)) covered by coplanar faces of another group: one side of an interface
    whose meshes do not match (the fingers and the piston rim on the back plates' own grid, the
    abutments). Drawn, they would fight for depth; in place they are hidden anyway."""
    cen = P.mean(axis=1)
    nrm = np.cross(P[:, 2] - P[:, 0], P[:, 3] - P[:, 1])
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1), 1e-300)[:, None]
    th = np.arctan2(cen[:, 1], cen[:, 0])
    et = np.column_stack([-np.sin(th), np.cos(th), np.zeros_like(th)])
    horizontal = np.abs(nrm[:, 2]) > 0.99
    radial_plane = (np.abs(np.einsum("ij,ij->i", nrm, et)) > 0.99) & ~horizontal
    hidden = np.zeros(len(P), dtype=bool)
    for sel, key, coords in ((horizontal, np.round(cen[:, 2], 9), lambda X: X[..., :2]),
                             (radial_plane, np.round(th, 9), lambda X: np.stack([np.hypot(X[..., 0], X[..., 1]), X[..., 2]], -1))):
        idx = np.flatnonzero(sel)
        for k in np.unique(key[idx]):
            on = idx[key[idx] == k]
            if np.unique(group[on]).size < 2:
                continue
            q2 = coords(P[on])  # (m, 4, 2)
            # sample points of each face (centre and points towards its corners)
            c2 = q2.mean(axis=1)
            pts = np.concatenate([c2[:, None, :], c2[:, None, :] + 0.9 * (q2 - c2[:, None, :])], axis=1)  # (m, 5, 2)
            e = np.roll(q2, -1, axis=1) - q2  # edges (m, 4, 2)
            d = pts[:, :, None, None, :] - q2[None, None, :, :, :]  # (m, 5, m quads, 4, 2)
            cross = e[None, None, ..., 0] * d[..., 1] - e[None, None, ..., 1] * d[..., 0]
            inside = np.all(cross > 0, axis=3) | np.all(cross < 0, axis=3)  # (m, 5, m)
            inside &= (group[on][:, None] != group[on][None, :])[:, None, :]
            hidden[on[inside.any(axis=2).all(axis=1)]] = True  # every sample point covered
    return hidden


def _disc_sector(g, theta_range=(-80.0, 80.0), size=0.006):
    """Quads of a sector of the disc (both faces and the rim, minus the pad footprints), m."""
    n_t = max(8, int(np.radians(theta_range[1] - theta_range[0]) * g.disc_outer_radius / size))
    n_r = max(4, int((g.disc_outer_radius - g.disc_inner_radius) / size))
    t = np.radians(np.linspace(*theta_range, n_t + 1))
    r = np.linspace(g.disc_inner_radius, g.disc_outer_radius, n_r + 1)
    h2 = 0.5 * g.disc_thickness
    R0, T0 = np.meshgrid(r[:-1], t[:-1], indexing="ij")
    R1, T1 = np.meshgrid(r[1:], t[1:], indexing="ij")
    rc, tc = 0.5 * (R0 + R1), np.degrees(0.5 * (T0 + T1))
    keep = ~((rc > g.pad_inner_radius) & (rc < g.pad_outer_radius) & (np.abs(tc) < g.pad_half_angle))
    corners = [(R0, T0), (R1, T0), (R1, T1), (R0, T1)]
    quads = []
    for z in (-h2, h2):
        q = np.stack([np.stack([a * np.cos(b), a * np.sin(b), np.full_like(a, z)], -1) for a, b in corners], axis=2)
        quads.append(q[keep])
    b = g.disc_outer_radius
    ta, tb = t[:-1], t[1:]
    rim = np.stack([np.stack([b * np.cos(ta), b * np.sin(ta), np.full_like(ta, -h2)], -1),
                    np.stack([b * np.cos(tb), b * np.sin(tb), np.full_like(ta, -h2)], -1),
                    np.stack([b * np.cos(tb), b * np.sin(tb), np.full_like(ta, h2)], -1),
                    np.stack([b * np.cos(ta), b * np.sin(ta), np.full_like(ta, h2)], -1)], axis=1)
    quads.append(rim)
    return np.concatenate(quads)


def _shade(P: np.ndarray, base: np.ndarray, light: np.ndarray) -> np.ndarray:
    nrm = np.cross(P[:, 2] - P[:, 0], P[:, 3] - P[:, 1])
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1), 1e-300)[:, None]
    lam = np.abs(nrm @ light)
    return np.clip(base * (0.45 + 0.55 * lam)[:, None], 0, 1)


def _draw(ax, mesh, offsets, elev, azim, show_disc, title, zoom=1.3, disc_alpha=1.0):
    quads, names, groups = _faces_of(mesh)
    P = mesh.xyz[quads].copy()  # (nf, 4, 3)
    for name, off in offsets.items():
        P[names == name] += np.asarray(off)
    keep = ~_touching_faces(P, groups)
    P, names = P[keep], names[keep]
    P *= 1e3
    e, a = np.radians(elev), np.radians(azim)
    view = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    light = view + np.array([0.3, -0.2, 0.6])
    light /= np.linalg.norm(light)
    base = np.array([_rgb(COMPONENT_COLOURS[n]) for n in names])
    col = _shade(P, base, light)
    polys = [P]
    colours = [np.column_stack([col, np.ones(len(col))])]
    if show_disc:
        D = _disc_sector(mesh.geometry) * 1e3
        dc = _shade(D, np.tile(_rgb("#9aa3ab"), (len(D), 1)), light)
        polys.append(D)
        colours.append(np.column_stack([dc, np.full(len(dc), disc_alpha)]))
    P = np.concatenate(polys)
    C = np.concatenate(colours)
    pc = Poly3DCollection(P, facecolors=C, edgecolors=np.column_stack([C[:, :3] * 0.55, np.minimum(C[:, 3], 0.5)]),
                          linewidths=0.15, zsort="max")
    ax.add_collection3d(pc)
    lo, hi = P.reshape(-1, 3).min(0), P.reshape(-1, 3).max(0)
    c = 0.5 * (lo + hi)
    half = 0.5 * (hi - lo).max()
    ax.set_xlim(c[0] - half, c[0] + half)
    ax.set_ylim(c[1] - half, c[1] + half)
    ax.set_zlim(c[2] - half, c[2] + half)
    ax.set_box_aspect((1, 1, 1), zoom=zoom)
    ax.view_init(elev=elev, azim=azim)
    ax.set_axis_off()
    ax.set_title(title, fontsize=10, y=1.0)
    return sorted(set(names.tolist()))


def plot_mesh(model_or_mesh, path, *, title: str | None = None, dpi: int = 160, show_disc: bool = True) -> str:
    """Save a PNG of the stationary components in 3-D, coloured by component.

    *model_or_mesh* is a :class:`~squeal.stationary.brake.ReferenceBrake`, a
    :class:`~squeal.stationary.brake_mesh.BrakeMesh` (drawn as shaded element faces: an assembled
    view with a sector of the disc and an exploded view with the calliper lifted off) or any
    :class:`~squeal.stationary.model.StationaryModel` (drawn as its nodes, coloured by
    ``dof_component``). Returns the path.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    obj = model_or_mesh
    mesh = obj.mesh if isinstance(obj, ReferenceBrake) else obj if isinstance(obj, BrakeMesh) else None
    if mesh is not None:
        fig = plt.figure(figsize=(13, 6.2))
        ax1 = fig.add_subplot(1, 2, 1, projection="3d")
        ax2 = fig.add_subplot(1, 2, 2, projection="3d")
        names = _draw(ax1, mesh, {}, 30, -150, show_disc, "assembled, with a sector of the disc (outboard side up)",
                      zoom=1.5)
        lift = {"calliper": (0.11, 0.0, 0.07), "pins": (0.11, 0.0, 0.07), "piston": (0.0, 0.0, -0.05)}
        _draw(ax2, mesh, lift, -25, -40, False, "exploded: calliper lifted off, piston pulled out (seen from inboard)",
              zoom=1.1)
        handles = [Patch(facecolor=COMPONENT_COLOURS[n], edgecolor="k", linewidth=0.3, label=_LABELS[n])
                   for n in _LABELS if n in names]
        fig.legend(handles=handles, loc="lower center", ncol=5, fontsize=8, frameon=False)
        dofs = 3 * (mesh.n_nodes - len(mesh.fixed_nodes))
        n_r, n_t = getattr(mesh, "pad_divisions", (0, 0))
        pads = f", pads {n_r} x {n_t}" if n_r else ""
        fig.suptitle(title or f"Reference floating-calliper brake: {mesh.n_elements:,} hexahedra, {dofs:,} DOFs "
                     f"(element size {1e3 * mesh.element_size:g} mm{pads})", fontsize=12)
        g = mesh.geometry
        fig.text(0.5, 0.115, f"disc a = {1e3 * g.disc_inner_radius:g} mm, b = {1e3 * g.disc_outer_radius:g} mm, "
                 f"h = {1e3 * g.disc_thickness:g} mm; pads r {1e3 * g.pad_inner_radius:g}-{1e3 * g.pad_outer_radius:g} mm, "
                 f"{2 * g.pad_half_angle:g} deg; piston radius {1e3 * g.piston_radius:g} mm; "
                 f"{len(mesh.contact_nodes):,} contact nodes"
                 + (f" ({n_r + 1} x {n_t + 1} per pad face)" if n_r else ""), ha="center", fontsize=8, color="0.3")
        fig.subplots_adjust(left=0.0, right=1.0, top=0.92, bottom=0.1, wspace=0.0)
    elif isinstance(obj, StationaryModel):
        node_ids, first = np.unique(obj.dof_node, return_index=True)
        keep = node_ids >= 0
        node_ids, first = node_ids[keep], first[keep]
        idx = obj.nodes.index(node_ids)
        comp = np.array(obj.dof_component, dtype=object)[first] if obj.dof_component else None
        r, t, z = obj.nodes.r[idx], obj.nodes.theta[idx], obj.nodes.z[idx]
        fig = plt.figure(figsize=(8, 7))
        ax = fig.add_subplot(projection="3d")
        if comp is None:
            ax.scatter(r * np.cos(t) * 1e3, r * np.sin(t) * 1e3, z * 1e3, s=1)
        else:
            for name in dict.fromkeys(comp.tolist()):
                sel = comp == name
                ax.scatter(r[sel] * np.cos(t[sel]) * 1e3, r[sel] * np.sin(t[sel]) * 1e3, z[sel] * 1e3, s=1,
                           color=COMPONENT_COLOURS.get(name, "k"), label=_LABELS.get(name, name))
            ax.legend(fontsize=7, markerscale=6)
        X = np.column_stack([r * np.cos(t), r * np.sin(t), z]) * 1e3
        c, half = 0.5 * (X.min(0) + X.max(0)), 0.5 * np.ptp(X, axis=0).max()
        ax.set_xlim(c[0] - half, c[0] + half)
        ax.set_ylim(c[1] - half, c[1] + half)
        ax.set_zlim(c[2] - half, c[2] + half)
        ax.set_box_aspect((1, 1, 1))
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_zlabel("z (mm)")
        ax.set_title(title or f"{obj.name}: {obj.n} DOFs (nodes)")
    else:
        raise ParameterError("plot_mesh: expected a ReferenceBrake, BrakeMesh or StationaryModel but found "
                             f"{type(obj).__name__}")
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return str(path)

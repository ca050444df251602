"""Pictures of a complex mode (:class:`~squeal.studies.mode_shapes.ModeShape`): the disc field, the deformed mesh, a GIF.

matplotlib is imported inside the functions (Agg back end, :func:`squeal.plots._plt`); every
file is written atomically (:func:`squeal.io.atomic_write`).
"""

from __future__ import annotations

import os

import numpy as np

from ..errors import ParameterError
from ..io import atomic_write
from ..plots import _plt, _save
from ..stationary.solid import boundary_faces
from .mode_shapes import ModeShape, phases

__all__ = ["plot_disc_field", "plot_mesh_field", "animate_mode", "mode_title", "wave_text"]

#: Colour maps: the signed field (diverging, zero white) and the magnitude.
SIGNED, MAGNITUDE = "RdBu_r", "viridis"


def wave_text(shape: ModeShape) -> str:
    """``'4 nodal diameters, forward/backward 0.91 (standing)'`` for the disc, '' without one.

    The words: *standing* when the larger wave is under 1.5 times the smaller, *mostly forward*
    (backward) under 5 times, *travelling forward* (backward) above.
    """
    d = shape.disc
    if d is None:
        return ""
    q = d.waves.ratio
    if not np.isfinite(q) and not q > 0:
        kind = "no wave"
    elif q == 0 or q == np.inf:
        kind = "travelling " + ("forward" if q == np.inf else "backward")
    else:
        big = max(q, 1 / q)
        kind = "standing" if big < 1.5 else ("mostly forward" if q > 1 else "mostly backward") if big < 5 else \
            ("travelling forward" if q > 1 else "travelling backward")
    ratio = "inf" if q == np.inf else f"{q:.2f}"
    nd = f"{d.nodal_diameters} nodal diameter" + ("" if d.nodal_diameters == 1 else "s")
    return f"{nd}, forward/backward {ratio} ({kind})"


def mode_title(shape: ModeShape) -> str:
    """Mode number, frequency, growth rate and operating point."""
    state = "unstable" if shape.unstable else "stable"
    dom = f", dominant {shape.participation.dominant}" if shape.participation is not None else ""
    return (f"{shape.title}: mode {shape.number}, {shape.frequency_hz:.1f} Hz, sigma = {shape.sigma:.4g} 1/s ({state}{dom}); "
            f"mu = {shape.mu:g}, Omega = {shape.omega_disc:g} rad/s")


def _closed_grid(d):
    """x, y (mm) of the polar grid with the first angle repeated at the end (a closed annulus)."""
    th = np.append(d.theta, 2 * np.pi)
    R, TH = np.meshgrid(d.r, th, indexing="ij")
    return 1e3 * R * np.cos(TH), 1e3 * R * np.sin(TH)


def _closed(values):
    return np.concatenate([values, values[:, :1]], axis=1)


def _pads(ax, shape: ModeShape) -> None:
    for k, (name, side, P) in enumerate(shape.pads):
        if len(P) < 2:
            continue
        Q = 1e3 * np.vstack([P, P[:1]])
        ax.plot(Q[:, 0], Q[:, 1], color="k", lw=1.4 if side > 0 else 1.0, ls="-" if side > 0 else "--",
                label=f"{name} (side {'+' if side > 0 else '-'})" if k < 6 else None)


def _finish_axes(ax, d) -> None:
    b = 1e3 * d.r[-1]
    ax.set_xlim(-1.05 * b, 1.05 * b)
    ax.set_ylim(-1.05 * b, 1.05 * b)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")


def plot_disc_field(shape: ModeShape, path, *, dpi: int = 80) -> str:
    """PNG of the disc's normal surface displacement: Re at the phase of largest amplitude (nodal lines black) and |w|.

    The pads' outlines (convex hull of their active contacts; solid: side +1, dashed: side -1)
    are drawn on both panels; the arrow shows the disc's rotation. Returns the path.
    """
    d = shape.disc
    if d is None:
        raise ParameterError(f"mode {shape.number}: no disc field ({shape.note or 'an FE brake has no disc modes'})")
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.4))
    X, Y = _closed_grid(d)
    real, big = np.real(d.w), float(np.max(np.abs(d.w), initial=0.0)) or 1.0
    m1 = axes[0].pcolormesh(X, Y, _closed(real), cmap=SIGNED, vmin=-big, vmax=big, shading="gouraud")
    if np.ptp(real) > 0:
        axes[0].contour(X, Y, _closed(real), levels=[0.0], colors="k", linewidths=0.8)
    m2 = axes[1].pcolormesh(X, Y, _closed(np.abs(d.w)), cmap=MAGNITUDE, vmin=0.0, shading="gouraud")
    for ax, m, label in ((axes[0], m1, "Re w at the phase of largest amplitude (nodal lines black)"),
                         (axes[1], m2, "|w| (envelope over the period)")):
        _pads(ax, shape)
        _finish_axes(ax, d)
        ax.set_title(label, fontsize=9)
        fig.colorbar(m, ax=ax, shrink=0.8, label="normal displacement (relative)")
    b = 1e3 * d.r[-1]
    axes[0].annotate("", xy=(0.78 * b * d.direction, 0.78 * b), xytext=(0.95 * b * d.direction, 0.45 * b),
                     arrowprops=dict(arrowstyle="->", color="0.3", connectionstyle=f"arc3,rad={0.25 * d.direction}"))
    axes[0].text(0.98 * b * d.direction, 0.98 * b, "rotation", fontsize=7, color="0.3", ha="center")
    if shape.pads:
        axes[1].legend(fontsize=7, loc="lower right")
    fig.suptitle(f"{mode_title(shape)}\n{wave_text(shape)}", fontsize=10)
    fig.tight_layout()
    _save(fig, path, dpi)
    plt.close(fig)
    return str(path)


def _deformed(mesh, phase: float, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """Positions (mm) at Re(u e^{i phase}) times *scale*, and |u|."""
    return 1e3 * (mesh.xyz + scale * np.real(mesh.u * np.exp(1j * phase))), mesh.magnitude


def _scale(mesh, fraction: float = 0.08) -> float:
    """Deformation scale: the largest displacement drawn as *fraction* of the mesh's size."""
    size = float(np.ptp(mesh.xyz, axis=0).max()) or 1.0
    big = float(mesh.magnitude.max()) or 1.0
    return fraction * size / big


#: The two views: (elevation, azimuth in degrees, components drawn or None for all, name). The
#: whole model from outside the disc's rim (looking in along -x at the calliper bridge), and the
#: pads with their back plates alone (the calliper, carrier, pins and piston left out), seen from
#: the side: whether the pads rock or bend. A model without those component names shows every
#: node in both.
PAD_PARTS = ("pad_inboard", "pad_outboard", "backplate_inboard", "backplate_outboard")
VIEWS = ((15.0, 0.0, None, "the whole model, from outside the rim"),
         (20.0, -60.0, PAD_PARTS, "the pads and back plates alone"))


def _parts(mesh, only) -> np.ndarray | None:
    """Nodes of the components *only* (None: every node, also when the mesh names none of them)."""
    if only is None or mesh.component is None:
        return None
    keep = np.isin(mesh.component.astype(str), only)
    return keep if keep.any() else None


class _MeshArtist:
    """The deformed mesh on a 3-D axes: shaded boundary faces of the hexahedra when known, else the nodes as points."""

    def __init__(self, ax, mesh, elev, azim, point_size, max_points=None, only=None):
        from matplotlib import colormaps
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        self.mesh, self.scale = mesh, _scale(mesh)
        mag = mesh.magnitude
        self.norm = float(mag.max()) or 1.0
        P, _ = _deformed(mesh, 0.0, self.scale)
        keep = _parts(mesh, only)
        if mesh.elements is not None:
            self.faces = boundary_faces(mesh.elements)[0]
            if keep is not None:
                self.faces = self.faces[keep[self.faces].all(axis=1)]
            colour = colormaps[MAGNITUDE](mag[self.faces].mean(axis=1) / self.norm)
            self.art = Poly3DCollection(P[self.faces], facecolors=colour, edgecolors=(0, 0, 0, 0.25), linewidths=0.1)
            ax.add_collection3d(self.art)
        else:
            self.faces = None
            self.rows = np.arange(len(P)) if keep is None else np.flatnonzero(keep)
            self.rows = self.rows[::max(1, len(self.rows) // max_points) if max_points else 1]  # a light GIF
            Q = P[self.rows]
            self.art = ax.scatter(Q[:, 0], Q[:, 1], Q[:, 2], c=mag[self.rows], cmap=MAGNITUDE, vmin=0.0, vmax=self.norm,
                                  s=point_size, depthshade=False, linewidths=0)
        P = P[np.unique(self.faces)] if self.faces is not None else P[self.rows]
        c, half = 0.5 * (P.min(0) + P.max(0)), 0.5 * np.ptp(P, axis=0).max()
        ax.set_xlim(c[0] - half, c[0] + half)
        ax.set_ylim(c[1] - half, c[1] + half)
        ax.set_zlim(c[2] - half, c[2] + half)
        ax.set_box_aspect((1, 1, 1), zoom=1.7)
        ax.view_init(elev=elev, azim=azim)
        ax.set_axis_off()

    def mappable(self):
        """A colour-bar source for |u| from 0 to its largest value."""
        from matplotlib.cm import ScalarMappable
        from matplotlib.colors import Normalize

        return ScalarMappable(Normalize(0.0, self.norm), MAGNITUDE)

    def at(self, phase: float):
        """Move to Re(u e^{i phase})."""
        P, _ = _deformed(self.mesh, phase, self.scale)
        if self.faces is not None:
            self.art.set_verts(P[self.faces])
        else:
            Q = P[self.rows]
            self.art._offsets3d = (Q[:, 0], Q[:, 1], Q[:, 2])
        return self.art


def plot_mesh_field(shape: ModeShape, path, *, point_size: float = 1.5, dpi: int = 100) -> str:
    """PNG of the stationary (or FE) mesh deformed by Re u at phase 0, coloured by |u|, in two views (:data:`VIEWS`).

    The reference brake is drawn as the boundary faces of its hexahedra (each face coloured by
    the mean |u| of its corners), an imported model as its nodes.
    """
    mesh = shape.mesh
    if mesh is None:
        raise ParameterError(f"mode {shape.number}: no mesh to draw ({shape.note})")
    plt = _plt()
    fig = plt.figure(figsize=(12, 5.6))
    art = None
    for k, (elev, azim, only, name) in enumerate(VIEWS):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        art = _MeshArtist(ax, mesh, elev, azim, point_size, only=only)
        ax.set_title(f"{name if _parts(mesh, only) is not None or only is None else 'every node'}\n"
                     f"elevation {elev:g} deg, azimuth {azim:g} deg", fontsize=9)
    fig.colorbar(art.mappable(), ax=fig.axes, shrink=0.6, label="|u| (relative)")
    what = "faces" if mesh.elements is not None else "nodes"
    fig.suptitle(f"{mode_title(shape)}\n{what} deformed by Re u at the phase of largest amplitude (largest drawn as 8 % of "
                 "the model's size), coloured by |u|", fontsize=10)
    _save(fig, path, dpi)
    plt.close(fig)
    return str(path)


def animate_mode(shape: ModeShape, path, *, frames: int = 24, fps: int = 12, dpi: int = 70) -> str:
    """Animated GIF over one period: Re(z e^{i phi_k}) of the disc field (and the deformed mesh, when there is one).

    Written with matplotlib's animation writer (Pillow). Returns the path.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    plt = _plt()
    d, mesh = shape.disc, shape.mesh
    panels = (d is not None) + (mesh is not None)
    fig = plt.figure(figsize=(5.2 * panels, 4.8))
    phi = phases(frames)
    quad = art = None
    if d is not None:
        ax = fig.add_subplot(1, panels, 1)
        X, Y = _closed_grid(d)
        big = float(np.max(np.abs(d.w), initial=0.0)) or 1.0
        quad = ax.pcolormesh(X, Y, _closed(np.real(d.w)), cmap=SIGNED, vmin=-big, vmax=big, shading="gouraud")
        _pads(ax, shape)
        _finish_axes(ax, d)
        ax.set_title(wave_text(shape), fontsize=8)
    if mesh is not None:
        ax = fig.add_subplot(1, panels, panels, projection="3d")
        elev, azim, only, _ = VIEWS[1]
        art = _MeshArtist(ax, mesh, elev, azim, 1.5, max_points=4000, only=only)
    fig.suptitle(mode_title(shape), fontsize=8)

    def update(i):
        out = []
        if quad is not None:
            quad.set_array(_closed(np.real(d.w * np.exp(1j * phi[i]))).ravel())
            out.append(quad)
        if art is not None:
            out.append(art.at(phi[i]))
        return out

    anim = FuncAnimation(fig, update, frames=len(phi), blit=False)

    def write(tmp):  # Pillow picks the format by the name's ending: write a .gif beside the temporary
        gif = f"{tmp}.gif"
        try:
            anim.save(gif, writer=PillowWriter(fps=fps), dpi=dpi)
            os.replace(gif, tmp)
        finally:
            if os.path.exists(gif):
                os.unlink(gif)

    atomic_write(path, write)
    plt.close(fig)
    return str(path)

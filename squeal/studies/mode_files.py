"""ParaView files of a complex mode: one VTU file per phase step and a ``.pvd`` index, for the disc and the mesh.

Frame k holds ``displacement = Re(z e^{i phi_k})``, phi_k = 2 pi k / n (one period), and
every frame also the complex shape itself as ``real`` and ``imaginary`` (point data, 3-vectors
in x, y, z; relative units, see :class:`~squeal.studies.mode_shapes.ModeShape`). The disc is
its friction face z = +h/2 as quadrilaterals of the polar grid (the normal displacement along
z); the stationary mesh is the reference brake's hexahedra, or an imported model's nodes (vertex
cells: the import has no elements).
In ParaView: open the ``.pvd``, apply *Warp By Vector* on ``displacement`` and play the
frames (the time value of frame k is phi_k / 2 pi).

Written with meshio (imported inside the function); every file atomically.
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from ..errors import ParameterError
from ..io import atomic_write
from .mode_shapes import ModeShape, phase_frames, phases

__all__ = ["disc_points", "write_vtu_series", "write_pvd"]


def disc_points(shape: ModeShape) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(points (n, 3) m, quads (m, 4), complex displacement (n, 3)) of the disc's polar grid, closed in theta."""
    d = shape.disc
    n_r, n_t = d.w.shape
    R, TH = np.meshgrid(d.r, d.theta, indexing="ij")
    points = np.column_stack([(R * np.cos(TH)).ravel(), (R * np.sin(TH)).ravel(), np.zeros(R.size)])
    idx = np.arange(n_r * n_t).reshape(n_r, n_t)
    nxt = np.roll(idx, -1, axis=1)
    quads = np.column_stack([idx[:-1].ravel(), idx[1:].ravel(), nxt[1:].ravel(), nxt[:-1].ravel()])
    u = np.zeros((R.size, 3), dtype=complex)
    u[:, 2] = d.w.ravel()
    return points, quads, u


def write_pvd(path, files, times) -> Path:
    """The ParaView collection *path* (``.pvd``) of *files* (names relative to it) at *times*."""
    rows = "\n".join(f'    <DataSet timestep="{t:.9g}" group="" part="0" file={quoteattr(str(f))}/>' for f, t in zip(files, times))
    text = ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
            f"  <Collection>\n{rows}\n  </Collection>\n</VTKFile>\n")

    def write(tmp):
        Path(tmp).write_text(text, encoding="utf-8")

    return atomic_write(path, write)


def _series(folder: Path, stem: str, points, cells, u, n_frames: int) -> list[Path]:
    import meshio

    frames = phase_frames(u, n_frames)
    out = []
    names = []
    for k, frame in enumerate(frames):
        mesh = meshio.Mesh(points, cells, point_data={"displacement": frame, "real": u.real.copy(),
                                                      "imaginary": u.imag.copy()})
        name = f"{stem}_{k:03d}.vtu"

        def write(tmp, mesh=mesh):
            meshio.write(tmp, mesh, file_format="vtu", binary=True)

        out.append(atomic_write(folder / name, write))
        names.append(name)
    out.append(write_pvd(folder / f"{stem}.pvd", names, phases(n_frames) / (2 * np.pi)))
    return out


def write_vtu_series(shape: ModeShape, folder, *, frames: int = 24, stem: str = "mode") -> list[Path]:
    """Write ``{stem}_disc_###.vtu`` + ``{stem}_disc.pvd`` and ``{stem}_mesh_###.vtu`` + ``{stem}_mesh.pvd`` into *folder*.

    Parts the mode lacks (a disc for an FE brake, a mesh without node coordinates) are not
    written. Returns the paths written, the ``.pvd`` last of each part.
    """
    if int(frames) < 1:
        raise ParameterError(f"frames: expected at least 1 but found {frames}")
    folder = Path(folder)
    out = []
    if shape.disc is not None:
        points, quads, u = disc_points(shape)
        out += _series(folder, f"{stem}_disc", points, [("quad", quads)], u, frames)
    if shape.mesh is not None:
        m = shape.mesh
        cells = [("hexahedron", m.elements)] if m.elements is not None else [("vertex", np.arange(len(m.xyz))[:, None])]
        out += _series(folder, f"{stem}_mesh", m.xyz, cells, m.u, frames)
    return out

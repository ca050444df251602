"""A 3-D solid model of the top-hat disc (scikit-fem), the independent check of the axisymmetric modes.

No Fourier harmonic is assumed: the cross-section of :class:`~squeal.disc.axisymmetric.TopHatDisc`
is revolved into quadratic hexahedra (:func:`solid_3d_frequencies`), and
:func:`solid_3d_comparison` pairs its modes with the axisymmetric ones of the same l. Needs
scikit-fem (the ``test`` extra), imported when a model is built.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse.linalg as spla

from ..errors import ParameterError
from .axisymmetric import AxisymmetricModes, TopHatDisc

__all__ = ["solid_3d_frequencies", "solid_3d_comparison"]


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

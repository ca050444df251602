"""Interface patches and the averaged (RBE3-like) interface springs built on them.

This module holds the 2x2 Gauss rule on element faces, :class:`InterfacePatch` (the area and
first-moment weights of the two faces of a patch), the construction of a patch from the faces
of two solids (matching faces, or by mortar projection where the meshes do not match), the
rigid-body fields of a patch frame, the columns ``g_k`` of a spring's unit matrix
``K_j = sum_k g_k g_k^T`` and the low-rank factor of a spring matrix (:func:`low_rank_factor`,
:func:`spring_factor`). The patches of the reference brake are cut by
:func:`squeal.stationary.brake_mesh.brake_mesh`; its springs, their directions and values are
in :mod:`squeal.stationary.brake`.

Averaged springs
----------------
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
``squeal.stationary.brake.ReferenceBrake.spring_factors``) instead of all patch DOFs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sps

from . import spring_coordinates
from .model import SpringTerm

__all__ = ["InterfacePatch", "low_rank_factor", "spring_factor"]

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
    return spring_coordinates.low_rank_factor(matrix, tol=tol, max_support=max_block)


def spring_factor(spring: SpringTerm, tol: float = 1e-10):
    """``(G, w)`` with ``spring.matrix ~= G diag(w) G^T`` (:func:`low_rank_factor` of its matrix)."""
    return low_rank_factor(spring.matrix, tol)


def _spring_factor_columns(patches, directions, fields, n_full) -> sps.csc_matrix:
    return sps.hstack([_patch_columns(p, directions, fields, n_full) for p in patches]).tocsc()

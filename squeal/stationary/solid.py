"""Vectorised 8-node hexahedral solid elements (numpy), for the stationary brake components.

Two element formulations share one kernel:

``"hex8i"`` (default)
    Trilinear hexahedron with the three Wilson incompatible bubble modes ``1 - xi^2``,
    ``1 - eta^2``, ``1 - zeta^2`` per displacement component, in the Taylor-Beresford-Wilson
    form (bubble derivatives evaluated with the centre Jacobian and weighted by
    ``det J0 / det J``), statically condensed per element. It passes the patch test on distorted
    meshes and is exact for pure bending of rectangular elements, so one element through the
    thickness of a back plate bends correctly (the plain trilinear element locks in shear there).
    This is the element commercial brake models mostly use (e.g. "C3D8I").
``"hex8"``
    Plain trilinear hexahedron, full 2x2x2 Gauss integration.

Both use 2x2x2 Gauss points; the mass matrix is the consistent one of the trilinear
functions (exact for parallelepipeds).

Conventions
-----------
- Local node order: the bottom face (zeta = -1) counter-clockwise seen from +zeta, then the top
  face: ``(-,-,-), (+,-,-), (+,+,-), (-,+,-), (-,-,+), (+,-,+), (+,+,+), (-,+,+)``.
- Voigt order ``(xx, yy, zz, yz, xz, xy)`` with engineering shear strains.
- Element DOFs are node-interleaved: ``[u0x, u0y, u0z, u1x, ...]``; a node ``a`` owns global
  DOFs ``3a, 3a + 1, 3a + 2``.
- Cartesian element matrices can be turned into per-node cylindrical components
  (r, theta, z about the z axis) by :func:`rotate_to_cylindrical`: with ``u_cart = T u_cyl``
  (``T`` block diagonal of the nodal rotations) the matrices become ``T^T K T``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sps

from ..errors import ParameterError
from ..errors import nearest

__all__ = [
    "ELEMENT_KINDS",
    "HEX_CORNERS",
    "HEX_FACES",
    "isotropic",
    "orthotropic",
    "bond_matrix",
    "rotate_constitutive",
    "cylindrical_axes",
    "element_matrices",
    "element_stress",
    "jacobian_determinants",
    "rotate_to_cylindrical",
    "assemble",
    "box_mesh",
    "boundary_faces",
    "face_nodal_areas",
    "cylindrical_transform",
]

ELEMENT_KINDS = ("hex8i", "hex8")

#: Natural coordinates of the 8 corner nodes.
HEX_CORNERS = np.array(
    [[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1], [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]],
    dtype=float,
)

#: The six faces, each ordered counter-clockwise seen from outside the element.
HEX_FACES = np.array(
    [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]],
    dtype=int,
)

_G = 1.0 / np.sqrt(3.0)
_GAUSS = HEX_CORNERS * _G  # the 2x2x2 Gauss points (weights 1)


def _shape(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Trilinear shape functions N (g, 8) and their natural derivatives dN (g, 8, 3) at points xi (g, 3)."""
    xi = np.atleast_2d(xi)
    c = HEX_CORNERS
    f = 1.0 + xi[:, None, :] * c[None, :, :]  # (g, 8, 3)
    N = 0.125 * f.prod(axis=2)
    dN = np.empty(f.shape)
    dN[..., 0] = 0.125 * c[:, 0] * f[..., 1] * f[..., 2]
    dN[..., 1] = 0.125 * c[:, 1] * f[..., 0] * f[..., 2]
    dN[..., 2] = 0.125 * c[:, 2] * f[..., 0] * f[..., 1]
    return N, dN


_N_G, _DN_G = _shape(_GAUSS)
_N_0, _DN_0 = _shape(np.zeros((1, 3)))
# Natural derivatives of the bubbles 1 - xi_m^2 at the Gauss points: (g, 3 modes, 3 directions).
_DP_G = np.zeros((8, 3, 3))
for _m in range(3):
    _DP_G[:, _m, _m] = -2.0 * _GAUSS[:, _m]


# ---------------------------------------------------------------------------------------- materials
def isotropic(E: float, nu: float) -> np.ndarray:
    """6x6 isotropic elasticity matrix (Voigt, engineering shear)."""
    if not E > 0 or not -1.0 < nu < 0.5:
        raise ParameterError(f"isotropic material needs E > 0 and -1 < nu < 0.5 but found E={E}, nu={nu}")
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    mu = E / (2 * (1 + nu))
    D = np.zeros((6, 6))
    D[:3, :3] = lam
    D[np.arange(3), np.arange(3)] += 2 * mu
    D[np.arange(3, 6), np.arange(3, 6)] = mu
    return D


def orthotropic(E1, E2, E3, nu12, nu13, nu23, G12, G13, G23) -> np.ndarray:
    """6x6 orthotropic elasticity matrix in its material axes 1, 2, 3 (Voigt 11, 22, 33, 23, 13, 12).

    ``nu_ij`` is the contraction in j under stress in i (``eps_j = -nu_ij sigma_i / E_i``); the
    other ratios follow from symmetry ``nu_ji = nu_ij E_j / E_i``. Refused if not positive definite.
    """
    S = np.zeros((6, 6))
    S[0, 0], S[1, 1], S[2, 2] = 1 / E1, 1 / E2, 1 / E3
    S[0, 1] = S[1, 0] = -nu12 / E1
    S[0, 2] = S[2, 0] = -nu13 / E1
    S[1, 2] = S[2, 1] = -nu23 / E2
    S[3, 3], S[4, 4], S[5, 5] = 1 / G23, 1 / G13, 1 / G12
    w = np.linalg.eigvalsh(S)
    if not np.all(w > 0):
        raise ParameterError(
            f"orthotropic material is not positive definite (E = {E1:g}, {E2:g}, {E3:g}; nu = {nu12}, {nu13}, {nu23})"
        )
    D = np.linalg.inv(S)
    return 0.5 * (D + D.T)


_VOIGT = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))


def bond_matrix(R: np.ndarray) -> np.ndarray:
    """Stress transformation (Bond) matrix M with ``sigma_global = M sigma_material`` (Voigt).

    R (..., 3, 3): columns are the material axes written in global components. The strain
    (engineering) transforms as ``eps_material = M^T eps_global``, so ``D_global = M D M^T``.
    """
    R = np.asarray(R, dtype=float)
    M = np.empty(R.shape[:-2] + (6, 6))
    for I, (i, j) in enumerate(_VOIGT):
        for K, (k, l) in enumerate(_VOIGT):
            if k == l:
                M[..., I, K] = R[..., i, k] * R[..., j, k]
            else:
                M[..., I, K] = R[..., i, k] * R[..., j, l] + R[..., i, l] * R[..., j, k]
    return M


def rotate_constitutive(D: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``M D M^T``: a material matrix given in axes R (..., 3, 3) (columns) to global axes."""
    M = bond_matrix(R)
    return M @ D @ np.swapaxes(M, -1, -2)


def cylindrical_axes(theta: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotations whose columns are e_r, e_theta, e_z at angles theta (rad)."""
    theta = np.asarray(theta, dtype=float).ravel()
    c, s = np.cos(theta), np.sin(theta)
    R = np.zeros((theta.size, 3, 3))
    R[:, 0, 0], R[:, 1, 0] = c, s
    R[:, 0, 1], R[:, 1, 1] = -s, c
    R[:, 2, 2] = 1.0
    return R


# ---------------------------------------------------------------------------------------- elements
def _check_kind(kind: str) -> None:
    if kind not in ELEMENT_KINDS:
        raise ParameterError(f"element kind '{kind}' is not one of {ELEMENT_KINDS}{nearest(kind, ELEMENT_KINDS)}")


def jacobian_determinants(X: np.ndarray) -> np.ndarray:
    """det J at the 8 Gauss points and the centre, (ne, 9); all > 0 for a valid mesh."""
    X = np.asarray(X, dtype=float)
    J = np.einsum("gai,eaj->egij", np.concatenate([_DN_G, _DN_0]), X)
    return np.linalg.det(J)


def _gradients(X: np.ndarray, kind: str):
    """Cartesian gradients of the 8 (+3 bubble) functions at the Gauss points and det J * w.

    Returns dNx (ne, 8g, nf, 3) with nf = 8 or 11, and wdet (ne, 8g).
    """
    J = np.einsum("gai,eaj->egij", _DN_G, X)  # J[e,g,i,j] = d x_j / d xi_i
    det = np.linalg.det(J)
    if np.any(det <= 0):
        bad = np.unique(np.nonzero(det <= 0)[0])
        raise ParameterError(f"{bad.size} hexahedra have a non-positive Jacobian (first: element {bad[0]})")
    Jinv = np.linalg.inv(J)
    dNx = np.einsum("egji,gai->egaj", Jinv, _DN_G)
    if kind == "hex8i":
        J0 = np.einsum("ai,eaj->eij", _DN_0[0], X)
        det0 = np.linalg.det(J0)
        J0inv = np.linalg.inv(J0)
        dPx = np.einsum("eji,gmi->egmj", J0inv, _DP_G) * (det0[:, None] / det)[:, :, None, None]
        dNx = np.concatenate([dNx, dPx], axis=2)
    return dNx, det  # Gauss weights are 1


def _strain_matrix(dNx: np.ndarray) -> np.ndarray:
    """B (ne, g, 6, 3 nf) from gradients (ne, g, nf, 3)."""
    ne, ng, nf, _ = dNx.shape
    B = np.zeros((ne, ng, 6, nf, 3))
    dx, dy, dz = dNx[..., 0], dNx[..., 1], dNx[..., 2]
    B[:, :, 0, :, 0] = dx
    B[:, :, 1, :, 1] = dy
    B[:, :, 2, :, 2] = dz
    B[:, :, 3, :, 1] = dz
    B[:, :, 3, :, 2] = dy
    B[:, :, 4, :, 0] = dz
    B[:, :, 4, :, 2] = dx
    B[:, :, 5, :, 0] = dy
    B[:, :, 5, :, 1] = dx
    return B.reshape(ne, ng, 6, 3 * nf)


def _per_element(D: np.ndarray, ne: int) -> np.ndarray:
    D = np.asarray(D, dtype=float)
    if D.shape == (6, 6):
        return np.broadcast_to(D, (ne, 6, 6))
    if D.shape != (ne, 6, 6):
        raise ParameterError(f"constitutive matrices: expected (6, 6) or ({ne}, 6, 6) but found {D.shape}")
    return D


def element_matrices(X, D, rho=None, kind: str = "hex8i", chunk: int = 4000):
    """Element stiffness (and mass) matrices of hexahedra, vectorised.

    Parameters
    ----------
    X : (ne, 8, 3) node coordinates (m).
    D : (6, 6) or (ne, 6, 6) elasticity matrices in global Cartesian axes (Pa).
    rho : None, float or (ne,) densities (kg/m^3); None skips the mass matrices.
    kind : ``"hex8i"`` or ``"hex8"``.

    Returns
    -------
    Ke : (ne, 24, 24), Me : (ne, 24, 24) or None
    """
    _check_kind(kind)
    X = np.asarray(X, dtype=float)
    if X.ndim != 3 or X.shape[1:] != (8, 3):
        raise ParameterError(f"element coordinates: expected (ne, 8, 3) but found {X.shape}")
    ne = X.shape[0]
    D = _per_element(D, ne)
    Ke = np.empty((ne, 24, 24))
    Me = None
    if rho is not None:
        rho = np.broadcast_to(np.asarray(rho, dtype=float), (ne,))
        Me = np.empty((ne, 24, 24))
    for s in range(0, ne, chunk):
        e = slice(s, min(s + chunk, ne))
        dNx, wdet = _gradients(X[e], kind)
        B = _strain_matrix(dNx)  # (m, g, 6, nd)
        m, ng, _, nd = B.shape
        DB = np.matmul(D[e][:, None], B) * wdet[:, :, None, None]
        Bt = B.transpose(0, 3, 1, 2).reshape(m, nd, ng * 6)
        Kf = np.matmul(Bt, DB.reshape(m, ng * 6, nd))
        if kind == "hex8i":
            Kuu, Kua, Kaa = Kf[:, :24, :24], Kf[:, :24, 24:], Kf[:, 24:, 24:]
            Kf = Kuu - np.matmul(Kua, np.linalg.solve(Kaa, np.swapaxes(Kua, 1, 2)))
        Ke[e] = 0.5 * (Kf + np.swapaxes(Kf, 1, 2))
        if Me is not None:
            ms = np.einsum("ga,gb,eg->eab", _N_G, _N_G, wdet) * rho[e][:, None, None]
            Mf = np.zeros((m, 8, 3, 8, 3))
            for i in range(3):
                Mf[:, :, i, :, i] = ms
            Me[e] = Mf.reshape(m, 24, 24)
    return Ke, Me


def element_stress(X, D, u, kind: str = "hex8i") -> np.ndarray:
    """Stresses (ne, 8 Gauss points, 6) of elements with nodal displacements u (ne, 24) (Cartesian).

    For ``hex8i`` the bubble amplitudes are recovered from the condensation
    ``alpha = -Kaa^-1 Kau u``.
    """
    _check_kind(kind)
    X = np.asarray(X, dtype=float)
    ne = X.shape[0]
    D = _per_element(D, ne)
    u = np.asarray(u, dtype=float).reshape(ne, 24)
    dNx, wdet = _gradients(X, kind)
    B = _strain_matrix(dNx)
    if kind == "hex8i":
        DB = np.matmul(D[:, None], B) * wdet[:, :, None, None]
        Ga = B[..., 24:]
        Kaa = np.einsum("egki,egkj->eij", Ga, DB[..., 24:])
        Kau = np.einsum("egki,egkj->eij", Ga, DB[..., :24])
        alpha = -np.linalg.solve(Kaa, np.einsum("eij,ej->ei", Kau, u)[..., None])[..., 0]
        q = np.concatenate([u, alpha], axis=1)
    else:
        q = u
    eps = np.einsum("egkj,ej->egk", B, q)
    return np.einsum("ekl,egl->egk", D, eps)


def rotate_to_cylindrical(Ae: np.ndarray, theta_nodes: np.ndarray) -> np.ndarray:
    """``T_e^T A_e T_e`` for element matrices (ne, 24, 24) with nodal angles theta_nodes (ne, 8)."""
    ne = Ae.shape[0]
    R = cylindrical_axes(np.asarray(theta_nodes).ravel()).reshape(ne, 8, 3, 3)
    A5 = Ae.reshape(ne, 8, 3, 8, 3)
    tmp = np.einsum("eakbl,eblj->eakbj", A5, R, optimize=True)
    out = np.einsum("eaki,eakbj->eaibj", R, tmp, optimize=True)
    return out.reshape(ne, 24, 24)


def assemble(conn: np.ndarray, Ae: np.ndarray, n_nodes: int, chunk: int = 6000) -> sps.csr_matrix:
    """Sparse (3 n_nodes, 3 n_nodes) sum of element matrices Ae (ne, 24, 24) on connectivity conn (ne, 8)."""
    conn = np.asarray(conn, dtype=np.int64)
    ne = conn.shape[0]
    dofs = (3 * conn[:, :, None] + np.arange(3)[None, None, :]).reshape(ne, 24)
    n = 3 * n_nodes
    A = sps.csr_matrix((n, n))
    for s in range(0, ne, chunk):
        e = slice(s, min(s + chunk, ne))
        d = dofs[e]
        rows = np.broadcast_to(d[:, :, None], Ae[e].shape).ravel()
        cols = np.broadcast_to(d[:, None, :], Ae[e].shape).ravel()
        A = A + sps.coo_matrix((Ae[e].ravel(), (rows, cols)), shape=(n, n)).tocsr()
    A.sum_duplicates()
    return A


def cylindrical_transform(theta: np.ndarray) -> sps.csr_matrix:
    """Sparse block-diagonal T (3n, 3n) with ``u_cart = T u_cyl`` for nodes at angles theta."""
    R = cylindrical_axes(theta)
    n = R.shape[0]
    base = 3 * np.arange(n)
    rows = (base[:, None, None] + np.arange(3)[None, :, None]) + np.zeros((1, 1, 3), dtype=int)
    cols = (base[:, None, None] + np.arange(3)[None, None, :]) + np.zeros((1, 3, 1), dtype=int)
    return sps.csr_matrix((R.ravel(), (rows.ravel(), cols.ravel())), shape=(3 * n, 3 * n))


# ---------------------------------------------------------------------------------------- meshes
def box_mesh(x, y, z) -> tuple[np.ndarray, np.ndarray]:
    """Structured hexahedral mesh of the box with grid coordinates x, y, z (1-D, increasing).

    Returns nodes (N, 3) with node index ``i + nx (j + ny k)`` and conn (ne, 8).
    """
    x, y, z = (np.asarray(v, dtype=float) for v in (x, y, z))
    nx, ny, nz = x.size, y.size, z.size
    Z, Y, X = np.meshgrid(z, y, x, indexing="ij")
    nodes = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    idx = np.arange(nx * ny * nz).reshape(nz, ny, nx)
    c = [idx[:-1, :-1, :-1], idx[:-1, :-1, 1:], idx[:-1, 1:, 1:], idx[:-1, 1:, :-1],
         idx[1:, :-1, :-1], idx[1:, :-1, 1:], idx[1:, 1:, 1:], idx[1:, 1:, :-1]]
    conn = np.stack([a.ravel() for a in c], axis=1)
    return nodes, conn


def boundary_faces(conn: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Faces that belong to one element only: (nf, 4) node indices (outward, counter-clockwise)
    and the owning element of each."""
    conn = np.asarray(conn)
    faces = conn[:, HEX_FACES].reshape(-1, 4)
    owner = np.repeat(np.arange(conn.shape[0]), 6)
    key = np.sort(faces, axis=1)
    _, inv, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    once = counts[inv.ravel()] == 1
    return faces[once], owner[once]


def face_nodal_areas(nodes: np.ndarray, faces: np.ndarray, n_nodes: int | None = None) -> np.ndarray:
    """Consistent nodal areas ``A_a = integral of N_a dA`` over bilinear quadrilateral faces (m^2).

    Returns an array over all nodes (zero for nodes on none of the faces); a uniform traction
    p gives the consistent nodal forces ``p A_a``.
    """
    nodes = np.asarray(nodes, dtype=float)
    faces = np.asarray(faces, dtype=int)
    n_nodes = nodes.shape[0] if n_nodes is None else n_nodes
    g = np.array([[-_G, -_G], [_G, -_G], [_G, _G], [-_G, _G]])
    c = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)
    f = 1.0 + g[:, None, :] * c[None, :, :]
    N = 0.25 * f.prod(axis=2)  # (4g, 4)
    dN = np.stack([0.25 * c[:, 0] * f[..., 1], 0.25 * c[:, 1] * f[..., 0]], axis=2)  # (4g, 4, 2)
    P = nodes[faces]  # (nf, 4, 3)
    t = np.einsum("gai,fak->fgik", dN, P)  # (nf, g, 2, 3)
    dA = np.linalg.norm(np.cross(t[:, :, 0], t[:, :, 1]), axis=2)  # (nf, g)
    local = np.einsum("ga,fg->fa", N, dA)
    return np.bincount(faces.ravel(), weights=local.ravel(), minlength=n_nodes)

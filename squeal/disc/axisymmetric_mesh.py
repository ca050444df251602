"""The cross-section mesh of the axisymmetric disc and its per-nodal-diameter operators.

The r-z cross-section of a :class:`~squeal.disc.axisymmetric.TopHatDisc` is meshed with
9-node (biquadratic Lagrange) quadrilaterals (:class:`AxisymmetricMesh`): a tensor grid of the
breakpoints of the geometry with the active cells marked, so neighbouring parts always share
nodes. For the Fourier form of :mod:`squeal.disc.axisymmetric` with ``n = |l|`` nodal diameters
the strains of the family are (engineering shears, Voigt order rr, theta-theta, zz, rz, r-theta,
theta-z)::

    e_rr = U_r,  e_tt = (U + n V)/r,  e_zz = W_z,  g_rz = U_z + W_r,
    g_rt = V_r - V/r - n U/r,  g_tz = V_z - n W/r

times cos or sin, so ``K_n = K0 + n K1 + n^2 K2`` is assembled once per mesh
(:meth:`AxisymmetricMesh.operators`, with the springs or fixed DOFs of the disc's
:class:`~squeal.disc.axisymmetric.HubSupport` on the support segment), and every family n is
the symmetric eigenproblem ``K_n x = omega^2 M x``.

The mesh's re-entrant corners (ring-wall, wall-flange) carry the usual elastic corner
singularity: there the frequencies converge more slowly than the h^4 of smooth modes, which a
plain annulus shows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from ..errors import ParameterError

__all__ = ["AxisymmetricMesh", "subdivide"]

_KIND_COMPONENT = {"out_of_plane": 2, "in_plane_radial": 0, "in_plane_tangential": 1}
_GX, _GW = np.polynomial.legendre.leggauss(4)


def subdivide(breaks: list[float], size: float, min_elements: int) -> np.ndarray:
    """Element edges: each interval of *breaks* cut into max(min_elements, ceil(length / size)) equal parts."""
    edges = [breaks[0]]
    for x0, x1 in zip(breaks[:-1], breaks[1:]):
        m = max(min_elements, int(math.ceil((x1 - x0) / size - 1e-9)))
        edges.extend(np.linspace(x0, x1, m + 1)[1:])
    return np.array(edges)


def _lagrange2(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """1-D quadratic Lagrange functions on nodes -1, 0, 1 and their derivatives: (3, len x) each."""
    x = np.asarray(x, dtype=float)
    L = np.array([0.5 * x * (x - 1.0), 1.0 - x**2, 0.5 * x * (x + 1.0)])
    dL = np.array([x - 0.5, -2.0 * x, x + 0.5])
    return L, dL


@dataclass(frozen=True)
class AxisymmetricMesh:
    """Biquadratic (9-node) mesh of a cross-section on a tensor grid.

    Attributes
    ----------
    r_edges, z_edges : ndarray
        Element edges of the grid (m); node lines are these and their midpoints.
    active : ndarray of bool, shape (len(r_edges) - 1, len(z_edges) - 1)
        Cells of the cross-section.
    node_id : ndarray of int, shape (2 nr + 1, 2 nz + 1)
        Node number at each grid node line pair, -1 where unused.
    r, z : ndarray
        Node coordinates (m).
    elements : ndarray of int, shape (n_elements, 9)
        Nodes of each element, local order 3 i + j for r-index i and z-index j (0, 1, 2).
    support_nodes : ndarray of int
        Nodes on the support segment, ordered in z.
    support : tuple
        (r, z0, z1) of the support segment (m).
    """

    r_edges: np.ndarray
    z_edges: np.ndarray
    active: np.ndarray
    node_id: np.ndarray
    r: np.ndarray
    z: np.ndarray
    elements: np.ndarray
    support_nodes: np.ndarray
    support: tuple

    @classmethod
    def from_grid(cls, r_edges, z_edges, rects, support) -> "AxisymmetricMesh":
        r_edges, z_edges = np.asarray(r_edges, float), np.asarray(z_edges, float)
        rc, zc = 0.5 * (r_edges[1:] + r_edges[:-1]), 0.5 * (z_edges[1:] + z_edges[:-1])
        active = np.zeros((rc.size, zc.size), dtype=bool)
        for r0, r1, z0, z1 in rects:
            active |= ((rc > r0) & (rc < r1))[:, None] & ((zc > z0) & (zc < z1))[None, :]
        rn = np.empty(2 * rc.size + 1)
        rn[0::2], rn[1::2] = r_edges, rc
        zn = np.empty(2 * zc.size + 1)
        zn[0::2], zn[1::2] = z_edges, zc
        ci, cj = np.nonzero(active)
        li, lj = np.divmod(np.arange(9), 3)
        gi = 2 * ci[:, None] + li[None, :]
        gj = 2 * cj[:, None] + lj[None, :]
        used = np.zeros((rn.size, zn.size), dtype=bool)
        used[gi, gj] = True
        node_id = -np.ones(used.shape, dtype=int)
        node_id[used] = np.arange(int(used.sum()))
        ii, jj = np.nonzero(used)
        elements = node_id[gi, gj]
        rs, z0, z1 = support
        col = int(np.argmin(np.abs(rn - rs)))
        rows = np.flatnonzero((zn >= z0 - 1e-12) & (zn <= z1 + 1e-12))
        sup = node_id[col, rows]
        if np.any(sup < 0) or abs(rn[col] - rs) > 1e-9:
            raise ParameterError(f"support line r = {rs} m is not a node line of the mesh")
        return cls(r_edges, z_edges, active, node_id, rn[ii], zn[jj], elements, sup, (float(rs), float(z0), float(z1)))

    @property
    def n_nodes(self) -> int:
        return self.r.size

    @property
    def n_elements(self) -> int:
        return self.elements.shape[0]

    def cell_moments(self) -> np.ndarray:
        """int r dr dz of every active cell (m^3 / rad)."""
        ci, cj = np.nonzero(self.active)
        dr, dz = np.diff(self.r_edges)[ci], np.diff(self.z_edges)[cj]
        rc = 0.5 * (self.r_edges[ci] + self.r_edges[ci + 1])
        return rc * dr * dz

    def refined(self, disc) -> "AxisymmetricMesh":
        """Every element split in four (the mesh of half the size, same topology) of *disc* (a TopHatDisc)."""
        def halve(e):
            out = np.empty(2 * e.size - 1)
            out[0::2], out[1::2] = e, 0.5 * (e[1:] + e[:-1])
            return out
        return AxisymmetricMesh.from_grid(halve(self.r_edges), halve(self.z_edges), disc.rectangles(), disc.support_line())

    def locate(self, r, z) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Element node lists and local coordinates (xi, eta) of points (r, z) in the cross-section."""
        r, z = np.broadcast_arrays(np.atleast_1d(np.asarray(r, float)), np.atleast_1d(np.asarray(z, float)))
        tol = 1e-9 * (self.r_edges[-1] - self.r_edges[0])
        if np.any((r < self.r_edges[0] - tol) | (r > self.r_edges[-1] + tol) | (z < self.z_edges[0] - tol) | (z > self.z_edges[-1] + tol)):
            raise ParameterError("points (r, z) must lie in the disc's cross-section")
        ci = np.clip(np.searchsorted(self.r_edges, r, side="right") - 1, 0, self.r_edges.size - 2)
        cj = np.clip(np.searchsorted(self.z_edges, z, side="right") - 1, 0, self.z_edges.size - 2)
        # on a cell boundary next to an inactive cell, take the active neighbour
        for _ in range(2):
            bad = ~self.active[ci, cj]
            if not bad.any():
                break
            for di, dj in ((-1, 0), (0, -1), (-1, -1)):
                ti, tj = np.clip(ci + di, 0, None), np.clip(cj + dj, 0, None)
                near_r = np.isclose(r, self.r_edges[ci], atol=tol) if di else True
                near_z = np.isclose(z, self.z_edges[cj], atol=tol) if dj else True
                swap = bad & near_r & near_z & self.active[ti, tj]
                ci, cj = np.where(swap, ti, ci), np.where(swap, tj, cj)
                bad = ~self.active[ci, cj]
        if np.any(~self.active[ci, cj]):
            raise ParameterError("points (r, z) must lie in the disc's cross-section")
        xi = 2 * (r - self.r_edges[ci]) / (self.r_edges[ci + 1] - self.r_edges[ci]) - 1
        eta = 2 * (z - self.z_edges[cj]) / (self.z_edges[cj + 1] - self.z_edges[cj]) - 1
        li, lj = np.divmod(np.arange(9), 3)
        nodes = self.node_id[2 * ci[:, None] + li[None, :], 2 * cj[:, None] + lj[None, :]]
        return nodes, xi, eta

    def shape_functions(self, xi, eta) -> np.ndarray:
        """The 9 biquadratic functions at local points: shape (n_points, 9)."""
        Lx, _ = _lagrange2(xi)
        Ly, _ = _lagrange2(eta)
        li, lj = np.divmod(np.arange(9), 3)
        return (Lx[li] * Ly[lj]).T

    def operators(self, disc) -> "_Operators":
        """The assembled matrices of *disc* (a TopHatDisc: material, support, ring radius) on this mesh."""
        return _Operators.build(self, disc)

    def gauss_points(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(element index, xi, eta, weight * |J| * r) of a 4 x 4 Gauss rule per element (for int f r dr dz)."""
        ci, cj = np.nonzero(self.active)
        dr, dz = np.diff(self.r_edges)[ci], np.diff(self.z_edges)[cj]
        xg, yg = np.meshgrid(_GX, _GX, indexing="ij")
        wg = np.outer(_GW, _GW).ravel()
        xg, yg = xg.ravel(), yg.ravel()
        rq = self.r_edges[ci][:, None] + 0.5 * (xg[None, :] + 1) * dr[:, None]
        w = wg[None, :] * (0.25 * dr * dz)[:, None] * rq
        e = np.repeat(np.arange(ci.size), xg.size)
        return e, np.tile(xg, ci.size), np.tile(yg, ci.size), w.ravel()


@dataclass(frozen=True)
class _Operators:
    """K_n = K0 + n K1 + n^2 K2 and M on the free DOFs (node-interleaved U, V, W)."""

    mesh: AxisymmetricMesh
    K0: sps.csr_matrix
    K1: sps.csr_matrix
    K2: sps.csr_matrix
    M: sps.csr_matrix
    Ms: sps.csr_matrix  # scalar mass (per node), full
    free: np.ndarray
    scale: float

    @classmethod
    def build(cls, mesh: AxisymmetricMesh, disc) -> "_Operators":
        E, nu, rho = disc.youngs_modulus, disc.poissons_ratio, disc.density
        lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
        D = np.zeros((6, 6))
        D[:3, :3] = lam
        D[np.arange(3), np.arange(3)] += 2 * mu
        D[3, 3] = D[4, 4] = D[5, 5] = mu
        ci, cj = np.nonzero(mesh.active)
        ne = ci.size
        dr, dz = np.diff(mesh.r_edges)[ci], np.diff(mesh.z_edges)[cj]
        Lx, dLx = _lagrange2(_GX)
        li, lj = np.divmod(np.arange(9), 3)
        # (9, q) on the 4 x 4 grid, q = 4 a + b
        N = (Lx[li][:, :, None] * Lx[lj][:, None, :]).reshape(9, -1)
        Nx = (dLx[li][:, :, None] * Lx[lj][:, None, :]).reshape(9, -1)
        Ny = (Lx[li][:, :, None] * dLx[lj][:, None, :]).reshape(9, -1)
        wq = np.outer(_GW, _GW).ravel()
        xq = np.repeat(_GX, 4)
        rq = mesh.r_edges[ci][:, None] + 0.5 * (xq[None, :] + 1) * dr[:, None]  # (e, q)
        Nr = Nx[None] * (2 / dr)[:, None, None]  # (e, 9, q)
        Nz = Ny[None] * (2 / dz)[:, None, None]
        Nor = N[None] / rq[:, None, :]
        B0 = np.zeros((ne, 16, 6, 27))
        B1 = np.zeros((ne, 16, 6, 27))
        U, V, W = slice(0, 27, 3), slice(1, 27, 3), slice(2, 27, 3)
        tq = lambda a: np.transpose(a, (0, 2, 1))  # noqa: E731 - (e, 9, q) -> (e, q, 9)
        B0[:, :, 0, U] = tq(Nr)
        B0[:, :, 1, U] = tq(Nor)
        B1[:, :, 1, V] = tq(Nor)
        B0[:, :, 2, W] = tq(Nz)
        B0[:, :, 3, U] = tq(Nz)
        B0[:, :, 3, W] = tq(Nr)
        B1[:, :, 4, U] = -tq(Nor)
        B0[:, :, 4, V] = tq(Nr) - tq(Nor)
        B0[:, :, 5, V] = tq(Nz)
        B1[:, :, 5, W] = -tq(Nor)
        wt = wq[None, :] * (0.25 * dr * dz)[:, None] * rq  # (e, q)
        DB0 = np.einsum("ij,eqjk->eqik", D, B0)
        DB1 = np.einsum("ij,eqjk->eqik", D, B1)
        k0 = np.einsum("eq,eqia,eqib->eab", wt, B0, DB0)
        k1 = np.einsum("eq,eqia,eqib->eab", wt, B0, DB1)
        k1 = k1 + np.transpose(k1, (0, 2, 1))
        k2 = np.einsum("eq,eqia,eqib->eab", wt, B1, DB1)
        ms = rho * np.einsum("eq,iq,jq->eij", wt, N, N)  # (e, 9, 9) scalar
        nn = mesh.n_nodes
        dofs = (3 * mesh.elements[:, :, None] + np.arange(3)[None, None, :]).reshape(ne, 27)
        rows = np.repeat(dofs, 27, axis=1).ravel()
        cols = np.tile(dofs, (1, 27)).ravel()
        def asm(ke):
            return sps.csr_matrix((ke.ravel(), (rows, cols)), shape=(3 * nn, 3 * nn))
        K0, K1, K2 = asm(k0), asm(k1), asm(k2)
        er = np.repeat(mesh.elements, 9, axis=1).ravel()
        ec = np.tile(mesh.elements, (1, 9)).ravel()
        Ms = sps.csr_matrix((ms.ravel(), (er, ec)), shape=(nn, nn))
        M = sps.kron(Ms, sps.identity(3), format="csr")
        # springs on the support segment: (k / L) r_s int N_i N_j dz per component
        rs, z0, z1 = mesh.support
        sn = mesh.support_nodes
        free = np.ones(3 * nn, dtype=bool)
        Ks = sps.csr_matrix((3 * nn, 3 * nn))
        edge_mass = np.zeros((sn.size, sn.size))
        Lg, _ = _lagrange2(_GX)
        m1 = np.einsum("q,iq,jq->ij", _GW, Lg, Lg)
        zs = mesh.z[sn]
        for s in range(0, sn.size - 2, 2):
            edge_mass[s:s + 3, s:s + 3] += 0.5 * (zs[s + 2] - zs[s]) * m1
        for c, k in enumerate(disc.support.stiffness()):
            if math.isinf(k):
                free[3 * sn + c] = False
            elif k > 0:
                d = 3 * sn + c
                Ks = Ks + sps.csr_matrix((((k / (z1 - z0)) * rs * edge_mass).ravel(),
                                          (np.repeat(d, sn.size), np.tile(d, sn.size))), shape=(3 * nn, 3 * nn))
        K0 = K0 + Ks
        sel = np.flatnonzero(free)
        pick = lambda A: A[sel][:, sel].tocsc()  # noqa: E731
        # frequency scale of the disc: omega^2 of a wave of the ring's size
        scale = E / (rho * disc.ring_outer_radius**2)
        return cls(mesh, pick(K0), pick(K1), pick(K2), pick(M), Ms, free, scale)

    def stiffness(self, n: int):
        return self.K0 + n * self.K1 + (n * n) * self.K2

    def family(self, n: int, count: int | None, max_frequency: float | None) -> tuple[np.ndarray, np.ndarray]:
        """omega^2 (ascending) and mass-normalised nodal amplitudes (modes, nodes, 3) of family n."""
        K, M = self.stiffness(n), self.M
        ndof = K.shape[0]
        # shift below zero: K - s M is positive definite even with rigid-body modes (free support)
        shift = -1e-4 * self.scale
        want = count if count is not None else 12
        inv = None
        while True:
            if ndof <= 400 or want >= ndof - 1:
                w2, Y = scipy.linalg.eigh(K.toarray(), M.toarray())
                w2, Y = w2[: min(want, ndof)], Y[:, : min(want, ndof)]
                done = True
            else:
                if inv is None:  # one factorisation per family, reused when more modes are wanted
                    op = spla.splu((K - shift * M).tocsc())
                    inv = spla.LinearOperator(K.shape, matvec=op.solve, dtype=float)
                w2, Y = spla.eigsh(K, k=want, M=M, sigma=shift, OPinv=inv, which="LM")
                o = np.argsort(w2)
                w2, Y = w2[o], Y[:, o]
                done = False
            if count is not None or max_frequency is None or w2[-1] >= max_frequency**2 or done:
                break
            want = min(2 * want, ndof - 1)
        X = np.zeros((w2.size, 3 * self.mesh.n_nodes))
        X[:, self.free] = Y.T
        # physical normalisation: 2 pi x^T M x = 1
        norms = np.einsum("mi,mi->m", X[:, self.free], (M @ Y).T)
        X /= np.sqrt(2 * math.pi * norms)[:, None]
        X = X.reshape(w2.size, self.mesh.n_nodes, 3)
        kinds = self.classify(X)
        for j in range(w2.size):
            c = _KIND_COMPONENT[kinds[j]]
            edge = np.isclose(self.mesh.r, self.mesh.r.max())
            s = X[j, edge, c].sum()
            if abs(s) < 1e-6 * np.abs(X[j, :, c]).max() * edge.sum():
                s = X[j, np.argmax(np.abs(X[j, :, c])), c]
            if s < 0:
                X[j] = -X[j]
        return w2, X

    def energy_shares(self, X: np.ndarray) -> np.ndarray:
        """Kinetic-energy shares of u_r, u_theta, u_z of modes X (modes, nodes, 3): (modes, 3)."""
        e = np.einsum("mnc,mnc->mc", X, np.stack([(self.Ms @ X[:, :, c].T).T for c in range(3)], axis=2))
        return e / e.sum(axis=1, keepdims=True)

    def classify(self, X: np.ndarray) -> np.ndarray:
        shares = self.energy_shares(X)
        names = np.array(["in_plane_radial", "in_plane_tangential", "out_of_plane"], dtype="<U19")
        return names[np.argmax(shares, axis=1)] if len(X) else np.zeros(0, dtype="<U19")

"""The generalised boundary coordinates of the interface springs (Craig-Bampton, ``boundary_springs="generalised"``).

A low-rank spring ``K_j = G_j diag(w_j) G_j^T`` touches every DOF of its patch; the generalised
boundary holds ``g = G^T x`` instead of those DOFs. This module holds the two steps that make
the coordinates (the derivation is in :mod:`squeal.stationary.reduction`, "Generalised
boundary"):

1. :func:`low_rank_factor`: the factor ``(G, w)`` of a spring matrix (dense ``eigh`` per
   connected block of its nonzero rows; a random sketch refuses a rank above ``max_rank``
   early, and decomposes a block too large for ``eigh``), and :func:`classify_springs`, which
   sorts springs into exact (rank at most ``max_spring_rank``) and projected ones.
2. :func:`generalised_coordinates`: the congruence ``x = P x'``, ``x' = [x without the pivots;
   g]`` (pivot DOFs by QR with column pivoting), as a :class:`GeneralisedCoordinates`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sps
from scipy.sparse import csgraph

from ..errors import ParameterError

__all__ = ["GeneralisedCoordinates", "classify_springs", "generalised_coordinates", "low_rank_factor", "nonzero_dofs"]


def nonzero_dofs(A: sps.spmatrix) -> np.ndarray:
    """Sorted indices of the rows and columns of the sparse *A* with a nonzero entry."""
    A = sps.coo_matrix(A)
    nz = A.data != 0
    return np.unique(np.concatenate([A.row[nz], A.col[nz]]))


# ------------------------------------------------------------------------------ low-rank springs
def _sketch_rank_exceeds(S: sps.csr_matrix, k: int, rng) -> bool:
    """True when the symmetric S has clearly more than k significant eigenvalues (random sketch).

    ``Y = S Omega`` with k + 5 Gaussian columns has rank min(rank S, k + 5) almost surely; the
    (k+1)-th singular value of Y above 1e-7 of the first proves rank S > k. A False only means
    "maybe not": the exact factorisation decides.
    """
    ns = S.shape[0]
    if ns <= k:
        return False
    Y = S @ rng.standard_normal((ns, min(ns, k + 5)))
    sv = scipy.linalg.svdvals(Y)
    return sv.size > k and sv[k] > 1e-7 * sv[0]


def _sketch_eigh(S: sps.csr_matrix, k: int, rng):
    """Eigenpairs of a symmetric S of rank <= k by a randomised range finder (exact up to rounding).

    Returns None when S is not captured by the sketch (its rank exceeds the sketch width).
    """
    ns = S.shape[0]
    width = min(ns, k + 10)
    Y = S @ rng.standard_normal((ns, width))
    Y = S @ Y  # one power step: the range of S^2 is that of S
    Q, _ = np.linalg.qr(Y)
    B = Q.T @ (S @ Q)
    lam, U = np.linalg.eigh(0.5 * (B + B.T))
    V = Q @ U
    X = rng.standard_normal((ns, 4))
    SX = S @ X
    res = SX - V @ (lam[:, None] * (V.T @ X))
    if np.linalg.norm(res) > 1e-8 * max(np.linalg.norm(SX), 1e-300):
        return None
    return lam, V


def low_rank_factor(matrix, tol: float = 1e-10, max_support: int = 2000, max_rank: int | None = None):
    """Low-rank factor of a symmetric positive semi-definite matrix: ``(G, w)``, ``matrix ~= G diag(w) G^T``.

    The matrix is restricted to its nonzero rows and columns and split into connected blocks
    (its sparsity graph: one block per patch of an averaged spring); each block is decomposed by
    a dense ``eigh`` and the eigenvalues above ``tol`` times the largest of the whole matrix are
    kept (the dropped part has a norm below ``tol * max(w)``). G is sparse (n x r), its columns
    orthonormal, each within one block; w > 0.

    Parameters
    ----------
    matrix : sparse or dense (n, n)
    tol : float
        Relative eigenvalue threshold.
    max_support : int
        Largest block decomposed densely. A larger block needs *max_rank* and is decomposed by a
        randomised range finder of width ``max_rank + 10`` (exact up to rounding when its rank
        fits, checked); without *max_rank* it is refused.
    max_rank : int, optional
        Return ``None`` as soon as the rank is found to exceed this (a random sketch of the
        whole matrix detects a high rank without decomposing it).

    Returns
    -------
    (G, w), or None when the rank exceeds *max_rank*.
    """
    A = sps.csr_matrix(matrix, dtype=float)
    n = A.shape[0]
    if A.shape != (n, n):
        raise ParameterError(f"low_rank_factor: expected a square matrix but found {A.shape}")
    A.eliminate_zeros()
    rows = nonzero_dofs(A)
    if rows.size == 0:
        return sps.csc_matrix((n, 0)), np.zeros(0)
    S = A[rows][:, rows]
    S = (0.5 * (S + S.T)).tocsr()
    rng = np.random.default_rng(20240601)
    if max_rank is not None and _sketch_rank_exceeds(S, int(max_rank), rng):
        return None
    ncomp, labels = csgraph.connected_components(S, directed=False)
    order = np.argsort(labels, kind="stable")
    bounds = np.searchsorted(labels[order], np.arange(ncomp + 1))
    lams, vecs, where = [], [], []
    for c in range(ncomp):
        loc = order[bounds[c] : bounds[c + 1]]
        block = S[loc][:, loc]
        if loc.size <= max_support:
            lam, V = scipy.linalg.eigh(block.toarray())
        else:
            if max_rank is None:
                raise ParameterError(
                    f"low_rank_factor: a connected block of {loc.size} rows exceeds the largest dense block "
                    f"(max_support, max_block in interface.low_rank_factor) = {max_support}; give max_rank (randomised factor) or raise it"
                )
            got = _sketch_eigh(block, int(max_rank), rng)
            if got is None:
                return None
            lam, V = got
        lams.append(lam)
        vecs.append(V)
        where.append(loc)
    top = max(float(lam.max()) for lam in lams)
    low = min(float(lam.min()) for lam in lams)
    if not top > 0:
        raise ParameterError("low_rank_factor: the matrix has no positive eigenvalue (not a positive semi-definite spring)")
    if low < -1e-8 * top:
        raise ParameterError(f"low_rank_factor: the matrix is not positive semi-definite (eigenvalues {low:.3g} .. {top:.3g})")
    r_idx, c_idx, vals, w = [], [], [], []
    col = 0
    for lam, V, loc in zip(lams, vecs, where):
        keep = np.flatnonzero(lam > tol * top)[::-1]  # descending
        if max_rank is not None and col + keep.size > max_rank:
            return None
        for k in keep:
            v = V[:, k]
            j = int(np.argmax(np.abs(v)))
            v = v if v[j] > 0 else -v  # deterministic sign
            nz = v != 0
            r_idx.append(rows[loc[nz]])
            c_idx.append(np.full(int(nz.sum()), col))
            vals.append(v[nz])
            w.append(lam[k])
            col += 1
    if col == 0:
        return sps.csc_matrix((n, 0)), np.zeros(0)
    G = sps.csc_matrix((np.concatenate(vals), (np.concatenate(r_idx), np.concatenate(c_idx))), shape=(n, col))
    return G, np.asarray(w, dtype=float)


# ------------------------------------------------------------------------------ coordinate change
@dataclass(frozen=True)
class GeneralisedCoordinates:
    """The coordinate change ``x = P x'``, ``x' = [x_rest; g]`` with ``g = B^T x``.

    Attributes
    ----------
    P : sparse csr (n, n)
    pivots : ndarray of int
        Full indices of the DOFs replaced by g, ascending (x' holds every other DOF).
    rest : ndarray of int
        Full indices of the kept DOFs, ascending: ``x'[:rest.size] = x[rest]``.
    g_columns : ndarray of int
        Columns of the stacked factor G that define g (``g_k = G[:, g_columns[k]]^T x``).
    H : sparse csc (n, R0)
        ``P^T G``: each column of G in the new coordinates, nonzero on g and physical rows only.
    max_error : float
        ``max |P^T G - H|`` relative to ``max |G|`` (rounding).
    """

    P: sps.csr_matrix
    pivots: np.ndarray
    rest: np.ndarray
    g_columns: np.ndarray
    H: sps.csc_matrix
    max_error: float

    @property
    def n_g(self) -> int:
        return int(self.g_columns.size)

    def position(self, full_idx) -> np.ndarray:
        """x' index of non-pivot full DOFs."""
        pos = np.searchsorted(self.rest, full_idx)
        if np.any(pos >= self.rest.size) or np.any(self.rest[np.minimum(pos, self.rest.size - 1)] != full_idx):
            raise ParameterError("position: a pivot DOF has no x' index")
        return pos


def generalised_coordinates(G, physical, rank_rtol: float = 1e-8, cond_limit: float = 1e10) -> GeneralisedCoordinates:
    """The coordinate change of the generalised Craig-Bampton boundary.

    See :mod:`squeal.stationary.reduction`, "Generalised boundary", step 2.

    Parameters
    ----------
    G : sparse (n, R0)
        The stacked factors of the exact springs.
    physical : bool array (n,) or index array
        DOFs that must stay physical (contacts, extra boundary): never pivots.
    rank_rtol : float
        Relative threshold on the pivoted-QR diagonal for linear dependence.
    cond_limit : float
        Largest condition number accepted for a pivot block ``G_piv``.
    """
    G = sps.csc_matrix(G, dtype=float)
    G.eliminate_zeros()
    n, R0 = G.shape
    phys = np.zeros(n, dtype=bool)
    physical = np.asarray(physical)
    if physical.dtype == bool:
        phys[:] = physical
    else:
        phys[physical.astype(int)] = True
    scale = float(abs(G).max()) if G.nnz else 0.0
    piv_l, gcol_l = [], []
    P_r, P_c, P_v = [], [], []  # pivot rows of P: (full row, column key, value); key < 0: g column -1-col
    H_r, H_c, H_v = [], [], []  # H entries: row key (>= 0 full physical row, < 0: g of column -1-col)
    if R0:
        absG = abs(G)
        ncomp, lab = csgraph.connected_components((absG.T @ absG).tocsr(), directed=False)
        Gr = G.tocsr()
        order = np.argsort(lab, kind="stable")
        bounds = np.searchsorted(lab[order], np.arange(ncomp + 1))
        for c in range(ncomp):
            cols = np.sort(order[bounds[c] : bounds[c + 1]])
            sub = G[:, cols]
            rows = np.unique(sub.tocoo().row)
            Gc = Gr[rows][:, cols].toarray()  # (nr, m)
            cand = np.flatnonzero(~phys[rows])
            m = cols.size
            if cand.size:
                Gk = Gc[cand]
                _, Rr, perm = scipy.linalg.qr(Gk, mode="economic", pivoting=True)
                d = np.abs(np.diag(Rr))
                r = int(np.sum(d > rank_rtol * max(d[0], 1e-300))) if d.size else 0
            else:
                r = 0
            if r:
                indep = np.sort(perm[:r])
                Bk = Gk[:, indep]
                _, _, rp = scipy.linalg.qr(Bk.T, mode="economic", pivoting=True)
                pr = cand[rp[:r]]  # local rows of the pivots
                Bpiv = Gc[pr][:, indep]
                cond = np.linalg.cond(Bpiv)
                if not cond < cond_limit:
                    raise ParameterError(f"generalised coordinates: pivot block of condition {cond:.3g} (columns {cols[:5].tolist()}...)")
                Cc = np.linalg.solve(Bpiv, Gc[pr])  # (r, m): G_c = B C + D
                Cc[:, indep] = np.eye(r)
                D = Gc - Gc[:, indep] @ Cc
                if np.abs(D[cand]).max(initial=0.0) > 1e-8 * scale:
                    raise ParameterError(
                        "generalised coordinates: a spring column is not a combination of the kept ones plus a part on "
                        f"the physical boundary (residual {np.abs(D[cand]).max():.3g}); use boundary_springs='physical'"
                    )
                D[cand] = 0.0
                A = np.linalg.inv(Bpiv.T)  # x_piv = A (g - B_np^T x_np)
                npv = np.setdiff1d(np.arange(rows.size), pr)
                coef = -A @ Gc[npv][:, indep].T  # (r, |np|)
                prow = rows[pr]
                gkey = -1 - cols[indep]
                P_r.append(np.repeat(prow, r)), P_c.append(np.tile(gkey, r)), P_v.append(A.ravel())
                P_r.append(np.repeat(prow, npv.size)), P_c.append(np.tile(rows[npv], r)), P_v.append(coef.ravel())
                piv_l.append(prow)
                gcol_l.append(cols[indep])
                H_r.append(np.repeat(gkey, m)), H_c.append(np.tile(cols, r)), H_v.append(Cc.ravel())
            else:
                D = Gc
            pl = np.flatnonzero(phys[rows])
            if pl.size:
                H_r.append(np.repeat(rows[pl], m)), H_c.append(np.tile(cols, pl.size)), H_v.append(D[pl].ravel())

    def cat(parts, dt=float):
        return np.concatenate(parts).astype(dt) if parts else np.zeros(0, dtype=dt)

    pivots, g_cols = cat(piv_l, int), cat(gcol_l, int)
    ordg = np.argsort(g_cols)
    g_cols_sorted = g_cols[ordg]
    R = g_cols.size
    rest = np.setdiff1d(np.arange(n), pivots)
    xpos = np.full(n, -1, dtype=np.int64)
    xpos[rest] = np.arange(rest.size)
    gpos = np.full(R0, -1, dtype=np.int64)
    gpos[g_cols_sorted] = rest.size + np.arange(R)

    def key_to_col(key):
        key = np.asarray(key, dtype=np.int64)
        out = np.where(key >= 0, xpos[np.maximum(key, 0)], gpos[np.maximum(-1 - key, 0)])
        if np.any(out < 0):
            raise AssertionError("generalised coordinates: internal index error")
        return out

    pr_all, pc_all, pv_all = cat(P_r, int), key_to_col(cat(P_c, int)), cat(P_v)
    keep = pv_all != 0
    P = sps.csr_matrix(
        (np.concatenate([np.ones(rest.size), pv_all[keep]]), (np.concatenate([rest, pr_all[keep]]), np.concatenate([np.arange(rest.size), pc_all[keep]]))),
        shape=(n, n),
    )
    hr, hc, hv = key_to_col(cat(H_r, int)), cat(H_c, int), cat(H_v)
    keep = hv != 0
    H = sps.csc_matrix((hv[keep], (hr[keep], hc[keep])), shape=(n, R0))
    err = abs(P.T @ G - H).max() if R0 else 0.0
    max_error = float(err) / max(scale, 1e-300) if R0 else 0.0
    return GeneralisedCoordinates(P=P, pivots=np.sort(pivots), rest=rest, g_columns=g_cols_sorted, H=H, max_error=max_error)


def classify_springs(springs, max_spring_rank: int, tol: float, max_support: int):
    """(exact [(spring, G, w)], projected [spring]) for the generalised mode."""
    exact, projected = [], []
    for s in springs:
        f = low_rank_factor(s.matrix, tol=tol, max_support=max_support, max_rank=max_spring_rank)
        if f is None:
            projected.append(s)
        else:
            exact.append((s, f[0], f[1]))
    return exact, projected

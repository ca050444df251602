"""Craig-Bampton reduction of the stationary model with the interface springs kept separate.

Basis
-----
Partition the coordinates into boundary b (kept) and interior i. The basis is::

    x = T [x_b; q],   T = [[I, 0], [Psi, Phi]]   (rows in b, i order),
    Psi = -K_ii^{-1} K_ib          (static constraint modes),
    K_ii Phi = M_ii Phi Lambda     (fixed-interface modes, Phi^T M_ii Phi = I),

and the reduced matrices are ``T^T M T`` and ``T^T K T``.

Generalised boundary (``boundary_springs="generalised"``, the default)
------------------------------------------------------------------------
Area-averaged (RBE3-like) interface springs are low-rank: ``K_j = G_j diag(w_j) G_j^T`` with a
few columns per patch and direction, but every patch DOF has a nonzero row. Making all those
DOFs physical boundary DOFs gives thousands of boundary DOFs; instead the boundary holds the
*generalised* coordinates ``g = G^T x`` of the springs:

1. Each spring matrix is factorised, :func:`low_rank_factor` (dense ``eigh`` per connected block
   of its nonzero rows, eigenvalues above ``tol`` times the largest). A spring of rank at most
   ``max_spring_rank`` (default 24) is an **exact** spring; one of higher rank (the friction
   layer ``friction_layer_factor``: its whole element stiffness) is a **projected** spring.
2. The exact springs' columns are stacked, ``G`` (n x R). For every block of G (columns that
   share rows) R pivot DOFs are chosen among its rows, never a contact DOF or an extra boundary
   DOF (those stay physical), by QR with column pivoting on ``G[candidates].T``, so that
   ``G_piv`` (R x R) is well conditioned. The new coordinates are ``x' = [x without the pivots;
   g]``, ``x = P x'``: P is the identity on the other DOFs and the pivot rows are
   ``x_piv = G_piv^{-T} (g - G_rest^T x_rest)`` (sparse: R rows with patch-size entries). P is
   invertible, so ``(P^T K P, P^T M P)`` has the same eigenvalues as (K, M) (a congruence), and
   ``G^T P = [0, I]``: every exact spring acts on its own g coordinates only,
   ``P^T K_j P = E_g diag(w_j) E_g^T``, exactly. (Columns that are dependent on the candidate
   rows are combinations of the kept g plus a part on the physical boundary; still exact.)
3. Craig-Bampton on ``x'`` with the boundary = contact DOFs + g + extra DOFs. The exact springs
   live on b x b, so ``K_ii`` and ``K_ib`` do not depend on their values; neither do Psi, Phi and
   T, and ``T^T K_j T`` is their b x b block (T's boundary rows are ``[I, 0]``) for every value:
   changing an exact spring in the reduced model is the same as reducing the model rebuilt with
   the new value.
4. Projected springs are structural stiffness that the interior modes must see: they enter
   ``K_ii``, ``K_ib`` (and so Psi and Phi) at the model's current values and are reduced as
   ``T^T K_j T`` (dense). The reduced model keeps ``K_red(k) = K0_red + sum_j k_j K_j,red`` for
   every term (``K0_red = T^T K0 T``, without the projected springs), which is exact at the
   values used for the reduction and a Galerkin projection (Ritz: frequencies are upper bounds)
   at other values of a projected spring. The projection error grows with the change of the
   projected value and with the share of the structure the term covers (``tests/test_reduction.py``
   compares against the model reduced again at the new layer factor, which isolates the
   projection from the mode truncation). Reduce again for a large change of a projected term, or
   name it in ``physical_springs`` (its DOFs then join the boundary and it is exact).

The reduced model's coordinates are: the physical boundary DOFs (contacts and extra, ascending
full index), the g coordinates (node -1, direction ``"q"``, component ``"interface"``) and the
modal coordinates (node -1, ``"q"``, ``"modal"``). Its ``expansion`` is the full map back to the
original DOFs, ``P T`` (dense n_full x n_reduced), with ``full_mass``, ``full_stiffness`` (the
original K0) and ``full_dof_component``.

Physical boundary (``boundary_springs="physical"``)
----------------------------------------------------
The previous behaviour: the boundary holds every contact-node DOF, every DOF with a nonzero row
or column of any spring matrix and the extra DOFs; every spring is exact (its b x b block), and a
spring that touches an interior DOF is refused.

Cost
----
One sparse factorisation of ``K_ii`` serves both the constraint modes (all boundary columns as
right-hand sides, in batches) and the shift-invert eigen solve at shift 0 (``K_ii^{-1} M_ii``):
by default a block Krylov method with full reorthogonalisation and Rayleigh-Ritz (16
right-hand sides per solve), or ARPACK (:func:`scipy.sparse.linalg.eigsh` with ``OPinv =
K_ii^{-1}``, ``eigensolver="arpack"``). ``solver="auto"`` uses SuperLU in symmetric mode
(minimum degree on ``A^T + A``) up to :data:`SPLU_AUTO_LIMIT` interior DOFs and PARDISO above
(when installed). Nothing dense of interior size is inverted. The reduced matrices are dense
(boundary + modes); the expansion is dense (n_full x n_reduced, 8 bytes per entry: pass
``keep_expansion=False`` to drop it for a huge mesh).

Memory: the constraint modes are solved in column blocks of at most
:data:`CONSTRAINT_BLOCK_BYTES` (:func:`_constraint_modes`) and every block is used at once for
``M_ii Psi_J``, its part of the upper block triangle of ``Psi^T M_ii Psi`` and ``Psi_J^T M_ii
Phi``: Psi (n_i x n_b) is the only dense interior x boundary array, ``M_ii Psi`` is never formed
whole, and the transformed sparse matrices are released once their blocks are taken. The
expansion, when kept, is filled in row blocks (Psi and T, nothing more). On a large mesh the
sparse triangular solves (one per boundary column, per Krylov vector and per residual vector)
dominate the time: each reads the whole factor again, so blocks of right-hand sides amortise
little. Time and peak memory of the fine reference brake are measured by ``squeal bench
stationary`` (README, "Performance").

Interior factor: above :data:`SPLU_AUTO_LIMIT` interior DOFs ``interior="auto"`` factorises the
physical interior with the pivots held (no fill from the coordinate change) and applies
``K'_ii^{-1}`` by a Woodbury correction of rank 2 x pivots (:func:`_woodbury_interior`). The
physical interior fills far less than the transformed one, so the factorisation is smaller and
every solve cheaper. The correction's rounding (a solve residual ~1e-12 instead of ~1e-16)
moves reduced frequencies slightly and can put one a little below its full value (the Ritz
upper bound then holds only to that rounding; ``squeal bench stationary`` reports both, README
"Performance"). Below the limit the direct factor is kept (the default mesh is unchanged).

Cut-off: fixed-interface modes up to ``cutoff_hz`` (default 2.5 x ``band_top_hz``, i.e.
25 kHz for a 10 kHz analysis band) are kept. The block method grows its Krylov space until the
first Ritz value above the cut-off has converged; ARPACK grows its request until the highest
mode found passes the cut-off (the 3-D Weyl law N ~ f^3 predicts the next request). Whether 2.5 x
is enough depends on the structure, and a generalised boundary (fewer constraints than a
physical one) needs more modes: with plain Craig-Bampton at 25 kHz the default reference
brake misses the 0.5 % target below 10 kHz. Hence the default adds :data:`RESIDUAL_VECTORS`
residual-inertia Ritz vectors (:func:`_residual_inertia_vectors`: the interior's static answer
to the constraint modes' inertia, the leading term of the truncation error; 2 x 32 solves),
which bring it within the target. The accuracy with and without them is measured by ``squeal
bench stationary`` and ``tests/test_reduction.py`` (README, "Stationary parts"); the time of the
default and fine reductions by ``squeal bench stationary`` (README, "Performance").
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.sparse as sps
import scipy.sparse.linalg as spla
from scipy.sparse import csgraph

from ..checks import positive
from ..errors import ParameterError, nearest
from .damping import complex_stiffness_factor, damping_matrix
from .linsolve import factorize, pardiso_available
from .model import Damping, StationaryModel, spring
from .linsolve import Factorization

__all__ = [
    "BOUNDARY_SPRINGS",
    "GeneralisedCoordinates",
    "ReductionResult",
    "boundary_dofs",
    "complex_stiffness_factor",
    "craig_bampton",
    "damping_matrix",
    "generalised_coordinates",
    "low_rank_factor",
]

#: Interiors up to this size are solved with a dense generalised eigen solve (no inverse).
DENSE_INTERIOR = 400

#: ``solver="auto"`` factorises interiors up to this size with SuperLU in symmetric mode, larger
#: ones with PARDISO (when available). A reduction solves ~900 right-hand sides, and for these
#: matrices SuperLU's solves are faster, its factorisation slower; its factorisation time grows
#: faster with size, and on the reference brake's meshes PARDISO's total became the smaller one
#: between 42,900 and 63,200 interior DOFs (measured once, CPU time), hence the limit.
SPLU_AUTO_LIMIT = 50_000

#: ``boundary_springs=`` choices of :func:`craig_bampton`.
BOUNDARY_SPRINGS = ("generalised", "physical")

#: Component name of the generalised spring coordinates in the reduced model.
INTERFACE_COMPONENT = "interface"


@dataclass(frozen=True)
class ReductionResult:
    """A Craig-Bampton reduction.

    Attributes
    ----------
    model : StationaryModel
        The reduced model: the physical boundary DOFs (node, direction, component kept), the
        generalised spring coordinates (node -1, direction ``"q"``, component ``"interface"``),
        then the modal coordinates (node -1, ``"q"``, ``"modal"``), with ``expansion``
        (the full map back to the original DOFs), ``full_dof_component``, ``full_mass`` and
        ``full_stiffness`` (the original K0) set.
    boundary : ndarray of int
        Full-model indices of the physical boundary DOFs, in the order of the reduced model.
    interior : ndarray of int
        Full-model indices of the interior DOFs (rows of Psi and Phi).
    mode_frequencies_hz : ndarray
        Natural frequencies of the kept fixed-interface modes (Hz), ascending.
    residual_frequencies_hz : ndarray
        Ritz frequencies of the residual-inertia vectors (Hz), ascending, all above the kept
        modes; the modal coordinates are the fixed-interface modes, then these.
    cutoff_hz : float or None
        The cut-off used (None when ``n_modes`` was given).
    solver : str
        The factorisation back end used for ``K_ii``.
    seconds : dict
        Wall times: ``"springs"`` (factors), ``"coordinates"`` (P and the transformed matrices),
        ``"factorize"``, ``"modes"``, ``"constraint_modes"``, ``"total"``.
    boundary_springs : str
        ``"generalised"`` or ``"physical"``.
    exact_springs : tuple of str
        Springs kept exactly separate (changing them in the reduced model = reducing again).
    projected_springs : tuple of str
        Springs of rank above ``max_spring_rank``: in the basis at their values at reduction,
        reduced by Galerkin projection (exact only at those values).
    spring_ranks : dict
        Rank of every generalised exact spring (for a physical spring: the number of its DOFs).
    spring_treatment : dict
        ``"generalised"`` (exact, on its g coordinates), ``"physical"`` (exact, its DOFs on the
        boundary) or ``"projected"`` for every spring.
    pivots : ndarray of int
        Full-model indices of the DOFs replaced by the generalised coordinates (empty in the
        physical mode).
    generalised_springs : tuple of str
        The spring each generalised coordinate belongs to, in the order of the reduced model.
    coordinate_change : sparse (n_full, n_full) or None
        P with ``x = P x'``, ``x' = [x without the pivots (ascending); g]`` (None in the physical
        mode).
    """

    model: StationaryModel
    boundary: np.ndarray
    interior: np.ndarray
    mode_frequencies_hz: np.ndarray
    cutoff_hz: float | None
    solver: str
    seconds: dict = field(default_factory=dict)
    boundary_springs: str = "physical"
    exact_springs: tuple = ()
    projected_springs: tuple = ()
    spring_ranks: dict = field(default_factory=dict)
    spring_treatment: dict = field(default_factory=dict)
    pivots: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    generalised_springs: tuple = ()
    coordinate_change: object | None = None
    residual_frequencies_hz: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def n_modes(self) -> int:
        """Number of fixed-interface modes kept."""
        return int(self.mode_frequencies_hz.size)

    @property
    def n_residual(self) -> int:
        """Number of residual-inertia Ritz vectors (modal coordinates after the fixed-interface modes)."""
        return int(self.residual_frequencies_hz.size)

    @property
    def n_generalised(self) -> int:
        """Number of generalised spring coordinates."""
        return len(self.generalised_springs)

    @property
    def n_boundary(self) -> int:
        """Boundary size of the reduction: physical boundary DOFs + generalised coordinates."""
        return int(self.boundary.size) + self.n_generalised


def _nonzero_dofs(A: sps.spmatrix) -> np.ndarray:
    A = sps.coo_matrix(A)
    nz = A.data != 0
    return np.unique(np.concatenate([A.row[nz], A.col[nz]]))


def _extra_dofs(model: StationaryModel, extra) -> np.ndarray:
    if extra is None:
        return np.zeros(0, dtype=int)
    idx = []
    for e in list(extra):
        if isinstance(e, tuple):
            idx.append(model.dof(*e))
        else:
            try:
                k = int(e)
            except (TypeError, ValueError):
                raise ParameterError(f"boundary: expected DOF indices or (node, direction) pairs but found {e!r}") from None
            if not 0 <= k < model.n or k != e:
                raise ParameterError(f"boundary: DOF index {e!r} outside 0..{model.n - 1}")
            idx.append(k)
    return np.asarray(idx, dtype=int)


def boundary_dofs(model: StationaryModel, extra=None, springs: bool = True) -> np.ndarray:
    """Sorted full-model indices of the physical Craig-Bampton boundary.

    Every contact-node DOF (r, theta, z), with *springs* every DOF with a nonzero row or column
    in a spring matrix (the ``boundary_springs="physical"`` boundary), and *extra*: DOF
    indices, or ``(node, direction)`` pairs.
    """
    parts = [np.concatenate(model.contact_dofs()), _extra_dofs(model, extra)]
    if springs:
        for s in model.springs:
            parts.append(_nonzero_dofs(s.matrix))
    return np.unique(np.concatenate(parts).astype(int))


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
    rows = _nonzero_dofs(A)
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
                    f"(max_support, max_block in brake.low_rank_factor) = {max_support}; give max_rank (randomised factor) or raise it"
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
    """The coordinate change of the generalised Craig-Bampton boundary (module docstring, step 2).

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


def _arpack_modes(Kii, Mii, fact, lam_cut, n_modes, n_start: int = 20):
    """ARPACK (eigsh) in shift-invert mode at 0 with ``OPinv = K_ii^{-1}``, one vector per solve."""
    ni = Kii.shape[0]
    op = fact.as_operator()
    v0 = np.random.default_rng(20240531).standard_normal(ni)
    k = n_modes if n_modes is not None else n_start
    kmax = ni - 2
    while True:
        k = max(1, min(k, kmax))
        lam, phi = spla.eigsh(Kii, k=k, M=Mii, sigma=0.0, which="LM", OPinv=op, v0=v0)
        order = np.argsort(lam)
        lam, phi = lam[order], phi[:, order]
        if n_modes is not None:
            return lam, phi
        if lam[-1] > lam_cut or k == kmax:
            keep = lam <= lam_cut
            return lam[keep], phi[:, keep]
        # N(f) ~ f^3 for a 3-D body: lambda ~ f^2, so N ~ lambda^1.5
        grow = (lam_cut / max(lam[-1], 1e-300)) ** 1.5
        k = int(min(4 * k, math.ceil(1.15 * k * grow) + 8))


def _m_orthonormal(W: np.ndarray, Mii, Q: np.ndarray):
    """W made M-orthogonal to the M-orthonormal Q and M-orthonormal itself: ``(W, M W)``.

    Classical Gram-Schmidt twice in the M inner product (``Q^T M W`` as ``Q^T (M W)``: no
    ``M Q`` is stored), then an eigen decomposition of the Gram matrix drops the directions
    already in span(Q) and orthonormalises (a second, polishing pass drops any that lost
    orthogonality). Three products with M per block.
    """
    MW = Mii @ W
    scale = float(np.max(np.einsum("ij,ij->j", W, MW), initial=0.0))
    for _ in range(2):
        if Q.shape[1]:
            W = W - Q @ (Q.T @ MW)
            MW = Mii @ W
    for threshold in (1e-18 * scale, 1e-10):
        G = W.T @ MW
        d, V = scipy.linalg.eigh(0.5 * (G + G.T))
        keep = d > threshold
        S = V[:, keep] / np.sqrt(d[keep])
        W, MW = W @ S, MW @ S
    return W, MW


def _block_krylov_modes(Kii, Mii, fact, lam_cut, n_modes, block: int = 16, tol: float = 1e-6):
    """Block shift-invert Krylov with full M-reorthogonalisation and Rayleigh-Ritz.

    The Krylov space of ``K_ii^{-1} M_ii`` is grown *block* vectors at a time, so every
    factorised solve has *block* right-hand sides: a sparse triangular solve is memory bound, and
    on a mid-sized interior a block shares the reads of the factor (on the fine mesh the gain is
    small: README, "Performance"). After each block the pencil
    is projected on the M-orthonormal basis Q (preallocated, grown by doubling); it stops when
    the Ritz pairs up to and including the first one above the cut-off (or the first
    *n_modes*) have relative residuals ``|K x - theta M x| / |theta M x| <= tol``. Shift-invert at
    0 converges the lowest eigenvalues first, so a converged Ritz value above the cut-off means
    none below it is missing; the highest wanted pair is checked first and the others only once
    it has converged. A residual of 1e-6 puts the eigenvalue within ~1e-12 (it is quadratic in
    the residual) and needs fewer solves than 1e-9 (about 15 % fewer on the default reference
    brake).
    """
    ni = Kii.shape[0]
    s = min(block, ni)
    rng = np.random.default_rng(20240531)
    cap = ni - 1
    room = min(cap + s, 16 * s)
    Q = np.empty((ni, room))
    k = 0
    A = np.zeros((0, 0))  # Q^T K Q
    X = rng.standard_normal((ni, s))
    MX = Mii @ X

    def residuals(Y, th):
        x = Q[:, :k] @ Y
        Mx = Mii @ x
        R = Kii @ x - Mx * th
        return np.linalg.norm(R, axis=0) / np.maximum(np.abs(th) * np.linalg.norm(Mx, axis=0), 1e-300)

    while True:
        W, MW = _m_orthonormal(fact.solve(MX), Mii, Q[:, :k])
        m = W.shape[1]
        if m:
            KW = Kii @ W
            if k + m > room:
                room = min(max(2 * room, k + m), cap + s)
                Q = np.concatenate([Q[:, :k], np.empty((ni, room - k))], axis=1)
            B = Q[:, :k].T @ KW
            A = np.block([[A, B], [B.T, W.T @ KW]]) if k else W.T @ KW
            A = 0.5 * (A + A.T)
            Q[:, k : k + m] = W
            k += m
        theta, Y = scipy.linalg.eigh(A)
        if n_modes is not None:
            want = n_keep = n_modes
        else:
            n_keep = int(np.searchsorted(theta, lam_cut, side="right"))
            want = n_keep + 1  # and the first Ritz value above the cut-off
        full = k >= cap
        if want <= theta.size or full:
            want, n_keep = min(want, theta.size), min(n_keep, theta.size)
            converged = full or (
                residuals(Y[:, want - 1 : want], theta[want - 1 : want])[0] <= tol  # the highest first: cheap
                and np.all(residuals(Y[:, :want], theta[:want]) <= tol)
            )
            if converged:
                return theta[:n_keep], Q[:, :k] @ Y[:, :n_keep]
        X, MX = W, MW
        if X.shape[1] < s:  # the block lost rank: top it up with fresh random directions
            extra = rng.standard_normal((ni, s - X.shape[1]))
            extra = extra - Q[:, :k] @ (Q[:, :k].T @ (Mii @ extra))
            X = np.hstack([X, extra])
            MX = Mii @ X
        if k + X.shape[1] > cap:
            X, MX = X[:, : max(cap - k, 1)], MX[:, : max(cap - k, 1)]


#: Eigen solvers for the fixed-interface modes (``eigensolver=``).
EIGENSOLVERS = ("arpack", "block")


def _fixed_interface_modes(Kii, Mii, fact, lam_cut: float | None, n_modes: int | None, method: str = "arpack"):
    """Lowest eigenpairs of (K_ii, M_ii): all below *lam_cut*, or exactly *n_modes*."""
    ni = Kii.shape[0]
    if n_modes == 0:
        return np.zeros(0), np.zeros((ni, 0))
    if ni <= DENSE_INTERIOR:
        lam, phi = scipy.linalg.eigh(Kii.toarray(), Mii.toarray())
        keep = np.arange(min(n_modes, ni)) if n_modes is not None else np.flatnonzero(lam <= lam_cut)
        return lam[keep], phi[:, keep]
    if method == "block":
        return _block_krylov_modes(Kii, Mii, fact, lam_cut, n_modes)
    return _arpack_modes(Kii, Mii, fact, lam_cut, n_modes)


def _symmetric_splu(A):
    """SuperLU in symmetric mode (minimum degree on A^T + A, no pivoting) for the SPD ``K_ii``.

    SuperLU's default column ordering (COLAMD) ignores the symmetry: on the interior of the
    default reference brake it fills L + U with more than twice the entries of this ordering,
    and the factorisation and every solve cost accordingly more.
    """
    try:
        return spla.splu(sps.csc_matrix(A), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    except RuntimeError as exc:  # "Factor is exactly singular"
        raise ParameterError(f"sparse LU failed: {exc}; the matrix is singular") from None


def _factorize_spd(A, solver):
    """:func:`~squeal.stationary.linsolve.factorize` of the SPD *A*; ``"splu"`` in symmetric mode.

    ``"auto"``: symmetric SuperLU up to :data:`SPLU_AUTO_LIMIT` rows, PARDISO (when available)
    above (see :data:`SPLU_AUTO_LIMIT`).
    """
    use = solver
    if isinstance(solver, str) and solver == "auto":
        use = "pardiso" if A.shape[0] > SPLU_AUTO_LIMIT and pardiso_available() else "splu"
    if isinstance(use, str) and use == "splu":
        fact = factorize(A, _symmetric_splu, spd=True)
        fact.method = "splu"
        return fact
    return factorize(A, use, spd=True)


def _woodbury_interior(K_phys, P, rest, pivots, i, solver):
    """``K_ii^{-1}`` of the generalised interior through the physical one (no fill from P).

    The coordinate change x = P x' fills the interior stiffness: P writes each pivot DOF as a
    combination of its spring patch, so ``K'_ii = P_i^T K P_i`` couples whole patches (the fine
    reference brake: 37 M nonzeros and a 151 M-entry Cholesky factor, against 99 M for the
    physical interior with the pivots held). Exactly, with ``A = K_rr`` (the physical interior
    rows and columns), ``W = -P[pivots, i]`` (the pivots' dependence on interior DOFs) and
    ``U = [K_rp, W^T]``::

        K'_ii = A - K_rp W - W^T K_pr + W^T K_pp W = A + U C U^T,   C = [[0, -I], [-I, K_pp]]

    so ``K'_ii^{-1} B = Y - Z H^{-1} U^T Y`` with ``Y = A^{-1} B``, ``Z = A^{-1} U`` (2 x pivots
    solves, once) and the capacitance ``H = C^{-1} + U^T Z``, ``C^{-1} = [[-K_pp, -I], [-I, 0]]``
    (Woodbury). A is SPD (the physical structure held at the boundary and the pivots). The
    correction cancels part of Y, so the residual of ``K'_ii X = B`` is ~1e-12 relative instead
    of ~1e-16 (see the module docstring for what that does to the reduced frequencies).
    Returns a :class:`~squeal.stationary.linsolve.Factorization`.
    """
    t0 = time.perf_counter()
    K_phys = sps.csr_matrix(K_phys)
    ri = rest[i]
    Kr = K_phys[ri]
    A = Kr[:, ri].tocsc()
    Krp = Kr[:, pivots].tocsc()
    Kpp = K_phys[pivots][:, pivots].toarray()
    W = -sps.csr_matrix(P)[pivots][:, i]
    U = sps.hstack([Krp, W.T], format="csc")
    m = pivots.size
    fa = _factorize_spd(A, solver)
    del A, Kr
    Z = np.asarray(fa.solve(U.toarray()))
    UT = U.T.tocsr()
    H = np.block([[-Kpp, -np.eye(m)], [-np.eye(m), np.zeros((m, m))]]) + UT @ Z
    lu = scipy.linalg.lu_factor(H)

    def solve(B):
        Y = np.asarray(fa.solve(B))
        return Y - Z @ scipy.linalg.lu_solve(lu, UT @ Y)

    return Factorization(i.size, f"{fa.method}+woodbury", solve, time.perf_counter() - t0, fa.close)


def _classify_springs(springs, max_spring_rank: int, tol: float, max_support: int):
    """(exact [(spring, G, w)], projected [spring]) for the generalised mode."""
    exact, projected = [], []
    for s in springs:
        f = low_rank_factor(s.matrix, tol=tol, max_support=max_support, max_rank=max_spring_rank)
        if f is None:
            projected.append(s)
        else:
            exact.append((s, f[0], f[1]))
    return exact, projected


def _restricted_product(A: sps.csr_matrix, rows_of, n_cols: int) -> np.ndarray:
    """``B^T A B`` for a sparse symmetric A and a dense basis B given row-wise (``rows_of(idx)``).

    Only the rows of B where A has entries are formed.
    """
    A = sps.csr_matrix(A)
    S = _nonzero_dofs(A)
    if S.size == 0:
        return np.zeros((n_cols, n_cols))
    BS = rows_of(S)
    out = BS.T @ (A[S][:, S] @ BS)
    return 0.5 * (out + out.T)


#: Dense right-hand-side blocks of the constraint modes are at most this many bytes (column blocks
#: of ``Psi = -K_ii^{-1} K_ib``; the fine reference brake's 216,355 interior DOFs get blocks of 77
#: columns, the default one's 22,120 a single block). A PARDISO solve costs the same per
#: right-hand side in any block; SuperLU's gain little beyond ~100.
CONSTRAINT_BLOCK_BYTES = 2**27

def _constraint_modes(fact, Kib, Mii, Mib, Kbb, Mbb, phi, block_columns: int | None = None):
    """Constraint modes ``Psi = -K_ii^{-1} K_ib`` in column blocks, and the boundary blocks of the reduction.

    Every block is solved, stored into ``Psi`` (the only dense interior x boundary array) and
    used at once: ``Y = M_ii Psi_J``, the upper block triangle ``Psi_{:J}^T Y`` of ``Psi^T M_ii
    Psi`` (the lower is its mirror: half the flops of the full product) and ``Y^T Phi``. No
    ``M_ii Psi`` of full size is formed. One block (the default for an interior up to
    :data:`CONSTRAINT_BLOCK_BYTES` / (8 n_b)) is the plain dense computation.

    Returns
    -------
    psi : (n_i, n_b) Fortran-ordered
    Kbb_red : ``K_bb + K_bi Psi`` (symmetrised)
    Mbb_red : ``M_bb + M_bi Psi + Psi^T M_ib + Psi^T M_ii Psi`` (symmetrised)
    Mbq : ``(M_bi + Psi^T M_ii) Phi``
    """
    ni, nb = Kib.shape
    nq = phi.shape[1]
    if block_columns is None:
        block_columns = max(16, int(CONSTRAINT_BLOCK_BYTES // (8 * max(ni, 1))))
    bs = max(1, min(int(block_columns), nb))
    Kib = sps.csc_matrix(Kib)
    KbiT, MbiT = Kib.T.tocsr(), sps.csr_matrix(Mib).T.tocsr()
    psi = np.empty((ni, nb), order="F")
    KbiPsi = np.empty((nb, nb))
    MbiPsi = np.empty((nb, nb))
    PtMP = np.empty((nb, nb))
    Mbq = np.empty((nb, nq))
    starts = list(range(0, nb, bs))
    for j0 in starts:
        j1 = min(nb, j0 + bs)
        X = np.ascontiguousarray(fact.solve(Kib[:, j0:j1].toarray(order="F")))  # sparse products want C order
        np.negative(X, out=X)
        KbiPsi[:, j0:j1] = KbiT @ X
        MbiPsi[:, j0:j1] = MbiT @ X
        Y = Mii @ X
        psi[:, j0:j1] = X
        del X
        PtMP[:j1, j0:j1] = psi[:, :j1].T @ Y
        Mbq[j0:j1] = Y.T @ phi
        del Y
    for j0 in starts:
        j1 = min(nb, j0 + bs)
        PtMP[j1:, j0:j1] = PtMP[j0:j1, j1:].T
    Kbb_red = Kbb + KbiPsi
    Kbb_red = 0.5 * (Kbb_red + Kbb_red.T)
    Mbb_red = Mbb + MbiPsi + MbiPsi.T + PtMP  # M_bb + M_bi Psi + Psi^T M_ib + Psi^T M_ii Psi
    Mbb_red = 0.5 * (Mbb_red + Mbb_red.T)
    Mbq += Mib.T @ phi
    return psi, Kbb_red, Mbb_red, Mbq


#: Ways of factorising the generalised interior (``interior=``, see :func:`_woodbury_interior`).
INTERIOR_METHODS = ("auto", "direct", "woodbury")

#: Residual-inertia vectors of :func:`craig_bampton` by default (see :func:`_residual_inertia_vectors`).
RESIDUAL_VECTORS = 32


def _boundary_sample(n: int, phys: np.ndarray, G_g, p: int, seed: int = 20261214) -> np.ndarray:
    """A Gaussian block of *p* boundary motions, drawn on the full model's DOFs (n_b x p).

    The draw ``r`` (n x p, fixed seed) is over the physical DOFs of the full model; the boundary
    coordinates take ``r[phys]`` (physical boundary DOFs) and ``G_g^T r`` (the generalised
    coordinates ``g = G_g^T x``). So the sample is the same physical motion whatever basis the
    coordinates have: the eigenvectors of a spring block with a repeated eigenvalue (the lateral
    piston seal of the reference brake: gap 2e-15) and the pivot DOFs chosen among tied candidates
    are decided by rounding, and so by the BLAS kernel and thread count; a draw made in those
    coordinates made the residual vectors, and with them the reduced model, depend on it (on the
    default reference brake the coupled eigenvalues moved by ~6e-4 relative between 1 and 2
    OpenBLAS threads, far above rounding).
    """
    r = np.random.default_rng(seed).standard_normal((n, p))
    parts = [r[np.asarray(phys, dtype=int)]]
    if G_g is not None and G_g.shape[1]:
        parts.append(np.asarray(sps.csc_matrix(G_g).T @ r))
    return np.vstack(parts)


def _residual_inertia_vectors(fact, Kib, Mii, Mib, phi, p: int, seed: int = 20261214, sample=None) -> np.ndarray:
    """*p* vectors of the interior's static response to the inertia of the constraint modes.

    A boundary motion ``x_b`` drives the interior through ``Psi x_b`` and, at frequency omega,
    loads it with the inertia ``omega^2 (M_ii Psi + M_ib) x_b``; the fixed-interface modes above
    the cut-off answer it statically, ``K_ii^{-1} (M_ii Psi + M_ib) x_b``, and that is what plain
    Craig-Bampton leaves out (the leading term of its truncation error). The range of that map is
    sampled with a Gaussian block ``R`` (n_b x p, fixed seed: a randomised range finder), with
    ``Psi R = -K_ii^{-1} K_ib R``: 2p solves with the factor, no Psi needed. The vectors are
    M-orthonormalised against the modes *phi* and join them in the caller's Rayleigh-Ritz, so
    the reduction stays a Ritz method (reduced frequencies are upper bounds) with the interior
    block diagonal. The error below the band top falls as *p* grows (:data:`RESIDUAL_VECTORS`
    is the default); ``tests/test_reduction.py`` and ``squeal bench stationary`` measure it
    (README, "Stationary parts"). *sample* (n_b x p, from
    :func:`_boundary_sample`) replaces the draw in the boundary coordinates, which depends on their
    basis.
    """
    if sample is None:
        R = np.random.default_rng(seed).standard_normal((Kib.shape[1], p))
    else:
        R = np.asarray(sample, dtype=float)
        if R.shape != (Kib.shape[1], p):
            raise AssertionError(f"residual-inertia sample: expected {(Kib.shape[1], p)} but found {R.shape}")
    psi_r = -fact.solve(np.asarray(Kib @ R))
    Y = fact.solve(np.asarray(Mii @ psi_r + Mib @ R))
    Y, _ = _m_orthonormal(np.asarray(Y), Mii, phi)
    return Y


def craig_bampton(
    model: StationaryModel,
    boundary=None,
    cutoff_hz: float | None = None,
    band_top_hz: float = 10e3,
    n_modes: int | None = None,
    solver="auto",
    *,
    cutoff_factor: float = 2.5,
    keep_expansion: bool = True,
    eigensolver: str = "block",
    boundary_springs: str = "generalised",
    max_spring_rank: int = 24,
    rank_tol: float = 1e-10,
    max_support: int = 2000,
    physical_springs=(),
    block_columns: int | None = None,
    residual_vectors: int | None = None,
    interior: str = "auto",
) -> ReductionResult:
    """Craig-Bampton reduction of *model* (see the module docstring).

    Parameters
    ----------
    model : StationaryModel
        The full model (sparse M, K0, springs).
    boundary : iterable, optional
        Extra boundary DOFs (indices or ``(node, direction)`` pairs) kept physical besides the
        contact DOFs.
    cutoff_hz : float, optional
        Keep the fixed-interface modes up to this frequency. Default ``cutoff_factor *
        band_top_hz``.
    band_top_hz : float
        Top of the analysis band (Hz), default 10 kHz.
    n_modes : int, optional
        Keep exactly this many fixed-interface modes instead of a cut-off (give one or the other).
    solver : ``"auto"``, ``"pardiso"``, ``"splu"`` or callable
        Factorisation of ``K_ii`` (:func:`squeal.stationary.linsolve.factorize`; ``"splu"`` is
        run in symmetric mode with a minimum-degree ordering of ``A^T + A``). ``"auto"``: SuperLU
        up to :data:`SPLU_AUTO_LIMIT` interior DOFs, PARDISO above when it is installed.
    cutoff_factor : float
        Cut-off over band top when ``cutoff_hz`` is not given (default 2.5).
    keep_expansion : bool
        Store the full expansion (dense, n_full x n_reduced) as the reduced model's ``expansion``.
    eigensolver : ``"block"`` or ``"arpack"``
        Fixed-interface modes by the block shift-invert Krylov method (default; 16 vectors per
        solve, several times faster than ARPACK on the test bar and the default reference
        brake) or by ARPACK (:func:`scipy.sparse.linalg.eigsh`,
        shift-invert at 0, one vector per solve). Interiors of at most :data:`DENSE_INTERIOR`
        DOFs use a dense solve.
    boundary_springs : ``"generalised"`` or ``"physical"``
        Spring DOFs on the boundary as generalised coordinates ``g = G^T x`` (default; springs
        of rank above *max_spring_rank* are projected) or as physical DOFs (every spring DOF a
        boundary DOF, every spring exact: the behaviour before the generalised boundary).
    max_spring_rank : int
        Springs up to this rank are exact (generalised mode), default 24.
    rank_tol : float
        Relative eigenvalue threshold of the spring factors (:func:`low_rank_factor`).
    max_support : int
        Largest connected block of a spring matrix factorised densely (:func:`low_rank_factor`).
    physical_springs : iterable of str
        Generalised mode: springs whose DOFs (every nonzero row) are physical boundary DOFs,
        exact whatever their rank (e.g. ``("friction_layer_factor",)``: exact at every layer
        factor, at the cost of the layer's DOFs on the boundary).
    block_columns : int, optional
        Constraint modes per block of right-hand sides (:func:`_constraint_modes`). Default: as
        many as fit :data:`CONSTRAINT_BLOCK_BYTES` per dense block (all of them for the default
        reference brake, 77 for the fine one). The result does not depend on it beyond rounding.
    interior : ``"auto"``, ``"direct"`` or ``"woodbury"``
        How ``K_ii`` of the generalised boundary is factorised: directly (``"direct"``), or
        through the physical interior and a Woodbury correction of rank 2 x pivots
        (:func:`_woodbury_interior`: a smaller factor, the same operator up to rounding).
        ``"auto"``: Woodbury above :data:`SPLU_AUTO_LIMIT` interior DOFs (the fine mesh), direct
        below (the default mesh is unchanged bit for bit).
    residual_vectors : int, optional
        Residual-inertia vectors added to the fixed-interface modes (see
        :func:`_residual_inertia_vectors`); 0: plain Craig-Bampton. Default
        :data:`RESIDUAL_VECTORS` with a cut-off, 0 when *n_modes* is given (then the modal
        coordinates are exactly those modes).

    Returns
    -------
    ReductionResult
    """
    t_start = time.perf_counter()
    if interior not in INTERIOR_METHODS:
        raise ParameterError(f"interior '{interior}' is not one of {INTERIOR_METHODS}{nearest(str(interior), INTERIOR_METHODS)}")
    if residual_vectors is None:
        residual_vectors = 0 if n_modes is not None else RESIDUAL_VECTORS
    if isinstance(residual_vectors, bool) or int(residual_vectors) != residual_vectors or residual_vectors < 0:
        raise ParameterError(f"residual_vectors must be an integer >= 0 but found {residual_vectors!r}")
    if block_columns is not None and (isinstance(block_columns, bool) or int(block_columns) != block_columns or block_columns < 1):
        raise ParameterError(f"block_columns must be an integer >= 1 but found {block_columns!r}")
    if eigensolver not in EIGENSOLVERS:
        raise ParameterError(f"eigensolver '{eigensolver}' is not one of {EIGENSOLVERS}{nearest(eigensolver, EIGENSOLVERS)}")
    if boundary_springs not in BOUNDARY_SPRINGS:
        raise ParameterError(f"boundary_springs '{boundary_springs}' is not one of {BOUNDARY_SPRINGS}{nearest(str(boundary_springs), BOUNDARY_SPRINGS)}")
    if isinstance(max_spring_rank, bool) or int(max_spring_rank) != max_spring_rank or max_spring_rank < 0:
        raise ParameterError(f"max_spring_rank must be an integer >= 0 but found {max_spring_rank!r}")
    max_spring_rank = int(max_spring_rank)
    if n_modes is not None and cutoff_hz is not None:
        raise ParameterError("craig_bampton: give cutoff_hz or n_modes, not both")
    if n_modes is not None:
        if isinstance(n_modes, bool) or int(n_modes) != n_modes or n_modes < 0:
            raise ParameterError(f"n_modes must be an integer >= 0 but found {n_modes!r}")
        n_modes = int(n_modes)
        cut = None
    else:
        cut = positive("cutoff_hz", cutoff_hz) if cutoff_hz is not None else positive("cutoff_factor", cutoff_factor) * positive("band_top_hz", band_top_hz)

    n = model.n
    K0 = sps.csr_matrix(model.K0)
    M = sps.csr_matrix(model.mass)
    generalised = boundary_springs == "generalised"
    if isinstance(physical_springs, str):
        physical_springs = (physical_springs,)
    physical_springs = tuple(physical_springs)
    for name in physical_springs:
        model.spring(name)  # refuses an unknown name
    if physical_springs and not generalised:
        raise ParameterError("physical_springs: only with boundary_springs='generalised' (in the physical mode every spring is physical)")
    if generalised:
        phys = np.unique(np.concatenate([boundary_dofs(model, boundary, springs=False)]  # contacts + extra + named springs
                                        + [_nonzero_dofs(model.spring(name).matrix) for name in physical_springs]).astype(int))
        others = [s for s in model.springs if s.name not in physical_springs]
        exact, projected = _classify_springs(others, max_spring_rank, rank_tol, max_support)
        phys_exact = [model.spring(name) for name in physical_springs]
        t_springs = time.perf_counter()
        mask = np.zeros(n, dtype=bool)
        mask[phys] = True
        G_all = sps.hstack([G for _, G, _ in exact], format="csc") if exact else sps.csc_matrix((n, 0))
        owner = np.concatenate([np.full(G.shape[1], k) for k, (_, G, _) in enumerate(exact)]).astype(int) if exact else np.zeros(0, dtype=int)
        gc = generalised_coordinates(G_all, mask)
        if gc.max_error > 1e-8:
            raise ParameterError(f"craig_bampton: the generalised coordinates are inaccurate (relative error {gc.max_error:.3g} of P^T G)")
        P = gc.P
        PT = P.T.tocsr()
        Mx = (PT @ M @ P).tocsr()
        K0x = (PT @ K0 @ P).tocsr()
        proj_x = [(s, (PT @ sps.csr_matrix(s.matrix) @ P).tocsr()) for s in projected]
        Kcb = K0x
        for s, Kp in proj_x:
            if s.value:
                Kcb = Kcb + s.value * Kp
        Mx, Kcb = ((0.5 * (A + A.T)).tocsr() for A in (Mx, Kcb))
        nr = gc.rest.size
        b = np.concatenate([gc.position(phys), nr + np.arange(gc.n_g)])
        gnames = tuple(exact[owner[c]][0].name for c in gc.g_columns)
    else:
        b = boundary_dofs(model, boundary)
        phys = b
        t_springs = time.perf_counter()
        exact, projected, proj_x, gc, P = [], [], [], None, None
        Mx, K0x, Kcb = M, K0, K0
        gnames = ()
    t_coord = time.perf_counter()

    inner = np.ones(n, dtype=bool)
    inner[b] = False
    i = np.flatnonzero(inner)
    if i.size == 0:
        raise ParameterError("craig_bampton: every DOF is a boundary DOF; there is nothing to reduce")
    if not generalised:
        # the spring terms must live on b x b only (then K_ii, K_ib and T do not depend on them)
        for s in model.springs:
            S = sps.csr_matrix(s.matrix)
            leak = abs(S[i]).sum() + abs(S[:, i]).sum()
            if leak != 0:
                raise ParameterError(f"spring '{s.name}' couples interior DOFs; it must touch boundary DOFs only")

    Kr, Mr = Kcb[i], Mx[i]
    Kii, Kib = Kr[:, i].tocsc(), Kr[:, b].tocsc()
    Mii, Mib = Mr[:, i].tocsc(), Mr[:, b].tocsc()
    Kbb = Kcb[b][:, b].toarray()
    Mbb = Mx[b][:, b].toarray()
    del Kr, Mr, K0x, Mx, Kcb  # the transformed matrices are not needed past their blocks

    t0 = time.perf_counter()
    woodbury = generalised and gc.pivots.size > 0 and (interior == "woodbury" or (interior == "auto" and i.size > SPLU_AUTO_LIMIT))
    try:
        if woodbury:  # the stiffness K_ii is the transform of: K0 and the projected springs
            Kphys = K0 + sum((s_.value * sps.csr_matrix(s_.matrix) for s_ in projected if s_.value), sps.csr_matrix(K0.shape))
            fact = _woodbury_interior(Kphys, P, gc.rest, gc.pivots, i, solver)
            del Kphys
        else:
            fact = _factorize_spd(Kii, solver)
    except ParameterError as exc:
        raise ParameterError(
            f"craig_bampton: K_ii (the stiffness with all boundary DOFs fixed) cannot be factorised: {exc}. "
            "Is a part of the model held by no boundary DOF?"
        ) from None
    t1 = time.perf_counter()

    lam_cut = (2 * math.pi * cut) ** 2 if cut is not None else None
    lam, phi = _fixed_interface_modes(Kii, Mii, fact, lam_cut, n_modes, eigensolver)
    if lam.size and not lam.min() > 1e-10 * lam.max():  # f below 1e-5 of the highest kept mode: a rigid-body mode, or worse
        raise ParameterError(
            f"craig_bampton: K_ii is singular or not positive definite (fixed-interface eigenvalue {lam.min():.3g} (rad/s)^2): "
            "is a part of the model held by no boundary DOF?"
        )
    n_fixed = lam.size
    if residual_vectors and i.size > n_fixed + residual_vectors:
        sample = _boundary_sample(n, phys, G_all[:, gc.g_columns] if generalised else None, int(residual_vectors))
        phi = np.hstack([phi, _residual_inertia_vectors(fact, Kib, Mii, Mib, phi, int(residual_vectors), sample=sample)])
    # Rayleigh-Ritz in the span: exactly M-orthonormal, K-diagonal modes (with residual vectors:
    # the first n_fixed Ritz values are the fixed-interface modes, the rest lie above them)
    if phi.shape[1]:
        Mq = phi.T @ (Mii @ phi)
        Kq = phi.T @ (Kii @ phi)
        lam, V = scipy.linalg.eigh(0.5 * (Kq + Kq.T), 0.5 * (Mq + Mq.T))
        phi = phi @ V
    del Kii  # the factor is all the constraint modes need
    t2 = time.perf_counter()

    nb, nq = b.size, lam.size
    nred = nb + nq
    psi, Kbb_red, Mbb_red, Mbq = _constraint_modes(fact, Kib, Mii, Mib, Kbb, Mbb, phi, block_columns)
    solver_used = fact.method
    fact.close()
    del fact, Kib, Mii, Mib, Kbb, Mbb
    t3 = time.perf_counter()

    Kred = np.zeros((nred, nred))
    Kred[:nb, :nb] = Kbb_red
    Kred[nb:, nb:] = np.diag(lam)
    Mred = np.zeros((nred, nred))
    Mred[:nb, :nb] = Mbb_red
    Mred[:nb, nb:] = Mbq
    Mred[nb:, :nb] = Mbq.T
    Mred[nb:, nb:] = np.eye(nq)
    del Kbb_red, Mbb_red, Mbq

    # rows of the basis T' (in the coordinates x': physical DOFs or [x_rest; g])
    bpos = np.full(n, -1, dtype=np.int64)
    bpos[b] = np.arange(nb)
    ipos = np.full(n, -1, dtype=np.int64)
    ipos[i] = np.arange(i.size)

    def rows_of(idx):
        idx = np.asarray(idx, dtype=np.int64)
        out = np.zeros((idx.size, nred))
        isb = bpos[idx] >= 0
        out[np.flatnonzero(isb), bpos[idx[isb]]] = 1.0
        ii = ipos[idx[~isb]]
        out[np.flatnonzero(~isb), :nb] = psi[ii]
        out[np.flatnonzero(~isb), nb:] = phi[ii]
        return out

    # the springs in the reduced coordinates
    springs = []
    proj_red = {}
    for s, Kp in proj_x:
        proj_red[s.name] = _restricted_product(Kp, rows_of, nred)
        if s.value:
            Kred -= s.value * proj_red[s.name]  # K0_red = T^T K0 T: the projected terms stay separate
    Kred = 0.5 * (Kred + Kred.T)
    ranks = {}
    if generalised:
        col0 = 0
        factor_of = {}
        for s, G, w in exact:
            Hj = gc.H[:, col0 : col0 + G.shape[1]].tocoo()
            col0 += G.shape[1]
            Hred = sps.csr_matrix((Hj.data, (bpos[Hj.row], Hj.col)), shape=(nred, G.shape[1]))
            if Hj.nnz and np.any(bpos[Hj.row] < 0):
                raise AssertionError("craig_bampton: an exact spring touches an interior coordinate")
            factor_of[s.name] = (Hred, w)
            ranks[s.name] = int(G.shape[1])
        for s in phys_exact:
            ranks[s.name] = int(_nonzero_dofs(s.matrix).size)
        for s in model.springs:
            if s.name in factor_of:
                Hred, w = factor_of[s.name]
                Sred = (Hred @ sps.diags(w) @ Hred.T).tocsr()
                Sred = (0.5 * (Sred + Sred.T)).tocsr()
            elif s.name in physical_springs:  # its DOFs are the first (physical) boundary coordinates
                Sbb = sps.csr_matrix(s.matrix)[phys][:, phys]
                Sred = sps.block_diag([Sbb, sps.csr_matrix((nred - phys.size, nred - phys.size))], format="csr")
            else:
                Sred = sps.csr_matrix(proj_red[s.name])
            springs.append(spring(s.name, s.value, Sred, s.unit, s.description))
    else:
        for s in model.springs:
            Sbb = sps.csr_matrix(s.matrix)[b][:, b]
            ranks[s.name] = int(_nonzero_dofs(s.matrix).size)
            Sred = sps.block_diag([Sbb, sps.csr_matrix((nq, nq))], format="csr")
            springs.append(spring(s.name, s.value, Sred, s.unit, s.description))

    T = None
    if keep_expansion or model.damping.kind == "matrix":
        T = np.empty((n, nred))
        rest = np.arange(n) if P is None else gc.rest  # T_full = P T': identity rows of P on x_rest, and the pivot rows
        step = max(1, int(CONSTRAINT_BLOCK_BYTES // (8 * nred)))
        for r0 in range(0, rest.size, step):  # in row blocks: no second n x n_red temporary
            T[rest[r0 : r0 + step]] = rows_of(np.arange(r0, min(rest.size, r0 + step)))
        if P is not None:
            Pp = P[gc.pivots].tocsr()
            cols = np.unique(Pp.indices)
            T[gc.pivots] = Pp[:, cols] @ rows_of(cols)

    damping = model.damping
    if damping.kind == "matrix":
        C = sps.csr_matrix(damping.matrix)
        Cred = T.T @ (C @ T)
        damping = Damping(kind="matrix", ratio=damping.ratio, alpha=damping.alpha, beta=damping.beta, matrix=0.5 * (Cred + Cred.T))

    comp = model.dof_component
    ng = len(gnames)
    nphys = nb - ng
    red_comp = tuple(comp[k] if comp is not None else "" for k in phys) + (INTERFACE_COMPONENT,) * ng + ("modal",) * nq
    reduced = StationaryModel(
        mass=Mred,
        stiffness=Kred,
        parameters=tuple(springs),
        damping=damping,
        nodes=model.nodes,
        dof_node=np.concatenate([model.dof_node[phys], -np.ones(ng + nq, dtype=int)]),
        dof_direction=tuple(model.dof_direction[k] for k in phys) + ("q",) * (ng + nq),
        contacts=model.contacts,
        dof_component=red_comp,
        expansion=T if keep_expansion else None,
        full_dof_component=model.dof_component,
        full_mass=model.mass,
        full_stiffness=model.K0,
        full_springs=tuple((s.name, s.matrix) for s in projected) if keep_expansion else (),
        name=f"{model.name} (Craig-Bampton)",
    )
    assert nphys == phys.size
    interior_full = gc.rest[i] if generalised else i
    if generalised:
        treatment = {s.name: ("generalised" if s.name in factor_of else "physical" if s.name in physical_springs else "projected")
                     for s in model.springs}
    else:
        treatment = {s.name: "physical" for s in model.springs}
    t4 = time.perf_counter()
    return ReductionResult(
        model=reduced,
        boundary=np.asarray(phys, dtype=int),
        interior=np.asarray(interior_full, dtype=int),
        mode_frequencies_hz=np.sqrt(lam[:n_fixed]) / (2 * math.pi),
        cutoff_hz=cut,
        residual_frequencies_hz=np.sqrt(lam[n_fixed:]) / (2 * math.pi),
        solver=solver_used,
        seconds={"springs": t_springs - t_start, "coordinates": t_coord - t_springs, "factorize": t1 - t0, "modes": t2 - t1,
                     "constraint_modes": t3 - t2, "total": t4 - t_start},
        boundary_springs=boundary_springs,
        exact_springs=tuple(s.name for s in model.springs if treatment[s.name] != "projected"),
        projected_springs=tuple(s.name for s in projected),
        spring_ranks=ranks,
        spring_treatment=treatment,
        pivots=gc.pivots if generalised else np.zeros(0, dtype=int),
        generalised_springs=gnames,
        coordinate_change=P,
    )

"""The factorisation of the interior stiffness ``K_ii`` of a Craig-Bampton reduction.

One factor serves the fixed-interface modes (shift-invert at 0,
:mod:`squeal.stationary.interior_modes`) and the constraint modes and residual-inertia vectors
(:mod:`squeal.stationary.static_modes`). :func:`factorize_spd` wraps
:func:`squeal.stationary.linsolve.factorize`: ``solver="auto"`` uses SuperLU in symmetric mode
(minimum degree on ``A^T + A``) up to :data:`SPLU_AUTO_LIMIT` interior DOFs and PARDISO above
(when installed).

Interior factor (:data:`INTERIOR_METHODS`): above :data:`SPLU_AUTO_LIMIT` interior DOFs
``interior="auto"`` factorises the physical interior with the pivots held (no fill from the
coordinate change) and applies ``K'_ii^{-1}`` by a Woodbury correction of rank 2 x pivots
(:func:`woodbury_interior`). The physical interior fills far less than the transformed one, so
the factorisation is smaller and every solve cheaper. The correction's rounding (a solve
residual ~1e-12 instead of ~1e-16) moves reduced frequencies slightly and can put one a little
below its full value (the Ritz upper bound then holds only to that rounding; ``squeal bench
stationary`` reports both, README "Performance"). Below the limit the direct factor is kept
(the default mesh is unchanged).
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from ..errors import ParameterError
from .linsolve import Factorization, factorize, pardiso_available

__all__ = ["INTERIOR_METHODS", "SPLU_AUTO_LIMIT", "factorize_spd", "woodbury_interior"]

#: ``solver="auto"`` factorises interiors up to this size with SuperLU in symmetric mode, larger
#: ones with PARDISO (when available). A reduction solves ~900 right-hand sides, and for these
#: matrices SuperLU's solves are faster, its factorisation slower; its factorisation time grows
#: faster with size, and on the reference brake's meshes PARDISO's total became the smaller one
#: between 42,900 and 63,200 interior DOFs (measured once, CPU time), hence the limit.
SPLU_AUTO_LIMIT = 50_000

#: Ways of factorising the generalised interior (``interior=``, see :func:`woodbury_interior`).
INTERIOR_METHODS = ("auto", "direct", "woodbury")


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


def factorize_spd(A, solver):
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


def woodbury_interior(K_phys, P, rest, pivots, i, solver):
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
    fa = factorize_spd(A, solver)
    del A, Kr
    Z = np.asarray(fa.solve(U.toarray()))
    UT = U.T.tocsr()
    H = np.block([[-Kpp, -np.eye(m)], [-np.eye(m), np.zeros((m, m))]]) + UT @ Z
    lu = scipy.linalg.lu_factor(H)

    def solve(B):
        Y = np.asarray(fa.solve(B))
        return Y - Z @ scipy.linalg.lu_solve(lu, UT @ Y)

    return Factorization(i.size, f"{fa.method}+woodbury", solve, time.perf_counter() - t0, fa.close)

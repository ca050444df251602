"""Sparse factorisations behind one small interface: ``factorize(A).solve(B)``.

The Craig-Bampton reduction solves with the interior stiffness ``K_ii`` for hundreds of right-hand
sides (the constraint modes) and for every step of the shift-invert eigen solve, so the
factorisation is computed once and reused. Back ends, chosen by ``solver=``:

``"auto"`` (default)
    ``"pardiso"`` when :mod:`pypardiso` imports and finds MKL, else ``"splu"``.
``"pardiso"``
    Intel MKL PARDISO through :mod:`pypardiso` (multi-threaded). With ``spd=True`` it uses the
    symmetric positive definite type (mtype 2, Cholesky on the upper triangle), otherwise the real
    non-symmetric type (mtype 11). On large 3-D elasticity matrices it factorises much faster
    than SuperLU (its nested-dissection ordering fills less); the Craig-Bampton times with each
    back end are measured by ``squeal bench stationary`` (README, "Performance").
``"splu"``
    :func:`scipy.sparse.linalg.splu` (SuperLU, COLAMD ordering), always available.
a callable
    ``solver(A)`` returning either an object with a ``solve(B)`` method or a function ``B -> X``
    (e.g. :func:`scipy.sparse.linalg.factorized`). This is how a caller plugs in another library.

:func:`positive_definite` decides whether a sparse symmetric matrix is positive definite by a
factorisation without pivoting (all pivots of symmetric elimination of an SPD matrix are > 0 in any
symmetric ordering, and a non-positive pivot proves the matrix is not SPD), so the cost is that of
one sparse factorisation, never of a dense eigen solve.
"""

from __future__ import annotations

import ctypes
import glob
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from ..errors import ParameterError, nearest

__all__ = ["Factorization", "factorize", "pardiso_available", "positive_definite", "SOLVERS"]

#: Names accepted by ``solver=`` besides a callable.
SOLVERS = ("auto", "pardiso", "splu")

#: Right-hand sides per back-end call: bounds the work arrays of a many-column solve.
BATCH = 512

_PARDISO_STATE: dict = {}


def pardiso_available() -> bool:
    """True when :mod:`pypardiso` imports and its MKL library loads."""
    if "ok" not in _PARDISO_STATE:
        # pypardiso builds a solver at import and, when ctypes cannot find mkl_rt (pip's mkl
        # wheel puts it in <prefix>/lib), globs the whole prefix for it: seconds. Look in the
        # usual place first and hand the path over through pypardiso's PYPARDISO_MKL_RT.
        guess = sorted(glob.glob(os.path.join(sys.prefix, "lib", "libmkl_rt.so*")) + glob.glob(os.path.join(sys.prefix, "Library", "bin", "mkl_rt*.dll")), key=len)
        try:
            if guess:
                ctypes.CDLL(guess[0])
        except OSError:
            guess = []
        old = os.environ.get("PYPARDISO_MKL_RT")
        if guess and old is None:
            os.environ["PYPARDISO_MKL_RT"] = guess[0]
        try:
            import pypardiso

            first = pypardiso.PyPardisoSolver()
            _PARDISO_STATE["mkl_rt"] = getattr(first.libmkl, "_name", None)
            _PARDISO_STATE["ok"] = True
        except Exception:  # ImportError, or OSError/ImportError when mkl_rt is missing
            _PARDISO_STATE["ok"] = False
        finally:
            if guess and old is None:
                del os.environ["PYPARDISO_MKL_RT"]
    return _PARDISO_STATE["ok"]


def _pardiso_solver(mtype: int):
    """A fresh PyPardisoSolver (its own PARDISO handle) without pypardiso's library search.

    The search (``ctypes.util.find_library``) runs a subprocess for every solver; the
    path found the first time is handed over through pypardiso's ``PYPARDISO_MKL_RT`` variable.
    """
    import pypardiso

    path = _PARDISO_STATE.get("mkl_rt")
    if not path:
        return pypardiso.PyPardisoSolver(mtype=mtype)
    old = os.environ.get("PYPARDISO_MKL_RT")
    os.environ["PYPARDISO_MKL_RT"] = path
    try:
        return pypardiso.PyPardisoSolver(mtype=mtype)
    finally:
        if old is None:
            del os.environ["PYPARDISO_MKL_RT"]
        else:
            os.environ["PYPARDISO_MKL_RT"] = old


@dataclass
class Factorization:
    """A factorised square sparse matrix: :meth:`solve` applies ``A^{-1}``.

    Attributes
    ----------
    n : int
        Size of A.
    method : str
        ``"pardiso"``, ``"splu"`` or ``"callable"``.
    seconds : float
        Wall time of the factorisation.
    """

    n: int
    method: str
    _solve: Callable = field(repr=False)
    seconds: float = 0.0
    _close: Callable | None = field(default=None, repr=False)

    def solve(self, B) -> np.ndarray:
        """``A^{-1} B`` for a vector (n,) or a block of columns (n, m), dense or sparse.

        Columns are sent to the back end in batches of :data:`BATCH`.
        """
        if sps.issparse(B):
            B = sps.csc_matrix(B)
            if B.shape[0] != self.n:
                raise ParameterError(f"solve: right-hand side has {B.shape[0]} rows, matrix has {self.n}")
            out = np.empty(B.shape, dtype=np.result_type(B.dtype, float))
            for j in range(0, B.shape[1], BATCH):
                out[:, j : j + BATCH] = self._call(B[:, j : j + BATCH].toarray())
            return out
        B = np.asarray(B)
        if B.shape[0] != self.n:
            raise ParameterError(f"solve: right-hand side has {B.shape[0]} rows, matrix has {self.n}")
        if B.ndim == 1:
            return self._call(B[:, None])[:, 0]
        if B.shape[1] <= BATCH:
            return self._call(B)
        out = np.empty(B.shape, dtype=np.result_type(B.dtype, float))
        for j in range(0, B.shape[1], BATCH):
            out[:, j : j + BATCH] = self._call(B[:, j : j + BATCH])
        return out

    def _call(self, B: np.ndarray) -> np.ndarray:
        if np.iscomplexobj(B):
            return self._call(B.real) + 1j * self._call(B.imag)
        X = np.asarray(self._solve(np.asarray(B, dtype=float)))
        return X.reshape(B.shape)

    def as_operator(self) -> spla.LinearOperator:
        """``A^{-1}`` as a :class:`~scipy.sparse.linalg.LinearOperator` (e.g. ``OPinv`` of eigsh)."""
        return spla.LinearOperator((self.n, self.n), matvec=self.solve, matmat=self.solve, dtype=float)

    def close(self) -> None:
        """Release the back end's memory (PARDISO keeps its factor outside Python)."""
        if self._close is not None:
            try:
                self._close()
            except Exception:
                pass
            self._close = None

    def __del__(self):
        self.close()


def _splu(A: sps.csc_matrix) -> tuple[Callable, None]:
    try:
        lu = spla.splu(A)
    except RuntimeError as exc:  # "Factor is exactly singular"
        raise ParameterError(f"sparse LU failed: {exc}; the matrix is singular") from None
    return lu.solve, None


def _pardiso(A: sps.csr_matrix, spd: bool) -> tuple[Callable, Callable]:
    import pypardiso

    # PARDISO wants every diagonal entry stored, even a zero (a missing one crashes mtype 2), and
    # reads only the upper triangle of the symmetric types.
    C = (sps.triu(A) if spd else A).tocoo()
    n = A.shape[0]
    k = np.arange(n)
    Au = sps.csr_matrix((np.concatenate([C.data, np.zeros(n)]), (np.concatenate([C.row, k]), np.concatenate([C.col, k]))), shape=A.shape)
    Au.sum_duplicates()
    Au.sort_indices()
    solver = _pardiso_solver(2 if spd else 11)
    try:
        solver.factorize(Au)
    except pypardiso.pardiso_wrapper.PyPardisoError as exc:
        what = "not positive definite" if spd and exc.value == -4 else "singular or inconsistent"
        raise ParameterError(f"PARDISO factorisation failed with error {exc.value}: the matrix is {what}") from None
    except ValueError as exc:  # empty rows
        raise ParameterError(f"PARDISO refused the matrix: {exc}") from None

    def solve(B):
        return solver.solve(Au, np.asfortranarray(B))

    return solve, solver.free_memory


def factorize(A, solver="auto", *, spd: bool = False) -> Factorization:
    """Factorise the square sparse matrix *A* once, for many solves.

    Parameters
    ----------
    A : sparse or dense (n, n), real
    solver : ``"auto"``, ``"pardiso"``, ``"splu"`` or callable
        See the module docstring. A callable gets the CSC matrix and returns an object with
        ``solve(B)`` or a function of B.
    spd : bool
        A is symmetric positive definite (lets PARDISO use its Cholesky type, which is faster
        and refuses a matrix that is not positive definite).

    Returns
    -------
    Factorization
    """
    A = sps.csc_matrix(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ParameterError(f"factorize: expected a square matrix but found {A.shape}")
    n = A.shape[0]
    t0 = time.perf_counter()
    close = None
    if callable(solver):
        made = solver(A)
        solve = made.solve if hasattr(made, "solve") else made
        if not callable(solve):
            raise ParameterError("factorize: a callable solver must return a function of B or an object with .solve(B)")
        method = "callable"
    elif isinstance(solver, str):
        if solver not in SOLVERS:
            raise ParameterError(f"solver '{solver}' is not one of {SOLVERS}{nearest(solver, SOLVERS)} (or a callable)")
        use = solver
        if solver == "auto":
            use = "pardiso" if pardiso_available() else "splu"
        if use == "pardiso":
            if not pardiso_available():
                raise ParameterError("solver 'pardiso' needs the pypardiso package (pip install pypardiso); use 'splu' or 'auto'")
            solve, close = _pardiso(A.tocsr(), spd)
        else:
            solve, close = _splu(A)
        method = use
    else:
        raise ParameterError(f"solver must be one of {SOLVERS} or a callable, not {type(solver).__name__}")
    return Factorization(n=n, method=method, _solve=solve, seconds=time.perf_counter() - t0, _close=close)


def positive_definite(A, solver="auto") -> tuple[bool, int | None, str]:
    """Whether the symmetric sparse matrix *A* is positive definite, by one sparse factorisation.

    Returns
    -------
    ok : bool
    row : int or None
        When not positive definite and known: the row (0-based) of the first non-positive diagonal
        entry or elimination pivot.
    detail : str
        A short explanation for messages.
    """
    A = sps.csc_matrix(A, dtype=float)
    n = A.shape[0]
    if n == 0:
        return True, None, "empty"
    d = A.diagonal()
    bad = np.flatnonzero(~(d > 0))
    if bad.size:
        return False, int(bad[0]), f"diagonal entry {d[bad[0]]:.6g} <= 0"
    off = A - sps.diags(d, format="csc")
    off.eliminate_zeros()
    if off.nnz == 0:
        return True, None, "diagonal with positive entries"
    use = solver
    if solver == "auto":
        use = "pardiso" if pardiso_available() else "splu"
    if use == "pardiso" and pardiso_available():
        try:
            f = factorize(A, "pardiso", spd=True)
        except ParameterError:
            return False, None, "the Cholesky factorisation (PARDISO) met a non-positive pivot"
        f.close()
        return True, None, "Cholesky factorisation succeeded"
    # SuperLU in symmetric mode without pivoting: an LDL^T in a fill-reducing symmetric ordering.
    try:
        lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
    except RuntimeError:
        return False, None, "symmetric elimination met a zero pivot"
    if not np.array_equal(lu.perm_r, lu.perm_c):
        return False, None, "symmetric elimination needed off-diagonal pivoting (a zero pivot)"
    piv = lu.U.diagonal()
    nonpos = np.flatnonzero(~(piv > 0))
    if nonpos.size:
        step = int(nonpos[0])
        row = int(np.flatnonzero(lu.perm_c == step)[0])
        return False, row, f"elimination pivot {piv[step]:.6g} <= 0"
    return True, None, "all pivots of symmetric elimination are positive"

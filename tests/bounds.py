"""Tolerances computed from the solves themselves, shared by the numerical tests.

A computed eigenvalue is within about ``eta kappa |lam|`` of the exact one (backward error times
condition number, from the right and left vectors; Tisseur 2000), whatever the CPU, BLAS kernel or
thread count. Comparing against that instead of a fixed relative tolerance keeps a test meaningful
on the problems where QZ is accurate and honest on the ones where it is not. Speed guards count
CPU seconds, not wall time, so that a loaded machine does not fail them.
"""


import numpy as np
import scipy.linalg
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from squeal.core.eigen import backward_errors, condition_numbers, solve_pencil


def eigenvalue_error_bounds(system, lam, X, Y) -> np.ndarray:
    """First-order bound on the absolute error of each computed eigenvalue: eta kappa |lam|."""
    return backward_errors(system, lam, X) * condition_numbers(system, lam, X, Y) * np.abs(lam)


def assert_closed_under_conjugation(system, safety: float = 10.0) -> None:
    """The complex form has complex matrices but real physics: each QZ eigenvalue has its
    conjugate in the set, to within the two eigenvalues' error bounds.

    *safety* covers the first-order nature of eta kappa (measured distance up to 0.98 of
    err_i + err_j: the bound is nearly attained). The bounds themselves must stay far below
    the physics (friction moves eigenvalues by O(mu) |lam|), else the check could not fail:
    at most 1e-4 |lam|, measured <= 2.9e-7 |lam| (in-plane disc), 2.6e-8 (toy, Mindlin).
    """
    lam, X, Y = solve_pencil(system, left=True)
    err = eigenvalue_error_bounds(system, lam, X, Y)
    assert np.all(safety * err <= 1e-4 * np.abs(lam)), np.max(err / np.abs(lam))
    for i, x in enumerate(lam):
        d = np.abs(lam - np.conj(x))
        j = int(np.argmin(d))
        assert d[j] <= safety * (err[i] + err[j]), (i, x, d[j], err[i], err[j])


def definite_residual_bounds(K, M, lam, X) -> np.ndarray:
    """For each computed eigenpair of the definite pencil (K, M), ``||M^-1/2 (K x - lam M x)|| /
    ||M^1/2 x||``: an exact eigenvalue lies within it (the residual bound of a Hermitian-definite
    pencil), evaluated in floating point. K, M dense or sparse; X one column per eigenvalue."""
    K, M = (a.toarray() if sps.issparse(a) else np.asarray(a) for a in (K, M))
    L = np.linalg.cholesky(M)
    R = K @ X - (M @ X) * lam
    num = np.linalg.norm(scipy.linalg.solve_triangular(L, R, lower=True), axis=0)
    return num / np.linalg.norm(L.conj().T @ X, axis=0)


def left_vectors(M, D, K, lam):
    """Left eigenvectors (unit 2-norm) by two steps of inverse iteration with P(lam)^H (sparse LU)."""
    rng = np.random.default_rng(7)
    out = []
    for z in lam:
        lu = spla.splu(sps.csc_matrix((z * z * M + z * D + K).conj().T), permc_spec="MMD_AT_PLUS_A")
        y = rng.standard_normal(M.shape[0]) + 0j
        for _ in range(2):
            y = lu.solve(y)
            y /= np.linalg.norm(y)
        out.append(y)
    return np.array(out).T


def error_bounds(M, D, K, lam, X, Y):
    """First-order error bound of each computed eigenvalue: ||P(lam) x|| / |y^H (2 lam M + D) x| (unit x, y)."""
    X = X / np.linalg.norm(X, axis=0)
    R = (M @ X) * lam**2 + (D @ X) * lam + K @ X
    dP = (M @ X) * (2 * lam) + D @ X
    return np.linalg.norm(R, axis=0) / np.abs(np.sum(Y.conj() * dP, axis=0))

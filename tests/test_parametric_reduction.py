"""The mode-wise parametric reduction (squeal.core.parametric_reduction) against dense QZ solves of the full model.

A brake-like sparse QEP (n = 100: a grid with springs to ground, a circulatory friction coupling
that makes flutter pairs, a gyroscopic term in Omega, a friction-induced damping in 1/Omega and a
geometric stiffness in Omega^2) is small enough for a dense solve at every test point. The test
points are not snapshots. The accuracy the reduction must reach is its own stopping rule: the
backward error of every lifted pair at the training points <= backward_tol, and the first-order
bound of every eigenvalue error <= eigenvalue_rtol |lambda|_max; at other points the errors are
checked against the first-order bound eta * kappa (computed, not measured) with a safety factor.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sps

from squeal.affine import AffineOperator, Parameter
from squeal.core.parametric import ParametricSystem
from squeal.core.parametric_reduction import pair_errors, reduce_parametric
from squeal.core.region import Region, backward_errors, solve_region_dense
from squeal.errors import ParameterError

#: The first-order bound is nearly attained; higher-order terms and rounding get this factor.
SAFETY = 10.0
REGION = Region(0.0, 2500.0, -300.0, 300.0)


def _chain(k: int):
    return sps.diags([-np.ones(k - 1), 2 * np.ones(k), -np.ones(k - 1)], [-1, 0, 1])


def parametric_brake(side: int = 8, length: int = 12, seed: int = 0) -> ParametricSystem:
    """n = side x length grid, stiffer along one side (no repeated eigenvalues but close pairs)."""
    rng = np.random.default_rng(seed)
    n = side * length
    L = (1.37 * sps.kron(_chain(length), sps.eye(side)) + sps.kron(sps.eye(length), _chain(side))).tocsr()
    K0 = 1e6 * (L + 0.05 * sps.diags(1 + 0.1 * rng.random(n)))
    M = 1e-2 * (sps.diags(1 + 0.2 * rng.random(n)) + 0.05 * L)
    idx = np.array([r * side + c for r in range(1, length // 2) for c in range(1, side // 2)])
    rows, cols = np.concatenate([idx, idx + side]), np.concatenate([idx + side, idx])
    skew = np.concatenate([np.ones(idx.size), -np.ones(idx.size)])
    Kf = 0.15e6 * sps.csr_matrix((skew, (rows, cols)), shape=(n, n))
    G = sps.csr_matrix((0.5 * skew, (rows, cols)), shape=(n, n))
    DR = 5.0 * sps.diags(rng.random(n))
    KG = 0.002 * K0
    labels = tuple(f"dof {i}" for i in range(n))
    return ParametricSystem(
        labels, AffineOperator((M.tocsr(),)),
        AffineOperator(((3e-7 * K0 + 10 * M).tocsr(), G, DR), ("1", "Omega", "1 / Omega")),
        AffineOperator((K0.tocsr(), Kf, KG.tocsr()), ("1", "friction_scale", "Omega ** 2")),
        (Parameter("friction_scale", 1.0, "1", "friction factor", lower=0.0, upper=2.0),))


def dense_snapshot(M, D, K, region):
    r = solve_region_dense(M, D, K, region)
    return r.eigenvalues, r.vectors


@pytest.fixture(scope="module")
def system():
    return parametric_brake()


@pytest.fixture(scope="module")
def reduction(system):
    return reduce_parametric(system, REGION, {"Omega": (1.0, 4.0)}, base=system.point(0.0, 0.0),
                             snapshot=dense_snapshot, eigenvalue_rtol=1e-8, backward_tol=1e-10, n_train=17,
                             cluster_rtol=0.02)


def _compare(system, red, values):
    """(max relative eigenvalue error, max backward error, max error / bound) at one point, against the dense solve."""
    p = red.at_values(values)
    M, D, K = system.matrices(p)
    exact = solve_region_dense(M, D, K, REGION, left=True)
    s = red.solve(p, left=True)
    assert len(s) == len(exact.eigenvalues), (s.eigenvalues, exact.eigenvalues)
    j = np.array([np.argmin(np.abs(s.eigenvalues - z)) for z in exact.eigenvalues])
    assert np.unique(j).size == j.size
    dist = np.abs(s.eigenvalues[j] - exact.eigenvalues)
    bound = pair_errors(system, p, s.eigenvalues, s.vectors, s.left).eigenvalue_errors[j]
    # the dense solve's own error: its backward error times the same condition number (rounding)
    exact_err = pair_errors(system, p, exact.eigenvalues, exact.vectors, exact.left.conj()).eigenvalue_errors
    ratio = dist / (bound + exact_err)
    lam_max = np.abs(exact.eigenvalues).max()
    eta = backward_errors(M, D, K, s.eigenvalues, s.vectors)
    return dist.max() / lam_max, eta.max(), ratio.max(), exact


def test_reduction_converges_and_matches_dense_solves_between_snapshots(system, reduction):
    assert reduction.converged
    assert reduction.margin_ok
    for omega in (1.13, 2.71, 3.87):
        err, eta, ratio, exact = _compare(system, reduction, {"Omega": omega})
        assert ratio <= SAFETY, ratio
        assert err <= SAFETY * 1e-8
        assert eta <= SAFETY * 1e-10
        s = reduction.solve(reduction.point(omega=omega), vectors=False)
        assert np.array_equal(np.sign(s.eigenvalues.real[np.argsort(s.eigenvalues.imag)]),
                              np.sign(exact.eigenvalues.real))  # the stability of every mode


def test_rayleigh_iteration_equals_the_dense_block_solve(reduction):
    p = reduction.point(omega=2.2)
    a = reduction.solve(p, method="rqi")
    b = reduction.solve(p, method="eig")
    # the same Ritz value of the same small block by two solvers: to rounding in that block
    # (condition of the small QEP ~ that of the full one; measured 1e-15 relative)
    assert np.allclose(a.eigenvalues, b.eigenvalues, rtol=1e-10, atol=0)


def test_two_parameters(system):
    red = reduce_parametric(system, REGION, {"Omega": (1.0, 4.0), "friction_scale": (0.9, 1.1)},
                            base=system.point(0.0, 0.0), snapshot=dense_snapshot, eigenvalue_rtol=1e-7,
                            backward_tol=1e-9, n_train=25, cluster_rtol=0.02, max_snapshots=24)
    assert red.converged
    err, eta, ratio, _ = _compare(system, red, {"Omega": 3.3, "friction_scale": 0.97})
    assert ratio <= SAFETY and err <= SAFETY * 1e-7 and eta <= SAFETY * 1e-9


def test_refusals(system, reduction):
    base = system.point(0.0, 0.0)
    with pytest.raises(ParameterError, match="friction_scale"):
        reduce_parametric(system, REGION, {"friction_scal": (0, 1)}, base=base, snapshot=dense_snapshot)
    with pytest.raises(ParameterError, match="lower < upper"):
        reduce_parametric(system, REGION, {"Omega": (2, 1)}, base=base, snapshot=dense_snapshot)
    with pytest.raises(ParameterError, match="outside the reduction's range"):
        reduction.point(omega=5.0)
    with pytest.raises(ParameterError, match="reduce over .friction_scale. too"):
        reduction.point(values={"friction_scale": 1.5})


def test_two_modes_of_one_block_never_share_one_eigenvalue():
    """Started both from one eigenpair, two modes of one block get two distinct Ritz values: the
    assignment of the block's Ritz values to the starting eigenvalues with the least total distance
    (checked against every ordered pair of distinct Ritz values of a dense companion solve)."""
    import itertools

    from squeal import mode_solve

    rng = np.random.default_rng(3)
    m = 6
    M = np.eye(m) + 0.1 * np.diag(rng.random(m))
    K = np.diag(1e4 * (1 + np.arange(m))) + 50 * rng.standard_normal((m, m))  # non-symmetric: friction-like
    D = 0.5 * np.eye(m)
    A = np.block([[np.zeros((m, m)), np.eye(m)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    ritz, Z = np.linalg.eig(A)
    up = ritz[ritz.imag > 0]
    a = up[np.argmin(np.abs(up - up.mean()))]
    x = Z[:m, np.argmin(np.abs(ritz - a))]
    anchors = np.array([[a], [a + 0.3 * (up[np.argsort(np.abs(up - a))[1]] - a)]])  # the second near a, toward a neighbour
    starts = np.array([[x], [x]])[:, :, :]
    stack = lambda B: np.repeat(B[None], 2, axis=0)
    pad = np.zeros((2, m), bool)
    lam_plain, _, _ = mode_solve.solve_padded(stack(M), stack(D), stack(K), pad, anchors, starts, np.array([0]))
    assert abs(lam_plain[0] - lam_plain[1]) <= 1e-9 * abs(a)  # the failure this guards against: both on a
    lam, X, Y = mode_solve.solve_padded(stack(M), stack(D), stack(K), pad, anchors, starts, np.array([0]),
                                        blocks=np.array([0, 0]))
    assert abs(lam[0] - lam[1]) > 1e-6 * abs(a)
    best = min(itertools.permutations(range(ritz.size), 2),
               key=lambda ij: abs(ritz[ij[0]] - anchors[0, 0]) + abs(ritz[ij[1]] - anchors[1, 0]))
    assert np.allclose(lam, ritz[list(best)], rtol=1e-12, atol=0)
    for k in range(2):  # right and left vectors of the assigned Ritz values (backward errors at rounding)
        P = lam[k] ** 2 * M + lam[k] * D + K
        scale = abs(lam[k]) ** 2 * np.linalg.norm(M) + abs(lam[k]) * np.linalg.norm(D) + np.linalg.norm(K)
        assert np.linalg.norm(P @ X[k]) <= 1e3 * np.finfo(float).eps * scale  # measured ~1e-15 relative
        assert np.linalg.norm(Y[k] @ P) <= 1e3 * np.finfo(float).eps * scale


def test_a_stuck_mode_joins_only_the_modes_close_to_it_at_a_common_snapshot():
    from squeal.core.parametric_reduction import _veering

    modes = [{"eigs": {0: -1 + 1000j, 1: -1 + 1001j}}, {"eigs": {0: -2 + 1004j}}, {"eigs": {1: -2 + 1003j}},
             {"eigs": {0: -1 + 1200j, 1: -1 + 1201j}}, {"eigs": {2: -1 + 1000j}}]
    # mode 0 stuck: mode 1 (0.4 % away at snapshot 0) and mode 2 (0.2 % at snapshot 1) join it; mode 3 is
    # 20 % away, mode 4 shares no snapshot with it
    assert _veering(modes, [0], 0.005, []) == [(0, 1), (0, 2)]
    assert _veering(modes, [0], 0.003, []) == [(0, 2)]
    assert _veering(modes, [0], 0.005, [(0, 1)]) == [(0, 2)]  # already one block: not again
    assert _veering(modes, [3], 0.005, []) == []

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

"""The exact sparse solve in a region (squeal.core.region) and its independent count (squeal.core.eigencount).

Against dense QZ on cases small enough for it: a random sparse brake-like QEP and a modal
reduction of the TU Berlin brake M0; then the full TU Berlin M0 (4669 DOFs) at Omega = 4 pi
against the eigenvalues published with it. The TU Berlin matrices are read from
``examples/tu-berlin-m0/`` when the repository has them, else from ``../shared/data``; the tests
that need them are skipped when neither exists.

Tolerances of eigenvalue comparisons are first-order error bounds computed from the solves:
``|lambda - lambda_exact| <~ ||P(lambda) x|| ||y|| / |y^H P'(lambda) x|`` (unit x, y; the
product eta kappa |lambda| of Tisseur 2000, in which the norm weights cancel), with the left
vector y from inverse iteration.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import scipy.io
import scipy.linalg
import scipy.sparse as sps
import scipy.sparse.linalg as spla

import squeal.core.region as R
from squeal.core.eigen import solve_pencil_scaled
from squeal.core.eigencount import clear_contour, count_eigenvalues, splu_det_phase, with_conjugates
from squeal.core.region import Region, backward_errors, bench_region, solve_region, solve_region_dense, _first_gap
from squeal.errors import ParameterError

from bounds import error_bounds, left_vectors

ROOT = Path(__file__).resolve().parents[1]
_CANDIDATES = (ROOT / "examples" / "tu-berlin-m0", Path(os.environ.get("SQUEAL_SHARED", "/work/shared")) / "data" / "tu-berlin-m0")
TU_DIR = next((p for p in _CANDIDATES if (p / "BMLL00.mat").exists()), None)
needs_tu = pytest.mark.skipif(TU_DIR is None, reason="TU Berlin M0 matrices not found")

#: Published eigenvalues at Omega = 4 pi (BrakeSqueal0.1 notebook; 4 significant digits), rad/s.
PUBLISHED_UNSTABLE = (1.192e2 + 2.626e4j, 7.483e1 + 1.740e4j, 5.474 + 4.932e3j, 5.738e-1 + 3.638e4j, 9.587e-5 + 5.131e3j)
PUBLISHED_STABLE = (-4.333e-2 + 1.009e4j, -1.122 + 1.409e3j, -1.433 + 3.521e3j, -1.834 + 3.337e3j, -1.913 + 1.634e4j,
                    -2.367 + 4.038e3j, -3.983 + 3.919e4j, -6.571 + 2.289e4j)
#: Safety factor on the first-order bounds (tests/bounds.py: they are nearly attained).
SAFETY = 10.0


def brake_like(side: int = 18, mu: float = 0.1, seed: int = 0):
    """A sparse brake-like QEP on a side x side grid (n = side^2): M SPD, K = SPD + circulatory friction, D light.

    K0 a grid stiffness with springs to ground (1e6 N/m), M lumped masses (1e-2 kg) with a
    consistent-like coupling, friction a follower-force coupling ``mu k (E_ij - E_ji)`` of a
    contact patch's neighbouring DOFs (it couples the grid's nearly double modes: flutter),
    D = 3e-7 K0 + 10 M plus a skew gyroscopic part on the patch. Three unstable modes.
    """
    rng = np.random.default_rng(seed)
    n = side * side
    T = sps.diags([-np.ones(side - 1), 2 * np.ones(side), -np.ones(side - 1)], [-1, 0, 1])
    eye = sps.eye(side)
    L = (sps.kron(T, eye) + sps.kron(eye, T)).tocsr()
    K0 = 1e6 * (L + 0.05 * sps.diags(1 + 0.1 * rng.random(n)))
    M = 1e-2 * (sps.diags(1 + 0.2 * rng.random(n)) + 0.05 * L)
    idx = np.array([r * side + c for r in range(side // 9, side // 3) for c in range(side // 6, side // 2)])
    rows, cols = np.concatenate([idx, idx + side]), np.concatenate([idx + side, idx])
    skew = np.concatenate([np.ones(idx.size), -np.ones(idx.size)])
    Kf = mu * 1e6 * sps.csr_matrix((skew, (rows, cols)), shape=(n, n))
    G = sps.csr_matrix((0.5 * skew, (rows, cols)), shape=(n, n))
    return M.tocsr(), (3e-7 * K0 + 10 * M + G).tocsr(), (K0 + Kf).tocsr()


def tu_berlin(omega: float = 4 * np.pi):
    """M, D(Omega), K(Omega) of the TU Berlin M0 (issue 16's convention, Omega_ref = 1 rad/s, f_ref = 1600 Hz)."""
    m = {k: sps.csc_matrix(scipy.io.loadmat(TU_DIR / f"{k}00.mat")[k])
         for k in ("BMLL", "BDLL", "BYLL", "BDIWLL", "BHLL", "BKLL", "BKQLL", "BWLL")}
    D = m["BDLL"] + m["BYLL"] * omega + m["BDIWLL"] * (1 / omega - 1) + m["BHLL"] / (2 * np.pi * 1600)
    K = m["BKLL"] + m["BKQLL"] + m["BWLL"] * (omega**2 - 1)
    return m["BMLL"].tocsr(), D.tocsr(), K.tocsr()


@pytest.fixture(scope="module")
def tu():
    return tu_berlin()


def assert_same_set(M, D, K, region, sparse, dense):
    """One-to-one: every dense eigenvalue in the region has a sparse one within the bounds, and back."""
    Y = left_vectors(M, D, K, dense.eigenvalues)
    bd = error_bounds(M, D, K, dense.eigenvalues, dense.vectors, Y)
    assert sparse.eigenvalues.size == dense.eigenvalues.size, (sparse.eigenvalues, dense.eigenvalues)
    # both ascending in omega; pair each dense eigenvalue with its nearest sparse one
    j = np.array([np.argmin(np.abs(sparse.eigenvalues - z)) for z in dense.eigenvalues])
    assert np.unique(j).size == j.size  # a bijection
    lam = sparse.eigenvalues[j]
    bs = error_bounds(M, D, K, lam, sparse.vectors[:, j], Y)
    dist = np.abs(lam - dense.eigenvalues)
    assert np.all(dist <= SAFETY * (bs + bd)), np.max(dist / (bs + bd))
    # the bounds are far below the distance of every eigenvalue to the region's boundary, so no
    # eigenvalue can sit on one side in one solve and on the other side in the other
    edge = np.minimum.reduce([np.abs(lam.real - region.sigma_lo), np.abs(lam.real - region.sigma_hi),
                              np.abs(lam.imag - region.omega_lo), np.abs(lam.imag - region.omega_hi)])
    assert np.all(SAFETY * (bs + bd) < edge)
    return dist, bs, bd


# ------------------------------------------------------------------------------------------ unit checks

def test_region_refuses_bad_bounds():
    for args in ((100, 100, -1, 1), (-1, 100, -1, 1), (0, 100, 1, 1), (0, np.nan, -1, 1)):
        with pytest.raises(ParameterError):
            Region(*args)
    r = Region(0, 100, -1, 1)
    assert r.omega_hi == pytest.approx(2 * np.pi * 100)
    assert list(r.contains(np.array([0.5 + 100j, 0.5 - 100j, 2 + 100j, 0.5 + 700j, 3.0]))) == [True, False, False, False, False]


def test_solve_region_refuses_bad_input():
    M, D, K = brake_like(side=6)
    region = Region(0, 1000, -50, 50)
    with pytest.raises(ParameterError, match="k must be"):
        solve_region(M, D, K, region, k=0)
    with pytest.raises(ParameterError, match="real"):
        solve_region(M, D * 1j, K, region)
    with pytest.raises(ParameterError, match="D: expected"):
        solve_region(M, D[:5, :5], K, region)
    with pytest.raises(ParameterError, match="Region"):
        solve_region(M, D, K, (0, 1000, -50, 50))


def test_first_gap():
    assert _first_gap([], 0.0, 1.0) == (0.0, 1.0)
    assert _first_gap([(-1, 0.4), (0.5, 2)], 0.0, 1.0) == (0.4, 0.5)
    assert _first_gap([(-1, 0.6), (0.5, 0.8)], 0.0, 1.0) == (0.8, 1.0)
    assert _first_gap([(0.5, 2), (-1, 0.6)], 0.0, 1.0) is None


def test_contour_keeps_clear_of_known_eigenvalues():
    r = Region(0, 100, -1, 1)
    s0, s1, w0, w1 = clear_contour(r, np.array([1.0 + 300j, 0.2 + 0j, 5 + 1j]), 1e-3)
    assert (s0, w1) == (-1, r.omega_hi)  # nothing near the left and top edges
    assert 1e-3 <= s1 - 1 + 1e-12 <= 3e-3 and 1e-3 <= -w0 + 1e-12 <= 3e-3  # moved out by a step or two
    assert list(with_conjugates(np.array([1 + 2j, 1 - 2j, 3 + 1j, 4.0]), 1e-9)) == [1 + 2j, 1 - 2j, 3 + 1j, 4, 3 - 1j]


def test_det_phase_matches_the_dense_determinant():
    rng = np.random.default_rng(3)
    for t in range(6):
        n = 60
        A = (sps.random(n, n, density=0.08, random_state=t) + rng.standard_normal() * sps.eye(n)
             + 1j * sps.random(n, n, density=0.04, random_state=t + 10)).tocsc()
        sign, _ = np.linalg.slogdet(A.toarray())
        # LU is backward stable: the phase of det(A + E), |E| ~ n eps |A|, differs by at most about
        # n eps cond(A) (measured differences <= 1.3e-14 rad, cond <= 280)
        bound = n * np.finfo(float).eps * np.linalg.cond(A.toarray())
        d = np.angle(np.exp(1j * (splu_det_phase(A) - np.angle(sign))))
        assert abs(d) <= bound, (d, bound)


def test_backward_error_is_the_issue_definition_and_scale_invariant():
    M, D, K = brake_like(side=5)
    rng = np.random.default_rng(0)
    lam = np.array([3 + 5000j, -1 + 200j])
    X = rng.standard_normal((25, 2)) + 1j * rng.standard_normal((25, 2))
    Md, Dd, Kd = M.toarray(), D.toarray(), K.toarray()
    ref = [np.max(np.abs((l * l * Md + l * Dd + Kd) @ x))
           / np.max((abs(l) ** 2 * np.abs(Md) + abs(l) * np.abs(Dd) + np.abs(Kd)) @ np.abs(x)) for l, x in zip(lam, X.T)]
    r = backward_errors(M, D, K, lam, X)
    assert np.allclose(r, ref, rtol=1e-12)
    # a change of units of the unknowns (x = S y, S diagonal) leaves the componentwise r unchanged
    S = sps.diags(10.0 ** rng.uniform(-3, 3, 25))
    rs = backward_errors(M @ S, D @ S, K @ S, lam, sps.diags(1 / S.diagonal()) @ X)
    assert np.allclose(rs, r, rtol=1e-12)


# ------------------------------------------------------------------------------------------ against dense QZ

def test_brake_like_case_matches_dense_qz_exactly():
    """n = 324: the region solve finds exactly the dense QZ eigenvalues in the region (none missed, none spurious)."""
    M, D, K = brake_like()
    region = Region(500, 2000, -40, 40)
    res = solve_region(M, D, K, region, count=True)
    dense = solve_region_dense(M, D, K, region, solver=solve_pencil_scaled)
    assert res.complete and res.covered and res.disagreements.size == 0
    assert res.count.unknown_inside == 0 and res.count.known_inside >= len(res)
    assert len(res) == 49  # measured; the comparison below is what matters
    dist, bs, bd = assert_same_set(M, D, K, region, res, dense)
    # measured: max distance 3.3e-10 rad/s, bounds bs + bd up to 1.8e-9, largest ratio 0.88
    assert res.unstable.size == np.sum(dense.eigenvalues.real > 0) == 3
    # componentwise backward errors of the sparse pairs: a few eps (measured <= 2.6e-15; the dense
    # QZ pairs' r, measured <= 1.1e-14, are no better): ARPACK's Ritz pairs at tol=0
    assert np.max(res.backward_errors) <= 64 * np.finfo(float).eps


def test_count_sees_a_missing_and_a_spurious_eigenvalue():
    M, D, K = brake_like()
    region = Region(500, 2000, -40, 40)
    res = solve_region(M, D, K, region, count=True)
    known = with_conjugates(res.found, 1e-6)
    discs = [(s.shift, s.radius) for s in res.shifts] + [(np.conj(s.shift), s.radius) for s in res.shifts]
    inside = res.eigenvalues[len(res) // 2]
    missing = count_eigenvalues(M, D, K, res.count.contour, known[known != inside], discs=discs)
    assert missing.unknown_inside == 1 and missing.resolved
    spurious = count_eigenvalues(M, D, K, res.count.contour, np.append(known, [5 + 9000j, 5 - 9000j]), discs=discs)
    assert spurious.unknown_inside == -1 and spurious.resolved


def test_second_pass_reports_an_eigenvalue_the_first_pass_missed(monkeypatch):
    """An eigenvalue dropped from every first-pass run (Arnoldi failing silently) is a disagreement."""
    M, D, K = brake_like()
    region = Region(500, 2000, -40, 40)
    target = solve_region(M, D, K, region).eigenvalues[20]
    orig = R._arnoldi

    def lossy(*args):
        run = orig(*args)
        if run.pass_index != 1:
            return run
        keep = np.abs(run.lam - target) > 1e-6 * abs(target)
        return R._Run(run.shift, run.k, run.lam[keep], run.X[:, keep], run.radius, run.solves, run.factor_seconds,
                      run.arnoldi_seconds, run.pass_index)

    monkeypatch.setattr(R, "_arnoldi", lossy)
    res = solve_region(M, D, K, region)
    assert res.covered and not res.complete
    assert res.disagreements.size == 1 and abs(res.disagreements[0] - target) <= 1e-6 * abs(target)
    assert np.min(np.abs(res.eigenvalues - target)) <= 1e-6 * abs(target)  # the second pass's copy is kept
    alone = solve_region(M, D, K, region, second_pass=False)
    assert alone.complete and np.min(np.abs(alone.eigenvalues - target)) > 1e-6 * abs(target)  # why it matters


def test_bench_region_compares_the_sets():
    M, D, K = brake_like(side=8)
    b = bench_region(M, D, K, Region(0, 3000, -100, 100), dense_solver=solve_pencil_scaled)
    assert b.missing.size == 0 and b.spurious.size == 0 and b.speedup > 0
    assert b.dense.eigenvalues.size == b.sparse.eigenvalues.size > 10
    assert b.max_distance < 1e-9  # relative; measured 4.2e-15


@needs_tu
def test_reduced_tu_berlin_matches_dense_qz_exactly(tu):
    """n = 300: the TU Berlin brake projected on its 300 lowest undamped modes of (sym K, M)."""
    M, D, K = tu
    _, V = spla.eigsh((0.5 * (K + K.T)).tocsc(), k=300, M=M.tocsc(), sigma=0, which="LM")
    Mr, Dr, Kr = (sps.csr_matrix(V.T @ (A @ V)) for A in (M, D, K))
    region = Region(0, 6500, -50, 200)
    res = solve_region(Mr, Dr, Kr, region, count=True)
    dense = solve_region_dense(Mr, Dr, Kr, region, solver=solve_pencil_scaled)
    assert res.complete and res.count.unknown_inside == 0
    assert len(res) == 15
    assert_same_set(Mr, Dr, Kr, region, res, dense)
    # measured: max distance 4.5e-10 rad/s, bounds up to 2.1e-8, largest ratio 0.039
    # backward errors: those of a backward-stable solve of the 2n x 2n linearisation, gamma_2n = 2n eps
    # (1.3e-13 here); measured 5.3e-15 to 1.5e-14 (the modal basis V comes from ARPACK with a random
    # start, so the reduced matrices and the pairs' rounding differ from run to run)
    assert np.max(res.backward_errors) <= 2 * Mr.shape[0] * np.finfo(float).eps


# ------------------------------------------------------------------------------------------ TU Berlin M0

def _significant_unit(x: float) -> float:
    """Half a unit in the 4th significant digit of x."""
    return 0.5 * 10.0 ** (np.floor(np.log10(abs(x))) - 3)


@needs_tu
def test_tu_berlin_published_eigenvalues_to_four_digits(tu):
    M, D, K = tu
    region = Region(0, 6500, -50, 200)
    res = solve_region(M, D, K, region)
    assert res.complete, (res.covered, res.disagreements)
    lam = res.eigenvalues
    for p in PUBLISHED_UNSTABLE + PUBLISHED_STABLE:
        z = lam[np.argmin(np.abs(lam - p))]
        assert abs(z.real - p.real) <= _significant_unit(p.real), (p, z)
        assert abs(z.imag - p.imag) <= _significant_unit(p.imag), (p, z)
    # nothing unstable in 0-6.5 kHz that is not published: sigma > 0 exactly the five published
    # (the window's sigma_hi = 200 1/s holds the fastest growth, 119.2 1/s, with a margin)
    assert res.unstable.size == len(PUBLISHED_UNSTABLE)
    # the digits are meaningful: first-order error bounds of the thirteen, against half a unit in
    # the 4th digit. Measured bounds 1.8e-9 to 1.7e-7 (rounding of the residual of a stiff model
    # dominates them); the real part 9.587e-5 of an eigenvalue of modulus 5131 is at the limit of
    # double precision: bound 1.7e-8 against a 4th-digit half-unit of 5e-9, so its 4th digit
    # agrees but only three are certified. Every other part is certified to 4 digits.
    pubs = PUBLISHED_UNSTABLE + PUBLISHED_STABLE
    sel = np.array([np.argmin(np.abs(lam - p)) for p in pubs])
    b = error_bounds(M, D, K, lam[sel], res.vectors[:, sel], left_vectors(M, D, K, lam[sel]))
    unit_re, unit_im = (np.array([_significant_unit(f(p)) for p in pubs]) for f in (np.real, np.imag))
    assert np.all(SAFETY * b <= unit_im), b / unit_im
    assert list(np.flatnonzero(SAFETY * b > unit_re)) == [pubs.index(9.587e-5 + 5.131e3j)], b / unit_re
    assert np.all(b <= 10 * unit_re), b / unit_re
    # componentwise backward errors: measured <= 9.4e-15 (ARPACK's Ritz pairs for the farthest
    # eigenvalues of a disc lose a little against the nearest)
    assert np.max(res.backward_errors) <= 1e3 * np.finfo(float).eps


@pytest.mark.slow  # the argument-principle count costs ~70 sparse LUs of P(z): 15-25 s on a loaded 2-core machine
@needs_tu
def test_tu_berlin_count_confirms_the_region_is_complete(tu):
    M, D, K = tu
    res = solve_region(M, D, K, Region(0, 6500, -50, 200), count=True)
    assert res.complete and res.count.resolved
    assert res.count.unknown_inside == 0 and res.count.known_inside == len(res) == 18

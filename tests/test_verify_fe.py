"""Time-domain verification of a general sparse second-order system (transient.verify.verify_system).

The integrator is the implicit [m/m] Pade stepping with sparse LUs (transient.rational). Checked:

* the stepping reproduces its exact discrete eigenvalues log(R_m(h lambda)) / h and its inverse
  map is exact (closed form, any order);
* a sparse QEP with closed-form eigenvalues (2 x 2 circulatory blocks, mixed by an orthogonal
  banded transformation): every unstable mode's measured sigma agrees with the closed form
  within the computed resolution ``sigma_bound``; the dense system stepped by the exact
  propagator (``expm``, a second method) agrees as well;
* a record that cannot resolve a growth rate (loose explicit integration) does not pass;
* the TU Berlin M0 (4669 DOFs) at Omega = 4 pi: the three clearly unstable modes (119, 75,
  5.5 1/s) and the one at 9.59e-5 1/s confirmed within ``sigma_bound`` plus the first-order
  error bound of the predicted eigenvalue (backward error x condition, left vector by inverse
  iteration). About 25 s: four runs of 640-1100 steps of a 4669-DOF sparse complex solve each
  (the point of the test is the full model), skipped when the matrices are absent.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sps

from squeal.core.system import SecondOrderSystem
from transient.errors import NoUnstableModeError, TransientError
from transient.linear import simulate_system
from transient.rational import PADE_ORDERS, PadeStepper, pade_discrete_eigenvalue, pade_inverse, pade_poles
from transient.verify import verify_system

from bounds import error_bounds, left_vectors

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "tu-berlin-m0.toml"
needs_m0 = pytest.mark.skipif(not (ROOT / "examples" / "tu-berlin-m0" / "BMLL00.mat").exists(),
                              reason="TU Berlin M0 matrices not found")
EPS = np.finfo(float).eps


# ------------------------------------------------------------------------------ the Pade stepping
@pytest.mark.parametrize("m", PADE_ORDERS)
def test_pade_partial_fractions_and_inverse(m):
    """R_m from its partial fractions equals N(x)/N(-x); |R(iy)| = 1; the inverse map is exact."""
    p, r = pade_poles(m)
    x = np.array([0.3 + 0.7j, -2.0 + 5j, 1e-3j, 4j])
    from math import factorial as f
    N = lambda z: sum(f(2 * m - k) * f(m) / (f(2 * m) * f(k) * f(m - k)) * z**k for k in range(m + 1))  # noqa: E731
    partial = (-1.0) ** m + sum(rj / (x - pj) for pj, rj in zip(p, r))
    assert np.allclose(partial, N(x) / N(-x), rtol=1e-13)
    y = np.linspace(-30, 30, 7)
    assert np.allclose(np.abs(N(1j * y) / N(-1j * y)), 1.0, rtol=1e-14)  # A-stable, no artificial growth
    for lam in (119.2 + 26258j, 9.59e-5 + 5131j, -3.0 + 1000j):
        h = 2 * math.pi / lam.imag / 16
        mu = pade_discrete_eigenvalue(lam, h, m)
        assert abs(pade_inverse(mu, h, m) - lam) <= 100 * EPS * abs(lam)  # measured <= 3e-15 |lam|
    with pytest.raises(TransientError):
        pade_poles(7)


def _blocks(n_blocks=6, seed=3):
    """Block-diagonal QEP of 2 x 2 blocks ``m I, d I, [[k1, c], [-c, k2]]`` with closed-form eigenvalues,
    mixed by an orthogonal banded Q (two layers of Givens rotations): (Q^T M Q, Q^T D Q, Q^T K Q)."""
    rng = np.random.default_rng(seed)
    n = 2 * n_blocks
    m = rng.uniform(0.5, 2.0, n_blocks)
    d = rng.uniform(0.0, 0.02, n_blocks) * m * 1e3
    k1 = (2 * np.pi * rng.uniform(200, 2000, n_blocks)) ** 2 * m
    k2 = k1 * rng.uniform(1.01, 1.05, n_blocks)
    c = (k2 - k1) * rng.uniform(0.3, 2.0, n_blocks)  # > (k2 - k1) / 2: flutter where the damping allows
    Mb, Db, Kb, lam, X = [], [], [], [], []
    for i in range(n_blocks):
        Kblk = np.array([[k1[i], c[i]], [-c[i], k2[i]]])
        Mb.append(m[i] * np.eye(2))
        Db.append(d[i] * np.eye(2))
        Kb.append(Kblk)
        kap, V = np.linalg.eig(Kblk.astype(complex))
        for j in range(2):  # m lam^2 + d lam + kappa = 0, the root with omega > 0
            roots = np.roots([m[i], d[i], kap[j]])
            for s in roots:
                if s.imag > 0:
                    x = np.zeros(n, complex)
                    x[2 * i: 2 * i + 2] = V[:, j]
                    lam.append(s)
                    X.append(x)
    Q = np.eye(n)
    for start in (0, 1):
        for a in range(start, n - 1, 2):
            th = rng.uniform(0, 2 * np.pi)
            G = np.eye(n)
            G[a, a] = G[a + 1, a + 1] = math.cos(th)
            G[a, a + 1], G[a + 1, a] = -math.sin(th), math.sin(th)
            Q = Q @ G
    bd = lambda blocks: sps.block_diag(blocks).toarray()  # noqa: E731
    M, D, K = (Q.T @ bd(b) @ Q for b in (Mb, Db, Kb))
    X = Q.T @ np.array(X).T
    labels = [f"dof{i}" for i in range(n)]
    return SecondOrderSystem(sps.csr_matrix(M), sps.csr_matrix(D), sps.csr_matrix(K), labels), \
        SecondOrderSystem(M, D, K, labels), np.array(lam), X


def test_stepper_has_the_exact_discrete_eigenvalues():
    """A mode of the closed-form QEP, started alone, is multiplied per step by exactly R_m(h lambda)."""
    sparse, _, lam, X = _blocks()
    i = int(np.argmax(lam.real))
    for m in (1, 2, 3):
        h = 2 * np.pi / lam[i].imag / 12
        st = PadeStepper(sparse, h, order=m)
        x, v = X[:, i], lam[i] * X[:, i]
        x1, v1 = st.step(x, v, measure=True)  # complex state: one step of the mode
        w = np.exp(h * st.discrete_eigenvalue(lam[i]))
        assert np.linalg.norm(x1 - w * x) <= 1e3 * EPS * np.linalg.norm(x)  # measured ~1e-15
        assert np.linalg.norm(v1 - w * v) <= 1e3 * EPS * np.linalg.norm(v)
        assert st.step_residual < 1e-13


def test_verify_system_closed_form_sparse_and_dense():
    sparse, dense, lam, X = _blocks()
    unstable = np.sort(lam[lam.real > 0].real)[::-1]
    assert unstable.size >= 3
    res = verify_system(sparse, lam, X, top=3, samples_per_period=16)
    assert len(res.checks) == 3 and not res.stable and res.passed()
    for c in res.checks:
        assert c.eq24_response.method == "pade2"
        # the closed form is exact to rounding: the record's resolution is the whole tolerance
        assert abs(c.eq24.sigma - c.predicted.real) <= c.sigma_bound + 10 * EPS * abs(c.predicted)
        assert c.sigma_error < 1e-3 and c.growth_confirmed and c.resolved()  # measured 1.6e-4 (the known bias)
    # the table names what was integrated (the system, not Eq. 24) and has no disc-frame columns
    head = res.table().splitlines()[1].split()
    assert "sigma_sim" in head and not any(h.startswith(("sigma_eq24", "sigma_disc", "disc")) for h in head)
    assert all(len(row.split()) == len(head) for row in res.table().splitlines()[2:])
    assert res.to_dict()["integrated"] == "system"
    # a second method: the dense system, exact propagator expm(S dt) (no discretisation bias)
    ex = verify_system(dense, lam, X, top=3, method="expm")
    for c, e in zip(res.checks, ex.checks):
        assert c.index == e.index and e.eq24_response.method == "expm"
        assert abs(e.eq24.sigma - e.predicted.real) <= e.sigma_bound + 10 * EPS * abs(e.predicted)
        assert e.sigma_bound < c.sigma_bound  # measured 1e-10 vs 1.6e-4 |sigma|
    # simulate_system: "auto" steps a sparse system by Pade, a dense one not
    z0 = np.concatenate([X[:, 0].real, (lam[0] * X[:, 0]).real])
    assert simulate_system(sparse, z0, 1e-3, n_samples=50).method == "pade2"
    assert simulate_system(dense, z0, 1e-3, n_samples=50).method != "pade2"


def test_an_unresolved_growth_rate_is_not_confirmed():
    """A loose explicit integration cannot resolve sigma: the check reports it and does not pass."""
    _, dense, lam, X = _blocks()
    res = verify_system(dense, lam, X, top=1, method="RK23", rtol=1e-3, min_cycles=40, max_cycles=40)
    c = res.checks[0]
    assert c.sigma_bound > 0.02 * c.predicted.real and not c.resolved() and not res.passed()


def test_verify_system_refuses_bad_input():
    sparse, _, lam, X = _blocks()
    with pytest.raises(TransientError):
        verify_system(sparse, lam, X[:, :-1])
    with pytest.raises(TransientError):
        verify_system(sparse, lam, X, channels=0)
    with pytest.raises(TransientError):
        verify_system(sparse, lam, X, stable="maybe")
    stable = lam.real > 0
    with pytest.raises(NoUnstableModeError):
        verify_system(sparse, lam[~stable], X[:, ~stable])
    # the modes given are stable but the system is not: without sigma_max the 447 1/s mode (started by
    # rounding) overtakes the record, which then shows it, not the mode (the check fails, as it must)
    res = verify_system(sparse, lam[~stable], X[:, ~stable], stable="least_damped", top=1)
    assert res.stable and res.checks[0].predicted.real < 0 and not res.passed()
    assert abs(res.checks[0].eq24.omega - lam[np.argmax(lam.real)].imag) < 0.01 * lam.imag.max()
    res = verify_system(sparse, lam[~stable], X[:, ~stable], stable="least_damped", top=1, sigma_max=lam.real.max())
    c = res.checks[0]
    assert res.passed() and abs(c.eq24.sigma - c.predicted.real) <= c.sigma_bound + 10 * EPS * abs(c.predicted)
    assert any("span shortened" in n for n in res.notes)


# ------------------------------------------------------------------------------ TU Berlin M0
@needs_m0
def test_m0_unstable_modes_confirmed_by_time_integration():
    from squeal.core.region import Region, solve_region
    from squeal.model.fe_brake import load_fe_brake

    b = load_fe_brake(EXAMPLE)
    point = b.point({"Omega": 4 * np.pi})
    system = b.system.at(point)
    M, D, K = b.matrices({"Omega": 4 * np.pi})
    sol = solve_region(M, D, K, Region(0, 6500, -200, 200), second_pass=False)
    lam, X = sol.eigenvalues, sol.vectors
    fast = dict(samples_per_period=12, min_cycles=30)  # Pade bias (2 pi / 12)^4 / 144 = 5.2e-4 sigma
    res = verify_system(system, lam, X, point=point, top=3, **fast)
    tiny = int(np.argmin(np.where(lam.real > 0, lam.real, np.inf)))  # 9.59e-5 + 5131i
    # the slowest one alone, its span shortened by the fastest (119 1/s) as in the full run
    res_tiny = verify_system(system, lam[[tiny]], X[:, [tiny]], point=point, top=1, sigma_max=lam.real.max(), **fast)
    checks = res.checks + res_tiny.checks
    pred = np.array([c.predicted for c in checks])
    assert np.allclose(pred.real, [119.2, 74.83, 5.474, 9.587e-5], rtol=1e-3)  # published (4 digits)
    # the prediction's own error: first-order bound eta kappa |lam| (measured <= 2e-11 |lam|)
    idx = [int(np.argmin(np.abs(lam - p))) for p in pred]
    pred_err = error_bounds(M, D, K, lam[idx], X[:, idx], left_vectors(M, D, K, lam[idx]))
    for c, e in zip(checks, pred_err):
        # measured |sigma - sigma_pred| = 0.0194, 0.0122, 8.9e-4, 1.56e-8 1/s: the Pade bias (1.6e-4 sigma), which
        # sigma_bound contains exactly; the rest of sigma_bound (estimator spread + rounding) is ~1e-11 1/s
        assert abs(c.eq24.sigma - c.predicted.real) <= c.sigma_bound + e
        assert c.resolved() and c.growth_confirmed
        # omega: the Pade bias (2 pi / 12)^4 / 720 = 1.0e-4 omega, exactly the inverse map's, plus the spread
        h = c.eq24_response.dt
        omega_bias = abs(c.eq24.omega - pade_inverse(c.eq24.eigenvalue, h, 2).imag)
        assert abs(c.eq24.omega - c.predicted.imag) <= omega_bias + c.eq24.omega_err + 1e3 * EPS * abs(c.predicted) + e
        assert c.eq24_response.method == "pade2" and c.eq24_response.displacement.shape[1] == 8
    assert res.passed() and res_tiny.passed()
    assert checks[-1].sigma_bound < 1e-3 * checks[-1].predicted.real  # 9.59e-5 resolved to 1.6e-4 relative

"""The moving-load eigenanalysis against limits and independent solves (docs/formulation.md, ladder rungs 3-4)."""

import numpy as np
import pytest
import scipy.linalg

from squeal.core.coupling import couple
from squeal.core.eigen import (backward_errors, condition_numbers, solve_pencil, solve_pencil_scaled, solve_standard,
                          spectrum)
from squeal.core.minimal import two_dof, two_dof_threshold

from bounds import assert_closed_under_conjugation
from toy import toy_disc, toy_stationary


@pytest.fixture(scope="module")
def toy():
    st = toy_stationary()
    disc = toy_disc()
    return st, disc


def _spec(brake, mu, omega, solver=solve_standard):
    p = brake.system.point(mu, omega)
    return spectrum(brake.system.at(p), solver)


@pytest.mark.parametrize("omega", [0.0, 6.2, 60.0, -30.0])
def test_no_instability_without_friction(toy, omega):
    st, disc = toy
    brake = couple(st, disc, damping=np.zeros((st.n, st.n)))
    s = _spec(brake, 0.0, omega)
    # Undamped and frictionless: purely imaginary spectrum. |sigma| stays at rounding level
    # (1e-12 |lambda| is ~1e4 eps for a matrix of this condition); 1e-9 is the bound.
    assert np.all(s.sigma <= 1e-9 * np.abs(s.eigenvalues))
    assert len(s) == brake.n


def _constrained_reference(st, disc, loss=1.0):
    """Omega = 0, mu = 0, undamped disc: the eigenvalues (omega > 0) of the stationary model and the
    disc joined by w_p = S y, solved on the null space of the constraint (built here, independently
    of squeal.core.coupling), with the stationary stiffness times *loss* (1 + i eta: structural damping)."""
    r, th = st.contact_coordinates()
    iu, iv, iw = st.contact_dofs()
    plate = disc.plate
    scale = 1.0 / np.sqrt(plate.mass_per_area * plate.outer_radius**2)
    cols, w2 = [], []
    for k, l, om, R in zip(disc.k, disc.l, disc.omega, disc.radial(r)):
        if l == 0:
            cols.append(R * scale); w2.append(om**2)
        elif l > 0:
            cols.append(np.sqrt(2) * R * np.cos(l * th) * scale); w2.append(om**2)
            cols.append(np.sqrt(2) * R * np.sin(l * th) * scale); w2.append(om**2)
    Sr = np.array(cols).T
    n, N = st.n, Sr.shape[1]
    Mg = scipy.linalg.block_diag(st.mass.toarray(), np.eye(N))
    Kg = scipy.linalg.block_diag(loss * st.stiffness_matrix().toarray(), np.diag(w2))
    G = np.zeros((len(iw), n + N))
    G[np.arange(len(iw)), iw] = 1.0
    G[:, n:] = -Sr
    Z = scipy.linalg.null_space(G)
    if loss == 1.0:
        return 1j * np.sqrt(scipy.linalg.eigh(Z.T @ Kg @ Z, Z.T @ Mg @ Z, eigvals_only=True))
    lam = 1j * np.sqrt(scipy.linalg.eigvals(Z.T @ Kg @ Z, Z.T @ Mg @ Z))  # principal root: omega > 0
    return lam[np.argsort(lam.imag)]


def test_static_coupled_frequencies_equal_constrained_symmetric_solve(toy):
    """Omega = 0, mu = 0, undamped: the stationary model and the disc joined by w_p = S y,
    solved as a real symmetric problem on the null space of the constraint (built here)."""
    st, disc = toy
    brake = couple(st, disc, damping=np.zeros((st.n, st.n)))
    s = _spec(brake, 0.0, 0.0)
    w = _constrained_reference(st, disc).imag
    # both are exact solves of the same problem: agreement to rounding (1e-9 relative)
    np.testing.assert_allclose(np.sort(s.omega), w, rtol=1e-9)


def test_structural_damping_enters_as_complex_stiffness(toy):
    """Structural damping (1 + i eta) K of the stationary parts reaches the coupled system (it was
    once dropped silently): against the independent constrained solve with the complex stiffness,
    and every mode decays (sigma < 0) where the undamped one does not."""
    import dataclasses

    from squeal.stationary.model import Damping

    st, disc = toy
    ratio = 0.02
    damped = dataclasses.replace(st, damping=Damping(kind="structural", ratio=ratio))
    brake = couple(damped, disc)
    s = _spec(brake, 0.0, 0.0)
    ref = _constrained_reference(st, disc, loss=complex(1.0, 2 * ratio))
    assert s.eigenvalues.size == ref.size
    # both are backward-stable solves of one problem: agreement to n eps cond, measured 1e-13;
    # 1e-9 relative as for the undamped test above
    np.testing.assert_allclose(s.eigenvalues, ref, rtol=1e-9)
    assert np.all(s.sigma < 0)  # modes with stationary strain decay; pure disc modes have none here
    assert np.max(-s.sigma / np.abs(s.eigenvalues)) <= ratio * (1 + 1e-9)  # at most the material's own loss


def test_spectrum_closed_under_conjugation_complex_form(toy):
    st, disc = toy
    brake = couple(st, disc, damping=1e-5 * st.stiffness_matrix().toarray(), real=False)
    # the complex (paper) form has complex matrices; the physics is real, so each lambda has
    # its conjugate in the set, to the accuracy of QZ: its eta kappa, not a fixed 1e-9 relative
    # (measured 2.5e-10 relative on Haswell, 3.6e-10 on Sandybridge kernels; QZ's backward error
    # on this unbalanced pencil is up to 8.8e-10, eta kappa up to 2.6e-8)
    assert_closed_under_conjugation(brake.system.at(brake.system.point(0.7, 6.2)))


def test_real_form_equals_complex_form_and_naive_solver(toy):
    st, disc = toy
    C = 1e-5 * st.stiffness_matrix().toarray()
    real = couple(st, disc, damping=C, real=True)
    cplx = couple(st, disc, damping=C, real=False)
    a = _spec(real, 0.7, 6.2)
    b = _spec(cplx, 0.7, 6.2, solver=solve_pencil)
    assert len(a) == len(b)
    np.testing.assert_allclose(a.eigenvalues, b.eigenvalues, rtol=1e-8)
    assert np.isrealobj(real.system.at(real.system.point(0.7, 6.2)).K)


def test_mirror_symmetric_model_same_spectrum_for_reversed_speed(toy):
    st, disc = toy
    brake = couple(st, disc, damping=1e-5 * st.stiffness_matrix().toarray())
    a = _spec(brake, 0.6, 6.2)
    b = _spec(brake, 0.6, -6.2)  # d = sign(Omega) reverses the friction with the speed
    np.testing.assert_allclose(a.eigenvalues, b.eigenvalues, rtol=1e-9)
    # and friction reversed alone is not a symmetry (the test can fail)
    c = _spec(brake, 0.6, 60.0)
    assert np.max(np.abs(c.eigenvalues - a.eigenvalues)) > 1e-6 * np.max(np.abs(a.eigenvalues))


def _max_sigma(system, mu):
    s = spectrum(system.at(system.point(mu, 0.0)))
    return np.max(s.sigma / np.abs(s.eigenvalues))


def test_two_dof_threshold_closed_form():
    sys = two_dof()
    mu_c = two_dof_threshold()
    lo, hi = 0.5 * mu_c, 2.0 * mu_c
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _max_sigma(sys, mid) > 1e-9:
            hi = mid
        else:
            lo = mid
    # sigma grows like sqrt(mu - mu_c): the 1e-9 detection level shifts the bisected threshold
    # by ~1e-18 relative; the 1e-6 bound is the issue's
    assert abs(hi / mu_c - 1) < 1e-6


def test_two_dof_damping_stabilises_below_threshold():
    mu_c = two_dof_threshold()
    sys = two_dof(c=20.0)
    for mu in np.linspace(0, 0.99 * mu_c, 7):
        s = spectrum(sys.at(sys.point(mu, 0.0)))
        assert np.all(s.sigma < 0)
    # and well above the threshold the damped model flutters
    assert _max_sigma(sys, 1.5 * mu_c) > 0


def test_bad_operating_points(toy):
    st, disc = toy
    brake = couple(st, disc, damping=np.zeros((st.n, st.n)))
    for kwargs, needle in ((dict(mu=-0.1, omega=1.0), "mu"), (dict(mu=float("nan"), omega=1.0), "mu"),
                           (dict(mu=0.5, omega=float("inf")), "omega")):
        with pytest.raises(ValueError, match=needle):
            brake.system.point(**kwargs)
    with pytest.raises(ValueError, match="did you mean 'fluid'"):
        brake.system.point(0.5, 1.0, {"fluidd": 1e6})
    with pytest.raises(ValueError, match="empty"):
        couple(st, disc, damping=np.zeros((st.n, st.n)), contact_mask=np.zeros(len(st.contacts), bool))


def test_tracking_keeps_identity_through_coalescence():
    from squeal.studies.sweep import sweep

    mu_c = two_dof_threshold()
    sys = two_dof(c=0.0)
    mus = np.linspace(0.2 * mu_c, 1.8 * mu_c, 81)
    sw = sweep(sys, "mu", mus, workers=1)
    assert sw.eigenvalues.shape == (2, 81)
    after = mus > mu_c * 1.01
    sig = sw.sigma[:, after]
    # beyond the threshold one track grows and the other decays at every step: the tracks do
    # not swap (sorting by frequency would, since both share one frequency there)
    assert (np.all(sig[0] > 0) and np.all(sig[1] < 0)) or (np.all(sig[0] < 0) and np.all(sig[1] > 0))
    # before it, the two tracks keep their frequency order and move continuously
    f = sw.frequency_hz[:, ~after]
    assert np.all(np.diff(np.sign(f[0] - f[1])) == 0)


def test_parallel_sweep_equals_serial():
    from squeal.studies.sweep import sweep

    sys = two_dof(c=5.0)
    mus = np.linspace(0.0, 1.0, 24)
    a = sweep(sys, "mu", mus, workers=1)
    b = sweep(sys, "mu", mus, workers=2)
    np.testing.assert_allclose(a.eigenvalues, b.eigenvalues, rtol=1e-12)


def test_energy_shares_partition_and_virial(toy):
    from squeal.core.participation import EnergyPartition

    st, disc = toy
    brake = couple(st, disc, damping=np.zeros((st.n, st.n)))
    s = _spec(brake, 0.0, 0.0)
    part = EnergyPartition(brake)
    springs = brake.system.nominal_values
    disc_dominated = 0
    for i in range(len(s)):
        p = part(s.eigenvalues[i], s.vectors[:, i], springs)
        assert abs(sum(p.kinetic.values()) - 1) < 1e-12 and abs(sum(p.strain.values()) - 1) < 1e-12
        # undamped, static, frictionless mode: kinetic = strain energy (Rayleigh quotient);
        # the two are summed from different matrices, so this checks T, S and the partition
        tk, ts = p.totals
        assert abs(tk / ts - 1) < 1e-8
        disc_dominated += p.dominant == "disc"
    assert 0 < disc_dominated < len(s)


def test_eigenvalues_only_path_equals_full(toy):
    st, disc = toy
    brake = couple(st, disc, damping=1e-5 * st.stiffness_matrix().toarray())
    sys = brake.system.at(brake.system.point(0.7, 6.2))
    a = spectrum(sys)
    b = spectrum(sys, vectors=False)
    assert b.vectors is None and len(a) == len(b)
    # same LAPACK Hessenberg-QR iteration with and without the vectors: rounding-level agreement
    np.testing.assert_allclose(b.eigenvalues, a.eigenvalues, rtol=1e-10)


def test_equilibrated_qz_is_invariant_to_units_and_agrees_with_the_companion_solve(toy):
    """solve_pencil_scaled: QZ after scaling each coordinate by |K_ii|^-1/2 and time by gamma.
    A change of units per DOF (x = D y, D from 1e-3 to 1e3) does not change the eigenvalues; the
    raw QZ loses accuracy under it, the equilibrated one must not."""
    st, disc = toy
    brake = couple(st, disc, damping=1e-5 * st.stiffness_matrix().toarray(), real=False)
    sys = brake.system.at(brake.system.point(0.7, 6.2))
    ref = spectrum(couple(st, disc, damping=1e-5 * st.stiffness_matrix().toarray()).system.at(
        brake.system.point(0.7, 6.2)), solve_standard)
    D = 10.0 ** np.random.default_rng(4).uniform(-3, 3, sys.n)
    units = type(sys)(*(D[:, None] * np.asarray(a) * D[None, :] for a in (sys.M, sys.C, sys.K)), sys.labels)
    a = spectrum(sys, solve_pencil_scaled)
    b = spectrum(units, solve_pencil_scaled)
    assert len(a) == len(b) == len(ref)
    # both are backward-stable solves of well-conditioned problems: rounding level (measured
    # 3.7e-15 and 3.5e-15; the raw solve_pencil: 4.4e-10 and, with the units changed, 1.4)
    np.testing.assert_allclose(a.eigenvalues, ref.eigenvalues, rtol=1e-10)
    np.testing.assert_allclose(b.eigenvalues, ref.eigenvalues, rtol=1e-10)
    # the eigenvectors map back to the caller's coordinates: residual of P(lam) x
    for j, lam in enumerate(b.eigenvalues):
        P = lam**2 * units.M + lam * units.C + units.K
        x = b.vectors[:, j]
        assert np.linalg.norm(P @ x) <= 1e-10 * np.linalg.norm(P) * np.linalg.norm(x)


@pytest.mark.parametrize("solver", [solve_standard, solve_pencil, solve_pencil_scaled])
def test_left_vectors_solve_the_adjoint_and_give_the_eigenvalue_derivative(toy, solver):
    """Left eigenvectors on request: y^H (lam^2 M + lam C + K) = 0, and the first-order
    perturbation dlam/dmu = -y^H K_mu x / y^H (2 lam M + C) x (which needs both vectors)
    equals a central finite difference of the eigenvalues in mu (an independent check)."""
    st, disc = toy
    brake = couple(st, disc)
    mu, omega, h = 0.6, 6.2, 1e-6
    p = brake.system.point(mu, omega)
    sys = brake.system.at(p)
    s = spectrum(sys, solver, left=True)
    M, C, K = sys.M, sys.C, sys.K
    eps = np.finfo(float).eps
    # the problem's condition numbers, from the companion solve's own (refined) left vectors, so
    # that the bound below does not depend on the vectors it checks
    ref = spectrum(sys, left=True)
    kappa = condition_numbers(sys, ref.eigenvalues, ref.vectors, ref.left)
    eta = backward_errors(sys, s.eigenvalues, s.vectors)
    for j, lam in enumerate(s.eigenvalues):
        y, x = s.left[:, j], s.vectors[:, j]
        P = lam**2 * M + lam * C + K
        # A left vector can be no better than the computed lam allows: lam is off by at most
        # delta = eta kappa |lam| (this solver's backward error, the problem's condition number),
        # and the exact left vector's residual at lam + delta is ~ delta ||P'(lam)||; plus the
        # rounding of P; x 10 for the first-order estimate. Measured ratio to the bracket <= 0.62
        # over the three solvers on Haswell, Sandybridge and generic kernels. The right residual
        # ||P x|| in place of delta ||P'|| misses the non-normality (n times it failed at 47 x
        # on the generic kernel, QZ mode 26). The unconjugated y^T P exceeds the bound 3e9 to
        # 5e11 times: the check separates a left vector from a mere transpose.
        r = int(np.argmin(abs(ref.eigenvalues - lam)))
        delta = eta[j] * kappa[r] * abs(lam)
        bound = 10 * (eps * np.linalg.norm(P) + delta * np.linalg.norm(2 * lam * M + C))
        assert np.linalg.norm(y.conj() @ P) <= bound, j
    # M, C and K all carry friction terms (rows of L1); each is linear in mu, so the
    # difference quotient is exact up to rounding
    Mp, Cp, Kp = brake.system.matrices(brake.system.point(mu + h, omega))
    Mm, Cm, Km = brake.system.matrices(brake.system.point(mu - h, omega))
    dM, dC, dK = ((a - b) / (2 * h) for a, b in ((Mp, Mm), (Cp, Cm), (Kp, Km)))
    # the reference difference uses the companion solve for both solvers: QZ's eigenvalue noise
    # divided by 2h would swamp it
    err = backward_errors(sys, ref.eigenvalues, ref.vectors) * condition_numbers(sys, ref.eigenvalues, ref.vectors, ref.left)
    lam_p = spectrum(brake.system.at(brake.system.point(mu + h, omega))).eigenvalues
    lam_m = spectrum(brake.system.at(brake.system.point(mu - h, omega))).eigenvalues
    for j, lam in enumerate(s.eigenvalues):
        y, x = s.left[:, j], s.vectors[:, j]
        d = -(y.conj() @ (lam**2 * dM + lam * dC + dK) @ x) / (y.conj() @ (2 * lam * M + C) @ x)
        ip, im = np.argmin(abs(lam_p - lam)), np.argmin(abs(lam_m - lam))
        fd = (lam_p[ip] - lam_m[im]) / (2 * h)
        # central difference: rounding of each end at most eta * kappa |lam| (backward error
        # times condition number of the companion solve, a posteriori; at most 1.5e-13 here),
        # doubled and divided by 2h, with a factor 10 for the change of eta kappa between the
        # ends; truncation O(h^2 |d3 lam / d mu3|) and the vectors' error in d (QZ: eta kappa
        # <= 5e-8) are covered by 1e-7 |lam|. Measured |d - fd| <= 2.2e-8 |lam|.
        r = int(np.argmin(abs(ref.eigenvalues - lam)))
        assert abs(d - fd) <= (1e-7 + 10 * err[r] / h) * abs(lam), (j, d, fd)

"""Time-domain verification (docs/formulation.md, ladder rungs 5-6) and the nonlinear contact extension.

The estimators see only the sampled records; the prediction chooses the excitation (the real
part of the mode's eigenvector), the span and the sampling.
"""

import math

import numpy as np
import pytest

from squeal.core.coupling import couple
from squeal.core.eigen import spectrum
from squeal.errors import SquealError
from squeal.core.minimal import two_dof, two_dof_threshold
from transient import (ContactModel, DiscFrameModel, IntegrationLimitError, Limits, NoUnstableModeError,
                       TransientError, benchmark_expm, envelope_fit, estimate_mode, limit_cycle, matrix_pencil,
                       mode_state, plot_verification, preload_from_pressure, random_state, simulate,
                       simulate_system, verify)

from toy import toy_disc, toy_stationary

# sampling and span of the toy checks: 30 periods of the mode at 8 samples per period (the
# estimates are limited by the integration, ~1e-7 relative, far inside the tolerances)
FAST = dict(min_cycles=30, max_cycles=30, samples_per_period=8, rtol=1e-9)


@pytest.fixture(scope="module")
def toy():
    st = toy_stationary()
    disc = toy_disc()
    # light non-proportional-in-the-coupled-sense damping (1e-9 K): the toy stays unstable at
    # mu = 0.7 for Omega = 6.2 and 600 rad/s (checked by the eigen solver in each test)
    C = 1e-9 * st.stiffness_matrix().toarray()
    return st, disc, C, couple(st, disc, damping=C)


def test_two_dof_simulation_reproduces_flutter_eigenvalue():
    sys = two_dof(c=2.0)
    mu = 1.3 * two_dof_threshold()
    system = sys.at(sys.point(mu, 0.0))
    s = spectrum(system)
    lam = s.eigenvalues[s.unstable()[0]]
    assert lam.real > 0
    period = 2 * math.pi / lam.imag
    # a random start excites both the growing and the decaying branch of the coalesced pair
    r = simulate_system(system, random_state(2, 1e-6, seed=1), 8 / lam.real, dt=period / 16)
    e = estimate_mode(r.t, r.displacement)
    assert abs(e.sigma - lam.real) <= 5e-3 * lam.real
    assert abs(e.omega - lam.imag) <= 5e-3 * lam.imag
    # the data-based uncertainty is small and covers the actual error
    assert e.sigma_err < 1e-3 * lam.real and abs(e.sigma - lam.real) <= 10 * e.sigma_err + 1e-9 * lam.real
    # both modes are in the fit: the decaying one too
    for ev in s.eigenvalues:
        assert np.min(np.abs(e.poles.s - ev)) < 1e-6 * abs(ev)
    # the second, independent estimator (peak envelope) agrees to a few per cent
    f = envelope_fit(r.t, r.displacement)
    assert abs(f.sigma / lam.real - 1) < 0.05 and abs(f.omega / lam.imag - 1) < 5e-3


@pytest.mark.parametrize("omega", [6.2, 60.0, 600.0])
def test_toy_eq24_and_disc_frame_reproduce_top_unstable_modes(toy, omega):
    st, disc, C, brake = toy
    point = brake.system.point(0.7, omega)
    s = spectrum(brake.system.at(point))
    assert s.unstable().size >= 3
    res = verify(brake, point, top=3, disc=disc, damping=C, **FAST)
    assert len(res.checks) == 3 and not res.stable and res.passed()
    for c in res.checks:
        assert c.predicted == s.eigenvalues[c.index]
        assert c.sigma_error <= 0.02 and c.omega_error <= 1e-3
        assert c.disc_sigma_error <= 0.03 and c.disc_omega_error <= 1e-3
        # the two simulations describe the same physical motion sample by sample
        assert c.trajectory_difference < 1e-6
        assert c.eq24.sigma_err < 0.01 * c.predicted.real
    if omega >= 60.0:
        # the l = 4 pattern turns by more than a radian under the pads during each run (600: several turns)
        assert all(4 * omega * c.eq24_response.t[-1] > (1.0 if omega == 60.0 else 2 * math.pi) for c in res.checks)


def test_span_is_shortened_when_a_faster_mode_would_take_over(toy):
    st, disc, C, brake = toy
    point = brake.system.point(0.7, 600.0)
    # the weak 1385 Hz mode (sigma ~ 6 1/s) next to a 4638 Hz mode growing at ~101 1/s
    res = verify(brake, point, top=1, band_hz=(1300, 1500), disc_frame=False, min_cycles=200, max_cycles=200,
                 samples_per_period=8, rtol=1e-9)
    c = res.checks[0]
    assert 1300 < c.predicted.imag / (2 * math.pi) < 1500
    assert any("shortened" in n for n in res.notes)
    gap = 101.24 - c.predicted.real
    assert gap * c.eq24_response.t[-1] <= 10.0 + 1e-6
    assert c.sigma_error <= 0.02 and c.omega_error <= 1e-3
    from transient.verify import _dominance_limit

    with pytest.raises(TransientError, match="cannot be verified"):
        _dominance_limit(complex(1.0, 1e3), 1e4, 1.0, [])


def test_disc_frame_check_can_fail(toy):
    """With the disc turning the wrong way relative to the friction, the disc-frame motion is a
    different one (the mirror-image mode decays): the comparison is sensitive to the kinematics."""
    st, disc, C, brake = toy
    point = brake.system.point(0.7, 600.0)
    s = spectrum(brake.system.at(point))
    i = s.unstable()[0]
    lam = s.eigenvalues[i]
    z0 = mode_state(lam, s.vectors[:, i])
    period = 2 * math.pi / lam.imag
    ref = simulate(brake, point, z0, 30 * period, dt=period / 8, rtol=1e-9)
    wrong = DiscFrameModel.from_brake(brake, point, disc=disc, damping=C)
    wrong.Omega = -wrong.Omega
    r = wrong.simulate(wrong.state_from_brake(brake, z0), 30 * period, dt=period / 8, rtol=1e-9)
    assert np.max(np.abs(r.displacement - ref.displacement)) > 0.3 * np.max(np.abs(ref.displacement))
    assert estimate_mode(r.t, r.displacement).sigma < 0 < lam.real


def test_disc_frame_mass_solves_agree_and_inputs_are_checked(toy):
    st, disc, C, brake = toy
    point = brake.system.point(0.7, 600.0)
    s = spectrum(brake.system.at(point))
    i = s.unstable()[0]
    z0 = mode_state(s.eigenvalues[i], s.vectors[:, i])
    period = 2 * math.pi / s.eigenvalues[i].imag
    a = DiscFrameModel.from_brake(brake, point, disc=disc, damping=C)
    b = DiscFrameModel.from_brake(brake, point, disc=disc, damping=C, mass_solve="direct")
    ra = a.simulate(a.state_from_brake(brake, z0), 5 * period, dt=period / 8)
    rb = b.simulate(b.state_from_brake(brake, z0), 5 * period, dt=period / 8)
    assert np.max(np.abs(ra.displacement - rb.displacement)) < 1e-8 * np.max(np.abs(ra.displacement))
    # Mt(t) = Et Mt(0) Et^T: the factored identity holds at a time where R(t) is far from I
    t = 1.3e-3
    Et = np.eye(a.nxi)
    Et[a.se, a.se] = a.rotations(t)[0].T
    np.testing.assert_allclose(a.mass(t), Et @ a.mass(0.0) @ Et.T, atol=1e-12 * np.abs(a.mass(0.0)).max())
    # a damping matrix or disc other than the brake's is refused, not verified
    with pytest.raises(TransientError, match="differs from the brake"):
        DiscFrameModel.from_brake(brake, point, disc=disc, damping=2 * C)
    with pytest.raises(TransientError, match="disc"):
        DiscFrameModel.from_brake(brake, point, disc=toy_disc(L=3), damping=C)
    # the brake carries its disc and damping: nothing else needed ...
    DiscFrameModel.from_brake(brake, point)
    # ... and without them the disc has to be given
    import dataclasses

    with pytest.raises(TransientError, match="disc="):
        DiscFrameModel.from_brake(dataclasses.replace(brake, disc=None), point, damping=C)


def test_complex_form_gives_real_physical_response(toy):
    st, disc, C, _ = toy
    brake = couple(st, disc, damping=C, real=False)
    point = brake.system.point(0.7, 600.0)
    s = spectrum(brake.system.at(point))
    i = s.unstable()[0]
    lam = s.eigenvalues[i]
    period = 2 * math.pi / lam.imag
    # conjugate-symmetric start: the real part of the complex-form eigenvector (complex DOFs
    # y_{k,-l} = conj(y_{k,l}) make the physical state real)
    z0 = np.concatenate([s.vectors[:, i], lam * s.vectors[:, i]])
    z0 = 0.5 * (z0 + _mirror(brake, z0))
    r = simulate(brake, point, z0, 20 * period, dt=period / 8, rtol=1e-9)
    assert r.imag_residual < 1e-9
    e = estimate_mode(r.t, r.displacement)
    assert abs(e.sigma / lam.real - 1) < 0.02 and abs(e.omega / lam.imag - 1) < 1e-3


def _mirror(brake, z):
    """The conjugate state: conj of every coordinate with the (k, l) <-> (k, -l) disc swap."""
    n = brake.n
    sy = brake.disc_slice
    idx = np.arange(n)
    pos = {(k, l): i for i, (k, l) in enumerate(zip(brake.disc_k, brake.disc_l))}
    swap = np.array([pos[(k, -l)] for k, l in zip(brake.disc_k, brake.disc_l)])
    idx[sy] = sy.start + swap
    perm = np.concatenate([idx, n + idx])
    return np.conj(z[perm])


def test_nonlinear_contact_saturates_while_linear_grows(toy):
    st, disc, C, brake = toy
    point = brake.system.point(1.0, 600.0)
    s = spectrum(brake.system.at(point))
    i = s.unstable()[0]
    lam = s.eigenvalues[i]
    period = 2 * math.pi / lam.imag
    preload = preload_from_pressure(st, 1.6e3, 1e-2)  # 16 N per pad over 8 nodes: 2 N each
    np.testing.assert_allclose(preload, 2.0)
    out = {}
    for linear in (True, False):
        m = ContactModel(st, disc, point, preload=preload, damping=C, stiffness=3e8, linear=linear)
        # started at ~1/5 of the amplitude at which the first node would lift off
        z0 = m.state_from_brake(brake, mode_state(lam, s.vectors[:, i], amplitude=5e-8))
        r = m.simulate(z0, 5.5 / lam.real, dt=period / 12, rtol=1e-5, limits=Limits(max_rhs=400_000, wall_time=60))
        out[linear] = (r, limit_cycle(r))
    (rl, cl), (rn, cn) = out[True], out[False]
    a_lin = rl.amplitude()
    k = a_lin.size // 10
    # linear penalty model: grows like e^(sigma t) (sigma ~ 0.8 of Eq. 24's: the contact compliance),
    # still growing at the end, and would pull on the pads
    assert a_lin[-k:].max() > 20 * a_lin[:k].max()
    assert cl.ratio > 1.3 and cl.separated > 0.1
    # nonlinear: bounded, a limit cycle (ratio of the last two windows ~ 1) near the mode's frequency
    assert 0.8 < cn.ratio < 1.25
    assert cn.amplitude < 0.3 * a_lin[-k:].max()
    assert abs(cn.growth_rate) < 0.2 * lam.real
    assert abs(cn.frequency / lam.imag - 1) < 0.1
    assert 0 < cn.separated < 1
    assert rn.extra["normal_force"].min() >= 0.0


def test_expm_benchmark(toy):
    st, disc, C, brake = toy
    system = brake.system.at(brake.system.point(0.7, 600.0))
    b = benchmark_expm(system, 2e-3, n_samples=401, rtol=1e-10)
    assert b["n_state"] == 2 * brake.n and b["n_samples"] == 401
    assert b["max_rel_error"] < 1e-7
    assert b["speed_ratio"] > 0 and b["nfev"] > 0


def test_matrix_pencil_on_synthetic_record():
    t = np.arange(800) * 1e-4
    s1, s2 = complex(3.0, 2 * math.pi * 440), complex(-20.0, 2 * math.pi * 700)
    y = np.real(1.0 * np.exp(s1 * t) + 0.3j * np.exp(s2 * t))
    p = matrix_pencil(t, y)
    for target in (s1, s2):
        assert np.min(np.abs(p.s - target)) < 1e-6 * abs(target)
    e = estimate_mode(t, y)
    assert abs(e.eigenvalue - s1) < 1e-6 * abs(s1)


def test_bad_input(toy):
    st, disc, C, brake = toy
    point = brake.system.point(0.7, 6.2)
    n2 = 2 * brake.n
    z0 = random_state(brake.n)
    for t_end in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(TransientError, match="time span"):
            simulate(brake, point, z0, t_end, n_samples=10)
    bad = z0.copy()
    bad[3] = np.nan
    with pytest.raises(TransientError, match="non-finite"):
        simulate(brake, point, bad, 1e-3, n_samples=10)
    with pytest.raises(TransientError, match="expected a vector"):
        simulate(brake, point, z0[:-1], 1e-3, n_samples=10)
    with pytest.raises(TransientError, match="zero"):
        simulate(brake, point, np.zeros(n2), 1e-3, n_samples=10)
    with pytest.raises(IntegrationLimitError, match="max_rhs"):
        simulate(brake, point, z0, 1e-2, n_samples=10, limits=Limits(max_rhs=100))
    with pytest.raises(IntegrationLimitError, match="wall-clock"):
        simulate(brake, point, z0, 10.0, n_samples=10, method="DOP853", limits=Limits(wall_time=1e-3, max_step=1e-6))
    with pytest.raises(TransientError, match="method"):
        simulate(brake, point, z0, 1e-3, n_samples=10, method="Euler")
    with pytest.raises(TransientError, match="max_step"):
        Limits(max_step=0.0)
    # a damped toy at mu = 0.7, Omega = 6.2 has no unstable mode: refused, or the decay checked
    C2 = 1e-6 * st.stiffness_matrix().toarray()
    stable = couple(st, disc, damping=C2)
    p2 = stable.system.point(0.7, 6.2)
    assert spectrum(stable.system.at(p2)).unstable().size == 0
    with pytest.raises(NoUnstableModeError, match="no unstable mode"):
        verify(stable, p2, disc=disc, damping=C2)
    res = verify(stable, p2, disc=disc, damping=C2, stable="least_damped", top=1, **FAST)
    assert res.stable and res.checks[0].predicted.real < 0
    assert res.checks[0].sigma_error < 0.02 and res.checks[0].disc_sigma_error < 0.03
    with pytest.raises(TransientError, match="stable"):
        verify(brake, point, stable="maybe")
    with pytest.raises(TransientError, match="uniform"):
        estimate_mode(np.r_[0.0, np.cumsum(np.random.default_rng(0).uniform(1, 2, 99))], np.ones(100))
    with pytest.raises(TransientError, match="preload"):
        ContactModel(st, disc, point, preload=0.0, damping=C)
    # every one of them is a squeal input error (ValueError)
    assert issubclass(IntegrationLimitError, SquealError) and issubclass(NoUnstableModeError, ValueError)


def test_plot_verification(toy, tmp_path):
    st, disc, C, brake = toy
    res = verify(brake, brake.system.point(0.7, 600.0), top=1, disc=disc, damping=C, **FAST)
    path = tmp_path / "verify.png"
    plot_verification(res, path)
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    d = res.to_dict()
    assert d["passed"] and d["modes"][0]["sigma_rel_error"] < 0.02


# ------------------------------------------------------- spectral filter, fast disc-frame right-hand side


def test_band_filter_is_the_invariant_subspace_of_the_band(toy):
    from transient.filtering import band_filter
    from transient.linear import LinearModel

    st, disc, C, brake = toy
    S = LinearModel(brake.system.at(brake.system.point(0.7, 6.2))).S
    cut = 2 * math.pi * 3000.0
    flt = band_filter(S, cut)
    # kept = the eigenvalues of S with |omega| <= cut, by a second computation (numpy eig of S itself)
    ev = np.linalg.eigvals(S)
    want = ev[np.abs(ev.imag) <= cut]
    assert flt.kept.size == want.size > 0
    # 1e-9: eigenvalues of a well-conditioned toy from two LAPACK paths (scaled Schur, unscaled eig)
    assert np.max(np.min(np.abs(flt.kept[:, None] - want[None, :]), axis=1)) <= 1e-9 * np.max(np.abs(ev))
    assert np.max(np.min(np.abs(want[:, None] - flt.kept[None, :]), axis=1)) <= 1e-9 * np.max(np.abs(ev))
    # the subspace is invariant: a state in it stays in it under z' = S z (scaled coordinates)
    d = np.r_[np.ones(brake.n), np.full(brake.n, 1 / flt.w_ref)]
    Ss = d[:, None] * S / d[None, :]
    Z = flt.basis
    assert np.linalg.norm(Ss @ Z - Z @ (Z.T @ Ss @ Z)) <= 1e-10 * np.linalg.norm(Ss)  # rounding of the Schur form
    # a first-order eigenvector below the cut-off passes unchanged, one above is removed
    w, V = np.linalg.eig(S)
    lo, hi = int(np.argmin(np.where(np.abs(w.imag) <= cut, np.abs(w), np.inf))), int(np.argmax(np.abs(w.imag)))
    for k, keep in ((lo, True), (hi, False)):
        z = np.real(V[:, k] / V[np.argmax(np.abs(V[:, k])), k])
        p, removed = flt.project(z)
        assert (removed < 1e-9) if keep else (removed > 0.99)  # 1e-9: rounding; 0.99: nearly all of it
    with pytest.raises(TransientError, match="no eigenvalue"):
        band_filter(S, 1e-3)
    with pytest.raises(TransientError, match="positive"):
        band_filter(S, -1.0)


def test_filter_options_are_checked(toy):
    st, disc, C, brake = toy
    point = brake.system.point(0.7, 6.2)
    with pytest.raises(TransientError, match="spectral_filter must be"):
        verify(brake, point, spectral_filter="maybe", disc=disc, damping=C)
    with pytest.raises(TransientError, match="disc_frame_cycles"):
        verify(brake, point, disc_frame_cycles=1, disc=disc, damping=C)
    with pytest.raises(TransientError, match="needs band_hz"):
        verify(brake, point, spectral_filter="band", disc=disc, damping=C)
    with pytest.raises(TransientError, match="below a mode"):
        verify(brake, point, spectral_filter="band", band_hz=(500, 10000), filter_cutoff_hz=1400.0, disc=disc, damping=C)


def test_disc_frame_fast_rhs_equals_term_by_term_rhs(toy):
    st, disc, C, brake = toy
    model = DiscFrameModel.from_brake(brake, brake.system.point(0.7, 600.0), disc=disc, damping=C)
    z = np.random.default_rng(3).standard_normal((2 * model.nxi, 4))
    for t in (0.0, 1.3e-3, 0.37):  # the disc has turned by 0 .. 35 turns
        a, b = model.rhs(t, z), model.rhs_assembled(t, z)
        assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(b))  # same equations, products reassociated
    assert np.allclose(model.rhs(0.2, z[:, 0]), model.rhs_assembled(0.2, z[:, 0]), rtol=0, atol=1e-12 * np.abs(z).max()
                       * np.abs(model.rhs_assembled(0.2, z)).max())


# ------------------------------------------------------- the reference brake (coarse mesh, reduced)


@pytest.fixture(scope="module")
def coarse_brake():
    from squeal.model.build import build_model
    from squeal.model.config import default_config

    cfg = default_config()
    cfg["stationary"]["mesh"] = "coarse"
    return build_model(cfg, projected=False).brake


def test_reference_brake_in_band_modes_verified_with_the_band_filter(coarse_brake):
    """Above the band the reduced reference brake has friction-layer modes growing ~100x faster than
    any in-band mode: unfiltered, no in-band record is possible; on the invariant subspace of the
    modes up to 1.2 x band top (same S, exact stepping) every top mode is reproduced."""
    brake = coarse_brake
    point = brake.system.point(0.7, 6.2)
    s = spectrum(brake.system.at(point))
    f = s.frequency_hz
    in_band = (f >= 500) & (f <= 10000)
    assert s.sigma[f > 12000].max() > 30 * s.sigma[in_band].max()  # the spurious modes (measured ~60x)
    with pytest.raises(TransientError, match="overtake"):
        verify(brake, point, top=3, band_hz=(500, 10000), spectral_filter="none", disc_frame=False)
    res = verify(brake, point, top=3, band_hz=(500, 10000), disc_frame=False, min_cycles=20)
    assert any("spectral filter" in n for n in res.notes) and len(res.checks) == 3 and res.passed()
    for c in res.checks:
        assert c.predicted == s.band(500, 10000).eigenvalues[c.index]
        # exact stepping and a matrix pencil on >= 14 periods: measured 1e-11..1e-8 in sigma, 1e-12 in omega
        assert c.sigma_error <= 1e-6 and c.omega_error <= 1e-9
        assert c.filter_removed <= 1e-6  # the projections removed rounding only (measured <= 2e-8)


@pytest.mark.parametrize("omega", [6.2, 60.0])
def test_reference_brake_disc_frame_with_the_band_filter(coarse_brake, omega):
    brake = coarse_brake
    point = brake.system.point(0.7, omega)
    # the 9.3 kHz mode (fastest growing in band): 10 periods of the disc-frame equations, whose
    # explicit steps are paced by the 140 kHz top of the model
    res = verify(brake, point, top=1, band_hz=(9000, 10000), filter_cutoff_hz=12000, min_cycles=20,
                 disc_frame_cycles=10)
    c = res.checks[0]
    assert res.passed() and 9000 < c.predicted.imag / (2 * math.pi) < 10000
    # DOP853 at rtol 1e-10 on 10 periods: measured 1e-9..1e-8 in sigma, 1e-10 in omega, trajectories 3e-8
    assert c.disc_sigma_error <= 1e-6 and c.disc_omega_error <= 1e-8 and c.trajectory_difference <= 1e-6
    assert c.filter_removed <= 1e-6


def test_structural_damping_is_refused_in_the_time_domain():
    """(1 + i eta) K is a frequency-domain model (non-causal in time): verify says so instead of
    integrating a system whose conjugate roots grow."""
    import dataclasses

    from squeal.stationary.model import Damping

    st = dataclasses.replace(toy_stationary(), damping=Damping(kind="structural", ratio=0.01))
    brake = couple(st, toy_disc())
    with pytest.raises(TransientError, match="structural"):
        verify(brake, brake.system.point(0.7, 6.2))

"""The axisymmetric solid disc (squeal.disc.axisymmetric) and its fit (squeal.disc.fit), against independent results.

References: the exact Kirchhoff plate (squeal.disc.AnnularPlate, Bessel functions) in the thin
limit; a 3-D solid model of the same top-hat disc in scikit-fem (20-node serendipity
hexahedra on a revolved mesh, no Fourier decomposition; squeal.disc.solid3d.
solid_3d_frequencies, shared with `squeal bench disc`, which runs this slow test); the closed-form
torsional modes of a free annulus; Richardson's rate on three nested meshes; the coupling's
own mu = 0 and conjugation properties.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize
import scipy.special as sp

from squeal import AnnularPlate
from squeal.core.coupling import couple
from squeal.disc.axisymmetric import HubSupport, TopHatDisc
from squeal.disc.solid3d import solid_3d_comparison
from squeal.disc.fit import TABLE1_FE_HZ, fit_top_hat, out_of_plane_frequencies
from squeal.core.eigen import solve_standard, spectrum
from squeal.errors import ParameterError

from bounds import assert_closed_under_conjugation
from toy import toy_stationary

E, NU, RHO = 1.2e11, 0.211, 7200.0
TWO_PI = 2 * math.pi


@pytest.fixture(scope="module")
def default_modes():
    return TopHatDisc().modes(4, 5)


# --------------------------------------------------------------------------- 1. thin limit
@pytest.fixture(scope="module")
def thin():
    # h/b = 0.0075: the 3-D correction to Kirchhoff (shear, rotary inertia ~ (h/wavelength)^2)
    # stays below 0.25 % for l <= 6, k <= 1 (at h = 2 mm it reaches 0.74 % for (1,6))
    a, b, h = 0.045, 0.133, 0.001
    solid = TopHatDisc.annulus(a, b, h, E, NU, RHO).modes(6, 4, element_size=0.001)
    plate = AnnularPlate(a, b, h, E, NU, RHO).modes(range(2), 6)
    return solid, plate


def test_thin_limit_frequencies_match_kirchhoff(thin):
    solid, plate = thin
    checked = 0
    for l in range(-6, 7):
        for k in range(2):
            s = (solid.l == l) & (solid.kind == "out_of_plane") & (solid.k == k)
            p = (plate.l == l) & (plate.k == k)
            assert s.sum() == 1 and p.sum() == 1
            # the bound; measured max 0.25 % ((1,6)), the 3-D solid below Kirchhoff
            assert solid.omega[s][0] == pytest.approx(plate.omega[p][0], rel=5e-3)
            checked += 1
    assert checked == 26


def test_thin_limit_normal_displacements_match_kirchhoff(thin):
    solid, plate = thin
    r = np.array([0.06, 0.09, 0.12, 0.133, 0.1])
    th = np.array([0.0, 0.4, 1.3, 2.0, -0.7])
    side = np.array([1, -1, 1, -1, 1])
    Sn, St = solid.surface_displacements(r, th, side)
    Pn, Pt = plate.surface_displacements(r, th, side)
    for i in range(len(solid)):
        if solid.kind[i] != "out_of_plane" or solid.k[i] > 1:
            continue
        j = np.flatnonzero((plate.l == solid.l[i]) & (plate.k == solid.k[i]))[0]
        scale = np.abs(Pn[:, j]).max()
        # same mode, normalised by the same physical mass: equal up to the O((h/b)^2) rotary
        # inertia in the solid's norm and the mesh (measured 0.22 % of the peak; tangential 0.25 %)
        np.testing.assert_allclose(np.abs(Sn[:, i]), np.abs(Pn[:, j]), atol=5e-3 * scale)
        # same phase convention e^{i l theta}: equal up to one real sign per mode
        sign = np.sign(np.real(np.vdot(Pn[:, j], Sn[:, i])))
        np.testing.assert_allclose(Sn[:, i], sign * Pn[:, j], atol=5e-3 * scale)
        # tangential surface motion: Kirchhoff's -z (1/r) d psi / d theta, to the same order,
        # away from the free outer edge (r = b), where the 3-D edge zone departs from it by ~2 %;
        # for l = 0 (Kirchhoff: none) the solver's decoupled torsion leaks at rounding level
        inner = r < 0.13
        np.testing.assert_allclose(St[inner, i], sign * Pt[inner, j], atol=5e-3 * np.abs(Pt[:, j]).max() + 1e-9 * scale)


# --------------------------------------------------------------------------- 2. 3-D solid
@pytest.mark.slow  # 10-15 s alone, up to ~70 s on a loaded 2-core machine; `squeal bench disc` runs it too
def test_three_dimensional_solid_agrees_for_l_up_to_4():
    rows = solid_3d_comparison(TopHatDisc(), families=range(5), band_hz=9000.0, element_size=0.004, sectors=16)
    assert len(rows) >= 12
    for label, kind, f_axi, f_3d in rows:
        # coarse 3-D mesh (4 mm quadratic cells, 22.5 deg sectors; stiffer, upper bounds):
        # measured +0.07 to +1.12 %, largest for (0,0) and (0,4)R; 2 % is the bound
        np.testing.assert_allclose(f_3d, f_axi, rtol=2e-2, err_msg=label)
    assert {r[1] for r in rows} == {"out_of_plane", "in_plane_radial", "in_plane_tangential"}


# --------------------------------------------------------------------------- 3. convergence
def test_mesh_convergence_rate_is_h4():
    # free plain annulus: right-angle traction-free corners only (no re-entrant corner, no
    # clamped-free corner), so the modes are smooth and quadratic elements converge as h^4
    disc = TopHatDisc.annulus(0.045, 0.133, 0.012, E, NU, RHO, support=HubSupport.free())
    m1 = disc.mesh(element_size=0.012, min_elements=1)
    meshes = [m1, m1.refined(disc), m1.refined(disc).refined(disc)]
    # (family n, index j): l = 0 after its two rigid-body modes (axial shift, rotation), (0,2), (1,3)
    for n, j in ((0, 2), (2, 0), (3, 1)):
        f = np.array([math.sqrt(mesh.operators(disc).family(n, 5, None)[0][j]) for mesh in meshes])
        d1, d2 = f[0] - f[1], f[1] - f[2]
        assert d1 > 0 and d2 > 0  # conforming elements: monotone from above
        rate = math.log2(d1 / d2)
        # Richardson rate of three nested meshes (12, 6, 3 mm): h^4 expected, measured 3.6-4.0
        # (the coarsest mesh has one element through the thickness: slightly pre-asymptotic)
        assert 3.0 <= rate <= 5.0, (n, j, rate)


# --------------------------------------------------------------------------- 4. orthonormality, pairing, kinds
def test_complex_modes_orthonormal_in_physical_mass(default_modes):
    m = default_modes
    e, xi, eta, w = m.mesh.gauss_points()
    ci, cj = np.nonzero(m.mesh.active)
    r = m.mesh.r_edges[ci[e]] + 0.5 * (xi + 1) * np.diff(m.mesh.r_edges)[ci[e]]
    z = m.mesh.z_edges[cj[e]] + 0.5 * (eta + 1) * np.diff(m.mesh.z_edges)[cj[e]]
    u0 = m.displacements(r, z, np.zeros_like(r))  # (points, modes, 3) at theta = 0
    nth = 32  # the trapezoid rule is exact for harmonics |l_k - l_m| < 32
    th = TWO_PI * np.arange(nth) / nth
    phase = np.exp(1j * (m.l[None, :, None] - m.l[None, None, :]) * th[:, None, None]).sum(axis=0) * TWO_PI / nth
    cross = np.einsum("p,pkc,pmc->km", RHO * w, u0.conj(), u0)
    gram = cross * phase
    # exact quadrature of the mesh functions: orthonormal to eigen-solver accuracy
    np.testing.assert_allclose(gram, np.eye(len(m)), atol=1e-10)


def test_plus_minus_l_are_conjugate(default_modes):
    m = default_modes
    r = np.array([0.085, 0.11, 0.13, 0.06, 0.083])
    z = np.array([0.006, -0.006, 0.0, 0.04, 0.02])
    th = np.array([0.3, 1.1, -2.0, 0.7, 3.0])
    u = m.displacements(r, z, th)
    labels = list(zip(m.kind, m.k, m.l))
    for i, (t, k, l) in enumerate(labels):
        if l > 0:
            j = labels.index((t, k, -l))
            assert m.omega[i] == m.omega[j]
            np.testing.assert_allclose(u[:, j], u[:, i].conj(), rtol=0, atol=1e-14 * np.abs(u[:, i]).max())
    assert len(set(labels)) == len(labels)  # (kind, k, l) unique: the coupling pairs by it


def test_in_plane_kinds_torsion_matches_closed_form():
    a, b = 0.045, 0.133
    disc = TopHatDisc.annulus(a, b, 0.012, E, NU, RHO, support=HubSupport.free())
    m = disc.modes(2, 8, element_size=0.004)
    tors = (m.l == 0) & (m.kind == "in_plane_tangential") & (m.frequency_hz > 1.0)
    radial = (m.l == 0) & (m.kind == "in_plane_radial")
    assert tors.any() and radial.any()
    # free annulus in torsion, u_theta = V(r): V' - V/r = -k J_2(kr) vanishes at a and b
    cs = math.sqrt(E / (2 * (1 + NU)) / RHO)
    det = lambda k: sp.jv(2, k * a) * sp.yv(2, k * b) - sp.jv(2, k * b) * sp.yv(2, k * a)  # noqa: E731
    ks = np.linspace(1.0, 200.0, 4000)
    v = det(ks)
    root = scipy.optimize.brentq(det, *ks[np.flatnonzero(np.sign(v[:-1]) != np.sign(v[1:]))[0]:][:2])
    f_exact = root * cs / TWO_PI
    # smooth radial shape on 4 mm quadratic elements: 1e-6 is far above its h^4 error (~1e-9)
    assert m.frequency_hz[tors][0] == pytest.approx(f_exact, rel=1e-6)
    # pure torsion decouples exactly from U and W; the radial l = 0 mode is dominated by u_r
    ops = m.mesh.operators(disc)
    shares_t = ops.energy_shares(m.amplitudes[tors][:1])[0]
    assert shares_t[1] > 1 - 1e-12
    assert ops.energy_shares(m.amplitudes[radial][:1])[0][0] > 0.9
    # the default top hat has l = 0 torsional and radial in-plane modes too
    d = TopHatDisc().modes(0, 6, element_size=0.004)
    assert {"in_plane_tangential", "in_plane_radial", "out_of_plane"} <= set(d.kind)


def test_hub_springs_span_free_to_clamped():
    clamped = TopHatDisc(support=HubSupport.clamped())
    stiff = TopHatDisc(support=HubSupport(1e16, 1e16, 1e16))
    soft = TopHatDisc(support=HubSupport(1e8, 1e8, 1e8))
    f = [d.modes(2, 3, element_size=0.004).omega for d in (clamped, stiff, soft)]
    # springs 1e5 times stiffer than E per metre: the clamp to ~1e-5 (tolerance 1e-4)
    np.testing.assert_allclose(f[1], f[0], rtol=1e-4)
    # softer hub, lower frequencies (Rayleigh: less stiffness, same mass)
    assert np.all(f[2] < f[0])


# --------------------------------------------------------------------------- 5. coupling
def test_coupling_accepts_axisymmetric_modes(default_modes):
    st = toy_stationary()
    disc = default_modes.select(default_modes.frequency_hz < 8000.0)
    brake = couple(st, disc, damping=np.zeros((st.n, st.n)))
    for omega in (0.0, 6.2, -30.0):
        s = spectrum(brake.system.at(brake.system.point(0.0, omega)), solve_standard)
        # undamped and frictionless: purely imaginary spectrum (the bound 1e-9 |lambda|)
        assert np.all(s.sigma <= 1e-9 * np.abs(s.eigenvalues))
    c = couple(st, disc, damping=1e-5 * st.stiffness_matrix().toarray(), real=False)
    # complex form: closed under conjugation to QZ accuracy, eta kappa of each eigenvalue (a
    # fixed 1e-9 relative was reached at 5.7e-10)
    assert_closed_under_conjugation(c.system.at(c.system.point(0.7, 6.2)))


# --------------------------------------------------------------------------- 6. bad input
@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"ring_thickness": -0.01}, "ring_thickness"),
        ({"hat_radius": 0.13}, "hat_radius"),
        ({"hat_radius": 0.07}, "hat_radius"),
        ({"ring_inner_radius": 0.14}, "ring_inner_radius"),
        ({"bolt_circle_radius": 0.09}, "bolt_circle_radius"),
        ({"flange_thickness": 0.05}, "flange_thickness"),
        ({"poissons_ratio": 0.5}, "poissons_ratio"),
        ({"support": "axial"}, "support"),
        ({"hat_wall_thickness": float("nan")}, "hat_wall_thickness"),
    ],
)
def test_bad_input_names_the_parameter(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        TopHatDisc(**kwargs)


def test_bad_support_names_the_component():
    with pytest.raises(ParameterError, match="axial"):
        HubSupport(axial=-1.0)
    with pytest.raises(ParameterError, match="tangential"):
        HubSupport(tangential=float("nan"))


def test_bad_evaluation_points():
    m = TopHatDisc().modes(1, 2, element_size=0.004)
    with pytest.raises(ParameterError, match="friction ring"):
        m.surface_displacements([0.05], [0.0], [1])
    with pytest.raises(ParameterError, match="side"):
        m.surface_displacements([0.1], [0.0], [0])


# --------------------------------------------------------------------------- fit
def test_fit_reduces_rms_and_reports_consistent_residuals():
    target = {l: TABLE1_FE_HZ[l] for l in (0, 1, 2, 5, 9)}
    fit = fit_top_hat(target, parameters=("youngs_modulus", "hat_wall_thickness"), element_size=0.006, max_nfev=4)
    assert fit.rms < fit.initial_rms
    direct = out_of_plane_frequencies(fit.disc, fit.families, 0.006)
    # the same model evaluation at the fitted parameters: equal to rounding
    np.testing.assert_allclose(fit.model_hz, direct, rtol=1e-9)
    np.testing.assert_allclose(fit.residuals, direct / fit.target_hz - 1.0, atol=1e-9)
    assert fit.rms == pytest.approx(math.sqrt(np.mean(fit.residuals**2)))
    assert np.all(np.isfinite(fit.standard_errors)) and np.all(fit.standard_errors > 0)
    assert fit.table().count("\n(0,") == len(target)


def test_fit_refuses_unknown_parameter():
    with pytest.raises(ParameterError, match="hat_height"):
        fit_top_hat(parameters=("hat_heigth",))


def test_table1_disc_reproduces_table1_under_1_percent_rms():
    from squeal.disc.fit import table1_disc

    f = out_of_plane_frequencies(table1_disc(), range(10), 0.003)
    target = np.array([TABLE1_FE_HZ[l] for l in range(10)])
    err = f / target - 1.0
    # the target (the paper's Table I, FE columns): measured 0.95 % RMS, worst (0,9) +1.8 %
    assert math.sqrt(np.mean(err**2)) < 1e-2
    assert np.max(np.abs(err)) < 2.5e-2

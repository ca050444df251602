"""Independent verification of the annular-plate disc model (squeal.disc.plate).

The reference is a radial Rayleigh-Ritz solve written here from the energy functional alone;
it shares no code with squeal (squeal.disc.radial_fe and the private helpers of plate.py are
deliberately not imported). For ``w = W(r) cos(n theta)`` the energies per unit angle factor are

    U = D/2 int [ (W'' + W'/r - n^2 W/r^2)^2
                  - 2(1-nu) ( W''(W'/r - n^2 W/r^2) - n^2 (W'/r - W/r^2)^2 ) ] r dr
        + k_w a W(a)^2/2 + k_phi a W'(a)^2/2
    T = rho h omega^2/2 int W^2 r dr

Ritz basis: orthonormal Legendre polynomials P_j(x), x in [-1, 1] mapped onto [a, b];
multiplied by (1 + x)^2 (i.e. by (r - a)^2 up to a constant) for the clamped edge, the full
basis plus the spring energy for an elastic or free edge. The radial modes are entire
functions of r, so the Ritz values converge exponentially with degree; the test
``test_ritz_reference_converged`` checks that before anything else relies on it.

The generalised eigenproblem K c = omega^2 M c is solved in shift-inverted form,
``M c = mu (K + s M) c`` with ``omega^2 = 1/mu - s``: a direct ``eigh(K, M)`` carries an
absolute round-off error of order eps * (largest Ritz eigenvalue) ~ 10 rad^2/s^2 in every
omega^2, which spoils the low (and the near-rigid) modes; the inverted form is accurate to
~1e-12 relative for all modes used here.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
import scipy.linalg
from numpy.polynomial import legendre as npleg

from squeal import AnnularPlate, InnerEdge

# The paper's disc (section 6).
A, B, H, E, NU, RHO = 0.045, 0.133, 0.012, 1.2e11, 0.211, 7200.0
D_FLEX = E * H**3 / (12.0 * (1.0 - NU**2))
MASS = RHO * H

CLAMPED = (math.inf, math.inf)
FREE = (0.0, 0.0)
ELASTIC_A = (1e8, 1e5)  # N/m^2, N/rad: soft: the lowest modes drop from ~950 Hz to 220-330 Hz
ELASTIC_B = (1e10, 1e7)  # stiffer: frequencies 5-30 % below clamped
EDGES = {"clamped": CLAMPED, "elastic_1e8_1e5": ELASTIC_A, "elastic_1e10_1e7": ELASTIC_B}

RITZ_DEGREE = 40
RITZ_DEGREE_CHECK = 30
SHIFT = 1.0e4  # rad^2/s^2 (about 16 Hz): shift of the inverted eigenproblem


def plate(edge) -> AnnularPlate:
    return AnnularPlate(A, B, H, E, NU, RHO, edge=InnerEdge(*edge))


# --------------------------------------------------------------------------- Ritz reference
def _legendre_derivatives(x: np.ndarray, degree: int) -> np.ndarray:
    """Orthonormal Legendre sqrt(j+1/2) P_j(x) and their first two x-derivatives: (3, degree+1, len x)."""
    out = np.zeros((3, degree + 1, x.size))
    for j in range(degree + 1):
        c = np.zeros(j + 1)
        c[j] = math.sqrt(j + 0.5)
        for d in range(3):
            out[d, j] = npleg.legval(x, npleg.legder(c, d)) if d <= j else 0.0
    return out


def _ritz_basis(x: np.ndarray, degree: int, clamped: bool) -> np.ndarray:
    """Basis functions and r-derivatives 0..2 at mapped points x: shape (3, n_basis, len x)."""
    p = _legendre_derivatives(x, degree)
    if clamped:
        s0, s1, s2 = (1 + x) ** 2, 2 * (1 + x), 2.0
        p = np.array([s0 * p[0], s1 * p[0] + s0 * p[1], s2 * p[0] + 2 * s1 * p[1] + s0 * p[2]])
    jac = 0.5 * (B - A)  # dr/dx
    return p / jac ** np.arange(3)[:, None, None]


@functools.cache
def _ritz_tables(degree: int, clamped: bool):
    """Quadrature radii, weights r dr and basis tables (independent of n and of the springs)."""
    x, wx = npleg.leggauss(degree + 40)
    r = A + 0.5 * (B - A) * (x + 1)
    w = wx * 0.5 * (B - A) * r
    return r, w, _ritz_basis(x, degree, clamped), _ritz_basis(np.array([-1.0]), degree, False)[:, :, 0]


@functools.cache
def ritz_omega2(n: int, kw: float, kphi: float, degree: int = RITZ_DEGREE) -> np.ndarray:
    """Ascending Ritz eigenvalues omega^2 (rad^2/s^2) of order n (all of them)."""
    clamped = math.isinf(kw) and math.isinf(kphi)
    if not clamped and (math.isinf(kw) or math.isinf(kphi)):
        raise NotImplementedError("mixed rigid/elastic edge not needed here")
    r, w, (W0, W1, W2), edge_values = _ritz_tables(degree, clamped)
    kap_r = W2
    kap_t = W1 / r - n**2 * W0 / r**2
    twist = W1 / r - W0 / r**2
    K = D_FLEX * (
        ((kap_r + kap_t) * w) @ (kap_r + kap_t).T
        - (1 - NU) * ((kap_r * w) @ kap_t.T + (kap_t * w) @ kap_r.T)
        + 2 * (1 - NU) * n**2 * (twist * w) @ twist.T
    )
    M = MASS * (W0 * w) @ W0.T
    if not clamped:
        e0, e1, _ = edge_values  # basis value and slope at r = a
        K = K + kw * A * np.outer(e0, e0) + kphi * A * np.outer(e1, e1)
    mu = scipy.linalg.eigh(M, K + SHIFT * M, eigvals_only=True)[::-1]
    return 1.0 / mu - SHIFT


def ritz_hz(n: int, edge, count: int) -> np.ndarray:
    """Lowest *count* Ritz frequencies (Hz) of order n; rigid-body values come out as ~1e-5 Hz."""
    return np.sqrt(np.clip(ritz_omega2(n, *edge)[:count], 0.0, None)) / (2 * math.pi)


# --------------------------------------------------------------------------- cached library calls
@functools.cache
def library_modes(edge, kmax: int, lmax: int):
    return plate(edge).modes(nodal_circles=range(kmax + 1), max_nodal_diameters=lmax)


def family(modes, l: int) -> np.ndarray:
    """Frequencies (Hz) of the modes with signed nodal-diameter number l, in the order of k."""
    sel = modes.l == l
    order = np.argsort(modes.k[sel])
    assert np.array_equal(modes.k[sel][order], np.arange(sel.sum())), f"k of l={l} not 0..K"
    return modes.frequency_hz[sel][order]


# --------------------------------------------------------------------------- 0. the reference itself
@pytest.mark.parametrize("edge", [CLAMPED, ELASTIC_A, ELASTIC_B, FREE], ids=["clamped", "A", "B", "free"])
def test_ritz_reference_converged(edge):
    # Degree 30 and 40 agree to <= 5e-10 (clamped) and <= 5e-12 (elastic) for the first 7 modes
    # of every order 0..20 (the range every other test uses). 1e-8 leaves margin for BLAS
    # differences yet is 1e5 times tighter than the 0.1 % acceptance tolerance below.
    for n in range(21):
        hi = ritz_omega2(n, *edge, RITZ_DEGREE)[:7]
        lo = ritz_omega2(n, *edge, RITZ_DEGREE_CHECK)[:7]
        elastic = hi > 1.0  # rigid-body values (~1e-9 rad^2/s^2) are compared below
        assert np.allclose(lo[elastic], hi[elastic], rtol=1e-8, atol=0)
    if edge == FREE:
        # three rigid-body modes: translation (n = 0) and tilt (n = 1), exactly at 0
        for n in (0, 1):
            assert abs(ritz_omega2(n, *edge)[0]) < 1e-6  # rad^2/s^2, i.e. < 2e-4 Hz
            assert ritz_omega2(n, *edge)[1] > 1e7
        assert ritz_omega2(2, *edge)[0] > 1e7


def rayleigh_rigid_omega2(n: int, kw: float, kphi: float) -> float:
    """Rayleigh quotient of the rigid shape (W = 1 for n = 0, W = r for n = 1) on soft springs."""
    if n == 0:
        return kw * A / (MASS * (B**2 - A**2) / 2)
    return (kw * A * A**2 + kphi * A) / (MASS * (B**4 - A**4) / 4)


@pytest.mark.parametrize("n,kw,kphi", [(0, 1e-2, 0.0), (0, 1e-2, 1e-2), (1, 0.0, 1e-2), (1, 1e-2, 1e-2)])
def test_ritz_soft_springs_against_rayleigh(n, kw, kphi):
    # Closed form for the reference itself: on vanishing springs the lowest mode of n = 0, 1
    # tends to the rigid shape, so omega^2 -> Rayleigh quotient of that shape, with a relative
    # correction O(spring / plate stiffness) ~ 1e-12. What is left is Ritz round-off,
    # ~1e-9 rad^2/s^2 absolute on omega^2 ~ 1e-4..1e-1: hence rel 1e-4.
    assert ritz_omega2(n, kw, kphi)[0] == pytest.approx(rayleigh_rigid_omega2(n, kw, kphi), rel=1e-4)


# --------------------------------------------------------------------------- 1. frequencies
@pytest.mark.parametrize("name", list(EDGES))
def test_frequencies_match_ritz(name):
    edge = EDGES[name]
    modes = library_modes(edge, 2, 12)
    assert len(modes) == 3 * 25
    worst = 0.0
    for l in range(-12, 13):
        lib = family(modes, l)
        ref = ritz_hz(abs(l), edge, 3)
        rel = np.abs(lib / ref - 1)
        worst = max(worst, rel.max())
        # Acceptance 0.1 %: the brief's requirement (a physics-level check: a wrong sign or
        # factor in any boundary term moves some frequency by more than that).
        assert np.all(rel < 1e-3), (l, lib, ref)
    # Precision: both sides are exact to ~1e-12 here (Bessel roots to 1e-14 in beta; Ritz
    # converged to <= 5e-10); measured worst 3.5e-13. 1e-8 would catch e.g. a nu-dependent
    # term dropped from an edge condition of a weakly affected family.
    assert worst < 1e-8, worst


# --------------------------------------------------------------------------- 2. orthonormality
def _orthonormality_matrices(modes, edge, nr=64, ntheta=24):
    """Mass and stiffness matrices of the library modes by quadrature of our own.

    r: Gauss-Legendre with *nr* points (the integrands are smooth Bessel combinations with
    beta (b - a) < 10 here, so 64 points are exact to round-off). theta: the trapezoid rule with
    *ntheta* points, exact for e^{i m theta} with |m| < ntheta (here |m| <= 2 * 5 = 10).
    """
    kw, kphi = edge
    x, wx = npleg.leggauss(nr)
    r1 = A + 0.5 * (B - A) * (x + 1)
    wr = wx * 0.5 * (B - A)
    th1 = 2 * math.pi * np.arange(ntheta) / ntheta
    wth = 2 * math.pi / ntheta
    rr, tt = np.meshgrid(r1, th1, indexing="ij")
    wgt = (wr[:, None] * rr * wth).ravel()  # r dr dtheta
    psi = modes.shape(rr.ravel(), tt.ravel())  # (modes, points)
    mass = MASS * (psi.conj() * wgt) @ psi.T

    # Full-plate complex strain-energy bilinear form from the radial derivatives:
    #   a(u, v) = D int int [ conj(lap u) lap v - (1 - nu)( conj(u_rr) t(v) + conj(t(u)) v_rr )
    #                          + 2 (1 - nu) conj(x(u)) x(v) ] r dr dtheta
    #   t = u_r / r + u_thth / r^2,  x = d/dr (u_th / r) = u_rth / r - u_th / r^2
    # plus int [ k_w conj(u) v + k_phi conj(u_r) v_r ] a dtheta at r = a.
    l = modes.l.astype(float)[:, None]
    scale = 1.0 / math.sqrt(MASS * B**2)
    e = np.exp(1j * np.outer(modes.l, tt.ravel())) * scale
    R0, R1, R2 = (np.repeat(modes.radial(r1, d), ntheta, axis=1) for d in range(3))  # r-major = ravel order
    r = rr.ravel()
    u_rr = R2 * e
    t = (R1 / r - l**2 * R0 / r**2) * e
    lap = u_rr + t
    xx = (1j * l * R1 / r - 1j * l * R0 / r**2) * e
    stiff = D_FLEX * (
        (lap.conj() * wgt) @ lap.T
        - (1 - NU) * ((u_rr.conj() * wgt) @ t.T + (t.conj() * wgt) @ u_rr.T)
        + 2 * (1 - NU) * (xx.conj() * wgt) @ xx.T
    )
    ea = np.exp(1j * np.outer(modes.l, th1)) * scale  # (modes, ntheta) at r = a
    Ra0, Ra1 = modes.radial(np.array([A]), 0)[:, :1], modes.radial(np.array([A]), 1)[:, :1]
    for k, Ra in ((kw, Ra0), (kphi, Ra1)):
        if k > 0 and math.isfinite(k):
            ua = Ra * ea
            stiff = stiff + k * A * wth * ua.conj() @ ua.T
    return mass, stiff


@pytest.mark.parametrize("name", ["clamped", "elastic_1e8_1e5", "free"])
def test_orthonormality(name):
    edge = {**EDGES, "free": FREE}[name]
    modes = library_modes(edge, 2, 5)  # l = -5..5, k = 0..2: 33 modes, negative l included
    assert np.any(modes.l < 0) and len(set(modes.k)) == 3
    mass, stiff = _orthonormality_matrices(modes, edge)
    # Mass: the library normalises with 160-point quadrature, ours is 64-point; both exact to
    # ~1e-15, so 1e-8 (the brief's tolerance) only hides nothing but round-off. Measured ~1e-14.
    err_m = np.abs(mass - np.eye(len(modes))).max()
    assert err_m < 1e-8, err_m
    # Stiffness = diag(omega^2), 1e-6 relative to omega_k omega_m (rigid modes floored at the
    # lowest elastic omega): the brief's tolerance. Measured ~2e-14; the margin covers the
    # cancellation among the J/Y/I/K terms in R'' of higher modes. A mode with a wrong edge
    # condition is not stationary for this energy and shows up at far above 1e-6.
    om = modes.omega
    floor = om[~modes.rigid].min()
    om_f = np.maximum(om, floor)
    err_k = np.abs((stiff - np.diag(om**2)) / np.outer(om_f, om_f)).max()
    assert err_k < 1e-6, err_k
    if name == "clamped":
        # clamped edge: R(a) = R'(a) = 0 relative to max |R| (measured 6e-15 and 4e-14)
        size = np.abs(modes.radial(np.linspace(A, B, 50))).max(axis=1)
        assert np.all(np.abs(modes.radial([A], 0)[:, 0]) < 1e-10 * size)
        assert np.all(np.abs(modes.radial([A], 1)[:, 0]) * (B - A) < 1e-9 * size)


def test_shape_is_radial_times_exponential():
    # psi = R e^{i l theta} / sqrt(rho h b^2): pure bookkeeping, exact up to round-off.
    modes = library_modes(ELASTIC_A, 2, 5)
    r = np.linspace(A, B, 7)
    th = np.linspace(-1.0, 5.0, 7)
    expect = modes.radial(r) * np.exp(1j * np.outer(modes.l, th)) / math.sqrt(MASS * B**2)
    assert np.allclose(modes.shape(r, th), expect, rtol=1e-13, atol=0)
    # documented sign convention: R(b) > 0
    assert np.all(modes.radial([B])[:, 0] > 0)


# --------------------------------------------------------------------------- 3. limits
def test_very_stiff_springs_give_clamped_plate():
    stiff = library_modes((1e16, 1e13), 2, 12)
    # Physically the 1e16/1e13 edge lies within 1e-6 of the clamped one (our Ritz with these
    # springs: worst 5.5e-7 for k <= 2, l <= 12); 0.1 % is the brief's acceptance.
    for l in range(13):
        ref = ritz_hz(l, CLAMPED, 3)
        assert np.all(np.abs(family(stiff, l) / ref - 1) < 1e-3), (l, family(stiff, l), ref)


def test_free_edge_has_exact_rigid_modes_and_free_plate_frequencies():
    modes = library_modes(FREE, 2, 12)
    rigid = {(int(k), int(l)) for k, l in zip(modes.k[modes.rigid], modes.l[modes.rigid])}
    assert rigid == {(0, 0), (0, -1), (0, 1)}
    assert np.all(modes.omega[modes.rigid] == 0.0)
    # rigid shapes: W = const (translation) and W = r (tilt)
    r = np.linspace(A, B, 9)
    sel = modes.rigid
    R0, R1, R2 = (modes.radial(r, d)[sel] for d in range(3))
    ls = modes.l[sel]
    assert np.allclose(R2, 0.0, atol=1e-12)
    assert np.allclose(R1[ls == 0], 0.0, atol=1e-12)
    assert np.allclose(R0[ls != 0] / r, R1[ls != 0], rtol=1e-12)
    # elastic modes: the free annulus of our Ritz; tolerance as in test_frequencies_match_ritz
    for l in range(-12, 13):
        lib = family(modes, l)
        ref = ritz_hz(abs(l), FREE, 3)
        el = lib > 0
        assert el.sum() == (2 if abs(l) <= 1 else 3)
        assert np.all(np.abs(lib[el] / ref[el] - 1) < 1e-3), (l, lib, ref)
        assert np.all(np.abs(lib[el] / ref[el] - 1) < 1e-8), (l, lib, ref)
        assert np.all(ref[~el] < 1e-3)  # Ritz rigid modes: round-off ~1e-5 Hz


# Springs small enough that the edge is nearly free (Ritz: the elastic modes move by <= 1.2e-4
# from the free annulus for springs <= 1e2, by 1.2e-3 at 1e3). The near-rigid modes (k = 0 of
# l = 0 and/or +-1) sit at <= 4.14 Hz, e.g. 1.3e-3 Hz (translation) and 1.3e-2 Hz (tilt) for
# 1e-3 N/m^2 and 1e-3 N/rad.
SOFT = [(1e-3, 1e-3), (1.0, 1.0), (1e2, 1e2), (1e-3, 0.0), (0.0, 1e-3)]


@pytest.mark.parametrize("edge", SOFT, ids=[f"kw{kw:g}-kphi{kp:g}" for kw, kp in SOFT])
def test_vanishing_springs_give_free_plate(edge):
    kw, kphi = edge
    modes = library_modes(edge, 2, 4)
    assert not modes.rigid.any() or kw == 0.0  # only k_w = 0 leaves an exact rigid translation
    for l in range(-4, 5):
        n = abs(l)
        lib = family(modes, l)
        w2_lib = (2 * math.pi * lib) ** 2
        w2_same = ritz_omega2(n, kw, kphi)[:3]
        # a spring-borne near-rigid mode: below 160 Hz, where the free annulus has nothing
        # (its first elastic modes of n = 0, 1 are at 1105 Hz and 2362 Hz)
        soft_mode = n <= 1 and w2_same[0] < 1e6
        if soft_mode:
            # near 0 Hz (<= 4.14 Hz for springs <= 1e2) and equal to the same-spring Ritz;
            # the Ritz round-off is ~1e-9 rad^2/s^2, so rel 1e-3 + atol 1e-6 rad^2/s^2.
            assert lib[0] < 5.0, (l, lib[0])
            assert abs(w2_lib[0] - w2_same[0]) <= 1e-3 * w2_same[0] + 1e-6, (l, lib[0], w2_same[0])
            # the rigid shape is a trial function, so its Rayleigh quotient bounds omega^2 from
            # above, and it is close: the second-order correction is <= 1.3e-4 for springs
            # <= 1e2 (Ritz), so 1e-3 below.
            rq = rayleigh_rigid_omega2(n, kw, kphi)
            assert (1 - 1e-3) * rq - 1e-6 <= w2_lib[0] <= (1 + 1e-9) * rq + 1e-6, (l, w2_lib[0], rq)
        start = 1 if (soft_mode or (n == 0 and kw == 0.0)) else 0
        # elastic modes approach the free annulus (0.1 %: the brief's acceptance; actual
        # distance <= 1.2e-4 for springs <= 1e2) ...
        free = ritz_hz(n, FREE, 3)[start:]
        assert np.all(np.abs(lib[start:] / free - 1) < 1e-3), (l, lib, free)
        # ... and match the same-spring Ritz to the precision of test_frequencies_match_ritz
        same = np.sqrt(w2_same[start:]) / (2 * math.pi)
        assert np.all(np.abs(lib[start:] / same - 1) < 1e-8), (l, lib, same)


# Soft edges whose lowest modes lie at ~1-100 Hz (no longer close to the free annulus).
SOFTISH = [(1e3, 1e3), (1e5, 1e5), (1e6, 1e6), (1e6, 0.0), (1e4, 1e5)]


@pytest.mark.parametrize("edge", SOFTISH, ids=[f"kw{kw:g}-kphi{kp:g}" for kw, kp in SOFTISH])
def test_soft_springs_match_ritz(edge):
    modes = library_modes(edge, 2, 4)
    for l in range(-4, 5):
        lib = family(modes, l)
        ref = ritz_hz(abs(l), edge, 3)
        # 0.1 % acceptance; both sides exact to ~1e-12 (see test_frequencies_match_ritz)
        assert np.all(np.abs(lib / ref - 1) < 1e-3), (l, lib, ref)


# --------------------------------------------------------------------------- 4. mode count
@pytest.mark.parametrize("name", ["clamped", "elastic_1e8_1e5"])
def test_mode_count_below_frequency(name):
    edge = EDGES[name]
    modes = library_modes(edge, 5, 20)  # k = 0..5: the k = 5 mode of every l is above 60 kHz
    for f_max in (20e3, 60e3):
        total_lib = total_ritz = 0
        for n in range(21):
            ref = ritz_hz(n, edge, 12)
            # a Ritz value within 1e-6 of the threshold would make the count ambiguous
            assert np.all(np.abs(ref / f_max - 1) > 1e-6)
            fam = modes.frequency_hz[np.abs(modes.l) == n]
            # the library list must reach past f_max, or its count is truncated, not tested
            assert fam.max() > f_max
            mult = 1 if n == 0 else 2
            n_lib = int(np.sum(fam < f_max))
            n_ritz = mult * int(np.sum(ref < f_max))
            # exact integer equality; the Ritz count is a lower bound of the true count
            # (upper-bound eigenvalues) and is converged, so it is the true count
            assert n_lib == n_ritz, (n, f_max, n_lib, n_ritz)
            total_lib += n_lib
            total_ritz += n_ritz
        assert total_lib == total_ritz


# --------------------------------------------------------------------------- 5. robustness
@pytest.mark.parametrize("name", list(EDGES))
def test_robust_up_to_l20_k3(name):
    edge = EDGES[name]
    modes = library_modes(edge, 3, 20)
    assert len(modes) == 4 * 41
    labels = list(zip(modes.k.tolist(), modes.l.tolist()))
    assert len(set(labels)) == len(labels)  # no (k, l) twice
    assert set(labels) == {(k, l) for k in range(4) for l in range(-20, 21)}
    for n in range(21):
        fam = family(modes, n)
        if n > 0:
            assert np.array_equal(family(modes, -n), fam)  # +-l degenerate pair
        # strictly ascending in k with a clear gap (successive k of one l are >= 20 % apart
        # in this range, so a 1e-4 margin flags a root found twice, never a genuine pair)
        assert np.all(np.diff(fam) > 1e-4 * fam[1:]), (n, fam)
        ref = ritz_hz(n, edge, 4)
        # 0.1 % acceptance (brief); a missed root shifts k and fails this by > 20 %
        assert np.all(np.abs(fam / ref - 1) < 1e-3), (n, fam, ref)


# --------------------------------------------------------------------------- 6. bad input
GOOD = {
    "inner_radius": A, "outer_radius": B, "thickness": H, "youngs_modulus": E, "poissons_ratio": NU, "density": RHO
}
BAD = [
    ("inner_radius", {"inner_radius": B}),  # a = b
    ("inner_radius", {"inner_radius": 0.2}),  # a > b
    ("inner_radius", {"inner_radius": 0.0}),
    ("inner_radius", {"inner_radius": -0.01}),
    ("inner_radius", {"inner_radius": math.nan}),
    ("outer_radius", {"outer_radius": math.nan}),
    ("thickness", {"thickness": 0.0}),
    ("thickness", {"thickness": -0.012}),
    ("thickness", {"thickness": math.nan}),
    ("youngs_modulus", {"youngs_modulus": 0.0}),
    ("youngs_modulus", {"youngs_modulus": -1e9}),
    ("youngs_modulus", {"youngs_modulus": math.nan}),
    ("density", {"density": 0.0}),
    ("density", {"density": -7200.0}),
    ("density", {"density": math.nan}),
    ("poissons_ratio", {"poissons_ratio": 0.5}),
    ("poissons_ratio", {"poissons_ratio": 0.6}),
    ("poissons_ratio", {"poissons_ratio": -1.0}),
    ("poissons_ratio", {"poissons_ratio": -1.5}),
    ("poissons_ratio", {"poissons_ratio": math.nan}),
]


@pytest.mark.parametrize("name,override", BAD, ids=[f"{n}={next(iter(o.values()))}" for n, o in BAD])
def test_bad_plate_parameters(name, override):
    with pytest.raises(ValueError, match=name):
        AnnularPlate(**{**GOOD, **override})


BAD_EDGE = [
    ("translational_stiffness", (-1.0, 1e5)),
    ("translational_stiffness", (-math.inf, 1e5)),
    ("translational_stiffness", (math.nan, 1e5)),
    ("rotational_stiffness", (1e8, -1.0)),
    ("rotational_stiffness", (1e8, math.nan)),
]


@pytest.mark.parametrize("name,springs", BAD_EDGE, ids=[f"{n}={s}" for n, s in BAD_EDGE])
def test_bad_spring_stiffness(name, springs):
    with pytest.raises(ValueError, match=name):
        InnerEdge(*springs)


def test_good_parameters_accepted():
    # the negative tests above must fail for the bad value, not for the baseline
    p = AnnularPlate(**GOOD)
    assert p.edge.is_clamped
    assert InnerEdge(0.0, math.inf).rotational_stiffness == math.inf

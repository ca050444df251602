"""Hexahedral solid elements: patch test, rigid-body modes, a cantilever against Euler-Bernoulli."""

import numpy as np
import pytest
import scipy.sparse.linalg as sla

from squeal.errors import ParameterError
from squeal.stationary import solid

from bounds import definite_residual_bounds


def distorted_block(n=3, amplitude=0.12, seed=0):
    """A unit cube of n^3 hexahedra with the interior nodes moved randomly (elements stay valid)."""
    rng = np.random.default_rng(seed)
    nodes, conn = solid.box_mesh(*(np.linspace(0.0, 1.0, n + 1),) * 3)
    inner = np.all((nodes > 1e-9) & (nodes < 1 - 1e-9), axis=1)
    nodes[inner] += rng.uniform(-amplitude, amplitude, (inner.sum(), 3))
    return nodes, conn, inner


def rotated_orthotropic():
    D = solid.orthotropic(9e9, 7e9, 3e9, 0.25, 0.15, 0.2, 3e9, 1.2e9, 1.1e9)
    a, b = 0.7, -0.4
    Rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    Rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    return solid.rotate_constitutive(D, Rz @ Rx)


@pytest.mark.parametrize("kind", solid.ELEMENT_KINDS)
@pytest.mark.parametrize("material", ["isotropic", "orthotropic"])
def test_patch_test_on_a_distorted_mesh(kind, material):
    """A linear displacement prescribed on the boundary of a distorted mesh: the interior nodes
    follow it and the stress is the uniform D eps at every Gauss point (to 1e-10)."""
    nodes, conn, inner = distorted_block()
    D = solid.isotropic(2.1e11, 0.3) if material == "isotropic" else rotated_orthotropic()
    Ke, _ = solid.element_matrices(nodes[conn], D, None, kind)
    K = solid.assemble(conn, Ke, len(nodes)).tocsr()
    rng = np.random.default_rng(1)
    G = 1e-3 * rng.normal(size=(3, 3))
    exact = nodes @ G.T + 1e-3 * rng.normal(size=3)
    fixed = np.repeat(~inner, 3)
    u = np.zeros(K.shape[0])
    u[fixed] = exact[~inner].ravel()
    free = ~fixed
    u[free] = sla.spsolve(K[free][:, free].tocsc(), -K[free][:, fixed] @ u[fixed])
    assert np.abs(u.reshape(-1, 3) - exact).max() <= 1e-10 * np.abs(exact).max()
    eps = 0.5 * (G + G.T)
    eps_v = np.array([eps[0, 0], eps[1, 1], eps[2, 2], 2 * eps[1, 2], 2 * eps[0, 2], 2 * eps[0, 1]])
    sigma = D @ eps_v
    stress = solid.element_stress(nodes[conn], D, u.reshape(-1, 3)[conn].reshape(len(conn), 24), kind)
    assert np.abs(stress - sigma).max() <= 1e-10 * np.abs(sigma).max()
    # and the residual of the free nodes vanishes for the exact field itself
    assert np.abs((K @ exact.ravel())[free]).max() <= 1e-10 * np.abs(K @ exact.ravel()).max()


@pytest.mark.parametrize("kind", solid.ELEMENT_KINDS)
def test_free_mesh_has_exactly_six_rigid_body_modes(kind):
    nodes, conn, _ = distorted_block(n=2)
    Ke, Me = solid.element_matrices(nodes[conn], solid.isotropic(1.0, 0.3), 1.0, kind)
    w = np.linalg.eigvalsh(solid.assemble(conn, Ke, len(nodes)).toarray())
    assert np.all(np.abs(w[:6]) < 1e-12 * w[-1])
    assert w[6] > 1e-4 * w[-1]


def test_consistent_mass_and_volume():
    nodes, conn, _ = distorted_block()
    _, Me = solid.element_matrices(nodes[conn], solid.isotropic(1.0, 0.3), 7850.0)
    M = solid.assemble(conn, Me, len(nodes))
    for d in range(3):
        e = np.zeros(M.shape[0])
        e[d::3] = 1.0
        assert e @ M @ e == pytest.approx(7850.0, rel=1e-12)  # the block's volume is still 1
    assert np.linalg.eigvalsh(M.toarray()).min() > 0


def test_euler_bernoulli_cantilever_within_two_percent():
    """Steel cantilever, L = 1 m, 20 x 20 mm square section (L/h = 50), 50 x 2 x 2 hex8i elements
    (aspect ratio 2), root face clamped. Slender on purpose: Euler-Bernoulli neglects shear and
    rotary inertia, whose relative effect grows like (beta_n L)^2 (h/L)^2; at L/h = 50 it is below
    0.5 % for the third mode, so the 2 % tolerance tests the element, not the beam theory. The
    plain trilinear element on the same mesh locks in shear (> 10 % too stiff)."""
    E, nu, rho, L, h = 210e9, 0.3, 7850.0, 1.0, 0.02
    nodes, conn = solid.box_mesh(np.linspace(0, L, 51), np.linspace(0, h, 3), np.linspace(0, h, 3))
    beta_L = np.array([1.8751040687, 4.6940911330, 7.8547574382])
    f_eb = beta_L ** 2 / L ** 2 * np.sqrt(E * h ** 4 / 12 / (rho * h * h)) / (2 * np.pi)
    free = np.repeat(nodes[:, 0] > 1e-12, 3)
    found = {}
    for kind in solid.ELEMENT_KINDS:
        Ke, Me = solid.element_matrices(nodes[conn], solid.isotropic(E, nu), rho, kind)
        K = solid.assemble(conn, Ke, len(nodes))[free][:, free]
        M = solid.assemble(conn, Me, len(nodes))[free][:, free]
        w, X = sla.eigsh(K.tocsc(), 6, M.tocsc(), sigma=0)
        order = np.argsort(w)
        w, X = w[order], X[:, order]
        f = np.sqrt(w) / (2 * np.pi)
        # square section: pairs, equal up to the eigensolve's error, which the residuals bound
        # (an exact eigenvalue within b of each: ARPACK's converged residual, b ~ 3e-8 w, far
        # above rounding). Measured pair difference <= 0.05 (b_i + b_j), 1.5e-9 relative in f,
        # which a fixed rtol 1e-8 had been set from (ARPACK's start vector is random).
        b = definite_residual_bounds(K, M, w, X)
        assert np.all(np.abs(w[0::2] - w[1::2]) <= b[0::2] + b[1::2]), (w, b)
        found[kind] = f[0::2]
    np.testing.assert_allclose(found["hex8i"], f_eb, rtol=0.02)
    assert np.all(found["hex8"] > 1.10 * f_eb)


def test_cylindrical_rotation():
    """T^T K T at element level equals the global sparse rotation, and rigid motions written in
    cylindrical components (rotation about z: v = r; x translation: u = cos, v = -sin) give no force."""
    nodes, conn, _ = distorted_block(n=2)
    nodes = nodes * 0.05 + np.array([0.08, -0.02, 0.0])  # off the axis, theta from -14 to 33 deg
    Ke, _ = solid.element_matrices(nodes[conn], solid.isotropic(2e11, 0.3))
    theta = np.arctan2(nodes[:, 1], nodes[:, 0])
    r = np.hypot(nodes[:, 0], nodes[:, 1])
    Kc = solid.assemble(conn, solid.rotate_to_cylindrical(Ke, theta[conn]), len(nodes))
    T = solid.cylindrical_transform(theta)
    K = solid.assemble(conn, Ke, len(nodes))
    assert abs(Kc - T.T @ K @ T).max() <= 1e-12 * abs(K).max()
    rot = np.zeros((len(nodes), 3))
    rot[:, 1] = r
    tx = np.column_stack([np.cos(theta), -np.sin(theta), np.zeros_like(theta)])
    for x in (rot, tx):
        assert np.abs(Kc @ x.ravel()).max() <= 1e-10 * abs(Kc).max() * np.abs(x).max()


def test_constitutive_helpers():
    D = solid.isotropic(1e9, 0.3)
    G = 1e9 / 2.6
    np.testing.assert_allclose(solid.orthotropic(1e9, 1e9, 1e9, 0.3, 0.3, 0.3, G, G, G), D, rtol=1e-12)
    R = solid.cylindrical_axes([0.9])[0]
    np.testing.assert_allclose(solid.rotate_constitutive(D, R), D, atol=1e-6)
    Do = solid.orthotropic(9e9, 7e9, 3e9, 0.25, 0.15, 0.2, 3e9, 1.2e9, 1.1e9)
    Dg = solid.rotate_constitutive(Do, R)
    eps_g = np.random.default_rng(2).normal(size=6)
    eps_m = solid.bond_matrix(R).T @ eps_g
    assert eps_g @ Dg @ eps_g == pytest.approx(eps_m @ Do @ eps_m, rel=1e-12)
    with pytest.raises(ParameterError):
        solid.orthotropic(1e9, 1e9, 1e9, 0.9, 0.9, 0.9, 1e8, 1e8, 1e8)


def test_inverted_element_and_bad_kind_are_refused():
    nodes, conn = solid.box_mesh([0, 1], [0, 1], [0, 1])
    with pytest.raises(ParameterError, match="Jacobian"):
        solid.element_matrices(nodes[conn][:, [4, 5, 6, 7, 0, 1, 2, 3]], solid.isotropic(1, 0.3))
    with pytest.raises(ParameterError, match="hex8i"):
        solid.element_matrices(nodes[conn], solid.isotropic(1, 0.3), kind="hex20")


def test_face_nodal_areas():
    nodes, conn = solid.box_mesh(np.linspace(0, 2, 3), np.linspace(0, 1, 2), [0, 1])
    faces, _ = solid.boundary_faces(conn)
    assert len(faces) == 2 * (2 * 1) + 2 * (2 * 1) + 2 * (1 * 1)
    bottom = faces[np.all(nodes[faces][:, :, 2] == 0, axis=1)]
    A = solid.face_nodal_areas(nodes, bottom)
    assert A.sum() == pytest.approx(2.0)
    np.testing.assert_allclose(A[A > 0], [0.25, 0.5, 0.25, 0.25, 0.5, 0.25])


def test_matches_scikit_fem_trilinear_elasticity():
    """Independent check of the kernel: scikit-fem's linear elasticity form with ElementHex1 and
    2x2x2 Gauss points gives the same K on a distorted mesh."""
    skfem = pytest.importorskip("skfem")
    from skfem.models.elasticity import lame_parameters, linear_elasticity

    nodes, conn, _ = distorted_block(n=2, seed=3)
    E, nu = 2e11, 0.3
    Ke, _ = solid.element_matrices(nodes[conn], solid.isotropic(E, nu), None, "hex8")
    K = solid.assemble(conn, Ke, len(nodes))
    # skfem's local order: 000, 001, 010, 100, 011, 101, 110, 111 (x, y, z bits)
    mesh = skfem.MeshHex(nodes.T.copy(), conn[:, [0, 4, 3, 1, 7, 5, 2, 6]].T.copy())
    basis = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementHex1()), intorder=2)
    Ks = skfem.asm(linear_elasticity(*lame_parameters(E, nu)), basis)
    perm = basis.nodal_dofs.T.ravel()  # our DOF 3a + d is theirs nodal_dofs[d, a]
    Ks = Ks[perm][:, perm]
    assert abs(K - Ks).max() <= 1e-10 * abs(K).max()

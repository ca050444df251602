"""Craig-Bampton reduction, the sparse factorisation wrapper and the damping matrix.

The test structure is a steel bar (160 x 40 x 8 mm, scikit-fem linear tetrahedra, 4428 DOFs)
lying above the disc at r = 90..130 mm: a "pad" patch of 35 contact nodes in the middle of its
lower face, two pins to ground (spring "mount", r/theta/z at 4 top nodes) and a piston (spring
"piston", z at the top centre). The two 50 mm wings beyond the pins are free, so the
fixed-interface modes start low (2.7 kHz) and the reduction has something to do.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse as sps
import scipy.sparse.linalg as spla

skfem = pytest.importorskip("skfem", reason="the test structure is meshed with scikit-fem")
from skfem.models.elasticity import lame_parameters, linear_elasticity  # noqa: E402

from squeal.errors import ParameterError  # noqa: E402
from squeal.stationary import Contacts, Damping, Nodes, Spring, StationaryModel
from squeal.stationary import damping as damping_mod
from squeal.stationary import linsolve
from squeal.stationary.damping import complex_stiffness_factor, damping_matrix
from squeal.stationary.importing import cylindrical_rotation
from squeal.stationary.linsolve import factorize, pardiso_available, positive_definite
from squeal.stationary.reduction import boundary_dofs, craig_bampton

BAND_TOP = 10e3


def bar_model(nx=8, ny=40, nz=3, r=(0.09, 0.13), y=(-0.08, 0.08), z=(0.006, 0.014), k_mount=1e7, k_piston=1e6, pad=0.03):
    """Steel bar in x, y, z from scikit-fem, rotated to r, theta, z with the importer's rotation."""
    mesh = skfem.MeshHex.init_tensor(np.linspace(*r, nx + 1), np.linspace(*y, ny + 1), np.linspace(*z, nz + 1)).to_meshtet()
    basis = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementTetP1()))
    rho = 7850.0
    K = skfem.asm(linear_elasticity(*lame_parameters(2.1e11, 0.3)), basis).tocsr()

    @skfem.BilinearForm
    def mass(u, v, w):
        return rho * (u[0] * v[0] + u[1] * v[1] + u[2] * v[2])

    M = skfem.asm(mass, basis).tocsr()
    n, nn = K.shape[0], mesh.p.shape[1]
    dof_node = np.empty(n, dtype=int)
    dof_dir = np.empty(n, dtype=object)
    for d, name in enumerate("xyz"):
        dof_node[basis.nodal_dofs[d]] = np.arange(nn) + 1
        dof_dir[basis.nodal_dofs[d]] = name
    X, Y, Z = mesh.p
    nodes = Nodes(np.arange(nn) + 1, np.hypot(X, Y), np.arctan2(Y, X), Z)
    T, dirs = cylindrical_rotation(dof_node, list(dof_dir), nodes)
    K = T.T @ K @ T
    M = T.T @ M @ T
    K, M = ((K + K.T) / 2).tocsr(), ((M + M.T) / 2).tocsr()
    ix = np.rint((X - r[0]) / (r[1] - r[0]) * nx).astype(int)
    iy = np.rint((Y - y[0]) / (y[1] - y[0]) * ny).astype(int)
    iz = np.rint((Z - z[0]) / (z[1] - z[0]) * nz).astype(int)
    bottom, top = iz == 0, iz == nz
    contact = np.flatnonzero(bottom & (np.abs(Y) <= pad + 1e-9) & (ix % 2 == 0) & (iy % 2 == 0)) + 1
    lookup = {(int(a), b): i for i, (a, b) in enumerate(zip(dof_node, dirs))}
    jy = round(pad / (y[1] - y[0]) * ny)
    pins = np.flatnonzero(top & ((ix == 0) | (ix == nx)) & (np.abs(iy - ny / 2) == jy)) + 1
    mi = [lookup[(c, d)] for c in pins for d in ("r", "theta", "z")]
    centre = np.flatnonzero(top & (np.abs(ix - nx / 2) <= 1) & (np.abs(iy - ny / 2) <= 1)) + 1
    pi = [lookup[(c, "z")] for c in centre]
    springs = (
        Spring("mount", k_mount, sps.csr_matrix((np.ones(len(mi)), (mi, mi)), shape=(n, n)), description="pins to ground"),
        Spring("piston", k_piston, sps.csr_matrix((np.ones(len(pi)), (pi, pi)), shape=(n, n)), description="piston z"),
    )
    contacts = Contacts(contact, np.ones(contact.size, dtype=int), ("pad_outer",) * contact.size)
    comp = tuple("pad" if abs(yy) <= pad else "calliper" for yy in Y[dof_node - 1])
    return StationaryModel(M, K, springs, Damping(), nodes, dof_node, dirs, contacts, dof_component=comp, name="bar")


def eig_hz(model: StationaryModel, values=None) -> np.ndarray:
    K = model.stiffness_matrix(values).toarray()
    lam = scipy.linalg.eigh(K, model.mass.toarray(), eigvals_only=True)
    return np.sqrt(np.clip(lam, 0, None)) / (2 * math.pi)


@pytest.fixture(scope="module")
def bar():
    return bar_model()


@pytest.fixture(scope="module")
def full_hz(bar):
    lam = spla.eigsh(bar.stiffness_matrix(), k=14, M=bar.mass, sigma=0.0, return_eigenvectors=False)
    return np.sqrt(np.sort(lam)) / (2 * math.pi)


@pytest.fixture(scope="module")
def reduced(bar):
    # 3.5 x the band top: see test_reduced_frequencies_within_half_a_percent_below_10_khz
    return craig_bampton(bar, cutoff_hz=3.5 * BAND_TOP)


@pytest.fixture(scope="module")
def small():
    return bar_model(nx=2, ny=12, nz=1)


# ------------------------------------------------------------------------------ reduction
def test_reduced_frequencies_within_half_a_percent_below_10_khz(reduced, full_hz):
    """Below 10 kHz the reduced model's frequencies are within 0.5 % of the full sparse model.

    The cut-off is 35 kHz (3.5 x the band top), not the default 2.5 x: with 25 kHz this bar's
    7.3 kHz mode is 0.61 % high, because the pair of wing modes at 26-28 kHz of the clamped-
    interface structure is then left out; with 35 kHz the largest error is 0.21 %. Craig-Bampton
    is a Ritz method, so the reduced frequencies are upper bounds.
    """
    sel = full_hz < BAND_TOP
    assert sel.sum() >= 8
    fr = eig_hz(reduced.model)[: sel.sum()]
    err = (fr - full_hz[sel]) / full_hz[sel]
    assert np.all(err > -1e-9), "a reduced frequency lies below the full one"
    assert err.max() < 0.005, f"max error {100 * err.max():.3f} %"
    assert reduced.cutoff_hz == 35e3
    assert np.all(reduced.mode_frequencies_hz <= 35e3) and reduced.n_modes > 0


def test_default_cutoff_is_two_and_a_half_times_the_band_top(bar, full_hz):
    res = craig_bampton(bar)
    assert res.cutoff_hz == pytest.approx(25e3)
    assert res.mode_frequencies_hz.max() <= 25e3
    sel = full_hz < BAND_TOP
    err = (eig_hz(res.model)[: sel.sum()] - full_hz[sel]) / full_hz[sel]
    assert err.max() < 0.01  # 0.61 % for this bar (see above)
    assert res.seconds["total"] > 0 and res.solver in ("pardiso", "splu")


def test_changing_a_spring_in_the_reduced_model_equals_reducing_the_rebuilt_model(bar, reduced):
    new = dict(mount=5e7, piston=3e5)
    a = eig_hz(reduced.model.with_springs(**new))
    b = eig_hz(craig_bampton(bar.with_springs(**new), cutoff_hz=35e3).model)
    assert np.max(np.abs(a - b) / b) < 1e-8
    # and the stiffness values really changed the answer
    assert np.max(np.abs(a - eig_hz(reduced.model)) / a) > 1e-3


def test_boundary_holds_contact_and_spring_dofs(bar, reduced):
    b = set(reduced.boundary.tolist())
    for idx in bar.contact_dofs():
        assert set(idx.tolist()) <= b
    for s in bar.springs:
        rows = np.unique(sps.coo_matrix(s.matrix).row)
        assert rows.size and set(rows.tolist()) <= b
    assert len(b) == 3 * len(bar.contacts) + 12 + 9  # 4 pins x 3, 9 piston nodes x z
    assert np.array_equal(reduced.boundary, boundary_dofs(bar))
    assert set(reduced.interior.tolist()).isdisjoint(b) and len(b) + reduced.interior.size == bar.n


def test_reduced_model_labels_and_expansion(bar, reduced):
    r, nb, nq = reduced.model, reduced.boundary.size, reduced.n_modes
    assert r.n == nb + nq
    assert np.array_equal(r.dof_node[:nb], bar.dof_node[reduced.boundary])
    assert r.dof_direction[:nb] == tuple(bar.dof_direction[k] for k in reduced.boundary)
    assert r.dof_component[:nb] == tuple(bar.dof_component[k] for k in reduced.boundary)
    assert np.all(r.dof_node[nb:] == -1) and set(r.dof_direction[nb:]) == {"q"} and set(r.dof_component[nb:]) == {"modal"}
    # contact DOFs of the reduced model point at the same node/direction
    for full_idx, red_idx in zip(bar.contact_dofs(), r.contact_dofs()):
        assert np.array_equal(reduced.boundary[red_idx], full_idx)
    T = r.expansion
    assert T.shape == (bar.n, r.n)
    assert np.array_equal(T[reduced.boundary], np.eye(nb, r.n))
    assert r.full_dof_component == bar.dof_component
    assert r.full_mass is bar.mass and r.full_stiffness is bar.stiffness
    # the reduced matrices are T^T M T and T^T K0 T
    Mt = T.T @ (bar.mass @ T)
    Kt = T.T @ (bar.stiffness @ T)
    assert np.max(np.abs(Mt - r.mass.toarray())) < 1e-9 * np.abs(Mt).max()
    assert np.max(np.abs(Kt - r.stiffness.toarray())) < 1e-8 * np.abs(Kt).max()
    assert np.allclose(r.mass.toarray()[nb:, nb:], np.eye(nq), atol=1e-12)


def test_reduced_spring_terms_are_the_boundary_blocks(bar, reduced):
    nb = reduced.boundary.size
    for s_full, s_red in zip(bar.springs, reduced.model.springs):
        assert (s_full.name, s_full.value, s_full.unit) == (s_red.name, s_red.value, s_red.unit)
        Sr = s_red.matrix.toarray()
        assert np.array_equal(Sr[:nb, :nb], s_full.matrix[reduced.boundary][:, reduced.boundary].toarray())
        assert not Sr[nb:].any() and not Sr[:, nb:].any()


def test_all_interior_modes_reproduce_the_full_model_exactly(small):
    res = craig_bampton(small, cutoff_hz=1e9)
    assert res.n_modes == res.interior.size
    assert np.max(np.abs(eig_hz(res.model) - eig_hz(small)) / eig_hz(small)) < 1e-8


def test_n_modes_and_extra_boundary(small):
    node = int(small.dof_node[small.n // 2])
    res = craig_bampton(small, boundary=[(node, "theta"), 5], n_modes=7)
    assert res.n_modes == 7 and res.cutoff_hz is None
    assert small.dof(node, "theta") in res.boundary and 5 in res.boundary
    guyan = craig_bampton(small, n_modes=0)
    assert guyan.model.n == guyan.boundary.size


def test_solvers_agree(small):
    ref = eig_hz(craig_bampton(small, solver="splu", cutoff_hz=60e3).model)
    for solver in ["auto", lambda A: spla.splu(A), spla.factorized] + (["pardiso"] if pardiso_available() else []):
        got = eig_hz(craig_bampton(small, solver=solver, cutoff_hz=60e3).model)
        assert np.allclose(got, ref, rtol=1e-9, atol=1e-6)


def test_block_krylov_and_arpack_find_the_same_fixed_interface_modes(bar, reduced):
    block = craig_bampton(bar, cutoff_hz=35e3, eigensolver="block")
    assert block.n_modes == reduced.n_modes
    assert np.allclose(block.mode_frequencies_hz, reduced.mode_frequencies_hz, rtol=1e-9)
    assert np.allclose(eig_hz(block.model), eig_hz(reduced.model), rtol=1e-9)
    exact = craig_bampton(bar, n_modes=5)
    assert exact.n_modes == 5
    assert np.allclose(craig_bampton(bar, n_modes=5, eigensolver="block").mode_frequencies_hz, exact.mode_frequencies_hz, rtol=1e-9)


def test_reduction_refusals(small):
    with pytest.raises(ParameterError, match="did you mean 'block'"):
        craig_bampton(small, eigensolver="blok")
    with pytest.raises(ParameterError, match="cutoff_hz or n_modes"):
        craig_bampton(small, cutoff_hz=1e4, n_modes=3)
    with pytest.raises(ParameterError, match="nothing to reduce"):
        craig_bampton(small, boundary=range(small.n))
    with pytest.raises(ParameterError, match="outside"):
        craig_bampton(small, boundary=[small.n])
    with pytest.raises(ParameterError, match="not one of"):
        craig_bampton(small, solver="pardsio")
    # a node held by nothing: K_ii is singular
    n = small.n
    K = small.stiffness.tolil()
    k = int(np.setdiff1d(np.arange(n), boundary_dofs(small))[0])
    K[k, :] = 0
    K[:, k] = 0
    loose = dataclasses.replace(small, stiffness=K.tocsr())
    for solver in ["splu"] + (["pardiso"] if pardiso_available() else []):
        with pytest.raises(ParameterError, match="K_ii"):
            craig_bampton(loose, solver=solver)


# ------------------------------------------------------------------------------ linsolve
def test_factorize_back_ends_and_batches(small, monkeypatch):
    monkeypatch.setattr(linsolve, "BATCH", 4)
    A = small.stiffness_matrix().tocsc()
    B = np.random.default_rng(1).standard_normal((A.shape[0], 11))  # three batches
    solvers = [("auto", True), ("splu", False), (spla.factorized, False), (lambda A: spla.splu(A), False)]
    if pardiso_available():
        solvers += [("pardiso", True), ("pardiso", False)]
    for s, spd in solvers:
        f = factorize(A, s, spd=spd)
        for rhs in (B, B[:, 0], sps.csr_matrix(B[:, :6])):
            X = f.solve(rhs)
            R = A @ X - (rhs.toarray() if sps.issparse(rhs) else rhs)
            assert X.shape == rhs.shape and np.abs(R).max() < 1e-8 * np.abs(B).max()
        f.close()
    with pytest.raises(ParameterError, match="did you mean 'splu'"):
        factorize(A, "spl")
    monkeypatch.setitem(linsolve._PARDISO_STATE, "ok", False)  # as on a machine without pypardiso
    assert factorize(A, "auto").method == "splu"
    with pytest.raises(ParameterError, match="pip install pypardiso"):
        factorize(A, "pardiso")
    with pytest.raises(ParameterError, match="rows"):
        factorize(A, "splu").solve(np.ones(3))


def test_positive_definite(small):
    M = small.mass
    for solver in ["auto", "splu"]:
        assert positive_definite(M, solver)[0]
        bad = M.tolil()
        bad[4, 4] = -1.0
        ok, row, _ = positive_definite(bad.tocsr(), solver)
        assert not ok and row == 4
        indefinite = M - 2 * sps.diags(M.diagonal())  # negative diagonal: caught at once
        assert not positive_definite(indefinite, solver)[0]
    A = sps.csr_matrix(np.array([[1.0, 2.0], [2.0, 1.0]]))  # positive diagonal, indefinite
    assert not positive_definite(A, "splu")[0] and not positive_definite(A, "auto")[0]


# ------------------------------------------------------------------------------ damping
def _damped_eigenvalues(M, C, K):
    L = np.linalg.cholesky(M)
    Li = np.linalg.inv(L)
    Kt, Ct = Li @ K @ Li.T, Li @ C @ Li.T
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Kt, -Ct]])
    return np.linalg.eigvals(A)


@pytest.mark.parametrize("xi", [0.001, 0.02])
def test_modal_damping_gives_every_mode_the_ratio(reduced, xi):
    model = dataclasses.replace(reduced.model, damping=Damping(kind="modal", ratio=xi)).with_springs(mount=2e7)
    C = damping_matrix(model)
    assert isinstance(C, np.ndarray) and np.array_equal(C, C.T)
    lam = _damped_eigenvalues(model.mass.toarray(), C, model.stiffness_matrix().toarray())
    assert np.max(np.abs(-lam.real / np.abs(lam) - xi)) < 1e-8


def test_other_damping_kinds(small):
    M, K = small.mass, small.stiffness_matrix()
    ray = damping_matrix(dataclasses.replace(small, damping=Damping(kind="rayleigh", alpha=3.0, beta=2e-7)))
    assert abs(ray - (3.0 * M + 2e-7 * K)).max() == 0
    assert damping_matrix(dataclasses.replace(small, damping=Damping(kind="none"))).nnz == 0
    C0 = sps.identity(small.n, format="csr") * 5.0
    assert abs(damping_matrix(dataclasses.replace(small, damping=Damping(kind="matrix", matrix=C0))) - C0).max() == 0
    structural = dataclasses.replace(small, damping=Damping(kind="structural", ratio=0.01))
    assert damping_matrix(structural) is None
    assert complex_stiffness_factor(structural) == complex(1.0, 0.02)
    assert complex_stiffness_factor(small) == 1.0


def test_modal_damping_refuses_a_large_model(small, monkeypatch):
    monkeypatch.setattr(damping_mod, "MODAL_DENSE_LIMIT", 10)
    with pytest.raises(ParameterError, match="reduce it first"):
        damping_matrix(small)


def test_matrix_damping_is_reduced_with_the_basis(small):
    C0 = (0.5 * small.mass + 1e-6 * small.stiffness).tocsr()
    model = dataclasses.replace(small, damping=Damping(kind="matrix", matrix=C0))
    res = craig_bampton(model, cutoff_hz=40e3)
    T = res.model.expansion
    assert np.allclose(res.model.damping.matrix.toarray(), T.T @ (C0 @ T), rtol=1e-10, atol=1e-12 * abs(C0).max())

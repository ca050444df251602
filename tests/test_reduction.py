"""Craig-Bampton reduction, the sparse factorisation wrapper and the damping matrix.

The test structure is a steel bar (160 x 40 x 8 mm, scikit-fem linear tetrahedra, 4428 DOFs)
lying above the disc at r = 90..130 mm: a "pad" patch of 35 contact nodes in the middle of its
lower face, two pins to ground (spring "mount", r/theta/z at 4 top nodes) and a piston (spring
"piston", z at the top centre). The two 50 mm wings beyond the pins are free, so the
fixed-interface modes start low (2.7 kHz) and the reduction has something to do. Its springs
are diagonal, so the generalised boundary (the default) spans the same space as the physical one.

The generalised boundary is tested on ``two_blocks``: a pad block (hex8, with contact nodes and a
bottom "friction layer" term of rank ~700) on a calliper plate, joined and grounded by
area-averaged springs of total rank 15 (3834 DOFs; 1119 with ``coarse=True``).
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
from skfem.models.elasticity import lame_parameters, linear_elasticity

from squeal.errors import ParameterError
from squeal.stationary import (
    Contacts,
    Damping,
    Nodes,
    spring,
    StationaryModel,
    linsolve,
)
from squeal.stationary import damping as damping_mod
from squeal.stationary.damping import complex_stiffness_factor, damping_matrix
from squeal.stationary.rotation import cylindrical_rotation
from squeal.stationary.linsolve import factorize, pardiso_available, positive_definite
from squeal.stationary.reduction import CraigBamptonOptions, craig_bampton
from squeal.stationary.reduction_boundary import boundary_dofs
from squeal.stationary.spring_coordinates import generalised_coordinates, low_rank_factor

from bounds import definite_residual_bounds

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
        spring("mount", k_mount, sps.csr_matrix((np.ones(len(mi)), (mi, mi)), shape=(n, n)), description="pins to ground"),
        spring("piston", k_piston, sps.csr_matrix((np.ones(len(pi)), (pi, pi)), shape=(n, n)), description="piston z"),
    )
    contacts = Contacts(contact, np.ones(contact.size, dtype=int), ("pad_outer",) * contact.size)
    comp = tuple("pad" if abs(yy) <= pad else "calliper" for yy in Y[dof_node - 1])
    return StationaryModel(M, K, springs, Damping(), nodes, dof_node, dirs, contacts, dof_component=comp, name="bar")


def eig_hz(model: StationaryModel, values=None) -> np.ndarray:
    K = model.stiffness_matrix(values).toarray()
    lam = scipy.linalg.eigh(K, model.mass.toarray(), eigvals_only=True)
    return np.sqrt(np.clip(lam, 0, None)) / (2 * math.pi)


def _hex_block(x, y, z, n, E, nu, rho, layer_below=None):
    """A scikit-fem hex8 block: mesh, basis, K (without the layer), K of the layer (elements below z = layer_below), M."""
    mesh = skfem.MeshHex.init_tensor(*(np.linspace(a, b, k + 1) for (a, b), k in zip((x, y, z), n)))
    e = skfem.ElementVector(skfem.ElementHex1())
    basis = skfem.Basis(mesh, e)
    form = linear_elasticity(*lame_parameters(E, nu))

    @skfem.BilinearForm
    def mass(u, v, w):
        return rho * (u[0] * v[0] + u[1] * v[1] + u[2] * v[2])

    M = skfem.asm(mass, basis).tocsr()
    if layer_below is None:
        K = skfem.asm(form, basis).tocsr()
        return mesh, basis, K, sps.csr_matrix(K.shape), M
    low = mesh.p[2, mesh.t].mean(axis=0) < layer_below
    K = skfem.asm(form, skfem.Basis(mesh, e, elements=np.flatnonzero(~low))).tocsr()
    KL = skfem.asm(form, skfem.Basis(mesh, e, elements=np.flatnonzero(low))).tocsr()
    return mesh, basis, K, KL, M


def two_blocks(coarse=False, k_z=1e9, k_theta=1e7, k_r=1e7, k_mount=1e8, layer=1.0):
    """A pad block on a calliper plate, joined by area-averaged (RBE3-like) springs.

    Pad: r 90..130 mm, y -30..30 mm, z 6..16 mm, E = 20 GPa, 2500 kg/m^3, 8 x 12 x 4 hex8 (half
    in x and y with *coarse*); its bottom element layer (z < 8.5 mm) is the term
    ``layer_factor`` (a friction layer: rank ~700, a projected spring), every other node of its
    bottom face a contact node (35; 12 coarse). Calliper: steel plate r 85..135, y -50..50,
    z 18..26 mm, 10 x 20 x 2 hex8, separate nodes. Springs, each ``G G^T`` with columns
    ``sum_n w_n m(x_n) e_(n,d)`` (w: trapezoidal area weights of a face, sum 1; m a monomial of
    the face coordinates about its centroid):

    ``pad_calliper_z`` (pad top minus the calliper face under it, z: 1, rho, s: rank 3),
    ``pad_calliper_theta`` (theta: 1, rho: rank 2), ``pad_calliper_r`` (r: 1, rank 1) and
    ``mount`` (calliper top to ground, r/theta/z x 1, rho, s: rank 9). Total rank 15.
    """
    c = 2 if coarse else 1
    pad = _hex_block((0.09, 0.13), (-0.03, 0.03), (0.006, 0.016), (8 // c, 12 // c, 4), 2e10, 0.3, 2500.0, layer_below=0.0085)
    cal = _hex_block((0.085, 0.135), (-0.05, 0.05), (0.018, 0.026), (10 // c, 20 // c, 2), 2.1e11, 0.3, 7850.0)
    dof_node, dof_dir, pts = [], [], []
    off = 0
    for mesh, basis, K, _, _ in (pad, cal):
        nn = mesh.p.shape[1]
        dn = np.empty(K.shape[0], dtype=int)
        dd = np.empty(K.shape[0], dtype=object)
        for d, name in enumerate("xyz"):
            dn[basis.nodal_dofs[d]] = np.arange(nn) + 1 + off
            dd[basis.nodal_dofs[d]] = name
        dof_node.append(dn)
        dof_dir.append(dd)
        pts.append(mesh.p)
        off += nn
    K, KL, M = (sps.block_diag([blk[i] for blk in (pad, cal)]).tocsr() for i in (2, 3, 4))
    dof_node = np.concatenate(dof_node)
    X, Y, Z = np.hstack(pts)
    nodes = Nodes(np.arange(X.size) + 1, np.hypot(X, Y), np.arctan2(Y, X), Z)
    T, dirs = cylindrical_rotation(dof_node, list(np.concatenate(dof_dir)), nodes)
    K, KL, M = (((T.T @ A @ T + (T.T @ A @ T).T) / 2).tocsr() for A in (K, KL, M))
    n = K.shape[0]
    lookup = {(int(a), b): i for i, (a, b) in enumerate(zip(dof_node, dirs))}
    on_pad = np.arange(X.size) < pad[0].p.shape[1]
    R, S = np.hypot(X, Y), np.hypot(X, Y) * np.arctan2(Y, X)

    def trapezoid(v):
        u = np.unique(np.round(v, 9))
        w = np.zeros(u.size)
        w[:-1] += np.diff(u) / 2
        w[1:] += np.diff(u) / 2
        return w[np.searchsorted(u, np.round(v, 9))]

    def face(sel):
        ids = np.flatnonzero(sel)
        w = trapezoid(X[ids]) * trapezoid(Y[ids])
        return ids, w / w.sum()

    def columns(ids, w, directions, monomials, centre):
        L = 0.02
        mono = {"1": np.ones(ids.size), "rho": (R[ids] - centre[0]) / L, "s": (S[ids] - centre[1]) / L}
        out = np.zeros((n, len(directions) * len(monomials)))
        for j, (d, mname) in enumerate((d, mname) for d in directions for mname in monomials):
            out[[lookup[(int(i) + 1, d)] for i in ids], j] = w * mono[mname]
        return out

    top, wt = face(on_pad & np.isclose(Z, 0.016))
    under, wu = face(~on_pad & np.isclose(Z, 0.018) & (X >= 0.09 - 1e-9) & (X <= 0.13 + 1e-9) & (np.abs(Y) <= 0.03 + 1e-9))
    centre = (wt @ R[top], wt @ S[top])

    def pair(directions, monomials):
        return columns(top, wt, directions, monomials, centre) - columns(under, wu, directions, monomials, centre)

    ctop, wc = face(~on_pad & np.isclose(Z, 0.026))
    mount = columns(ctop, wc, ("r", "theta", "z"), ("1", "rho", "s"), (wc @ R[ctop], wc @ S[ctop]))

    def gspring(name, value, G, what):
        G = sps.csr_matrix(G)
        return spring(name, value, (G @ G.T).tocsr(), description=what)

    springs = (
        gspring("pad_calliper_z", k_z, pair(("z",), ("1", "rho", "s")), "pad top to calliper, z"),
        gspring("pad_calliper_theta", k_theta, pair(("theta",), ("1", "rho")), "pad top to calliper, theta"),
        gspring("pad_calliper_r", k_r, pair(("r",), ("1",)), "pad top to calliper, r"),
        gspring("mount", k_mount, mount, "calliper top to ground"),
        spring("layer_factor", layer, KL, unit="1", description="bottom element layer of the pad"),
    )
    step = 0.005 * c
    ix, iy = np.rint((X - 0.09) / step).astype(int), np.rint((Y + 0.03) / step).astype(int)
    contact = np.flatnonzero(on_pad & np.isclose(Z, 0.006) & (ix % 2 == 0) & (iy % 2 == 0)) + 1
    contacts = Contacts(contact, np.ones(contact.size, dtype=int), ("pad",) * contact.size)
    comp = tuple("pad" if on_pad[nd - 1] else "calliper" for nd in dof_node)
    return StationaryModel(M, K, springs, Damping(), nodes, dof_node, dirs, contacts, dof_component=comp, name="two_blocks")


def sparse_hz(model: StationaryModel, values=None, k=30) -> np.ndarray:
    lam = spla.eigsh(model.stiffness_matrix(values), k=k, M=model.mass, sigma=0.0, return_eigenvectors=False)
    return np.sqrt(np.sort(lam)) / (2 * math.pi)


@pytest.fixture(scope="module")
def bar():
    return bar_model()


@pytest.fixture(scope="module")
def full_hz(bar):
    lam = spla.eigsh(bar.stiffness_matrix(), k=14, M=bar.mass, sigma=0.0, return_eigenvectors=False)
    return np.sqrt(np.sort(lam)) / (2 * math.pi)


@pytest.fixture(scope="module")
def reduced(bar):
    # 35 kHz, 3.5 x the band top (the spring and label tests use it; the default is 2.5 x)
    return craig_bampton(bar, cutoff_hz=3.5 * BAND_TOP)


@pytest.fixture(scope="module")
def reduced_physical(bar):
    return craig_bampton(bar, cutoff_hz=3.5 * BAND_TOP, boundary_springs="physical")


@pytest.fixture(scope="module")
def small():
    return bar_model(nx=2, ny=12, nz=1)


@pytest.fixture(scope="module")
def blocks():
    return two_blocks()


@pytest.fixture(scope="module")
def blocks_coarse():
    return two_blocks(coarse=True)


@pytest.fixture(scope="module")
def blocks_hz(blocks):
    return sparse_hz(blocks)


@pytest.fixture(scope="module")
def blocks_reduced(blocks):
    # 35 kHz, 3.5 x the band top (see test_two_blocks_frequencies_within_half_a_percent_below_10_khz)
    return craig_bampton(blocks, cutoff_hz=3.5 * BAND_TOP)


# ------------------------------------------------------------------------------ reduction
def _band_errors(res, full_hz):
    sel = full_hz < BAND_TOP
    assert sel.sum() >= 8
    fr = eig_hz(res.model)[: sel.sum()]
    return (fr - full_hz[sel]) / full_hz[sel]


def test_reduced_frequencies_within_half_a_percent_below_10_khz(bar, full_hz):
    """At the default cut-off (2.5 x the 10 kHz band top) and the default 32 residual-inertia
    vectors the reduced frequencies below 10 kHz are within 0.5 % of the full sparse model
    (measured 0.010 %). Plain Craig-Bampton at the same cut-off is 0.61 % high on this bar's
    7.3 kHz mode (the pair of wing modes at 26-28 kHz of the clamped-interface structure is
    left out), so the vectors are what meets the target. Craig-Bampton with or without them is a
    Ritz method, so the reduced frequencies are upper bounds."""
    res = craig_bampton(bar)
    assert res.cutoff_hz == pytest.approx(25e3) and res.n_residual == 32
    assert res.mode_frequencies_hz.max() <= 25e3 < res.residual_frequencies_hz.min()
    err = _band_errors(res, full_hz)
    assert np.all(err > -1e-9), "a reduced frequency lies below the full one"
    assert err.max() < 0.005, f"max error {100 * err.max():.3f} %"
    plain = _band_errors(craig_bampton(bar, residual_vectors=0), full_hz)
    assert np.all(plain > -1e-9) and plain.max() > 10 * err.max()  # 0.61 % against 0.010 %


def test_higher_cutoff_is_more_accurate(reduced, full_hz):
    """35 kHz (3.5 x) with the residual vectors: 0.010 % too (plain: 0.21 %)."""
    err = _band_errors(reduced, full_hz)
    assert np.all(err > -1e-9) and err.max() < 0.005, f"max error {100 * err.max():.3f} %"
    assert reduced.cutoff_hz == 35e3
    assert np.all(reduced.mode_frequencies_hz <= 35e3) and reduced.n_modes > 0
    assert reduced.seconds["total"] > 0 and reduced.solver in ("pardiso", "splu")


def test_changing_a_spring_in_the_reduced_model_equals_reducing_the_rebuilt_model(bar, reduced):
    new = {"mount": 5e7, "piston": 3e5}
    a = eig_hz(reduced.model.with_springs(**new))
    b = eig_hz(craig_bampton(bar.with_springs(**new), cutoff_hz=35e3).model)
    assert np.max(np.abs(a - b) / b) < 1e-8
    # and the stiffness values really changed the answer
    assert np.max(np.abs(a - eig_hz(reduced.model)) / a) > 1e-3


def test_boundary_holds_contact_and_spring_dofs(bar, reduced_physical):
    """boundary_springs="physical" (the behaviour before the generalised boundary)."""
    res = reduced_physical
    b = set(res.boundary.tolist())
    for idx in bar.contact_dofs():
        assert set(idx.tolist()) <= b
    for s in bar.springs:
        rows = np.unique(sps.coo_matrix(s.matrix).row)
        assert rows.size and set(rows.tolist()) <= b
    assert len(b) == 3 * len(bar.contacts) + 12 + 9  # 4 pins x 3, 9 piston nodes x z
    assert res.n_boundary == len(b) and res.n_generalised == 0 and res.pivots.size == 0 and res.coordinate_change is None
    assert np.array_equal(res.boundary, boundary_dofs(bar))
    assert set(res.interior.tolist()).isdisjoint(b) and len(b) + res.interior.size == bar.n
    assert res.spring_treatment == {"mount": "physical", "piston": "physical"} and res.projected_springs == ()


def test_generalised_boundary_of_diagonal_springs_is_the_spring_dofs(bar, reduced):
    """The bar's springs are diagonal (unit vectors): each g coordinate is one spring DOF, the pivots are those DOFs."""
    res = reduced
    assert res.boundary_springs == "generalised"
    assert np.array_equal(res.boundary, np.sort(np.concatenate(bar.contact_dofs())))
    spring_dofs = np.unique(np.concatenate([np.unique(sps.coo_matrix(s.matrix).row) for s in bar.springs]))
    assert np.array_equal(res.pivots, spring_dofs)
    assert res.spring_ranks == {"mount": 12, "piston": 9} and res.exact_springs == ("mount", "piston")
    assert res.n_boundary == 3 * len(bar.contacts) + 21 and res.generalised_springs == ("mount",) * 12 + ("piston",) * 9
    parts = np.concatenate([res.boundary, res.pivots, res.interior])
    assert np.array_equal(np.sort(parts), np.arange(bar.n))
    # same subspace as the physical boundary: the same reduced frequencies (plain Craig-Bampton:
    # the random residual-inertia directions are drawn per boundary coordinate, whose order differs)
    gen = craig_bampton(bar, cutoff_hz=35e3, residual_vectors=0)
    phys = craig_bampton(bar, cutoff_hz=35e3, boundary_springs="physical", residual_vectors=0)
    assert np.allclose(eig_hz(gen.model), eig_hz(phys.model), rtol=1e-9)


@pytest.mark.parametrize("which", ["reduced", "reduced_physical"])
def test_reduced_model_labels_and_expansion(bar, which, request):
    res = request.getfixturevalue(which)
    r, nb, ng, nq = res.model, res.boundary.size, res.n_generalised, res.n_modes + res.n_residual
    assert r.n == nb + ng + nq == res.n_boundary + nq and res.n_residual == 32
    assert np.array_equal(r.dof_node[:nb], bar.dof_node[res.boundary])
    assert r.dof_direction[:nb] == tuple(bar.dof_direction[k] for k in res.boundary)
    assert r.dof_component[:nb] == tuple(bar.dof_component[k] for k in res.boundary)
    assert np.all(r.dof_node[nb:] == -1) and set(r.dof_direction[nb:]) == {"q"}
    assert r.dof_component[nb:] == ("interface",) * ng + ("modal",) * nq
    # contact DOFs of the reduced model point at the same node/direction
    for full_idx, red_idx in zip(bar.contact_dofs(), r.contact_dofs()):
        assert np.array_equal(res.boundary[red_idx], full_idx)
    T = r.expansion
    assert T.shape == (bar.n, r.n)
    assert np.array_equal(T[res.boundary], np.eye(nb, r.n))
    assert r.full_dof_component == bar.dof_component
    assert r.full_mass is bar.mass and r.full_stiffness is bar.K0
    # the reduced matrices are T^T M T and T^T K0 T
    Mt = T.T @ (bar.mass @ T)
    Kt = T.T @ (bar.K0 @ T)
    assert np.max(np.abs(Mt - r.mass.toarray())) < 1e-9 * np.abs(Mt).max()
    assert np.max(np.abs(Kt - r.K0.toarray())) < 1e-8 * np.abs(Kt).max()
    assert np.allclose(r.mass.toarray()[nb + ng :, nb + ng :], np.eye(nq), atol=1e-12)


def test_reduced_spring_terms_are_the_boundary_blocks(bar, reduced_physical):
    res = reduced_physical
    nb = res.boundary.size
    for s_full, s_red in zip(bar.springs, res.model.springs):
        assert (s_full.name, s_full.value, s_full.unit) == (s_red.name, s_red.value, s_red.unit)
        Sr = s_red.matrix.toarray()
        assert np.array_equal(Sr[:nb, :nb], s_full.matrix[res.boundary][:, res.boundary].toarray())
        assert not Sr[nb:].any() and not Sr[:, nb:].any()


def test_generalised_spring_terms_are_t_k_t_on_the_boundary(bar, reduced):
    nb = reduced.n_boundary
    T = reduced.model.expansion
    for s_full, s_red in zip(bar.springs, reduced.model.springs):
        assert (s_full.name, s_full.value, s_full.unit) == (s_red.name, s_red.value, s_red.unit)
        Sr = s_red.matrix.toarray()
        St = T.T @ (s_full.matrix @ T)
        assert np.max(np.abs(Sr - St)) < 1e-12 * np.abs(St).max()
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
    assert guyan.model.n == guyan.n_boundary == guyan.boundary.size + guyan.n_generalised
    assert craig_bampton(small, n_modes=0, boundary_springs="physical").model.n == boundary_dofs(small).size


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
    with pytest.raises(ParameterError, match="did you mean 'physical'"):
        craig_bampton(small, boundary_springs="physcal")
    with pytest.raises(ParameterError, match="unknown stiffness 'mont'"):
        craig_bampton(small, physical_springs=("mont",))
    with pytest.raises(ParameterError, match="only with boundary_springs='generalised'"):
        craig_bampton(small, physical_springs="mount", boundary_springs="physical")
    with pytest.raises(ParameterError, match="max_spring_rank"):
        craig_bampton(small, max_spring_rank=-1)
    # a node held by nothing: K_ii is singular
    n = small.n
    K = small.K0.tolil()
    k = int(np.setdiff1d(np.arange(n), boundary_dofs(small))[0])
    K[k, :] = 0
    K[:, k] = 0
    loose = dataclasses.replace(small, stiffness=K.tocsr(), parameters=small.springs)
    for solver in ["splu"] + (["pardiso"] if pardiso_available() else []):
        with pytest.raises(ParameterError, match="K_ii"):
            craig_bampton(loose, solver=solver)


def test_options_object_equals_the_keyword_arguments(small):
    """craig_bampton(model, options=CraigBamptonOptions(...)) is the keyword call; keywords apply over options."""
    opts = CraigBamptonOptions()
    assert opts.effective_cutoff_hz == 25e3 and opts.effective_residual_vectors == 32
    fixed = CraigBamptonOptions(n_modes=7.0, physical_springs="mount")
    assert fixed.n_modes == 7 and isinstance(fixed.n_modes, int) and fixed.physical_springs == ("mount",)
    assert fixed.effective_cutoff_hz is None and fixed.effective_residual_vectors == 0
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.n_modes = 3
    a = craig_bampton(small, boundary=[5], n_modes=7, eigensolver="arpack")
    b = craig_bampton(small, boundary=[5], options=CraigBamptonOptions(n_modes=7, eigensolver="arpack"))
    c = craig_bampton(small, boundary=[5], options=CraigBamptonOptions(n_modes=3), n_modes=7, eigensolver="arpack")
    for r in (b, c):
        for name in ("K0", "mass"):
            A, B = (sps.csr_matrix(getattr(x.model, name)) for x in (r, a))
            assert (A != B).nnz == 0, name
    with pytest.raises(ParameterError, match="interior 'woodbry' .*did you mean 'woodbury'"):
        CraigBamptonOptions(interior="woodbry")
    with pytest.raises(ParameterError, match="residual_vectors must be an integer >= 0"):
        CraigBamptonOptions(residual_vectors=1.5)
    with pytest.raises(ParameterError, match="cutoff_factor must be > 0"):
        CraigBamptonOptions(cutoff_factor=0.0)
    with pytest.raises(TypeError, match="did you mean 'n_modes'"):
        craig_bampton(small, n_mode=7)
    with pytest.raises(TypeError, match="CraigBamptonOptions"):
        craig_bampton(small, None, 25e3)


# ------------------------------------------------------------------------------ generalised boundary
def test_low_rank_factor_reconstructs_the_spring():
    rng = np.random.default_rng(3)
    n = 300
    cols = []
    for rows in (np.arange(10, 40), np.arange(100, 180), np.arange(250, 260)):  # three patches
        for _ in range(3):
            g = np.zeros(n)
            g[rows] = rng.standard_normal(rows.size)
            cols.append(g)
    G0 = np.array(cols).T
    K = sps.csr_matrix(G0 @ np.diag(rng.uniform(0.5, 2.0, 9)) @ G0.T)
    G, w = low_rank_factor(K)
    assert G.shape == (n, 9) and w.shape == (9,) and np.all(w > 0)
    assert np.allclose((G @ sps.diags(w) @ G.T).toarray(), K.toarray(), atol=1e-12 * abs(K).max())
    assert np.allclose((G.T @ G).toarray(), np.eye(9), atol=1e-12)
    # each column lies in one patch
    assert all(np.ptp(G[:, j].nonzero()[0]) < 80 for j in range(9))
    # a block above max_support: randomised range finder, the same factor
    G2, w2 = low_rank_factor(K, max_support=20, max_rank=12)
    assert np.allclose(np.sort(w2), np.sort(w), rtol=1e-10)
    assert np.allclose((G2 @ sps.diags(w2) @ G2.T).toarray(), K.toarray(), atol=1e-11 * abs(K).max())
    assert low_rank_factor(K, max_rank=8) is None and low_rank_factor(K, max_rank=9) is not None
    assert low_rank_factor(K, max_support=20, max_rank=8) is None
    with pytest.raises(ParameterError, match="max_support"):
        low_rank_factor(K, max_support=20)
    with pytest.raises(ParameterError, match="positive semi-definite"):
        low_rank_factor(-K + sps.identity(n) * 1e-3)
    G0, w0 = low_rank_factor(sps.csr_matrix((n, n)))
    assert G0.shape == (n, 0) and w0.size == 0


def test_two_blocks_boundary_is_contacts_plus_total_spring_rank(blocks, blocks_reduced):
    """(a) boundary = 3 x contacts (physical) + the total rank of the exact springs (g coordinates)."""
    res = blocks_reduced
    assert res.spring_ranks == {"pad_calliper_z": 3, "pad_calliper_theta": 2, "pad_calliper_r": 1, "mount": 9}
    assert res.exact_springs == ("pad_calliper_z", "pad_calliper_theta", "pad_calliper_r", "mount")
    assert res.projected_springs == ("layer_factor",) and res.spring_treatment["layer_factor"] == "projected"
    assert res.n_generalised == 15 and res.pivots.size == 15
    assert res.n_boundary == 3 * len(blocks.contacts) + 15 == 120
    assert np.array_equal(res.boundary, np.sort(np.concatenate(blocks.contact_dofs())))
    # the physical boundary would hold every patch DOF and the whole layer
    assert boundary_dofs(blocks).size > 2000
    # the layer touches interior DOFs: allowed for a projected spring
    assert np.intersect1d(np.unique(sps.coo_matrix(blocks.spring("layer_factor").matrix).row), res.interior).size > 100
    # exact springs act on the boundary only; the projected one is dense
    nb = res.n_boundary
    for s in res.model.springs:
        S = s.matrix.toarray()
        if s.name in res.exact_springs:
            assert not S[nb:].any() and not S[:, nb:].any()
        else:
            assert np.abs(S[nb:, nb:]).max() > 0


def test_two_blocks_changing_an_exact_spring_equals_reducing_the_rebuilt_model(blocks, blocks_reduced):
    """(b) the exact springs stay separate: new values in the reduced model = reducing the rebuilt model."""
    new = {"pad_calliper_z": 3e9, "pad_calliper_theta": 5e6, "mount": 2e7}
    a = eig_hz(blocks_reduced.model.with_springs(**new))
    b = eig_hz(craig_bampton(blocks.with_springs(**new), cutoff_hz=35e3).model)
    assert np.max(np.abs(a - b) / b) < 1e-8
    assert np.max(np.abs(a - eig_hz(blocks_reduced.model)) / a) > 1e-2


def test_two_blocks_frequencies_within_half_a_percent_below_10_khz(blocks, blocks_hz, blocks_reduced):
    """(c) below 10 kHz within 0.5 % of the full model, at the default cut-off and at 35 kHz.

    The generalised boundary holds the calliper plate only through averaged coordinates, so its
    fixed-interface modes start low (7.9 kHz) and more of the dynamics lives in them than with
    a physical boundary of every patch DOF: plain Craig-Bampton at the default 25 kHz (8 modes)
    leaves the 7.8 kHz mode 3.3 % high (35 kHz, 18 modes: 0.35 %; 60 kHz: 0.035 %). The 32
    residual-inertia vectors bring 25 kHz to 0.13 % and 35 kHz to 0.040 % (measured).
    """
    sel = blocks_hz < BAND_TOP
    assert sel.sum() >= 12
    for res in (craig_bampton(blocks), blocks_reduced):
        fr = eig_hz(res.model)[: sel.sum()]
        err = (fr - blocks_hz[sel]) / blocks_hz[sel]
        assert np.all(err > -1e-9), "a reduced frequency lies below the full one"
        assert err.max() < 0.005, f"max error {100 * err.max():.3f} % at cut-off {res.cutoff_hz:g} Hz"


def test_two_blocks_projected_spring_is_a_galerkin_projection(blocks):
    """(d) the projected term (the friction layer) is exact at its value of the reduction, not elsewhere.

    Cut-off 60 kHz, so that the truncation error (0.035 % at factor 1, 0.035 % for the model
    reduced at factor 2) does not hide the projection error. Measured, layer factor changed in
    the model reduced at factor 1 against the full model below 10 kHz: x2 0.79 %, x0.5 0.45 %
    (35 kHz cut-off: 1.32 % and 1.06 %; 100 kHz: 0.35 % and 0.27 %). This layer is a quarter of
    the pad's thickness and sets its 6.7 kHz and 7.8 kHz modes (which move to 7.6 and 8.9 kHz
    at x2). On the default reference brake the same change costs 0.09 % against the brake
    reduced again at factor 2. The bounds below are the measured values plus ~50 %: they fail
    when the projection gets worse, and the lower bound shows the error is real. With
    ``physical_springs=("layer_factor",)`` the layer is exact at every factor.
    """
    res = craig_bampton(blocks, cutoff_hz=60e3)
    errors = {}
    for factor in (1.0, 2.0, 0.5):
        ref = sparse_hz(blocks, {"layer_factor": factor})
        sel = ref < BAND_TOP
        got = eig_hz(res.model, {"layer_factor": factor})[: sel.sum()]
        errors[factor] = np.max(np.abs(got - ref[sel]) / ref[sel])
        # Galerkin: the frequencies are upper bounds
        assert np.all(got >= ref[sel] * (1 - 1e-9))
    assert errors[1.0] < 5e-4
    assert 2e-3 < errors[2.0] < 0.012
    assert 1e-3 < errors[0.5] < 0.007


def test_a_physical_spring_is_exact_at_any_value(blocks_coarse):
    """``physical_springs``: the layer's DOFs on the boundary, exact at every factor (and a bigger boundary)."""
    kw = {"cutoff_hz": 35e3, "physical_springs": ("layer_factor",)}
    res = craig_bampton(blocks_coarse, **kw)
    assert res.spring_treatment["layer_factor"] == "physical" and res.projected_springs == ()
    layer_dofs = np.unique(sps.coo_matrix(blocks_coarse.spring("layer_factor").matrix).row)
    assert np.array_equal(res.boundary, np.union1d(np.concatenate(blocks_coarse.contact_dofs()), layer_dofs))
    assert res.n_boundary == res.boundary.size + 15
    a = eig_hz(res.model, {"layer_factor": 2.0})
    b = eig_hz(craig_bampton(blocks_coarse.with_springs(layer_factor=2.0), **kw).model)
    assert np.max(np.abs(a - b) / b) < 1e-8


def test_two_blocks_reduced_stiffness_is_k0_plus_separate_terms(blocks, blocks_reduced):
    """K_red(k) = K0_red + sum k_j K_j,red for every term; K0_red = T^T K0 T without the layer."""
    r = blocks_reduced.model
    T = r.expansion
    assert r.full_stiffness is blocks.K0 and r.full_mass is blocks.mass
    K0t = T.T @ (blocks.K0 @ T)
    assert np.max(np.abs(K0t - r.K0.toarray())) < 1e-8 * np.abs(K0t).max()
    Mt = T.T @ (blocks.mass @ T)
    assert np.max(np.abs(Mt - r.mass.toarray())) < 1e-9 * np.abs(Mt).max()
    for s_full, s_red in zip(blocks.springs, r.springs):
        St = T.T @ (s_full.matrix @ T)
        assert np.max(np.abs(St - s_red.matrix.toarray())) < 1e-8 * np.abs(St).max()
    # T maps back: the physical boundary rows are [I, 0]
    nb = blocks_reduced.boundary.size
    assert np.array_equal(T[blocks_reduced.boundary], np.eye(nb, r.n))


def _eigh_with_residual_bound(K, M):
    """Eigenvalues of the definite pencil (K, M) and their residual bounds (bounds.py)."""
    lam, X = scipy.linalg.eigh(K, M)
    return lam, definite_residual_bounds(K, M, lam, X)


def test_coordinate_change_is_a_congruence(blocks_coarse):
    """(e) x = P x' is invertible: (P^T K P, P^T M P) has the eigenvalues of (K, M); G^T P = [0, I]."""
    model = blocks_coarse
    res = craig_bampton(model, n_modes=4)
    P = res.coordinate_change
    n = model.n
    assert P.shape == (n, n)
    K, M = model.stiffness_matrix(), model.mass
    lam, b = _eigh_with_residual_bound(K.toarray(), M.toarray())
    lam_p, b_p = _eigh_with_residual_bound((P.T @ K @ P).toarray(), (P.T @ M @ P).toarray())
    # Each computed eigenvalue has an exact one within its residual bound b (computed here), so
    # the two differ by at most b + b_p; x 4 for the rounding of the residual itself, which is
    # of the size of b here. Measured |lam_p - lam| <= 0.46 (b + b_p), <= 8e-11 lam (Haswell,
    # Sandybridge); a fixed 1e-9 lam (eigenvalues only) was reached at 9.7e-10 on Haswell.
    # b + b_p <= 2.6e-9 lam: a P that is not a congruence moves the eigenvalues by O(lam).
    assert np.all(np.abs(lam_p - lam) <= 4 * (b + b_p))
    # P is the identity on the kept DOFs and the pivots are the only rows with more entries
    rest = np.setdiff1d(np.arange(n), res.pivots)
    assert abs(P[rest][:, : rest.size] - sps.identity(rest.size)).max() == 0 and P[rest][:, rest.size :].nnz == 0
    # every exact spring acts on its own g coordinates only: P^T K_j P = E_g diag(w) E_g^T
    start = rest.size
    for name in res.exact_springs:
        r_j = res.spring_ranks[name]
        Kj = (P.T @ model.spring(name).matrix @ P).toarray()
        g = np.arange(start, start + r_j)
        assert np.abs(Kj[np.ix_(g, g)]).max() > 0
        off = Kj.copy()
        off[np.ix_(g, g)] = 0
        assert np.abs(off).max() < 1e-12 * np.abs(Kj).max()
        start += r_j
    assert tuple(res.generalised_springs) == sum(((nm,) * res.spring_ranks[nm] for nm in res.exact_springs), ())


def test_springs_on_contact_dofs_stay_exact(small):
    """A spring column partly or wholly on contact DOFs: the contact part stays physical, still exact."""
    n = small.n
    c0, c1 = small.contact_dofs()[2][:2]  # z DOFs of two contact nodes
    other = int(np.setdiff1d(np.arange(n), boundary_dofs(small))[3])
    g1 = np.zeros(n)
    g1[[c0, other]] = [0.6, -0.8]  # mixed: contact and interior
    g2 = np.zeros(n)
    g2[c1] = 1.0  # contact only
    G = sps.csr_matrix(np.column_stack([g1, g2]))
    model = dataclasses.replace(small, parameters=small.springs + (spring("shim", 1e6, (G @ G.T).tocsr()),))
    res = craig_bampton(model, cutoff_hz=60e3)
    assert res.spring_ranks["shim"] == 2 and res.spring_treatment["shim"] == "generalised"
    assert res.generalised_springs.count("shim") == 1  # the contact-only column needs no g
    assert res.pivots.size == res.n_generalised and other in res.pivots
    T = res.model.expansion
    S = res.model.spring("shim").matrix.toarray()
    St = T.T @ (model.spring("shim").matrix @ T)
    assert np.max(np.abs(S - St)) < 1e-12 * np.abs(St).max()
    assert not S[res.n_boundary :].any()
    a = eig_hz(res.model.with_springs(shim=5e8))
    b = eig_hz(craig_bampton(model.with_springs(shim=5e8), cutoff_hz=60e3).model)
    assert np.max(np.abs(a - b) / b) < 1e-8 and np.max(np.abs(a - eig_hz(res.model)) / a) > 1e-4


def test_generalised_coordinates_handle_dependent_columns():
    """Two springs with the same column: one g coordinate serves both, exactly."""
    n = 12
    g = np.zeros(n)
    g[[2, 3, 4]] = [1.0, 2.0, -1.0]
    h = np.zeros(n)
    h[[4, 5]] = [1.0, 1.0]
    G = sps.csc_matrix(np.column_stack([g, h, 2 * g]))
    physical = np.zeros(n, dtype=bool)
    physical[[5]] = True
    gc = generalised_coordinates(G, physical)
    assert gc.n_g == 2 and 5 not in gc.pivots and gc.max_error < 1e-14
    assert np.allclose((gc.P.T @ G).toarray(), gc.H.toarray(), atol=1e-14)
    assert abs(gc.P.T @ G - gc.H).max() < 1e-14
    assert np.linalg.matrix_rank(gc.P.toarray()) == n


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
    C0 = (0.5 * small.mass + 1e-6 * small.K0).tocsr()
    model = dataclasses.replace(small, damping=Damping(kind="matrix", matrix=C0))
    res = craig_bampton(model, cutoff_hz=40e3)
    T = res.model.expansion
    assert np.allclose(res.model.damping.matrix.toarray(), T.T @ (C0 @ T), rtol=1e-10, atol=1e-12 * abs(C0).max())


# ------------------------------------------------------------------------------ streamed constraint modes
@pytest.fixture(scope="module")
def coarse_brake():
    from squeal.stationary.brake import reference_brake

    return reference_brake("coarse")


@pytest.fixture(scope="module")
def coarse_dense(coarse_brake):
    """One column block: the dense computation (all of Psi, then the products), as before streaming."""
    return craig_bampton(coarse_brake, cutoff_hz=25e3, block_columns=10**6)


def _rel(a, b) -> float:
    a = a.toarray() if sps.issparse(a) else np.asarray(a)
    b = b.toarray() if sps.issparse(b) else np.asarray(b)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.fixture(scope="module")
def coarse_streamed(coarse_brake):
    # 37 columns per block: 8 blocks over the 272 boundary coordinates, with a short last one
    return craig_bampton(coarse_brake, cutoff_hz=25e3, block_columns=37)


def test_streamed_constraint_modes_equal_the_dense_computation(coarse_streamed, coarse_dense):
    streamed = coarse_streamed
    d, s = coarse_dense.model, streamed.model
    assert coarse_dense.n_boundary > 7 * 37
    # the same solves and products in another order of summation: rounding only
    assert _rel(s.K0, d.K0) < 1e-10
    assert _rel(s.mass, d.mass) < 1e-10
    assert _rel(s.expansion, d.expansion) < 1e-10
    for a, b in zip(s.springs, d.springs):
        assert a.name == b.name and _rel(a.matrix, b.matrix) < 1e-10
    assert np.array_equal(streamed.mode_frequencies_hz, coarse_dense.mode_frequencies_hz)  # the mode solve comes first, untouched


def test_streamed_reduction_is_the_projection_on_its_basis(coarse_brake, coarse_streamed):
    # an independent check of the streamed sums: T^T M T and T^T K0 T with the expansion T (full
    # coordinates, formed from Psi and Phi row by row) and the original sparse M, K0
    res = coarse_streamed
    T = res.model.expansion
    # products of 5,910-row columns whose entries differ by up to 1e6: rounding of 1e-16 relative, x 1e3
    assert _rel(res.model.mass, T.T @ (coarse_brake.mass @ T)) < 1e-10
    assert _rel(res.model.K0, T.T @ (coarse_brake.K0 @ T)) < 1e-10
    for s_full, s_red in zip(coarse_brake.springs, res.model.springs):
        assert _rel(s_red.matrix, T.T @ (s_full.matrix @ T)) < 1e-10


def test_expansion_is_optional_and_the_rest_unchanged(coarse_brake, coarse_dense):
    res = craig_bampton(coarse_brake, cutoff_hz=25e3, keep_expansion=False, block_columns=64)
    assert res.model.expansion is None
    assert _rel(res.model.K0, coarse_dense.model.K0) < 1e-10  # rounding, as above
    with pytest.raises(ParameterError, match="block_columns"):
        craig_bampton(coarse_brake, block_columns=0)


def test_woodbury_interior_equals_the_direct_factor(blocks, monkeypatch):
    """interior="woodbury": K'_ii^{-1} through the physical interior (pivots held) and a rank
    2 x pivots Woodbury correction, the fine mesh's factor (99 M instead of 151 M entries).
    The same operator up to the rounding of the correction: the fixed-interface modes agree to
    8e-14 (measured), the reduced frequencies to 5.7e-7 (the constraint modes carry the
    correction's cancellation: solve residual 3e-12 against ~1e-15 direct; fine brake 1.2e-4),
    far below the reduction's own 0.13 % error. "auto" keeps the direct factor below
    SPLU_AUTO_LIMIT."""
    from squeal.stationary import reduction as R

    a = craig_bampton(blocks, interior="direct")
    b = craig_bampton(blocks, interior="woodbury")
    auto = craig_bampton(blocks)
    assert b.solver.endswith("+woodbury") and not a.solver.endswith("+woodbury") and auto.solver == a.solver
    np.testing.assert_allclose(b.mode_frequencies_hz, a.mode_frequencies_hz, rtol=1e-10)
    fa, fb = eig_hz(a.model), eig_hz(b.model)
    # the factorisation itself: residual of K'_ii X = B
    seen = {}
    orig = R.fixed_interface_modes

    def spy(Kii, Mii, fact, *args):
        seen["K"], seen["fact"] = Kii, fact
        return orig(Kii, Mii, fact, *args)

    monkeypatch.setattr(R, "fixed_interface_modes", spy)
    craig_bampton(blocks, interior="woodbury")
    K, fact = seen["K"], seen["fact"]
    B = np.random.default_rng(1).standard_normal((K.shape[0], 4))
    X = fact.solve(B)
    assert np.linalg.norm(K @ X - B) <= 1e-10 * np.linalg.norm(B)
    # The reduced frequencies differ by the forward error of the corrected solves: relative
    # residual rho (measured here, 1.6e-12) times cond_1(K'_ii) (estimated here with the same
    # solves, 4.4e5), twice chained (constraint modes, then the residual vectors from them) and
    # doubled by the Rayleigh-Ritz step on omega^2: 20 kappa rho. Measured difference 1.6e-6 to
    # 3.9e-6 across OpenBLAS kernels, 2.3 kappa rho on Haswell.
    rho = np.linalg.norm(K @ X - B) / (np.linalg.norm(K @ X) + np.linalg.norm(B))
    inv = spla.LinearOperator(K.shape, dtype=float, matvec=lambda v: fact.solve(v.reshape(-1, 1)).ravel(),
                                rmatvec=lambda v: fact.solve(v.reshape(-1, 1)).ravel())
    kappa = spla.norm(K, 1) * spla.onenormest(inv)
    assert np.max(np.abs(fb / fa - 1)) <= 20 * kappa * rho, (np.max(np.abs(fb / fa - 1)), kappa, rho)
    with pytest.raises(ParameterError, match="interior 'woodbury2'"):
        craig_bampton(blocks, interior="woodbury2")

"""The reference brake: size, symmetry, definiteness, springs as exact terms, components."""

import time

import numpy as np
import pytest
import scipy.sparse.linalg as sla

from squeal.errors import ParameterError
from squeal.stationary import Damping, brake

EXPECTED_COMPONENTS = {"pad_inboard", "pad_outboard", "backplate_inboard", "backplate_outboard", "piston",
                       "calliper", "carrier", "pins"}

# which components each spring may connect
SPRING_COMPONENTS = {
    "brake_fluid": {"piston", "calliper"},
    "piston_seal_lateral": {"piston", "calliper"},
    "piston_backplate_z": {"piston", "backplate_inboard", "pad_inboard"},
    "piston_backplate_theta": {"piston", "backplate_inboard", "pad_inboard"},
    "fingers_backplate_z": {"calliper", "backplate_outboard", "pad_outboard"},
    "fingers_backplate_theta": {"calliper", "backplate_outboard", "pad_outboard"},
    "trailing_abutment_theta": {"carrier", "backplate_inboard", "backplate_outboard"},
    "leading_abutment_theta": {"carrier", "backplate_inboard", "backplate_outboard"},
    "leading_abutment_r": {"carrier", "backplate_inboard", "backplate_outboard"},
    "guide_pin_z": {"pins", "carrier"},
    "guide_pin_lateral": {"pins", "carrier"},
    "friction_layer_factor": {"pad_inboard", "pad_outboard"},
}


@pytest.fixture(scope="module")
def coarse():
    return brake.build_reference_brake("coarse")


def test_default_mesh_has_20000_dofs_and_builds_quickly():
    t0 = time.perf_counter()
    model = brake.reference_brake()
    elapsed = time.perf_counter() - t0
    assert model.n >= 20_000
    assert elapsed < 30.0, f"default reference brake took {elapsed:.1f} s to build"
    assert set(model.dof_component) == EXPECTED_COMPONENTS
    assert model.damping == Damping("modal", 0.001)


def test_mesh_presets():
    coarse = brake.brake_mesh("coarse")
    fine = brake.brake_mesh("fine")
    dofs = lambda m: 3 * (m.n_nodes - len(m.fixed_nodes))  # noqa: E731
    assert 2_000 <= dofs(coarse) <= 10_000
    assert dofs(fine) >= 200_000
    with pytest.raises(ParameterError, match="did you mean 'coarse'"):
        brake.brake_mesh("corse")


def test_symmetric_matrices_and_positive_definite_mass(coarse):
    m = coarse.model
    for name, A in [("M", m.mass), ("K0", m.stiffness)] + [(s.name, s.matrix) for s in m.springs]:
        assert abs(A - A.T).max() == 0.0, name
    shift = m.mass.diagonal().mean()
    lowest = sla.eigsh(m.mass.tocsc(), 1, sigma=-shift, which="LM", return_eigenvectors=False)[0]
    assert lowest > 1e-6 * shift


def test_no_rigid_body_modes_after_fixing_the_carrier(coarse):
    m = coarse.model
    w = sla.eigsh(m.stiffness_matrix().tocsc(), 6, m.mass.tocsc(), sigma=-1e4, return_eigenvectors=False)
    f = np.sort(np.sqrt(np.abs(w)) * np.sign(w)) / (2 * np.pi)
    assert f[0] > 100.0, f"first natural frequency {f[0]:.1f} Hz"
    assert f[0] < 2000.0


def test_springs_change_K_exactly_through_their_terms(coarse):
    m = coarse.model
    assert set(m.spring_names) == set(brake.DEFAULT_SPRINGS) | {"friction_layer_factor"}
    assert set(brake.TABLE_III_SPRINGS) <= set(m.spring_names)
    K = m.stiffness_matrix()
    comp = np.array(m.dof_component)
    rng = np.random.default_rng(0)
    for s in m.springs:
        assert s.matrix.nnz > 0, s.name
        new = 3.7 * s.value + 1.0
        dK = m.stiffness_matrix({s.name: new}) - K
        assert abs(dK - (new - s.value) * s.matrix).max() <= 1e-12 * abs(K).max(), s.name
        assert abs(m.with_springs(**{s.name: new}).stiffness_matrix() - K - dK).max() == 0.0
        rows = np.unique(s.matrix.tocoo().row)
        assert set(comp[rows]) <= SPRING_COMPONENTS[s.name], (s.name, set(comp[rows]))
        x = rng.normal(size=(m.n, 4))
        assert np.all(np.einsum("ij,ij->j", x, s.matrix @ x) >= -1e-9 * abs(s.matrix).max()), s.name
    # overrides at build time land in the values only
    other = brake.reference_brake("coarse", springs={"brake_fluid": 3e8})
    assert other.spring("brake_fluid").value == 3e8
    assert abs(other.stiffness_matrix() - m.stiffness_matrix({"brake_fluid": 3e8})).max() <= 1e-12 * abs(K).max()
    with pytest.raises(ParameterError, match="did you mean 'guide_pin_z'"):
        brake.reference_brake("coarse", springs={"guide_pin_zz": 1.0})


def test_friction_layer_factor_is_a_term(coarse):
    m = coarse.model
    layer = m.spring("friction_layer_factor")
    assert layer.value == 1.0 and layer.unit == "1"
    doubled = brake.reference_brake("coarse", friction_layer_factor=2.0)
    assert doubled.spring("friction_layer_factor").value == 2.0
    K2 = doubled.stiffness_matrix()
    assert abs(K2 - m.stiffness_matrix({"friction_layer_factor": 2.0})).max() <= 1e-12 * abs(K2).max()
    assert abs(doubled.stiffness - m.stiffness).max() == 0.0


def test_components_are_separate_solids(coarse):
    """K0 (the elements) couples DOFs only within a solid or bonded pair; everything else goes
    through the named springs."""
    m = coarse.model
    group = {"pad_inboard": 0, "backplate_inboard": 0, "pad_outboard": 1, "backplate_outboard": 1, "piston": 2,
             "calliper": 3, "pins": 3, "carrier": 4}
    g = np.array([group[c] for c in m.dof_component])
    K0 = m.stiffness.tocoo()
    assert np.all(g[K0.row] == g[K0.col])
    M = m.mass.tocoo()
    assert np.all(g[M.row] == g[M.col])


def test_contacts_and_cylindrical_dofs(coarse):
    m, mesh = coarse.model, coarse.mesh
    g = mesh.geometry
    idx = m.nodes.index(m.contacts.nodes)
    np.testing.assert_allclose(m.nodes.z[idx], m.contacts.side * g.disc_thickness / 2, atol=1e-12)
    assert set(m.contacts.pad) == {"pad_inboard", "pad_outboard"}
    for side, pad in zip(m.contacts.side, m.contacts.pad):
        assert (side > 0) == (pad == "pad_outboard")
    u, v, w = m.contact_dofs()
    comp = np.array(m.dof_component)
    assert set(comp[w]) <= {"pad_inboard", "pad_outboard"}
    assert np.all(np.array(m.dof_direction)[w] == "z")
    r, theta = m.contact_coordinates()
    assert np.all((r > g.pad_inner_radius - 1e-9) & (r < g.pad_outer_radius + 1e-9))
    assert np.all(np.abs(np.degrees(theta)) < g.pad_half_angle + 1e-9)
    # a free solid (the outboard pad with its back plate) in cylindrical DOFs: rigid rotation about
    # the disc axis and rigid x translation give no elastic force
    sel = np.isin(comp, ["pad_outboard", "backplate_outboard"])
    K = m.stiffness[sel][:, sel] + m.spring("friction_layer_factor").matrix[sel][:, sel]
    nodes = m.dof_node[sel]
    dirs = np.array(m.dof_direction)[sel]
    pos = m.nodes.index(nodes)
    rr, tt = m.nodes.r[pos], m.nodes.theta[pos]
    rotation = np.where(dirs == "theta", rr, 0.0)
    translation = np.where(dirs == "r", np.cos(tt), np.where(dirs == "theta", -np.sin(tt), 0.0))
    for x in (rotation, translation):
        assert np.abs(K @ x).max() <= 1e-9 * abs(K).max() * np.abs(x).max()


def test_fixed_carrier_dofs_are_eliminated(coarse):
    m, mesh = coarse.model, coarse.mesh
    assert len(mesh.fixed_nodes) > 0
    assert not np.any(np.isin(mesh.fixed_nodes, m.nodes.ids))
    assert m.n == 3 * (mesh.n_nodes - len(mesh.fixed_nodes))
    assert np.all(mesh.node_component[mesh.fixed_nodes] == brake.COMPONENTS.index("carrier"))
    assert np.all(coarse.dof_of_node[mesh.fixed_nodes] == -1)


def test_masses_are_plausible(coarse):
    """The component masses follow from the volumes and Table II densities."""
    m = coarse.model
    ez = (np.array(m.dof_direction) == "z").astype(float)
    total = ez @ m.mass @ ez
    assert 3.0 < total < 6.0  # kg: calliper ~2, carrier ~1.2 (less its fixed feet), pads, piston


def test_parameters_are_checked():
    with pytest.raises(ParameterError, match="pad_modulus"):
        brake.reference_brake("coarse", pad_modulus=8.0)
    with pytest.raises(ParameterError):
        brake.reference_brake("coarse", friction_layer_factor=-1.0)
    with pytest.raises(ParameterError, match="layer_element_factors"):
        brake.reference_brake("coarse", layer_element_factors=np.ones(3))


def test_plot_mesh_writes_a_png(coarse, tmp_path):
    pytest.importorskip("matplotlib")
    from squeal.stationary.plotting import plot_mesh

    for obj, name in ((coarse, "mesh.png"), (coarse.model, "nodes.png")):
        path = plot_mesh(obj, tmp_path / name, dpi=40)
        with open(path, "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ParameterError):
        plot_mesh(42, tmp_path / "x.png")

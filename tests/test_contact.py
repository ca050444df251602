"""Static sliding contact on a rigid disc: force balance, uniform pressure, lift-off."""

import numpy as np
import pytest

from squeal.errors import ParameterError
from squeal.stationary import Contacts, Damping, Nodes, StationaryModel, brake, contact, solid


def block_model(nx=8, ny=4, nz=3, size=(0.04, 0.02, 0.012), x0=0.5, E=8e9, nu=0.3):
    """A friction-material block standing on the disc (side +1), its bottom face the contact face.

    Placed far from the axis (x0 = 0.5 m) so that it spans only 2 degrees; DOFs cylindrical like
    the brake's. In-plane rigid motion is removed by a statically determinate support at two
    top-face nodes (r and theta of one, theta of the other on the same radial line), which
    cannot disturb a uniform stress state.
    """
    L, W, H = size
    nodes, conn = solid.box_mesh(np.linspace(x0, x0 + L, nx + 1), np.linspace(-W / 2, W / 2, ny + 1),
                                 np.linspace(0.0, H, nz + 1))
    theta = np.arctan2(nodes[:, 1], nodes[:, 0])
    Ke, Me = solid.element_matrices(nodes[conn], solid.isotropic(E, nu), 2500.0)
    K = solid.assemble(conn, solid.rotate_to_cylindrical(Ke, theta[conn]), len(nodes))
    M = solid.assemble(conn, solid.rotate_to_cylindrical(Me, theta[conn]), len(nodes))
    top = np.nonzero(np.isclose(nodes[:, 2], H))[0]
    on_axis = top[np.isclose(nodes[top, 1], 0.0)]
    a, b = on_axis[0], on_axis[-1]  # both at y = 0: theta = 0, the line between them is radial
    fixed = np.zeros(3 * len(nodes), dtype=bool)
    fixed[[3 * a, 3 * a + 1, 3 * b + 1]] = True
    free = ~fixed
    K = (K.tocsr()[free][:, free])
    M = (M.tocsr()[free][:, free])
    K, M = 0.5 * (K + K.T), 0.5 * (M + M.T)
    ids = np.arange(len(nodes))
    dof_node = np.repeat(ids, 3)[free]
    dof_dir = np.array(("r", "theta", "z") * len(nodes))[free]
    bottom = np.nonzero(np.isclose(nodes[:, 2], 0.0))[0]
    cyl = (np.hypot(nodes[:, 0], nodes[:, 1]), theta, nodes[:, 2])
    model = StationaryModel(M, K, (), Damping("none"), Nodes(ids, *cyl), dof_node, tuple(dof_dir),
                            Contacts(bottom, np.ones(bottom.size, dtype=int), ("block",) * bottom.size))
    faces, _ = solid.boundary_faces(conn)
    z_of = nodes[faces][:, :, 2]
    top_area = solid.face_nodal_areas(nodes, faces[np.all(np.isclose(z_of, H), axis=1)])
    bottom_area = solid.face_nodal_areas(nodes, faces[np.all(np.isclose(z_of, 0.0), axis=1)])[bottom]
    return model, nodes, top, top_area, bottom_area


def top_load(model, top, forces_z):
    f = np.zeros(model.n)
    for node, fz in zip(top, forces_z):
        f[model.dof(node, "z")] += fz
    return f


def test_uniformly_pressed_block_has_uniform_contact_pressure():
    model, nodes, top, area, bottom_area = block_model()
    p = 2.5e6
    f = top_load(model, top, -p * area[top])  # pressing down onto the disc
    r = contact.solve_contact(model, f, mu=0.0, areas=bottom_area)
    assert r.in_contact.all()
    np.testing.assert_allclose(r.pressure, p, rtol=1e-10)
    assert r.normal_force.sum() == pytest.approx(p * 0.04 * 0.02, rel=1e-12)
    assert r.contact_area == pytest.approx(0.04 * 0.02, rel=1e-12)
    assert np.abs(r.gap).max() == 0.0
    assert np.all(r.z_force == r.normal_force)  # side +1: the disc pushes up


def test_offset_load_lifts_part_of_the_block_off():
    """Top pressure p0 (1 + 4 xi), xi = (x - x_c) / L in [-1/2, 1/2]: the resultant acts at L/3 from
    the centre, outside the kern (L/6), and the low end even pulls up: that end must lift off
    with zero force, nothing may penetrate, and forces and moments must balance."""
    model, nodes, top, area, bottom_area = block_model(nx=16)
    p0 = 1e6
    xi = (nodes[top, 0] - nodes[:, 0].mean()) / 0.04
    fz = -p0 * (1 + 4 * xi) * area[top]
    r = contact.solve_contact(model, top_load(model, top, fz), mu=0.0, areas=bottom_area)
    lifted = ~r.in_contact
    assert lifted.any() and r.in_contact.any()
    x_contact = nodes[model.contacts.nodes, 0]
    assert x_contact[lifted].max() < x_contact[r.in_contact].min() + 1e-12  # the low-pressure end lifts
    assert np.all(r.normal_force[lifted] == 0.0)
    assert np.all(r.gap[lifted] > 0.0)
    assert np.all(r.normal_force >= 0.0)
    w = r.displacement[model.contact_dofs()[2]]
    assert np.all(model.contacts.side * w >= -1e-15)  # no penetration anywhere
    total = -fz.sum()
    assert r.normal_force.sum() == pytest.approx(total, rel=1e-10)
    moment_applied = -(fz * nodes[top, 0]).sum()
    assert (r.normal_force * x_contact).sum() == pytest.approx(moment_applied, rel=1e-10)
    assert r.contact_area < 0.9 * r.nominal_area


def test_friction_traction_follows_the_disc_and_tilts_the_block():
    """Sliding friction on the contact face, reacted at the top supports: theta-forces d mu N,
    the moment changes the pressure distribution, the balance still holds."""
    model, nodes, top, area, bottom_area = block_model()
    p = 1e6
    f = top_load(model, top, -p * area[top])
    for omega in (2.0, -2.0):
        r = contact.solve_contact(model, f, mu=0.5, omega=omega, areas=bottom_area)
        np.testing.assert_allclose(r.friction_force, np.sign(omega) * 0.5 * r.normal_force, rtol=0, atol=0)
        assert r.normal_force.sum() == pytest.approx(p * 0.04 * 0.02, rel=1e-10)
        assert np.ptp(r.pressure) > 0.05 * p  # no longer uniform
    still = contact.solve_contact(model, f, mu=0.5, omega=0.0, areas=bottom_area)
    assert np.all(still.friction_force == 0.0)


@pytest.fixture(scope="module")
def coarse():
    return brake.build_reference_brake("coarse")


@pytest.fixture(scope="module")
def brake_result(coarse):
    return contact.static_contact(coarse, line_pressure=2e6, mu=0.4, omega=6.2)


def test_brake_force_balance(coarse, brake_result):
    r = brake_result
    F = 2e6 * np.pi * coarse.mesh.geometry.piston_radius ** 2
    assert coarse.piston_area == pytest.approx(np.pi * 0.021 ** 2)
    for pad in ("pad_inboard", "pad_outboard"):
        assert r.pad_force(pad) == pytest.approx(F, rel=1e-8)
    total_load = coarse.pressure_load(2e6)
    assert total_load.sum() == pytest.approx(0.0, abs=1e-9 * F)  # the fluid pushes both ways
    assert np.all(r.normal_force >= 0.0)
    assert np.all(r.gap >= 0.0)
    w = r.displacement[coarse.model.contact_dofs()[2]]
    assert np.all(coarse.model.contacts.side * w >= -1e-15)
    np.testing.assert_allclose(r.friction_force, 0.4 * r.normal_force)  # Omega > 0: +theta on both pads
    assert np.all(r.z_force == coarse.model.contacts.side * r.normal_force)


def test_brake_contact_mask_drops_lifted_nodes(coarse, brake_result):
    r = brake_result
    m = coarse.model
    assert r.in_contact.shape == (len(m.contacts),)
    assert 0 < r.contact_area < r.nominal_area
    assert np.all(r.normal_force[~r.in_contact] == 0.0)
    kept = m.contacts.subset(r.in_contact)
    assert len(kept) == r.in_contact.sum()
    assert set(kept.pad) == {"pad_inboard", "pad_outboard"}
    np.testing.assert_allclose(r.pressure * r.areas, r.normal_force)
    for pad in ("pad_inboard", "pad_outboard"):
        assert 0 < r.pad_contact_area(pad) <= 0.5 * r.nominal_area + 1e-12


def test_layer_moduli_from_pressure(coarse, brake_result):
    r = brake_result
    p = contact.layer_element_pressure(coarse, r)
    assert p.shape == (coarse.mesh.layer_elements.size,) and np.all(p >= 0) and p.max() > 0
    np.testing.assert_array_equal(contact.layer_factors(coarse, r), 1.0)  # the default law is constant
    same = contact.rebuild_with_layer_law(coarse, r)
    assert abs(same.model.stiffness_matrix() - coarse.model.stiffness_matrix()).max() == 0.0
    law = contact.power_law(reference_pressure=1e6, exponent=0.5, floor=0.2)
    rebuilt = contact.rebuild_with_layer_law(coarse, r, law)
    fac = contact.layer_factors(coarse, r, law)
    assert fac.min() == pytest.approx(0.2) and fac.max() > 1.0
    # only the layer term changes, and it is the per-element sum of the factored layer elements
    assert abs(rebuilt.model.K0 - coarse.model.K0).max() == 0.0
    old, new = (b.model.spring("friction_layer_factor").matrix for b in (coarse, rebuilt))
    assert abs(new - old).max() > 0
    with pytest.raises(ParameterError, match="layer law"):
        contact.layer_factors(coarse, r, lambda p: -np.ones_like(p))


def test_bad_inputs_are_refused(coarse):
    m = coarse.model
    with pytest.raises(ParameterError, match="contact load"):
        contact.solve_contact(m, np.zeros(3))
    with pytest.raises(ParameterError, match="friction coefficient"):
        contact.solve_contact(m, np.zeros(m.n), mu=-0.1)
    with pytest.raises(ParameterError):
        contact.static_contact(coarse, line_pressure=0.0)


def test_brake_contact_face_density_is_a_parameter(coarse, brake_result):
    """The coarse brake has 4 x 8 contact nodes per pad; another pad division changes the contact
    set only and the force balance still holds."""
    m = coarse.model
    assert len(m.contacts) == 64
    assert m.contacts.pad.count("pad_inboard") == m.contacts.pad.count("pad_outboard") == 32
    assert 0 < brake_result.in_contact.sum() < 64
    other = brake.build_reference_brake("coarse", pad_divisions=(2, 4))
    assert len(other.model.contacts) == 2 * 3 * 5
    assert other.model.n < m.n
    r = contact.static_contact(other, line_pressure=2e6, mu=0.4, omega=6.2)
    F = 2e6 * other.piston_area
    for pad in ("pad_inboard", "pad_outboard"):
        assert r.pad_force(pad) == pytest.approx(F, rel=1e-8)
    assert r.nominal_area == pytest.approx(brake_result.nominal_area, rel=2e-2)

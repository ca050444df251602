"""The reference brake: size, symmetry, definiteness, springs as exact terms, components."""

import numpy as np
import pytest
import scipy.sparse as sps
import scipy.sparse.linalg as sla

from squeal.errors import ParameterError
from squeal.stationary import Damping, brake, interface, solid
from squeal.stationary.brake_mesh import COMPONENTS, PAD_DIVISIONS, brake_mesh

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
    # the friction material is bonded to the back plates: shared nodes may carry a back-plate name
    "pad_modulus": {"pad_inboard", "pad_outboard", "backplate_inboard", "backplate_outboard"},
}


# rank of each averaged spring: patches x independent rigid fields in its directions
SPRING_RANKS = {
    "brake_fluid": 3,  # z on a disc: translation, two tilts
    "piston_seal_lateral": 5,  # r, theta on a cylinder: two translations, spin, two tilts
    "piston_backplate_z": 4 * 3,  # four quadrants of the rim
    "piston_backplate_theta": 4 * 2,  # translation, in-plane rotation
    "fingers_backplate_z": 4 * 3,  # two fingers in two halves each
    "fingers_backplate_theta": 4 * 2,
    "trailing_abutment_theta": 2 * 3,  # two ears: translation, two rotations in the ear face
    "leading_abutment_theta": 2 * 3,
    "leading_abutment_r": 2 * 2,
    "guide_pin_z": 2 * 3,  # two pins
    "guide_pin_lateral": 2 * 5,
}

# interface and directions (0 r, 1 theta, 2 z) of each spring; patches per interface piece
SPRING_LAYOUT = {
    "brake_fluid": ("brake_fluid", (2,)),
    "piston_seal_lateral": ("piston_seal", (0, 1)),
    "piston_backplate_z": ("piston_backplate", (2,)),
    "piston_backplate_theta": ("piston_backplate", (1,)),
    "fingers_backplate_z": ("fingers_backplate", (2,)),
    "fingers_backplate_theta": ("fingers_backplate", (1,)),
    "trailing_abutment_theta": ("trailing_abutment", (1,)),
    "leading_abutment_theta": ("leading_abutment", (1,)),
    "leading_abutment_r": ("leading_abutment", (0,)),
    "guide_pin_z": ("guide_pin", (2,)),
    "guide_pin_lateral": ("guide_pin", (0, 1)),
}
PIECES = {"brake_fluid": 1, "piston_seal": 1, "piston_backplate": 1, "fingers_backplate": 1,
          "trailing_abutment": 2, "leading_abutment": 2, "guide_pin": 2}  # ears, pins: value each


@pytest.fixture(scope="module")
def coarse():
    return brake.build_reference_brake("coarse")


def contact_count(divisions):
    n_r, n_t = divisions
    return 2 * (n_r + 1) * (n_t + 1)


def test_default_mesh_has_20000_dofs_and_builds_quickly():
    model = brake.reference_brake()  # its build time is measured by `squeal bench stationary`, not here
    assert model.n >= 20_000
    # a coarse contact face of its own: 6 x 11 nodes per pad
    assert PAD_DIVISIONS["default"] == (5, 10)
    assert len(model.contacts) == contact_count((5, 10)) == 132
    assert model.contacts.pad.count("pad_inboard") == model.contacts.pad.count("pad_outboard") == 66
    assert set(model.dof_component) == EXPECTED_COMPONENTS
    assert model.damping == Damping("modal", 0.001)


def test_mesh_presets():
    coarse = brake_mesh("coarse")
    fine = brake_mesh("fine")
    dofs = lambda m: 3 * (m.n_nodes - len(m.fixed_nodes))  # noqa: E731
    assert 2_000 <= dofs(coarse) <= 10_000
    assert dofs(fine) >= 200_000
    assert len(coarse.contact_nodes) == contact_count(PAD_DIVISIONS["coarse"]) == 64
    # the fine mesh keeps a moderate contact grid: its constraint modes (dense, interior x boundary)
    # would need ~7.4 GB with the 1512 contact nodes of a 2.6 mm pad grid
    assert fine.pad_divisions == PAD_DIVISIONS["fine"] == (10, 20)
    assert len(fine.contact_nodes) == contact_count(fine.pad_divisions)
    with pytest.raises(ParameterError, match="did you mean 'coarse'"):
        brake_mesh("corse")


def test_symmetric_matrices_and_positive_definite_mass(coarse):
    m = coarse.model
    for name, A in [("M", m.mass), ("K0", m.K0)] + [(s.name, s.matrix) for s in m.springs]:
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
    assert set(m.spring_names) == set(brake.DEFAULT_SPRINGS) | {"friction_layer_factor", "pad_modulus"}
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
    assert abs(doubled.K0 - m.K0).max() == 0.0


def test_pad_modulus_is_a_term(coarse):
    """Every friction-material modulus scales with E: the term at E equals a rebuild with E."""
    m = coarse.model
    pad = m.spring("pad_modulus")
    assert pad.value == 8e9 and pad.unit == "Pa"
    soft = brake.reference_brake("coarse", pad_modulus=5.4e9)
    K2 = soft.stiffness_matrix()
    # rounding of a sum of element matrices scaled by 1/E and E: a few ulps of the largest entry
    assert abs(K2 - m.stiffness_matrix({"pad_modulus": 5.4e9})).max() <= 1e-12 * abs(K2).max()
    assert abs(soft.K0 - m.K0).max() == 0.0
    with pytest.raises(ParameterError, match="pad_modulus="):
        brake.reference_brake("coarse", springs={"pad_modulus": 6e9})


def test_components_are_separate_solids(coarse):
    """K0 (the elements) couples DOFs only within a solid or bonded pair; everything else goes
    through the named springs."""
    m = coarse.model
    group = {"pad_inboard": 0, "backplate_inboard": 0, "pad_outboard": 1, "backplate_outboard": 1, "piston": 2,
             "calliper": 3, "pins": 3, "carrier": 4}
    g = np.array([group[c] for c in m.dof_component])
    K0 = m.K0.tocoo()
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
    K = m.K0[sel][:, sel] + m.spring("friction_layer_factor").matrix[sel][:, sel]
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
    assert np.all(mesh.node_component[mesh.fixed_nodes] == COMPONENTS.index("carrier"))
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


def test_pad_divisions_set_the_contact_face_only():
    base = brake_mesh("coarse")
    other = brake_mesh("coarse", pad_divisions=(2, 5))
    assert base.pad_divisions == (3, 7) and other.pad_divisions == (2, 5)
    assert len(other.contact_nodes) == contact_count((2, 5))
    # the contact nodes of each pad form the (n_r + 1) x (n_theta + 1) grid over the pad face
    g = other.geometry
    for side in (1, -1):
        c = other.cyl[other.contact_nodes[other.contact_side == side]]
        r, t = np.unique(np.round(c[:, 0], 9)), np.unique(np.round(np.degrees(c[:, 1]), 6))
        np.testing.assert_allclose(r, np.linspace(g.pad_inner_radius, g.pad_outer_radius, 3), atol=1e-9)
        np.testing.assert_allclose(t, np.linspace(-g.pad_half_angle, g.pad_half_angle, 6), atol=1e-6)
    exact = 2 * np.radians(2 * g.pad_half_angle) / 2 * (g.pad_outer_radius ** 2 - g.pad_inner_radius ** 2)
    for mm in (base, other):  # the straight-sided faces cover the two annular sectors
        assert mm.contact_areas.sum() == pytest.approx(exact, rel=1e-2)
    # everything but the pads and back plates is unchanged
    pads = [COMPONENTS.index(c) for c in ("pad_inboard", "pad_outboard", "backplate_inboard", "backplate_outboard")]
    for m in (base, other):
        assert m.n_elements - np.isin(m.element_component, pads).sum() == \
            base.n_elements - np.isin(base.element_component, pads).sum()
    model = brake.reference_brake("coarse", pad_divisions=(2, 5))
    assert len(model.contacts) == 36
    for bad in ((0, 5), (2, 1), (2.5, 4), "35", 7):
        with pytest.raises(ParameterError, match="pad_divisions"):
            brake_mesh("coarse", pad_divisions=bad)


@pytest.mark.parametrize("mesh", ["coarse", "default"])
def test_pad_elements_have_sane_aspect_ratios(mesh):
    """The coarse pad grid keeps the pad and back-plate elements compact (<= 6); the friction layer
    is one 1 mm element through by design and is left out."""
    m = brake_mesh(mesh)
    sel = np.isin(m.element_component, [COMPONENTS.index(c) for c in
                                        ("pad_inboard", "pad_outboard", "backplate_inboard", "backplate_outboard")])
    sel[m.layer_elements] = False
    X = m.xyz[m.elements[sel]]
    edges = {0: [(0, 1), (3, 2), (4, 5), (7, 6)], 1: [(0, 3), (1, 2), (4, 7), (5, 6)], 2: [(0, 4), (1, 5), (2, 6), (3, 7)]}
    lengths = np.stack([np.mean([np.linalg.norm(X[:, a] - X[:, b], axis=1) for a, b in edges[d]], axis=0)
                        for d in range(3)], axis=1)
    assert (lengths.max(axis=1) / lengths.min(axis=1)).max() <= 6.0
    assert solid.jacobian_determinants(m.xyz[m.elements]).min() > 0


def test_spring_matrices_have_the_rank_of_their_patches(coarse):
    m = coarse.model
    for s in m.springs:
        if s.name in ("friction_layer_factor", "pad_modulus"):  # element stiffness, not low rank
            continue
        G, w = interface.spring_factor(s)
        assert G.shape == (m.n, SPRING_RANKS[s.name]), s.name
        assert np.all(w > 0)
        scale = abs(s.matrix).max()
        assert abs(G @ sps.diags(w) @ G.T - s.matrix).max() <= 1e-12 * scale, s.name
        np.testing.assert_allclose((G.T @ G).toarray(), np.eye(G.shape[1]), atol=1e-12)
        # the factor as built: K_j = G G^T with the averaged-motion vectors as columns
        Gb, wb = coarse.spring_factors[s.name]
        assert Gb.shape == (m.n, SPRING_RANKS[s.name]) and np.all(wb == 1.0)
        assert abs(Gb @ Gb.T - s.matrix).max() <= 1e-12 * scale, s.name
    # the layer term is not low rank: all layer DOFs but the rigid motions of the two pads
    layer = m.spring("friction_layer_factor")
    G, _ = interface.spring_factor(layer)
    rows = np.unique(layer.matrix.tocoo().row)
    assert G.shape[1] == rows.size - 12
    with pytest.raises(ParameterError, match="positive semi-definite"):
        interface.low_rank_factor(-layer.matrix)
    with pytest.raises(ParameterError, match="max_block"):
        interface.low_rank_factor(layer.matrix, max_block=10)


def _rigid_field(patch, nodes, xyz, dirs, params):
    """A rigid motion (3 translations, 3 rotations about the centroid) in the patch frame,
    evaluated at *nodes* (rows) in the spring directions."""
    c, th = patch.centre, patch.frame_theta
    er, et = np.array([np.cos(th), np.sin(th), 0.0]), np.array([-np.sin(th), np.cos(th), 0.0])
    d = xyz[nodes] - c
    loc = np.column_stack([d @ er, d @ et, d[:, 2]])
    u = params[:3] + np.cross(params[3:], loc)
    u[:, [k for k in range(3) if k not in dirs]] = 0.0
    return u


def _face_gauss(P):
    """2x2 Gauss rule on bilinear quads P (nf, 4, 3): shape values (4 points, 4 corners), dA (nf, 4)."""
    g = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) / np.sqrt(3.0)
    c = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    N = 0.25 * (1 + g[:, None, 0] * c[None, :, 0]) * (1 + g[:, None, 1] * c[None, :, 1])
    dN_dxi = 0.25 * c[None, :, 0] * (1 + g[:, None, 1] * c[None, :, 1])
    dN_deta = 0.25 * c[None, :, 1] * (1 + g[:, None, 0] * c[None, :, 0])
    t1, t2 = np.einsum("ga,fai->fgi", dN_dxi, P), np.einsum("ga,fai->fgi", dN_deta, P)
    return N, np.linalg.norm(np.cross(t1, t2), axis=2)


def test_averaged_springs_equal_distributed_springs_for_rigid_relative_motions(coarse):
    """The value is the total stiffness of one interface: a unit relative translation of its face a
    stores k / 2 per piece (ear, pin); a rigid relative rotation of one patch stores what uniformly
    distributed springs of the same total stiffness would (integrated exactly over face a)."""
    m, mesh = coarse.model, coarse.mesh
    rng = np.random.default_rng(1)
    for name, (iface, dirs) in SPRING_LAYOUT.items():
        K = m.spring(name).matrix
        patches = mesh.interfaces[iface]
        assert sum(p.fraction for p in patches) == pytest.approx(PIECES[iface], rel=1e-12)
        for d in dirs:  # translation of every face a by 1 in direction d
            x = np.zeros(m.n)
            for p in patches:
                x[coarse.dof_of_node[p.nodes_a, d]] = 1.0
            assert x @ K @ x == pytest.approx(PIECES[iface], rel=1e-10), (name, d)
        if iface in ("piston_backplate", "fingers_backplate"):
            continue  # sub-patches share nodes
        for p in patches:
            params = rng.normal(size=6) * np.r_[1, 1, 1, 1 / p.length, 1 / p.length, 1 / p.length]
            u = _rigid_field(p, p.nodes_a, mesh.xyz, dirs, params)
            x = np.zeros(m.n)
            x[coarse.dof_of_node[p.nodes_a]] = u
            N, dA = _face_gauss(mesh.xyz[p.faces_a])
            row = {n: i for i, n in enumerate(p.nodes_a)}
            uq = np.einsum("ga,fad->fgd", N, u[np.vectorize(row.get)(p.faces_a)])  # the field at the points
            distributed = float((dA[..., None] * uq ** 2).sum() / dA.sum())
            assert x @ K @ x == pytest.approx(distributed, rel=1e-9), name


def test_springs_do_not_resist_a_common_rigid_motion(coarse):
    """Both faces moving together: no force (exact where the faces are integrated alike; within
    the mortar interpolation error where the back-plate grid meets the rim and the fingers)."""
    m = coarse.model
    pos = m.nodes.index(m.dof_node)
    r, t = m.nodes.r[pos], m.nodes.theta[pos]
    d = np.array(m.dof_direction)
    fields = {"rotation about the disc axis": np.where(d == "theta", r / r.max(), 0.0),
              "x translation": np.where(d == "r", np.cos(t), np.where(d == "theta", -np.sin(t), 0.0)),
              "z translation": (d == "z").astype(float)}
    for s in m.springs[1:]:
        scale = abs(s.matrix).max()
        for label, x in fields.items():
            tol = 2e-3 if (label == "x translation" and s.name in ("piston_backplate_theta", "fingers_backplate_theta")) \
                else 1e-12
            assert np.abs(s.matrix @ x).max() <= tol * scale, (s.name, label)

"""Import and export of stationary models: Matrix Market + CSV layout, x/y/z rotation, Abaqus text.

The synthetic structure is a small steel truss block (24 nodes on a 4 x 3 x 2 grid, 72 DOFs)
above the disc at r = 90..120 mm, with node labels 101.., two contact nodes on its lower face
and two spring terms: "mount" (all three directions of three nodes to ground) and "tie_x" (the
global x direction of one node only, which changes under the rotation to r, theta, z).
"""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest
import scipy.io
import scipy.linalg
import scipy.sparse as sps

from squeal.errors import ConfigError, ParameterError
from squeal.stationary import Contacts, Damping, Nodes, StationaryModel, spring
from squeal.stationary.exporting import export_stationary
from squeal.stationary.formats.abaqus import read_abaqus_matrix
from squeal.stationary.importing import load_stationary, load_stationary_file

LABEL0 = 101  # first node label


# ------------------------------------------------------------------------------ fixtures
def _block():
    """A 3-D truss on a 4 x 3 x 2 grid of nodes: every pair of neighbouring nodes (grid indices
    differing by at most one in each direction) joined by a steel bar; consistent bar masses."""
    gx, gy, gz = np.linspace(0.09, 0.12, 4), np.linspace(-0.02, 0.02, 3), np.linspace(0.006, 0.012, 2)
    grid = np.array([(i, j, k) for i in range(4) for j in range(3) for k in range(2)])
    xyz = np.array([[gx[i], gy[j], gz[k]] for i, j, k in grid]).T
    nn = grid.shape[0]
    n = 3 * nn
    K = np.zeros((n, n))
    M = np.zeros((n, n))
    E, rho, area = 2.1e11, 7850.0, 1e-5
    for a in range(nn):
        for b in range(a + 1, nn):
            if np.abs(grid[a] - grid[b]).max() > 1:
                continue
            d = xyz[:, b] - xyz[:, a]
            L = np.linalg.norm(d)
            e = np.outer(d, d) / L**2
            ia, ib = slice(3 * a, 3 * a + 3), slice(3 * b, 3 * b + 3)
            k = E * area / L
            K[ia, ia] += k * e
            K[ib, ib] += k * e
            K[ia, ib] -= k * e
            K[ib, ia] -= k * e
            m = rho * area * L / 6
            for s, t, f in ((ia, ia, 2), (ib, ib, 2), (ia, ib, 1), (ib, ia, 1)):
                M[s, t] += f * m * np.eye(3)
    K, M = sps.csr_matrix(K), sps.csr_matrix(M)
    labels = np.arange(nn) + LABEL0
    X, Y, Z = xyz
    bottom = np.flatnonzero(np.abs(Z - 0.006) < 1e-12)
    contact = labels[bottom[[0, -1]]]
    mount = [3 * a + d for a in (0, 4, nn - 1) for d in range(3)]  # three nodes not on a line: no rigid mode left
    Km = sps.csr_matrix((np.ones(9), (mount, mount)), shape=(n, n))
    j = 3 * (nn // 2)  # x DOF of a middle node
    Kx = sps.csr_matrix(([1.0], ([j], [j])), shape=(n, n))
    return dict(M=M, K=K, springs={"mount": Km, "tie_x": Kx}, labels=labels, xyz=xyz, contact=contact)


@pytest.fixture(scope="module")
def block():
    return _block()


def _rotation(labels, xyz):
    """T with u_xyz = T u_rtz, written out independently of the importer."""
    n = 3 * labels.size
    T = np.zeros((n, n))
    for k in range(labels.size):
        t = math.atan2(xyz[1, k], xyz[0, k])
        c, s = math.cos(t), math.sin(t)
        T[3 * k : 3 * k + 3, 3 * k : 3 * k + 3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    return sps.csr_matrix(T)


def _write(folder, block, *, cylindrical=False, perm=None, mutate=None, springs=True, damping=None):
    """Write the block in the Matrix Market layout; returns the [stationary] table.

    cylindrical : rotate to r, theta, z (nodes as node,r,theta,z and DOFs r/theta/z)
    perm : file index of each DOF (a permutation), to test the index mapping
    mutate : callable(dict of matrices) -> None, to break things
    """
    folder.mkdir(parents=True, exist_ok=True)
    labels, xyz = block["labels"], block["xyz"]
    mats = {"M": block["M"], "K": block["K"], **{f"K_{k}": v for k, v in block["springs"].items()}}
    if cylindrical:
        T = _rotation(labels, xyz)
        mats = {k: (T.T @ v @ T).tocsr() for k, v in mats.items()}
    n = 3 * labels.size
    perm = np.arange(n) if perm is None else np.asarray(perm)
    P = sps.csr_matrix((np.ones(n), (perm, np.arange(n))), shape=(n, n))  # file index = perm[internal]
    mats = {k: (P @ v @ P.T).tocsr() for k, v in mats.items()}
    if mutate is not None:
        mutate(mats)
    for k, v in mats.items():
        scipy.io.mmwrite(str(folder / f"{k}.mtx"), v, precision=17, symmetry="general")
    dirs = ("r", "theta", "z") if cylindrical else ("x", "y", "z")
    with open(folder / "nodes.csv", "w") as fh:
        if cylindrical:
            fh.write("node,r,theta,z\n")
            for lab, (x, y, z) in zip(labels, xyz.T):
                fh.write(f"{lab},{math.hypot(x, y)!r},{math.atan2(y, x)!r},{float(z)!r}\n")
        else:
            fh.write("node,x,y,z\n")
            for lab, (x, y, z) in zip(labels, xyz.T):
                fh.write(f"{lab},{float(x)!r},{float(y)!r},{float(z)!r}\n")
    rows = sorted((int(perm[3 * k + d]), int(lab), dirs[d]) for k, lab in enumerate(labels) for d in range(3))
    with open(folder / "dofs.csv", "w") as fh:
        fh.write("index,node,direction\n")
        fh.writelines(f"{i},{nd},{d}\n" for i, nd, d in rows)
    with open(folder / "contacts.csv", "w") as fh:
        fh.write("node,side,pad\n")
        fh.writelines(f"{nd},1,pad_outer\n" for nd in block["contact"])
    table = dict(mass="M.mtx", stiffness="K.mtx", nodes="nodes.csv", dofs="dofs.csv", contacts="contacts.csv")
    if springs:
        table["springs"] = {"mount": {"matrix": "K_mount.mtx", "value": 2e6}, "tie_x": {"matrix": "K_tie_x.mtx", "value": 5e5, "unit": "N/m", "description": "x tie"}}
    if damping is not None:
        table["damping"] = damping
    return table


def _eig(model: StationaryModel) -> np.ndarray:
    return scipy.linalg.eigh(model.stiffness_matrix().toarray(), model.mass.toarray(), eigvals_only=True)


def _same(a: sps.spmatrix, b: sps.spmatrix) -> bool:
    return a.shape == b.shape and (sps.csr_matrix(a) != sps.csr_matrix(b)).nnz == 0


def _hand_model() -> StationaryModel:
    """A reduced-looking model: 2 contact nodes x 3 DOFs + 2 modal coordinates, components."""
    rng = np.random.default_rng(3)
    n = 8
    A = rng.standard_normal((n, n))
    M = A @ A.T + n * np.eye(n)
    B = rng.standard_normal((n, n))
    K = 1e6 * (B @ B.T)
    K[np.abs(K) < 1e5] = 0.0
    S = np.zeros((n, n))
    S[2, 2] = S[5, 5] = 1.0
    S[2, 5] = S[5, 2] = -1.0
    nodes = Nodes([7, 9, 11], [0.1, 0.11, 0.12], [0.0, 0.3, -0.2], [0.006, 0.006, 0.02])
    C = 1e-3 * M + 1e-7 * K
    return StationaryModel(
        M,
        K,
        (spring("pad_inboard_z", 3.3e6, S, "N/m", "between \"inboard\" pads, z"), spring("k2", 0.0, np.diag([0, 0, 0, 0, 0, 0, 1.0, 0]), "N m/rad")),
        Damping(kind="matrix", matrix=C),
        nodes,
        [7, 7, 7, 9, 9, 9, -1, -1],
        ("r", "theta", "z", "r", "theta", "z", "q", "q"),
        Contacts([7, 9], [1, -1], ("pad one", "pad,two")),
        dof_component=("pad_in",) * 3 + ("pad_out",) * 3 + ("modal",) * 2,
        name='reduced "test"',
    )


# ------------------------------------------------------------------------------ round trip
def test_export_import_round_trip_is_exact(tmp_path, block):
    first = load_stationary(_write(tmp_path / "src", block, damping={"kind": "rayleigh", "alpha": 1.5, "beta": 2e-7}), tmp_path / "src")
    toml = export_stationary(first, tmp_path / "out")
    assert toml.name == "stationary.toml"
    assert not [p for p in (tmp_path / "out").iterdir() if p.name.startswith(".tmp")]
    again = load_stationary_file(toml)
    assert _same(first.mass, again.mass) and _same(first.K0, again.K0)
    assert [(s.name, s.value, s.unit, s.description) for s in first.springs] == [(s.name, s.value, s.unit, s.description) for s in again.springs]
    assert all(_same(a.matrix, b.matrix) for a, b in zip(first.springs, again.springs))
    assert again.damping == first.damping
    assert np.array_equal(first.dof_node, again.dof_node) and first.dof_direction == again.dof_direction
    for f in ("ids", "r", "theta", "z"):
        assert np.array_equal(getattr(first.nodes, f), getattr(again.nodes, f))
    assert np.array_equal(first.contacts.nodes, again.contacts.nodes) and first.contacts.pad == again.contacts.pad
    assert np.array_equal(_eig(first), _eig(again))
    # exporting over an existing export replaces it
    export_stationary(again, tmp_path / "out")
    assert np.array_equal(_eig(load_stationary_file(toml)), _eig(first))


def test_round_trip_of_a_model_with_modal_coordinates_and_awkward_names(tmp_path):
    model = _hand_model()
    again = load_stationary_file(export_stationary(model, tmp_path))
    assert _same(model.mass, again.mass) and _same(model.K0, again.K0)
    assert _same(model.damping.matrix, again.damping.matrix) and again.damping.kind == "matrix"
    assert again.spring_names == model.spring_names and again.name == model.name
    assert again.dof_component == model.dof_component and again.contacts.pad == model.contacts.pad
    assert np.array_equal(again.dof_node, model.dof_node) and again.dof_direction == model.dof_direction
    assert np.array_equal(_eig(model), _eig(again))


# ------------------------------------------------------------------------------ x, y, z
def test_xyz_input_gives_the_same_model_as_rtz_input(tmp_path, block):
    n = 3 * block["labels"].size
    perm = np.random.default_rng(0).permutation(n)  # file indices scrambled
    cart = load_stationary(_write(tmp_path / "xyz", block, perm=perm), tmp_path / "xyz")
    cyl = load_stationary(_write(tmp_path / "rtz", block, cylindrical=True, perm=perm), tmp_path / "rtz")
    assert cart.dof_direction == cyl.dof_direction and set(cart.dof_direction) == {"r", "theta", "z"}
    scale = abs(cyl.K0).max()
    assert abs(cart.K0 - cyl.K0).max() < 1e-12 * scale
    assert abs(cart.mass - cyl.mass).max() < 1e-12 * abs(cyl.mass).max()
    assert abs(cart.spring("tie_x").matrix - cyl.spring("tie_x").matrix).max() < 1e-14
    a, b = _eig(cart), _eig(cyl)
    assert np.allclose(a, b, rtol=1e-10)
    # contact DOFs: the file index of node's x becomes its r, y its theta
    for d, name in zip(cart.contact_dofs(), ("r", "theta", "z")):
        assert [cart.dof_direction[i] for i in d] == [name] * d.size
        k = [int(np.flatnonzero(block["labels"] == nd)[0]) for nd in cart.contacts.nodes]
        assert np.array_equal(d, perm[[3 * kk + "xyz".index({"r": "x", "theta": "y", "z": "z"}[name]) for kk in k]])


def test_rotated_stiffness_has_the_rigid_body_modes_in_cylindrical_components(tmp_path, block):
    model = load_stationary(_write(tmp_path, block, springs=False), tmp_path)
    idx = model.nodes.index(model.dof_node)
    r, theta = model.nodes.r[idx], model.nodes.theta[idx]
    d = np.array(model.dof_direction)
    # rigid translation along global x: u_r = cos(theta), u_theta = -sin(theta)
    ux = np.where(d == "r", np.cos(theta), np.where(d == "theta", -np.sin(theta), 0.0))
    # rigid rotation about the disc axis: u_theta = r
    rot = np.where(d == "theta", r, 0.0)
    K = model.K0
    scale = abs(K).max()
    for u in (ux, rot):
        assert np.abs(K @ u).max() < 1e-9 * scale * np.abs(u).max()
    wrong = np.where(d == "r", 1.0, 0.0)  # uniform radial expansion is not rigid
    assert np.abs(K @ wrong).max() > 1e-3 * scale * 0.1


def test_xyz_node_needs_all_three_dofs(tmp_path, block):
    table = _write(tmp_path, block, springs=False)
    dofs = (tmp_path / "dofs.csv").read_text()
    (tmp_path / "dofs.csv").write_text(dofs.replace(f",{LABEL0 + 4},y\n", f",{LABEL0 + 4},theta\n"))
    with pytest.raises(ParameterError, match=rf"dofs.csv line \d+: node {LABEL0 + 4} mixes x/y and r/theta"):
        load_stationary(table, tmp_path)
    (tmp_path / "dofs.csv").write_text(dofs.replace(f",{LABEL0 + 5},z\n", ",-1,q\n"))
    with pytest.raises(ParameterError, match=rf"dofs.csv line \d+: node {LABEL0 + 5} is given in x, y, z but has no 'z' DOF"):
        load_stationary(table, tmp_path)


# ------------------------------------------------------------------------------ refusals
def test_refuses_non_symmetric_stiffness(tmp_path, block):
    def skew(m):
        K = m["K"].tolil()
        K[3, 7] = K[3, 7] + 1e-3 * abs(m["K"]).max()
        m["K"] = K.tocsr()

    table = _write(tmp_path, block, mutate=skew)
    with pytest.raises(ParameterError, match=r"K.mtx: not symmetric: A\[3,7\].*row 3 \(node 102, 'x'\), column 7 \(node 103, 'y'\)"):
        load_stationary(table, tmp_path)
    # within the tolerance it is accepted and symmetrised
    table["symmetry_tolerance"] = 1e-2
    model = load_stationary(table, tmp_path)
    assert (model.K0 != model.K0.T).nnz == 0


def test_refuses_mass_that_is_not_positive_definite(tmp_path, block):
    def zero_mass(m):
        M = m["M"].tolil()
        M[5, :] = 0
        M[:, 5] = 0
        m["M"] = M.tocsr()

    table = _write(tmp_path / "a", block, mutate=zero_mass)
    with pytest.raises(ParameterError, match=r"M.mtx: the mass matrix is not positive definite at row 5 \(node 102, 'z'\)"):
        load_stationary(table, tmp_path / "a")

    def indefinite(m):  # positive diagonal, but not positive definite
        M = m["M"].tolil()
        M[0, 3] = M[3, 0] = 2 * math.sqrt(M[0, 0] * M[3, 3])
        m["M"] = M.tocsr()

    table = _write(tmp_path / "b", block, mutate=indefinite)
    for solver in ("auto", "splu"):
        with pytest.raises(ParameterError, match="M.mtx: the mass matrix is not positive definite"):
            load_stationary(table, tmp_path / "b", solver=solver)


def test_refuses_size_mismatch(tmp_path, block):
    def shrink(m):
        m["K"] = m["K"][:-3][:, :-3]

    table = _write(tmp_path, block, mutate=shrink)
    with pytest.raises(ParameterError, match="K.mtx: the matrix is 69 x 69 but dofs.csv lists 72 DOFs"):
        load_stationary(table, tmp_path)


def test_refuses_non_finite_entries(tmp_path, block):
    table = _write(tmp_path, block)
    text = (tmp_path / "M.mtx").read_text().splitlines()
    i = next(k for k, line in enumerate(text) if not line.startswith("%") and k > 0 and len(line.split()) == 3 and k > 3)
    row = int(text[i].split()[0]) - 1
    text[i] = " ".join(text[i].split()[:2] + ["nan"])
    (tmp_path / "M.mtx").write_text("\n".join(text) + "\n")
    with pytest.raises(ParameterError, match=rf"M.mtx: non-finite entry nan at row {row} "):
        load_stationary(table, tmp_path)


def test_refuses_contacts_without_their_dofs(tmp_path, block):
    table = _write(tmp_path, block)
    good = (tmp_path / "contacts.csv").read_text()
    (tmp_path / "contacts.csv").write_text(good + "999,-1,pad_inner\n")
    with pytest.raises(ParameterError, match="contacts.csv line 4: contact node 999 is not in nodes.csv"):
        load_stationary(table, tmp_path)
    # a node of the table with no DOFs at all
    (tmp_path / "nodes.csv").write_text((tmp_path / "nodes.csv").read_text() + "999,0.1,0.0,0.006\n")
    with pytest.raises(ParameterError, match=r"contacts.csv line 4: contact node 999 has no DOFs in the DOF map \(dofs.csv\)"):
        load_stationary(table, tmp_path)
    # a contact node lacking its theta DOF (given in r, theta, z)
    nd = int(block["contact"][0])
    cyl = _write(tmp_path / "c", block, cylindrical=True, springs=False)
    k = 3 * (nd - LABEL0) + 1
    keep = np.setdiff1d(np.arange(3 * block["labels"].size), [k])
    for name in ("M", "K"):
        A = scipy.io.mmread(str(tmp_path / "c" / f"{name}.mtx")).tocsr()[keep][:, keep]
        scipy.io.mmwrite(str(tmp_path / "c" / f"{name}.mtx"), A, precision=17)
    lines = (tmp_path / "c" / "dofs.csv").read_text().splitlines()
    rows = [l.split(",") for l in lines[1:] if l.split(",")[0] != str(k)]
    (tmp_path / "c" / "dofs.csv").write_text("index,node,direction\n" + "".join(f"{i},{r[1]},{r[2]}\n" for i, r in enumerate(rows)))
    with pytest.raises(ParameterError, match=rf"contacts.csv line 2: contact node {nd} has no 'theta' DOF"):
        load_stationary(cyl, tmp_path / "c")


def test_refuses_missing_files_and_unknown_keys(tmp_path, block):
    table = _write(tmp_path, block)
    with pytest.raises(ConfigError, match=r"\[stationary\] stiffness = 'K2.mtx': file .*K2.mtx not found"):
        load_stationary({**table, "stiffness": "K2.mtx"}, tmp_path)
    with pytest.raises(ConfigError, match=r"unknown key 'stifness' \(did you mean 'stiffness'\?\)"):
        load_stationary({**table, "stifness": "K.mtx"}, tmp_path)
    bad = dict(table)
    bad["springs"] = {"mount": {"matrix": "K_mount.mtx", "vaule": 1.0}}
    with pytest.raises(ConfigError, match=r"\[stationary.springs.mount\]: unknown key 'vaule' \(did you mean 'value'\?\)"):
        load_stationary(bad, tmp_path)
    bad["springs"] = {"mount z": {"matrix": "K_mount.mtx", "value": 1.0}}  # a spring names a model parameter
    with pytest.raises(ConfigError, match=r"\[stationary.springs.mount z\]: the spring name must be an identifier"):
        load_stationary(bad, tmp_path)
    with pytest.raises(ConfigError, match=r"format = 'matrixmarket' is not one of .*did you mean 'matrix_market'"):
        load_stationary({**table, "format": "matrixmarket"}, tmp_path)
    with pytest.raises(ConfigError, match="missing key 'contacts'"):
        load_stationary({k: v for k, v in table.items() if k != "contacts"}, tmp_path)
    with pytest.raises(ConfigError, match="not found"):
        load_stationary_file(tmp_path / "nope.toml")
    with pytest.raises(ConfigError, match=r"\[stationary.damping\]: unknown key 'ration' \(did you mean 'ratio'\?\)"):
        load_stationary({**table, "damping": {"kind": "modal", "ration": 0.01}}, tmp_path)


def test_refuses_bad_csv_rows(tmp_path, block):
    table = _write(tmp_path, block)
    dofs = (tmp_path / "dofs.csv").read_text()
    (tmp_path / "dofs.csv").write_text(dofs.replace(",x\n", ",X-dir\n", 1))
    with pytest.raises(ParameterError, match=r"dofs.csv line 2: direction 'x-dir' is not one of"):
        load_stationary(table, tmp_path)
    lines = dofs.splitlines()
    lines[2] = "0" + lines[2][lines[2].index(","):]
    (tmp_path / "dofs.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(ParameterError, match="dofs.csv line 3: index 0 is listed twice"):
        load_stationary(table, tmp_path)
    (tmp_path / "dofs.csv").write_text(dofs)
    (tmp_path / "nodes.csv").write_text((tmp_path / "nodes.csv").read_text().replace("node,x,y,z", "node,x,y,zz"))
    with pytest.raises(ParameterError, match="nodes.csv line 1: expected the header node,r,theta,z or node,x,y,z"):
        load_stationary(table, tmp_path)
    shutil.copy(tmp_path / "contacts.csv", tmp_path / "c.csv")
    (tmp_path / "contacts.csv").write_text("node,side,pad\n105,2,pad_outer\n")
    with pytest.raises(ParameterError):
        load_stationary(table, tmp_path)


def test_damping_matrix_file(tmp_path, block):
    table = _write(tmp_path, block, springs=False, damping="C.mtx")
    C = (1e-3 * block["M"] + 1e-7 * block["K"]).tocsr()
    scipy.io.mmwrite(str(tmp_path / "C.mtx"), C, precision=17, symmetry="general")
    model = load_stationary(table, tmp_path)
    assert model.damping.kind == "matrix"
    assert abs(model.damping.matrix - (1e-3 * model.mass + 1e-7 * model.K0)).max() < 1e-12 * abs(model.damping.matrix).max()
    assert load_stationary(_write(tmp_path / "d", block, springs=False), tmp_path / "d").damping == Damping()  # default: modal 0.1 %


def test_components_from_the_dof_or_node_table(tmp_path, block):
    table = _write(tmp_path, block, springs=False)
    nodes = (tmp_path / "nodes.csv").read_text().splitlines()
    (tmp_path / "nodes.csv").write_text("\n".join([nodes[0] + ",component"] + [l + ",calliper" for l in nodes[1:]]) + "\n")
    model = load_stationary(table, tmp_path)
    assert set(model.dof_component) == {"calliper"}


# ------------------------------------------------------------------------------ Abaqus
def _abaqus_lines(block, A, triangle="lower"):
    """Abaqus *MATRIX OUTPUT, FORMAT=MATRIX INPUT lines of the Cartesian matrix A."""
    C = sps.coo_matrix(A)
    labels = block["labels"]
    out = []
    for i, j, v in zip(C.row, C.col, C.data):
        if (triangle == "lower" and i < j) or (triangle == "upper" and i > j):
            continue
        out.append(f"{labels[i // 3]},{i % 3 + 1}, {labels[j // 3]},{j % 3 + 1},  {v:.15e}")
    return "\n".join(out) + "\n"


def _write_abaqus(folder, block, triangle="lower"):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "job_STIF1.mtx").write_text(_abaqus_lines(block, block["K"], triangle))
    (folder / "job_MASS1.mtx").write_text(_abaqus_lines(block, block["M"], triangle))
    (folder / "job_mount.mtx").write_text(_abaqus_lines(block, block["springs"]["mount"], triangle))
    (folder / "job_tie.mtx").write_text(_abaqus_lines(block, block["springs"]["tie_x"], triangle))
    with open(folder / "nodes.csv", "w") as fh:
        fh.write("node,x,y,z\n")
        for lab, (x, y, z) in zip(block["labels"], block["xyz"].T):
            fh.write(f"{lab},{float(x)!r},{float(y)!r},{float(z)!r}\n")
    with open(folder / "contacts.csv", "w") as fh:
        fh.write("node,side,pad\n")
        fh.writelines(f"{nd},1,pad_outer\n" for nd in block["contact"])
    return dict(
        format="abaqus",
        mass="job_MASS1.mtx",
        stiffness="job_STIF1.mtx",
        nodes="nodes.csv",
        contacts="contacts.csv",
        springs={"mount": {"matrix": "job_mount.mtx", "value": 2e6}, "tie_x": {"matrix": "job_tie.mtx", "value": 5e5}},
    )


@pytest.mark.parametrize("triangle", ["lower", "upper", "square"])
def test_abaqus_matrix_input_format(tmp_path, block, triangle):
    ref = load_stationary(_write(tmp_path / "mm", block), tmp_path / "mm")
    table = _write_abaqus(tmp_path / "abq", block, triangle)
    text = (tmp_path / "abq" / "job_STIF1.mtx").read_text()
    assert text.splitlines()[0].count(",") == 4
    model = load_stationary(table, tmp_path / "abq")
    # DOF map: sorted by node label then DOF 1, 2, 3 = x, y, z -> r, theta, z
    assert np.array_equal(model.dof_node, np.repeat(block["labels"], 3))
    assert model.dof_direction == ("r", "theta", "z") * block["labels"].size
    # 16 significant digits in the text: the small eigenvalues move by ~eps * cond
    assert np.allclose(_eig(model), _eig(ref), rtol=1e-8)
    assert abs(model.K0 - ref.K0).max() < 1e-13 * abs(ref.K0).max()
    assert np.array_equal(model.contact_dofs()[2], ref.contact_dofs()[2])


def test_abaqus_coordinate_format_with_a_dof_map(tmp_path, block):
    folder = tmp_path
    table = _write(folder, block, springs=False)  # writes nodes/dofs/contacts (x, y, z)
    for name, A in (("STIF", block["K"]), ("MASS", block["M"])):
        C = sps.triu(A).tocoo()  # upper triangle, 1-based equation numbers
        (folder / f"job_{name}2.mtx").write_text("".join(f"{i + 1},{j + 1},{v:.15e}\n" for i, j, v in zip(C.row, C.col, C.data)))
    parsed = read_abaqus_matrix(folder / "job_STIF2.mtx")
    assert parsed["kind"] == "coordinate"
    ref = load_stationary(table, folder)
    model = load_stationary({**table, "format": "abaqus", "mass": "job_MASS2.mtx", "stiffness": "job_STIF2.mtx"}, folder)
    assert abs(model.K0 - ref.K0).max() < 1e-13 * abs(ref.K0).max()
    assert abs(model.mass - ref.mass).max() < 1e-13 * abs(ref.mass).max()
    with pytest.raises(ConfigError, match="FORMAT=COORDINATE.*give 'dofs'"):
        load_stationary({k: v for k, v in table.items() if k != "dofs"} | {"format": "abaqus", "mass": "job_MASS2.mtx", "stiffness": "job_STIF2.mtx"}, folder)


def test_abaqus_refusals(tmp_path, block):
    table = _write_abaqus(tmp_path, block)
    stif = tmp_path / "job_STIF1.mtx"
    good = stif.read_text()
    stif.write_text(good + "101,4, 101,4,  1.0e+00\n")
    n_lines = good.count("\n") + 1
    with pytest.raises(ParameterError, match=rf"job_STIF1.mtx line {n_lines}: DOF 4 of node 101 is a rotation"):
        load_stationary(table, tmp_path)
    stif.write_text(good + "-3,1, -3,1,  1.0e+00\n")
    with pytest.raises(ParameterError, match=rf"line {n_lines}: node -3 is an Abaqus internal node"):
        load_stationary(table, tmp_path)
    stif.write_text(good + "101,1, 124,3,  1.0e+00\n")  # one upper-triangle entry (nodes not coupled) among lower ones
    with pytest.raises(ParameterError, match=rf"job_STIF1.mtx line {n_lines}: entries lie above and below the diagonal"):
        load_stationary(table, tmp_path)
    first = good.splitlines()[0]
    stif.write_text(good + first + "\n")
    with pytest.raises(ParameterError, match=rf"line {n_lines}: entry at .* repeats line 1"):
        load_stationary(table, tmp_path)
    stif.write_text(good.replace(first, first.rsplit(",", 1)[0] + ", nan", 1))
    with pytest.raises(ParameterError, match="job_STIF1.mtx line 1: non-finite entry"):
        load_stationary(table, tmp_path)
    stif.write_text(good)
    (tmp_path / "job_mount.mtx").write_text("999,1, 999,1, 1.0\n")
    with pytest.raises(ParameterError, match="job_mount.mtx line 1: node 999 DOF 1 is not a DOF of the mass and stiffness"):
        load_stationary(table, tmp_path)
    with pytest.raises(ConfigError, match="dofs: not used with 5-column Abaqus files"):
        load_stationary({**table, "dofs": "nodes.csv"}, tmp_path)

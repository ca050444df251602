"""Import of a complete finite-element brake (squeal.model.fe_brake): the TU Berlin M0 benchmark and synthetic models.

The TU Berlin example is checked against its README (sizes, patterns, entry counts), against
sums formed directly from ``scipy.io.loadmat`` of its files, and against the published eigenvalues
at Omega = 4 pi (shift-invert Arnoldi near a few of them: a smoke test of the import, not the
region solver). A small synthetic model (6 DOFs) is written to tmp_path in every format read
(.mat, Matrix Market, Abaqus 5- and 3-column) and every refusal is provoked on it.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest
import scipy.io
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from squeal.errors import ConfigError, ParameterError
from squeal.model.fe_brake import KEYS, OUTPUT_KEYS, PARAMETER_KEYS, TERM_KEYS, fe_brake_from_table, load_fe_brake
from squeal.model.fe_matrices import matrix_pattern
from squeal.stationary.formats.matrix_market import matrix_market_bytes

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "tu-berlin-m0.toml"
DATA = ROOT / "examples" / "tu-berlin-m0"
OMEGA = 4 * math.pi

#: examples/tu-berlin-m0/README.md: file, matrix, pattern, nnz.
README_TABLE = [
    ("BMLL00.mat", "M", "symmetric", 93207),
    ("BDLL00.mat", "C", "symmetric", 5683),
    ("BYLL00.mat", "C", "skew-symmetric", 66643),
    ("BDIWLL00.mat", "C", "symmetric", 5683),
    ("BHLL00.mat", "C", "symmetric", 23885),
    ("BKLL00.mat", "K", "symmetric", 280845),
    ("BKQLL00.mat", "K", "general", 21646),
    ("BWLL00.mat", "K", "symmetric", 280871),
]


@pytest.fixture(scope="module")
def m0():
    return load_fe_brake(EXAMPLE)


def _loadmat(name: str) -> sps.csr_matrix:
    data = scipy.io.loadmat(DATA / name)
    (key,) = [k for k in data if not k.startswith("__")]
    return sps.csr_matrix(data[key])


# ------------------------------------------------------------------------------ TU Berlin M0
def test_tu_berlin_m0_terms_as_in_its_readme(m0):
    assert m0.n == 4669 and m0.name == "TU Berlin M0"
    assert [(t.file.name, t.matrix, t.pattern, t.nnz) for t in m0.terms] == README_TABLE
    assert (len(m0.system.M), len(m0.system.C), len(m0.system.K)) == (1, 4, 3)
    for op in (m0.system.M, m0.system.C, m0.system.K):
        assert all(sps.isspmatrix_csr(A) and A.shape == (4669, 4669) for A in op.matrices)  # kept sparse
    omega = m0.parameter("Omega")
    assert (omega.value, omega.lower, omega.upper, omega.unit) == (4 * math.pi, 2 * math.pi, 8 * math.pi, "rad/s")
    assert m0.system.parameter_names == ("friction_scale",)  # Omega is the operating point's
    assert m0.nominal_values == {"Omega": 4 * math.pi, "friction_scale": 1.0}
    assert m0.system.labels[0] == "dof 0" and m0.nodes is None and m0.dofs is None


def test_tu_berlin_m0_coefficients_at_4pi(m0):
    values = m0.point().parameter_values()
    assert values["Omega"] == OMEGA
    w_ref, f_ref = 1.0, 1600.0
    assert np.allclose(m0.system.M.weights(values), [1.0], rtol=1e-15)
    assert np.allclose(m0.system.C.weights(values),
                       [1.0, OMEGA / w_ref, w_ref / OMEGA - 1.0, 1.0 / (2 * math.pi * f_ref)], rtol=1e-15)
    assert np.allclose(m0.system.K.weights(values), [1.0, 1.0, (OMEGA / w_ref) ** 2 - 1.0], rtol=1e-15)
    # the friction scale multiplies exactly DR and KR
    off = m0.point({"friction_scale": 0.0}).parameter_values()
    assert np.flatnonzero(np.asarray(m0.system.C.weights(off)) == 0).tolist() == [2]
    assert np.flatnonzero(np.asarray(m0.system.K.weights(off)) == 0).tolist() == [1]


def test_tu_berlin_m0_assembly_equals_the_sums_of_the_files(m0):
    """Independent of the importer: the README's formulas on scipy.io.loadmat of the eight files."""
    A = {name[:-6]: _loadmat(name) for name, *_ in README_TABLE}
    D = A["BDLL"] + A["BYLL"] * OMEGA + A["BDIWLL"] * (1 / OMEGA - 1) + A["BHLL"] / (2 * np.pi * 1600)
    K = A["BKLL"] + A["BKQLL"] + A["BWLL"] * (OMEGA**2 - 1)
    M_, D_, K_ = m0.matrices()
    assert sps.issparse(M_) and sps.issparse(D_) and sps.issparse(K_)
    assert (M_ != A["BMLL"]).nnz == 0  # the mass matrix unchanged
    for X, Y in ((D_, D), (K_, K)):
        assert abs(X - Y).max() <= 1e-14 * abs(Y).max()


#: Published eigenvalues at Omega = 4 pi (BrakeSqueal0.1, examples/tu-berlin-m0/README.md), as printed there.
PUBLISHED = {
    "1.192e+02 2.626e+04": 119.2 + 26258j,
    "7.483e+01 1.740e+04": 74.83 + 17400j,
    "5.474e+00 4.932e+03": 5.474 + 4932j,
    "9.587e-05 5.131e+03": 9.587e-5 + 5131j,
    "-1.122e+00 1.409e+03": -1.122 + 1409j,
    "-2.367e+00 4.038e+03": -2.367 + 4038j,
}


def _eigs_near(M, D, K, sigma: complex, k: int = 4):
    """Eigenvalues of the companion pencil ([[0, I], [-K, -D]], [[I, 0], [0, M]]) nearest *sigma*.

    Shift-invert Arnoldi (ARPACK): (A - sigma B)^{-1} B applied through one sparse LU of
    P(sigma) = sigma^2 M + sigma D + K (the Schur complement of A - sigma B), not of the 2n pencil.
    """
    n = M.shape[0]
    lu = spla.splu(sps.csc_matrix(sigma**2 * M + sigma * D + K), permc_spec="MMD_AT_PLUS_A")

    def apply(x):  # (A - sigma B) [u; v] = [x1; M x2]  ->  u = -P^{-1} (M x2 + (D + sigma M) x1), v = x1 + sigma u
        x1, y2 = x[:n], M @ x[n:]
        u = -lu.solve(y2 + D @ x1 + sigma * (M @ x1))
        return np.concatenate([u, x1 + sigma * u])

    op = spla.LinearOperator((2 * n, 2 * n), matvec=apply, dtype=complex)
    v0 = np.random.default_rng(0).standard_normal(2 * n) + 0j
    nu, X = spla.eigs(op, k=k, which="LM", ncv=24, v0=v0, tol=1e-13)
    return sigma + 1.0 / nu, X[:n]


def test_tu_berlin_m0_published_eigenvalues_at_4pi(m0):
    """Each published eigenvalue found to 4 significant digits in real and imaginary part, backward error small."""
    M, D, K = (sps.csr_matrix(X) for X in m0.matrices())
    absM, absD, absK = abs(M), abs(D), abs(K)
    found = {}
    for sigma in (5030j, 17400j, 26258j, 1409j):
        lam, X = _eigs_near(M, D, K, sigma)
        for mu, x in zip(lam, X.T):
            r = (mu**2 * (M @ x) + mu * (D @ x) + K @ x)
            scale = (abs(mu) ** 2 * (absM @ abs(x)) + abs(mu) * (absD @ abs(x)) + absK @ abs(x))
            found[f"{mu.real:.3e} {mu.imag:.3e}"] = (mu, float(abs(r).max() / scale.max()))
    for text, published in PUBLISHED.items():
        assert text in found, (text, sorted(found))
        assert found[text][1] < 1e-10
        assert abs(found[text][0] - published) < 1e-3 * abs(published)


# ------------------------------------------------------------------------------ a synthetic model
N = 6


def _synthetic():
    """M SPD, D1 symmetric, G skew, K symmetric positive definite, F non-symmetric (6 DOFs)."""
    rng = np.random.default_rng(1)
    L = np.eye(N) + 0.1 * np.tril(rng.standard_normal((N, N)), -1)
    M = L @ L.T
    K = 1e4 * (2 * np.eye(N) - np.eye(N, k=1) - np.eye(N, k=-1))
    D1 = 1e-3 * K
    G = np.triu(rng.standard_normal((N, N)), 1)
    G = G - G.T
    F = np.zeros((N, N))
    F[0, 3], F[2, 5], F[4, 1] = 10.0, -7.0, 3.0
    return {"M": M, "D1": D1, "G": G, "K": K, "F": F}


def _toml(terms: list[dict], extra: str = "", parameters: str | None = None) -> str:
    if parameters is None:
        parameters = ('[fe_brake.parameters.Omega]\nunit = "rad/s"\nnominal = 10.0\nrange = [-100.0, 100.0]\n'
                      '[fe_brake.parameters.mu]\nunit = "1"\nnominal = 0.4\nrange = [0.0, 1.0]\n')
    out = ['[fe_brake]\nname = "synthetic"\n' + extra, "[fe_brake.constants]\nOmega_ref = 2.0\n", parameters]
    for t in terms:
        out.append("[[fe_brake.terms]]\n" + "".join(f"{k} = {json.dumps(v)}\n" for k, v in t.items()))
    return "\n".join(out)


STANDARD = [
    dict(matrix="M", file="M.mtx"),
    dict(matrix="D", file="D1.mtx"),
    dict(matrix="C", file="G.mtx", coefficient="Omega / Omega_ref", pattern="skew-symmetric"),
    dict(matrix="K", file="K.mtx"),
    dict(matrix="K", file="F.mtx", coefficient="mu * direction(Omega)", pattern="general"),
]


@pytest.fixture()
def model(tmp_path):
    mats = _synthetic()
    for name, A in mats.items():
        (tmp_path / f"{name}.mtx").write_bytes(matrix_market_bytes(sps.csr_matrix(A)))
    scipy.io.savemat(tmp_path / "all.mat", {"M": mats["M"], "K": sps.csc_matrix(mats["K"])})

    def write(terms=STANDARD, extra="", parameters=None, name="model.toml"):
        path = tmp_path / name
        path.write_text(_toml(terms, extra, parameters), encoding="utf-8")
        return path

    return tmp_path, mats, write


def _expected(mats, omega, mu):
    return mats["M"], mats["D1"] + omega / 2.0 * mats["G"], mats["K"] + mu * mats["F"]


def test_matrix_market_model(model):
    _, mats, write = model
    brake = load_fe_brake(write())
    assert brake.n == N and [t.pattern for t in brake.terms] == ["symmetric", "symmetric", "skew-symmetric", "symmetric", "general"]
    assert [t.matrix for t in brake.terms] == ["M", "C", "C", "K", "K"]  # D is the velocity matrix C
    for omega, mu in ((10.0, 0.4), (-3.0, 0.7)):
        got = brake.matrices({"Omega": omega, "mu": mu})
        # direction(Omega) = sign: the friction term changes sign with the sense of rotation
        for X, Y in zip(got, _expected(mats, omega, mu * np.sign(omega))):
            assert np.allclose(X.toarray(), Y, rtol=0, atol=1e-12 * abs(Y).max())
    pt = brake.point()
    assert (pt.mu, pt.omega, pt.values) == (0.4, 10.0, ())
    with pytest.raises(ParameterError, match=r"Omega must be in \[-100, 100\] rad/s but found 200"):
        brake.point({"Omega": 200.0})


def test_mat_model_with_variables_and_dense_arrays(model):
    folder, mats, write = model
    scipy.io.savemat(folder / "one.mat", {"G": mats["G"]})
    terms = [dict(matrix="M", file="all.mat", variable="M"), dict(matrix="K", file="all.mat", variable="K"),
             dict(matrix="D", file="one.mat", coefficient="Omega", name="gyro")]
    brake = load_fe_brake(write(terms))
    assert [t.name for t in brake.terms] == ["M", "K", "gyro"]
    M, D, K = brake.matrices()
    assert np.array_equal(M.toarray(), mats["M"]) and np.array_equal(K.toarray(), mats["K"])
    assert np.allclose(D.toarray(), 10.0 * mats["G"], rtol=1e-15)


def _abaqus_5(path: Path, A: np.ndarray, nodes, full: bool) -> None:
    """FORMAT=MATRIX INPUT lines: row node, row DOF, column node, column DOF, value (lower triangle unless *full*)."""
    C = sps.coo_matrix(A if full else np.tril(A))
    path.write_text("*MATRIX, TYPE=STIFFNESS\n" + "".join(
        f"{nodes[i // 3]}, {i % 3 + 1}, {nodes[j // 3]}, {j % 3 + 1}, {v:.17e}\n" for i, j, v in zip(C.row, C.col, C.data)))


def test_abaqus_model_with_node_and_dof_labels(model):
    folder, mats, write = model
    # the files' node order (20, 10); the DOF map sorts by node label, then DOF. A triangle is a triangle
    # of the sorted order only when the files' order is sorted, so the symmetric M is written in full here
    labels = (20, 10)
    _abaqus_5(folder / "job_M.mtx", mats["M"], labels, full=True)
    _abaqus_5(folder / "job_K.mtx", mats["K"][np.ix_(np.r_[3:6, 0:3], np.r_[3:6, 0:3])], (10, 20), full=False)
    _abaqus_5(folder / "job_F.mtx", mats["F"], labels, full=True)
    (folder / "nodes.csv").write_text("node,x,y,z\n10,0.1,0,0\n20,0.12,0,0\n")
    terms = [dict(matrix="M", file="job_M.mtx", format="abaqus"), dict(matrix="K", file="job_K.mtx", format="abaqus"),
             dict(matrix="K", file="job_F.mtx", format="abaqus", coefficient="mu", pattern="general")]
    brake = load_fe_brake(write(terms, extra='[fe_brake.output]\nnodes = "nodes.csv"\n'))
    perm = np.r_[3:6, 0:3]  # rows of node 10 (the files' second node) first
    assert brake.system.labels[:4] == ("node 10, DOF 1", "node 10, DOF 2", "node 10, DOF 3", "node 20, DOF 1")
    assert brake.dofs.node.tolist() == [10, 10, 10, 20, 20, 20] and brake.dofs.direction == ("x", "y", "z") * 2
    assert brake.nodes.ids.tolist() == [10, 20]
    M, _, K = brake.matrices()
    assert np.allclose(M.toarray(), mats["M"][np.ix_(perm, perm)], rtol=1e-15, atol=0)
    assert np.allclose(K.toarray(), (mats["K"] + 0.4 * mats["F"])[np.ix_(perm, perm)], rtol=1e-15, atol=1e-12)
    # mixing labelled Abaqus files with index-numbered ones is refused
    with pytest.raises(ConfigError, match=r"#2 \(D, 'D1.mtx'\): 5-column Abaqus files .* every other term must then be such a file"):
        load_fe_brake(write(terms[:1] + [dict(matrix="D", file="D1.mtx")], name="mixed.toml"))


def test_abaqus_coordinate_files_with_a_dof_table(model):
    folder, mats, write = model
    for name in ("M", "K"):
        C = sps.coo_matrix(np.triu(mats[name]))
        (folder / f"c_{name}.mtx").write_text("".join(f"{i + 1},{j + 1},{v:.17e}\n" for i, j, v in zip(C.row, C.col, C.data)))
    (folder / "dofs.csv").write_text("index,node,direction\n" + "".join(f"{i},{1 + i // 3},{'xyz'[i % 3]}\n" for i in range(N)))
    (folder / "nodes.csv").write_text("node,x,y,z\n1,0.1,0,0\n2,0.12,0,0\n")
    terms = [dict(matrix="M", file="c_M.mtx", format="abaqus"), dict(matrix="K", file="c_K.mtx", format="abaqus")]
    brake = load_fe_brake(write(terms, extra='[fe_brake.output]\nnodes = "nodes.csv"\ndofs = "dofs.csv"\n'))
    assert brake.system.labels[4] == "node 2, 'y'" and brake.dofs.node.tolist() == [1, 1, 1, 2, 2, 2]
    M, _, K = brake.matrices()
    assert np.allclose(M.toarray(), mats["M"], rtol=1e-15, atol=0) and np.allclose(K.toarray(), mats["K"], rtol=1e-15)
    (folder / "nodes.csv").write_text("node,x,y,z\n1,0.1,0,0\n")
    with pytest.raises(ParameterError, match=r"DOF 3 \(node 2, 'x'\) is at node 2, which is not in nodes.csv"):
        load_fe_brake(write(terms, extra='[fe_brake.output]\nnodes = "nodes.csv"\ndofs = "dofs.csv"\n'))


def test_matrix_pattern():
    S = sps.csr_matrix(np.array([[2.0, 1.0], [1.0, 3.0]]))
    G = sps.csr_matrix(np.array([[0.0, 1.0], [-1.0, 0.0]]))
    assert [matrix_pattern(S), matrix_pattern(G), matrix_pattern(S + G), matrix_pattern(sps.csr_matrix((2, 2)))] == [
        "symmetric", "skew-symmetric", "general", "symmetric"]


# ------------------------------------------------------------------------------ refusals
def _replace(terms, k, **kw):
    out = [dict(t) for t in terms]
    out[k].update(kw)
    return out


REFUSALS = [
    # (what, terms, extra, parameters, error, message pattern)
    ("unknown key of [fe_brake]", STANDARD, "symetry_tolerance = 1e-6\n", None, ConfigError,
     r"model.toml: \[fe_brake\]: unknown key 'symetry_tolerance' \(did you mean 'symmetry_tolerance'\?\)"),
    ("unknown key of a term", _replace(STANDARD, 2, coeficient="Omega"), "", None, ConfigError,
     r"\[\[fe_brake.terms\]\] #3: unknown key 'coeficient' \(did you mean 'coefficient'\?\)"),
    ("unknown key of a parameter", STANDARD, "", '[fe_brake.parameters.Omega]\nunit = "rad/s"\nnomimal = 1.0\n', ConfigError,
     r"\[fe_brake.parameters.Omega\]: unknown key 'nomimal' \(did you mean 'nominal'\?\)"),
    ("unknown matrix", _replace(STANDARD, 1, matrix="B"), "", None, ConfigError, r"#2: matrix = 'B' is not one of \['M', 'D', 'C', 'K'\]"),
    ("file not found", _replace(STANDARD, 3, file="KK.mtx"), "", None, ConfigError,
     r"#4 \(K, 'KK.mtx'\) file = 'KK.mtx': file .*KK.mtx not found"),
    ("size mismatch", _replace(STANDARD, 3, file="small.mtx"), "", None, ParameterError,
     r"#4 \(K, 'small.mtx'\): the matrix is 5 x 5 but \[\[fe_brake.terms\]\] #1 \(M, 'M.mtx'\) is 6 x 6"),
    ("non-finite entry", _replace(STANDARD, 1, file="nan.mat"), "", None, ParameterError,
     r"#2 \(D, 'nan.mat'\): nan.mat: non-finite entry nan at row 1, column 2"),
    ("undeclared parameter", _replace(STANDARD, 2, coefficient="Omaga / Omega_ref"), "", None, ConfigError,
     r"#3 \(C, 'G.mtx'\): coefficient 'Omaga / Omega_ref' names undeclared parameter 'Omaga' \(did you mean 'Omega'\?\)"),
    ("malformed coefficient", _replace(STANDARD, 2, coefficient="Omega +* 2"), "", None, ConfigError,
     r"#3 \(C, 'G.mtx'\): coefficient 'Omega \+\* 2' is not an arithmetic expression"),
    ("a call that is not arithmetic", _replace(STANDARD, 2, coefficient="__import__('os')"), "", None, ConfigError,
     r"'__import__' is not an allowed function"),
    ("M not positive definite", _replace(STANDARD, 0, file="indefinite.mtx"), "", None, ParameterError,
     r"M \('indefinite.mtx'\) is not positive definite at the nominal values"),
    ("M not symmetric", _replace(STANDARD, 0, file="F.mtx"), "", None, ParameterError,
     r"M \('F.mtx'\) is not symmetric at the nominal values"),
    ("nominal outside its range", STANDARD, "",
     '[fe_brake.parameters.Omega]\nunit = "rad/s"\nnominal = 0.5\nrange = [1.0, 100.0]\n'
     '[fe_brake.parameters.mu]\nunit = "1"\nnominal = 0.4\n', ConfigError,
     r"\[fe_brake.parameters.Omega\]: nominal 0.5 rad/s is outside its range \[1, 100\]"),
    ("Omega not in rad/s", STANDARD, "", '[fe_brake.parameters.Omega]\nunit = "rpm"\nnominal = 10\n'
     '[fe_brake.parameters.mu]\nunit = "1"\nnominal = 0.4\n', ConfigError, r"unit must be 'rad/s' but found 'rpm'"),
    ("mu below 0", STANDARD, "", '[fe_brake.parameters.Omega]\nunit = "rad/s"\nnominal = 10\n'
     '[fe_brake.parameters.mu]\nunit = "1"\nnominal = 0.4\nrange = [-1, 1]\n', ConfigError,
     r"the friction coefficient mu must be >= 0 but the range starts at -1"),
    ("several .mat variables", [dict(matrix="M", file="all.mat")] + STANDARD[1:], "", None, ParameterError,
     r"#1 \(M, 'all.mat'\): all.mat: 2 matrices \['M', 'K'\]; name the one to use with variable"),
    ("unknown .mat variable", [dict(matrix="M", file="all.mat", variable="MM")] + STANDARD[1:], "", None, ParameterError,
     r"all.mat: no variable 'MM' \(did you mean 'M'\?\); the file holds \['M', 'K'\]"),
    ("declared pattern not found", _replace(STANDARD, 3, pattern="skew-symmetric"), "", None, ParameterError,
     r"#4 \(K, 'K.mtx'\): declared pattern = 'skew-symmetric' but the matrix is symmetric"),
    ("coefficient infinite at a range end", _replace(STANDARD, 2, coefficient="Omega_ref / (Omega - 100)"), "", None, ConfigError,
     r"#3 \(C, 'G.mtx'\): coefficient '2.0 / \(Omega - 100.0\)' cannot be evaluated at Omega = 100 \(its range end\): division by zero"),
    ("no mass term", STANDARD[1:], "", None, ConfigError, r"no term with matrix = 'M'"),
    ("an Abaqus file read as Matrix Market", _replace(STANDARD, 3, file="abq.mtx"), "", None, ParameterError,
     r"#4 \(K, 'abq.mtx'\): abq.mtx line 1: not a Matrix Market file.*set format = 'abaqus'"),
]


@pytest.mark.parametrize("what, terms, extra, parameters, error, message", REFUSALS, ids=[r[0] for r in REFUSALS])
def test_refusals(model, what, terms, extra, parameters, error, message):
    folder, mats, write = model
    (folder / "small.mtx").write_bytes(matrix_market_bytes(sps.csr_matrix(mats["K"][:5, :5])))
    bad = mats["D1"].copy()
    bad[1, 2] = np.nan
    scipy.io.savemat(folder / "nan.mat", {"D1": sps.csc_matrix(bad)})
    indefinite = mats["M"].copy()
    indefinite[3, 3] = -1.0
    (folder / "indefinite.mtx").write_bytes(matrix_market_bytes(sps.csr_matrix(indefinite)))
    (folder / "abq.mtx").write_text("1, 1, 1, 1, 2.0\n")
    with pytest.raises(error, match=message):
        load_fe_brake(write(terms, extra, parameters))


def test_constants(model):
    _, mats, write = model
    path = write()
    text = path.read_text()
    path.write_text(text.replace("Omega_ref = 2.0", "Omega_ref = \"4 / 2\"\nhalf_pi = \"pi / 2\""))
    assert dict(load_fe_brake(path).constants) == {"pi": math.pi, "Omega_ref": 2.0, "half_pi": math.pi / 2}
    path.write_text(text.replace("Omega_ref = 2.0", "Omega_ref = 2.0\npi = 3.14"))
    with pytest.raises(ConfigError, match=r"\[fe_brake.constants\] pi: 'pi' is built in"):
        load_fe_brake(path)
    path.write_text(text.replace("Omega_ref = 2.0", "Omega_ref = \"2 * Omega\""))
    with pytest.raises(ConfigError, match=r"constants\] Omega_ref: coefficient '2 \* Omega' names undeclared parameter 'Omega'"):
        load_fe_brake(path)


def test_unknown_section_and_invalid_toml(model):
    folder, _, write = model
    path = write()
    path.write_text(path.read_text() + "\n[analyse]\nx = 1\n")
    with pytest.raises(ConfigError, match=r"unknown section \[analyse\] \(did you mean 'analysis'\?\)"):
        load_fe_brake(path, other_sections=("analysis",))
    path.write_text("[fe_brake\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_fe_brake(path)


# ------------------------------------------------------------------------------ docs/fe-brake-import.md
DOC = (ROOT / "docs" / "fe-brake-import.md").read_text(encoding="utf-8")


def _doc_blocks(lang: str) -> list[str]:
    return re.findall(r"^```" + lang + r"\n(.*?)^```", DOC, flags=re.M | re.S)


def test_the_document_describes_every_key():
    for key in KEYS + TERM_KEYS + PARAMETER_KEYS + OUTPUT_KEYS:
        assert re.search(rf"`{key}`", DOC), key


def test_the_documents_examples_run(monkeypatch):
    """Its TOML example loads from examples/ (three of the TU Berlin terms); its Python block runs from the root."""
    example = tomllib.loads(_doc_blocks("toml")[0])
    brake = fe_brake_from_table(example["fe_brake"], ROOT / "examples", where="docs/fe-brake-import.md")
    assert [t.name for t in brake.terms] == ["BMLL00", "BYLL00", "BKQLL00"] and brake.n == 4669
    (code,) = _doc_blocks("python")
    monkeypatch.chdir(ROOT)
    exec(compile(code, "docs/fe-brake-import.md", "exec"), {})

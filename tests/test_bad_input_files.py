"""Bad input files and meaningless magnitudes: refused up front, in one line naming the file and key.

Categories: Matrix Market files (a cut-off exponent crashed scipy's reader), magnitudes that make
the problem meaningless in double precision, file encodings (UTF-8 with or without BOM; UTF-16,
binary refused), disc dimensions, and messages that name the file. The model for every CLI case:
``squeal.cli.main`` returns 2, one ``squeal: error:`` line on stderr naming the file and key, no
traceback, no output written.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import scipy.io
import scipy.sparse as sps

from squeal.checks import ENTRY_RATIO_LIMIT, STIFFNESS_RATIO_LIMIT
from squeal.cli import main
from squeal.model.config import load_config
from squeal.errors import ConfigError, ParameterError
from squeal.measurements import read_measurements
from squeal.stationary import Contacts, Damping, Nodes, StationaryModel
from squeal.stationary.exporting import export_stationary
from squeal.stationary.importing import load_stationary, load_stationary_file

from toy import toy_stationary

ANALYSIS = "[analysis]\nfriction_coefficient = [0.7]\ndisc_speeds = [6.2]\nband_hz = [100.0, 20000.0]\n"


def config_text(model_dir, *, fluid="1e7", reduction="[reduction]\nenabled = false\n", extra=""):
    m = str(model_dir).replace("\\", "/")
    return (
        "[stationary]\nmodel = 'import'\n"
        f"mass = '{m}/M.mtx'\nstiffness = '{m}/K.mtx'\nnodes = '{m}/nodes.csv'\n"
        f"dofs = '{m}/dofs.csv'\ncontacts = '{m}/contacts.csv'\n"
        f"[stationary.springs.fluid]\nmatrix = '{m}/K_fluid.mtx'\nvalue = {fluid}\n"
        f"{reduction}[disc]\nmax_nodal_diameters = 4\n{ANALYSIS}{extra}"
    )


@pytest.fixture()
def toy(tmp_path):
    """The toy stationary model exported to tmp_path/model; returns (tmp_path, model folder)."""
    export_stationary(toy_stationary(), tmp_path / "model")
    return tmp_path, tmp_path / "model"


def refused(capsys, argv, *needles, out=None) -> str:
    """Run the CLI; assert exit 2, one line naming every needle, no traceback, nothing written to *out*."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("squeal: error:") and err.count("\n") == 1 and "Traceback" not in err, err
    for needle in needles:
        assert needle in err, (needle, err)
    if out is not None:
        assert not out.exists() or not any(out.iterdir())
    return err


def analyze_refused(capsys, tmp_path, text, *needles) -> str:
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    out = tmp_path / "out"
    return refused(capsys, ["analyze", str(cfg), "--out", str(out), "--quiet"], "bad.toml" if not needles else needles[0],
                   *needles[1:], out=out)


# ------------------------------------------------------------------------------ Matrix Market
def _entry_lines(path):
    lines = path.read_text().splitlines()
    first = next(i for i, l in enumerate(lines) if i > 0 and not l.startswith("%")) + 1  # after the size line
    return lines, first


def test_matrix_market_cut_off_inside_an_exponent_is_refused_not_a_crash(toy):
    """``2 2 5.0e`` as the last entry, without a final newline: scipy.io.mmread crashed the process
    (SIGSEGV). Run in a subprocess, so that a crash fails this test instead of killing pytest."""
    tmp_path, model = toy
    lines, _ = _entry_lines(model / "K.mtx")
    last = len(lines)
    lines[-1] = " ".join(lines[-1].split()[:2] + ["5.0e"])
    (model / "K.mtx").write_text("\n".join(lines))  # no final newline
    cfg = tmp_path / "cut.toml"
    cfg.write_text(config_text(model))
    out = tmp_path / "out"
    run = subprocess.run([sys.executable, "-m", "squeal.cli", "analyze", str(cfg), "--out", str(out), "--quiet"],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 2, (run.returncode, run.stderr)  # not -11 / 139 (a segmentation fault)
    assert run.stderr.count("\n") == 1 and "Traceback" not in run.stderr
    assert f"K.mtx line {last}: '5.0e' is not a number" in run.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    "edit, needle",
    [
        (lambda lines, k: lines[: k + 3], "the file ends after 3 of the"),  # cut off between entries
        (lambda lines, k: lines + ["1 1 2.0"], "entries but the size line"),
        (lambda lines, k: lines[:k] + ["1 1"] + lines[k + 1:], "line {line}: expected row column value but found '1 1'"),
        (lambda lines, k: lines[:k] + ["1 0 2.0"] + lines[k + 1:], "line {line}: indices 1 0 are not integers in 1..50"),
        (lambda lines, k: lines[:k] + ["1.5 1 2.0"] + lines[k + 1:], "line {line}: indices 1.5 1 are not integers"),
        (lambda lines, k: lines[:k] + ["1 1 1,5"] + lines[k + 1:], "line {line}: '1,5' is not a number"),
        (lambda lines, k: lines[:k] + ["1 1 0x10"] + lines[k + 1:], "line {line}: '0x10' is not a number"),
        (lambda lines, k: lines[:k - 1] + ["50 50"] + lines[k:], "line {size}: expected the size line 'rows columns entries'"),
        (lambda lines, k: ["%%MatrixMarket matrix coordinate complex symmetric"] + lines[1:], "field 'complex' is not supported"),
        (lambda lines, k: ["%%MatrixMarket tensor coordinate real symmetric"] + lines[1:], "line 1: not a Matrix Market file"),
        (lambda lines, k: lines[: k - 1], "no size line"),
    ],
)
def test_malformed_matrix_market_names_file_and_line(toy, capsys, edit, needle):
    tmp_path, model = toy
    lines, k = _entry_lines(model / "K.mtx")
    (model / "K.mtx").write_text("\n".join(edit(lines, k)) + "\n")
    analyze_refused(capsys, tmp_path, config_text(model), "K.mtx", needle.format(line=k + 1, size=k))


def test_matrix_market_array_storage_reads_like_coordinate_storage(tmp_path):
    """The reader's own parse of array (dense, column-major; symmetric: lower triangle by columns)
    and coordinate storage gives the matrix scipy wrote, exactly."""
    model = toy_stationary()
    export_stationary(model, tmp_path / "c")
    K = model.K0.toarray()
    K[0, 1] = K[1, 0] = -1.25e6  # entries off the diagonal in both triangles
    for sym in ("general", "symmetric"):
        export_stationary(model, tmp_path / sym)
        scipy.io.mmwrite(str(tmp_path / sym / "K.mtx"), K, precision=17, symmetry=sym)
        assert "array" in (tmp_path / sym / "K.mtx").read_text().splitlines()[0]
        got = load_stationary_file(tmp_path / sym / "stationary.toml")
        np.testing.assert_array_equal(got.K0.toarray(), K)


# ------------------------------------------------------------------------------ magnitudes
def test_spring_values_beyond_the_model_stiffness_scale(tmp_path, capsys):
    """[springs] 1e300 at load (an absolute bound); an imported spring value beyond 1/sqrt(eps) x
    the model's stiffness scale (median diagonal of K0) once the matrices are read. A soft toy
    (every stiffness / 100), so that the relative bound lies below the absolute one."""
    soft = toy_stationary(kz=2e5, kt=5e4, kr=5e4, link=3e5, back=4e5)
    model = tmp_path / "model"
    export_stationary(soft, model)
    analyze_refused(capsys, tmp_path, config_text(model, extra="[springs]\nfluid = 1e300\n"), "bad.toml: [springs] fluid = 1e+300")
    scale = float(np.median(soft.K0.diagonal()))
    too_stiff = 2 * STIFFNESS_RATIO_LIMIT * scale  # below the absolute 1e15: only the relative bound sees it
    assert too_stiff < 1e15
    analyze_refused(capsys, tmp_path, config_text(model, fluid=f"{too_stiff!r}"), "bad.toml: [stationary.springs]",
                    "spring 'fluid'", "1/sqrt(eps)")
    analyze_refused(capsys, tmp_path, config_text(model, fluid="1e7", extra=f"[springs]\nfluid = {too_stiff!r}\n"),
                    "bad.toml: [springs]", "spring 'fluid'")
    # just inside the bound the same model is accepted (the check is not a blanket refusal)
    m = soft.with_springs(fluid=0.5 * STIFFNESS_RATIO_LIMIT * scale)
    m.check_spring_values("test")


def test_imported_matrix_entry_of_absurd_magnitude(toy, capsys):
    tmp_path, model = toy
    lines, k = _entry_lines(model / "K.mtx")
    i, j, _ = lines[k + 2].split()
    lines[k + 2] = f"{i} {j} 1e300"
    (model / "K.mtx").write_text("\n".join(lines) + "\n")
    err = analyze_refused(capsys, tmp_path, config_text(model), "K.mtx: K entry 1e+300", "median diagonal entry")
    assert 1e300 / np.median(toy_stationary().K0.diagonal()) > ENTRY_RATIO_LIMIT and "1/eps" in err


def test_singular_stiffness_without_reduction_is_refused_with_a_hint(tmp_path, capsys):
    """No support in r, theta or z and no spring: every pad floats (the disc holds only the contact z)."""
    export_stationary(toy_stationary(kz=0.0, kt=0.0, kr=0.0), tmp_path / "model")
    analyze_refused(capsys, tmp_path, config_text(tmp_path / "model", fluid="0.0"), "bad.toml: [reduction] enabled = false",
                    "the stiffness is singular", "node 1, 'r'", "hold it by a spring")
    # held in r and theta by the ground springs, free in z except through the disc: accepted
    held = toy_stationary(kz=0.0)
    held.check_held("test")


def test_singular_stiffness_is_found_by_elimination_not_only_on_the_diagonal():
    """Two DOFs tied to each other but to nothing else: every diagonal entry is positive, the
    elimination pivot of the rigid motion is zero to rounding."""
    k = 3e7
    K = sps.csr_matrix(np.array([[k, -k, 0, 0], [-k, k, 0, 0], [0, 0, 1e6, 0], [0, 0, 0, 1e6]]))
    nodes = Nodes([1, 2], [0.1, 0.1], [0.0, 0.1], [0.006, 0.006])
    model = StationaryModel(sps.identity(4, format="csr"), K, (), Damping("none", 0.0), nodes, [1, 2, 1, 1],
                            ("theta", "theta", "r", "z"), Contacts([1], [1], ("pad",)))
    with pytest.raises(ParameterError, match="singular"):
        model.check_held("test")


@pytest.mark.parametrize("z, needle", [(0.506, "0.5 m from its friction surface"), (-0.006, "0.012 m from its friction surface")])
def test_contact_node_off_the_disc_surface(toy, capsys, z, needle):
    """0.5 m above the disc, or on the wrong side (side +1 at z = -h/2): refused naming contacts.csv and the node."""
    tmp_path, model = toy
    lines = (model / "nodes.csv").read_text().splitlines()
    f = lines[1].split(",")
    assert f[0] == "1" and float(f[3]) == 0.006
    lines[1] = ",".join(f[:3] + [repr(z)])
    (model / "nodes.csv").write_text("\n".join(lines) + "\n")
    analyze_refused(capsys, tmp_path, config_text(model), "contacts.csv: contact node 1 (side +1)", needle)


def test_contact_node_off_the_annulus(toy, capsys):
    tmp_path, model = toy
    lines = (model / "nodes.csv").read_text().splitlines()
    f = lines[1].split(",")
    lines[1] = ",".join([f[0], "0.2"] + f[2:])
    (model / "nodes.csv").write_text("\n".join(lines) + "\n")
    analyze_refused(capsys, tmp_path, config_text(model), "contacts.csv: contact node 1 at r = 0.2 m is off the disc",
                    "inner_radius..outer_radius = 0.045..0.133 m")


@pytest.mark.parametrize(
    "text, needles",
    [
        ("[disc]\nyoungs_modulus = 1e300\n", ("[disc] youngs_modulus", "diamond")),
        ("[disc]\nyoungs_modulus = 1e-300\n", ("[disc] youngs_modulus",)),
        ("[disc]\ndensity = 1e300\n", ("[disc] density", "osmium")),
        ("[disc]\nthickness = 1e300\n", ("[disc] thickness / outer_radius",)),
        ("[disc]\nthickness = 1e-300\n", ("[disc] thickness / outer_radius",)),
        ("[disc]\ninner_radius = 1e-300\n", ("[disc] inner_radius / outer_radius",)),
        ("[disc]\nouter_radius = 1e300\n", ("[disc] outer_radius",)),
        ("[disc]\ninner_radius = 0.133\n", ("[disc] inner_radius = 0.133 m must be < outer_radius = 0.133 m",)),
        ("[disc]\ninner_edge = 'elastic'\nrotational_stiffness = 1e20\n", ("[disc] rotational_stiffness", "inner_edge = 'clamped'")),
        ("[springs]\nbrake_fluid = 1e300\n", ("[springs] brake_fluid",)),
        ("[springs]\nfriction_layer_factor = 1e300\n", ("[springs] friction_layer_factor",)),
        ("[springs]\nbrake_fluld = 1e6\n", ("[springs] unknown stiffness 'brake_fluld' (did you mean 'brake_fluid'?)",)),
    ],
)
def test_disc_and_spring_magnitudes_bounded_at_load(tmp_path, capsys, text, needles):
    """`squeal disc`: no Overflow/ZeroDivision traceback, no 1e147 Hz: one line naming file and key."""
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    out = tmp_path / "out.json"
    refused(capsys, ["disc", str(cfg), "--json", str(out)], "bad.toml: ", *needles)
    assert not out.exists()


def test_bounds_keep_the_edge_values_in_use_and_reject_past_the_rounding_limit():
    """The elastic-edge bound is 1/sqrt(eps) x D/b (rotational): a value 1e3 below it gives the
    clamped plate's frequencies to the edge compliance (measured 4e-7 at the bound), past it refused."""
    from squeal.model.config import validate

    D = 1.2e11 * 0.012**3 / (12 * (1 - 0.211**2))
    limit = STIFFNESS_RATIO_LIMIT * D / 0.133
    validate({"disc": {"inner_edge": "elastic", "rotational_stiffness": limit / 1e3}}, "ok")
    with pytest.raises(ConfigError, match="rotational_stiffness"):
        validate({"disc": {"inner_edge": "elastic", "rotational_stiffness": 1.01 * limit}}, "bad")


# ------------------------------------------------------------------------------ encodings
def test_utf8_bom_is_accepted_in_configs_measurements_and_import_csvs(toy, tmp_path, capsys):
    cfg = tmp_path / "bom.toml"
    cfg.write_bytes(b"\xef\xbb\xbf[disc]\nthickness = 0.01\n")
    assert load_config(cfg)["disc"]["thickness"] == 0.01
    meas = tmp_path / "m.csv"
    meas.write_bytes(b"\xef\xbb\xbfkind,frequency_hz\ndisc_mode,900\n")
    assert list(read_measurements(meas).kind) == ["disc_mode"]
    _, model = toy
    for name in ("nodes.csv", "dofs.csv", "contacts.csv"):
        (model / name).write_bytes(b"\xef\xbb\xbf" + (model / name).read_bytes())
    (model / "stationary.toml").write_bytes(b"\xef\xbb\xbf" + (model / "stationary.toml").read_bytes())
    got = load_stationary_file(model / "stationary.toml")
    assert got.n == toy_stationary().n


@pytest.mark.parametrize(
    "data, needle",
    [
        ("[disc]\nthickness = 0.01\n".encode("utf-16"), "the file is UTF-16 text; it must be UTF-8 text"),
        (b"[disc]\n\x00\x01\x02", "a binary file (NUL byte on line 2)"),
        ("[disc]\n# épaisseur\nthickness = 0.01\n".encode("latin-1"), "line 2: byte 0xe9 is not UTF-8"),
    ],
)
def test_undecodable_config_is_one_line(tmp_path, capsys, data, needle):
    cfg = tmp_path / "bad.toml"
    cfg.write_bytes(data)
    refused(capsys, ["disc", str(cfg)], "bad.toml", needle)


def test_undecodable_measurements_and_import_csvs(toy, capsys):
    tmp_path, model = toy
    meas = tmp_path / "m.csv"
    meas.write_bytes("kind,frequency_hz\ndisc_mode,900\n".encode("utf-16"))
    refused(capsys, ["disc", "--fit", str(meas)], "m.csv", "UTF-16")
    (model / "nodes.csv").write_bytes((model / "nodes.csv").read_text().encode("utf-16"))
    analyze_refused(capsys, tmp_path, config_text(model), "nodes.csv: the file is UTF-16 text")
    (model / "nodes.csv").write_bytes(b"node,r,theta,z\n\x00\x00")
    analyze_refused(capsys, tmp_path, config_text(model), "nodes.csv: a binary file")


def test_undecodable_matrix_market_file(toy, capsys):
    tmp_path, model = toy
    data = (model / "K.mtx").read_bytes()
    (model / "K.mtx").write_bytes(data.replace(b"\n%\n", b"\n% \xff\n", 1))
    analyze_refused(capsys, tmp_path, config_text(model), "K.mtx line 2: byte 0xff is not UTF-8")
    (model / "K.mtx").write_bytes(b"\x00\x01binary")
    analyze_refused(capsys, tmp_path, config_text(model), "K.mtx: a binary file")


# ------------------------------------------------------------------------------ file named, checked early
def test_inner_radius_not_below_outer_radius_is_checked_at_load(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[disc]\ninner_radius = 0.15\n[stationary]\nmesh = 'coarse'\n")
    with pytest.raises(ConfigError, match=r"c.toml: \[disc\] inner_radius = 0.15 m must be < outer_radius = 0.133 m"):
        load_config(cfg)  # at load, not after the 50-90 s build


def test_reference_brake_pads_off_the_disc_named_before_the_build(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[disc]\nouter_radius = 0.12\n[stationary]\nmesh = 'coarse'\n")
    out = tmp_path / "out"
    refused(capsys, ["analyze", str(cfg), "--out", str(out), "--quiet"], "bad.toml: [disc] the reference brake's pads",
            "0.045..0.12 m", out=out)


def test_springs_typo_names_the_file_at_load(toy, capsys):
    tmp_path, model = toy
    cfg = tmp_path / "typo.toml"
    cfg.write_text(config_text(model, extra="[springs]\nfluidd = 1e6\n"))
    with pytest.raises(ConfigError, match=r"typo.toml: \[springs\] unknown stiffness 'fluidd' \(did you mean 'fluid'\?\)"):
        load_config(cfg)


def test_reduction_refusal_hints_at_enabled_false(toy, capsys):
    """The toy has nothing to reduce (every DOF is a contact or spring DOF): the default [reduction]
    refuses it, and the message says how to analyse it as it is."""
    tmp_path, model = toy
    analyze_refused(capsys, tmp_path, config_text(model, reduction=""), "craig_bampton", "bad.toml",
                    "set [reduction] enabled = false")


def test_export_of_a_reduced_model_says_reduction_off(tmp_path):
    n = 8
    M = np.eye(n)
    K = np.diag([1e6] * 6 + [4e7, 9e7])
    nodes = Nodes([7, 9], [0.1, 0.11], [0.0, 0.3], [0.006, -0.006])
    model = StationaryModel(M, K, (), Damping("none", 0.0), nodes, [7, 7, 7, 9, 9, 9, -1, -1],
                            ("r", "theta", "z", "r", "theta", "z", "q", "q"), Contacts([7, 9], [1, -1], ("a", "b")))
    toml = export_stationary(model, tmp_path / "red").read_text()
    assert "Already reduced (2 generalised coordinates): analyse it with [reduction] enabled = false" in toml
    back = load_stationary_file(tmp_path / "red" / "stationary.toml")
    assert (back.K0 != sps.csr_matrix(K)).nnz == 0
    assert math.isclose(back.mass.diagonal().sum(), n)


def test_load_stationary_direct_call_names_the_spring_table(toy):
    _, model = toy
    table = {"mass": "M.mtx", "stiffness": "K.mtx", "nodes": "nodes.csv", "dofs": "dofs.csv", "contacts": "contacts.csv",
             "springs": {"fluid": {"matrix": "K_fluid.mtx", "value": 1e300}}}
    with pytest.raises(ParameterError, match=r"\[stationary.springs\]: spring 'fluid' = 1e\+300"):
        load_stationary(table, model)

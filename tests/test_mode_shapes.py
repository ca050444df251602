"""Mode shapes (`squeal modes`, `squeal analyze --modes`): the disc field, its waves, the files.

The default case is built once for the module (about 25 s: the reference brake's static contact
and Craig-Bampton reduction; every test of the default case reuses it, the CLI tests through a
patched ``build_model``).
"""

import json
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

import squeal.model.build as build
from squeal.cli import main
from squeal.model.case import Case
from squeal.model.config import default_config
from squeal.studies.mode_files import write_vtu_series
from squeal.studies.mode_shapes import (count_nodal_diameters, disc_field, mode_shape, phase_frames, phases, select_mode,
                                        wave_content)

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def default():
    case = Case.from_config(default_config())
    model = build.build_model(case)
    p = case.nominal
    result = build.solve_point(model, model.point(p.mu, p.omega), case.band_hz)
    return model, result


def test_nodal_diameters_read_off_the_field_are_the_participation_ones(default):
    """Zero crossings around the circle of the rendered field = the dominant l of the energy shares, every unstable mode."""
    model, result = default
    u = result.spectrum.unstable()
    assert u.size >= 5  # 8 at the nominal point (mu 0.7, Omega 6.2 rad/s)
    for i in u:
        shape = mode_shape(model, result, int(i))
        l_dominant = result.participation[i].nodal_diameters[0][0]
        assert shape.disc.nodal_diameters == l_dominant, (shape.frequency_hz, shape.disc.nodal_diameters, l_dominant)
        assert shape.disc.waves.dominant == l_dominant
        # the shape is scaled to a largest displacement 1 (disc |w| or a node's |u|)
        big = max(np.abs(shape.disc.w).max(), shape.mesh.magnitude.max())
        assert abs(big - 1) < 1e-12
        assert shape.mesh.elements.shape[0] > 1000 and shape.pads  # the reference brake's hexahedra, the pad outlines


def test_travelling_and_standing_waves():
    """e^{i l theta}: one wave only (ratio 0 or inf, by its sense against the disc's); cos l theta: ratio 1."""
    r, th = np.linspace(0.05, 0.13, 5), 2 * np.pi * np.arange(72) / 72
    R = r[:, None]
    for l, omega_sign, expect in ((3, 1, 0.0), (-3, 1, np.inf), (3, -1, np.inf), (-3, -1, 0.0)):
        w = R * np.exp(1j * l * th)[None, :]
        wc = wave_content(r, w, omega_sign)
        assert wc.dominant == 3 and wc.ratio == expect
    w = R * np.cos(3 * th)[None, :] * (0.3 - 0.7j)
    wc = wave_content(r, w)
    assert abs(wc.ratio - 1) < 1e-12  # measured 2e-16: both waves from the same FFT bins' rounding
    assert count_nodal_diameters(r, np.real(w)) == 3
    w0 = R * np.ones_like(th)[None, :] * (1 + 1j)  # no nodal diameter: standing
    wc = wave_content(r, w0)
    assert wc.dominant == 0 and wc.ratio == 1 and count_nodal_diameters(r, np.real(w0)) == 0


def test_the_forward_wave_moves_with_the_disc(default):
    """A pure disc mode e^{i l phi}, l < 0, expanded by the disc model: its crest moves in +theta over the frames
    (an independent reading of the direction), and it is the forward wave (ratio inf) for Omega > 0."""
    model, _ = default
    disc = model.brake.disc
    for l in (-4, 4):
        m = int(np.flatnonzero((np.asarray(disc.l) == l) & (np.asarray(disc.k) == 0))[0])
        y = np.zeros(len(disc), dtype=complex)
        y[m] = 1.0
        f = disc_field(disc, y, 0.045, 0.133, n_r=5, n_theta=360)
        frames = phase_frames(f.w[-1], 36)  # the outer circle over one period
        # the shift (grid steps of 1 deg, under half a crest spacing) that carries frame 0 onto frame 1
        shifts = np.arange(-20, 21)
        best = shifts[np.argmax([np.dot(np.roll(frames[0], s), frames[1]) for s in shifts])]
        # phi advances 2 pi / 36 = 10 deg: the crests of cos(l theta + phi) move by -10 / l deg
        assert abs(best - (-10.0 / l)) <= 1.0
        assert f.waves.ratio == (np.inf if l < 0 else 0.0)
        assert f.nodal_diameters == abs(l)


def test_vtu_series_reads_back_exactly(default, tmp_path):
    import meshio

    model, result = default
    shape = mode_shape(model, result, int(result.spectrum.unstable()[0]))
    n = 4
    paths = write_vtu_series(shape, tmp_path, frames=n, stem="m")
    assert sorted(p.name for p in paths if p.suffix == ".pvd") == ["m_disc.pvd", "m_mesh.pvd"]
    for part, z in (("disc", None), ("mesh", shape.mesh.u)):
        tree = ElementTree.parse(tmp_path / f"m_{part}.pvd")
        sets = tree.getroot().find("Collection").findall("DataSet")
        assert [float(s.get("timestep")) for s in sets] == pytest.approx(np.arange(n) / n)
        for k, ds in enumerate(sets):
            mesh = meshio.read(tmp_path / ds.get("file"))
            x = mesh.point_data["real"] + 1j * mesh.point_data["imaginary"]
            if z is None:
                assert np.array_equal(x[:, 2], shape.disc.w.ravel()) and not x[:, :2].any()
            else:
                assert np.array_equal(x, z) and np.array_equal(mesh.points, shape.mesh.xyz)
                assert np.array_equal(mesh.cells_dict["hexahedron"], shape.mesh.elements)  # the reference brake's mesh
            assert np.array_equal(mesh.point_data["displacement"], np.real(x * np.exp(1j * phases(n)[k])))


def test_mode_choice_refused_with_the_list():
    from squeal.core.eigen import Spectrum
    from squeal.errors import ParameterError

    s = Spectrum(np.array([-1 + 2j * np.pi * 1000, 5 + 2j * np.pi * 2000]), np.eye(2))
    assert select_mode(s) == 1  # the unstable one
    assert select_mode(s, frequency_hz=1009.0) == 0
    for kw in ({"mode": 3}, {"mode": 0}, {"frequency_hz": 1011.0}):
        with pytest.raises(ParameterError, match=r"1: 1000\.0 Hz, 2: 2000\.0 Hz \(unstable\)"):
            select_mode(s, **kw)


@pytest.fixture
def patched(default, monkeypatch):
    """`build_model` returning the module's default model (the CLI's own build is what `squeal analyze` tests run)."""
    model, _ = default
    monkeypatch.setattr(build, "build_model", lambda case, **kw: model)
    return model


@pytest.mark.parametrize("argv, needle", [
    (["--mode", "999"], "mode 999 does not exist; the "),
    (["--frequency", "100"], "no mode within 1 % of 100 Hz; the "),
    (["--frames", "1"], "--frames 1"),
    (["--mu", "0.7", "--omega", "nan"], "--omega nan: expected a finite number"),
])
def test_modes_cli_bad_input_one_line(patched, tmp_path, capsys, argv, needle):
    out = tmp_path / "out"
    assert main(["modes", "--out", str(out), "--quiet", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("squeal: error: ") and needle in err
    if "does not exist" in needle or "no mode" in needle:
        assert "1: " in err and "(unstable)" in err  # the list of the modes that exist
    assert not out.exists() or not any(out.iterdir())


def test_modes_cli_writes_pictures_gif_and_vtu(patched, tmp_path, capsys):
    from PIL import Image

    out = tmp_path / "out"
    assert main(["modes", "--frequency", "3289", "--frames", "3", "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "3289.1 Hz" in text and "4 nodal diameters" in text and "l = 4" in text
    names = sorted(p.name for p in out.iterdir())
    stem = next(n for n in names if n.endswith(".gif"))[:-4]
    assert names == [f"{stem}.gif", f"{stem}_disc.png", f"{stem}_mesh.png", f"{stem}_vtu"]
    with Image.open(out / f"{stem}.gif") as gif:
        assert gif.n_frames == 3
    assert len(list((out / f"{stem}_vtu").glob("*.vtu"))) == 6


def test_fe_brake_without_nodes_is_refused_at_once(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["modes", str(ROOT / "examples" / "tu-berlin-m0.toml"), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "has no node coordinates" in err and not out.exists()


def test_analyze_modes_on_an_imported_model(tmp_path, capsys):
    """An imported, unreduced stationary model: its nodes.csv positions are the mesh; every unstable mode is written."""
    from squeal.stationary.exporting import export_stationary
    from test_analyze import config_text
    from toy import toy_stationary

    export_stationary(toy_stationary(), tmp_path / "model")
    cfg = tmp_path / "toy.toml"
    cfg.write_text(config_text(tmp_path / "model", "friction_coefficient = [0.7]\ndisc_speeds = [6.2]\n"
                               "band_hz = [100.0, 20000.0]\n"))
    out = tmp_path / "out"
    assert main(["analyze", str(cfg), "--out", str(out), "--quiet", "--modes", "--frames", "2"]) == 0
    data = json.loads((out / "analysis.json").read_text())
    unstable = [m for m in data["operating_points"][0]["modes"] if m["unstable"]]
    folder = out / "modes" / "mu0.7_Omega6.2"
    assert unstable and len(list(folder.glob("*_mesh.png"))) == len(unstable)
    assert len(list(folder.glob("*_vtu/*_mesh.pvd"))) == len(unstable)


def test_fe_brake_mesh_from_its_node_and_dof_tables():
    """An FE brake's vector is on its physical DOFs: x, y as given, r and theta turned into x, y at the node's angle."""
    from squeal.core.eigen import Spectrum
    from squeal.core.parametric import OperatingPoint
    from squeal.errors import ParameterError
    from squeal.model.build import AnalysisModel, OperatingResult
    from squeal.model.fe_brake import FEBrake
    from squeal.model.fe_matrices import DofTable
    from squeal.stationary.model import Nodes
    from squeal.studies.mode_shapes import mode_shape

    nodes = Nodes([10, 20], [0.1, 0.12], [0.0, np.pi / 2], [0.0, 0.01])
    dofs = DofTable(np.array([10, 10, 10, 20, 20, 20, -1]), ("x", "y", "z", "r", "theta", "z", "q"))
    x = np.array([1.0, 2j, -1.0, 3.0, 1j, 0.5, 7.0])
    s = Spectrum(np.array([-1 + 2j * np.pi * 1000]), x[:, None], None, OperatingPoint(0.4, 12.0))
    brake = FEBrake("toy FE", Path("."), None, (), (), (), nodes, dofs)
    shape = mode_shape(AnalysisModel(brake, None, None), OperatingResult(s, ()), 0)
    u = np.array([[1.0, 2j, -1.0], [-1j, 3.0, 0.5]])  # node 20 at theta = 90 deg: u_x = -u_theta, u_y = u_r
    factor = shape.mesh.u[0, 0] / u[0, 0]
    assert np.allclose(shape.mesh.u, factor * u, rtol=1e-15, atol=1e-15)
    assert abs(shape.mesh.magnitude.max() - 1) < 1e-15 and shape.disc is None and shape.mesh.elements is None
    assert np.allclose(shape.mesh.xyz, [[0.1, 0, 0], [0, 0.12, 0.01]], atol=1e-17)
    bare = FEBrake("bare", Path("."), None, (), (), ())
    with pytest.raises(ParameterError, match="has no node coordinates"):
        mode_shape(AnalysisModel(bare, None, None), OperatingResult(s, ()), 0)

"""`squeal analyze` and `squeal sweep` on an imported (exported toy) stationary model."""

import json

import pytest

from squeal.cli import main
from squeal.stationary.exporting import export_stationary

from toy import toy_stationary


ANALYSIS = "friction_coefficient = [0.0, 0.7]\ndisc_speeds = [6.2]\nband_hz = [100.0, 20000.0]\n"


def config_text(model_dir, analysis=ANALYSIS, extra=""):
    m = str(model_dir).replace("\\", "/")
    return (
        "[stationary]\nmodel = 'import'\n"
        f"mass = '{m}/M.mtx'\nstiffness = '{m}/K.mtx'\nnodes = '{m}/nodes.csv'\n"
        f"dofs = '{m}/dofs.csv'\ncontacts = '{m}/contacts.csv'\n"
        f"[stationary.springs.fluid]\nmatrix = '{m}/K_fluid.mtx'\nvalue = 1e7\n"
        "[reduction]\nenabled = false\n[disc]\nmax_nodal_diameters = 4\n"
        f"[analysis]\n{analysis}{extra}"
    )


@pytest.fixture(scope="module")
def toy_config(tmp_path_factory):
    d = tmp_path_factory.mktemp("toy")
    export_stationary(toy_stationary(), d / "model")
    cfg = d / "toy.toml"
    cfg.write_text(config_text(d / "model"))
    return d, cfg


def test_analyze_writes_every_mode_of_every_point(toy_config, capsys):
    d, cfg = toy_config
    (d / "model" / "K_fluid.mtx").exists() or pytest.skip("export wrote no spring file")
    out = d / "out"
    assert main(["analyze", str(cfg), "--out", str(out), "--quiet"]) == 0
    data = json.loads((out / "analysis.json").read_text())
    pts = data["operating_points"]
    assert [p["friction_coefficient"] for p in pts] == [0.0, 0.7]
    for p in pts:
        f = [m["frequency_hz"] for m in p["modes"]]
        assert f == sorted(f) and all(100 <= x <= 20000 for x in f) and len(f) > 10
        for m in p["modes"]:
            assert abs(sum(m["kinetic_share"].values()) - 1) < 1e-9
    # without friction nothing is unstable; with mu = 0.7 the toy flutters (checked by the eigen tests)
    assert not any(m["unstable"] for m in pts[0]["modes"])
    assert (out / "noise_index.png").stat().st_size > 10_000
    assert "unstable" in capsys.readouterr().out


@pytest.mark.parametrize(
    "analysis, extra, needle",
    [
        ("friction_coefficient = -0.5\n", "", "friction_coefficient"),
        (ANALYSIS, "[springs]\nfluidd = 1e6\n", "did you mean 'fluid'"),
        ("disc_speed = [1.0]\n", "", "did you mean 'disc_speeds'"),
        ("band_hz = [5000.0, 100.0]\n", "", "band_hz"),
        ("friction_coefficient = nan\n", "", "friction_coefficient"),
    ],
)
def test_analyze_bad_input_one_line_no_output(toy_config, tmp_path, capsys, analysis, extra, needle):
    d, cfg = toy_config
    bad = tmp_path / "bad.toml"
    bad.write_text(config_text(d / "model", analysis, extra))
    out = tmp_path / "out"
    assert main(["analyze", str(bad), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err
    assert not out.exists() or not any(out.iterdir())


def test_sweep_command_tracks_and_writes(toy_config, tmp_path, capsys):
    d, cfg = toy_config
    out = tmp_path / "sw"
    assert main(["sweep", str(cfg), "--param", "mu", "--values", "0:1:9", "--out", str(out), "--quiet"]) == 0
    data = json.loads((out / "sweep_mu.json").read_text())
    assert data["parameter"] == "mu" and len(data["values"]) == 9
    assert (out / "sweep_mu.csv").read_text().startswith("track,mu,frequency_hz")
    assert (out / "sweep_mu.png").exists()
    assert main(["sweep", str(cfg), "--param", "fluidd", "--out", str(out), "--quiet"]) == 2


def test_energy_shares_of_the_reduced_brake_count_element_terms_once():
    """Coarse reference brake, reduced, undamped, mu = 0, Omega = 0: every mode's kinetic energy
    equals its strain energy (virial) when the friction-layer and friction-material terms are
    split by component on the expanded mesh; counting them twice or not at all breaks it."""
    from squeal.model.build import build_model
    from squeal.model.config import validate
    from squeal.core.eigen import spectrum

    cfg = validate({"stationary": {"mesh": "coarse"}, "analysis": {"stationary_damping_ratio": 0.0},
                    "contact": {"static": False}}, "test")
    model = build_model(cfg)
    names = {n for n, _ in model.brake.stationary.full_springs}
    assert {"friction_layer_factor", "pad_modulus"} <= names
    p = model.point(0.0, 0.0)
    s = spectrum(model.brake.system.at(p)).band(500.0, 10000.0)
    parts = model.partition.many(s.eigenvalues, s.vectors, dict(p.values))
    pad_strain = 0.0
    for part in parts:
        tk, ts = part.totals
        # T^T K T equals the reduced K to ~1e-14 (test_reduction), so the virial holds to rounding
        assert abs(tk / ts - 1) < 1e-8
        pad_strain += part.strain["pad_inboard"] + part.strain["pad_outboard"]
    # the friction material's energy lands on the pads: measured mean share 0.099 over 60 modes;
    # K0 holds no pad element, so without the split the pads would get ~0
    assert pad_strain > 0.05 * len(parts)


def test_residual_vectors_key_reaches_the_reduction():
    """[reduction] residual_vectors: 32 by default on top of the fixed-interface modes, 0 gives
    plain Craig-Bampton; the coupled system grows by exactly that many modal coordinates."""
    from squeal.model.build import build_model
    from squeal.model.config import validate

    def model(**red):
        cfg = validate({"stationary": {"mesh": "coarse"}, "contact": {"static": False}, "reduction": red}, "test")
        return build_model(cfg)

    default, plain = model(), model(residual_vectors=0)
    assert default.info["residual_vectors"] == 32 and plain.info["residual_vectors"] == 0
    assert default.info["fixed_interface_modes"] == plain.info["fixed_interface_modes"]
    assert default.info["reduced_dofs"] == plain.info["reduced_dofs"] + 32
    assert default.brake.system.n == plain.brake.system.n + 32

"""Every command on an imported FE brake (issue 16, item 4), on a small synthetic brake written as Matrix Market files.

The brake is tests/test_parametric_reduction.py's parametric QEP (96 DOFs: flutter pairs from a
circulatory friction term scaled by `friction_scale`, a gyroscopic term in Omega, a damping in
1/Omega, a geometric stiffness in Omega^2). The commands' eigenvalues are compared with a dense
QZ solve of the assembled matrices (independent of the region solve and of the reduction).
"""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from squeal.cli import main
from squeal.core.region import Region, solve_region_dense
from squeal.model.fe_config import load_fe_config

from test_parametric_reduction import parametric_brake

REGION = Region(0.0, 2500.0, -300.0, 300.0)


@pytest.fixture(scope="module")
def brake_toml(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("fe")
    system = parametric_brake()
    names = {("M", 0): "M", ("C", 0): "D0", ("C", 1): "DG", ("C", 2): "DR", ("K", 0): "K0", ("K", 1): "KR", ("K", 2): "KG"}
    terms = []
    for key in ("M", "C", "K"):
        for i, (c, A) in enumerate(getattr(system, key)):
            name = names[(key, i)]
            scipy.io.mmwrite(str(folder / f"{name}.mtx"), A, precision=17, symmetry="general")
            terms.append(f'[[fe_brake.terms]]\nmatrix = "{"D" if key == "C" else key}"\nfile = "{name}.mtx"\n'
                         f'coefficient = "{c.text}"\nname = "{name}"\n')
    text = textwrap.dedent("""\
        [fe_brake]
        name = "grid brake"

        [fe_brake.parameters.Omega]
        unit = "rad/s"
        nominal = 2.0
        range = [1.0, 4.0]

        [fe_brake.parameters.friction_scale]
        unit = "1"
        nominal = 1.0
        range = [0.5, 1.5]

        """) + "\n".join(terms) + textwrap.dedent("""
        [analysis]
        disc_speeds = [2.0, 3.0]
        band_hz = [0.0, 2500.0]
        sigma_range_per_s = [-300.0, 300.0]

        [reduction]
        cluster_tolerance = 0.02
        eigenvalue_tolerance = 1e-8
        backward_error_tolerance = 1e-10
        training_points = 17

        [propensity.inputs.friction_scale]
        distribution = "uniform"
        low = 0.9
        high = 1.1
        """)
    path = folder / "brake.toml"
    path.write_text(text)
    return path


def _dense(path, omega, scale=1.0):
    b = load_fe_config(path)["fe_brake"]
    M, D, K = b.matrices({"Omega": omega, "friction_scale": scale})
    return solve_region_dense(M, D, K, REGION).eigenvalues


def test_analyze_finds_the_dense_eigenvalues(brake_toml, tmp_path, capsys):
    assert main(["analyze", str(brake_toml), "--out", str(tmp_path), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "grid brake" in out and "coverage certified, both passes agree" in out
    res = json.loads((tmp_path / "analysis.json").read_text())
    assert [p["omega_rad_s"] for p in res["operating_points"]] == [2.0, 3.0]
    for p in res["operating_points"]:
        lam = np.array([m["sigma_per_s"] + 2j * np.pi * m["frequency_hz"] for m in p["modes"]])
        dense = _dense(brake_toml, p["omega_rad_s"])
        assert lam.size == dense.size
        # each pair's backward error (reported, <= 1e-13 measured) times the modest condition of this
        # model keeps the two solves within 1e-9 |lambda| of each other
        assert max(np.min(np.abs(lam - z)) / abs(z) for z in dense) < 1e-9
        assert all(m["backward_error"] < 1e-12 for m in p["modes"])
    assert (tmp_path / "noise_index.png").is_file()


def test_sweep_of_omega_on_the_reduction(brake_toml, tmp_path, capsys):
    assert main(["sweep", str(brake_toml), "--param", "omega", "--values", "1.0:4.0:13", "--out", str(tmp_path),
                 "--quiet"]) == 0
    sw = json.loads((tmp_path / "sweep_omega.json").read_text())
    omegas = np.array(sw["values"])
    k = 5  # Omega = 2.25: not a snapshot of the reduction over [1, 4]
    lam = np.array([t["sigma_per_s"][k] + 2j * np.pi * t["frequency_hz"][k] for t in sw["tracks"]
                    if t["frequency_hz"][k] is not None and np.isfinite(t["frequency_hz"][k])])
    dense = _dense(brake_toml, omegas[k])
    assert max(np.min(np.abs(lam - z)) for z in dense) / np.abs(dense).max() < 1e-7  # the reduction's tolerance 1e-8, x10
    assert (tmp_path / "sweep_omega.png").is_file()


def test_sweep_refuses_an_undeclared_parameter(brake_toml, tmp_path, capsys):
    assert main(["sweep", str(brake_toml), "--param", "friction_scal", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "friction_scale" in err and err.count("\n") == 1


def test_fmu_build_and_run(brake_toml, tmp_path, capsys):
    fmpy = pytest.importorskip("fmpy")
    path = tmp_path / "brake.fmu"
    assert main(["fmu", "build", str(brake_toml), "-o", str(path), "--quiet"]) == 0
    assert "reduced modes" in capsys.readouterr().out
    res = fmpy.simulate_fmu(str(path), start_time=0, stop_time=1, output_interval=1, start_values={"omega": 3.3})
    dense = _dense(brake_toml, 3.3)
    unstable = dense[dense.real > 0]
    assert int(res["n_unstable"][-1]) == unstable.size


def test_propensity_over_friction_scale(brake_toml, tmp_path, capsys):
    out = tmp_path / "p.jsonl"
    assert main(["propensity", str(brake_toml), "--samples", "8", "--workers", "1", "--out", str(out), "--quiet"]) == 0
    summary = json.loads(out.with_suffix(".json").read_text())
    assert summary["complete"] and summary["evaluated"] == 8
    rows = [json.loads(line) for line in out.read_text().splitlines() if '"index"' in line]
    for r in rows:  # each sample's largest growth rate against the dense solve at its friction scale (Omega = 3: nominal)
        dense = _dense(brake_toml, 3.0, r["inputs"]["friction_scale"])
        assert abs(r["max_sigma_per_s"] - dense.real.max()) <= 1e-7 * np.abs(dense).max()
    assert "friction_scale" in capsys.readouterr().out


def test_fe_configuration_refusals(brake_toml, tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(brake_toml.read_text().replace("[reduction]\n", "[reduction]\nparameters = [\"Omga\"]\n")
                   .replace('file = "', f'file = "{brake_toml.parent}/'))
    assert main(["analyze", str(bad), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "[reduction] parameters" in err and "Omega" in err and err.count("\n") == 1
    bad.write_text(brake_toml.read_text().replace("[analysis]", "[analysiss]").replace('file = "', f'file = "{brake_toml.parent}/'))
    assert main(["analyze", str(bad), "--out", str(tmp_path)]) == 2
    assert "analysis" in capsys.readouterr().err


def test_fmu_with_the_friction_factor_as_input_over_a_narrower_range(brake_toml, tmp_path, capsys):
    """``[reduction] parameters`` and ``ranges`` choose the FMU's inputs and their ranges."""
    fmpy = pytest.importorskip("fmpy")
    toml = tmp_path / "friction.toml"
    toml.write_text(brake_toml.read_text().replace(
        "[reduction]\n", "[reduction]\nparameters = [\"friction_scale\"]\nranges = {friction_scale = [0.9, 1.1]}\n")
        .replace('file = "', f'file = "{brake_toml.parent}/'))
    path = tmp_path / "friction.fmu"
    assert main(["fmu", "build", str(toml), "-o", str(path), "--quiet"]) == 0
    md = fmpy.read_model_description(str(path))
    inputs = {v.name: v for v in md.modelVariables if v.causality == "input"}
    assert "friction_scale" in inputs and "omega" not in inputs
    assert (float(inputs["friction_scale"].min), float(inputs["friction_scale"].max)) == (0.9, 1.1)
    res = fmpy.simulate_fmu(str(path), start_time=0, stop_time=1, output_interval=1, start_values={"friction_scale": 1.07})
    dense = _dense(brake_toml, 3.0, 1.07)  # Omega: the nominal point (last disc speed)
    assert int(res["n_unstable"][-1]) == int((dense.real > 0).sum())
    capsys.readouterr()
    for ranges, words in (("{friction_scal = [0.9, 1.1]}", ["friction_scale"]), ("{friction_scale = [0.4, 1.1]}", ["0.5", "declared"]),
                          ("{friction_scale = [1.1]}", ["[lower, upper]"])):
        toml.write_text(toml.read_text().split("ranges = ")[0] + f"ranges = {ranges}\n" + toml.read_text().split("ranges = ")[1]
                        .split("\n", 1)[1])
        assert main(["analyze", str(toml), "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err
        assert "[reduction] ranges" in err and all(w in err for w in words) and err.count("\n") == 1, err


def test_propensity_falls_back_to_exact_solves_when_the_reduction_falls_short(brake_toml, tmp_path, capsys):
    short = tmp_path / "short.toml"
    short.write_text(brake_toml.read_text().replace("training_points = 17", "training_points = 17\nmax_snapshots = 3")
                     .replace('file = "', f'file = "{brake_toml.parent}/'))
    out = tmp_path / "p.jsonl"
    assert main(["propensity", str(short), "--samples", "4", "--workers", "1", "--out", str(out)]) == 0
    assert "every sample is solved exactly" in capsys.readouterr().err
    for line in out.read_text().splitlines():
        r = json.loads(line)
        if "index" in r:
            dense = _dense(brake_toml, 3.0, r["inputs"]["friction_scale"])
            assert abs(r["max_sigma_per_s"] - dense.real.max()) <= 1e-9 * np.abs(dense).max()


@pytest.mark.parametrize("argv", [["tune"], ["discs"]])
def test_commands_of_the_paper_model_refuse_an_fe_brake(brake_toml, argv, capsys):
    assert main([*argv, str(brake_toml)]) == 2
    err = capsys.readouterr().err
    assert "imported FE brake" in err and err.count("\n") == 1


def test_propensity_on_two_processes_equals_one(brake_toml, tmp_path, capsys):
    """The reduced model travels to spawned worker processes (pickled) and gives the same samples."""
    rows = {}
    for workers in (1, 2):
        out = tmp_path / f"p{workers}.jsonl"
        assert main(["propensity", str(brake_toml), "--samples", "8", "--workers", str(workers), "--out", str(out),
                     "--quiet"]) == 0
        rows[workers] = sorted((r["index"], r["max_sigma_per_s"]) for r in map(json.loads, out.read_text().splitlines())
                               if "index" in r)
    assert rows[1] == rows[2]  # the same code on the same arrays in each process: equal to the bit


def test_full_sweep_is_the_exact_solve(brake_toml, tmp_path):
    assert main(["sweep", str(brake_toml), "--param", "friction_scale", "--values", "0.8,1.2", "--full", "--out",
                 str(tmp_path), "--quiet"]) == 0
    sw = json.loads((tmp_path / "sweep_friction_scale.json").read_text())
    for k, scale in enumerate(sw["values"]):
        lam = np.array([t["sigma_per_s"][k] + 2j * np.pi * t["frequency_hz"][k] for t in sw["tracks"]
                        if t["frequency_hz"][k] is not None and np.isfinite(t["frequency_hz"][k])])
        dense = _dense(brake_toml, 3.0, scale)  # Omega: the nominal point (last disc speed)
        assert lam.size == dense.size
        assert max(np.min(np.abs(lam - z)) / abs(z) for z in dense) < 1e-9

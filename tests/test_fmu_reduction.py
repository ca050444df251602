"""The FMU of a mode-wise parametric reduction (issue 16, item 4): the slave evaluates with the library's kernel.

A synthetic parametric QEP (40 DOFs, terms in Omega and 1/Omega and a friction-like factor) is
reduced over Omega (and friction_scale) with dense snapshots, frozen, built into an FMU and run
with fmpy. The slave runs the shipped copy of :mod:`squeal.mode_solve` on the frozen arrays with
the weights of the frozen coefficient texts: the same operations in the same order as
``ParametricReduction.solve`` in this process, so the outputs are equal bit for bit (bound 0);
against the exact dense solve of the full model they agree to the reduction's tolerance.
"""

import math
import zipfile

import numpy as np
import pytest

pytest.importorskip("pythonfmu", reason="building FMUs needs pythonfmu")
pytest.importorskip("fmpy", reason="running FMUs needs fmpy")

from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from test_fmu import Instance, unzipped

from fmu import build_fmu
from fmu.freeze import freeze_reduction
from squeal import mode_solve
from squeal.affine import AffineOperator, Parameter
from squeal.core.parametric import ParametricSystem
from squeal.core.parametric_reduction import reduce_parametric
from squeal.core.ranking import rank_modes
from squeal.core.region import Region, solve_region_dense
from squeal.errors import ParameterError

N_OUT = 5
REGION = Region(0.0, 1000.0, -200.0, 200.0)
BAND = (300.0, 1000.0)
RTOL = 1e-7  # the reductions' eigenvalue tolerance (relative to the largest |lambda| in the region)


def synthetic(n=40, seed=1) -> ParametricSystem:
    """M = I, C = C0 + Omega G (gyroscopic), K = K0 + friction_scale K1 (non-symmetric) + K2 / Omega."""
    rng = np.random.default_rng(seed)
    w = 2 * np.pi * np.linspace(150.0, 3000.0, n)
    a, b, c = (rng.standard_normal((n, n)) / n for _ in range(3))
    K1 = 2e5 * (a - a.T) + 1e5 * np.diag(rng.standard_normal(n))
    p = (Parameter("friction_scale", 1.0, "1", "factor on the friction terms", lower=0.0, upper=2.0),)
    M = AffineOperator((np.eye(n),), (1.0,))
    C = AffineOperator((2e-3 * np.diag(w), 2.0 * (b - b.T)), (1.0, "Omega"))
    K = AffineOperator((np.diag(w**2), K1, 1e5 * (c + c.T)), (1.0, "friction_scale", "1 / Omega"))
    return ParametricSystem(tuple(f"q{i}" for i in range(n)), M, C, K, p)


def dense_snapshot(M, D, K, region):
    r = solve_region_dense(M, D, K, region)
    return r.eigenvalues, r.vectors


def reduce(system, ranges, **kwargs):
    return reduce_parametric(system, REGION, ranges, base=system.point(0.0, 0.0, {"friction_scale": 1.3}),
                             snapshot=dense_snapshot, n_train=9, eigenvalue_rtol=RTOL, backward_tol=1e-8, **kwargs)


@pytest.fixture(scope="module")
def red(tmp_path_factory):
    """A reduction over Omega in [2, 8] rad/s (friction_scale fixed at 1.3, not its nominal 1) and its FMU."""
    system = synthetic()
    r = reduce(system, {"Omega": (2.0, 8.0)}, max_snapshots=12)
    assert r.converged and r.margin_ok and len(r.snapshots) > 3  # the nearest snapshot matters
    path = build_fmu(r, tmp_path_factory.mktemp("red") / "red.fmu", n_outputs=N_OUT, band_hz=BAND, omega=3.0,
                     model_name="Reduced")
    return {"system": system, "reduction": r, "path": path}


def library(r, values, band=BAND):
    """The outputs by the library: ``ParametricReduction.solve`` ranked as the FMU ranks them."""
    return rank_modes(r.solve(r.at_values(values), vectors=False), band, N_OUT)


def test_validate_and_inputs(red):
    path = red["path"]
    assert validate_fmu(str(path)) == []
    v = {x.name: x for x in read_model_description(str(path)).modelVariables}
    inputs = [k for k, x in v.items() if x.causality == "input"]
    assert inputs == ["omega"]  # only the varied parameter; friction_scale keeps the base value 1.3
    assert (float(v["omega"].min), float(v["omega"].max), float(v["omega"].start)) == (2.0, 8.0, 3.0)
    assert v["omega"].unit == "rad/s" and v["omega"].displayUnit == "rpm"
    assert "region" in v["band_low"].description


def test_the_fmu_ships_the_library_kernel_verbatim(red):
    with zipfile.ZipFile(red["path"]) as z:
        module = z.read("resources/slavemodule.txt").decode().strip()
        shipped = z.read(f"resources/{module}_mode_solve.py").decode()
        assert "resources/reduction.npz" in z.namelist() and "resources/terms.npz" not in z.namelist()
    with open(mode_solve.__file__, encoding="utf-8") as fh:
        assert shipped == fh.read()


def test_outputs_equal_the_reduction_solve(red):
    """Omega ramps over its whole range: at every step the FMU's outputs are the library's, bit for bit."""
    r = red["reduction"]
    signals = np.array([(0.0, 2.0), (1.0, 8.0)], dtype=[("time", float), ("omega", float)])
    names = ["omega", "status", "n_modes", "n_unstable", "max_sigma", "max_noise_index", "dominant_frequency"] + [
        f"mode[{i}].{f}" for i in range(1, N_OUT + 1) for f in ("sigma", "frequency", "noise_index")]
    res = simulate_fmu(unzipped(red["path"]), stop_time=1.0, output_interval=0.05, input=signals, output=names)
    assert len(res) >= 20 and res["omega"].min() == 2.0 and res["omega"].max() > 7.5
    for row in res:
        want = library(r, {"Omega": float(row["omega"])})
        assert row["status"] == 0
        for k in names[2:]:
            assert row[k] == want[k], (k, row["omega"])  # the same code on the same arrays: bound 0
    assert res["n_modes"].min() >= N_OUT


def test_outputs_agree_with_the_exact_solve_to_the_reduction_tolerance(red):
    """Independent check: the dense solve of the full 40-DOF model at points between the snapshots."""
    system, r = red["system"], red["reduction"]
    inst = Instance(red["path"], "exact", unzipped(red["path"]))
    try:
        inst.init()
        t = 0.0
        for omega in (2.1, 4.77, 7.9):
            inst.set(omega=omega)
            inst.fmu.doStep(t, 0.1)
            t += 0.1
            point = r.point(omega=omega)
            lam = solve_region_dense(*system.matrices(point), REGION).eigenvalues
            got = inst.outputs()
            lam_max = np.abs(lam).max()
            for i in range(1, N_OUT + 1):
                z = complex(got[f"mode[{i}].sigma"], 2 * math.pi * got[f"mode[{i}].frequency"])
                # the reduction's first-order error estimate is within RTOL |lambda|_max at its training points;
                # a factor 10 between them (measured here: < 1e-9 |lambda|_max)
                assert np.min(np.abs(lam - z)) <= 10 * RTOL * lam_max, (omega, i)
        inst.fmu.terminate()
    finally:
        inst.free()


@pytest.mark.parametrize("value", [1.99, 8.01, float("nan")])
def test_a_value_outside_the_range_is_refused(red, value):
    inst = Instance(red["path"], "out", extract(str(red["path"])))
    try:
        inst.init()
        inst.set(omega=value)
        want = "omega must lie in [2.0, 8.0]" if math.isfinite(value) else "omega must be finite"
        assert want in inst.log.text()
        assert inst.get("status", "refused_input") == {"status": 1 if math.isfinite(value) else 2,
                                                       "refused_input": inst.vars["omega"].valueReference}
        assert inst.get("omega")["omega"] == 3.0
        with pytest.raises(FMICallException) as err:
            inst.fmu.doStep(0.0, 0.1)
        assert err.value.status == 2  # fmi2Discard
        out = inst.outputs()
        assert math.isnan(out["mode[1].sigma"]) and out["n_modes"] == -1
        inst.set(omega=8.0)  # the end of the range is accepted
        inst.fmu.doStep(0.1, 0.1)
        assert inst.get("mode[1].frequency")["mode[1].frequency"] == library(red["reduction"], {"Omega": 8.0})["mode[1].frequency"]
        inst.fmu.terminate()
    finally:
        inst.free()


def test_build_refuses_bad_starts_and_fixed_inputs(red, tmp_path):
    r = red["reduction"]
    with pytest.raises(ParameterError, match=r"start value of Omega must lie in the reduction's range \[2.0, 8.0\]"):
        build_fmu(r, tmp_path / "a.fmu", omega=9.0)
    with pytest.raises(ParameterError, match="'mu' is not an input of the reduction's FMU"):
        build_fmu(r, tmp_path / "b.fmu", mu=0.3)
    with pytest.raises(ParameterError, match="'friction_scale' is not an input"):
        build_fmu(r, tmp_path / "c.fmu", start={"friction_scale": 1.0})
    with pytest.raises(ParameterError, match="start values by name are for a ParametricReduction"):
        build_fmu(red["system"], tmp_path / "d.fmu", start={"friction_scale": 1.0})


def test_freeze_keeps_the_padded_arrays_and_the_base(red):
    r = red["reduction"]
    a = freeze_reduction(r)
    assert a["M"].shape[1] == r.modes and a["starts"].shape[:2] == (r.modes, len(r.snapshots))
    assert list(a["names"]) == ["Omega"] and list(a["snapshots"][:, 0]) == [s["Omega"] for s in r.snapshots]
    assert dict(zip(a["base_names"], a["base_values"])) == {"mu": 0.0, "friction_scale": 1.3}
    assert list(a["K_coefficient"]) == [c.text for c in r.system.K.coefficients] and "Omega" in a["K_coefficient"][2]
    with pytest.raises(ParameterError, match="expected a ParametricReduction"):
        freeze_reduction(red["system"])


def test_fmi3_with_two_varied_parameters(tmp_path):
    pytest.importorskip("pythonfmu3", reason="the FMI 3.0 variant needs pythonfmu3")
    r = reduce(synthetic(), {"Omega": (2.0, 8.0), "friction_scale": (0.5, 1.5)}, max_snapshots=12)
    path = build_fmu(r, tmp_path / "red3.fmu", n_outputs=N_OUT, band_hz=BAND, model_name="Reduced3", fmi_version=3)
    assert validate_fmu(str(path)) == []
    v = {x.name: x for x in read_model_description(str(path)).modelVariables}
    assert [k for k, x in v.items() if x.causality == "input"] == ["omega", "friction_scale"]
    # the start values are the base point, every varied parameter of which reduce_parametric puts in its range
    assert float(v["friction_scale"].start) == 1.3 and float(v["omega"].start) == r.base.omega == 2.0
    signals = np.array([(0.0, 2.0, 0.5), (1.0, 8.0, 1.5)],
                       dtype=[("time", float), ("omega", float), ("friction_scale", float)])
    res = simulate_fmu(unzipped(path), stop_time=1.0, output_interval=0.1, input=signals,
                       output=["omega", "friction_scale", "n_modes", "sigma", "frequency", "noise_index"])
    assert len(res) >= 10
    for row in res:
        want = library(r, {"Omega": float(row["omega"]), "friction_scale": float(row["friction_scale"])})
        assert row["n_modes"] == want["n_modes"]
        for i in range(N_OUT):
            for f in ("sigma", "frequency", "noise_index"):
                assert row[f][i] == want[f"mode[{i + 1}].{f}"]


def test_bench_runs_the_fmu_and_compares_with_the_library(red):
    """`fmu.bench.bench_reduction_fmu` (no timing asserted: speed belongs in `squeal bench`)."""
    from fmu.bench import bench_reduction_fmu

    out = bench_reduction_fmu(red["reduction"], repeats=3, n_outputs=N_OUT, band_hz=BAND)
    assert out["ok_steps"] == 6 and out["max_relative_difference"] == 0.0
    assert out["modes"] == red["reduction"].modes and out["step_changed_median_s"] > 0

"""The FMI 2.0 FMU of a frozen model (issue 6): validation, results against the library, instances, errors, importers."""

import dataclasses
import json
import math
import re
import subprocess
import sys
import zipfile
from ctypes import byref
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pythonfmu", reason="building FMUs needs pythonfmu")
fmpy = pytest.importorskip("fmpy", reason="running FMUs needs fmpy")

from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.validation import validate_fmu
from toy import toy_stationary

from fmu import build_fmu
from squeal import AnnularPlate, InnerEdge
from squeal.affine import AffineOperator, Parameter
from squeal.core.coupling import DISC_DAMPING, STATIONARY_DAMPING, couple
from squeal.core.eigen import spectrum
from squeal.errors import ParameterError
from squeal.expression import Expression
from squeal.core.minimal import two_dof
from squeal.core.parametric import FRICTION, ParametricSystem
from squeal.core.ranking import expected_outputs, rank_modes
from squeal.stationary import Damping
from squeal.stationary.damping import damping_matrix

N_OUT = 6
BAND = (500.0, 12000.0)


def disc_modes(xi):
    plate = AnnularPlate(0.045, 0.133, 0.012, 1.2e11, 0.211, 7200.0, InnerEdge.clamped(), damping_ratio=xi)
    return plate.modes(range(1), 4)


def toy_brake(stationary_ratio=0.0, disc_ratio=0.0, explicit=False):
    """The toy brake with both damping ratios as parameters (the toy's Damping("none") is modal damping at
    ratio 0); *explicit*: the stationary damping as a given matrix instead (a constant term, no parameter)."""
    st = toy_stationary()
    if stationary_ratio:
        st = dataclasses.replace(st, damping=Damping("modal", stationary_ratio))
    return couple(st, disc_modes(disc_ratio), damping=damping_matrix(st) if explicit else None)


def springy_two_dof(pin_unit="N m/rad") -> ParametricSystem:
    """The 2-DOF model with a friction-layer factor and a rotational spring (units "1" and N m/rad)."""
    K = AffineOperator((np.diag([1e5, 0.0]), np.diag([0.0, 1.0])), ("friction_layer_factor", "pin_rotation"))
    return two_dof(c=2.0).add_terms(K=K, parameters=(
        Parameter("friction_layer_factor", 1.0, "1", "factor on the friction-layer stiffness", lower=0.0),
        Parameter("pin_rotation", 2e4, pin_unit, "rotational stiffness of the pin", lower=0.0)))


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """Two FMUs built once: the toy brake (with both damping parameters) and the springy 2-DOF model."""
    d = tmp_path_factory.mktemp("fmu")
    brake = toy_brake()
    assert {STATIONARY_DAMPING, DISC_DAMPING} <= set(brake.system.parameter_names)
    toy_path = build_fmu(brake.system, d / "toy.fmu", n_outputs=N_OUT, band_hz=BAND, mu=0.3, omega=5.0,
                         model_name="ToyBrake")
    two = springy_two_dof()
    two_path = build_fmu(two, d / "two.fmu", n_outputs=2, mu=0.1, omega=1.0, model_name="TwoDof")
    return {"dir": d, "toy": toy_path, "toy_system": brake.system, "two": two_path, "two_system": two}


class Logged:
    """The messages of one instance, from the process-wide log below."""

    def __init__(self, instance):
        self.instance = instance

    @property
    def messages(self):
        return [(st, cat, msg) for name, st, cat, msg in _MESSAGES if name == self.instance]

    def text(self):
        return "\n".join(m for _, _, m in self.messages)


# fmpy's logger proxy (fmpy/logging) formats the variadic message in C and forwards it to ONE
# process-wide Python logger (a static in its C code): the last one registered. So the tests
# register one logger, once, and keep it alive for the whole process (a collected ctypes
# callback left in that static crashes the process at the next log message).
_MESSAGES = []


def _log(env, instance, status, category, message):
    text = message.decode("utf-8", "replace")
    _MESSAGES.append(((instance or b"").decode(), status, (category or b"").decode(), text))
    print(f"[{['OK', 'WARNING', 'DISCARD', 'ERROR', 'FATAL', 'PENDING'][status]}] {text}")


_CALLBACKS = fmi2CallbackFunctions()
_CALLBACKS.logger = fmi2CallbackLoggerTYPE(_log)
_CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
_CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
from fmpy.logging import addLoggerProxy

addLoggerProxy(byref(_CALLBACKS))


class Instance:
    """An FMU2Slave with name-based access."""

    def __init__(self, path, name, unzipdir):
        self.md = read_model_description(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        name = f"{name}-{len(_MESSAGES)}-{id(self)}"  # unique: messages are told apart by instance name
        self.log = Logged(name)
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(callbacks=_CALLBACKS, loggingOn=True)

    def init(self, **values):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.set(**values)
        self.fmu.exitInitializationMode()

    def set(self, **values):
        for k, x in values.items():
            self.fmu.setReal([self.vars[k].valueReference], [x])

    def get(self, *names):
        out = {}
        for n in names:
            v = self.vars[n]
            out[n] = (self.fmu.getInteger if v.type == "Integer" else self.fmu.getReal)([v.valueReference])[0]
        return out

    def outputs(self):
        return self.get(*[v.name for v in self.md.modelVariables if v.causality == "output"])

    def free(self):
        self.fmu.freeInstance()


_UNZIPPED = {}


def unzipped(path) -> str:
    """The FMU extracted once (simulate_fmu on the folder). Passing the .fmu file itself makes
    simulate_fmu extract it to a temporary folder each time; with pythonfmu 0.7.0 FMUs such a
    process sometimes aborts at interpreter exit ("corrupted double-linked list"), see fmu/README.md."""
    key = str(path)
    if key not in _UNZIPPED:
        _UNZIPPED[key] = extract(key)
    return _UNZIPPED[key]


def assert_outputs(got: dict, want: dict, rtol=1e-9):
    for k, w in want.items():
        if k in got:
            g = got[k]
            assert g == pytest.approx(w, rel=rtol, abs=0.0), f"{k}: FMU {g!r}, library {w!r}"


# -- the model description ---------------------------------------------------------------------------

def test_validate_fmu_reports_no_problems(built):
    assert validate_fmu(str(built["toy"])) == []
    assert validate_fmu(str(built["two"])) == []


def test_variables_units_and_structure(built):
    md = read_model_description(str(built["toy"]))
    v = {x.name: x for x in md.modelVariables}
    inputs = [x.name for x in md.modelVariables if x.causality == "input"]
    assert inputs == ["mu", "omega", "fluid"]
    params = [x.name for x in md.modelVariables if x.causality == "parameter"]
    assert params == ["stationary_damping_ratio", "disc_damping_ratio", "band_low", "band_high"]
    assert v["mu"].unit == "1" and v["omega"].unit == "rad/s" and v["omega"].displayUnit == "rpm"
    assert v["fluid"].unit == "N/m" and float(v["fluid"].start) == 1e7
    assert v["mode[1].sigma"].unit == "1/s" and v["mode[6].frequency"].unit == "Hz"
    assert v["dominant_frequency"].unit == "Hz" and v["n_unstable"].type == "Integer"
    assert "swap" in v["mode[1].noise_index"].description and "swap" in v["dominant_frequency"].description
    assert all(x.description for x in md.modelVariables)
    units = {u.name: u for u in md.unitDefinitions}
    assert units["rad/s"].baseUnit.rad == 1 and units["rad/s"].baseUnit.s == -1
    assert units["rad/s"].displayUnits[0].name == "rpm"
    assert units["rad/s"].displayUnits[0].factor == pytest.approx(60 / (2 * math.pi))
    assert units["N/m"].baseUnit.kg == 1 and units["N/m"].baseUnit.s == -2
    outputs = [x for x in md.modelVariables if x.causality == "output"]
    assert len(outputs) == 7 + 3 * N_OUT  # 5 summaries, status, refused_input, 3 per ranked mode
    assert v["status"].type == "Integer" and v["refused_input"].type == "Integer"
    assert [u.variable for u in md.outputs] == outputs
    assert all(u.dependencies == [] for u in md.outputs)  # no direct feed-through
    knowns = [x for x in md.modelVariables if x.causality in ("input", "parameter")]
    assert [u.variable for u in md.initialUnknowns] == outputs
    assert all(u.dependencies == knowns for u in md.initialUnknowns)
    two = {x.name: x for x in read_model_description(str(built["two"])).modelVariables}
    assert two["friction_layer_factor"].unit == "1" and two["pin_rotation"].unit == "N.m/rad"


def test_slave_has_unique_module_and_no_squeal(built):
    names = []
    for key in ("toy", "two"):
        with zipfile.ZipFile(built[key]) as z:
            module = z.read("resources/slavemodule.txt").decode().strip()
            source = z.read(f"resources/{module}.py").decode()
            spec = json.loads(z.read("resources/interface.json"))
            assert "resources/terms.npz" in z.namelist()
            core = z.read(f"resources/{spec['core_module']}.py").decode()
            expression = z.read(f"resources/{spec['expression_module']}.py").decode()
        assert spec["core_module"] == f"{module}_core" and spec["expression_module"] == f"{module}_expression"
        for text in (source, core, expression):
            assert not re.search(r"^[ \t]*(import|from)[ \t]+(squeal|fmu)\b", text, re.MULTILINE)
        assert module.startswith("squeal_fmu2_") and spec["module"] == module
        names.append(module)
    assert names[0] != names[1]


def test_fmu_runs_without_squeal(built):
    """A fresh interpreter in which squeal cannot be imported runs the FMU (it needs numpy and scipy only)."""
    script = (
        "import sys\n"
        "sys.modules['squeal'] = None; sys.modules['fmu'] = None  # any import of them fails\n"
        "from fmpy import simulate_fmu\n"
        "from fmpy import extract\n"
        f"r = simulate_fmu(extract({str(built['two'])!r}), stop_time=0.2, output_interval=0.1,"
        " output=['n_unstable', 'mode[1].sigma'])\n"
        "print('OK', r['mode[1].sigma'][-1], flush=True)\n"
        "import os; os._exit(0)  # skip the interpreter teardown (see unzipped())\n"
    )
    run = subprocess.run([sys.executable, "-c", script], check=False, capture_output=True, text=True, timeout=120,
                         cwd=str(built["dir"]))
    assert run.returncode == 0, run.stderr
    want = expected_outputs(built["two_system"], 0.1, 1.0, n_outputs=2)["mode[1].sigma"]
    assert float(run.stdout.split("OK")[1]) == pytest.approx(want, rel=1e-9)


def test_module_name_is_a_hash_of_the_frozen_model(tmp_path):
    def module(path):
        with zipfile.ZipFile(path) as z:
            return z.read("resources/slavemodule.txt").decode().strip()

    a = module(build_fmu(two_dof(), tmp_path / "a.fmu"))
    b = module(build_fmu(two_dof(), tmp_path / "b.fmu"))
    c = module(build_fmu(two_dof(k3=1.1e6), tmp_path / "c.fmu"))
    assert a == b != c


# -- results against the library ---------------------------------------------------------------------

def test_simulate_with_input_table_matches_library(built):
    system = built["toy_system"]
    # mu ramps 0.3 -> 0.8, Omega steps 5 -> 60 -> -20 rad/s, the fluid spring steps too
    signals = np.array([(0.0, 0.3, 5.0, 1e7), (0.4, 0.5, 5.0, 1e7), (0.4, 0.5, 60.0, 1e7), (0.7, 0.65, 60.0, 3e7),
                        (0.7, 0.65, -20.0, 3e7), (1.0, 0.8, -20.0, 3e7)],
                       dtype=[("time", float), ("mu", float), ("omega", float), ("fluid", float)])
    md = read_model_description(str(built["toy"]))
    names = [v.name for v in md.modelVariables if v.causality in ("input", "output")]
    res = simulate_fmu(unzipped(built["toy"]), stop_time=1.0, output_interval=0.05, input=signals, output=names)
    assert len(res) >= 20
    mus = set()
    for row in res:
        want = expected_outputs(system, row["mu"], row["omega"], {"fluid": row["fluid"]}, band_hz=BAND, n_outputs=N_OUT)
        assert_outputs({n: row[n] for n in names}, want)
        mus.add(float(row["mu"]))
    assert min(mus) == pytest.approx(0.3) and max(mus) > 0.75
    assert {round(float(o), 6) for o in res["omega"]} == {5.0, 60.0, -20.0}
    assert res["n_unstable"].max() > 0  # the toy brake without damping has unstable modes


def test_damping_parameters_are_exact(built):
    """Damping ratios set at initialisation give the brake assembled at those ratios (not only the frozen one):
    the reference has the modal stationary damping at ratio 0.01 as a given matrix (no ratio parameter) and
    the disc modes at ratio 0.02 (its nominal value)."""
    xd, xs = 0.02, 0.01
    res = simulate_fmu(unzipped(built["toy"]), stop_time=0.1, output_interval=0.1,
                       start_values={"disc_damping_ratio": xd, "stationary_damping_ratio": xs, "mu": 0.7, "omega": 40.0},
                       output=["mode[1].sigma", "mode[1].frequency", "mode[2].sigma", "max_sigma", "mu"])
    rebuilt = toy_brake(stationary_ratio=xs, disc_ratio=xd, explicit=True).system
    assert STATIONARY_DAMPING not in rebuilt.parameter_names and rebuilt.nominal_values[DISC_DAMPING] == xd
    want = expected_outputs(rebuilt, 0.7, 40.0, band_hz=BAND, n_outputs=N_OUT)
    for row in res:
        for k in ("mode[1].sigma", "mode[1].frequency", "mode[2].sigma", "max_sigma"):
            assert row[k] == pytest.approx(want[k], rel=1e-9)
    # and the damping changed the answer
    frozen = expected_outputs(built["toy_system"], 0.7, 40.0, band_hz=BAND, n_outputs=N_OUT)
    assert abs(frozen["max_sigma"] - want["max_sigma"]) > 1.0


def test_projected_system_with_damping_parameters_is_exact():
    """The projected brake at new damping ratios (0.01, 0.02 against the nominal 0.002, 0.001) equals the
    projection of the brake assembled at those ratios (modal stationary damping as a given matrix)."""
    from squeal.core.subspace import project_modes

    b0, b1 = toy_brake(0.002, 0.001), toy_brake(0.01, 0.02, explicit=True)
    p0, p1 = project_modes(b0.system, n_modes=30), project_modes(b1.system, n_modes=30)
    assert p0.system.nominal_values[DISC_DAMPING] == 0.001 and p0.system.nominal_values[STATIONARY_DAMPING] == 0.002
    assert STATIONARY_DAMPING not in p1.system.parameter_names
    lam0 = spectrum(p0.system.at(p0.system.point(0.6, 20.0, {DISC_DAMPING: 0.02, STATIONARY_DAMPING: 0.01}))).eigenvalues
    lam1 = spectrum(p1.system.at(p1.system.point(0.6, 20.0))).eigenvalues
    assert np.max(np.abs(lam0 - lam1) / np.abs(lam1)) < 1e-12
    # and the ratios changed the answer
    lam_nominal = spectrum(p0.system.at(p0.system.point(0.6, 20.0))).eigenvalues
    assert np.max(np.abs(lam_nominal - lam1) / np.abs(lam1)) > 1e-4


def test_outputs_valid_after_initialisation_and_recomputed_only_on_change(built):
    system = built["toy_system"]
    inst = Instance(built["toy"], "a", extract(str(built["toy"])))
    try:
        inst.init(mu=0.55, omega=12.0)
        assert inst.get("solves")["solves"] == 1
        assert_outputs(inst.outputs(), expected_outputs(system, 0.55, 12.0, band_hz=BAND, n_outputs=N_OUT))
        inst.fmu.doStep(0.0, 0.1)
        inst.set(mu=0.55)  # the same value: nothing to recompute
        inst.fmu.doStep(0.1, 0.1)
        assert inst.get("solves")["solves"] == 1
        inst.set(mu=0.6)
        assert inst.get("solves")["solves"] == 1  # inputs are taken at the next doStep
        inst.fmu.doStep(0.2, 0.1)
        assert inst.get("solves")["solves"] == 2
        assert_outputs(inst.outputs(), expected_outputs(system, 0.6, 12.0, band_hz=BAND, n_outputs=N_OUT))
    finally:
        inst.free()


def test_two_instances_and_two_fmus_in_one_process(built):
    sys_toy, sys_two = built["toy_system"], built["two_system"]
    a = Instance(built["toy"], "a", extract(str(built["toy"])))
    b = Instance(built["toy"], "b", extract(str(built["toy"])))
    c = Instance(built["two"], "c", extract(str(built["two"])))
    try:
        a.init(mu=0.3, omega=5.0)
        b.init(mu=0.8, omega=-30.0)
        c.init(mu=0.4, omega=1.0)
        t = 0.0
        for step in range(3):
            a.set(mu=0.3 + 0.1 * step)
            b.set(fluid=1e7 * (step + 1))
            c.set(mu=0.4 + 0.05 * step, pin_rotation=2e4 * (step + 1))
            for x in (a, b, c):
                x.fmu.doStep(t, 0.1)
            t += 0.1
            assert_outputs(a.outputs(), expected_outputs(sys_toy, 0.3 + 0.1 * step, 5.0, band_hz=BAND, n_outputs=N_OUT))
            assert_outputs(b.outputs(), expected_outputs(sys_toy, 0.8, -30.0, {"fluid": 1e7 * (step + 1)}, band_hz=BAND,
                                                         n_outputs=N_OUT))
            assert_outputs(c.outputs(), expected_outputs(sys_two, 0.4 + 0.05 * step, 1.0,
                                                         {"pin_rotation": 2e4 * (step + 1)}, n_outputs=2))
        assert c.outputs()["n_unstable"] == 1  # the 2-DOF model flutters above mu ~ 0.3
    finally:
        for x in (a, b, c):
            x.free()


def test_reset_and_reinitialise(built):
    system = built["toy_system"]
    inst = Instance(built["toy"], "r", extract(str(built["toy"])))
    try:
        inst.init(mu=0.7, omega=50.0, band_high=8000.0)
        inst.fmu.doStep(0.0, 0.1)
        inst.set(band_high=9000.0)  # a fixed parameter after initialisation: refused
        assert "band_high is a fixed parameter" in inst.log.text()
        with pytest.raises(FMICallException):
            inst.fmu.doStep(0.1, 0.1)
        assert inst.get("band_high")["band_high"] == 8000.0
        inst.fmu.reset()
        inst.init(mu=0.4, band_high=9000.0)  # omega back at its start value 5, band_high may change again
        assert inst.get("omega", "band_high", "solves") == {"omega": 5.0, "band_high": 9000.0, "solves": 1}
        assert_outputs(inst.outputs(), expected_outputs(system, 0.4, 5.0, band_hz=(BAND[0], 9000.0), n_outputs=N_OUT))
        inst.fmu.doStep(0.0, 0.1)
        inst.fmu.terminate()
    finally:
        inst.free()


# -- bad inputs ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("name,value,words,status", [
    ("mu", -0.1, r"mu must lie in \[0.0, 10.0\] but found -0.1", 1),
    ("mu", float("nan"), "mu must be finite but found nan", 2),
    ("omega", float("inf"), "omega must be finite but found inf", 2),
    ("fluid", -1.0, r"fluid must lie in \[0.0, [0-9.e+]+\] but found -1.0", 1),
])
def test_bad_inputs_are_refused_with_an_error_status_and_a_message(built, name, value, words, status):
    system = built["toy_system"]
    inst = Instance(built["toy"], "bad", extract(str(built["toy"])))
    try:
        inst.init(mu=0.5, omega=10.0)
        before = inst.get(name)[name]
        inst.set(**{name: value})  # pythonfmu 0.7.0 cannot return fmi2Error from fmi2SetReal: logged, not taken
        assert any(s == 3 and re.search(words, m) for s, _, m in inst.log.messages), inst.log.text()
        assert inst.get(name)[name] == before
        # the refusal is visible without the log: status (1 out of range, 2 not finite) and the variable
        assert inst.get("status", "refused_input") == {"status": status,
                                                       "refused_input": inst.vars[name].valueReference}
        with pytest.raises(FMICallException) as err:  # the next step is refused ...
            inst.fmu.doStep(0.0, 0.1)
        assert err.value.status == 2  # fmi2Discard
        assert "step refused" in inst.log.text()
        out = inst.outputs()  # ... and no output pretends to be valid
        assert math.isnan(out["max_sigma"]) and math.isnan(out["mode[1].frequency"]) and out["n_modes"] == -1
        assert inst.get("solves")["solves"] == 1
        inst.set(**{name: before})  # a valid value lifts the refusal
        inst.fmu.doStep(0.1, 0.1)
        assert_outputs(inst.outputs(), expected_outputs(system, 0.5, 10.0, band_hz=BAND, n_outputs=N_OUT))
        assert inst.get("status", "refused_input") == {"status": 0, "refused_input": -1}
        inst.fmu.terminate()
    finally:
        inst.free()


def test_bad_parameters_are_refused(built):
    system = built["toy_system"]
    inst = Instance(built["toy"], "badp", extract(str(built["toy"])))
    try:
        inst.init(stationary_damping_ratio=1.5, band_low=-3.0)
        text = inst.log.text()
        assert "stationary_damping_ratio must lie in [0.0, 1.0] but found 1.5" in text
        assert "band_low must lie in [0.0, inf] but found -3.0" in text
        assert math.isnan(inst.outputs()["mode[1].sigma"])
        with pytest.raises(FMICallException):
            inst.fmu.doStep(0.0, 0.1)
        inst.fmu.reset()
        inst.init(band_low=9000.0, band_high=8000.0)
        assert "band_low (9000.0 Hz) must not exceed band_high (8000.0 Hz)" in inst.log.text()
        with pytest.raises(FMICallException):
            inst.fmu.doStep(0.0, 0.1)
        inst.fmu.reset()
        inst.init()
        assert_outputs(inst.outputs(), expected_outputs(system, 0.3, 5.0, band_hz=BAND, n_outputs=N_OUT))
    finally:
        inst.free()


def test_bad_input_in_a_simulation_stops_it_with_the_message(built, capsys):
    """fmpy ends the simulation at the discarded step: the last row is NaN, the log says why."""
    signals = np.array([(0.0, 0.3, 5.0, 1e7), (0.5, 0.3, 5.0, 1e7), (0.5, -0.2, 5.0, 1e7), (1.0, -0.2, 5.0, 1e7)],
                       dtype=[("time", float), ("mu", float), ("omega", float), ("fluid", float)])
    res = simulate_fmu(unzipped(built["toy"]), stop_time=1.0, output_interval=0.1, input=signals,
                       output=["mu", "max_sigma", "n_modes"], debug_logging=True)
    assert res["time"][-1] == pytest.approx(0.5)
    assert np.all(np.isfinite(res["max_sigma"][:-1])) and np.isnan(res["max_sigma"][-1])
    assert res["mu"][-1] == 0.3 and res["n_modes"][-1] == -1
    out = capsys.readouterr().out
    assert "[ERROR] mu must lie in [0.0, 10.0] but found -0.2" in out and "step refused" in out


def test_numerical_failure_discards_the_step_and_outputs_nan(tmp_path):
    """M = (1 - d mu) I is singular at mu = 1: the step is discarded, the outputs are NaN, a message says why."""
    eye = np.eye(2)
    system = ParametricSystem(("a", "b"), AffineOperator((eye, -eye), (1.0, FRICTION)),
                              AffineOperator.single(0.1 * eye), AffineOperator.single(np.array([[1e6, 1e5], [1e5, 2e6]])))
    path = build_fmu(system, tmp_path / "singular.fmu", n_outputs=2, mu=0.2, omega=1.0, model_name="Singular")
    assert validate_fmu(str(path)) == []
    inst = Instance(path, "s", extract(str(path)))
    try:
        inst.init()
        assert inst.outputs()["n_modes"] == 2
        inst.set(mu=1.0)
        with pytest.raises(FMICallException) as err:
            inst.fmu.doStep(0.0, 0.1)
        assert err.value.status == 2  # fmi2Discard
        assert "eigen solve failed at mu = 1.0" in inst.log.text()
        out = inst.outputs()
        assert math.isnan(out["max_sigma"]) and math.isnan(out["mode[1].frequency"]) and out["n_modes"] == -1
        inst.set(mu=0.3)  # a valid point again
        inst.fmu.doStep(0.1, 0.1)
        assert_outputs(inst.outputs(), expected_outputs(system, 0.3, 1.0, n_outputs=2))
    finally:
        inst.free()


# -- refusals a host reads without logging: status, refused_input, ranges, conditioning, steps ---------

STATUS_NAMES = ("OK", "OUT_OF_RANGE", "NOT_FINITE", "EIGEN_SOLVE_FAILED", "ILL_CONDITIONED", "BAD_STEP",
                "FIXED_PARAMETER", "NOT_SETTABLE", "INTERNAL_ERROR")


def test_status_codes_are_the_documented_ones():
    from fmu import slave_core

    assert tuple(slave_core.STATUS[k] for k in range(len(STATUS_NAMES))) == STATUS_NAMES
    readme = (Path(slave_core.__file__).parent / "README.md").read_text()
    for code, name in enumerate(STATUS_NAMES):
        assert f"| {code} | `{name}` |" in readme


def test_simulation_with_logging_off_reports_the_refusal_in_status(built):
    """fmpy's default (logging off, no message reaches the host) with mu = -1: status and refused_input say why."""
    md = read_model_description(str(built["toy"]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    res = simulate_fmu(unzipped(built["toy"]), stop_time=1.0, output_interval=0.1, start_values={"mu": -1.0},
                       output=["mu", "status", "refused_input", "max_sigma", "mode[1].frequency", "n_modes"])
    assert res["time"][-1] == 0.0  # the first step was discarded and fmpy stopped
    assert np.all(res["status"] == 1)  # OUT_OF_RANGE
    assert np.all(res["refused_input"] == vr["mu"])
    assert np.all(np.isnan(res["max_sigma"])) and np.all(np.isnan(res["mode[1].frequency"]))
    assert np.all(res["n_modes"] == -1) and np.all(res["mu"] == 0.3)  # the refused value was not taken


def test_every_input_declares_min_and_max(built, built3):
    for path in (built["toy"], built["two"], built3["path"]):
        md = read_model_description(str(path))
        for v in md.modelVariables:
            if v.causality != "input":
                continue
            assert v.min is not None and v.max is not None, (path.name, v.name)
            assert float(v.min) <= float(v.start) <= float(v.max), (path.name, v.name)
        v = {x.name: x for x in md.modelVariables}
        assert (float(v["mu"].min), float(v["mu"].max)) == (0.0, 10.0)  # squeal.model.config [analysis] friction_coefficient
        assert (float(v["omega"].min), float(v["omega"].max)) == (-1e4, 1e4)  # and disc_speeds
    # stiffness limits from the conditioning: well above the start values (a couple of decades is not refused)
    v = {x.name: x for x in read_model_description(str(built["toy"])).modelVariables}
    assert float(v["fluid"].min) == 0.0 and float(v["fluid"].max) > 1e3 * float(v["fluid"].start)
    two = {x.name: x for x in read_model_description(str(built["two"])).modelVariables}
    for name in ("friction_layer_factor", "pin_rotation"):
        assert float(two[name].max) > 100 * float(two[name].start)


def _refusal(inst):
    return inst.get("status", "refused_input")


def test_stiffness_above_its_conditioning_limit_is_refused_as_ill_conditioned(built):
    """fluid = 1e30 (the issue's example) and 2 x the declared max: ILL_CONDITIONED naming fluid; half the max is answered."""
    system = built["toy_system"]
    inst = Instance(built["toy"], "stiff", extract(str(built["toy"])))
    k_max = float(inst.vars["fluid"].max)
    try:
        inst.init(mu=0.5, omega=10.0)
        for k in (1e30, 2 * k_max):
            inst.set(fluid=k)
            assert _refusal(inst) == {"status": 4, "refused_input": inst.vars["fluid"].valueReference}
            assert "in-band eigenvalues are decided by rounding" in inst.log.text()
            assert math.isnan(inst.outputs()["max_sigma"])
            with pytest.raises(FMICallException) as err:
                inst.fmu.doStep(0.0, 0.1)
            assert err.value.status == 2  # fmi2Discard
        inst.set(fluid=0.5 * k_max)  # within the limit: the library's answer
        inst.fmu.doStep(0.0, 0.1)
        assert _refusal(inst) == {"status": 0, "refused_input": -1}
        assert_outputs(inst.outputs(), expected_outputs(system, 0.5, 10.0, {"fluid": 0.5 * k_max}, band_hz=BAND,
                                                        n_outputs=N_OUT))
        for t, k in ((0.1, 1e5), (0.2, 1e9)):  # two decades either side of the start value 1e7
            inst.set(fluid=k)
            inst.fmu.doStep(t, 0.1)
            assert _refusal(inst)["status"] == 0
    finally:
        inst.free()


def centrifugal_two_dof(g=1e8) -> ParametricSystem:
    """2 DOFs with an Omega^2 stiffening term: at |Omega| = 1e4 rad/s (inside omega's range) the
    stiffest mode reaches |lambda| ~ 1e8 against ~1e3 for the soft one, (1e8/1e3)^2 eps/2 ~ 1e-6 > 1e-9."""
    K = AffineOperator((np.array([[1e6, -1e5], [-1e5, 2e6]]), np.diag([g, 0.0])), (1.0, "Omega ** 2"))
    return ParametricSystem(("a", "b"), AffineOperator.single(np.eye(2)), AffineOperator.single(np.diag([1.0, 2.0])), K)


def test_ill_conditioned_point_is_refused_by_the_check_on_the_assembled_matrices(tmp_path):
    """No input outside its range, but Omega^2 terms make the assembled K meaningless: refused, omega named."""
    system = centrifugal_two_dof()
    path = build_fmu(system, tmp_path / "centrifugal.fmu", n_outputs=2, mu=0.0, omega=1.0, model_name="Centrifugal")
    inst = Instance(path, "cf", extract(str(path)))
    try:
        inst.init()
        assert _refusal(inst) == {"status": 0, "refused_input": -1}
        assert_outputs(inst.outputs(), expected_outputs(system, 0.0, 1.0, n_outputs=2))
        inst.set(omega=1e4)
        with pytest.raises(FMICallException) as err:
            inst.fmu.doStep(0.0, 0.1)
        assert err.value.status == 2
        assert _refusal(inst) == {"status": 4, "refused_input": inst.vars["omega"].valueReference}
        assert "ill-conditioned at mu = 0.0, omega = 10000.0" in inst.log.text()
        assert math.isnan(inst.outputs()["mode[1].frequency"]) and inst.outputs()["n_modes"] == -1
        inst.set(omega=30.0)  # a meaningful point again
        inst.fmu.doStep(0.0, 0.1)
        assert _refusal(inst)["status"] == 0
        assert_outputs(inst.outputs(), expected_outputs(system, 0.0, 30.0, n_outputs=2))
    finally:
        inst.free()


def test_operating_range_of_the_toy_brake_is_not_refused(built):
    """mu in [0, 1.5] and Omega from 0.01 to 1000 rad/s either way: every point answered."""
    inst = Instance(built["toy"], "range", extract(str(built["toy"])))
    try:
        inst.init()
        t = 0.0
        for mu in (0.0, 0.5, 1.5):
            for omega in (0.01, 6.2, 100.0, -1000.0):
                inst.set(mu=mu, omega=omega)
                inst.fmu.doStep(t, 0.1)
                t += 0.1
                assert _refusal(inst)["status"] == 0, (mu, omega, inst.log.text())
    finally:
        inst.free()


@pytest.mark.parametrize("step", [0.0, -0.1, float("nan"), float("inf")])
def test_bad_step_size_is_discarded(built, step):
    system = built["toy_system"]
    inst = Instance(built["toy"], "h", extract(str(built["toy"])))
    try:
        inst.init(mu=0.6, omega=20.0)
        with pytest.raises(FMICallException) as err:
            inst.fmu.doStep(0.0, step)
        assert err.value.status == 2  # fmi2Discard
        assert "step size must be finite and > 0" in inst.log.text()
        assert _refusal(inst) == {"status": 5, "refused_input": -1}
        assert math.isnan(inst.outputs()["max_sigma"])
        inst.fmu.doStep(0.0, 0.1)  # a valid step: the outputs are back, without a new solve
        assert _refusal(inst)["status"] == 0 and inst.get("solves")["solves"] == 1
        assert_outputs(inst.outputs(), expected_outputs(system, 0.6, 20.0, band_hz=BAND, n_outputs=N_OUT))
    finally:
        inst.free()


def test_time_running_backwards_is_discarded(built):
    inst = Instance(built["toy"], "back", extract(str(built["toy"])))
    try:
        inst.init()
        t = 0.0
        for _ in range(3):
            inst.fmu.doStep(t, 0.1)
            t += 0.1
        # 0.1 + 0.1 + 0.1 = 0.30000000000000004: a host counting 3 * 0.1 or 0.3 is within its rounding
        # ((steps + 1) eps |t| = 2.7e-16) and is not refused
        inst.fmu.doStep(0.3, 0.1)
        with pytest.raises(FMICallException) as err:
            inst.fmu.doStep(0.2, 0.1)  # back by one step
        assert err.value.status == 2
        assert "time runs backwards" in inst.log.text()
        assert _refusal(inst) == {"status": 5, "refused_input": -1}
        inst.fmu.doStep(0.4, 0.1)  # on from the end of the last step
        assert _refusal(inst)["status"] == 0 and not math.isnan(inst.outputs()["max_sigma"])
    finally:
        inst.free()


def test_fmi3_bad_step_gives_fmi3_error(built3):
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(built3["path"]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(built3["path"])),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="step3")
    fmu.instantiate(loggingOn=False)
    try:
        fmu.enterInitializationMode(startTime=0.0)
        fmu.exitInitializationMode()
        for h in (0.0, -0.1, float("nan")):
            with pytest.raises(FMICallException) as err:
                fmu.doStep(0.0, h)
            assert err.value.status == 3  # fmi3Error
            assert fmu.getInt32([vr["status"], vr["refused_input"]]) == [5, -1]
        fmu.doStep(0.0, 0.1)
        fmu.doStep(0.1, 0.1)
        with pytest.raises(FMICallException):
            fmu.doStep(0.0, 0.1)  # backwards
        fmu.setFloat64([vr["fluid"]], [1e30])
        assert fmu.getInt32([vr["status"], vr["refused_input"]]) == [4, vr["fluid"]]
        fmu.terminate()
    finally:
        fmu.freeInstance()


# -- the exit of a host (pythonfmu's static destructors, patched in the build) ------------------------

def test_linux_binary_is_patched(built):
    from fmu.build import patch_exit_crash

    with zipfile.ZipFile(built["two"]) as z:
        so = z.read("binaries/linux64/TwoDof.so")
    raw = (Path(sys.modules["pythonfmu"].__file__).parent / "resources/binaries/linux64/libpythonfmu-export.so").read_bytes()
    assert so != raw and patch_exit_crash(raw) == so  # the FMU carries pythonfmu's binary, patched
    assert patch_exit_crash(so) == so and patch_exit_crash(b"not an ELF") == b"not an ELF"


def test_ctypes_host_exits_cleanly_without_dlclose(built):
    """fmpy's FMU2Slave: instantiate, setupExperiment, doStep, terminate, freeInstance and exit without
    freeLibrary (dlclose), three instances, in a fresh interpreter."""
    script = (
        "import sys\n"
        "from fmpy import read_model_description\n"
        "from fmpy.fmi2 import FMU2Slave\n"
        f"d = {str(unzipped(built['two']))!r}\n"
        "md = read_model_description(d)\n"
        "for i in range(3):\n"
        "    f = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,"
        " instanceName=f'h{i}')\n"
        "    f.instantiate(); f.setupExperiment(startTime=0.0); f.enterInitializationMode()\n"
        "    f.exitInitializationMode(); f.doStep(0.0, 0.1); f.terminate(); f.freeInstance()\n"
        "print('end of main', flush=True)\n"
    )
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                         cwd=str(built["dir"]))
    assert run.returncode == 0 and "end of main" in run.stdout, run.stderr


C_HOST = r"""
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
typedef void* C;
typedef struct { void* logger; void* (*alloc)(size_t, size_t); void (*free)(void*); void* step; void* env; } CB;
static void logger(void* e, const char* n, int s, const char* c, const char* m, ...) { }
int main(int argc, char** argv) {
  void* h = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
  if (!h) { printf("dlopen: %s\n", dlerror()); return 3; }
  C (*inst)(const char*, int, const char*, const char*, const CB*, int, int) = dlsym(h, "fmi2Instantiate");
  int (*setup)(C, int, double, double, int, double) = dlsym(h, "fmi2SetupExperiment");
  int (*enter)(C) = dlsym(h, "fmi2EnterInitializationMode");
  int (*leave)(C) = dlsym(h, "fmi2ExitInitializationMode");
  int (*step)(C, double, double, int) = dlsym(h, "fmi2DoStep");
  int (*term)(C) = dlsym(h, "fmi2Terminate");
  void (*freei)(C) = dlsym(h, "fmi2FreeInstance");
  static CB cb = {0, calloc, free, 0, 0};
  cb.logger = (void*)logger;
  for (int i = 0; i < 2; i++) {
    C c = inst("c", 1, argv[2], argv[3], &cb, 0, 0);
    if (!c) return 4;
    if (setup(c, 0, 0, 0.0, 0, 0) || enter(c) || leave(c) || step(c, 0.0, 0.1, 1) || term(c)) return 5;
    freei(c);
  }
  printf("end of main\n");
  fflush(stdout);
  return 0;
}
"""


def test_c_host_exits_cleanly_without_dlclose(built, tmp_path):
    """A C master (dlopen, fmi2Instantiate .. fmi2FreeInstance twice, no dlclose, return from main)
    with libpython preloaded. Before the patch this aborted in every run (7 of 7, "free(): corrupted
    unsorted chunks", status 134)."""
    import os
    import shutil
    import sysconfig

    if sys.platform != "linux" or shutil.which("gcc") is None:
        pytest.skip("needs Linux and gcc")
    libpython = Path(sysconfig.get_config_var("LIBDIR") or "") / (sysconfig.get_config_var("INSTSONAME") or "")
    if not sysconfig.get_config_var("Py_ENABLE_SHARED") or not libpython.is_file():
        pytest.skip("needs a shared libpython")
    src = tmp_path / "host.c"
    src.write_text(C_HOST)
    subprocess.run(["gcc", "-o", str(tmp_path / "host"), str(src), "-ldl"], check=True, capture_output=True)
    d = Path(unzipped(built["two"]))
    md = read_model_description(str(d))
    env = {**os.environ, "LD_PRELOAD": str(libpython), "PYTHONHOME": sys.base_prefix,
           "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    run = subprocess.run([str(tmp_path / "host"), str(d / "binaries/linux64/TwoDof.so"), md.guid,
                          (d / "resources").as_uri()], capture_output=True, text=True, timeout=120, env=env)
    assert run.returncode == 0 and "end of main" in run.stdout, (run.returncode, run.stdout, run.stderr)


def test_module_dict_keeps_its_references_over_instantiations(built):
    """pythonfmu's findClass Py_DECREFs the slave module's __dict__ once per fmi2Instantiate (a borrowed
    reference); the slave gives it back, so its reference count does not fall behind its referrers."""
    import gc

    d = extract(str(built["two"]))
    module = (Path(d) / "resources/slavemodule.txt").read_text().strip()

    def deficit():
        g = sys.modules[module].__dict__
        gc.collect()
        return len(gc.get_referrers(g)) - (sys.getrefcount(g) - 2)  # minus g and the argument

    counts = []
    for i in range(4):
        inst = Instance(built["two"], f"dict{i}", d)
        inst.free()
        counts.append(deficit())
    assert counts == [counts[0]] * 4, counts


def test_build_refuses_bad_arguments(tmp_path):
    s = two_dof()
    with pytest.raises(ParameterError, match="n_outputs"):
        build_fmu(s, tmp_path / "x.fmu", n_outputs=0)
    with pytest.raises(ParameterError, match="band_hz"):
        build_fmu(s, tmp_path / "x.fmu", band_hz=(2000.0, 1000.0))
    with pytest.raises(ParameterError, match="mu"):
        build_fmu(s, tmp_path / "x.fmu", mu=-1.0)
    with pytest.raises(ParameterError, match=".fmu"):
        build_fmu(s, tmp_path / "x.zip")
    with pytest.raises(ParameterError, match="model_name"):
        build_fmu(s, tmp_path / "x.fmu", model_name="no spaces")
    for name in ("omega", "band_low", "n_unstable"):  # the model's Omega is the FMU's omega; omega is taken
        clash = s.add_terms(K=AffineOperator.single(np.eye(2), name), parameters=(Parameter(name, 1.0, lower=0.0),))
        with pytest.raises(ParameterError, match=f"parameter name '{name}' collides"):
            build_fmu(clash, tmp_path / "x.fmu")
    with pytest.raises(ParameterError, match="unit 'furlong'"):
        build_fmu(springy_two_dof(pin_unit="furlong"), tmp_path / "x.fmu")
    # a damping ratio outside [0, 1] is refused by the system's parameter (and by the FMU: test_bad_parameters_are_refused)
    brake = toy_brake()
    with pytest.raises(ParameterError, match=r"disc_damping_ratio must be in \[0, 1\] 1 but found 1.5"):
        brake.system.point(0.3, 5.0, {DISC_DAMPING: 1.5})
    with pytest.raises(ParameterError, match="stationary_damping_ratio"):
        brake.system.with_parameters(stationary_damping_ratio=-0.1)
    # the FMU knows a coefficient by its text only: a text that does not evaluate as the coefficient is refused
    bad = Expression("2.0 * pin_rotation")
    bad.text = "3.0 * pin_rotation"
    tampered = springy_two_dof().add_terms(K=AffineOperator.single(np.eye(2), bad))
    with pytest.raises(ParameterError, match=r"K term 4: the coefficient's text '3.0 \* pin_rotation' does not read back"):
        build_fmu(tampered, tmp_path / "x.fmu")
    assert not (tmp_path / "x.fmu").exists()


def test_input_max_is_the_parameter_range_or_the_conditioning_limit():
    """An input's max is the smaller of the parameter's upper bound and k_max; only k_max refuses as ill-conditioned."""
    from fmu.build import interface

    K = AffineOperator((np.diag([1e5, 0.0]), np.diag([0.0, 1.0])), ("layer", "pin"))
    system = two_dof().add_terms(K=K, parameters=(Parameter("layer", 1.0, "1", lower=0.0),
                                                  Parameter("pin", 2e4, "N m/rad", "pin stiffness", 1e3, 5e4)))
    v = {x["name"]: x for x in interface(system, n_outputs=2, band_hz=BAND, mu=0.1, omega=1.0,
                                         limits={"layer": 300.0, "pin": 1e9})}
    assert (v["layer"]["min"], v["layer"]["max"], v["layer"]["max_reason"]) == (0.0, 300.0, "conditioning")
    assert (v["pin"]["min"], v["pin"]["max"], v["pin"]["max_reason"]) == (1e3, 5e4, None)
    assert v["pin"]["unit"] == "N.m/rad" and v["pin"]["description"].startswith("pin stiffness (N.m/rad, >= 1000, <= 50000)")
    v = {x["name"]: x for x in interface(system, n_outputs=2, band_hz=BAND, mu=0.1, omega=1.0, limits={"pin": 3e4})}
    assert (v["pin"]["max"], v["pin"]["max_reason"]) == (3e4, "conditioning") and v["layer"]["max"] is None


def test_rank_modes_orders_by_noise_index_then_frequency():
    s = spectrum(two_dof(c=2.0).at(two_dof(c=2.0).point(0.5, 1.0)))
    out = rank_modes(s, (0.0, 1e6), 3)
    assert out["n_modes"] == 2 and out["n_unstable"] == 1
    assert out["mode[1].noise_index"] > 0 > out["mode[2].noise_index"]
    assert out["dominant_frequency"] == out["mode[1].frequency"]
    assert out["mode[3].frequency"] == 0.0 and out["mode[3].sigma"] == 0.0


# -- a second importer --------------------------------------------------------------------------------

def test_libcosimpy_runs_the_fmu_with_the_same_outputs(built):
    pytest.importorskip("libcosimpy", reason="libcosimpy is not installed (pip install libcosimpy)")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    system = built["toy_system"]
    md = read_model_description(str(built["toy"]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    reals = [n for n in vr if n.startswith("mode[") or n in ("max_sigma", "max_noise_index", "dominant_frequency")]
    ex = CosimExecution.from_step_size(int(0.1e9))
    idx = ex.add_local_slave(CosimLocalSlave(fmu_path=str(built["toy"]), instance_name="toy"))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    man = CosimManipulator.create_override()
    ex.add_manipulator(man)
    ex.real_initial_value(idx, vr["mu"], 0.45)
    ex.real_initial_value(idx, vr["omega"], 25.0)
    for mu, omega in ((0.45, 25.0), (0.6, 25.0), (0.75, -40.0)):
        man.slave_real_values(idx, [vr["mu"], vr["omega"]], [mu, omega])
        assert ex.step()
        got = dict(zip(reals, obs.last_real_values(idx, [vr[n] for n in reals])))
        got["n_unstable"], got["n_modes"] = obs.last_integer_values(idx, [vr["n_unstable"], vr["n_modes"]])
        assert_outputs(got, expected_outputs(system, mu, omega, band_hz=BAND, n_outputs=N_OUT))


# -- FMI 3.0 (pythonfmu3) ----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def built3(tmp_path_factory):
    pytest.importorskip("pythonfmu3", reason="the FMI 3.0 variant needs pythonfmu3")
    d = tmp_path_factory.mktemp("fmu3")
    brake = toy_brake()
    path = build_fmu(brake.system, d / "toy3.fmu", n_outputs=N_OUT, band_hz=BAND, mu=0.3, omega=5.0,
                     model_name="ToyBrake3", fmi_version=3)
    return {"path": path, "system": brake.system}


def test_fmi3_validates_with_array_outputs(built3):
    assert validate_fmu(str(built3["path"])) == []
    md = read_model_description(str(built3["path"]))
    assert md.fmiVersion == "3.0"
    v = {x.name: x for x in md.modelVariables}
    assert v["time"].causality == "independent"
    for name, unit in (("sigma", "1/s"), ("frequency", "Hz"), ("noise_index", "1")):
        assert v[name].causality == "output" and v[name].unit == unit
        assert [int(d.start) for d in v[name].dimensions] == [N_OUT]
    assert v["omega"].displayUnit == "rpm" and v["fluid"].unit == "N/m"
    assert "mode[1].sigma" not in v


def test_fmi3_simulation_matches_library(built3):
    signals = np.array([(0.0, 0.3, 5.0), (0.5, 0.55, 5.0), (0.5, 0.55, 60.0), (1.0, 0.8, 60.0)],
                       dtype=[("time", float), ("mu", float), ("omega", float)])
    res = simulate_fmu(unzipped(built3["path"]), stop_time=1.0, output_interval=0.1, input=signals,
                       output=["mu", "omega", "n_unstable", "max_sigma", "dominant_frequency", "sigma", "frequency",
                               "noise_index"])
    assert len(res) >= 10
    for row in res:
        want = expected_outputs(built3["system"], row["mu"], row["omega"], band_hz=BAND, n_outputs=N_OUT)
        got = {"n_unstable": row["n_unstable"], "max_sigma": row["max_sigma"], "dominant_frequency": row["dominant_frequency"]}
        for i in range(N_OUT):
            for f in ("sigma", "frequency", "noise_index"):
                got[f"mode[{i + 1}].{f}"] = row[f][i]
        assert_outputs(got, want)


def test_fmi3_bad_input_makes_the_step_return_fmi3_error(built3):
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(built3["path"]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    messages = []
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(built3["path"])),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bad3")
    fmu.instantiate(loggingOn=True, logMessage=lambda env, status, cat, msg: messages.append((status, msg.decode())))
    try:
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.setFloat64([vr["mu"]], [-0.5])
        with pytest.raises(FMICallException) as err:
            fmu.doStep(0.0, 0.1)
        assert err.value.status == 3  # fmi3Error
        assert any(s == 3 and "mu must lie in [0.0, 10.0] but found -0.5" in m for s, m in messages), messages
        assert fmu.getInt32([vr["status"], vr["refused_input"]]) == [1, vr["mu"]]
        assert math.isnan(fmu.getFloat64([vr["sigma"]], nValues=N_OUT)[0])
        fmu.setFloat64([vr["mu"]], [0.5])
        fmu.doStep(0.1, 0.1)
        want = expected_outputs(built3["system"], 0.5, 5.0, band_hz=BAND, n_outputs=N_OUT)
        assert fmu.getFloat64([vr["sigma"]], nValues=N_OUT)[0] == pytest.approx(want["mode[1].sigma"], rel=1e-9)
        fmu.terminate()
    finally:
        fmu.freeInstance()


def test_build_from_config_freezes_the_projected_model_with_its_damping(tmp_path):
    """What `squeal fmu build` does, on an AnalysisModel of the toy brake (the disc of the config matches it)."""
    from squeal.model.build import AnalysisModel
    from squeal.model.config import default_config
    from fmu.export import build_from_config
    from squeal.core.participation import EnergyPartition
    from squeal.core.subspace import project_modes

    cfg = default_config()
    cfg["disc"]["max_nodal_diameters"] = 4
    cfg["disc"]["nodal_circles"] = [0]
    brake = toy_brake(stationary_ratio=0.003)
    proj = project_modes(brake.system, n_modes=30)
    model = AnalysisModel(brake, proj, EnergyPartition(brake), {})
    path, info = build_from_config(cfg, tmp_path / "cfg.fmu", n_outputs=4, model=model)
    assert validate_fmu(str(path)) == [] and info["seconds_fmu"] > 0
    md = read_model_description(str(path))
    v = {x.name: x for x in md.modelVariables}
    assert float(v["stationary_damping_ratio"].start) == 0.003 and float(v["disc_damping_ratio"].start) == 0.0
    assert float(v["band_low"].start) == cfg["analysis"]["band_hz"][0]
    assert float(v["mu"].start) == cfg["analysis"]["friction_coefficient"][0]
    res = simulate_fmu(unzipped(path), stop_time=0.1, output_interval=0.1, start_values={"stationary_damping_ratio": 0.01},
                       output=["mu", "omega", "mode[1].sigma", "mode[2].frequency", "max_sigma"])
    want = expected_outputs(proj.system, res["mu"][-1], res["omega"][-1], {STATIONARY_DAMPING: 0.01},
                            band_hz=tuple(cfg["analysis"]["band_hz"]), n_outputs=4)
    for k in ("mode[1].sigma", "mode[2].frequency", "max_sigma"):
        assert res[k][-1] == pytest.approx(want[k], rel=1e-9)


def test_outputs_agree_with_the_vector_solve_to_rounding(built, tmp_path):
    """The FMU solves for eigenvalues only (as ``spectrum(..., vectors=False)``); the library's
    solve with eigenvectors takes another LAPACK path and agrees to rounding, ~1e-14 |lambda|."""
    path = build_fmu(built["toy_system"], tmp_path / "fast.fmu", n_outputs=N_OUT, band_hz=BAND, mu=0.6, omega=30.0,
                     model_name="Fast")
    res = simulate_fmu(unzipped(path), stop_time=0.1, output_interval=0.1,
                       output=["mu", "omega"] + [f"mode[{i}].{f}" for i in range(1, N_OUT + 1) for f in ("sigma", "frequency")])
    system = built["toy_system"]
    point = system.point(0.6, 30.0)
    want = rank_modes(spectrum(system.at(point), point=point, vectors=True), BAND, N_OUT)
    for i in range(1, N_OUT + 1):
        scale = abs(complex(want[f"mode[{i}].sigma"], 2 * math.pi * want[f"mode[{i}].frequency"]))
        # 1e-12: a few hundred ulps of |lambda| for a 2n = 8 companion matrix
        assert abs(res[f"mode[{i}].sigma"][-1] - want[f"mode[{i}].sigma"]) < 1e-12 * scale
        assert res[f"mode[{i}].frequency"][-1] == pytest.approx(want[f"mode[{i}].frequency"], rel=1e-12)

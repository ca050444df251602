"""The FMI 2.0 co-simulation slave of a frozen squeal brake model (packaged by pythonfmu 0.7.0).

Copied into the FMU's ``resources/`` as ``<module>.py``, next to ``<module>_core.py`` (a copy of
:mod:`fmu.slave_core`, which does the computation), ``interface.json`` and ``terms.npz``; the
module name is unique to the frozen model (see :func:`fmu.build.build_fmu`). At run time it
needs only numpy and scipy, and the copy of pythonfmu that the FMU carries in
``resources/pythonfmu``; squeal is never imported.

Variables are registered with explicit getters and setters and ``nested=False``, so dotted
names like ``mode[1].sigma`` are plain names, not attribute paths.

Error handling. pythonfmu 0.7.0's C++ layer turns every Python exception into fmi2Fatal *and*
releases the Python objects of the instance while the FMU keeps using them (``cleanPyObject``
does not reset the pointers), so an exception leads to a use-after-free crash later (at the
next garbage collection or at fmi2FreeInstance). No exception may leave this class, and there
is no path from Python to fmi2Error: a refused value (NaN, infinity, mu < 0, a negative
stiffness, a ratio outside [0, 1], a fixed parameter changed after initialisation, an unknown
value reference) is logged with status fmi2Error and *not* taken; until that variable gets a
valid value every output is NaN and fmi2DoStep returns fmi2Discard, with the reason in the log.
A failed solve (a singular mass matrix, an overflow) or an ill-conditioned point is handled the
same way until an input changes; a step size <= 0 or not finite, or a current time that runs
backwards, makes that fmi2DoStep return fmi2Discard. The Integer outputs ``status`` and
``refused_input`` say why without logging (see fmu/README.md for the codes and the FMI status
of every case).

pythonfmu 0.7.0's ``findClass`` re-executes this file with the module's ``__dict__`` as globals
and then ``Py_DECREF``s that dict, a reference it only borrowed (``PyModule_GetDict``): one
reference too few per fmi2Instantiate. The statement at the end of this file gives it back.
"""

import importlib
import os

from pythonfmu.fmi2slave import (
    Fmi2Causality,
    Fmi2Initial,
    Fmi2Slave,
    Fmi2Status,
    Fmi2Variability,
    Integer,
    Real,
)
import json

_CAUSALITY = {"input": Fmi2Causality.input, "parameter": Fmi2Causality.parameter, "output": Fmi2Causality.output,
              "local": Fmi2Causality.local}
_VARIABILITY = {"continuous": Fmi2Variability.continuous, "fixed": Fmi2Variability.fixed,
                "discrete": Fmi2Variability.discrete}
_INITIAL = {"exact": Fmi2Initial.exact, "calculated": Fmi2Initial.calculated, None: None}


def _core(spec):
    return importlib.import_module(spec.get("core_module", "slave_core"))


class SquealBrakeSlave(Fmi2Slave):
    """Modes, growth rates and noise indices of a frozen brake model at the inputs (mu, Omega, springs)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        here = self.resources or os.path.dirname(os.path.abspath(__file__))

        with open(os.path.join(here, "interface.json"), encoding="utf-8") as fh:
            spec = json.load(fh)
        core = _core(spec)
        self.modelName = spec["model_name"]
        self.description = spec.get("description")
        self.author = "squeal"
        self._model = core.make_model(here, spec, lambda message: self.log(message, Fmi2Status.error))
        for v in spec["variables"]:
            self._register(v)
        self._model.value_refs = {v["role"][1]: var.value_reference for v, var in zip(spec["variables"], self.vars.values())
                                  if v["causality"] in ("input", "parameter")}

    def _register(self, v):
        m = self._model
        name, role = v["name"], v["role"]
        kind = Integer if v["type"] == "Integer" else Real
        kw = {"causality": _CAUSALITY[v["causality"]], "variability": _VARIABILITY[v["variability"]],
              "description": v["description"]}
        if v.get("initial") is not None:
            kw["initial"] = _INITIAL[v["initial"]]
        if v["causality"] in ("input", "parameter"):
            key = role[1]
            var = kind(name, getter=lambda k=key: m.get(k), setter=lambda x, k=key: m.set(k, x), **kw)
        elif role[0] == "local":
            var = kind(name, getter=lambda: m.solves, **kw)
        elif role[0] == "mode":
            var = kind(name, getter=lambda i=int(role[1]), f=role[2]: m.mode(i, f), **kw)
        else:
            var = kind(name, getter=lambda k=role[1]: m.output(k), **kw)
        self.register_variable(var, nested=False)

    def _guard(self, what, fn, *args):
        try:
            return fn(*args)
        except Exception as exc:  # noqa: BLE001 - see the module docstring
            self.log(f"internal error in {what}: {type(exc).__name__}: {exc}", Fmi2Status.error)
            self._model.internal_error(f"internal error in {what}: {type(exc).__name__}: {exc}")
            return None

    # -- FMI ---------------------------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._guard("setup_experiment", self._model.setup_experiment, start_time)

    def enter_initialization_mode(self):
        self._guard("enter_initialization_mode", self._model.enter_initialization_mode)

    def exit_initialization_mode(self):
        self._guard("exit_initialization_mode", self._model.exit_initialization_mode)

    def do_step(self, current_time, step_size):
        return bool(self._guard("do_step", self._model.step, current_time, step_size))

    def set_real(self, vrs, values):
        for vr, x in zip(vrs, values):
            var = self.vars.get(vr)
            if not isinstance(var, Real) or var.setter is None:
                self._model.refuse(f"vr{vr}", f"valueReference {vr} is not a settable Real variable: refused")
                continue
            self._guard(f"setting {var.name}", var.setter, x)

    def _not_settable(self, vrs, kind):
        for vr in vrs:
            self._model.refuse(f"vr{vr}", f"valueReference {vr} is not a settable {kind} variable: refused")

    def set_integer(self, vrs, values):
        self._not_settable(vrs, "Integer")

    def set_boolean(self, vrs, values):
        self._not_settable(vrs, "Boolean")

    def set_string(self, vrs, values):
        self._not_settable(vrs, "String")

    def _get(self, vrs, kind, cast, default):
        out = []
        for vr in vrs:
            var = self.vars.get(vr)
            value = self._guard(f"getting valueReference {vr}", var.getter) if isinstance(var, kind) else None
            if value is None:
                self.log(f"valueReference {vr} is not a {kind.__name__} variable (or failed): {default} returned",
                         Fmi2Status.error)
                value = default
            out.append(cast(value))
        return out

    def get_real(self, vrs):
        return self._get(vrs, Real, float, float("nan"))

    def get_integer(self, vrs):
        return self._get(vrs, Integer, int, 0)

    def get_boolean(self, vrs):
        self.log("the FMU has no Boolean variables: false returned", Fmi2Status.error)
        return [False for _ in vrs]

    def get_string(self, vrs):
        self.log("the FMU has no String variables: empty strings returned", Fmi2Status.error)
        return ["" for _ in vrs]


if locals() is not globals():  # pythonfmu's findClass runs this file again, with its own locals: see above
    try:
        import ctypes as _ctypes

        _ctypes.pythonapi.Py_IncRef(_ctypes.py_object(globals()))
    except Exception:  # noqa: BLE001 - without ctypes the dict keeps pythonfmu's count (as before)
        pass

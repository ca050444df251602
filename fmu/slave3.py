"""The FMI 3.0 co-simulation slave of a frozen squeal brake model (packaged by pythonfmu3 0.3.4).

The same model as the FMI 2.0 slave (``fmu/slave.py``; the computation is
:mod:`fmu.slave_core`, copied as ``<module>_core.py``), with the ranked modes as three arrays
``sigma[N]``, ``frequency[N]``, ``noise_index[N]`` instead of 3 N scalars, and the independent
variable ``time`` that FMI 3.0 requires. Run-time needs: numpy, scipy (pythonfmu3 is carried
in ``resources/pythonfmu3``).

Errors: setters never raise (pythonfmu3's C++ layer, like pythonfmu's, reports an exception
as fmi3Fatal and releases the instance's Python objects while still using them). A refused
value is logged with status fmi3Error and not taken; until the variable gets a valid value the
outputs are NaN and fmi3DoStep returns **fmi3Error** (pythonfmu3 passes the status of a
``Fmi3StepResult``, which pythonfmu 0.7.0 for FMI 2.0 cannot). A failed or ill-conditioned solve,
a step size <= 0 or not finite and a current time that runs backwards give fmi3Error too; the
outputs ``status`` and ``refused_input`` say why (fmu/README.md).
"""

import importlib
import os

from pythonfmu3 import (
    Dimension,
    Float64,
    Fmi3Causality,
    Fmi3Initial,
    Fmi3Slave,
    Fmi3Status,
    Fmi3StepResult,
    Fmi3Variability,
    Int32,
)
import json

_CAUSALITY = {"input": Fmi3Causality.input, "parameter": Fmi3Causality.parameter, "output": Fmi3Causality.output,
              "local": Fmi3Causality.local, "independent": Fmi3Causality.independent}
_VARIABILITY = {"continuous": Fmi3Variability.continuous, "fixed": Fmi3Variability.fixed,
                "discrete": Fmi3Variability.discrete}
_INITIAL = {"exact": Fmi3Initial.exact, "calculated": Fmi3Initial.calculated, None: None}


class SquealBrakeSlave3(Fmi3Slave):
    """Modes, growth rates and noise indices of a frozen brake model at the inputs (mu, Omega, springs)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        here = self.resources or os.path.dirname(os.path.abspath(__file__))

        with open(os.path.join(here, "interface.json"), encoding="utf-8") as fh:
            spec = json.load(fh)
        core = importlib.import_module(spec["core_module"])
        self.modelName = spec["model_name"]
        self.description = spec.get("description")
        self.author = "squeal"
        self._time = 0.0
        self._model = core.make_model(here, spec, lambda message: self.log(message, Fmi3Status.error))
        for v in spec["variables"]:
            self._register(v)
        self._model.value_refs = {v["role"][1]: var.value_reference for v, var in zip(spec["variables"], self.vars.values())
                                  if v["causality"] in ("input", "parameter")}

    def _register(self, v):
        m = self._model
        name, role = v["name"], v["role"]
        kind = Int32 if v["type"] == "Integer" else Float64
        kw = {"causality": _CAUSALITY[v["causality"]], "variability": _VARIABILITY[v["variability"]],
              "description": v["description"]}
        if v.get("initial") is not None:
            kw["initial"] = _INITIAL[v["initial"]]
        if kind is Float64 and v.get("unit"):
            kw["unit"] = v["unit"]
        if role[0] == "time":
            var = kind(name, getter=lambda: self._time, **kw)
        elif v["causality"] in ("input", "parameter"):
            key = role[1]
            var = kind(name, getter=lambda k=key: m.get(k), setter=lambda x, k=key: m.set(k, x), **kw)
        elif role[0] == "local":
            var = kind(name, getter=lambda: m.solves, **kw)
        elif role[0] == "array":
            var = kind(name, getter=lambda f=role[1]: m.column(f), dimensions=[Dimension(start=str(m.n_outputs))], **kw)
        else:
            var = kind(name, getter=lambda k=role[1]: m.output(k), **kw)
        self.register_variable(var, nested=False)

    def _guard(self, what, fn, *args):
        try:
            return fn(*args)
        except Exception as exc:  # noqa: BLE001 - see the module docstring
            self.log(f"internal error in {what}: {type(exc).__name__}: {exc}", Fmi3Status.error)
            self._model.internal_error(f"internal error in {what}: {type(exc).__name__}: {exc}")
            return None

    # -- FMI ---------------------------------------------------------------------------------
    def setup_experiment(self, start_time):
        self._guard("setup_experiment", self._model.setup_experiment, start_time)

    def enter_initialization_mode(self):
        self._guard("enter_initialization_mode", self._model.enter_initialization_mode)

    def exit_initialization_mode(self):
        self._guard("exit_initialization_mode", self._model.exit_initialization_mode)

    def do_step(self, current_time, step_size):
        ok = bool(self._guard("do_step", self._model.step, current_time, step_size))
        if ok:
            self._time = current_time + step_size
            return Fmi3StepResult()
        return Fmi3StepResult(status=Fmi3Status.error)

    def set_float64(self, vrs, values):
        offset = 0
        for vr in vrs:
            var = self.vars.get(vr)
            if not isinstance(var, Float64) or var.setter is None or var.dimensions:
                self._model.refuse(f"vr{vr}", f"valueReference {vr} is not a settable scalar Float64 variable: refused")
                offset += 1
                continue
            self._guard(f"setting {var.name}", var.setter, values[offset])
            offset += 1

    def _not_settable(self, vrs, kind):
        for vr in vrs:
            self._model.refuse(f"vr{vr}", f"valueReference {vr} is not a settable {kind} variable: refused")

    def set_int32(self, vrs, values):
        self._not_settable(vrs, "Int32")

    def set_int64(self, vrs, values):
        self._not_settable(vrs, "Int64")

    def set_uint64(self, vrs, values):
        self._not_settable(vrs, "UInt64")

    def set_boolean(self, vrs, values):
        self._not_settable(vrs, "Boolean")

    def set_string(self, vrs, values):
        self._not_settable(vrs, "String")

    def get_float64(self, vrs):
        out = []
        for vr in vrs:
            var = self.vars.get(vr)
            value = self._guard(f"getting valueReference {vr}", var.getter) if isinstance(var, Float64) else None
            if value is None:
                self.log(f"valueReference {vr} is not a Float64 variable (or failed): NaN returned", Fmi3Status.error)
                size = len(var.dimensions) and self._model.n_outputs if isinstance(var, Float64) else 1
                value = [float("nan")] * size if size > 1 else float("nan")
            if isinstance(value, list):
                out.extend(float(x) for x in value)
            else:
                out.append(float(value))
        return out

    def get_int32(self, vrs):
        out = []
        for vr in vrs:
            var = self.vars.get(vr)
            value = self._guard(f"getting valueReference {vr}", var.getter) if isinstance(var, Int32) else None
            if value is None:
                self.log(f"valueReference {vr} is not an Int32 variable (or failed): 0 returned", Fmi3Status.error)
                value = 0
            out.append(int(value))
        return out

"""Build an FMI 2.0 co-simulation FMU of a frozen squeal model with pythonfmu, and fix what pythonfmu leaves out.

:func:`build_fmu` freezes a :class:`~squeal.core.parametric.ParametricSystem` (every term of its
affine operators with its coefficient text) into ``resources/terms.npz``, describes the
variables in ``resources/interface.json`` (one input per named parameter of the system, the
damping ratios as fixed parameters), packages :mod:`fmu.slave` with :mod:`fmu.slave_core` and a
copy of :mod:`squeal.expression` under module names unique to the frozen model, and then
rewrites the ``modelDescription.xml`` that pythonfmu 0.7.0 wrote:

* ``UnitDefinitions`` (SI base-unit exponents; display units rpm for rad/s and kHz for Hz) and
  ``unit`` / ``displayUnit`` / ``min`` / ``max`` on every Real variable (pythonfmu has no units);
* ``ModelStructure``: ``Outputs`` with ``dependencies=""`` (no direct feed-through: outputs are
  recomputed in fmi2DoStep) and ``InitialUnknowns`` listing every output, depending on every
  input and parameter (pythonfmu writes no InitialUnknowns, which fmpy's validation reports);
* start values written with ``repr`` (shortest round-trip) instead of pythonfmu's ``%.16g``;
* ``min`` / ``max`` on every input: mu and Omega within the ranges ``squeal.model.config`` accepts for
  ``[analysis] friction_coefficient`` and ``disc_speeds``, every other parameter in its own range
  [lower, upper] with the top lowered to k_max from the conditioning of the frozen model
  (:func:`conditioning_limits`) where that is smaller.

A :class:`~squeal.core.parametric_reduction.ParametricReduction` is frozen instead by
:func:`fmu.freeze.freeze_reduction` into ``resources/reduction.npz``; its inputs are the
reduction's varied parameters within their ranges (:func:`interface_reduction`), and the slave
(:class:`fmu.slave_core.ReducedBrakeModel`) evaluates with a copy of :mod:`squeal.mode_solve`,
the library's own kernel, shipped as ``<module>_mode_solve.py``.

It also patches pythonfmu's Linux binary (:func:`patch_exit_crash`): its exit-time destructor
releases the interpreter state a second time, which aborted every C or ctypes host at exit.

Variables are registered with explicit getters and setters and ``nested=False``, so names like
``mode[1].sigma`` are plain names for pythonfmu instead of attribute paths.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import re
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np

import scipy.linalg

from squeal.checks import finite as _finite
from squeal.model.config import SCHEMA as _SCHEMA
from squeal.errors import ParameterError, SquealError
from squeal.core.coupling import DISC_DAMPING, STATIONARY_DAMPING
from squeal.core.parametric import MU, OMEGA, ParametricSystem, finite_range
from squeal.core.mode_basis import ParametricReduction
from squeal import expression as _expression
from squeal import mode_solve as _mode_solve

from . import slave_core as _core
from .freeze import freeze, freeze_reduction
import struct
from squeal.io import atomic_write

__all__ = ["UNITS", "build_fmu", "conditioning_limits", "fix_model_description", "fix_model_description3", "interface",
           "interface3", "interface_reduction", "patch_exit_crash"]

#: The ranges of the inputs mu and Omega (rad/s): those of ``[analysis] friction_coefficient`` and
#: ``disc_speeds`` in squeal.model.config, so an FMU accepts every operating point a configuration may name.
MU_RANGE = (_SCHEMA["analysis"]["friction_coefficient"].low, _SCHEMA["analysis"]["friction_coefficient"].high)
OMEGA_RANGE = (_SCHEMA["analysis"]["disc_speeds"].low, _SCHEMA["analysis"]["disc_speeds"].high)

#: The slave scripts (FMI 2.0 with pythonfmu, FMI 3.0 with pythonfmu3) and the computation they share.
SLAVE_SOURCE = Path(__file__).with_name("slave.py")
SLAVE3_SOURCE = Path(__file__).with_name("slave3.py")
CORE_SOURCE = Path(__file__).with_name("slave_core.py")
#: The coefficient parser the slave uses (standard library only), shipped as ``<module>_expression.py``.
EXPRESSION_SOURCE = Path(_expression.__file__)
#: The evaluation kernel of a reduction (numpy and scipy only), shipped as ``<module>_mode_solve.py``.
MODE_SOLVE_SOURCE = Path(_mode_solve.__file__)
#: Parameters that become fixed FMU parameters (set at initialisation); every other named parameter is an input.
FIXED_PARAMETERS = (DISC_DAMPING, STATIONARY_DAMPING)
#: FMU variable name of the model's speed parameter (the model calls it Omega; the FMU's input has been omega).
_VARIABLE_OF = {MU.name: "mu", OMEGA.name: "omega"}

#: What the importing Python environment needs (the FMU carries pythonfmu / pythonfmu3 itself).
RUNTIME_REQUIREMENTS = "numpy>=1.26\nscipy>=1.11\n"

#: Unit name -> (SI base-unit exponents, display units {name: factor}); display = factor * value.
UNITS = {
    "1": ({}, {}),
    "rad/s": ({"rad": 1, "s": -1}, {"rpm": 60.0 / (2.0 * math.pi)}),
    "Hz": ({"s": -1}, {"kHz": 1e-3}),
    "1/s": ({"s": -1}, {}),
    "s": ({"s": 1}, {}),
    "N/m": ({"kg": 1, "s": -2}, {}),
    "N.m/rad": ({"kg": 1, "m": 2, "s": -2, "rad": -1}, {}),
    "Pa": ({"kg": 1, "m": -1, "s": -2}, {"GPa": 1e-9}),
}
_UNIT_ALIASES = {"N m/rad": "N.m/rad", "Nm/rad": "N.m/rad", "N*m/rad": "N.m/rad", "": "1", "-": "1"}
_RESERVED = {"mu", "omega", "disc_damping_ratio", "stationary_damping_ratio", "band_low", "band_high",
             "n_unstable", "n_modes", "max_noise_index", "max_sigma", "dominant_frequency", "mode", "solves",
             "time", "sigma", "frequency", "noise_index", "status", "refused_input"}  # time .. noise_index: FMI 3.0
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def _unit(name: str) -> str:
    u = _UNIT_ALIASES.get(name, name)
    if u not in UNITS:
        raise ParameterError(f"unit '{name}' is not one of {sorted(UNITS)} (or {sorted(_UNIT_ALIASES)})")
    return u



def _var(name, role, causality, variability, description, *, start=None, unit=None, display=None,
         check=(None, None), initial=None, type_="Real", minimum=None, maximum=None, max_reason=None):
    return {"name": name, "role": list(role), "causality": causality, "variability": variability,
            "initial": initial, "description": description, "start": start, "unit": unit, "displayUnit": display,
            "check": list(check), "type": type_, "min": minimum, "max": maximum, "max_reason": max_reason}


def _floor2(x: float) -> float:
    """*x* rounded down to two significant digits (a declared bound that never exceeds the computed one)."""
    e = math.floor(math.log10(x)) - 1
    return math.floor(x / 10.0**e) * 10.0**e


def conditioning_limits(arrays: Mapping[str, np.ndarray], system: ParametricSystem, mu: float, omega: float,
                        band_hz) -> dict:
    """{parameter: k_max}: the largest value of each input parameter (the others at their start values) at
    which the in-band eigenvalues are still decided by the model rather than by rounding.

    The FMU refuses a point whose :func:`fmu.slave_core.rounding_estimate`, about
    ``eps/2 rho_K (|lambda|_max / |lambda|_ref)^2``, exceeds ``ROUNDING_TOL`` (= the 1e-9 |lambda| at
    which the outputs call a mode unstable). A stiffness k_j adds ``k_j M^-1 B_j`` to ``M^-1 K``
    (B_j: its K terms per unit k_j, ``K(k_j = 1) - K(k_j = 0)`` over the terms whose coefficient
    names k_j), so ``|lambda|_max^2`` grows by about ``(k_j - k_j0) r_j`` with r_j the spectral
    radius of ``M^-1 B_j``; with rho_K -> 1 (one term dominates) the limit is

        k_max = k_j0 + (2 ROUNDING_TOL / eps |lambda|_ref^2 - |lambda|_max0^2) / r_j,

    rounded down to two digits (None when B_j does not stiffen the model). Raises
    ParameterError when the start point itself is ill-conditioned.
    """
    terms = {x: _core.Terms(arrays, x, _expression.Expression) for x in ("M", "C", "K")}
    names = [p.name for p in system.parameters if p.name not in FIXED_PARAMETERS]
    start = {**system.nominal_values, "mu": mu, "Omega": omega}
    n = system.n
    with np.errstate(all="ignore"):
        M, C, K, sums, _ = _core.assemble(terms, n, start)
        lam, lam_max = _core.solve(M, C, K)
    estimate = _core.conditioning(M, C, K, sums, lam, lam_max, band_hz)
    if not estimate <= _core.ROUNDING_TOL:
        raise ParameterError(f"the frozen model is ill-conditioned at its start values (mu = {mu}, omega = {omega}): "
                             f"the rounding error of its in-band eigenvalues is estimated at {estimate:.3g} |lambda|, "
                             f"above {_core.ROUNDING_TOL:g}; the FMU would refuse every step")
    lam_ref = _core.reference_magnitude(lam, band_hz)
    room = 2.0 * _core.ROUNDING_TOL / _core.EPS * lam_ref**2 - lam_max**2
    lu = scipy.linalg.lu_factor(M, check_finite=False)
    T = terms["K"]
    out = {}
    for name in names:
        mine = [i for i, c in enumerate(T.coefficients) if name in c.parameters]
        one, zero = T.weights({**start, name: 1.0}), T.weights({**start, name: 0.0})
        B = sum(((one[i] - zero[i]) * T.matrices[i] for i in mine), np.zeros((n, n)))
        r = float(np.abs(scipy.linalg.eigvals(scipy.linalg.lu_solve(lu, B, check_finite=False))).max()) if n else 0.0
        value = start[name]
        out[name] = _floor2(value + room / r) if r > 0 and math.isfinite(r) else None
        if out[name] is not None and out[name] < value:
            out[name] = value
    return out


def interface(system: ParametricSystem, *, n_outputs: int, band_hz, mu: float, omega: float,
              limits: Mapping[str, float | None] | None = None) -> list[dict]:
    """The variables of the FMU, in value-reference order (inputs, parameters, outputs).

    Every named parameter of *system* is an input (its range from the parameter and, for the
    top, from *limits*: :func:`conditioning_limits`; None: unbounded), except the damping ratios
    of :data:`FIXED_PARAMETERS`, which are fixed parameters.
    """
    limits = dict(limits or {})
    (mu_lo, mu_hi), (om_lo, om_hi) = MU_RANGE, OMEGA_RANGE
    v = [
        _var("mu", ("input", "mu"), "input", "continuous",
             f"friction coefficient mu (in [{mu_lo:g}, {mu_hi:g}]); the friction terms are weighted by d mu with "
             "d = sign(omega)", start=mu, unit="1", check=MU_RANGE, minimum=mu_lo, maximum=mu_hi),
        _var("omega", ("input", "omega"), "input", "continuous",
             f"disc speed Omega (rad/s, in [{om_lo:g}, {om_hi:g}]); its sign sets the sliding direction d = sign(Omega)",
             start=omega, unit="rad/s", display="rpm", check=OMEGA_RANGE, minimum=om_lo, maximum=om_hi),
    ]
    fixed = []
    for p in system.parameters:
        name = p.name
        if name in _RESERVED and name not in FIXED_PARAMETERS:
            raise ParameterError(f"parameter name '{name}' collides with an FMU variable name")
        if not _IDENT.match(name):
            raise ParameterError(f"parameter name '{name}' is not an identifier ([A-Za-z_][A-Za-z0-9_]*)")
        unit = _unit(p.unit)
        lo, hi = finite_range(p)
        what = p.description or name
        if name in FIXED_PARAMETERS:
            fixed.append(_var(name, ("parameter", name), "parameter", "fixed", f"{what}; fixed at initialisation",
                              start=p.value, unit=unit, check=(lo, hi), initial="exact", minimum=lo, maximum=hi))
            continue
        k_max = limits.get(name)
        bounds = ([f">= {lo:g}"] if lo is not None else []) + ([f"<= {hi:g}"] if hi is not None else [])
        desc = f"{what} ({', '.join([unit] + bounds)})"
        reason = None
        if k_max is not None and (hi is None or k_max < hi):  # the conditioning limit is the binding one
            desc += f"; <= {k_max:g}: above, rounding decides the in-band eigenvalues (refused as ill-conditioned)"
            hi, reason = k_max, "conditioning"
        v.append(_var(name, ("input", name), "input", "continuous", desc, start=p.value, unit=unit,
                      check=(lo, hi), minimum=lo, maximum=hi, max_reason=reason))
    v += fixed
    return v + _band_and_outputs(n_outputs, band_hz)


def _band_and_outputs(n_outputs: int, band_hz, band_note: str = "") -> list[dict]:
    """The parameters band_low, band_high and every output, in value-reference order."""
    swap = "modes are ranked anew at every step, so they swap places (and this jumps) when their noise indices cross"
    v = []
    lo, hi = band_hz
    v.append(_var("band_low", ("parameter", "band_low"), "parameter", "fixed",
                  f"lower limit of the frequency band of the outputs (Hz){band_note}; fixed at initialisation",
                  start=lo, unit="Hz", check=(0.0, None), initial="exact", minimum=0.0))
    v.append(_var("band_high", ("parameter", "band_high"), "parameter", "fixed",
                  f"upper limit of the frequency band of the outputs (Hz, >= band_low){band_note}; fixed at initialisation",
                  start=hi, unit="Hz", check=(0.0, None), initial="exact", minimum=0.0))
    out = lambda *a, **k: _var(*a, initial="calculated", **k)
    v += [
        out("n_unstable", ("summary", "n_unstable"), "output", "discrete",
            "number of unstable modes in the band (sigma > 1e-9 |lambda|)", type_="Integer"),
        out("n_modes", ("summary", "n_modes"), "output", "discrete",
            "number of modes in the band (one of each conjugate pair, omega > 0); mode[i] with i > n_modes are 0",
            type_="Integer"),
        out("max_noise_index", ("summary", "max_noise_index"), "output", "discrete",
            "largest noise index sigma/|lambda| in the band (0 if the band is empty)", unit="1"),
        out("max_sigma", ("summary", "max_sigma"), "output", "discrete",
            "largest growth rate sigma = Re(lambda) in the band (1/s; 0 if the band is empty)", unit="1/s"),
        out("dominant_frequency", ("summary", "dominant_frequency"), "output", "discrete",
            "frequency of the unstable mode with the largest noise index (Hz; 0 if no mode is unstable); " + swap,
            unit="Hz"),
        out("status", ("summary", "status"), "output", "discrete",
            "0 ok; why the outputs are NaN: " + ", ".join(f"{k} {name.lower().replace('_', ' ')}"
                                                          for k, name in _core.STATUS.items() if k)
            + " (fmu/README.md)", type_="Integer"),
        out("refused_input", ("summary", "refused_input"), "output", "discrete",
            "valueReference of the refused input or parameter (of the one that dominates an ill-conditioned "
            "point); -1 if none", type_="Integer"),
    ]
    for i in range(1, n_outputs + 1):
        rank = (f"; mode[{i}] is the {i}. mode of the band by noise index (descending), then frequency; modes "
                f"swap places when they cross; 0 if the band has fewer than {i} modes")
        v += [
            out(f"mode[{i}].sigma", ("mode", i - 1, "sigma"), "output", "discrete",
                f"growth rate sigma = Re(lambda) (1/s, > 0: unstable){rank}", unit="1/s"),
            out(f"mode[{i}].frequency", ("mode", i - 1, "frequency"), "output", "discrete",
                f"frequency Im(lambda) / 2 pi (Hz){rank}", unit="Hz"),
            out(f"mode[{i}].noise_index", ("mode", i - 1, "noise_index"), "output", "discrete",
                f"noise index sigma / |lambda| (> 0: unstable){rank}", unit="1"),
        ]
    v.append(_var("solves", ("local", "solves"), "local", "discrete",
                  "diagnostic: number of eigen solves this instance has made (one per change of the inputs)",
                  initial="calculated", type_="Integer"))
    return v


def interface_reduction(reduction: ParametricReduction, *, n_outputs: int, band_hz, start: Mapping[str, float]) -> list[dict]:
    """The variables of the FMU of a reduction, in value-reference order: one input per varied
    parameter (its range is the reduction's: outside, the FMU refuses the value), the band, the outputs.

    *start*: {parameter name: start value} of every varied parameter.
    """
    units = {MU.name: MU, OMEGA.name: OMEGA, **{p.name: p for p in reduction.system.parameters}}
    v = []
    for name, lo, hi in reduction.ranges:
        key = _VARIABLE_OF.get(name, name)
        if key in _RESERVED - set(_VARIABLE_OF.values()) or not _IDENT.match(key):
            raise ParameterError(f"parameter name '{name}' collides with an FMU variable name or is not an identifier")
        p = units[name]
        unit = _unit(p.unit)
        desc = (f"{p.description or name} ({unit}, in [{lo:g}, {hi:g}]: the range of the reduced model; "
                "a value outside is refused)")
        v.append(_var(key, ("input", key), "input", "continuous", desc, start=start[name], unit=unit,
                      display="rpm" if unit == "rad/s" else None, check=(lo, hi), minimum=lo, maximum=hi))
    r = reduction.region
    note = (f"; the outputs are the modes of the reduced model's region ({r.f_lo_hz:g} to {r.f_hi_hz:g} Hz, "
            f"{r.sigma_lo:g} <= sigma <= {r.sigma_hi:g} 1/s) in this band")
    return v + _band_and_outputs(n_outputs, band_hz, note)


def interface3(variables2: list[dict]) -> list[dict]:
    """The FMI 3.0 variables from the FMI 2.0 ones: ``time``, the same inputs, parameters and
    summaries, and the ranked modes as the arrays ``sigma``, ``frequency``, ``noise_index``."""
    n = sum(1 for v in variables2 if v["role"][0] == "mode") // 3
    v3 = [_var("time", ("time",), "independent", "continuous", "simulation time (s)", unit="s")]
    v3 += [v for v in variables2 if v["causality"] in ("input", "parameter") or v["role"][0] == "summary"]
    for i, v in enumerate(v3):
        if v["name"] == "n_modes":
            v3[i] = {**v, "description": "number of modes in the band (one of each conjugate pair, omega > 0); "
                                         "array elements beyond n_modes are 0"}
    rank = (f"; element i is the i-th mode of the band by noise index (descending), then frequency; modes swap "
            f"places when they cross; 0 beyond n_modes (N = {n})")
    v3 += [
        _var("sigma", ("array", "sigma"), "output", "discrete", f"growth rates sigma = Re(lambda) (1/s){rank}",
             unit="1/s", initial="calculated"),
        _var("frequency", ("array", "frequency"), "output", "discrete", f"frequencies Im(lambda) / 2 pi (Hz){rank}",
             unit="Hz", initial="calculated"),
        _var("noise_index", ("array", "noise_index"), "output", "discrete",
             f"noise indices sigma / |lambda| (> 0: unstable){rank}", unit="1", initial="calculated"),
    ]
    v3 += [v for v in variables2 if v["role"][0] == "local"]
    return v3


def _unit_definitions(used) -> ET.Element:
    units = ET.Element("UnitDefinitions")
    for name in [u for u in UNITS if u in used]:
        base, display = UNITS[name]
        u = ET.SubElement(units, "Unit", {"name": name})
        ET.SubElement(u, "BaseUnit", {k: str(e) for k, e in base.items()})
        for dname, factor in display.items():
            ET.SubElement(u, "DisplayUnit", {"name": dname, "factor": repr(factor)})
    return units


def _set_real_attributes(el: ET.Element, v: dict, used: set) -> None:
    if v["unit"] is not None:
        el.set("unit", v["unit"])
        used.add(v["unit"])
    if v["displayUnit"] is not None:
        el.set("displayUnit", v["displayUnit"])
    if v["min"] is not None:
        el.set("min", repr(float(v["min"])))
    if v["max"] is not None:
        el.set("max", repr(float(v["max"])))
    if v["start"] is not None:
        el.set("start", repr(float(v["start"])))
    elif "start" in el.attrib:
        del el.attrib["start"]


def fix_model_description3(xml: bytes, variables: list[dict]) -> bytes:
    """FMI 3.0: units with display units, min/max, exact starts; Outputs without feed-through, InitialUnknowns."""
    root = ET.fromstring(xml)
    mv = root.find("ModelVariables")
    els = list(mv)
    if [e.get("name") for e in els] != [v["name"] for v in variables]:
        raise RuntimeError("pythonfmu3 wrote other variables than the interface describes")
    used = set()
    vr = {}
    for el, v in zip(els, variables):
        vr[v["name"]] = el.get("valueReference")
        if v["type"] == "Real":
            _set_real_attributes(el, v, used)
    old = root.find("UnitDefinitions")
    if old is not None:
        root.remove(old)
    root.insert(list(root).index(root.find("CoSimulation")) + 1, _unit_definitions(used))
    old = root.find("ModelStructure")
    if old is not None:
        root.remove(old)
    ms = ET.SubElement(root, "ModelStructure")
    knowns = " ".join(vr[v["name"]] for v in variables if v["causality"] in ("input", "parameter"))
    outputs = [v for v in variables if v["causality"] == "output"]
    for v in outputs:
        ET.SubElement(ms, "Output", {"valueReference": vr[v["name"]], "dependencies": ""})
    for v in outputs:
        ET.SubElement(ms, "InitialUnknown", {"valueReference": vr[v["name"]], "dependencies": knowns})
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def fix_model_description(xml: bytes, variables: list[dict]) -> bytes:
    """Add UnitDefinitions, units, min/max, exact start values and a complete ModelStructure."""
    root = ET.fromstring(xml)
    by_name = {v["name"]: v for v in variables}
    mv = root.find("ModelVariables")
    svs = list(mv)
    if [sv.get("name") for sv in svs] != [v["name"] for v in variables]:
        raise RuntimeError("pythonfmu wrote other variables than the interface describes")
    used = set()
    for sv in svs:
        v = by_name[sv.get("name")]
        sv.set("causality", v["causality"])
        sv.set("variability", v["variability"])
        if v["initial"] is not None:
            sv.set("initial", v["initial"])
        elif "initial" in sv.attrib:
            del sv.attrib["initial"]
        typed = sv[0]
        if v["type"] == "Real":
            _set_real_attributes(typed, v, used)
        elif "start" in typed.attrib and v["start"] is None:
            del typed.attrib["start"]
    # UnitDefinitions right after CoSimulation (schema order: CoSimulation, UnitDefinitions, TypeDefinitions, LogCategories)
    old = root.find("UnitDefinitions")
    if old is not None:
        root.remove(old)
    units = _unit_definitions(used)
    cs = list(root).index(root.find("CoSimulation"))
    root.insert(cs + 1, units)
    # ModelStructure
    old = root.find("ModelStructure")
    if old is not None:
        root.remove(old)
    ms = ET.SubElement(root, "ModelStructure")
    index = {v["name"]: i + 1 for i, v in enumerate(variables)}
    knowns = " ".join(str(index[v["name"]]) for v in variables if v["causality"] in ("input", "parameter"))
    outputs = [v for v in variables if v["causality"] == "output"]
    o = ET.SubElement(ms, "Outputs")
    for v in outputs:
        ET.SubElement(o, "Unknown", {"index": str(index[v["name"]]), "dependencies": ""})
    iu = ET.SubElement(ms, "InitialUnknowns")
    for v in outputs:
        ET.SubElement(iu, "Unknown", {"index": str(index[v["name"]]), "dependencies": knowns})
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _model_identifier(name: str) -> str:
    if not _IDENT.match(name):
        raise ParameterError(f"model_name '{name}' must be an identifier ([A-Za-z_][A-Za-z0-9_]*): it names the binary")
    return name


def _reduction_start(reduction: ParametricReduction, mu, omega, start) -> dict:
    """{varied parameter: start value}: *mu*, *omega* and *start* where given, else the base value if in range, else the middle."""
    given = dict(start or {})
    for name, value in ((MU.name, mu), (OMEGA.name, omega)):
        if value is not None:
            given[name] = value
    varied = {name: (lo, hi) for name, lo, hi in reduction.ranges}
    base = reduction.base.parameter_values()
    out = {}
    for name in given:
        if name not in varied:
            raise ParameterError(f"'{name}' is not an input of the reduction's FMU: it is fixed at {base.get(name)!r}; "
                                 f"the inputs are {list(varied)}")
    for name, (lo, hi) in varied.items():
        x = _finite(f"start value of {name}", given[name]) if name in given else base[name]
        if name in given and not lo <= x <= hi:
            raise ParameterError(f"the start value of {name} must lie in the reduction's range [{lo}, {hi}] but found {x}")
        out[name] = float(x) if lo <= x <= hi else 0.5 * (lo + hi)
    return out


def build_fmu(system: ParametricSystem | ParametricReduction, path, *, n_outputs: int = 20, band_hz=None,
              mu: float | None = None, omega: float | None = None, model_name: str = "SquealBrake",
              description: str | None = None, fmi_version: int = 2, start: Mapping[str, float] | None = None) -> Path:
    """Freeze *system* and build a co-simulation FMU at *path*; returns the path.

    Parameters
    ----------
    system : ParametricSystem or ParametricReduction
        The frozen model, e.g. ``model.projected.system`` (any size; the terms are stored as they
        are). Each named parameter becomes an input with the parameter's unit, range and start
        value; ``disc_damping_ratio`` and ``stationary_damping_ratio`` become fixed parameters.
        A :class:`~squeal.core.parametric_reduction.ParametricReduction` (:func:`fmu.freeze.freeze_reduction`)
        has its varied parameters as the inputs, each within the reduction's range (a value
        outside is refused); the other parameters keep the reduction's base values, and the
        outputs are those of the eigenvalues in the reduction's region (and the band).
    path : str or Path
        The ``.fmu`` file to write (its folder is created).
    n_outputs : int
        N, the number of ranked modes among the outputs (``mode[1..N].*``; arrays of N in FMI 3.0).
    band_hz : (float, float), optional
        Start values of the parameters ``band_low``, ``band_high`` (Hz); default (0, 1e6), for a
        reduction the frequency band of its region.
    mu, omega : float, optional
        Start values of the inputs mu and omega (rad/s); default 0.5 and 10.0. The other start
        values are the parameters' nominal values. For a reduction only a varied parameter may
        be given; the default is its base value if in the range, else the middle of the range.
    model_name : str
        modelName and modelIdentifier (an identifier: it names the binary).
    description : str, optional
        The FMU's description.
    fmi_version : 2 or 3
        FMI 2.0 (pythonfmu, scalar outputs ``mode[i].sigma``, ...) or FMI 3.0 (pythonfmu3, array
        outputs ``sigma[N]``, ``frequency[N]``, ``noise_index[N]``).
    start : mapping, optional
        A reduction only: start values of its other varied parameters ({name: value}).
    """
    if fmi_version not in (2, 3):
        raise ParameterError(f"fmi_version must be 2 or 3 but found {fmi_version!r}")
    reduced = isinstance(system, ParametricReduction)
    if not reduced and not isinstance(system, ParametricSystem):
        raise ParameterError(f"build_fmu: expected a ParametricSystem or a ParametricReduction, not {type(system).__name__}")
    if isinstance(n_outputs, bool) or not isinstance(n_outputs, (int, np.integer)) or not 1 <= n_outputs <= 10000:
        raise ParameterError(f"n_outputs must be an integer in [1, 10000] but found {n_outputs!r}")
    n_outputs = int(n_outputs)
    if band_hz is None:
        band_hz = (system.region.f_lo_hz, system.region.f_hi_hz) if reduced else (0.0, 1.0e6)
    lo, hi = (_finite("band_hz[0]", band_hz[0]), _finite("band_hz[1]", band_hz[1]))
    if not 0.0 <= lo <= hi:
        raise ParameterError(f"band_hz must satisfy 0 <= low <= high but found {tuple(band_hz)}")
    if reduced:
        starts = _reduction_start(system, mu, omega, start)
    else:
        if start is not None:
            raise ParameterError("build_fmu: start values by name are for a ParametricReduction; a ParametricSystem's "
                                 "named inputs start at their nominal values")
        mu = _finite("mu", 0.5 if mu is None else mu)
        if not MU_RANGE[0] <= mu <= MU_RANGE[1]:
            raise ParameterError(f"mu must lie in [{MU_RANGE[0]}, {MU_RANGE[1]}] but found {mu}")
        omega = _finite("omega", 10.0 if omega is None else omega)
        if not OMEGA_RANGE[0] <= omega <= OMEGA_RANGE[1]:
            raise ParameterError(f"omega must lie in [{OMEGA_RANGE[0]}, {OMEGA_RANGE[1]}] rad/s but found {omega}")
    name = _model_identifier(model_name)
    path = Path(path)
    if path.suffix != ".fmu":
        raise ParameterError(f"the FMU path must end in .fmu but found '{path}'")
    try:
        if fmi_version == 3:
            from pythonfmu3.builder import FmuBuilder
        else:
            from pythonfmu.builder import FmuBuilder
    except ImportError:
        need = "pythonfmu3==0.3.4" if fmi_version == 3 else "pythonfmu==0.7.0"
        raise SquealError(f"building an FMI {fmi_version}.0 FMU needs {need} (pip install {need})") from None
    if reduced:
        arrays = freeze_reduction(system)
        variables = interface_reduction(system, n_outputs=n_outputs, band_hz=(lo, hi), start=starts)
        parameters = {r[0]: _VARIABLE_OF.get(r[0], r[0]) for r in system.ranges}
        what = (f"a mode-wise reduced squeal brake model ({system.n} DOFs, {system.modes} modes, "
                f"{system.size} basis columns; inputs {', '.join(parameters.values())}; "
                + ("error estimates within the build's tolerances" if system.converged
                   else "NOT converged: error estimates above the build's tolerances")
                + ("" if system.margin_ok else "; modes may enter the region between snapshots unseen") + ")")
    else:
        arrays = freeze(system)
        limits = conditioning_limits(arrays, system, mu, omega, (lo, hi))
        variables = interface(system, n_outputs=n_outputs, band_hz=(lo, hi), mu=mu, omega=omega, limits=limits)
        parameters = {**_VARIABLE_OF, **{p.name: p.name for p in system.parameters}}
        what = f"a frozen squeal brake model ({system.n} DOFs)"
    if fmi_version == 3:
        variables = interface3(variables)
    npz = io.BytesIO()
    np.savez(npz, **arrays)
    npz_bytes = npz.getvalue()
    source = (SLAVE3_SOURCE if fmi_version == 3 else SLAVE_SOURCE).read_text(encoding="utf-8")
    core_source = CORE_SOURCE.read_text(encoding="utf-8")
    expression_source = EXPRESSION_SOURCE.read_text(encoding="utf-8")
    spec = {
        "fmi_version": fmi_version,
        "model_name": name,
        "description": description or (f"Complex eigenvalues of {what}: "
                                       f"growth rate, frequency and noise index of {n_outputs} ranked modes"),
        "n": system.n,
        "n_outputs": n_outputs,
        "parameters": parameters,
        "variables": variables,
    }
    parts = [npz_bytes, json.dumps(spec, sort_keys=True).encode(), source.encode(), core_source.encode(),
             expression_source.encode()]
    if reduced:
        spec["kind"] = "reduction"
        kernel_source = MODE_SOLVE_SOURCE.read_text(encoding="utf-8")
        parts[1] = json.dumps(spec, sort_keys=True).encode()
        parts.append(kernel_source.encode())
    digest = hashlib.sha256()
    for part in parts:
        digest.update(part)
    module = f"squeal_fmu{fmi_version}_{digest.hexdigest()[:16]}"
    spec["module"] = module
    spec["core_module"] = f"{module}_core"
    spec["expression_module"] = f"{module}_expression"
    if reduced:
        spec["mode_solve_module"] = f"{module}_mode_solve"
    path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="squeal_fmu_") as tmp:
        tmp = Path(tmp)
        src = tmp / "src"
        src.mkdir()
        script = src / f"{module}.py"
        script.write_text(source, encoding="utf-8")
        files = [src / "interface.json", src / ("reduction.npz" if reduced else "terms.npz"),
                 src / f"{spec['core_module']}.py", src / "requirements.txt", src / f"{spec['expression_module']}.py"]
        files[0].write_text(json.dumps(spec, indent=1), encoding="utf-8")
        files[1].write_bytes(npz_bytes)
        files[2].write_text(core_source, encoding="utf-8")
        files[3].write_text(RUNTIME_REQUIREMENTS, encoding="utf-8")  # for `pythonfmu deploy -f FILE.fmu`
        files[4].write_text(expression_source, encoding="utf-8")
        if reduced:
            files.append(src / f"{spec['mode_solve_module']}.py")
            files[5].write_text(kernel_source, encoding="utf-8")
        out = tmp / "out"
        out.mkdir()
        saved_path = list(sys.path)
        try:
            if fmi_version == 3:
                raw = FmuBuilder.build_FMU(script, dest=out, project_files=files)
            else:
                raw = FmuBuilder.build_FMU(script, dest=out / f"{name}.fmu", project_files=files)
        finally:
            # the builders leave the script folder on sys.path and the modules imported: undo both
            sys.path[:] = saved_path
            for m in (module, spec["core_module"], spec["expression_module"], spec.get("mode_solve_module")):
                sys.modules.pop(m, None)
        _rewrite(Path(raw), path, variables, fix_model_description3 if fmi_version == 3 else fix_model_description)
    return path


#: The symbol of pythonfmu's (and pythonfmu3's) exit-time release of the interpreter state.
_EXIT_SYMBOL = b"finalizePythonInterpreter"
_ENDBR64 = b"\xf3\x0f\x1e\xfa"


def patch_exit_crash(so: bytes) -> bytes:
    """pythonfmu's Linux binary with ``finalizePythonInterpreter`` made a no-op (*so* unchanged if
    it has no such exported function).

    pythonfmu 0.7.0 (and pythonfmu3 0.3.4) keep the interpreter state in a static
    ``std::shared_ptr<PyState> pyState``, and also reset it in ``__attribute__((destructor))
    onLibraryUnload -> finalizePythonInterpreter() { pyState = nullptr; }``. At ``exit()`` without
    ``dlclose`` the C++ static destructor (an ``atexit`` handler) runs first and frees the PyState;
    then ``_dl_fini`` calls the ELF destructor, whose ``pyState = nullptr`` releases the freed
    control block again: a double free that glibc reports at the next ``free`` ("free(): corrupted
    unsorted chunks", in scipy's libgfortran ``close_units``; found with valgrind: "Invalid read ...
    in finalizePythonInterpreter, block free'd by __run_exit_handlers"). The static destructor alone
    does all the work (~PyState finalises the interpreter the FMU started, or nothing in a Python
    host), on ``dlclose`` as at exit, so returning at once from the ELF destructor is safe. The
    first instruction after an ``endbr64`` landing pad becomes ``ret``.
    """
    data = bytearray(so)
    if data[:4] != b"\x7fELF" or data[4] != 2 or data[5] != 1:  # 64-bit little-endian ELF only
        return so
    e_phoff, e_shoff = struct.unpack_from("<QQ", data, 0x20)
    e_phentsize, e_phnum, e_shentsize, e_shnum = struct.unpack_from("<HHHH", data, 0x36)
    sections = [struct.unpack_from("<IIQQQQIIQQ", data, e_shoff + i * e_shentsize) for i in range(e_shnum)]
    for _, sh_type, _, _, offset, size, link, _, _, entsize in sections:
        if sh_type != 11 or entsize != 24:  # SHT_DYNSYM
            continue
        strings = sections[link][4]
        for k in range(size // 24):
            name, info, _, shndx, value, _ = struct.unpack_from("<IBBHQQ", data, offset + 24 * k)
            start = strings + name
            if info & 0xF != 2 or shndx == 0 or data[start:data.index(b"\0", start)] != _EXIT_SYMBOL:  # STT_FUNC
                continue
            for i in range(e_phnum):
                p_type, _, p_offset, p_vaddr, _, p_filesz = struct.unpack_from("<IIQQQQ", data, e_phoff + i * e_phentsize)
                if p_type == 1 and p_vaddr <= value < p_vaddr + p_filesz:  # PT_LOAD
                    at = value - p_vaddr + p_offset
                    at += len(_ENDBR64) if data[at:at + 4] == _ENDBR64 else 0
                    data[at] = 0xC3  # ret
                    return bytes(data)
    return so


def _rewrite(raw: Path, dest: Path, variables: list[dict], fix) -> None:
    """Copy the FMU with the fixed modelDescription.xml and patched Linux binaries, compressed, atomically.

    (:func:`squeal.io.atomic_write`: the umask's file mode; a full disk is an OutputError naming *dest*.)
    """
    def write(tmp):
        with zipfile.ZipFile(raw) as zin, zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                data = zin.read(item.filename)
                if item.filename == "modelDescription.xml":
                    data = fix(data, variables)
                elif item.filename.startswith("binaries/") and "linux" in item.filename and item.filename.endswith(".so"):
                    data = patch_exit_crash(data)
                if "__pycache__" in item.filename:
                    continue
                zout.writestr(item.filename, data)

    atomic_write(dest, write)

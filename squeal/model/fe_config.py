"""The configuration of a job on an imported finite-element brake: ``[fe_brake]`` with ``[analysis]``, ``[reduction]``, ``[propensity]``.

A TOML file with an ``[fe_brake]`` table (:mod:`squeal.model.fe_brake`, ``docs/fe-brake-import.md``)
is a job on that brake; the other sections are checked against :data:`FE_SCHEMA` as every
configuration is (:func:`squeal.model.config.validate`: unknown keys refused with the nearest
valid key, types and ranges checked)::

    [analysis]
    friction_coefficient = 0.0        # mu of the operating points (default: the declared nominal, else 0)
    disc_speeds = [12.566]            # Omega (rad/s) of the operating points (default: the declared nominal)
    band_hz = [0, 6500]               # band of the eigenvalues (Hz)
    sigma_range_per_s = [-200, 2000]  # growth-rate window (1/s) of the region solve (default [-0.005, 0.05] x 2 pi f_high)
    solver = "full"                   # full: the exact sparse region solve; reduced: the parametric reduction

    [reduction]                       # the fast path of sweeps, the FMU and propensity studies
    parameters = ["Omega"]            # varied over their declared ranges (default: Omega if its range is finite)
    ranges = {friction_scale = [0.8, 1.2]}  # optional: narrower ranges of varied parameters for the reduction
    eigenvalue_tolerance = 1e-8       # estimated eigenvalue error / largest |lambda| in the region
    backward_error_tolerance = 1e-10  # backward error of the lifted eigenpairs
    max_snapshots = 16
    cluster_tolerance = 0.0           # modes closer than this relative distance share a basis
    veering_tolerance = 0.01          # a mode that stops converging shares a basis with the modes this close
    training_points = 33
    workers = 1                       # processes for the snapshot solves (2: two snapshots per step)

The result is a configuration dict like :func:`~squeal.model.config.load_config`'s, with the
imported :class:`~squeal.model.fe_brake.FEBrake` under ``"fe_brake"``, so that the
:class:`~squeal.model.case.Case` reads its operating points and band the same way.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

from ..errors import ConfigError, nearest
from ..textfile import read_text
from .config import SCHEMA, Key, _f, load_config, validate
from .fe_brake import fe_brake_from_table

__all__ = ["FE_SCHEMA", "load_fe_config", "load_any_config", "is_fe"]

#: Sections and keys of a job on an imported FE brake (the ``[fe_brake]`` table itself: fe_brake.py).
FE_SCHEMA: dict[str, dict[str, Key]] = {
    "analysis": {
        "friction_coefficient": Key(list, None, "mu, one value or a list (default: the declared nominal, else 0)",
                                    item=float, low=0.0, high=10.0, scalar_ok=True),
        "disc_speeds": Key(list, None, "Omega (rad/s), one value or a list (default: the declared nominal)",
                           item=float, low=-1e4, high=1e4, scalar_ok=True),
        "band_hz": Key(list, [500.0, 10000.0], "[low, high] frequency band (Hz)", item=float, low=0.0, high=1e6, length=2),
        "sigma_range_per_s": Key(list, None, "[low, high] growth-rate window of the region solve (1/s)", item=float,
                                 low=-1e7, high=1e7, length=2),
        "solver": Key(str, "full", "full: exact sparse region solve; reduced: the parametric reduction",
                      choices=("full", "reduced")),
    },
    "reduction": {
        "parameters": Key(list, None, "parameters varied over their declared ranges (default: Omega)", item=str),
        "ranges": Key(dict, {}, "narrower ranges of varied parameters for the reduction: {name = [lower, upper]} "
                      "within the declared ones"),
        "eigenvalue_tolerance": _f(1e-8, "estimated eigenvalue error relative to the largest |lambda|", 0.0, 1.0, open_low=True),
        "backward_error_tolerance": _f(1e-10, "backward error of the lifted eigenpairs", 0.0, 1.0, open_low=True),
        "max_snapshots": Key(int, 16, "largest number of snapshot solves", low=1, high=1000),
        "cluster_tolerance": _f(0.0, "modes closer than this relative distance share a basis", 0.0, 1.0),
        "veering_tolerance": _f(0.01, "a mode whose estimate stops converging shares a basis with the modes closer "
                                "than this relative distance (veering pairs)", 0.0, 1.0),
        "training_points": Key(int, 33, "training points per parameter", low=3, high=10000),
        "workers": Key(int, 1, "processes for the snapshot solves", low=1, high=256),
    },
    "propensity": SCHEMA["propensity"],
}


def is_fe(cfg: dict) -> bool:
    """True for a configuration of an imported FE brake."""
    return "fe_brake" in cfg


def load_any_config(path) -> dict:
    """The configuration at *path*: of an imported FE brake when it has ``[fe_brake]``, else :func:`load_config`."""
    if path is None:
        return load_config(None)
    p = Path(path)
    raw = _parse(p)
    return load_fe_config(p, raw) if "fe_brake" in raw else load_config(p)


def _parse(p: Path) -> dict:
    text = read_text(p, error=ConfigError, what="configuration")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML: {exc}") from None


def load_fe_config(path, raw: dict | None = None) -> dict:
    """Read (or take the parsed *raw*) TOML of a job on an imported FE brake and check it (module docstring)."""
    p = Path(path)
    raw = dict(_parse(p) if raw is None else raw)
    if "fe_brake" not in raw:
        raise ConfigError(f"{p}: no [fe_brake] table")
    brake = fe_brake_from_table(raw.pop("fe_brake"), p.resolve().parent, where=str(p), source=p)
    for section in raw:
        if section not in FE_SCHEMA:
            raise ConfigError(f"{p}: unknown section [{section}] for an imported FE brake{nearest(section, FE_SCHEMA)}; "
                              f"valid: {['fe_brake', *FE_SCHEMA]}")
    cfg = validate(raw, str(p), FE_SCHEMA)
    a, r = cfg["analysis"], cfg["reduction"]
    nominal = brake.nominal_values
    if a["friction_coefficient"] is None:
        a["friction_coefficient"] = [nominal.get("mu", 0.0)]
    if a["disc_speeds"] is None:
        a["disc_speeds"] = [nominal.get("Omega", 0.0)]
    lo, hi = a["band_hz"]
    if lo >= hi:
        raise ConfigError(f"{p}: [analysis] band_hz must be [low, high] with low < high but found {[lo, hi]}")
    if a["sigma_range_per_s"] is None:
        w = 2 * math.pi * hi
        a["sigma_range_per_s"] = [-0.005 * w, 0.05 * w]
    s_lo, s_hi = a["sigma_range_per_s"]
    if s_lo >= s_hi:
        raise ConfigError(f"{p}: [analysis] sigma_range_per_s must be [low, high] with low < high but found {[s_lo, s_hi]}")
    names = brake.parameter_names
    for key, values in (("friction_coefficient", a["friction_coefficient"]), ("disc_speeds", a["disc_speeds"])):
        pname = "mu" if key == "friction_coefficient" else "Omega"
        if pname in names:
            for v in values:
                try:
                    brake.parameter(pname).check(v)
                except ValueError as exc:
                    raise ConfigError(f"{p}: [analysis] {key}: {exc}") from None
    if r["parameters"] is None:
        finite = [q.name for q in brake.parameters if math.isfinite(q.lower) and math.isfinite(q.upper)]
        r["parameters"] = ["Omega"] if "Omega" in finite else finite
    for name in r["parameters"]:
        if name not in names:
            raise ConfigError(f"{p}: [reduction] parameters: '{name}' is not a declared parameter{nearest(name, names)}; "
                              f"declared: {list(names)}")
        q = brake.parameter(name)
        if not (math.isfinite(q.lower) and math.isfinite(q.upper)):
            raise ConfigError(f"{p}: [reduction] parameters: '{name}' has no finite range: declare "
                              f"[fe_brake.parameters.{name}] range = [lower, upper]")
    for name, value in r["ranges"].items():
        where = f"{p}: [reduction] ranges: '{name}'"
        if name not in r["parameters"]:
            raise ConfigError(f"{where} is not among the reduction's parameters {r['parameters']}{nearest(name, r['parameters'])}")
        if not (isinstance(value, list) and len(value) == 2 and all(isinstance(v, (int, float)) for v in value)):
            raise ConfigError(f"{where} must be [lower, upper] (two numbers) but found {value!r}")
        lo, hi = (float(v) for v in value)
        q = brake.parameter(name)
        if not (q.lower <= lo < hi <= q.upper):
            raise ConfigError(f"{where} must satisfy {q.lower:g} <= lower < upper <= {q.upper:g} (the declared range) "
                              f"but found {[lo, hi]}")
        r["ranges"][name] = (lo, hi)
    cfg["fe_brake"] = brake
    cfg["_path"] = str(p)
    cfg["_base_dir"] = str(p.resolve().parent)
    return cfg

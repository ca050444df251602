"""TOML configuration: one schema, strict checking, the paper's case as the built-in default.

Every key is declared once in :data:`SCHEMA` with its type, range and default. An unknown key is
refused with its name and the nearest valid key; a value of the wrong type or out of range is
refused with the key and the allowed range. The built-in default is the paper's disc (section 6,
values of ``squeal/data/paper_case.toml``) with a clamped inner edge.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from ..checks import STIFFNESS_RATIO_LIMIT
from ..distributions import check_bands, check_inputs
from ..errors import ConfigError, nearest
from ..stationary.brake import DEFAULT_SPRINGS
from ..textfile import read_text
from ..disc import AnnularPlate, InnerEdge
import numpy as np
from ..disc.combined import CombinedModes
from ..disc.axisymmetric import HubSupport, TopHatDisc
from ..disc.mindlin import MindlinPlate
from ..disc.inplane import InPlaneDisc, InPlaneEdge

__all__ = ["Key", "SCHEMA", "load_config", "default_config", "paper_case", "plate_from_config", "disc_from_config", "declared_springs"]


@dataclass(frozen=True)
class Key:
    """One configuration key: type, inclusive range, default, description with unit."""

    type: type | tuple
    default: Any
    doc: str
    low: float | None = None
    high: float | None = None
    open_low: bool = False
    open_high: bool = False
    choices: tuple | None = None
    item: type | None = None  # element type of a list
    scalar_ok: bool = False  # a list key that also takes a single value
    length: int | None = None  # required list length
    check: Any = None  # check(where, value) -> value for a structured key; where is "path: [section.key"

    def range_text(self) -> str:
        if self.choices:
            return f"one of {list(self.choices)}"
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        return f"{'(' if self.open_low or self.low is None else '['}{lo}, {hi}{')' if self.open_high or self.high is None else ']'}"


def _f(default, doc, low=None, high=None, **kw) -> Key:
    return Key(float, default, doc, low, high, **kw)


#: Sections and keys. A section maps key -> Key; nested tables are free-form only where noted.
SCHEMA: dict[str, dict[str, Key]] = {
    "disc": {
        "model": Key(str, "plate", "disc model: Kirchhoff plate (Bessel), Mindlin thick plate, or axisymmetric solid",
                     choices=("plate", "mindlin", "axisymmetric")),
        "inner_radius": _f(0.045, "a, inner radius (m); 0.01 b <= a < b (see DISC_RATIOS)", 0.0, None, open_low=True),
        "outer_radius": _f(0.133, "b, outer radius (m); 1 mm to 10 m: a brake disc (the largest, of wind turbines and "
                           "mining trucks, are ~1 m)", 1e-3, 10.0),
        "thickness": _f(0.012, "h, thickness (m); 0.001 b <= h <= b (see DISC_RATIOS)", 0.0, None, open_low=True),
        "youngs_modulus": _f(1.2e11, "E (Pa); 1e5 (soft elastomers) to 1e13: no real solid is stiffer than diamond "
                             "(1.2e12 Pa)", 1e5, 1e13),
        "poissons_ratio": _f(0.211, "nu", -1.0, 0.5, open_low=True, open_high=True),
        "density": _f(7200.0, "rho (kg/m^3); 1 (the lightest aerogels) to 3e4: no element is denser than osmium "
                      "(22,590 kg/m^3)", 1.0, 3e4),
        "damping_ratio": _f(0.0, "modal damping ratio xi of the disc", 0.0, 1.0),
        "nodal_circles": Key(list, [0], "k values retained", item=int, low=0, high=20),
        "max_nodal_diameters": Key(int, 9, "modes l = -L..L retained", low=0, high=60),
        "inner_edge": Key(str, "clamped", "inner-edge support", choices=("clamped", "elastic", "free")),
        "translational_stiffness": _f(1e9, "k_w of an elastic inner edge (N/m^2)", 0.0, None),
        "rotational_stiffness": _f(1e6, "k_phi of an elastic inner edge (N/rad)", 0.0, None),
        "in_plane_modes": Key(bool, False, "add the disc's in-plane (radial, tangential) modes with the same k and l"),
        "shear_factor": _f(math.pi**2 / 12, "mindlin: shear correction factor kappa", 0.0, 1.0, open_low=True),
        "hat_height": _f(0.0, "axisymmetric: height of the hat wall (m); 0: a plain annulus supported at inner_radius",
                         0.0, 1.0),
        "hat_wall_thickness": _f(0.007, "axisymmetric: hat wall thickness (m)", 0.0, 1.0, open_low=True),
        "hat_radius": _f(0.0, "axisymmetric: inner radius of the hat wall (m); 0: the ring's inner radius", 0.0, 1.0),
        "flange_thickness": _f(0.008, "axisymmetric: flange thickness (m)", 0.0, 1.0, open_low=True),
        "flange_inner_radius": _f(0.0325, "axisymmetric: inner radius of the flange (m)", 0.0, 1.0, open_low=True),
        "bolt_circle_radius": _f(0.050, "axisymmetric: radius of the bolt circle, the support (m)", 0.0, 1.0, open_low=True),
        "hub_axial_stiffness": _f(1e10, "axisymmetric/in-plane, elastic inner_edge: axial support (N/m^2)", 0.0, None),
        "hub_radial_stiffness": _f(1e10, "axisymmetric/in-plane, elastic inner_edge: radial support (N/m^2)", 0.0, None),
        "hub_tangential_stiffness": _f(1e10, "axisymmetric/in-plane, elastic inner_edge: tangential support (N/m^2)",
                                       0.0, None),
        "element_size": _f(0.0, "axisymmetric: element size of the cross-section mesh (m); 0: automatic", 0.0, 1.0),
    },
    "stationary": {
        "model": Key(str, "reference", "reference brake, or 'import' with the keys of docs/stationary-import.md",
                     choices=("reference", "import")),
        "mesh": Key(str, "default", "reference-brake mesh density", choices=("coarse", "default", "fine")),
        "pad_modulus": _f(8e9, "in-plane Young's modulus of the friction material (Pa); paper: 5.4e9-10.8e9", 1e8, 1e12),
        "pad_anisotropy": _f(0.5, "E_z / E_r of the friction material", 0.01, 100.0),
        "friction_layer_factor": _f(1.0, "Table III factor on the friction-layer moduli", 0.0, 1e6, open_low=True),
    },
    "springs": {},  # free-form: stiffness name -> value (N/m or N m/rad), checked against the model
    "reduction": {
        "enabled": Key(bool, True, "Craig-Bampton reduction of the stationary model"),
        "cutoff_hz": _f(0.0, "fixed-interface modes kept up to this frequency (Hz); 0: 2.5 x band top", 0.0, None),
        "residual_vectors": Key(int, 32, "residual-inertia Ritz vectors added to the fixed-interface modes; 0: plain Craig-Bampton",
                                low=0, high=1000),
    },
    "contact": {
        "static": Key(bool, True, "static contact analysis first; nodes that lift off drop out of the coupling"),
        "line_pressure_pa": _f(1.0e6, "brake line pressure (Pa)", 0.0, 1e9, open_low=True),
    },
    "analysis": {
        "friction_coefficient": Key(list, [0.7], "mu, one value or a list", item=float, low=0.0, high=10.0, scalar_ok=True),
        "disc_speeds": Key(list, [0.01, 6.2], "Omega (rad/s), one value or a list", item=float, low=-1e4, high=1e4, scalar_ok=True),
        "stationary_damping_ratio": _f(0.001, "modal damping ratio of the stationary parts", 0.0, 1.0),
        "band_hz": Key(list, [500.0, 10000.0], "[low, high] frequency band reported (Hz)", item=float, low=0.0, high=1e6, length=2),
        "solver": Key(str, "full", "full solve, or projection onto the mu = 0 modes", choices=("full", "projected")),
        "projection_cutoff_hz": _f(0.0, "projected solver: real modes up to this frequency (Hz), plus the complex modes of the first (mu, last Omega) below it; 0: 1.2 x band top", 0.0, None),
    },
    "propensity": {  # squeal propensity (squeal/propensity): Monte Carlo at mu, Omega of [analysis] unless sampled
        "inputs": Key(dict, {}, "uncertain inputs: [propensity.inputs.NAME] distribution = uniform|normal|lognormal "
                      "with low, high | mean, std | median, log_std (+ optional low, high); empty: the built-in example",
                      check=check_inputs),
        "sampling": Key(str, "sobol", "Monte Carlo design without Sobol' indices", choices=("random", "sobol", "halton")),
        "sobol_indices": Key(bool, False, "Saltelli design and Sobol' indices (SALib)"),
        "seed": Key(int, 0, "seed of the design", low=0),
        "bands_hz": Key(list, [], "[[low, high], ...] bands (Hz); empty: Table IV + shift_hz",
                        check=check_bands),
        "shift_hz": _f(200.0, "shift of the Table IV bands (Hz)", -1e4, 1e4),
        "retries": Key(int, 2, "extra attempts of a failing sample before it is reported", low=0, high=100),
        "confidence": _f(0.95, "level of the probability intervals (Clopper-Pearson)", 0.5, 1.0, open_high=True),
    },
}


#: Ratios of the [disc] dimensions checked at load, (low, high) inclusive, with their reasons.
DISC_RATIOS = {
    # the Bessel Y_l, K_l terms of the annular plate grow as (beta a)^-l: at a/b = 1e-3 they overflow
    # double precision for the l <= 60 the schema allows (measured; 1e-2 works), and a brake disc sits
    # on a hub of a/b ~ 0.2-0.5
    "inner_radius / outer_radius": (0.01, 1.0),
    # thinner than b/1000 is a foil (bending stiffness D ~ h^3 vanishes), thicker than b a cylinder:
    # neither is a disc that the plate and disc models describe
    "thickness / outer_radius": (1e-3, 1.0),
}

#: Absolute bound (N/m or N m/rad) of a [springs] value, checked at load before anything is built:
#: the stiffest connection inside a brake-sized (<= 1 m) assembly of the stiffest solid
#: (E ~ 1.2e12 Pa) is E L ~ 1e12, and 1e15 leaves three decades for penalty-type rigid links.
#: The model's own stiffness scale bounds the values further once the stationary model is read
#: (:data:`squeal.checks.STIFFNESS_RATIO_LIMIT`, ``StationaryModel.check_spring_values``).
SPRING_LIMIT = 1e15


def _cross_check(cfg: dict, path: str) -> None:
    """Checks that relate several keys, at load and before any computation (*path* names the file)."""
    d = cfg["disc"]
    a, b, h, E = d["inner_radius"], d["outer_radius"], d["thickness"], d["youngs_modulus"]
    if a >= b:
        raise ConfigError(f"{path}: [disc] inner_radius = {a:g} m must be < outer_radius = {b:g} m")
    for ratio, value in (("inner_radius / outer_radius", a / b), ("thickness / outer_radius", h / b)):
        lo, hi = DISC_RATIOS[ratio]
        if not lo <= value <= hi:
            raise ConfigError(f"{path}: [disc] {ratio} = {value:.3g} is outside [{lo:g}, {hi:g}] "
                              f"({'a hub of 1 % of the disc radius or more' if ratio.startswith('inner') else 'a disc, neither a foil nor a cylinder'})")
    D = E * h**3 / (12.0 * (1.0 - d["poissons_ratio"] ** 2))
    scales = {"translational_stiffness": (D / b**3, "D / b^3"), "rotational_stiffness": (D / b, "D / b")}
    for name in ("hub_axial_stiffness", "hub_radial_stiffness", "hub_tangential_stiffness"):
        scales[name] = (E * h / b, "E h / b")
    if d["inner_edge"] == "elastic":
        for name, (scale, text) in scales.items():
            if d[name] > STIFFNESS_RATIO_LIMIT * scale:
                raise ConfigError(
                    f"{path}: [disc] {name} = {d[name]:g} is above {STIFFNESS_RATIO_LIMIT:.3g} x the disc's own {text} = "
                    f"{STIFFNESS_RATIO_LIMIT * scale:.3g}: as stiff as a clamp to 1e-8, beyond it only rounding error grows; "
                    "use inner_edge = 'clamped'")
    springs = cfg.get("springs", {})
    st = cfg["stationary"]
    for name, value in springs.items():
        if st["model"] != "import" and name in ("pad_modulus", "friction_layer_factor"):
            _check_value(path, "springs", name, SCHEMA["stationary"][name], value)  # the [stationary] key's range
        elif value > SPRING_LIMIT:
            raise ConfigError(f"{path}: [springs] {name} = {value:g} is above {SPRING_LIMIT:g} N/m (or N m/rad): stiffer "
                              "than any connection in a brake-sized assembly of the stiffest solid (E L ~ 1e12)")
    if springs:
        valid = declared_springs(cfg)
        for name in springs if valid is not None else ():
            if name not in valid:
                raise ConfigError(f"{path}: [springs] unknown stiffness '{name}'{nearest(name, valid)}; valid: {list(valid)}")


def declared_springs(cfg: dict) -> tuple[str, ...] | None:
    """Names of the stiffness terms of the model of *cfg*, known without building it.

    The reference brake: ``friction_layer_factor``, ``pad_modulus`` and its named springs; an
    imported model: its ``[stationary.springs.NAME]`` tables. None where only the build tells.
    """
    st = cfg["stationary"]
    if st["model"] == "reference":
        return ("friction_layer_factor", "pad_modulus") + tuple(DEFAULT_SPRINGS)
    springs = st.get("table", {}).get("springs")
    return tuple(springs) if isinstance(springs, dict) else None


#: Sections whose keys are not fixed by the schema.
FREE_SECTIONS = ("springs",)


def _check_value(path: str, section: str, name: str, key: Key, value: Any) -> Any:
    where = f"{path}: [{section}] {name}"
    if key.check is not None:
        return key.check(f"{path}: [{section}.{name}", value)
    if key.type is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where} must be a number in {key.range_text()} but found {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{where} must be finite, in {key.range_text()}, but found {value}")
    elif key.type is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where} must be an integer in {key.range_text()} but found {value!r}")
    elif key.type is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where} must be a string, {key.range_text()}, but found {value!r}")
        if key.choices and value not in key.choices:
            raise ConfigError(f"{where} = '{value}' is not {key.range_text()}{nearest(value, key.choices)}")
        return value
    elif key.type is list:
        if key.scalar_ok and not isinstance(value, list):
            value = [value]
        if not isinstance(value, list) or not value:
            raise ConfigError(f"{where} must be a non-empty list but found {value!r}")
        if key.length is not None and len(value) != key.length:
            raise ConfigError(f"{where} must be a list of {key.length} values but found {len(value)}")
        out = []
        for i, v in enumerate(value):
            sub = Key(key.item, None, key.doc, key.low, key.high, key.open_low, key.open_high)
            out.append(_check_value(path, section, f"{name}[{i}]", sub, v))
        return out
    elif key.type is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} must be true or false but found {value!r}")
        return value
    lo_bad = key.low is not None and (value < key.low or (key.open_low and value == key.low))
    hi_bad = key.high is not None and (value > key.high or (key.open_high and value == key.high))
    if lo_bad or hi_bad:
        raise ConfigError(f"{where} = {value} is out of range {key.range_text()}: {key.doc}")
    return value


def validate(raw: dict, path: str = "<config>", schema: dict = SCHEMA) -> dict:
    """Check *raw* (a parsed TOML document) against *schema*; return it merged with defaults."""
    out = {section: {k: key.default for k, key in keys.items()} for section, keys in schema.items()}
    for section, table in raw.items():
        if section not in schema:
            raise ConfigError(f"{path}: unknown section [{section}]{nearest(section, schema)}")
        if not isinstance(table, dict):
            raise ConfigError(f"{path}: '{section}' must be a table [{section}]")
        keys = schema[section]
        if section == "stationary" and (table.get("model") == "import" or "mass" in table or "stiffness" in table):
            out[section] = {"model": "import", "table": {k: v for k, v in table.items() if k != "model"}}
            continue
        if section in FREE_SECTIONS:
            for name, value in table.items():
                out[section][name] = _check_value(path, section, name, _f(0.0, "stiffness", 0.0, None), value)
            continue
        for name, value in table.items():
            if name not in keys:
                raise ConfigError(f"{path}: unknown key '{name}' in [{section}]{nearest(name, keys)}")
            out[section][name] = _check_value(path, section, name, keys[name], value)
    if schema is SCHEMA:
        _cross_check(out, path)
    return out


def load_config(path: str | Path | None) -> dict:
    """Read and validate a TOML configuration file; ``None`` gives :func:`default_config`."""
    if path is None:
        return default_config()

    p = Path(path)
    text = read_text(p, error=ConfigError, what="configuration")  # UTF-8, with or without a BOM
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML: {exc}") from None
    cfg = validate(raw, str(p))
    cfg["_path"] = str(p)
    cfg["_base_dir"] = str(p.resolve().parent)
    lo, hi = cfg["analysis"]["band_hz"]
    if lo >= hi:
        raise ConfigError(f"{p}: [analysis] band_hz must be [low, high] with low < high but found {[lo, hi]}")
    return cfg


def paper_case() -> dict:
    """The numbers the paper states (section 6), as shipped in ``squeal/data/paper_case.toml``."""
    return tomllib.loads(resources.files("squeal").joinpath("data/paper_case.toml").read_text(encoding="utf-8"))


def default_config() -> dict:
    """The built-in job: the paper's disc with a clamped inner edge."""
    case = paper_case()["disc"]
    raw = {"disc": {k: case[k] for k in SCHEMA["disc"] if k in case}}
    raw["disc"]["inner_edge"] = "clamped"
    return validate(raw, "built-in default")


def plate_from_config(cfg: dict):
    """The :class:`~squeal.disc.AnnularPlate` described by the ``[disc]`` section."""
    d = cfg["disc"]
    edge = {
        "clamped": InnerEdge.clamped,
        "free": InnerEdge.free,
        "elastic": lambda: InnerEdge(d["translational_stiffness"], d["rotational_stiffness"]),
    }[d["inner_edge"]]()
    return AnnularPlate(
        d["inner_radius"], d["outer_radius"], d["thickness"], d["youngs_modulus"], d["poissons_ratio"], d["density"],
        edge=edge, damping_ratio=d["damping_ratio"],
    )


def disc_from_config(cfg: dict):
    """The disc modes the ``[disc]`` section describes, ready for :func:`squeal.core.coupling.couple`.

    ``model = "plate"`` (Kirchhoff, exact Bessel), ``"mindlin"`` (thick plate) or
    ``"axisymmetric"`` (solid cross-section, plain annulus or top hat): the modes with k in
    ``nodal_circles`` and |l| <= ``max_nodal_diameters``; with ``in_plane_modes`` also the in-plane
    modes of the same k and l (the annulus' plane-stress modes for the plates, the solid's own).
    """
    d = cfg["disc"]
    ks, L = list(d["nodal_circles"]), d["max_nodal_diameters"]
    plate = plate_from_config(cfg)
    if d["model"] == "axisymmetric":
        support = {
            "clamped": HubSupport.clamped,
            "free": HubSupport.free,
            "elastic": lambda: HubSupport(d["hub_axial_stiffness"], d["hub_radial_stiffness"], d["hub_tangential_stiffness"]),
        }[d["inner_edge"]]()
        material = dict(youngs_modulus=d["youngs_modulus"], poissons_ratio=d["poissons_ratio"], density=d["density"],
                        support=support, damping_ratio=d["damping_ratio"])
        if d["hat_height"] == 0.0:
            disc = TopHatDisc.annulus(d["inner_radius"], d["outer_radius"], d["thickness"], **material)
        else:
            disc = TopHatDisc(d["inner_radius"], d["outer_radius"], d["thickness"], d["hat_height"],
                              d["hat_wall_thickness"], hat_radius=d["hat_radius"] or None,
                              flange_inner_radius=d["flange_inner_radius"],
                              flange_thickness=d["flange_thickness"], bolt_circle_radius=d["bolt_circle_radius"], **material)
        mesh = disc.mesh(d["element_size"] or None)
        per_family = 3 * (max(ks) + 1) + 3  # a first guess at what holds the highest k of each kind
        while True:
            modes = disc.modes(max_nodal_diameters=L, modes_per_family=per_family, mesh=mesh)
            oop = np.asarray(modes.kind) == "out_of_plane"
            found = set(zip(modes.k[oop].tolist(), np.abs(modes.l[oop]).tolist()))
            missing = [(k, n) for k in ks for n in range(L + 1) if (k, n) not in found]
            if not missing:
                break
            if per_family >= 200:
                raise ConfigError(f"[disc] the axisymmetric disc has no out-of-plane mode (k, l) = {missing[0]} among the "
                                  f"lowest {per_family} of its family: lower nodal_circles or max_nodal_diameters")
            per_family *= 2  # a family whose lowest modes are mostly in-plane: take more
        keep = np.isin(modes.k, ks)  # the orders ks within each kind
        if not d["in_plane_modes"]:
            keep &= np.asarray(modes.kind) == "out_of_plane"
        return modes.select(keep)
    if d["model"] == "mindlin":
        out_of_plane = MindlinPlate.from_plate(plate, shear_factor=d["shear_factor"]).modes(nodal_circles=ks, max_nodal_diameters=L)
    else:
        out_of_plane = plate.modes(nodal_circles=ks, max_nodal_diameters=L)
    if not d["in_plane_modes"]:
        return out_of_plane

    edge = {
        "clamped": InPlaneEdge.clamped,
        "free": InPlaneEdge.free,
        "elastic": lambda: InPlaneEdge(d["hub_radial_stiffness"], d["hub_tangential_stiffness"]),
    }[d["inner_edge"]]()
    in_plane = InPlaneDisc.from_plate(plate, edge=edge).modes(nodal_circles=ks, max_nodal_diameters=L)
    return CombinedModes((out_of_plane, in_plane))

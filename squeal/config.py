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

from .errors import ConfigError, nearest

__all__ = ["Key", "SCHEMA", "load_config", "default_config", "paper_case", "plate_from_config"]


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
        "model": Key(str, "plate", "disc model", choices=("plate",)),
        "inner_radius": _f(0.045, "a, inner radius (m)", 0.0, None, open_low=True),
        "outer_radius": _f(0.133, "b, outer radius (m)", 0.0, None, open_low=True),
        "thickness": _f(0.012, "h, thickness (m)", 0.0, None, open_low=True),
        "youngs_modulus": _f(1.2e11, "E (Pa)", 0.0, None, open_low=True),
        "poissons_ratio": _f(0.211, "nu", -1.0, 0.5, open_low=True, open_high=True),
        "density": _f(7200.0, "rho (kg/m^3)", 0.0, None, open_low=True),
        "damping_ratio": _f(0.0, "modal damping ratio xi of the disc", 0.0, 1.0),
        "nodal_circles": Key(list, [0], "k values retained", item=int, low=0, high=20),
        "max_nodal_diameters": Key(int, 9, "modes l = -L..L retained", low=0, high=60),
        "inner_edge": Key(str, "clamped", "inner-edge support", choices=("clamped", "elastic", "free")),
        "translational_stiffness": _f(1e9, "k_w of an elastic inner edge (N/m^2)", 0.0, None),
        "rotational_stiffness": _f(1e6, "k_phi of an elastic inner edge (N/rad)", 0.0, None),
    },
}


def _check_value(path: str, section: str, name: str, key: Key, value: Any) -> Any:
    where = f"{path}: [{section}] {name}"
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
        if not isinstance(value, list) or not value:
            raise ConfigError(f"{where} must be a non-empty list but found {value!r}")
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
        raise ConfigError(f"{where} = {value} is out of range {key.range_text()}")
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
        for name, value in table.items():
            if name not in keys:
                raise ConfigError(f"{path}: unknown key '{name}' in [{section}]{nearest(name, keys)}")
            out[section][name] = _check_value(path, section, name, keys[name], value)
    return out


def load_config(path: str | Path | None) -> dict:
    """Read and validate a TOML configuration file; ``None`` gives :func:`default_config`."""
    if path is None:
        return default_config()
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read configuration ({exc.strerror})") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML: {exc}") from None
    cfg = validate(raw, str(p))
    cfg["_base_dir"] = str(p.resolve().parent)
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
    from .disc import AnnularPlate, InnerEdge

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

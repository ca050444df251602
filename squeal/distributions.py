"""Input distributions of a propensity study and the checks of their configuration tables.

The distribution kinds (uniform, normal, lognormal; inverse CDF ``ppf``, exact truncation) and
the checks of the ``[propensity.inputs]`` and ``[propensity] bands_hz`` tables. They sit below the
configuration (:mod:`squeal.model.config` checks these tables with them) and the propensity study
(:mod:`squeal.studies.propensity.spec` builds its design from them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError, ParameterError, nearest
from scipy import stats

__all__ = ["Distribution", "DISTRIBUTIONS", "SAMPLINGS", "FIXED_INPUTS", "ALLOWED_LOW", "check_support",
           "check_inputs", "check_bands"]

#: Distribution kinds and their keys (required, optional).
DISTRIBUTIONS = {
    "uniform": (("low", "high"), ()),
    "normal": (("mean", "std"), ("low", "high")),
    "lognormal": (("median", "log_std"), ("low", "high")),
}
SAMPLINGS = ("random", "sobol", "halton")
#: Inputs of every brake evaluator besides its stiffness terms (dimensionless, rad/s, ratios).
FIXED_INPUTS = ("mu", "omega", "stationary_damping_ratio", "disc_damping_ratio")

#: Values each input may take: (low, low included, what it is). Omega may take any finite value
#: (its sign is the sense of rotation); every other name is a stiffness term (N/m, N m/rad, Pa,
#: or the dimensionless friction-layer factor), which must be > 0: 0 removes the joint or the
#: material and leaves a singular stiffness.
ALLOWED_LOW = {
    "mu": (0.0, True, "a friction coefficient"),
    "omega": (-math.inf, False, "a disc speed (rad/s)"),
    "stationary_damping_ratio": (0.0, True, "a damping ratio"),
    "disc_damping_ratio": (0.0, True, "a damping ratio"),
}
_STIFFNESS_LOW = (0.0, False, "a stiffness term")


def check_support(d: "Distribution") -> None:
    """Refuse a distribution whose support [low, high] leaves its input's allowed range (:data:`ALLOWED_LOW`).

    The ranges are those of a brake's inputs (:class:`~squeal.studies.propensity.SystemEvaluator`; the
    ``[propensity.inputs]`` of a configuration); a spec for another evaluator is not checked.
    Raises :class:`~squeal.errors.ParameterError` ``"input 'mu': ..."`` (a sample outside the
    range would fail at run time and drop out of the probabilities).
    """
    low, closed, what = ALLOWED_LOW.get(d.name, _STIFFNESS_LOW)
    if low == -math.inf or d.low > low or (closed and d.low == low) or (d.kind == "lognormal" and low <= 0):
        return
    need = f"{'>=' if closed else '>'} {low:g}"
    hint = ("give a low bound" if d.kind != "uniform" else "raise low") + f" {need}"
    if d.kind != "lognormal" and not closed:
        hint += " (or use a lognormal distribution)"
    raise ParameterError(f"input '{d.name}': {what} must be {need} but the {d.kind} distribution reaches "  # (lognormal: > 0)
                         f"{d.low:g}; {hint}")


@dataclass(frozen=True)
class Distribution:
    """One uncertain input.

    Attributes
    ----------
    name : str
        ``mu``, ``omega`` (rad/s), ``stationary_damping_ratio``, ``disc_damping_ratio`` or a
        stiffness term of the model (N/m, N m/rad; ``pad_modulus`` in Pa, ``friction_layer_factor`` 1).
    kind : ``"uniform"``, ``"normal"`` or ``"lognormal"``
    a, b : float
        uniform: low, high; normal: mean, std (> 0); lognormal: median (> 0), std of ln x (> 0).
    low, high : float
        Truncation bounds (normal, lognormal; -inf / inf for none). For uniform equal to a, b.
    """

    name: str
    kind: str
    a: float
    b: float
    low: float = -math.inf
    high: float = math.inf

    def __post_init__(self):
        where = f"input '{self.name}'"
        if self.kind not in DISTRIBUTIONS:
            raise ParameterError(f"{where}: distribution '{self.kind}' is not one of {list(DISTRIBUTIONS)}"
                                 f"{nearest(self.kind, DISTRIBUTIONS)}")
        for k in ("a", "b", "low", "high"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) or math.isnan(v):
                raise ParameterError(f"{where}: {k} must be a number but found {v!r}")
            object.__setattr__(self, k, float(v))
        a, b = self.a, self.b
        if self.kind == "uniform":
            if not (math.isfinite(a) and math.isfinite(b) and a < b):
                raise ParameterError(f"{where}: uniform needs finite low < high but found low = {a:g}, high = {b:g}")
            object.__setattr__(self, "low", a)
            object.__setattr__(self, "high", b)
        else:
            if not math.isfinite(a) or not (math.isfinite(b) and b > 0):
                names = DISTRIBUTIONS[self.kind][0]
                raise ParameterError(f"{where}: {self.kind} needs a finite {names[0]} and {names[1]} > 0 but found "
                                     f"{names[0]} = {a:g}, {names[1]} = {b:g}")
            if self.kind == "lognormal" and a <= 0:
                raise ParameterError(f"{where}: lognormal median must be > 0 but found {a:g}")
            if not self.low < self.high:
                raise ParameterError(f"{where}: bounds need low < high but found low = {self.low:g}, high = {self.high:g}")
            if self.kind == "lognormal" and self.high <= 0:
                raise ParameterError(f"{where}: lognormal high bound must be > 0 but found {self.high:g}")
            lo, hi = self._cdf(np.array([self.low, self.high]))
            if not hi - lo > 1e-12:  # a window the distribution (practically) never reaches
                raise ParameterError(f"{where}: bounds [{self.low:g}, {self.high:g}] hold no probability of the "
                                     f"{self.kind} distribution")

    def _cdf(self, x):
        if self.kind == "normal":
            return stats.norm.cdf(x, self.a, self.b)
        with np.errstate(divide="ignore"):
            return stats.norm.cdf(np.log(np.maximum(x, 0.0)) - math.log(self.a), 0.0, self.b)

    def ppf(self, u) -> np.ndarray:
        """Values at the unit-uniform numbers *u* (inverse CDF, truncated to [low, high])."""
        u = np.asarray(u, dtype=float)
        if self.kind == "uniform":
            return self.a + u * (self.b - self.a)
        lo, hi = self._cdf(np.array([self.low, self.high]))
        z = stats.norm.ppf(lo + u * (hi - lo))
        x = self.a + self.b * z if self.kind == "normal" else self.a * np.exp(self.b * z)
        return np.clip(x, self.low, self.high)  # rounding at the bounds

    @property
    def support(self) -> tuple[float, float]:
        return self.low, self.high

    def to_dict(self) -> dict:
        req, _ = DISTRIBUTIONS[self.kind]
        d = {"distribution": self.kind, req[0]: self.a, req[1]: self.b}
        if self.kind != "uniform":
            d.update({"low": self.low if math.isfinite(self.low) else None,
                      "high": self.high if math.isfinite(self.high) else None})
        return d


def _number(where: str, key: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{where} {key} must be a finite number but found {value!r}")
    return float(value)


def check_inputs(where: str, table) -> dict:
    """Check the ``[propensity.inputs]`` table (``name = {distribution = ..., ...}``); return it normalised.

    *where* is the message prefix without the closing bracket, e.g. ``"run.toml: [propensity.inputs"``.

    Names are not checked here (the model knows its stiffness terms; see :func:`spec_from_config`).
    Raises :class:`~squeal.errors.ConfigError` naming the key and the nearest valid choice.
    """
    if not isinstance(table, dict):
        raise ConfigError(f"{where}] must be a table of inputs, e.g. [propensity.inputs.mu], but found {table!r}")
    out = {}
    for name, entry in table.items():
        w = f"{where}.{name}]"
        if not isinstance(entry, dict):
            raise ConfigError(f"{w} must be a table with 'distribution' and its parameters but found {entry!r}")
        kind = entry.get("distribution")
        if kind is None:
            raise ConfigError(f"{w} has no 'distribution' (one of {list(DISTRIBUTIONS)})")
        if kind not in DISTRIBUTIONS:
            raise ConfigError(f"{w} distribution = {kind!r} is not one of {list(DISTRIBUTIONS)}"
                              f"{nearest(str(kind), DISTRIBUTIONS)}")
        req, opt = DISTRIBUTIONS[kind]
        allowed = ("distribution",) + req + opt
        for key in entry:
            if key not in allowed:
                raise ConfigError(f"{w} unknown key '{key}' for a {kind} distribution{nearest(key, allowed)}")
        for key in req:
            if key not in entry:
                raise ConfigError(f"{w} {kind} needs '{key}' (keys: {', '.join(req + opt)})")
        vals = {k: _number(w, k, entry[k]) for k in req + opt if k in entry}
        try:
            d = Distribution(name, kind, vals[req[0]], vals[req[1]], vals.get("low", -math.inf), vals.get("high", math.inf))
            check_support(d)
        except ParameterError as exc:
            raise ConfigError(f"{w} {str(exc).split(': ', 1)[1]}") from None
        out[name] = d.to_dict()
    return out


def check_bands(where: str, value) -> list:
    """Check ``[propensity] bands_hz = [[low, high], ...]`` (Hz); return it as a list of [low, high]."""
    if not isinstance(value, list) or not all(isinstance(b, list) for b in value):
        raise ConfigError(f"{where}] must be a list of [low, high] pairs (Hz), e.g. [[1500, 2000]], but found {value!r}")
    out = []
    for i, b in enumerate(value):
        if len(b) != 2:
            raise ConfigError(f"{where}[{i}]] must be a [low, high] pair but found {b!r}")
        lo, hi = (_number(f"{where}[{i}]]", k, v) for k, v in zip(("low", "high"), b))
        if not 0 <= lo < hi:
            raise ConfigError(f"{where}[{i}]] = {b!r} needs 0 <= low < high")
        out.append([lo, hi])
    return out

"""The data of the gap diagnosis: test conditions, observations (measurement rows as arrays) and predictions (modes).

Conditions: disc modal tests form one condition, assembly modal tests another (the applied brake
at Omega = 0, mu = 0: no sliding), and squeal rows one condition per distinct (Omega, mu, p)
(empty cells take the configuration's first disc speed, friction coefficient and line pressure).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ...errors import MeasurementError, ParameterError

__all__ = ["Condition", "Observations", "Predictions", "DEFAULT_REL_UNCERTAINTY"]

#: Relative frequency uncertainty assumed for a row without ``uncertainty_hz`` (typical modal-test scatter).
DEFAULT_REL_UNCERTAINTY = 0.005


@dataclass(frozen=True)
class Condition:
    """A test condition: kind, disc speed Omega (rad/s), friction coefficient mu, line pressure (Pa)."""

    kind: str
    omega: float = 0.0
    mu: float = 0.0
    pressure: float = float("nan")

    def describe(self) -> str:
        if self.kind == "disc_mode":
            return "disc modal test"
        if self.kind == "assembly_mode":
            return "assembly modal test (Omega = 0, mu = 0)"
        return f"squeal at Omega = {self.omega:g} rad/s, mu = {self.mu:g}"


@dataclass(frozen=True)
class Observations:
    """Measurement rows as arrays (NaN where not known).

    Attributes
    ----------
    frequency_hz, rel_sigma : ndarray
        Frequency (Hz) and relative one-sigma uncertainty (``uncertainty_hz / frequency_hz``, or
        :data:`DEFAULT_REL_UNCERTAINTY` where not given).
    uncertainty_given : ndarray of bool
    k, l : ndarray
        Nodal circles and |nodal diameters| (NaN: not identified).
    kind : ndarray of str
    condition : ndarray of int
        Index into *conditions*.
    sigma_per_s : ndarray
        Measured growth rate (1/s), NaN where not measured.
    line : ndarray of int
    label : ndarray of str
    conditions : tuple of Condition
    path : str
    """

    frequency_hz: np.ndarray
    rel_sigma: np.ndarray
    uncertainty_given: np.ndarray
    k: np.ndarray
    l: np.ndarray
    kind: np.ndarray
    condition: np.ndarray
    sigma_per_s: np.ndarray
    line: np.ndarray
    label: np.ndarray
    conditions: tuple
    path: str = ""

    def __post_init__(self):
        n = len(self.frequency_hz)
        for name in ("rel_sigma", "uncertainty_given", "k", "l", "kind", "condition", "sigma_per_s", "line", "label"):
            if len(getattr(self, name)) != n:
                raise ParameterError(f"{name}: expected ({n},) but found {np.shape(getattr(self, name))}")

    def __len__(self) -> int:
        return len(self.frequency_hz)

    @classmethod
    def from_measurements(cls, ms, *, omega: float = 0.01, mu: float = 0.7, pressure: float = 1e6) -> "Observations":
        """From a :class:`~squeal.measurements.MeasurementSet`; *omega*, *mu*, *pressure* fill empty squeal cells."""
        f = np.asarray(ms.frequency_hz, dtype=float)
        if np.any(f <= 0):
            i = int(np.argmax(f <= 0))
            raise MeasurementError(f"{ms.path}:{int(ms.line[i])}: column 'frequency_hz': a frequency must be > 0")
        u = np.asarray(ms.uncertainty_hz, dtype=float)
        given = np.isfinite(u) & (u > 0)
        rel = np.where(given, u / f, DEFAULT_REL_UNCERTAINTY)
        conds, index, cond_id = [], {}, np.zeros(len(f), dtype=int)
        for i, kind in enumerate(ms.kind):
            if kind == "disc_mode":
                c = Condition("disc_mode", math.nan, math.nan)
            elif kind == "assembly_mode":
                c = Condition("assembly_mode", 0.0, 0.0)
            else:
                om = ms.omega_rad_s[i]
                m = ms.friction_coefficient[i]
                p = ms.line_pressure_pa[i]
                c = Condition("squeal", float(omega if np.isnan(om) else om), float(mu if np.isnan(m) else m),
                              float(pressure if np.isnan(p) else p))
            key = (c.kind, c.omega, c.mu, c.pressure) if c.kind == "squeal" else (c.kind,)
            if key not in index:
                index[key] = len(conds)
                conds.append(c)
            cond_id[i] = index[key]
        return cls(f, rel, given, np.asarray(ms.nodal_circles, float), np.asarray(ms.nodal_diameters, float),
                   np.asarray(ms.kind).astype(str), cond_id, np.asarray(ms.sigma_per_s, float),
                   np.asarray(ms.line, int), np.asarray(ms.label, dtype=object), tuple(conds), str(ms.path))

    def select(self, idx) -> "Observations":
        idx = np.asarray(idx)
        return dataclasses.replace(self, **{n: getattr(self, n)[idx] for n in (
            "frequency_hz", "rel_sigma", "uncertainty_given", "k", "l", "kind", "condition", "sigma_per_s", "line", "label")})


@dataclass(frozen=True)
class Predictions:
    """Predicted modes of every condition.

    Attributes
    ----------
    frequency_hz : ndarray
    kind : ndarray of str
        The observation kind they answer (``disc_mode``, ``assembly_mode``, ``squeal``).
    k, l : ndarray
        Labels for the pairing (NaN: none; brake modes carry none).
    condition : ndarray of int
    sigma : ndarray
        Real part of the eigenvalue (1/s) for brake modes, NaN for disc modes.
    partner : ndarray of int
        Index of the doublet partner (-1: none).
    source : ndarray of str
        ``out_of_plane``, ``in_plane`` (disc) or ``brake``.
    family : ndarray
        Nodal-diameter family for the grouping (|l| of a disc mode, the dominant disc nodal
        diameter of a brake mode; NaN: none).
    component : ndarray of str
        Dominant component (``disc`` for the disc alone; the largest energy share for brake modes).
    """

    frequency_hz: np.ndarray
    kind: np.ndarray
    k: np.ndarray
    l: np.ndarray
    condition: np.ndarray
    sigma: np.ndarray
    partner: np.ndarray
    source: np.ndarray
    family: np.ndarray
    component: np.ndarray

    _FIELDS = ("frequency_hz", "kind", "k", "l", "condition", "sigma", "partner", "source", "family", "component")

    def __post_init__(self):
        n = len(self.frequency_hz)
        for name in self._FIELDS[1:]:
            if len(getattr(self, name)) != n:
                raise ParameterError(f"{name}: expected ({n},) but found {np.shape(getattr(self, name))}")

    def __len__(self) -> int:
        return len(self.frequency_hz)

    @property
    def eligible(self) -> np.ndarray:
        """Predictions that may pair: all (a squeal row without a measured growth rate takes only
        unstable modes, sigma > 0; one with a measured rate any mode, its rate compared in the
        residual: see :func:`squeal.studies.gap.pairing.pair`)."""
        return np.ones(len(self), dtype=bool)

    @staticmethod
    def concatenate(parts) -> "Predictions":
        parts = [p for p in parts if p is not None and len(p)]
        if not parts:
            return Predictions(*[np.zeros(0)] * 10)
        out, offset = {}, 0
        fixed = []
        for p in parts:
            part = p.partner.copy()
            part[part >= 0] += offset
            fixed.append(part)
            offset += len(p)
        for name in Predictions._FIELDS:
            out[name] = np.concatenate([fixed[i] if name == "partner" else getattr(p, name) for i, p in enumerate(parts)])
        return Predictions(**out)

    def with_frequencies(self, f: np.ndarray, sigma: np.ndarray | None = None) -> "Predictions":
        return dataclasses.replace(self, frequency_hz=np.asarray(f, float), sigma=self.sigma if sigma is None else sigma)


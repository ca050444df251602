"""Parametric second-order systems: M, C and K as affine operators in named parameters.

``M(p) = sum_i theta_i(p) M_i`` and likewise C and K (:class:`~squeal.affine.AffineOperator`). The
assembled moving-load system (Eq. 24) has the parameters

* ``mu`` (friction coefficient, >= 0) and ``Omega`` (disc speed, rad/s), always present: the
  friction terms carry the coefficient ``mu * direction(Omega)`` (the signed coefficient d mu,
  d = sign(Omega) with d = +1 at Omega = 0), the speed terms ``Omega`` and ``Omega**2``;
* every interface spring (N/m, N m/rad; element factors such as ``pad_modulus`` in Pa);
* ``disc_damping_ratio`` and ``stationary_damping_ratio`` when the damping is a single ratio
  (modal damping; :mod:`squeal.core.coupling`).

A new operating point is a weighted sum of stored matrices, never a re-assembly.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..affine import AffineOperator, Parameter, find_parameter, parameter_table
from ..checks import finite
from ..errors import ParameterError, nearest
from .system import SecondOrderSystem

__all__ = ["ParametricSystem", "OperatingPoint", "MU", "OMEGA", "FRICTION", "RESERVED"]

#: The parameters every parametric system has: the friction coefficient and the disc speed.
MU = Parameter("mu", 0.0, "1", "friction coefficient", lower=0.0)
OMEGA = Parameter("Omega", 0.0, "rad/s", "disc speed (its sign is the direction of sliding)")
RESERVED = (MU.name, OMEGA.name)
#: The coefficient of the friction terms of Eq. 24: the signed friction coefficient d mu.
FRICTION = "mu * direction(Omega)"


@dataclass(frozen=True)
class OperatingPoint:
    """Friction coefficient mu (>= 0), disc speed omega (rad/s) and values of named parameters.

    *values* holds the other parameters of the system (spring stiffnesses in N/m or N m/rad,
    damping ratios, ...) as ``(name, value)`` pairs; :meth:`ParametricSystem.point` fills in every
    parameter of the system, so a point it made is complete.
    """

    mu: float
    omega: float
    values: tuple[tuple[str, float], ...] = ()

    def __post_init__(self):
        mu = finite("mu", self.mu)
        if mu < 0:
            raise ParameterError(f"mu must be >= 0 but found {mu}")
        object.__setattr__(self, "mu", mu)
        object.__setattr__(self, "omega", finite("omega", self.omega))
        values = tuple((str(k), finite(f"parameter '{k}'", v)) for k, v in dict(self.values).items())
        for k, _ in values:
            if k in RESERVED:
                raise ParameterError(f"parameter '{k}' is given by the operating point's mu / omega, not in values")
        object.__setattr__(self, "values", values)

    @property
    def direction(self) -> float:
        """d = sign(Omega): the direction of sliding (+1 at Omega = 0, by convention)."""
        return -1.0 if self.omega < 0 else 1.0

    def parameter_values(self) -> dict[str, float]:
        """{name: value} of every parameter, ``mu`` and ``Omega`` included (what coefficients are evaluated at)."""
        return {"mu": self.mu, "Omega": self.omega, **dict(self.values)}


@dataclass(frozen=True)
class ParametricSystem:
    """M, C, K as :class:`~squeal.affine.AffineOperator`; ``at(point)`` gives a :class:`SecondOrderSystem`.

    Parameters
    ----------
    labels : tuple of str
        One per DOF.
    M, C, K : AffineOperator (or a sequence of (n, n) matrices, each with coefficient 1)
    parameters : tuple of Parameter
        The named parameters besides ``mu`` and ``Omega`` (their nominal values, units, ranges);
        every coefficient may name only these and ``mu``, ``Omega``.
    """

    labels: tuple[str, ...]
    M: AffineOperator
    C: AffineOperator
    K: AffineOperator
    parameters: tuple[Parameter, ...] = ()

    def __post_init__(self):
        n = len(self.labels)
        object.__setattr__(self, "labels", tuple(self.labels))
        params = tuple(self.parameters)
        table = parameter_table(params)
        for name in RESERVED:
            if name in table:
                raise ParameterError(f"parameter '{name}' is reserved (the operating point's {name})")
        object.__setattr__(self, "parameters", params)
        for name in ("M", "C", "K"):
            op = getattr(self, name)
            if not isinstance(op, AffineOperator):
                op = AffineOperator(tuple(op))
                object.__setattr__(self, name, op)
            op.check_shape(n, name)
            op.check_parameters(set(table) | set(RESERVED), f"{name} term")

    @property
    def n(self) -> int:
        return len(self.labels)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    @property
    def nominal_values(self) -> dict[str, float]:
        """{name: nominal value} of the named parameters (``mu``, ``Omega`` excluded)."""
        return {p.name: p.value for p in self.parameters}

    def parameter(self, name: str) -> Parameter:
        return find_parameter(self.parameters, name)

    def with_parameters(self, **values: float) -> "ParametricSystem":
        """A copy with new nominal values (checked against each parameter's range)."""
        for name in values:
            self.parameter(name)
        params = tuple(Parameter(p.name, values.get(p.name, p.value), p.unit, p.description, p.lower, p.upper)
                       for p in self.parameters)
        return ParametricSystem(self.labels, self.M, self.C, self.K, params)

    def point(self, mu: float, omega: float, values: Mapping[str, float] | None = None) -> OperatingPoint:
        """An :class:`OperatingPoint` with every named parameter (nominal unless in *values*).

        Unknown names are refused with the nearest valid name; values outside a parameter's
        range are refused with the range.
        """
        table = {p.name: p for p in self.parameters}
        out = {p.name: p.value for p in self.parameters}
        for name, v in (values or {}).items():
            if name not in table:
                raise ParameterError(f"unknown parameter '{name}'{nearest(name, table)}; valid: {sorted(table)}")
            out[name] = table[name].check(v)
        return OperatingPoint(mu, omega, tuple(out.items()))

    def matrices(self, point: OperatingPoint) -> tuple:
        """(M, C, K) at *point*."""
        values = point.parameter_values()
        return tuple(getattr(self, name).evaluate(values, self.n) for name in ("M", "C", "K"))

    def at(self, point: OperatingPoint) -> SecondOrderSystem:
        """The :class:`SecondOrderSystem` at *point*."""
        M, C, K = self.matrices(point)
        return SecondOrderSystem(M, C, K, self.labels)

    def map(self, f, labels=None) -> "ParametricSystem":
        """Every term mapped by the linear *f* (e.g. a projection), parameters kept."""
        labels = self.labels if labels is None else tuple(labels)
        return ParametricSystem(labels, self.M.map(f), self.C.map(f), self.K.map(f), self.parameters)

    def project(self, V: np.ndarray, W: np.ndarray | None = None, labels=None) -> "ParametricSystem":
        """Galerkin (``W = V``) or Petrov-Galerkin projection of every term: ``W^H X V``."""
        labels = tuple(labels) if labels is not None else tuple(f"mode {i}" for i in range(V.shape[1]))
        return ParametricSystem(labels, self.M.project(V, W), self.C.project(V, W), self.K.project(V, W),
                                self.parameters)

    def transform(self, Q: np.ndarray, real: bool = False) -> "ParametricSystem":
        """``Q^H X Q`` for a unitary *Q*; with *real*, drop the (rounding-level) imaginary part."""
        return ParametricSystem(self.labels, self.M.transform(Q, real), self.C.transform(Q, real),
                                self.K.transform(Q, real), self.parameters)

    def add_terms(self, M: AffineOperator | None = None, C: AffineOperator | None = None,
                  K: AffineOperator | None = None, parameters=()) -> "ParametricSystem":
        """The system with extra terms (and the parameters they name) appended."""
        empty = AffineOperator(())
        return ParametricSystem(self.labels, self.M + (M or empty), self.C + (C or empty), self.K + (K or empty),
                                self.parameters + tuple(parameters))


def finite_range(p: Parameter) -> tuple[float | None, float | None]:
    """(lower, upper) of *p* with infinite ends as None (for files and the FMU's min/max)."""
    return (None if math.isinf(p.lower) else p.lower, None if math.isinf(p.upper) else p.upper)

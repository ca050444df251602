"""Parametric second-order systems: matrices as sums of terms in mu, Omega and spring values.

The assembled moving-load system (Eq. 24) is linear in the (signed) friction coefficient, at
most quadratic in the disc speed Omega and linear in every interface stiffness. Keeping those
pieces as separate terms means a new operating point is a weighted sum of stored matrices,
never a re-assembly.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..checks import finite
from ..errors import ParameterError, nearest
from .system import SecondOrderSystem

__all__ = ["Term", "ParametricSystem", "OperatingPoint"]


@dataclass(frozen=True)
class Term:
    """``mu^mu_power * Omega^omega_power * (k_spring or 1) * matrix``."""

    matrix: np.ndarray
    mu_power: int = 0
    omega_power: int = 0
    spring: str | None = None

    def weight(self, mu: float, omega: float, springs: Mapping[str, float]) -> float:
        w = mu**self.mu_power * omega**self.omega_power
        if self.spring is not None:
            w *= springs[self.spring]
        return w


@dataclass(frozen=True)
class OperatingPoint:
    """Friction coefficient mu (>= 0), disc speed omega (rad/s), spring values (N/m, N m/rad)."""

    mu: float
    omega: float
    springs: tuple[tuple[str, float], ...] = ()

    def __post_init__(self):
        mu = finite("mu", self.mu)
        if mu < 0:
            raise ParameterError(f"mu must be >= 0 but found {mu}")
        object.__setattr__(self, "mu", mu)
        object.__setattr__(self, "omega", finite("omega", self.omega))
        springs = tuple((str(k), finite(f"stiffness '{k}'", v)) for k, v in dict(self.springs).items())
        for k, v in springs:
            if v < 0:
                raise ParameterError(f"stiffness '{k}' must be >= 0 but found {v}")
        object.__setattr__(self, "springs", springs)

    @property
    def direction(self) -> float:
        """d = sign(Omega): the direction of sliding (+1 at Omega = 0, by convention)."""
        return -1.0 if self.omega < 0 else 1.0


@dataclass(frozen=True)
class ParametricSystem:
    """M, C, K as sums of :class:`Term`; ``at(point)`` gives a :class:`SecondOrderSystem`.

    The friction terms carry ``mu_power = 1`` and are weighted by the signed coefficient
    ``d mu`` with d = sign(Omega), so that reversing the disc reverses the friction.
    """

    labels: tuple[str, ...]
    M: tuple[Term, ...]
    C: tuple[Term, ...]
    K: tuple[Term, ...]
    springs: tuple[tuple[str, float], ...] = ()

    def __post_init__(self):
        n = len(self.labels)
        for name in ("M", "C", "K"):
            for t in getattr(self, name):
                if np.shape(t.matrix) != (n, n):
                    raise ParameterError(f"{name} term: expected ({n}, {n}) but found {np.shape(t.matrix)}")
                if t.spring is not None and t.spring not in dict(self.springs):
                    raise ParameterError(f"{name} term names unknown spring '{t.spring}'")

    @property
    def n(self) -> int:
        return len(self.labels)

    @property
    def spring_values(self) -> dict[str, float]:
        return dict(self.springs)

    def point(self, mu: float, omega: float, springs: Mapping[str, float] | None = None) -> OperatingPoint:
        """An :class:`OperatingPoint` with unknown spring names refused (nearest name given)."""
        values = self.spring_values
        for name, v in (springs or {}).items():
            if name not in values:
                raise ParameterError(f"unknown stiffness '{name}'{nearest(name, values)}; valid: {sorted(values)}")
            values[name] = v
        return OperatingPoint(mu, omega, tuple(values.items()))

    def _sum(self, terms, mu_signed: float, omega: float, springs: Mapping[str, float]) -> np.ndarray:
        out = None
        for t in terms:
            w = t.weight(mu_signed, omega, springs)
            if w == 0.0:
                continue
            out = w * t.matrix if out is None else out + w * t.matrix
        if out is None:
            dtype = np.result_type(*[t.matrix for t in terms]) if terms else float
            out = np.zeros((self.n, self.n), dtype=dtype)
        return out

    def matrices(self, point: OperatingPoint) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, K) at *point*."""
        springs = dict(point.springs)
        mu_s = point.direction * point.mu
        return tuple(self._sum(getattr(self, name), mu_s, point.omega, springs) for name in ("M", "C", "K"))

    def at(self, point: OperatingPoint) -> SecondOrderSystem:
        """The :class:`SecondOrderSystem` at *point*."""
        M, C, K = self.matrices(point)
        return SecondOrderSystem(M, C, K, self.labels)

    def project(self, V: np.ndarray, W: np.ndarray | None = None, labels=None) -> "ParametricSystem":
        """Galerkin (``W = V``) or Petrov-Galerkin projection of every term: ``W^H X V``."""
        W = V if W is None else W
        WH = W.conj().T
        labels = tuple(labels) if labels is not None else tuple(f"mode {i}" for i in range(V.shape[1]))

        def proj(terms):
            return tuple(Term(WH @ t.matrix @ V, t.mu_power, t.omega_power, t.spring) for t in terms)

        return ParametricSystem(labels, proj(self.M), proj(self.C), proj(self.K), self.springs)

    def transform(self, Q: np.ndarray, real: bool = False) -> "ParametricSystem":
        """``Q^H X Q`` for a unitary *Q*; with *real*, drop the (rounding-level) imaginary part."""
        QH = Q.conj().T

        def tr(terms):
            out = []
            for t in terms:
                m = QH @ t.matrix @ Q
                if real:
                    scale = max(float(np.abs(m).max()), 1e-300)
                    if float(np.abs(m.imag).max()) > 1e-9 * scale:
                        raise ParameterError("transform: the term is not real in the new basis")
                    m = np.ascontiguousarray(m.real)
                out.append(Term(m, t.mu_power, t.omega_power, t.spring))
            return tuple(out)

        return ParametricSystem(self.labels, tr(self.M), tr(self.C), tr(self.K), self.springs)


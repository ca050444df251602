"""Affine parametric operators: a matrix as sum_i theta_i(p) A_i in named parameters p.

Every parameter dependence of a brake model is written this way (as pyMOR's ``LincombOperator``
with parameter functionals): the stationary stiffness ``K0 + sum_j k_j K_j`` with one term per
interface spring, the Eq. 24 matrices with their friction terms (coefficient ``mu *
direction(Omega)``), speed terms (``Omega``, ``Omega**2``) and damping terms (``disc_damping_ratio``,
``stationary_damping_ratio``), and an imported finite-element brake's terms with coefficients such as
``Omega_ref / Omega - 1``. A new parameter value is a weighted sum of stored matrices, never a
re-assembly; projection (``W^H A_i V``), a change of basis and freezing into the FMU act term by
term.

* :class:`Parameter`: a named parameter with its nominal value, unit, allowed range and meaning;
* :class:`AffineOperator`: the terms (matrix, coefficient :class:`~squeal.expression.Expression`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sps

from .errors import ParameterError, nearest
from .expression import Expression, as_expression

__all__ = ["AffineOperator", "Parameter", "find_parameter", "parameter_table"]


@dataclass(frozen=True)
class Parameter:
    """A named model parameter.

    Parameters
    ----------
    name : str
        An identifier (``mu``, ``Omega``, ``brake_fluid``, ``disc_damping_ratio``, ...).
    value : float
        The nominal value, in *unit*.
    unit : str
        SI unit (``"N/m"``, ``"N m/rad"``, ``"Pa"``, ``"rad/s"``, ``"1"``).
    description : str
        What it is.
    lower, upper : float
        The allowed range (inclusive); a value outside it is refused by :meth:`check`.
    """

    name: str
    value: float
    unit: str = "1"
    description: str = ""
    lower: float = -math.inf
    upper: float = math.inf

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ParameterError(f"parameter name {self.name!r} is not an identifier ([A-Za-z_][A-Za-z0-9_]*)")
        lo, hi = float(self.lower), float(self.upper)
        if math.isnan(lo) or math.isnan(hi) or lo > hi:
            raise ParameterError(f"parameter '{self.name}': the range [{self.lower}, {self.upper}] is empty")
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)
        object.__setattr__(self, "value", self.check(self.value))

    def check(self, value, where: str = "") -> float:
        """*value* as a float, refused when not finite or outside [lower, upper]."""
        at = f"{where}: " if where else ""
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"{at}{self.name} must be a number but found {value!r}") from None
        if not math.isfinite(v):
            raise ParameterError(f"{at}{self.name} must be finite but found {v}")
        if not self.lower <= v <= self.upper:
            rng = (f">= {self.lower:g}" if math.isinf(self.upper) else
                   f"<= {self.upper:g}" if math.isinf(self.lower) else f"in [{self.lower:g}, {self.upper:g}]")
            raise ParameterError(f"{at}{self.name} must be {rng} {self.unit} but found {v:g}")
        return v


def find_parameter(parameters: Iterable[Parameter], name: str, where: str = "", valid: str = "valid") -> Parameter:
    """The parameter *name* among *parameters*; refused with the nearest name (prefixed by *where*)."""
    parameters = tuple(parameters)
    for p in parameters:
        if p.name == name:
            return p
    names = [p.name for p in parameters]
    at = f"{where}: " if where else ""
    raise ParameterError(f"{at}unknown parameter '{name}'{nearest(name, names)}; {valid}: {names}")


def parameter_table(parameters: Iterable[Parameter]) -> dict[str, Parameter]:
    """{name: Parameter}, duplicate names refused."""
    out: dict[str, Parameter] = {}
    for p in parameters:
        if not isinstance(p, Parameter):
            raise ParameterError(f"expected a Parameter, not {type(p).__name__}")
        if p.name in out:
            raise ParameterError(f"parameter '{p.name}' is declared twice")
        out[p.name] = p
    return out


def _shape(A) -> tuple[int, ...]:
    return tuple(A.shape) if hasattr(A, "shape") else np.shape(A)


@dataclass(frozen=True)
class AffineOperator:
    """``A(p) = sum_i theta_i(p) A_i``: matrices (dense or sparse, one shape) with coefficient expressions.

    Parameters
    ----------
    matrices : sequence of ndarray or sparse matrix
        A_i, all of one shape.
    coefficients : sequence of Expression, str or number
        theta_i (default 1 for every term).
    """

    matrices: tuple
    coefficients: tuple = ()

    def __post_init__(self):
        mats = tuple(self.matrices)
        coefs = tuple(as_expression(c) for c in self.coefficients) if self.coefficients else tuple(
            Expression.constant(1.0) for _ in mats)
        if len(coefs) != len(mats):
            raise ParameterError(f"affine operator: {len(mats)} matrices but {len(coefs)} coefficients")
        shapes = {_shape(A) for A in mats}
        if len(shapes) > 1:
            raise ParameterError(f"affine operator: terms of different shapes {sorted(shapes)}")
        if shapes and len(next(iter(shapes))) != 2:
            raise ParameterError(f"affine operator: terms must be matrices, found shape {next(iter(shapes))}")
        object.__setattr__(self, "matrices", mats)
        object.__setattr__(self, "coefficients", coefs)

    # ------------------------------------------------------------------ structure
    @classmethod
    def single(cls, A, coefficient=1.0) -> "AffineOperator":
        """One term."""
        return cls((A,), (coefficient,))

    def __len__(self) -> int:
        return len(self.matrices)

    def __iter__(self):
        """(coefficient, matrix) of every term, in order."""
        return iter(zip(self.coefficients, self.matrices))

    @property
    def shape(self) -> tuple[int, int] | None:
        return _shape(self.matrices[0]) if self.matrices else None

    @property
    def parameters(self) -> frozenset[str]:
        """The parameter names the coefficients depend on."""
        out: frozenset[str] = frozenset()
        for c in self.coefficients:
            out |= c.parameters
        return out

    def check_shape(self, n: int, what: str) -> None:
        for i, A in enumerate(self.matrices):
            if _shape(A) != (n, n):
                raise ParameterError(f"{what} term {i} ({self.coefficients[i]}): expected ({n}, {n}) but found {_shape(A)}")

    def check_parameters(self, declared: Iterable[str], what: str) -> None:
        """Refuse a coefficient naming a parameter outside *declared* (nearest name given)."""
        declared = set(declared)
        for c in self.coefficients:
            for name in sorted(c.parameters - declared):
                raise ParameterError(f"{what}: coefficient '{c}' names undeclared parameter '{name}'"
                                     f"{nearest(name, declared)}; declared: {sorted(declared)}")

    def __add__(self, other: "AffineOperator") -> "AffineOperator":
        """The terms of both (concatenated, in order)."""
        if not isinstance(other, AffineOperator):
            return NotImplemented
        return AffineOperator(self.matrices + other.matrices, self.coefficients + other.coefficients)

    def scaled(self, coefficient) -> "AffineOperator":
        """Every coefficient multiplied by *coefficient* (an expression or number)."""
        c = as_expression(coefficient)
        return AffineOperator(self.matrices, tuple(t * c for t in self.coefficients))

    def map(self, f: Callable) -> "AffineOperator":
        """``f(A_i)`` for every term, coefficients kept (``f`` linear, e.g. ``lambda A: L @ A @ T``)."""
        return AffineOperator(tuple(f(A) for A in self.matrices), self.coefficients)

    def select(self, keep: Callable[[Expression], bool]) -> "AffineOperator":
        """The terms whose coefficient satisfies *keep*."""
        idx = [i for i, c in enumerate(self.coefficients) if keep(c)]
        return AffineOperator(tuple(self.matrices[i] for i in idx), tuple(self.coefficients[i] for i in idx))

    def component(self, coefficient) -> object:
        """The sum of the matrices whose coefficient is exactly *coefficient* (e.g. a spring's unit-stiffness term)."""
        c = as_expression(coefficient)
        found = [A for t, A in self if t == c]
        if not found:
            names = [str(t) for t in self.coefficients]
            raise ParameterError(f"no term with coefficient '{c}'{nearest(str(c), names)}; terms: {names}")
        out = found[0]
        for A in found[1:]:
            out = out + A
        return out

    def substitute(self, values: Mapping[str, complex]) -> "AffineOperator":
        """The operator with the parameters in *values* fixed (coefficients folded, terms kept)."""
        return AffineOperator(self.matrices, tuple(c.substitute(values) for c in self.coefficients))

    # ------------------------------------------------------------------ evaluation
    def weights(self, values: Mapping[str, complex]) -> list:
        """theta_i(values) of every term."""
        return [c(values) for c in self.coefficients]

    def evaluate(self, values: Mapping[str, complex], n: int | None = None, weights=None):
        """``sum_i theta_i(values) A_i`` (terms with weight 0 skipped; zeros of shape (n, n) when none is left).

        Dense terms give an ndarray, sparse terms a sparse matrix. The order of the sum is the
        order of the terms, so the same values always give the same bits.
        """
        out = None
        if weights is None:
            weights = self.weights(values)
        for w, A in zip(weights, self.matrices):
            if w == 0.0:
                continue
            out = w * A if out is None else out + w * A
        if out is None:
            shape = self.shape or (n, n)
            if shape[0] is None:
                raise ParameterError("affine operator without terms: give n")
            if self.matrices and sps.issparse(self.matrices[0]):
                return sps.csr_matrix(shape)
            dtype = np.result_type(*[np.asarray(A).dtype for A in self.matrices]) if self.matrices else float
            out = np.zeros(shape, dtype=dtype)
        return out

    # ------------------------------------------------------------------ bases
    def project(self, V: np.ndarray, W: np.ndarray | None = None) -> "AffineOperator":
        """Galerkin (``W = V``) or Petrov-Galerkin projection ``W^H A_i V`` of every term (dense result)."""
        WH = (V if W is None else W).conj().T
        return self.map(lambda A: np.asarray(WH @ A @ V))

    def transform(self, Q: np.ndarray, real: bool = False, what: str = "term") -> "AffineOperator":
        """``Q^H A_i Q`` for a unitary *Q*; with *real*, drop the rounding-level imaginary part (refused when not)."""
        QH = Q.conj().T

        def tr(A):
            m = QH @ A @ Q
            if real:
                scale = max(float(np.abs(m).max()), 1e-300) if m.size else 1e-300
                if m.size and float(np.abs(m.imag).max()) > 1e-9 * scale:
                    raise ParameterError(f"transform: the {what} is not real in the new basis")
                m = np.ascontiguousarray(m.real)
            return m

        return self.map(tr)

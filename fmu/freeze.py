"""Freezing a parametric brake model for the FMU: the arrays of ``terms.npz``.

The FMU (:func:`fmu.build.build_fmu`) stores every term of the affine operators M, C and K of a
:class:`~squeal.core.parametric.ParametricSystem` as its own matrix, with its coefficient as text
(:class:`~squeal.expression.Expression`), so that every parameter - mu, Omega, each stiffness,
the damping ratios - can change at run time: the slave (:mod:`fmu.slave_core`) parses the texts
with a copy of :mod:`squeal.expression` shipped in the FMU and forms ``sum_i theta_i(p) A_i`` in
the order and arithmetic of :meth:`squeal.affine.AffineOperator.evaluate`.
"""

from __future__ import annotations

import numpy as np

from squeal.core.parametric import ParametricSystem
from squeal.errors import ParameterError
from squeal.expression import Expression, ExpressionError

__all__ = ["freeze"]


def _probes(system: ParametricSystem) -> list[dict]:
    """Two generic parameter points (not special values such as 0 or 1) at which texts are compared."""
    nominal = system.nominal_values
    return [{**{k: 1.37 * v + 0.29 for k, v in nominal.items()}, "mu": 0.31, "Omega": 7.3},
            {**{k: 0.61 * v + 1.13 for k, v in nominal.items()}, "mu": 0.83, "Omega": -2.9}]


def _value(c: Expression, values):
    try:
        return c(values)
    except (ExpressionError, ArithmeticError, ValueError):
        return "error"


def _same(a, b) -> bool:
    return a == b or (a != a and b != b)  # equal, or both NaN


def _check_text(c: Expression, probes, where: str) -> None:
    """The FMU reads *c* back from its text: refuse a text that does not evaluate as *c* does."""
    back = Expression(c.text)
    if back.parameters != c.parameters or not all(_same(_value(c, v), _value(back, v)) for v in probes):
        raise ParameterError(f"{where}: the coefficient's text '{c.text}' does not read back as the coefficient "
                             "itself (the FMU would evaluate another expression)")


def freeze(system: ParametricSystem) -> dict[str, np.ndarray]:
    """The arrays of ``terms.npz``: ``M0, M1, ...`` with ``M_count`` and ``M_coefficient`` (texts) per matrix.

    Each coefficient text is read back and compared with the coefficient at two generic points
    (the FMU knows the coefficients by their texts only); a text that evaluates otherwise is refused.
    """
    if not isinstance(system, ParametricSystem):
        raise ParameterError(f"freeze: expected a ParametricSystem, not {type(system).__name__}")
    out: dict[str, np.ndarray] = {}
    probes = _probes(system)
    for name in ("M", "C", "K"):
        op = getattr(system, name)
        for i, (c, A) in enumerate(op):
            _check_text(c, probes, f"{name} term {i}")
            m = A.toarray() if hasattr(A, "toarray") else np.asarray(A)
            if not np.all(np.isfinite(m)):
                raise ParameterError(f"{name} term {i} ({c}) has non-finite entries")
            out[f"{name}{i}"] = np.ascontiguousarray(m)
        out[f"{name}_count"] = np.array(len(op))
        out[f"{name}_coefficient"] = np.array([c.text for c in op.coefficients], dtype=str)
    return out

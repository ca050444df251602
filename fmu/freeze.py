"""Freezing a parametric brake model for the FMU: the arrays of ``terms.npz``.

The FMU (:func:`fmu.build.build_fmu`) stores every term of the affine operators M, C and K of a
:class:`~squeal.core.parametric.ParametricSystem` as its own matrix, with its coefficient as text
(:class:`~squeal.expression.Expression`), so that every parameter - mu, Omega, each stiffness,
the damping ratios - can change at run time: the slave (:mod:`fmu.slave_core`) parses the texts
with a copy of :mod:`squeal.expression` shipped in the FMU and forms ``sum_i theta_i(p) A_i`` in
the order and arithmetic of :meth:`squeal.affine.AffineOperator.evaluate`.

A :class:`~squeal.core.parametric_reduction.ParametricReduction` is frozen by
:func:`freeze_reduction` into the arrays of ``reduction.npz``: its padded per-mode term stacks
with the coefficient texts, the anchors, starts and snapshots, the varied parameters' ranges,
the other parameters' values and the region; the slave evaluates them with the shipped
:mod:`squeal.mode_solve`.
"""

from __future__ import annotations

import numpy as np

from squeal.core.parametric import ParametricSystem
from squeal.core.mode_basis import ParametricReduction
from squeal.errors import ParameterError
from squeal.expression import Expression, ExpressionError

__all__ = ["freeze", "freeze_reduction"]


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


def freeze_reduction(reduction: ParametricReduction) -> dict[str, np.ndarray]:
    """The arrays of ``reduction.npz`` (see :class:`fmu.slave_core.ReducedBrakeModel`).

    ``M``, ``C``, ``K`` (n_terms, n_modes, m, m), ``pad``, ``anchors``, ``starts``, ``full``,
    ``block``: the padded per-mode arrays of the reduction's evaluation (:mod:`squeal.mode_solve`); ``<X>_coefficient``:
    the terms' coefficient texts (checked to read back as the coefficients, as :func:`freeze` does);
    ``names``, ``lower``, ``upper``: the varied parameters and their ranges; ``snapshots``
    (n_snapshots, n_varied): the snapshot points' values; ``base_names``, ``base_values``: every
    other parameter (``mu`` and ``Omega`` included when not varied); ``region``: sigma_lo,
    sigma_hi (1/s), omega_lo, omega_hi (rad/s).
    """
    if not isinstance(reduction, ParametricReduction):
        raise ParameterError(f"freeze_reduction: expected a ParametricReduction, not {type(reduction).__name__}")
    if not reduction.modes:
        raise ParameterError("freeze_reduction: the reduction tracks no mode")
    system, pack = reduction.system, reduction._pack
    probes = _probes(system)
    out: dict[str, np.ndarray] = {}
    for name in ("M", "C", "K"):
        op = getattr(system, name)
        for i, c in enumerate(op.coefficients):
            _check_text(c, probes, f"{name} term {i}")
        out[name] = np.ascontiguousarray(pack[name])
        out[f"{name}_coefficient"] = np.array([c.text for c in op.coefficients], dtype=str)
    for key in ("pad", "anchors", "starts", "full", "block"):
        out[key] = np.ascontiguousarray(pack[key])
    for key in ("M", "C", "K", "starts"):
        if not np.all(np.isfinite(out[key])):
            raise ParameterError(f"freeze_reduction: the reduction's {key} has non-finite entries")
    names = [r[0] for r in reduction.ranges]
    out["names"] = np.array(names, dtype=str)
    out["lower"] = np.array([r[1] for r in reduction.ranges], dtype=float)
    out["upper"] = np.array([r[2] for r in reduction.ranges], dtype=float)
    out["snapshots"] = np.array([[s[k] for k in names] for s in reduction.snapshots], dtype=float).reshape(-1, len(names))
    base = {k: v for k, v in reduction.base.parameter_values().items() if k not in names}
    out["base_names"] = np.array(list(base), dtype=str)
    out["base_values"] = np.array([float(v) for v in base.values()], dtype=float)
    r = reduction.region
    out["region"] = np.array([r.sigma_lo, r.sigma_hi, r.omega_lo, r.omega_hi], dtype=float)
    return out

"""Small validators shared by the model dataclasses (messages name the parameter)."""

from __future__ import annotations

import math

import numpy as np

from .errors import ParameterError

__all__ = ["finite", "positive", "nonnegative", "in_open_interval", "square", "STIFFNESS_RATIO_LIMIT", "ENTRY_RATIO_LIMIT",
           "stiffness_scale"]

#: Limit of a support or spring stiffness relative to the stiffness scale of what it holds. At
#: k / scale = 1/sqrt(eps) ~ 6.7e7 the support is rigid to sqrt(eps) ~ 1.5e-8 (the compliance left)
#: while the rounding of the assembled problem grows as eps k / scale ~ 1.5e-8: the optimum of a
#: penalty stiffness. A stiffer value adds rounding error and nothing else (measured: an elastic
#: inner edge at 100 x this limit puts the plate's l = 1 modes at 2.6e11 Hz; a spring of 1e300 N/m
#: leaves "0 modes in band"): use a clamped edge or a rigid connection instead.
STIFFNESS_RATIO_LIMIT = 1.0 / math.sqrt(float(np.finfo(float).eps))

#: Limit of an entry of an imported mass or stiffness matrix relative to the median of its positive
#: diagonal. Beyond 1/eps ~ 4.5e15 a typical DOF's own stiffness (or mass) is below the rounding
#: error eps * |A| of every factorisation and eigen solve of the matrix: no digit of its modes is
#: meaningful. (Penalty constraints of FE codes reach 1e6 x the structure, material contrasts 1e5.)
ENTRY_RATIO_LIMIT = 1.0 / float(np.finfo(float).eps)


def stiffness_scale(A) -> float:
    """The median of the positive diagonal entries of the sparse or dense square *A*; 0 if none.

    The scale of a typical DOF, robust to a few stiff (penalty) or soft DOFs.
    """
    d = np.asarray(A.diagonal(), dtype=float)
    d = d[np.isfinite(d) & (d > 0)]
    return float(np.median(d)) if d.size else 0.0


def finite(name: str, value: float) -> float:
    """Return *value* as float, refusing NaN, infinities and non-numbers."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number but found {value!r}") from None
    if not math.isfinite(v):
        raise ParameterError(f"{name} must be finite but found {v}")
    return v


def positive(name: str, value: float) -> float:
    """A finite number > 0."""
    v = finite(name, value)
    if v <= 0.0:
        raise ParameterError(f"{name} must be > 0 but found {v}")
    return v


def nonnegative(name: str, value: float, *, allow_inf: bool = False) -> float:
    """A number >= 0; ``inf`` is allowed where *allow_inf* (a rigid support)."""
    if allow_inf:
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"{name} must be a number but found {value!r}") from None
        if math.isnan(v) or v == -math.inf:
            raise ParameterError(f"{name} must be >= 0 (inf for rigid) but found {v}")
    else:
        v = finite(name, value)
    if v < 0.0:
        raise ParameterError(f"{name} must be >= 0 but found {v}")
    return v


def in_open_interval(name: str, value: float, low: float, high: float) -> float:
    """A finite number in (low, high)."""
    v = finite(name, value)
    if not low < v < high:
        raise ParameterError(f"{name} must lie in ({low}, {high}) but found {v}")
    return v


def square(name: str, a, n: int | None = None):
    """Check that *a* is a square 2-D array (dense or sparse) of finite entries."""
    shape = getattr(a, "shape", None)
    if shape is None or len(shape) != 2 or shape[0] != shape[1] or (n is not None and shape[0] != n):
        want = f"({n}, {n})" if n is not None else "(n, n)"
        raise ParameterError(f"{name}: expected {want} but found {shape}")
    data = a.data if hasattr(a, "tocsr") else np.asarray(a)
    if not np.all(np.isfinite(data)):
        raise ParameterError(f"{name} has non-finite entries")
    return a

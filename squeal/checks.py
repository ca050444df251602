"""Small validators shared by the model dataclasses (messages name the parameter)."""

from __future__ import annotations

import math

import numpy as np

from .errors import ParameterError

__all__ = ["finite", "positive", "nonnegative", "in_open_interval", "square"]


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

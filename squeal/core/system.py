"""The one second-order system type shared by the eigen solver (:mod:`squeal`) and :mod:`transient`.

``M x'' + C x' + K x = 0`` with labelled DOFs; matrices may be complex and non-symmetric (the
assembled moving-load system of Eq. 24 is both). :meth:`SecondOrderSystem.to_first_order`
gives the pencil of Appendix A, which the eigen solve and the time integration both use.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sps

from ..checks import square
from ..errors import ParameterError

__all__ = ["SecondOrderSystem", "FirstOrderSystem"]


def _dense(a) -> np.ndarray:
    return a.toarray() if sps.issparse(a) else np.asarray(a)


@dataclass(frozen=True)
class FirstOrderSystem:
    """``(A + lambda B) z = 0``, i.e. ``B z' = -A z`` with ``z = [x, x']`` (Appendix A, Eq. A2).

    A = [[0, -I], [K, C]], B = [[I, 0], [0, M]].
    """

    A: np.ndarray
    B: np.ndarray
    labels: tuple[str, ...]

    def __post_init__(self):
        n = len(self.labels)
        square("A", self.A, n)
        square("B", self.B, n)

    def state_matrix(self) -> np.ndarray:
        """``-B^{-1} A``: the matrix of ``z' = S z`` (1/s), via a solve, not an inverse."""
        return -np.linalg.solve(_dense(self.B), _dense(self.A))


@dataclass(frozen=True)
class SecondOrderSystem:
    """``M x'' + C x' + K x = 0`` on DOFs named by *labels*.

    Parameters
    ----------
    M, C, K : array_like, shape (n, n)
        Mass (kg), damping (N s/m) and stiffness (N/m) matrices in consistent SI units; dense
        or scipy.sparse; real or complex.
    labels : tuple of str
        One name per DOF, e.g. ``"pad_in:12:theta"`` or ``"disc:(0,3)"``.
    """

    M: object
    C: object
    K: object
    labels: tuple[str, ...]

    def __post_init__(self):
        object.__setattr__(self, "labels", tuple(self.labels))
        n = len(self.labels)
        for name in ("M", "C", "K"):
            square(name, getattr(self, name), n)
        if len(set(self.labels)) != n:
            raise ParameterError("labels must be unique")

    @property
    def n(self) -> int:
        """Number of DOFs."""
        return len(self.labels)

    def to_first_order(self) -> FirstOrderSystem:
        """The first-order pencil of Appendix A (dense)."""
        n = self.n
        M, C, K = (_dense(x) for x in (self.M, self.C, self.K))
        dtype = np.result_type(M, C, K, float)
        eye = np.eye(n, dtype=dtype)
        zero = np.zeros((n, n), dtype=dtype)
        A = np.block([[zero, -eye], [K.astype(dtype), C.astype(dtype)]])
        B = np.block([[eye, zero], [zero, M.astype(dtype)]])
        labels = self.labels + tuple(f"d/dt {s}" for s in self.labels)
        return FirstOrderSystem(A, B, labels)

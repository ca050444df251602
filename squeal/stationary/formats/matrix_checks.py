"""Checks of a matrix read from a file, and the labels that name its rows in their messages.

:class:`RowLabels` names a row by its DOF (``row 17 (node 5, 'y')``); :func:`check_finite`
refuses non-finite entries, :func:`symmetrized` a matrix that is not symmetric within a
tolerance, :func:`check_entries` an entry beyond :data:`~squeal.checks.ENTRY_RATIO_LIMIT`
(1/eps) x the median diagonal. Each message names the file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.sparse as sps

from ...checks import ENTRY_RATIO_LIMIT, stiffness_scale
from ...errors import ParameterError

__all__ = ["RowLabels", "check_finite", "symmetrized", "check_entries"]


class RowLabels:
    """Names matrix rows in messages: ``row 17 (node 5, 'y')`` or ``row 17 (node 5, DOF 2)``."""

    def __init__(self, text=None):
        self.text = text

    def __call__(self, i: int, what: str = "row") -> str:
        i = int(i)
        if self.text is not None and 0 <= i < len(self.text):
            return f"{what} {i} ({self.text[i]})"
        return f"{what} {i}"

    def col(self, j: int) -> str:
        return self(j, "column")


def check_finite(path: Path, A: sps.coo_matrix, label: RowLabels) -> None:
    """Refuse a non-finite entry of *A*, named by row and column; *path* names the file."""
    bad = ~np.isfinite(A.data)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ParameterError(f"{path.name}: non-finite entry {A.data[k]} at {label(A.row[k])}, {label.col(A.col[k])}")


def symmetrized(path: Path, A: sps.csr_matrix, tol: float, label: RowLabels) -> sps.csr_matrix:
    """Refuse a matrix that is not symmetric within *tol*; return (A + A^T)/2.

    The tolerance is relative: max |A - A^T| <= tol * max |A|.
    """
    if A.nnz == 0:
        return A
    scale = float(abs(A).max())
    D = (A - A.T).tocoo()
    if D.nnz:
        a = np.abs(D.data)
        k = int(np.argmax(a))
        if a[k] > tol * scale:
            i, j = int(D.row[k]), int(D.col[k])
            raise ParameterError(
                f"{path.name}: not symmetric: A[{i},{j}] = {A[i, j]:.10g} but A[{j},{i}] = {A[j, i]:.10g} at {label(i)}, {label.col(j)}; "
                f"max |A - A^T| = {a[k]:.3g} > {tol:g} * max |A| = {tol * scale:.3g}"
            )
        A = ((A + A.T) * 0.5).tocsr()
    return A


def check_entries(path: Path, A: sps.csr_matrix, label: RowLabels, what: str) -> None:
    """Refuse an entry beyond :data:`~squeal.checks.ENTRY_RATIO_LIMIT` (1/eps) x the median positive diagonal."""
    scale = stiffness_scale(A)
    if scale == 0.0 or A.nnz == 0:
        return
    coo = A.tocoo()
    a = np.abs(coo.data)
    k = int(np.argmax(a))
    if a[k] > ENTRY_RATIO_LIMIT * scale:
        raise ParameterError(
            f"{path.name}: {what} entry {coo.data[k]:.3g} at {label(coo.row[k])}, {label.col(coo.col[k])} is {a[k] / scale:.3g} x the "
            f"median diagonal entry {scale:.3g}; beyond 1/eps = {ENTRY_RATIO_LIMIT:.2g} a typical DOF is lost in the rounding of every "
            "solve and no mode is meaningful (a unit or export error?)")

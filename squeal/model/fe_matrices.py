"""The matrix files of an imported finite-element brake, read onto one DOF numbering, and their patterns.

:func:`read_matrices` reads the terms' files (MATLAB ``.mat``, Matrix Market, Abaqus
``*MATRIX OUTPUT``) as sparse CSR matrices of one size, with the DOF labels and the DOF table
(:class:`DofTable`) from ``dofs.csv`` or from the node and DOF labels of 5-column Abaqus files;
:func:`matrix_pattern` tells a symmetric, skew-symmetric or general matrix apart. Used by
:mod:`squeal.model.fe_brake`; refusals name the term and the file.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sps

from ..errors import ConfigError, ParameterError
from ..stationary.formats.abaqus import abaqus_dof_map, abaqus_matrix, read_abaqus_matrix
from ..stationary.formats.matlab import read_mat_matrix
from ..stationary.formats.matrix_checks import RowLabels, check_finite
from ..stationary.formats.matrix_market import read_matrix_market
from ..stationary.formats.tables import read_dof_table

__all__ = ["MatrixFile", "DofTable", "read_matrices", "matrix_pattern", "pattern_text", "deviations", "FORMATS", "PATTERNS",
           "SYMMETRY_TOLERANCE"]

#: File formats of a term: MATLAB, Matrix Market, Abaqus matrix output.
FORMATS = ("mat", "matrix_market", "abaqus")
#: Patterns of a matrix (:func:`matrix_pattern`).
PATTERNS = ("symmetric", "skew-symmetric", "general")
#: Default relative tolerance of the pattern checks (as ``[stationary] symmetry_tolerance``).
SYMMETRY_TOLERANCE = 1e-8


@dataclass(frozen=True)
class MatrixFile:
    """One term's file and how to read it.

    Attributes
    ----------
    path : Path
    format : str
        One of :data:`FORMATS`.
    name : str
        Names the term in messages (e.g. ``"[[fe_brake.terms]] #3 (K, 'BWLL00.mat')"``).
    variable : str or None
        The ``.mat`` variable (None: the only matrix of the file).
    full : bool
        Abaqus only: the file holds the whole matrix (non-symmetric or skew-symmetric), nothing is mirrored.
    """

    path: Path
    format: str
    name: str
    variable: str | None = None
    full: bool = False


@dataclass(frozen=True, eq=False)
class DofTable:
    """Node and direction of each matrix row (for mode-shape output).

    Attributes
    ----------
    node : ndarray of int
        Node id of each DOF (-1 for a generalised coordinate).
    direction : tuple of str
        ``x``, ``y``, ``z`` (or ``r``, ``theta``, ``z``; ``q`` for a generalised coordinate).
    component : tuple of str or None
        Each DOF's component, when the table names them.
    """

    node: np.ndarray
    direction: tuple[str, ...]
    component: tuple[str, ...] | None = None


def deviations(A) -> tuple[float, float]:
    """(max |A - A^T|, max |A + A^T|) / max |A| of *A* (zeros for a zero matrix)."""
    A = sps.csr_matrix(A)
    if A.nnz == 0:
        return 0.0, 0.0
    scale = float(abs(A).max()) or 1.0
    out = []
    for sign in (-1.0, 1.0):
        R = (A + sign * A.T).tocoo()
        out.append(float(np.abs(R.data).max()) / scale if R.nnz else 0.0)
    return out[0], out[1]


def matrix_pattern(A, tol: float = SYMMETRY_TOLERANCE) -> str:
    """``"symmetric"``, ``"skew-symmetric"`` or ``"general"``: max |A -+ A^T| <= tol * max |A| (a zero matrix is symmetric)."""
    sym, skew = deviations(A)
    return "symmetric" if sym <= tol else "skew-symmetric" if skew <= tol else "general"


def pattern_text(A, tol: float) -> str:
    """max |A - A^T| and max |A + A^T| relative to max |A|, and the tolerance, for a message."""
    sym, skew = deviations(A)
    return f"max |A - A^T| / max |A| = {sym:.3g}, max |A + A^T| / max |A| = {skew:.3g}, tolerance {tol:g}"


def _named(at: str, f: MatrixFile, call, *args, **kw):
    """``call(*args, **kw)``, a refusal prefixed with *at* and the term's name."""
    try:
        return call(*args, **kw)
    except ParameterError as exc:
        hint = (" (for an Abaqus *MATRIX OUTPUT file set format = 'abaqus')"
                if f.format == "matrix_market" and "not a Matrix Market file" in str(exc) else "")
        raise ParameterError(f"{at}{f.name}: {exc}{hint}") from None


def read_matrices(files: Sequence[MatrixFile], dofs: Path | None = None, where: str = ""):
    """Read every file as an n x n CSR matrix (float64, values unchanged) on one DOF numbering.

    The DOF count n is the length of the DOF table *dofs* (``dofs.csv``) when given; else that of
    the DOF map of 5-column Abaqus files (``FORMAT=MATRIX INPUT``: sorted by node, then DOF; every
    file must then be such a file, and *dofs* is not given); else the size of the first ``.mat``
    or Matrix Market file; else the largest equation number of the 3-column Abaqus files.

    Parameters
    ----------
    files : sequence of MatrixFile
    dofs : Path, optional
        The DOF table ``index,node,direction[,component]``.
    where : str
        Prefix of messages (e.g. the TOML file).

    Returns
    -------
    matrices : list of scipy.sparse.csr_matrix
        One per file, in order.
    labels : list of str
        One per DOF: ``"node 5, 'z'"`` (DOF table), ``"node 5, DOF 3"`` (Abaqus labels) or ``"dof 17"``.
    table : DofTable or None
    """
    at = f"{where}: " if where else ""
    abq = {k: _named(at, f, read_abaqus_matrix, f.path) for k, f in enumerate(files) if f.format == "abaqus"}
    labelled = [k for k, p in abq.items() if p["kind"] == "labels"]
    table, keys, text, n = None, None, None, None
    if labelled:
        others = [k for k in range(len(files)) if k not in labelled]
        if others:
            raise ConfigError(f"{at}{files[others[0]].name}: 5-column Abaqus files (FORMAT=MATRIX INPUT: "
                              f"{', '.join(files[k].name for k in labelled)}) define the DOF order by their node and DOF "
                              "labels; every other term must then be such a file too")
        if dofs is not None:
            raise ConfigError(f"{at}dofs: not used with 5-column Abaqus files (FORMAT=MATRIX INPUT), whose node and DOF "
                              "labels define the DOF map")
        try:
            node, dof, direction, keys = abaqus_dof_map([(files[k].path, abq[k]) for k in labelled], "xyz")
        except ParameterError as exc:
            raise ParameterError(f"{at}{exc}") from None
        table = DofTable(node, tuple(direction))
        text = [f"node {a}, DOF {b}" for a, b in zip(node.tolist(), dof.tolist())]
        n = node.size
    elif dofs is not None:
        try:
            node, direction, comp, _ = read_dof_table(dofs)
        except ParameterError as exc:
            raise ParameterError(f"{at}dofs: {exc}") from None
        table = DofTable(node, tuple(direction), None if comp is None else tuple(comp))
        text = [f"node {a}, '{d}'" if d != "q" else "generalised coordinate" for a, d in zip(node.tolist(), direction)]
        n = node.size
    label = RowLabels(text=text)

    matrices: list = [None] * len(files)
    first = None  # the file that fixed n
    for k, f in enumerate(files):
        if f.format == "abaqus":
            continue
        if f.format == "mat":
            A = _named(at, f, read_mat_matrix, f.path, f.variable)
        else:
            A = _named(at, f, read_matrix_market, f.path, None, label)
        if n is None:
            n, first = A.shape[0], f
        if A.shape != (n, n):
            by = f"{first.name} is {n} x {n}" if first is not None else f"the DOF table lists {n} DOFs"
            raise ParameterError(f"{at}{f.name}: the matrix is {A.shape[0]} x {A.shape[1]} but {by}")
        matrices[k] = A
    if n is None:  # 3-column Abaqus files only
        n = max(int(max(p["row"].max(), p["col"].max())) for p in abq.values())
    for k, p in abq.items():
        f = files[k]
        matrices[k] = _named(at, f, abaqus_matrix, f.path, p, n, label, keys, full=f.full)
    for f, A in zip(files, matrices):
        A.sum_duplicates()
        A.sort_indices()
        _named(at, f, check_finite, f.path, A.tocoo(), label)
    labels = text if text is not None else [f"dof {i}" for i in range(n)]
    return matrices, labels, table

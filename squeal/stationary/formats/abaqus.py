"""Abaqus matrix text files (``*MATRIX OUTPUT``): the reader, the DOF map and the assembly.

The text files written by a matrix-generation step::

    *STEP
    *MATRIX GENERATE, STIFFNESS, MASS
    *MATRIX OUTPUT, STIFFNESS, MASS, FORMAT=MATRIX INPUT
    *END STEP

give ``job_STIF1.mtx`` and ``job_MASS1.mtx``. In ``FORMAT=MATRIX INPUT`` (Abaqus' default,
the syntax of ``*MATRIX INPUT``) each line is ``row node, row DOF, column node, column DOF,
value``; a symmetric matrix is written as its lower or upper triangle (a full square is also
accepted). DOFs 1, 2, 3 are the x, y, z translations in the global system (set
``dof_axes = "cylindrical"`` if the nodes carried a cylindrical ``*TRANSFORM``, so that 1, 2, 3
are already r, theta, z); rotations (4-6), other DOFs and Abaqus' internal nodes (label <= 0,
e.g. Lagrange multipliers of hybrid elements) are refused. The DOF map is built from the
(node, DOF) pairs of the mass and stiffness files, sorted by node then DOF, so ``dofs`` is not
given. ``FORMAT=COORDINATE`` writes ``row, column, value`` with Abaqus' global equation numbers
(1-based) and no node labels: such 3-column files are read too, but then ``dofs`` must map
index = equation number - 1 to node and direction. ``nodes.csv`` and ``contacts.csv`` are as
for Matrix Market (node labels are Abaqus' node labels).

Refusals name the file and the line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.sparse as sps

from ...errors import ParameterError
from ...textfile import read_text
from .matrix_checks import RowLabels

__all__ = ["read_abaqus_matrix", "abaqus_dof_map", "abaqus_matrix", "DOF_AXES"]

#: Direction of Abaqus' DOFs 1, 2, 3 for each ``dof_axes``.
_DIRECTIONS = {"xyz": {1: "x", 2: "y", 3: "z"}, "cylindrical": {1: "r", 2: "theta", 3: "z"}}
#: Values of ``dof_axes``: DOFs 1, 2, 3 are the global x, y, z, or r, theta, z.
DOF_AXES = tuple(_DIRECTIONS)


def read_abaqus_matrix(path) -> dict:
    """Parse an Abaqus matrix text file (``*MATRIX OUTPUT``).

    Returns a dict with ``kind`` (``"labels"`` for the 5-column ``FORMAT=MATRIX INPUT`` lines
    ``row node, row DOF, column node, column DOF, value``; ``"coordinate"`` for 3-column
    ``row, column, value``), integer arrays (``row_node``, ``row_dof``, ``col_node``, ``col_dof``
    or ``row``, ``col``), ``value`` and the 1-based ``line`` of each entry. Blank lines and lines
    starting with ``*`` or ``#`` are skipped.
    """
    path = Path(path)
    lines, numbers = [], []
    for lineno, line in enumerate(read_text(path, path.name, ParameterError).splitlines(), start=1):
        s = line.strip()
        if not s or s.startswith(("*", "#")):
            continue
        lines.append(s)
        numbers.append(lineno)
    if not lines:
        raise ParameterError(f"{path.name}: no matrix entries")
    ncol = len(lines[0].split(","))
    if ncol not in (3, 5):
        raise ParameterError(
            f"{path.name} line {numbers[0]}: expected 5 comma-separated fields (row node, row DOF, column node, column DOF, value: "
            f"FORMAT=MATRIX INPUT) or 3 (row, column, value: FORMAT=COORDINATE) but found {ncol}"
        )
    try:
        data = np.loadtxt(lines, delimiter=",", ndmin=2)
    except ValueError:
        data = None
    if data is None or data.shape[1] != ncol:
        for s, lineno in zip(lines, numbers):
            f = s.split(",")
            if len(f) != ncol:
                raise ParameterError(f"{path.name} line {lineno}: expected {ncol} fields but found {len(f)}")
            try:
                [float(x) for x in f]
            except ValueError:
                raise ParameterError(f"{path.name} line {lineno}: not a number in '{s}'") from None
        raise ParameterError(f"{path.name}: cannot parse the file")
    line = np.array(numbers)
    ints = data[:, :-1]
    bad = np.flatnonzero(~np.all(ints == np.round(ints), axis=1))
    if bad.size:
        raise ParameterError(f"{path.name} line {line[bad[0]]}: node and DOF numbers must be integers: '{lines[bad[0]]}'")
    value = data[:, -1]
    bad = np.flatnonzero(~np.isfinite(value))
    if bad.size:
        raise ParameterError(f"{path.name} line {line[bad[0]]}: non-finite entry {value[bad[0]]}")
    ints = ints.astype(np.int64)
    if ncol == 5:
        return dict(kind="labels", row_node=ints[:, 0], row_dof=ints[:, 1], col_node=ints[:, 2], col_dof=ints[:, 3], value=value, line=line)
    return dict(kind="coordinate", row=ints[:, 0], col=ints[:, 1], value=value, line=line)


def _refuse_repeats(path: Path, i, j, line, n: int, label: RowLabels) -> np.ndarray:
    """Refuse an entry given twice (naming both lines); return the key ``i * n + j`` of every entry."""
    key = i.astype(np.int64) * n + j
    order = np.argsort(key, kind="stable")
    dup = np.flatnonzero(np.diff(key[order]) == 0)
    if dup.size:
        a, b = order[dup[0]], order[dup[0] + 1]
        raise ParameterError(f"{path.name} line {line[b]}: entry at {label(i[b])}, {label.col(j[b])} repeats line {line[a]}")
    return key


def _from_triangle(path: Path, i, j, v, line, n: int, label: RowLabels) -> sps.csr_matrix:
    """Assemble a symmetric matrix given as a lower or upper triangle, or as a full square."""
    key = _refuse_repeats(path, i, j, line, n, label)
    off = i != j
    lower, upper = i > j, i < j
    if lower.any() and upper.any():
        mirror = j.astype(np.int64) * n + i
        has = np.isin(mirror[off], key)
        if not has.all():
            lone = np.flatnonzero(off)[~has]
            # name a lone entry of the triangle that has fewer entries: the odd one out
            minority = lower if lower.sum() < upper.sum() else upper
            pick = lone[minority[lone]] if minority[lone].any() else lone
            k = int(pick[0])
            raise ParameterError(
                f"{path.name} line {line[k]}: entries lie above and below the diagonal but the entry at {label(i[k])}, {label.col(j[k])} "
                "has no mirror: give a lower triangle, an upper triangle or the full square matrix"
            )
        return sps.csr_matrix((v, (i, j)), shape=(n, n))
    ii = np.concatenate([i, j[off]])
    jj = np.concatenate([j, i[off]])
    vv = np.concatenate([v, v[off]])
    return sps.csr_matrix((vv, (ii, jj)), shape=(n, n))


def _abaqus_keys(node: np.ndarray, dof: np.ndarray) -> np.ndarray:
    """One sortable integer per (node, DOF) pair; sorted keys order by node, then DOF."""
    return node.astype(np.int64) * 16 + dof.astype(np.int64)


def abaqus_dof_map(parsed: list[tuple[Path, dict]], axes: str):
    """(node, DOF) pairs of the mass and stiffness files -> DOF map sorted by node, then DOF.

    *parsed* holds (path, :func:`read_abaqus_matrix` result) pairs, *axes* is ``"xyz"`` or
    ``"cylindrical"`` (what DOFs 1, 2, 3 are). Returns the node and Abaqus DOF of each matrix
    row, its direction and the sorted (node, DOF) keys that :func:`abaqus_matrix` looks rows up in.
    """
    keys = []
    for path, p in parsed:
        if p["kind"] != "labels":
            raise ParameterError(f"{path.name}: 3-column (FORMAT=COORDINATE) and 5-column (FORMAT=MATRIX INPUT) files cannot be mixed")
        for nd, dof in ((p["row_node"], p["row_dof"]), (p["col_node"], p["col_dof"])):
            bad = np.flatnonzero(nd <= 0)
            if bad.size:
                raise ParameterError(
                    f"{path.name} line {p['line'][bad[0]]}: node {nd[bad[0]]} is an Abaqus internal node (label <= 0, e.g. a Lagrange multiplier "
                    "of a hybrid element or constraint); these are not supported: use elements and constraints without internal DOFs"
                )
            bad = np.flatnonzero(~np.isin(dof, (1, 2, 3)))
            if bad.size:
                what = "a rotation" if 4 <= dof[bad[0]] <= 6 else "not a displacement"
                raise ParameterError(
                    f"{path.name} line {p['line'][bad[0]]}: DOF {dof[bad[0]]} of node {nd[bad[0]]} is {what}; only the translations 1, 2, 3 are supported"
                )
            keys.append(_abaqus_keys(nd, dof))
    keys = np.unique(np.concatenate(keys))
    node = (keys // 16).astype(int)
    dof = (keys % 16).astype(int)
    direction = [_DIRECTIONS[axes][d] for d in dof.tolist()]
    return node, dof, direction, keys


def abaqus_matrix(path: Path, p: dict, n: int, label: RowLabels, keys: np.ndarray | None,
                  full: bool = False) -> sps.csr_matrix:
    """Assemble the parsed file *p* (:func:`read_abaqus_matrix`) as an n x n matrix.

    5-column entries are placed by the (node, DOF) *keys* of :func:`abaqus_dof_map`, 3-column
    ones by their equation numbers (*keys* None); a triangle is mirrored (see :func:`_from_triangle`).
    With *full*, the file holds the whole matrix (a non-symmetric or skew-symmetric one, as Abaqus
    writes an unsymmetric matrix): the entries are placed as given, none mirrored (repeats refused).
    """
    if p["kind"] == "labels":
        if keys is None:
            raise ParameterError(f"{path.name}: 3-column (FORMAT=COORDINATE) and 5-column (FORMAT=MATRIX INPUT) files cannot be mixed")
        idx = []
        for nd, dof in ((p["row_node"], p["row_dof"]), (p["col_node"], p["col_dof"])):
            k = _abaqus_keys(nd, dof)
            pos = np.clip(np.searchsorted(keys, k), 0, keys.size - 1)
            bad = np.flatnonzero(keys[pos] != k)
            if bad.size:
                raise ParameterError(
                    f"{path.name} line {p['line'][bad[0]]}: node {nd[bad[0]]} DOF {dof[bad[0]]} is not a DOF of the mass and stiffness matrices"
                )
            idx.append(pos)
        i, j = idx
    else:
        if keys is not None:
            raise ParameterError(f"{path.name}: 3-column (FORMAT=COORDINATE) and 5-column (FORMAT=MATRIX INPUT) files cannot be mixed")
        i, j = p["row"] - 1, p["col"] - 1
        bad = np.flatnonzero((i < 0) | (i >= n) | (j < 0) | (j >= n))
        if bad.size:
            raise ParameterError(
                f"{path.name} line {p['line'][bad[0]]}: equation number outside 1..{n} (dofs.csv lists {n} DOFs)"
            )
    if full:
        _refuse_repeats(path, i, j, p["line"], n, label)
        return sps.csr_matrix((p["value"], (i, j)), shape=(n, n))
    return _from_triangle(path, i, j, p["value"], p["line"], n, label)

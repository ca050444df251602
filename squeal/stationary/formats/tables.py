"""The CSV tables of a stationary model: readers of ``nodes.csv``, ``dofs.csv`` and ``contacts.csv``, and a table writer.

Their columns are described in :mod:`squeal.stationary.importing` (and
``docs/stationary-import.md``). Text is UTF-8 (a BOM is accepted); blank lines and lines
starting with ``#`` are skipped; refusals name the file and the line.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from ...errors import ParameterError, nearest
from ...textfile import read_text
from ..model import Contacts, Nodes

__all__ = ["read_node_table", "read_dof_table", "read_contact_table", "csv_text"]


def _read_csv(path: Path) -> tuple[list[str], list[tuple[int, list[str]]]]:
    """Header (lower-case, stripped) and data rows with their 1-based line numbers.

    Blank lines and lines starting with ``#`` are skipped.
    """
    text = read_text(path, path.name, ParameterError)  # UTF-8, with or without a BOM (spreadsheets write one)
    header = None
    rows = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        fields = [f.strip() for f in next(csv.reader([line]))]
        if header is None:
            header = [f.lower() for f in fields]
            continue
        if len(fields) != len(header):
            raise ParameterError(f"{path.name} line {lineno}: expected {len(header)} fields ({','.join(header)}) but found {len(fields)}")
        rows.append((lineno, fields))
    if header is None:
        raise ParameterError(f"{path.name}: the file is empty (expected a header line)")
    return header, rows


def _columns(path: Path, header: list[str], layouts: list[tuple[str, ...]], optional: tuple[str, ...]) -> tuple[str, ...]:
    """Match *header* against the allowed column sets; returns the layout found."""
    for cols in layouts:
        if set(cols) <= set(header):
            extra = [h for h in header if h not in cols and h not in optional]
            if extra:
                allowed = list(cols) + list(optional)
                raise ParameterError(f"{path.name} line 1: unknown column '{extra[0]}'{nearest(extra[0], allowed)}; expected {','.join(cols)}")
            if len(set(header)) != len(header):
                raise ParameterError(f"{path.name} line 1: a column name is repeated in {','.join(header)}")
            return cols
    want = " or ".join(",".join(c) for c in layouts)
    raise ParameterError(f"{path.name} line 1: expected the header {want} but found {','.join(header)}")


def _int(path: Path, lineno: int, column: str, text: str) -> int:
    try:
        v = float(text)
    except ValueError:
        raise ParameterError(f"{path.name} line {lineno}: {column} must be an integer but found '{text}'") from None
    if not math.isfinite(v) or v != int(v):
        raise ParameterError(f"{path.name} line {lineno}: {column} must be an integer but found '{text}'")
    return int(v)


def _float(path: Path, lineno: int, column: str, text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ParameterError(f"{path.name} line {lineno}: {column} must be a number but found '{text}'") from None
    if not math.isfinite(v):
        raise ParameterError(f"{path.name} line {lineno}: {column} must be finite but found '{text}'")
    return v


def read_node_table(path: Path):
    """Read ``nodes.csv``: the :class:`~squeal.stationary.model.Nodes` (m, rad, m), each node's
    ``component`` (None without that column) and the line of each node."""
    header, rows = _read_csv(path)
    cols = _columns(path, header, [("node", "r", "theta", "z"), ("node", "x", "y", "z")], ("component",))
    pos = {h: header.index(h) for h in header}
    ids, a, b, c, comp, lines = [], [], [], [], [], {}
    for lineno, f in rows:
        nd = _int(path, lineno, "node", f[pos["node"]])
        if nd in lines:
            raise ParameterError(f"{path.name} line {lineno}: node {nd} is listed twice (also line {lines[nd]})")
        lines[nd] = lineno
        ids.append(nd)
        a.append(_float(path, lineno, cols[1], f[pos[cols[1]]]))
        b.append(_float(path, lineno, cols[2], f[pos[cols[2]]]))
        c.append(_float(path, lineno, "z", f[pos["z"]]))
        comp.append(f[pos["component"]] if "component" in pos else None)
        if cols[1] == "r" and a[-1] < 0:
            raise ParameterError(f"{path.name} line {lineno}: r must be >= 0 but found {a[-1]}")
    if not ids:
        raise ParameterError(f"{path.name}: no nodes")
    a, b, c = np.array(a), np.array(b), np.array(c)
    if cols[1] == "x":
        r, theta = np.hypot(a, b), np.arctan2(b, a)
    else:
        r, theta = a, b
    nodes = Nodes(np.array(ids, dtype=int), r, theta, c)
    components = dict(zip(ids, comp)) if "component" in pos else None
    return nodes, components, lines


def read_dof_table(path: Path):
    """Read ``dofs.csv``: node and direction of each matrix row, its ``component`` (None without
    that column) and its line."""
    header, rows = _read_csv(path)
    _columns(path, header, [("index", "node", "direction")], ("component",))
    pos = {h: header.index(h) for h in header}
    n = len(rows)
    node = np.full(n, -2, dtype=int)
    direction = [""] * n
    comp = [None] * n if "component" in pos else None
    line_of = np.zeros(n, dtype=int)
    seen = {}
    valid = ("r", "theta", "z", "x", "y", "q")
    for lineno, f in rows:
        i = _int(path, lineno, "index", f[pos["index"]])
        if not 0 <= i < n:
            raise ParameterError(f"{path.name} line {lineno}: index {i} outside 0..{n - 1} (the file lists {n} DOFs, indices must be 0..n-1)")
        if line_of[i]:
            raise ParameterError(f"{path.name} line {lineno}: index {i} is listed twice (also line {line_of[i]})")
        nd = _int(path, lineno, "node", f[pos["node"]])
        d = f[pos["direction"]].lower()
        if d not in valid:
            raise ParameterError(f"{path.name} line {lineno}: direction '{d}' is not one of {valid}{nearest(d, valid)}")
        if (d == "q") != (nd == -1):
            raise ParameterError(f"{path.name} line {lineno}: direction 'q' (a generalised coordinate) goes with node -1 and only with it; found node {nd}, direction '{d}'")
        if nd < -1:
            raise ParameterError(f"{path.name} line {lineno}: node ids must be >= 0 but found {nd}")
        if d != "q":
            if (nd, d) in seen:
                raise ParameterError(f"{path.name} line {lineno}: node {nd} direction '{d}' is listed twice (also line {seen[(nd, d)]})")
            seen[(nd, d)] = lineno
        node[i], direction[i], line_of[i] = nd, d, lineno
        if comp is not None:
            comp[i] = f[pos["component"]]
    if n == 0:
        raise ParameterError(f"{path.name}: no DOFs")
    return node, direction, comp, line_of


def read_contact_table(path: Path):
    """Read ``contacts.csv``: the :class:`~squeal.stationary.model.Contacts` and the line of each node."""
    header, rows = _read_csv(path)
    _columns(path, header, [("node", "side", "pad")], ())
    pos = {h: header.index(h) for h in header}
    nodes, side, pad, lines = [], [], [], []
    seen = {}
    for lineno, f in rows:
        nd = _int(path, lineno, "node", f[pos["node"]])
        s = _int(path, lineno, "side", f[pos["side"]])
        if s not in (-1, 1):
            raise ParameterError(f"{path.name} line {lineno}: side must be +1 (pad above the disc) or -1 (below) but found {s}")
        p = f[pos["pad"]]
        if not p:
            raise ParameterError(f"{path.name} line {lineno}: pad name is empty")
        if nd in seen:
            raise ParameterError(f"{path.name} line {lineno}: contact node {nd} is listed twice (also line {seen[nd]})")
        seen[nd] = lineno
        nodes.append(nd)
        side.append(s)
        pad.append(p)
        lines.append(lineno)
    if not nodes:
        raise ParameterError(f"{path.name}: no contact nodes")
    return Contacts(np.array(nodes, dtype=int), np.array(side, dtype=int), tuple(pad)), lines


def csv_text(header: list[str], rows) -> str:
    """A CSV table (``\\n`` line ends) of *header* and *rows*."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()

"""Import and export of a stationary model (pads, calliper, ...) as matrices from an FE code.

The layout is the one of ``docs/stationary-import.md``. A ``[stationary]`` TOML table
points at the files, relative to the folder of the configuration file::

    [stationary]
    format = "matrix_market"     # or "abaqus"; default "matrix_market"
    name = "calliper+pads"       # optional, the model's name
    mass = "M.mtx"               # required
    stiffness = "K.mtx"          # required: K0, everything but the named springs
    damping = "C.mtx"            # optional: a viscous damping matrix (kind "matrix") ...
    nodes = "nodes.csv"          # required
    dofs = "dofs.csv"            # required for Matrix Market (see "abaqus" below)
    contacts = "contacts.csv"    # required
    symmetry_tolerance = 1e-8    # optional: max |A - A^T| <= tol * max |A|

    [stationary.damping]         # ... or a damping table instead of the file name:
    kind = "modal"               # "modal" | "rayleigh" | "structural" | "matrix" | "none"
    ratio = 0.001                # alpha, beta for rayleigh; matrix = "C.mtx" for kind "matrix"

    [stationary.springs.brake_fluid]   # any number of named spring terms, K = K0 + sum k_j K_j
    matrix = "K_brake_fluid.mtx" # unit-stiffness matrix, same DOFs and format as K
    value = 1.0e6                # k_j, >= 0
    unit = "N/m"                 # optional, "N/m" (default), "N m/rad", "Pa" or "1" (a factor)
    description = "piston"       # optional

Without ``damping`` the model gets :class:`~squeal.stationary.model.Damping` ``()`` (modal, 0.1 %).

Files
-----
``M.mtx``, ``K.mtx``, ``C.mtx``, spring matrices
    Matrix Market, real or integer, n x n, coordinate or array, ``general`` or ``symmetric``
    storage (read by a checked parser of its own: every token, the size line and the entry count).
``nodes.csv``
    Header ``node,r,theta,z`` (m, rad, m, cylindrical about the disc axis) or ``node,x,y,z`` (m,
    converted to cylindrical), optionally a ``component`` column.
``dofs.csv``
    Header ``index,node,direction`` and optionally ``component``: matrix row ``index`` (0-based,
    each exactly once) is the displacement of ``node`` in ``direction``: ``r``, ``theta``, ``z``
    or ``x``, ``y``, ``z``; ``q`` with node -1 for a generalised (modal) coordinate. A node given
    in ``x``/``y`` must have all three of ``x``, ``y``, ``z``; the importer rotates every matrix
    to r, theta, z per node (``u_xyz = T u_rtz``, ``A_rtz = T^T A T``). DOF components come from
    this column, else from the nodes' ``component`` column, else are left unset.
``contacts.csv``
    Header ``node,side,pad``: side +1 (pad above the disc) or -1 (below), pad a name.

Abaqus (``format = "abaqus"``)
------------------------------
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
above (node labels are Abaqus' node labels).

Refusals (:class:`~squeal.errors.ConfigError` for the table and missing files,
:class:`~squeal.errors.ParameterError` for content; both are ``ValueError``) name the file and
the line or matrix row: unknown keys (with the nearest valid key), missing files, non-finite
entries, sizes that do not match, non-symmetric M, K, C or spring matrices beyond tolerance, M
not positive definite (one sparse factorisation, :func:`~squeal.stationary.linsolve.positive_definite`),
contact nodes missing from the DOF map or lacking one of r, theta, z, DOF nodes missing from
the node table, text that is not UTF-8 (a BOM is accepted), a Matrix Market file cut off or with
a malformed token (file and line), an entry beyond :data:`~squeal.checks.ENTRY_RATIO_LIMIT`
(1/eps) x the median diagonal of its matrix, a spring value beyond
:data:`~squeal.checks.STIFFNESS_RATIO_LIMIT` (1/sqrt(eps)) x the model's stiffness scale.
:func:`check_contacts_on_disc` checks the contact nodes against the configured disc.

:func:`export_stationary` writes a model in this layout (Matrix Market, ``symmetric`` storage
when a matrix is exactly symmetric, 17 significant digits, so a round trip is exact) plus a
``stationary.toml``; every file goes to a temporary name first and is renamed when all are
written. A reduced model's ``expansion`` and ``full_*`` fields are not written.
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
import tomllib
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import scipy.io
import scipy.sparse as sps

from ..checks import ENTRY_RATIO_LIMIT, stiffness_scale
from ..errors import ConfigError, ParameterError, nearest
from .linsolve import positive_definite
from ..textfile import read_text
from .model import Contacts, Damping, Nodes, StationaryModel, spring
import warnings
from ..textfile import check_text_bytes

__all__ = [
    "load_stationary",
    "load_stationary_file",
    "export_stationary",
    "read_abaqus_matrix",
    "cylindrical_rotation",
    "check_contacts_on_disc",
    "FORMATS",
    "KEYS",
]

#: Keys of the ``[stationary]`` table.
KEYS = ("format", "name", "mass", "stiffness", "damping", "nodes", "dofs", "contacts", "springs", "symmetry_tolerance", "dof_axes")
#: Values of ``format``.
FORMATS = ("matrix_market", "abaqus")
SPRING_KEYS = ("matrix", "value", "unit", "description")
#: Units of a spring term's value: a stiffness, or (as the reference brake exports them) a modulus
#: times a per-Pa term ("Pa") and a factor on a term ("1").
SPRING_UNITS = ("N/m", "N m/rad", "Pa", "1")
DAMPING_KEYS = ("kind", "ratio", "alpha", "beta", "matrix")
DOF_AXES = ("xyz", "cylindrical")
_CYL = ("r", "theta", "z")
_CART = ("x", "y", "z")
_ABAQUS_DIR = {"xyz": {1: "x", 2: "y", 3: "z"}, "cylindrical": {1: "r", 2: "theta", 3: "z"}}


# ---------------------------------------------------------------------------------- helpers
class _Labels:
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


def _file(base: Path, key: str, value) -> Path:
    if not isinstance(value, str) or not value:
        raise ConfigError(f"[stationary] {key}: expected a file name (string) but found {value!r}")
    path = Path(value)
    if not path.is_absolute():
        path = base / path
    if not path.is_file():
        raise ConfigError(f"[stationary] {key} = '{value}': file {path} not found")
    return path


def _check_keys(where: str, table: Mapping, valid) -> None:
    for k in table:
        if k not in valid:
            raise ConfigError(f"{where}: unknown key '{k}'{nearest(k, valid)}; valid keys: {list(valid)}")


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


# ---------------------------------------------------------------------------------- CSV files
def _read_nodes(path: Path):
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


def _read_dofs(path: Path):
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


def _read_contacts(path: Path):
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


# ---------------------------------------------------------------------------------- matrices
def _check_finite(path: Path, A: sps.coo_matrix, label: _Labels) -> None:
    bad = ~np.isfinite(A.data)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ParameterError(f"{path.name}: non-finite entry {A.data[k]} at {label(A.row[k])}, {label.col(A.col[k])}")


#: A number token of a Matrix Market entry (what numpy's parser accepts, nothing else).
_MM_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
_MM_FIELDS = ("real", "integer", "double")
_MM_SYMMETRY = ("general", "symmetric")


def _mm_entries(path: Path, start: int):
    """(line number, stripped text) of the entry lines of a Matrix Market file from line *start* on."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        for lineno, line in enumerate(fh, start=1):
            if lineno < start:
                continue
            t = line.strip()
            if t and not t.startswith("%"):
                yield lineno, t


def _mm_bad_line(path: Path, start: int, ncols: int, what: str) -> None:
    """Raise for the first entry line that is not *ncols* numbers (the slow path after a parse failure)."""
    for lineno, t in _mm_entries(path, start):
        if "\x00" in t:
            raise ParameterError(f"{path.name} line {lineno}: a binary file (NUL byte); expected Matrix Market text")
        tokens = t.split()
        if len(tokens) != ncols:
            raise ParameterError(f"{path.name} line {lineno}: expected {what} but found '{t[:80]}'")
        for tok in tokens:
            if not _MM_NUMBER.fullmatch(tok):
                raise ParameterError(f"{path.name} line {lineno}: '{tok[:40]}' is not a number (expected {what})")


def _mm_line_of(path: Path, start: int, k: int) -> int:
    """Line number of entry *k* (0-based)."""
    for i, (lineno, _) in enumerate(_mm_entries(path, start)):
        if i == k:
            return lineno
    return -1


def _read_mm(path: Path, n: int, label: _Labels) -> sps.csr_matrix:
    """Read a real Matrix Market file (coordinate or array, general or symmetric) with every token checked.

    Not :func:`scipy.io.mmread`: its reader takes ``5.0e`` as 5.0 and crashes the process (a
    segmentation fault) on such a token at the end of the file. The header, the size line and the
    entry count are checked against each other; every entry is a number (numpy's parser), indices
    are integers in range; refusals name the file and the line.
    """
    try:
        fh = open(path, encoding="utf-8", errors="strict")
    except OSError as exc:
        raise ParameterError(f"{path.name}: cannot read the Matrix Market file ({exc.strerror or exc})") from None
    with fh:
        try:
            banner = fh.readline(4096)
            tokens = banner.split()
            if len(tokens) != 5 or tokens[0].lower() != "%%matrixmarket" or tokens[1].lower() != "matrix":
                if "\x00" in banner:
                    raise ParameterError(f"{path.name}: a binary file (NUL byte on line 1); expected Matrix Market text")
                raise ParameterError(
                    f"{path.name} line 1: not a Matrix Market file: expected '%%MatrixMarket matrix coordinate|array real general|symmetric' "
                    f"but found '{banner.strip()[:80]}'")
            fmt, fld, sym = (t.lower() for t in tokens[2:])
            if fmt not in ("coordinate", "array"):
                raise ParameterError(f"{path.name} line 1: Matrix Market format '{fmt}' is not 'coordinate' or 'array'")
            if fld not in _MM_FIELDS:
                raise ParameterError(f"{path.name}: Matrix Market field '{fld}' is not supported; expected real")
            if sym not in _MM_SYMMETRY:
                raise ParameterError(f"{path.name}: Matrix Market symmetry '{sym}' is not supported; expected general or symmetric")
            lineno, size = 1, None
            for line in iter(fh.readline, ""):
                lineno += 1
                t = line.strip()
                if t and not t.startswith("%"):
                    size = t
                    break
            want = 3 if fmt == "coordinate" else 2
            what = "rows columns entries" if want == 3 else "rows columns"
            if size is None:
                raise ParameterError(f"{path.name}: no size line ({what}) after the header: the file is cut off")
            parts = size.split()
            if len(parts) != want or not all(p.isdigit() for p in parts):
                raise ParameterError(f"{path.name} line {lineno}: expected the size line '{what}' (non-negative integers) but found '{size[:80]}'")
            rows, cols = int(parts[0]), int(parts[1])
            if (rows, cols) != (n, n):
                raise ParameterError(f"{path.name}: the matrix is {rows} x {cols} but dofs.csv lists {n} DOFs (expected {n} x {n})")
            if sym == "symmetric" and rows != cols:
                raise ParameterError(f"{path.name} line {lineno}: a symmetric matrix must be square but the size line gives {rows} x {cols}")
            if fmt == "coordinate":
                count, ncols, entry = int(parts[2]), 3, "row column value"
            else:
                count = rows * (rows + 1) // 2 if sym == "symmetric" else rows * cols
                ncols, entry = 1, "one value"
            start = lineno + 1
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # "input contained no data": an empty body is counted below
                try:
                    data = np.loadtxt(fh, dtype=float, comments="%", ndmin=2)
                except ValueError as exc:
                    _mm_bad_line(path, start, ncols, entry)
                    raise ParameterError(f"{path.name}: cannot read the entries ({exc})") from None
        except UnicodeDecodeError:
            check_text_bytes(path.read_bytes(), path.name, ParameterError)
            raise
    k = data.shape[0] if data.size else 0
    if k and data.shape[1] != ncols:
        _mm_bad_line(path, start, ncols, entry)
    if k != count:
        if k < count:
            raise ParameterError(f"{path.name}: the file ends after {k} of the {count} entries its size line (line {lineno}) announces: "
                                 "is it cut off?")
        raise ParameterError(f"{path.name}: {k} entries but the size line (line {lineno}) announces {count}")
    if fmt == "coordinate":
        ij = data[:, :2] if k else np.zeros((0, 2))
        bad = np.flatnonzero(~np.all((ij == np.round(ij)) & (ij >= 1) & (ij <= np.array([rows, cols])), axis=1))
        if bad.size:
            b = int(bad[0])
            raise ParameterError(f"{path.name} line {_mm_line_of(path, start, b)}: indices {data[b, 0]:g} {data[b, 1]:g} are not "
                                 f"integers in 1..{rows}, 1..{cols}")
        i, j, v = ij[:, 0].astype(np.int64) - 1, ij[:, 1].astype(np.int64) - 1, data[:, 2] if k else np.zeros(0)
    else:
        v = data[:, 0] if k else np.zeros(0)
        if sym == "symmetric":  # the lower triangle, column by column
            j, i = np.tril_indices(rows)[::-1]
            order = np.lexsort((i, j))
            i, j = i[order], j[order]
        else:  # column-major
            j, i = np.divmod(np.arange(rows * cols), rows)
    if sym == "symmetric":
        off = i != j
        i, j, v = np.concatenate([i, j[off]]), np.concatenate([j, i[off]]), np.concatenate([v, v[off]])
    A = sps.coo_matrix((v, (i, j)), shape=(rows, cols), dtype=float)
    _check_finite(path, A, label)
    return A.tocsr()


def _check_entries(path: Path, A: sps.csr_matrix, label: _Labels, what: str) -> None:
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


def _from_triangle(path: Path, i, j, v, line, n: int, label: _Labels) -> sps.csr_matrix:
    """Assemble a symmetric matrix given as a lower or upper triangle, or as a full square."""
    key = i.astype(np.int64) * n + j
    order = np.argsort(key, kind="stable")
    dup = np.flatnonzero(np.diff(key[order]) == 0)
    if dup.size:
        a, b = order[dup[0]], order[dup[0] + 1]
        raise ParameterError(f"{path.name} line {line[b]}: entry at {label(i[b])}, {label.col(j[b])} repeats line {line[a]}")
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


def _abaqus_dof_map(parsed: list[tuple[Path, dict]], axes: str):
    """(node, DOF) pairs of the mass and stiffness files -> DOF map sorted by node, then DOF."""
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
    direction = [_ABAQUS_DIR[axes][d] for d in dof.tolist()]
    return node, dof, direction, keys


def _abaqus_matrix(path: Path, p: dict, n: int, label: _Labels, keys: np.ndarray | None) -> sps.csr_matrix:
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
    return _from_triangle(path, i, j, p["value"], p["line"], n, label)


def _symmetric(path: Path, A: sps.csr_matrix, tol: float, label: _Labels) -> sps.csr_matrix:
    """Refuse a matrix that is not symmetric within *tol*; return (A + A^T)/2."""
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


def cylindrical_rotation(dof_node, dof_direction, nodes: Nodes, where: str = "dofs", lines=None) -> tuple[sps.csr_matrix, tuple[str, ...]]:
    """Block rotation from r, theta, z to the given x, y, z DOFs.

    Returns ``T`` (n, n) with ``u_given = T u_rtz`` and the new directions (``x -> r``,
    ``y -> theta``, ``z`` stays), so that a matrix transforms as ``A_rtz = T^T A T``. DOFs already
    in r, theta, z, and generalised coordinates, are left alone (identity). A node with an ``x``
    or ``y`` DOF must have all three of ``x``, ``y``, ``z`` and must not sit on the axis.
    """
    dof_node = np.asarray(dof_node, dtype=int)
    dirs = list(dof_direction)
    n = dof_node.size
    per_node: dict[int, dict[str, int]] = {}
    for i, (nd, d) in enumerate(zip(dof_node.tolist(), dirs)):
        if d != "q":
            per_node.setdefault(nd, {})[d] = i
    rows, cols, vals = [np.arange(n)], [np.arange(n)], [np.ones(n)]
    cart = [nd for nd, m in per_node.items() if "x" in m or "y" in m]
    keep = np.ones(n, dtype=bool)
    def at(nd):
        if lines is None:
            return where
        return f"{where} line {min(int(lines[i]) for i in per_node[nd].values())}"

    if cart:
        for nd in cart:
            m = per_node[nd]
            if "r" in m or "theta" in m:
                raise ParameterError(f"{at(nd)}: node {nd} mixes x/y and r/theta directions")
            missing = [d for d in _CART if d not in m]
            if missing:
                raise ParameterError(f"{at(nd)}: node {nd} is given in x, y, z but has no '{missing[0]}' DOF: all three are needed to rotate it to r, theta, z")
        idx = nodes.index(np.array(cart))
        theta = nodes.theta[idx]
        r = nodes.r[idx]
        rmax = float(np.max(nodes.r)) if nodes.r.size else 0.0
        on_axis = np.flatnonzero(r <= 1e-12 * max(rmax, 1e-300))
        if on_axis.size:
            raise ParameterError(f"{at(cart[on_axis[0]])}: node {cart[on_axis[0]]} lies on the disc axis (r = 0), where r and theta are undefined")
        ix = np.array([per_node[nd]["x"] for nd in cart])
        iy = np.array([per_node[nd]["y"] for nd in cart])
        c, s = np.cos(theta), np.sin(theta)
        keep[ix] = False
        keep[iy] = False
        rows = [np.flatnonzero(keep), ix, ix, iy, iy]
        cols = [np.flatnonzero(keep), ix, iy, ix, iy]
        vals = [np.ones(int(keep.sum())), c, -s, s, c]
        for i in ix:
            dirs[i] = "r"
        for i in iy:
            dirs[i] = "theta"
    T = sps.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
    return T, tuple(dirs)


# ---------------------------------------------------------------------------------- loading
def load_stationary(config_table: Mapping, base_dir, *, solver="auto", where: str | None = None) -> StationaryModel:
    """Build a :class:`StationaryModel` from a ``[stationary]`` table (see the module docstring).

    Parameters
    ----------
    config_table : mapping
        The contents of the ``[stationary]`` table.
    base_dir : path
        Folder that relative file names refer to (the configuration file's folder).
    solver : str or callable
        Factorisation used for the positive-definiteness check of M (see
        :mod:`squeal.stationary.linsolve`).
    where : str, optional
        The configuration file, for messages about the table's values.
    """
    source = where  # the configuration file (the name 'where' is the DOF map's below)
    if not isinstance(config_table, Mapping):
        raise ConfigError(f"[stationary] must be a table but found {type(config_table).__name__}")
    cfg = dict(config_table)
    base = Path(base_dir)
    _check_keys("[stationary]", cfg, KEYS)
    fmt = cfg.get("format", "matrix_market")
    if fmt not in FORMATS:
        raise ConfigError(f"[stationary] format = '{fmt}' is not one of {FORMATS}{nearest(str(fmt), FORMATS)}")
    for key in ("mass", "stiffness", "nodes", "contacts"):
        if key not in cfg:
            raise ConfigError(f"[stationary]: missing key '{key}'")
    tol = cfg.get("symmetry_tolerance", 1e-8)
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (0 <= tol < 1):
        raise ConfigError(f"[stationary] symmetry_tolerance must be a number in [0, 1) but found {tol!r}")
    axes = cfg.get("dof_axes", "xyz")
    if axes not in DOF_AXES:
        raise ConfigError(f"[stationary] dof_axes = '{axes}' is not one of {DOF_AXES}{nearest(str(axes), DOF_AXES)}")
    if "dof_axes" in cfg and fmt != "abaqus":
        raise ConfigError("[stationary] dof_axes applies to format = 'abaqus' only (dofs.csv names the directions)")
    name = cfg.get("name", "stationary")
    if not isinstance(name, str):
        raise ConfigError(f"[stationary] name must be a string but found {name!r}")

    # spring and damping tables: validate before reading anything large
    springs_cfg = cfg.get("springs", {})
    if not isinstance(springs_cfg, Mapping):
        raise ConfigError("[stationary] springs must be a table of tables: [stationary.springs.NAME]")
    for sname, s in springs_cfg.items():
        where = f"[stationary.springs.{sname}]"
        if not isinstance(s, Mapping):
            raise ConfigError(f"{where} must be a table with keys {SPRING_KEYS}")
        _check_keys(where, s, SPRING_KEYS)
        for key in ("matrix", "value"):
            if key not in s:
                raise ConfigError(f"{where}: missing key '{key}'")
        if isinstance(s["value"], bool) or not isinstance(s["value"], (int, float)):
            raise ConfigError(f"{where} value must be a number (stiffness) but found {s['value']!r}")
        for key in ("unit", "description"):
            if key in s and not isinstance(s[key], str):
                raise ConfigError(f"{where} {key} must be a string but found {s[key]!r}")
        if s.get("unit", "N/m") not in SPRING_UNITS:
            raise ConfigError(f"{where} unit = '{s['unit']}' is not one of {SPRING_UNITS}{nearest(s['unit'], SPRING_UNITS)}")
    damping_cfg = cfg.get("damping")
    if isinstance(damping_cfg, Mapping):
        _check_keys("[stationary.damping]", damping_cfg, DAMPING_KEYS)
    elif damping_cfg is not None and not isinstance(damping_cfg, str):
        raise ConfigError(f"[stationary] damping must be a matrix file name or a table but found {damping_cfg!r}")

    files = {key: _file(base, key, cfg[key]) for key in ("mass", "stiffness", "nodes", "contacts")}
    spring_files = {sname: _file(base, f"springs.{sname}.matrix", s["matrix"]) for sname, s in springs_cfg.items()}
    damping_file = None
    if isinstance(damping_cfg, str):
        damping_file = _file(base, "damping", damping_cfg)
    elif isinstance(damping_cfg, Mapping) and "matrix" in damping_cfg:
        damping_file = _file(base, "damping.matrix", damping_cfg["matrix"])

    nodes, node_component, _ = _read_nodes(files["nodes"])
    contacts, contact_lines = _read_contacts(files["contacts"])

    # ---- DOF map and matrices
    dof_component = None

    def read_dofs():
        if "dofs" not in cfg:
            raise ConfigError("[stationary]: missing key 'dofs' (the DOF map of the matrices)")
        path = _file(base, "dofs", cfg["dofs"])
        node, direction, comp, lines = _read_dofs(path)
        text = [f"node {nd}, '{d}'" if d != "q" else "generalised coordinate" for nd, d in zip(node, direction)]
        return node, direction, comp, lines, path.name, text

    if fmt == "matrix_market":
        dof_node, dof_dir, dof_component, dof_line, where, text = read_dofs()
        n = dof_node.size
        label = _Labels(text=text)
        read = lambda path: _read_mm(path, n, label)  # noqa: E731
    else:
        parsed = {path: read_abaqus_matrix(path) for path in (files["mass"], files["stiffness"])}
        if {p["kind"] for p in parsed.values()} == {"labels"}:
            if "dofs" in cfg:
                raise ConfigError(
                    "[stationary] dofs: not used with 5-column Abaqus files (FORMAT=MATRIX INPUT), whose node and DOF labels define the DOF map"
                )
            dof_node, abq_dof, dof_dir, lookup = _abaqus_dof_map(list(parsed.items()), axes)
            text = [f"node {a}, DOF {b}" for a, b in zip(dof_node, abq_dof)]
            where = f"{files['mass'].name}/{files['stiffness'].name}"
            dof_line = None
        else:
            if "dofs" not in cfg:
                raise ConfigError(
                    "[stationary]: 3-column Abaqus files (FORMAT=COORDINATE) carry no node labels; give 'dofs' (index = equation number - 1)"
                )
            dof_node, dof_dir, dof_component, dof_line, where, text = read_dofs()
            lookup = None
        n = dof_node.size
        label = _Labels(text=text)
        read = lambda path: _abaqus_matrix(path, parsed[path] if path in parsed else read_abaqus_matrix(path), n, label, lookup)  # noqa: E731

    # DOF nodes must be in the node table; contact nodes need r, theta, z (or x, y, z) DOFs
    known = set(nodes.ids.tolist())
    for i, nd in enumerate(dof_node.tolist()):
        if nd >= 0 and nd not in known:
            at = f"{where} line {dof_line[i]}" if dof_line is not None else where
            raise ParameterError(f"{at}: node {nd} is not in {files['nodes'].name}")
    have = {}
    for nd, d in zip(dof_node.tolist(), dof_dir):
        have.setdefault(nd, set()).add(d)
    for nd, lineno in zip(contacts.nodes.tolist(), contact_lines):
        if nd not in known:
            raise ParameterError(f"{files['contacts'].name} line {lineno}: contact node {nd} is not in {files['nodes'].name}")
        if nd not in have:
            raise ParameterError(f"{files['contacts'].name} line {lineno}: contact node {nd} has no DOFs in the DOF map ({where})")
        got = have[nd]
        need = _CART if ("x" in got or "y" in got) else _CYL
        for d in need:
            if d not in got:
                raise ParameterError(f"{files['contacts'].name} line {lineno}: contact node {nd} has no '{d}' DOF in the DOF map ({where}); it needs all of {need}")
    T, directions = cylindrical_rotation(dof_node, dof_dir, nodes, where=where, lines=dof_line)
    rotate = any(d in ("x", "y") for d in dof_dir)

    def load(path: Path, what: str) -> sps.csr_matrix:
        A = read(path)
        if A.shape != (n, n):
            raise ParameterError(f"{path.name}: {what} is {A.shape[0]} x {A.shape[1]} but the model has {n} DOFs")
        A = _symmetric(path, A, float(tol), label)
        _check_entries(path, A, label, what)
        if rotate:
            A = (T.T @ A @ T).tocsr()
            A = ((A + A.T) * 0.5).tocsr()
        A.eliminate_zeros()
        return A

    M = load(files["mass"], "M")
    K = load(files["stiffness"], "K")
    ok, row, detail = positive_definite(M, solver=solver)
    if not ok:
        at = f" at {label(row)}" if row is not None else ""
        raise ParameterError(f"{files['mass'].name}: the mass matrix is not positive definite{at}: {detail} (a DOF without mass, a constrained DOF or a wrong sign)")

    springs = []
    for sname, s in springs_cfg.items():
        Kj = load(spring_files[sname], f"spring '{sname}'")
        springs.append(spring(str(sname), float(s["value"]), Kj, s.get("unit", "N/m"), s.get("description", "")))

    if damping_cfg is None:
        damping = Damping()
    elif isinstance(damping_cfg, str):
        damping = Damping(kind="matrix", matrix=load(damping_file, "C"))
    else:
        kw = {k: v for k, v in damping_cfg.items() if k != "matrix"}
        for k in ("ratio", "alpha", "beta"):
            if k in kw and (isinstance(kw[k], bool) or not isinstance(kw[k], (int, float))):
                raise ConfigError(f"[stationary.damping] {k} must be a number but found {kw[k]!r}")
        if damping_file is not None:
            kw["matrix"] = load(damping_file, "C")
            kw.setdefault("kind", "matrix")
        damping = Damping(**kw)

    if dof_component is None and node_component is not None:
        dof_component = tuple("modal" if nd < 0 else node_component[nd] for nd in dof_node.tolist())
    model = StationaryModel(
        mass=M,
        stiffness=K,
        parameters=tuple(springs),
        damping=damping,
        nodes=nodes,
        dof_node=dof_node,
        dof_direction=directions,
        contacts=contacts,
        dof_component=tuple(dof_component) if dof_component is not None else None,
        name=name,
    )
    model.check_spring_values(f"{source}: [stationary.springs]" if source else "[stationary.springs]")
    return model


def check_contacts_on_disc(model: StationaryModel, inner_radius: float, outer_radius: float, thickness: float,
                           where: str = "contacts") -> None:
    """Refuse contact nodes that are not on the disc's friction surfaces.

    A contact node must lie on the annulus ``inner_radius <= r <= outer_radius`` (to 1e-9 of the
    outer radius: the disc's mode shapes exist there only) and within half a disc thickness of
    its surface ``z = side h / 2`` (a node farther off is on no friction surface, or is given the
    wrong side; FE meshes of pads pressed on a disc put their contact faces there to the mesh
    tolerance). *where* names the contacts file for the message.
    """
    r, _ = model.contact_coordinates()
    z = model.nodes.z[model.nodes.index(model.contacts.nodes)]
    slack = 1e-9 * outer_radius
    off = np.flatnonzero((r < inner_radius - slack) | (r > outer_radius + slack))
    if off.size:
        k = int(off[0])
        raise ParameterError(f"{where}: contact node {int(model.contacts.nodes[k])} at r = {r[k]:.6g} m is off the disc's friction ring "
                             f"[disc] inner_radius..outer_radius = {inner_radius:g}..{outer_radius:g} m")
    surface = model.contacts.side * 0.5 * thickness
    off = np.flatnonzero(np.abs(z - surface) > 0.5 * thickness)
    if off.size:
        k = int(off[0])
        raise ParameterError(
            f"{where}: contact node {int(model.contacts.nodes[k])} (side {int(model.contacts.side[k]):+d}) at z = {z[k]:.6g} m is "
            f"{abs(z[k] - surface[k]):.3g} m from its friction surface z = {surface[k]:g} m (side x [disc] thickness / 2); "
            f"allowed: within half the thickness, {0.5 * thickness:g} m")


def load_stationary_file(path, *, solver="auto") -> StationaryModel:
    """Read the ``[stationary]`` table of the TOML file *path* and :func:`load_stationary` it."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"configuration file {path} not found")
    try:
        doc = tomllib.loads(read_text(path, path.name, ConfigError, "configuration"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path.name}: not valid TOML ({exc})") from None
    if "stationary" not in doc:
        raise ConfigError(f"{path.name}: no [stationary] table{nearest('stationary', doc) if doc else ''}")
    return load_stationary(doc["stationary"], path.parent, solver=solver, where=str(path))


# ---------------------------------------------------------------------------------- export
def _toml_str(s: str) -> str:
    out = []
    for ch in s:
        if ch in ('"', "\\"):
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_float(x: float) -> str:
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    r = repr(x)
    return r if any(c in r for c in ".en") else r + ".0"


def _mm_bytes(A: sps.csr_matrix) -> bytes:
    A = sps.csr_matrix(A)
    exact = (A != A.T).nnz == 0
    buf = io.BytesIO()
    scipy.io.mmwrite(buf, sps.coo_matrix(A), precision=17, symmetry="symmetric" if exact else "general")
    return buf.getvalue()


def _csv_text(header: list[str], rows) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def export_stationary(model: StationaryModel, directory) -> Path:
    """Write *model* as Matrix Market files, CSV tables and a ``stationary.toml`` in *directory*.

    Files: ``M.mtx``, ``K.mtx``, ``K_<spring>.mtx`` per spring, ``C.mtx`` for damping kind
    ``"matrix"``, ``nodes.csv`` (``node,r,theta,z``), ``dofs.csv`` (``index,node,direction`` and
    ``component`` when the model has components), ``contacts.csv``, ``stationary.toml``. Every file
    is written under a temporary name and renamed when all are complete; ``stationary.toml`` last.
    Returns the path of ``stationary.toml``, which :func:`load_stationary_file` reads back.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    files: dict[str, bytes] = {}
    files["M.mtx"] = _mm_bytes(model.mass)
    files["K.mtx"] = _mm_bytes(model.K0)
    spring_files = {}
    used = {"M", "K", "C"}
    for s in model.springs:
        stem = "K_" + re.sub(r"[^A-Za-z0-9_.-]", "_", s.name)
        base, k = stem, 2
        while stem in used:
            stem, k = f"{base}_{k}", k + 1
        used.add(stem)
        spring_files[s.name] = stem + ".mtx"
        files[stem + ".mtx"] = _mm_bytes(s.matrix)
    d = model.damping
    if d.kind == "matrix":
        files["C.mtx"] = _mm_bytes(d.matrix)
    nd = model.nodes
    files["nodes.csv"] = _csv_text(["node", "r", "theta", "z"], ([int(i), repr(float(r)), repr(float(t)), repr(float(z))] for i, r, t, z in zip(nd.ids, nd.r, nd.theta, nd.z))).encode()
    header = ["index", "node", "direction"] + (["component"] if model.dof_component is not None else [])
    rows = []
    for i in range(model.n):
        row = [i, int(model.dof_node[i]), model.dof_direction[i]]
        if model.dof_component is not None:
            row.append(model.dof_component[i])
        rows.append(row)
    files["dofs.csv"] = _csv_text(header, rows).encode()
    c = model.contacts
    files["contacts.csv"] = _csv_text(["node", "side", "pad"], ([int(a), int(b), p] for a, b, p in zip(c.nodes, c.side, c.pad))).encode()
    n_q = sum(d == "q" for d in model.dof_direction)
    lines = [
        "# Stationary model written by squeal.stationary.importing.export_stationary",
        *([f"# Already reduced ({n_q} generalised coordinates): analyse it with [reduction] enabled = false"] if n_q else []),
        "[stationary]",
        'format = "matrix_market"',
        f"name = {_toml_str(model.name)}",
        'mass = "M.mtx"',
        'stiffness = "K.mtx"',
        'nodes = "nodes.csv"',
        'dofs = "dofs.csv"',
        'contacts = "contacts.csv"',
        "",
        "[stationary.damping]",
        f"kind = {_toml_str(d.kind)}",
        f"ratio = {_toml_float(d.ratio)}",
        f"alpha = {_toml_float(d.alpha)}",
        f"beta = {_toml_float(d.beta)}",
    ]
    if d.kind == "matrix":
        lines.append('matrix = "C.mtx"')
    for s in model.springs:
        lines += [
            "",
            f"[stationary.springs.{_toml_str(s.name)}]",
            f"matrix = {_toml_str(spring_files[s.name])}",
            f"value = {_toml_float(s.value)}",
            f"unit = {_toml_str(s.unit)}",
            f"description = {_toml_str(s.description)}",
        ]
    files["stationary.toml"] = ("\n".join(lines) + "\n").encode()

    tag = f".tmp-{os.getpid()}-{id(files):x}-"
    written = []
    try:
        for fname, data in files.items():
            tmp = directory / (tag + fname)
            with open(tmp, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            written.append((tmp, directory / fname))
        for tmp, final in written:
            if final.name != "stationary.toml":
                os.replace(tmp, final)
        for tmp, final in written:
            if final.name == "stationary.toml":
                os.replace(tmp, final)
    finally:
        for tmp, _ in written:
            if tmp.exists():
                tmp.unlink()
    return directory / "stationary.toml"

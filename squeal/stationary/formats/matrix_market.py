"""Matrix Market files: a reader that checks every token, and the writer of a matrix's bytes.

:func:`read_matrix_market` reads a real matrix (coordinate or array, ``general`` or
``symmetric`` storage) and names the file and the line in every refusal;
:func:`matrix_market_bytes` writes one with 17 significant digits, so that a round trip is exact.
"""

from __future__ import annotations

import io
import re
import warnings
from pathlib import Path

import numpy as np
import scipy.io
import scipy.sparse as sps

from ...errors import ParameterError
from ...textfile import check_text_bytes
from .matrix_checks import RowLabels, check_finite

__all__ = ["read_matrix_market", "matrix_market_bytes"]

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


def read_matrix_market(path, n: int | None = None, label: RowLabels | None = None) -> sps.csr_matrix:
    """Read a real Matrix Market file (coordinate or array, general or symmetric) with every token checked.

    Not :func:`scipy.io.mmread`: its reader takes ``5.0e`` as 5.0 and crashes the process (a
    segmentation fault) on such a token at the end of the file. The header, the size line and the
    entry count are checked against each other; every entry is a number (numpy's parser), indices
    are integers in range; refusals name the file and the line.

    Parameters
    ----------
    path : path
        The Matrix Market file: real or integer, coordinate or array, general or symmetric.
    n : int, optional
        Refuse a matrix that is not n x n (the DOF count of ``dofs.csv``); None: any size.
    label : RowLabels, optional
        Names matrix rows in messages; by default by their number.

    Returns
    -------
    scipy.sparse.csr_matrix
        The matrix (a symmetric file's triangle mirrored), in the file's units.
    """
    path = Path(path)
    if label is None:
        label = RowLabels()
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
            if n is not None and (rows, cols) != (n, n):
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
    check_finite(path, A, label)
    return A.tocsr()


def matrix_market_bytes(A: sps.csr_matrix) -> bytes:
    """*A* as Matrix Market text: ``symmetric`` storage when *A* is exactly symmetric, else ``general``; 17 significant digits."""
    A = sps.csr_matrix(A)
    exact = (A != A.T).nnz == 0
    buf = io.BytesIO()
    scipy.io.mmwrite(buf, sps.coo_matrix(A), precision=17, symmetry="symmetric" if exact else "general")
    return buf.getvalue()

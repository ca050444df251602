"""Measurement sets: the CSV format of disc modal tests, assembly modal tests and squeal occurrences.

Lines starting with ``#`` are comments; the first other line is the header; column order is
free; unknown columns are kept and ignored; an empty cell means "not known". A file that breaks
the rules is refused with an error naming the file, the line and the column, and nothing is
returned from a partly read file.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import MeasurementError, nearest
from .textfile import read_text

__all__ = ["KINDS", "COLUMNS", "MeasurementSet", "read_measurements"]

KINDS = ("disc_mode", "assembly_mode", "squeal")

#: Known numeric columns and whether they must be integers.
COLUMNS = {
    "frequency_hz": False,
    "nodal_circles": True,
    "nodal_diameters": True,
    "omega_rad_s": False,
    "friction_coefficient": False,
    "line_pressure_pa": False,
    "level_db": False,
    "sigma_per_s": False,
    "uncertainty_hz": False,
}
_NONNEGATIVE = ("frequency_hz", "nodal_circles", "nodal_diameters", "friction_coefficient", "line_pressure_pa", "uncertainty_hz")


@dataclass(frozen=True)
class MeasurementSet:
    """A parsed measurement file. Numeric columns are float arrays with NaN for "not known".

    Attributes
    ----------
    path : str
    kind : ndarray of str
    line : ndarray of int
        Line number of each row in the file (1-based), for messages.
    columns : dict of str -> ndarray
        Every column of :data:`COLUMNS` (NaN where absent).
    label : ndarray of str
    extra : dict of str -> list of str
        Unknown columns, kept as text.
    """

    path: str
    kind: np.ndarray
    line: np.ndarray
    columns: dict
    label: np.ndarray
    extra: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return self.kind.size

    def __getattr__(self, name):
        cols = self.__dict__.get("columns", {})
        if name in cols:
            return cols[name]
        raise AttributeError(name)

    def select(self, mask) -> "MeasurementSet":
        """Rows where *mask* is true."""
        idx = np.arange(len(self))[mask]
        return MeasurementSet(
            self.path, self.kind[idx], self.line[idx], {k: v[idx] for k, v in self.columns.items()}, self.label[idx],
            {k: [v[i] for i in idx] for k, v in self.extra.items()},
        )

    def of_kind(self, kind: str) -> "MeasurementSet":
        if kind not in KINDS:
            raise MeasurementError(f"unknown kind '{kind}'{nearest(kind, KINDS)}")
        return self.select(self.kind == kind)


def read_measurements(path: str | Path) -> MeasurementSet:
    """Read a measurement CSV (see ``docs`` of the format); refuse anything malformed."""
    p = Path(path)
    text = read_text(p, error=MeasurementError, what="measurements")  # UTF-8; a BOM (spreadsheets write one) is dropped
    lines = [(i + 1, s) for i, s in enumerate(text.splitlines()) if s.strip() and not s.lstrip().startswith("#")]
    if not lines:
        raise MeasurementError(f"{p}: no header line")
    header_line, header_text = lines[0]
    header = [h.strip() for h in next(csv.reader([header_text]))]
    for required in ("kind", "frequency_hz"):
        if required not in header:
            raise MeasurementError(f"{p}:{header_line}: no '{required}' column{nearest(required, header)}")
    if len(set(header)) != len(header):
        raise MeasurementError(f"{p}:{header_line}: a column name appears twice")
    kinds, line_no, labels = [], [], []
    values = {c: [] for c in COLUMNS}
    extra_names = [h for h in header if h not in COLUMNS and h not in ("kind", "label")]
    extra = {c: [] for c in extra_names}
    for lineno, s in lines[1:]:
        cells = [c.strip() for c in next(csv.reader([s]))]
        if len(cells) > len(header):
            raise MeasurementError(f"{p}:{lineno}: {len(cells)} cells but the header has {len(header)} columns")
        cells += [""] * (len(header) - len(cells))
        row = dict(zip(header, cells))
        kind = row["kind"]
        if kind not in KINDS:
            raise MeasurementError(f"{p}:{lineno}: column 'kind': unknown kind '{kind}'{nearest(kind, KINDS)}")
        for col, integer in COLUMNS.items():
            cell = row.get(col, "")
            if cell == "":
                if col == "frequency_hz":
                    raise MeasurementError(f"{p}:{lineno}: column 'frequency_hz' is empty (required)")
                values[col].append(math.nan)
                continue
            try:
                v = float(cell)
            except ValueError:
                raise MeasurementError(f"{p}:{lineno}: column '{col}': '{cell}' is not a number") from None
            if not math.isfinite(v):
                raise MeasurementError(f"{p}:{lineno}: column '{col}': '{cell}' is not finite")
            if col in _NONNEGATIVE and v < 0:
                raise MeasurementError(f"{p}:{lineno}: column '{col}': {cell} is negative")
            if integer and v != int(v):
                raise MeasurementError(f"{p}:{lineno}: column '{col}': {cell} is not a whole number")
            values[col].append(v)
        kinds.append(kind)
        line_no.append(lineno)
        labels.append(row.get("label", ""))
        for c in extra_names:
            extra[c].append(row[c])
    if not kinds:
        raise MeasurementError(f"{p}: no data rows")
    return MeasurementSet(
        str(p), np.array(kinds), np.array(line_no), {c: np.array(v, dtype=float) for c, v in values.items()},
        np.array(labels, dtype=object), extra,
    )

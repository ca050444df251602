"""Measurement noise of the virtual rig and the measurement-set CSV it writes.

A virtual test produces *true* rows (kind, frequency, labels, operating conditions, growth
rate); :func:`observe` turns them into what a test reports: Gaussian frequency scatter with a
stated one-sigma ``uncertainty_hz``, a few modes not identified, mode labels missing on some
rows, and scatter on measured decay/growth rates. All randomness comes from the generator
passed in, so a case is reproducible from its seed.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, replace

import numpy as np

from ...errors import ParameterError

__all__ = ["Row", "Noise", "observe", "to_csv", "CSV_COLUMNS"]

#: Columns written, in this order (the format of docs/measurements.md).
CSV_COLUMNS = ("kind", "frequency_hz", "nodal_circles", "nodal_diameters", "omega_rad_s", "friction_coefficient",
               "line_pressure_pa", "level_db", "sigma_per_s", "uncertainty_hz", "label")


@dataclass(frozen=True)
class Row:
    """One true observation (SI units; frequency in Hz as in the CSV). None: not known."""

    kind: str
    frequency_hz: float
    nodal_circles: int | None = None
    nodal_diameters: int | None = None
    omega_rad_s: float | None = None
    friction_coefficient: float | None = None
    line_pressure_pa: float | None = None
    level_db: float | None = None
    sigma_per_s: float | None = None
    uncertainty_hz: float | None = None
    label: str = ""

    def __post_init__(self):
        if not (math.isfinite(self.frequency_hz) and self.frequency_hz > 0):
            raise ParameterError(f"Row.frequency_hz must be a positive finite number but found {self.frequency_hz}")


@dataclass(frozen=True)
class Noise:
    """What a measurement does to the truth.

    Parameters
    ----------
    scatter : (float, float)
        Range of the relative one-sigma frequency scatter; each case draws one value in it
        (uniformly) and states it per row as ``uncertainty_hz``.
    missing : (int, int)
        Range (inclusive) of the number of rows not identified (dropped at random).
    unlabelled : float
        Probability that a row's mode label (nodal circles and diameters) is missing.
    sigma_relative, sigma_absolute : float
        One-sigma scatter of a measured decay/growth rate: relative part and absolute floor (1/s).
    """

    scatter: tuple = (0.002, 0.005)
    missing: tuple = (0, 2)
    unlabelled: float = 0.2
    sigma_relative: float = 0.05
    sigma_absolute: float = 0.2

    def __post_init__(self):
        lo, hi = self.scatter
        if not 0 <= lo <= hi < 0.1:
            raise ParameterError(f"Noise.scatter must be (low, high) with 0 <= low <= high < 0.1 but found {self.scatter}")
        m0, m1 = self.missing
        if not 0 <= m0 <= m1:
            raise ParameterError(f"Noise.missing must be (low, high) with 0 <= low <= high but found {self.missing}")
        if not 0 <= self.unlabelled <= 1:
            raise ParameterError(f"Noise.unlabelled must lie in [0, 1] but found {self.unlabelled}")

    @classmethod
    def exact(cls) -> "Noise":
        """No scatter, nothing missing, every label kept (for checks of the truth itself)."""
        return cls((0.0, 0.0), (0, 0), 0.0, 0.0, 0.0)


def observe(rows: list[Row], rng: np.random.Generator, noise: Noise, *, keep_labels: bool = True) -> tuple[list[Row], dict]:
    """The measured rows and a summary of what the noise did.

    Rows keep their order except for the ones dropped; squeal rows are never dropped (a squeal
    that happened is always in the log) and keep their stated ``uncertainty_hz`` (a band
    half-width) when they have one.
    """
    s = float(rng.uniform(*noise.scatter))
    droppable = [i for i, r in enumerate(rows) if r.kind != "squeal"]
    n_drop = int(rng.integers(noise.missing[0], noise.missing[1] + 1)) if droppable else 0
    n_drop = min(n_drop, max(len(droppable) - 3, 0))
    drop = set(rng.choice(droppable, size=n_drop, replace=False).tolist()) if n_drop else set()
    out = []
    for i, r in enumerate(rows):
        eps = rng.standard_normal()
        lab = rng.uniform() < noise.unlabelled
        eps_sigma = rng.standard_normal()
        if i in drop:
            continue
        f = r.frequency_hz * (1.0 + s * eps)
        u = r.uncertainty_hz if r.uncertainty_hz is not None else s * r.frequency_hz
        sig = r.sigma_per_s
        if sig is not None:
            sig = sig + (noise.sigma_relative * abs(sig) + noise.sigma_absolute) * eps_sigma
        changes = dict(frequency_hz=f, uncertainty_hz=u, sigma_per_s=sig)
        if lab or not keep_labels:
            changes.update(nodal_circles=None, nodal_diameters=None)
        out.append(replace(r, **changes))
    return out, {"scatter": s, "dropped": len(drop)}


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, str):
        return v
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    v = float(v)
    if v == 0:
        return "0"
    return f"{v:.6g}" if abs(v) < 1e4 or v != int(v) else f"{v:.8g}"


def to_csv(rows: list[Row], comments: list[str] = ()) -> str:
    """The measurement-set CSV text of *rows* (only the columns some row fills, plus kind/frequency)."""
    used = [c for c in CSV_COLUMNS if c in ("kind", "frequency_hz") or any(getattr(r, c) not in (None, "") for r in rows)]
    buf = io.StringIO()
    for c in comments:
        buf.write(f"# {c}\n")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(used)
    for r in rows:
        w.writerow([_cell(getattr(r, c)) for c in used])
    return buf.getvalue()

"""Tuning the disc model to measured disc frequencies (paper section 5, step 2).

The paper's tuning parameters are the two inner-edge spring constants and an equivalent plate
thickness. We fit them by bounded least squares on relative frequency residuals, with the
stiffnesses on a log scale (they span decades) and several starting points (the problem has
valleys: a soft translational spring can be traded against a soft rotational one). Standard
errors come from the Jacobian at the optimum: cov = s^2 (J^T J)^-1 with s^2 = RSS / (m - p).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from ..disc import AnnularPlate, InnerEdge
from ..errors import MeasurementError, ParameterError
from ..measurements import MeasurementSet

__all__ = ["DiscFit", "ResidualRow", "fit_disc", "disc_residuals"]

#: Default bounds: log10 k_w (N/m^2), log10 k_phi (N/rad), thickness factor h/h0.
DEFAULT_BOUNDS = {"log10_translational_stiffness": (4.0, 14.0), "log10_rotational_stiffness": (0.0, 11.0), "thickness_factor": (0.5, 1.5)}


@dataclass(frozen=True)
class ResidualRow:
    """One measured mode against the model: frequencies in Hz, residual relative."""

    line: int
    label: str
    k: int
    l: int
    measured_hz: float
    model_hz: float

    @property
    def residual(self) -> float:
        """(model - measured) / measured."""
        return self.model_hz / self.measured_hz - 1.0


@dataclass(frozen=True)
class DiscFit:
    """Result of :func:`fit_disc`.

    Attributes
    ----------
    plate : AnnularPlate
        The tuned plate.
    values : dict
        ``translational_stiffness`` (N/m^2), ``rotational_stiffness`` (N/rad), ``thickness`` (m).
    std_errors : dict
        One standard error of each value (same units); NaN where not identifiable.
    log10_std_errors : dict
        Standard errors of log10 of the stiffnesses (decades).
    at_bound : tuple of str
        Parameters that ended on a bound (their standard errors are not meaningful).
    rows : tuple of ResidualRow
    rms : float
        RMS relative residual.
    """

    plate: AnnularPlate
    values: dict
    std_errors: dict
    log10_std_errors: dict
    at_bound: tuple
    rows: tuple
    rms: float

    @property
    def max_abs_residual(self) -> float:
        return max(abs(r.residual) for r in self.rows)


def _disc_rows(measurements: MeasurementSet):
    disc = measurements.of_kind("disc_mode")
    if len(disc) == 0:
        raise MeasurementError(f"{measurements.path}: no disc_mode rows to fit")
    for col in ("nodal_circles", "nodal_diameters"):
        missing = np.isnan(disc.columns[col])
        if missing.any():
            line = int(disc.line[np.argmax(missing)])
            raise MeasurementError(f"{measurements.path}:{line}: column '{col}' is empty; the disc fit needs labelled modes")
    return disc


def _plate_at(plate: AnnularPlate, x: np.ndarray) -> AnnularPlate:
    return dataclasses.replace(
        plate, edge=InnerEdge(10.0 ** x[0], 10.0 ** x[1]), thickness=plate.thickness * x[2]
    )


def _model_hz(plate: AnnularPlate, k: np.ndarray, l: np.ndarray) -> np.ndarray:
    modes = plate.modes(nodal_circles=sorted(set(k.tolist())), max_nodal_diameters=int(l.max()))
    table = {(int(kk), abs(int(ll))): f for kk, ll, f in zip(modes.k, modes.l, modes.frequency_hz)}
    return np.array([table[(int(kk), int(ll))] for kk, ll in zip(k, l)])


def disc_residuals(plate: AnnularPlate, measurements: MeasurementSet) -> tuple[ResidualRow, ...]:
    """Residual of every labelled disc mode of *measurements* for *plate* (no fitting)."""
    disc = _disc_rows(measurements)
    k = disc.nodal_circles.astype(int)
    l = disc.nodal_diameters.astype(int)
    f = _model_hz(plate, k, l)
    return tuple(
        ResidualRow(int(disc.line[i]), str(disc.label[i]), int(k[i]), int(l[i]), float(disc.frequency_hz[i]), float(f[i]))
        for i in range(len(disc))
    )


def fit_disc(
    plate: AnnularPlate,
    measurements: MeasurementSet,
    *,
    bounds: dict | None = None,
    starts: int = 3,
    progress: Callable[[int, int], None] | None = None,
) -> DiscFit:
    """Fit k_w, k_phi and an equivalent thickness of *plate* to the ``disc_mode`` rows.

    Parameters
    ----------
    plate : AnnularPlate
        Supplies a, b, E, nu, rho and the reference thickness h0.
    measurements : MeasurementSet
        Rows of kind ``disc_mode`` with ``nodal_circles`` and ``nodal_diameters``.
    bounds : dict, optional
        Overrides of :data:`DEFAULT_BOUNDS`.
    starts : int
        Starting points per stiffness axis (a starts x starts grid in log k).
    progress : callable, optional
        Called as ``progress(done, total)`` after each start.

    Returns
    -------
    DiscFit
    """
    b = dict(DEFAULT_BOUNDS)
    for name, value in (bounds or {}).items():
        if name not in b:
            raise ParameterError(f"unknown bound '{name}'; valid: {list(b)}")
        b[name] = tuple(float(v) for v in value)
    lo = np.array([b[n][0] for n in DEFAULT_BOUNDS])
    hi = np.array([b[n][1] for n in DEFAULT_BOUNDS])
    if np.any(lo >= hi):
        raise ParameterError(f"bounds must have low < high but found {b}")
    disc = _disc_rows(measurements)
    k = disc.nodal_circles.astype(int)
    l = disc.nodal_diameters.astype(int)
    fm = disc.frequency_hz
    distinct = len(set(zip(k.tolist(), np.abs(l).tolist())))
    if distinct < len(DEFAULT_BOUNDS):  # fewer equations than unknowns: no unique fit, no standard errors
        raise MeasurementError(f"{measurements.path}: {len(disc)} disc_mode row(s) of {distinct} distinct mode(s) "
                               f"(k, |l|) for {len(DEFAULT_BOUNDS)} parameters ({', '.join(DEFAULT_BOUNDS)}); "
                               f"the fit needs at least {len(DEFAULT_BOUNDS)} distinct labelled modes")

    def residual(x):
        try:
            return _model_hz(_plate_at(plate, x), k, l) / fm - 1.0
        except ParameterError:
            return np.full(fm.size, 10.0)

    grid = [np.linspace(lo[i] + 0.15 * (hi[i] - lo[i]), hi[i] - 0.15 * (hi[i] - lo[i]), starts) for i in range(2)]
    best = None
    total = starts * starts
    for done, (x0, x1) in enumerate(itertools.product(*grid), start=1):
        res = scipy.optimize.least_squares(
            residual, np.array([x0, x1, 1.0]), bounds=(lo, hi), x_scale=np.array([1.0, 1.0, 0.05]), diff_step=1e-6,
            xtol=1e-10, ftol=1e-12, max_nfev=200,
        )
        if best is None or res.cost < best.cost:
            best = res
        if progress:
            progress(done, total)
    x = best.x
    m, p = fm.size, x.size
    J = best.jac
    dof = m - p
    s2 = 2.0 * best.cost / dof if dof > 0 else math.nan
    try:
        cov = s2 * np.linalg.inv(J.T @ J)
        se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    except np.linalg.LinAlgError:
        se = np.full(p, math.nan)
    tol = 1e-6 * (hi - lo)
    at_bound = tuple(n for n, xi, a, c in zip(DEFAULT_BOUNDS, x, lo, hi) if xi - a < tol[0] or c - xi < tol[0])
    fitted = _plate_at(plate, x)
    values = {
        "translational_stiffness": fitted.edge.translational_stiffness,
        "rotational_stiffness": fitted.edge.rotational_stiffness,
        "thickness": fitted.thickness,
    }
    ln10 = math.log(10.0)
    std = {
        "translational_stiffness": values["translational_stiffness"] * ln10 * se[0],
        "rotational_stiffness": values["rotational_stiffness"] * ln10 * se[1],
        "thickness": plate.thickness * se[2],
    }
    for i, name in enumerate(DEFAULT_BOUNDS):
        if name in at_bound:  # the curvature at a bound says nothing about the uncertainty
            std[("translational_stiffness", "rotational_stiffness", "thickness")[i]] = math.nan
            se[i] = math.nan
    rows = disc_residuals(fitted, measurements)
    rms = math.sqrt(np.mean([r.residual**2 for r in rows]))
    return DiscFit(fitted, values, std, {"translational_stiffness": se[0], "rotational_stiffness": se[1]}, at_bound, rows, rms)

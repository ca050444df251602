"""Fit a few parameters of a :class:`~squeal.disc.axisymmetric.TopHatDisc` to measured or reference frequencies.

The default target is Table I of the paper (FE columns: the paper's finite-element model of
the real disc), the modes (0, l), l = 0..9, each diametral pair replaced by its mean. The
model frequency of (0, l) is the lowest out-of-plane mode of family l. The relative errors
``(f_model - f_target) / f_target`` are minimised by :func:`scipy.optimize.least_squares`
over parameters scaled by their initial values (stiffnesses of the hub support in log10).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from ..errors import ParameterError, nearest
from .axisymmetric import HubSupport, TopHatDisc

__all__ = ["TABLE1_FE_HZ", "DiscFit", "fit_top_hat", "out_of_plane_frequencies", "table1_disc"]

#: Table I of the paper, FE columns (Hz), mean of each split pair: {l: f} for the modes (0, l).
TABLE1_FE_HZ = {
    0: 1146.0, 1: (738.0 + 751.0) / 2, 2: (1196.0 + 1202.0) / 2, 3: (2608.0 + 2610.0) / 2,
    4: (4220.0 + 4226.0) / 2, 5: (5904.0 + 5910.0) / 2, 6: (7651.0 + 7653.0) / 2, 7: (9439.0 + 9442.0) / 2,
    8: (11270.0 + 11275.0) / 2, 9: (13145.0 + 13153.0) / 2,
}

_SUPPORT = {"support_axial": ("axial",), "support_radial": ("radial",), "support_tangential": ("tangential",),
            "hub_stiffness": ("axial", "radial", "tangential")}
_GEOMETRY = tuple(f.name for f in dataclasses.fields(TopHatDisc) if f.name not in ("support", "damping_ratio"))
PARAMETERS = _GEOMETRY + tuple(_SUPPORT)


def _get(disc: TopHatDisc, name: str) -> float:
    if name in _SUPPORT:
        return float(getattr(disc.support, _SUPPORT[name][0]))
    if name == "hat_radius":
        return float(disc.wall_inner_radius)
    return float(getattr(disc, name))


def _with(disc: TopHatDisc, values: dict) -> TopHatDisc:
    geo = {k: v for k, v in values.items() if k not in _SUPPORT}
    sup = {}
    for k, v in values.items():
        for comp in _SUPPORT.get(k, ()):
            sup[comp] = v
    if sup:
        geo["support"] = dataclasses.replace(disc.support, **sup)
    return dataclasses.replace(disc, **geo)


def out_of_plane_frequencies(disc: TopHatDisc, families, element_size: float | None = None) -> np.ndarray:
    """Frequency (Hz) of the lowest out-of-plane mode of each family l in *families*."""
    mesh = disc.mesh(element_size)
    ops = mesh.operators(disc)
    out = []
    for n in families:
        count = 4
        while True:
            w2, X = ops.family(int(n), count, None)
            kinds = ops.classify(X)
            hit = np.flatnonzero((kinds == "out_of_plane") & (w2 > 0))
            if hit.size or count >= 32:
                break
            count *= 2
        if not hit.size:
            raise ParameterError(f"no out-of-plane mode among the lowest {count} of family l = {n}")
        out.append(math.sqrt(w2[hit[0]]) / (2 * math.pi))
    return np.array(out)


@dataclass(frozen=True)
class DiscFit:
    """Result of :func:`fit_top_hat`.

    Attributes
    ----------
    disc : TopHatDisc
        The disc with the fitted parameters.
    parameters : tuple of str
    values, standard_errors : ndarray
        Fitted values (SI) and their standard errors from the Jacobian at the solution,
        ``s^2 (J^T J)^-1`` with ``s^2`` the residual variance (nan with no degree of freedom).
    families : ndarray of int
        l of each target mode (0, l).
    target_hz, model_hz : ndarray
    residuals : ndarray
        Relative errors (f_model - f_target) / f_target.
    rms, initial_rms : float
        RMS of the relative errors at the solution and at the start.
    nfev : int
    message : str
    """

    disc: TopHatDisc
    parameters: tuple
    values: np.ndarray
    standard_errors: np.ndarray
    families: np.ndarray
    target_hz: np.ndarray
    model_hz: np.ndarray
    residuals: np.ndarray
    rms: float
    initial_rms: float
    nfev: int
    message: str

    def __post_init__(self):
        p, m = len(self.parameters), len(self.families)
        for name, n in (("values", p), ("standard_errors", p), ("target_hz", m), ("model_hz", m), ("residuals", m)):
            if np.shape(getattr(self, name)) != (n,):
                raise ParameterError(f"{name}: expected ({n},) but found {np.shape(getattr(self, name))}")

    def table(self) -> str:
        """Mode-by-mode text table: (k,l), model Hz, target Hz, error %."""
        lines = ["mode     model_hz   target_hz   error_%"]
        for l, fm, ft, e in zip(self.families, self.model_hz, self.target_hz, self.residuals):
            lines.append(f"(0,{l:<2d})  {fm:9.1f}  {ft:9.1f}  {100 * e:+8.2f}")
        lines.append(f"RMS {100 * self.rms:.2f} % (start {100 * self.initial_rms:.2f} %)")
        for name, v, s in zip(self.parameters, self.values, self.standard_errors):
            lines.append(f"{name} = {v:.6g} +- {s:.2g}")
        return "\n".join(lines)


def fit_top_hat(target: dict | None = None, parameters=("ring_inner_radius", "hat_height", "hat_wall_thickness", "youngs_modulus"),
                bounds: dict | None = None, initial: TopHatDisc | None = None, element_size: float | None = None,
                max_nfev: int = 60) -> DiscFit:
    """Least-squares fit of disc parameters to the frequencies of the modes (0, l).

    Parameters
    ----------
    target : dict, optional
        {l: frequency in Hz} of the lowest out-of-plane mode of family l; default
        :data:`TABLE1_FE_HZ`.
    parameters : sequence of str
        Names of :class:`TopHatDisc` fields (SI) or hub springs ``support_axial``,
        ``support_radial``, ``support_tangential``, ``hub_stiffness`` (all three; N/m^2).
        Springs must start finite and positive (fitted in log10).
    bounds : dict, optional
        {name: (low, high)} in SI; default 0.7..1.3 times the start for geometry and moduli,
        1e-3..1e3 times for springs.
    initial : TopHatDisc, optional
        Starting disc (default :class:`TopHatDisc()`).
    element_size : float, optional
        Mesh size of every evaluation (see :meth:`TopHatDisc.mesh`).
    max_nfev : int
        Most model evaluations of the optimiser.
    """
    target = dict(TABLE1_FE_HZ if target is None else target)
    if not target:
        raise ParameterError("target must name at least one family")
    families = np.array(sorted(int(l) for l in target), dtype=int)
    if np.any(families < 0):
        raise ParameterError(f"target: families l must be >= 0 but found {families.tolist()}")
    f_target = np.array([float(target[l]) for l in families])
    if np.any(~np.isfinite(f_target)) or np.any(f_target <= 0):
        raise ParameterError("target: frequencies must be finite and > 0 Hz")
    disc0 = TopHatDisc() if initial is None else initial
    names = tuple(parameters)
    if not names:
        raise ParameterError("parameters must name at least one parameter")
    for nm in names:
        if nm not in PARAMETERS:
            raise ParameterError(f"parameters: unknown '{nm}'{nearest(nm, PARAMETERS)}")
    if len(set(names)) != len(names):
        raise ParameterError(f"parameters: duplicate names in {names}")
    start = np.array([_get(disc0, nm) for nm in names])
    logs = np.array([nm in _SUPPORT for nm in names])
    if np.any(logs & ~(np.isfinite(start) & (start > 0))):
        raise ParameterError("a fitted hub spring must start finite and > 0 (set initial.support)")
    bounds = {} if bounds is None else dict(bounds)
    for nm in bounds:
        if nm not in names:
            raise ParameterError(f"bounds: '{nm}' is not a fitted parameter{nearest(nm, names)}")
    lo, hi = np.empty(len(names)), np.empty(len(names))
    for i, nm in enumerate(names):
        default = (1e-3 * start[i], 1e3 * start[i]) if logs[i] else (0.7 * start[i], 1.3 * start[i])
        lo[i], hi[i] = bounds.get(nm, default)
        if not lo[i] < start[i] < hi[i]:
            raise ParameterError(f"bounds of {nm}: the start {start[i]:.6g} must lie inside ({lo[i]:.6g}, {hi[i]:.6g})")

    def to_phys(x):
        return np.where(logs, 10.0 ** (x * 1.0) * start, x * start)

    def to_x(v):
        return np.where(logs, np.log10(v / start), v / start)

    def residuals(x):
        try:
            disc = _with(disc0, dict(zip(names, to_phys(x))))
        except ParameterError:
            # a step into an invalid geometry (e.g. the hat wall off the ring when both radii
            # are fitted): 100 % errors, so the trust region shrinks back into the valid set
            return np.ones(len(families))
        return out_of_plane_frequencies(disc, families, element_size) / f_target - 1.0

    x0 = to_x(start)
    r0 = residuals(x0)
    res = scipy.optimize.least_squares(residuals, x0, bounds=(to_x(lo), to_x(hi)), max_nfev=max_nfev,
                                       diff_step=1e-4, x_scale=1.0)
    values = to_phys(res.x)
    # standard errors in SI: the Jacobian w.r.t. x, chained through dv/dx
    dvdx = np.where(logs, values * math.log(10.0), start)
    dof = len(families) - len(names)
    if dof > 0:
        s2 = float(res.fun @ res.fun) / dof
        try:
            cov_x = s2 * np.linalg.inv(res.jac.T @ res.jac)
            se = np.sqrt(np.abs(np.diag(cov_x))) * np.abs(dvdx)
        except np.linalg.LinAlgError:
            se = np.full(len(names), np.nan)
    else:
        se = np.full(len(names), np.nan)
    disc = _with(disc0, dict(zip(names, values)))
    f_model = f_target * (1.0 + res.fun)
    return DiscFit(disc, names, values, se, families, f_target, f_model, np.asarray(res.fun),
                   float(np.sqrt(np.mean(res.fun**2))), float(np.sqrt(np.mean(r0**2))), int(res.nfev), str(res.message))


def table1_disc() -> TopHatDisc:
    """A top-hat disc fitted to :data:`TABLE1_FE_HZ` (over l = 0..9 on 3 mm elements; its error: README).

    Result of :func:`fit_top_hat` over ring inner radius, ring thickness, hat height, hat wall
    thickness and inner radius, flange thickness, E and the hub springs (all three equal),
    started from a clamped fit of the default disc with the bolt circle at 35.7 mm; rounded
    to 4 digits. The ring keeps nearly the paper's thickness (12.24 mm) and modulus
    (1.285e11 Pa); the fit is not unique (the parameters are strongly correlated).
    """
    hub = 5.892e10
    return TopHatDisc(ring_inner_radius=0.08743, ring_outer_radius=0.133, ring_thickness=0.01224, hat_height=0.02057,
                      hat_wall_thickness=0.01157, hat_radius=0.08753, flange_inner_radius=0.0325, flange_thickness=0.0150,
                      bolt_circle_radius=0.03566, youngs_modulus=1.2851e11, poissons_ratio=0.211, density=7200.0,
                      support=HubSupport(hub, hub, hub))

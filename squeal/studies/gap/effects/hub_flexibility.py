"""``hub_flexibility``: an elastic inner edge of the disc, both springs (k_phi rotational, k_w translational), on disc and brake rows.

Disc level: the inner edge rests on distributed springs per metre of edge, rotational k_phi
(N/rad) and translational k_w (N/m^2), the two springs of :class:`~squeal.disc.InnerEdge` (the
paper's step 2 tunes both); absent: clamped (both rigid). Both are fitted on log10 scales
(k_phi in [1e3, 1e10] N/rad, k_w in [1e7, 1e14] N/m^2), and either may stay rigid: the fit tries
k_phi alone, k_w alone and both (:attr:`~.base.Effect.select` ``"subsets"``), each spring
absent held at its upper bound (the rigid edge), and keeps the subset with the lowest AICc
(a second spring must lower it by more than 2). The frequencies are the base (Bessel) ones
times the ratio elastic/clamped of the radial finite elements
(:mod:`squeal.studies.gap.discfreq`): with k_w rigid on 0.25-decade steps of k_phi, with both
springs on a 0.25 x 0.25-decade table (radial elements 12 + n, used as ratios to the same mesh
clamped), each interpolated by cubic splines in the log10 values (the upper grid value of each
axis is the rigid spring itself); the worst interpolation error of log f over both ranges,
measured against the converged radial FE at 30 random spring pairs, is 1.3e-4.

What it represents: any axisymmetric elastic support of the inner edge (a bolted hat, a soft
hub, a test fixture), which lowers the low nodal-diameter families most (k_w the (0,0) and (0,1)
modes above all, k_phi (0,0)-(0,2)). What it cannot: a support that varies around the edge
(bolts: that splits doublets, see :mod:`.disc_asymmetry`), a hub mass, or a hat that adds its own
modes.

Brake level (assembly-mode and squeal rows, through a disc variant of the brake,
:meth:`~squeal.studies.gap.model.GapModel.variant`): k_phi only (k_w stays rigid: a second
spring would need a two-dimensional brake table); the plate with ``InnerEdge(inf, k_phi)``
(the brake change ``disc_rotational_stiffness``, N/rad). Its brake table (12 values of
log10 k_phi) is spaced evenly in the change of the disc's own frequencies (radial FE, cheap):
dense where the edge stiffness matters (1e4-1e7 N/rad on the paper's disc), sparse where the
edge is effectively clamped or pinned; the upper bound is the clamped edge itself.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.interpolate import CubicSpline, RectBivariateSpline

from ....disc import InnerEdge
from ..discfreq import family_frequencies
from .base import ALL_KINDS, Effect, Parameter

__all__ = ["HubFlexibility", "EFFECT"]

_KW_GRID = 29  # points of the k_w axis of the two-spring table (0.25 decades)
_KPHI_GRID_2D = 29  # points of the k_phi axis of the two-spring table
#: Radial elements of the two-spring table, 12 + n for order n: as ratios to the same mesh clamped, within
#: 1.3e-4 of the converged ratios over both ranges (measured worst over 40 random spring pairs, n = 0..13).
_ELEMENTS_2D = 12


class HubFlexibility(Effect):
    """The elastic inner edge, two springs (see the module docstring)."""

    rank = 1
    change = "disc_rotational_stiffness"
    swaps_disc = True
    select = "subsets"
    brake_index = 0

    def candidates(self, ctx) -> tuple:
        """Both springs on disc modal tests; k_phi only when the data hold brake rows (a one-dimensional brake table)."""
        return (0,) if ctx.has_brake else (0, 1)

    def disc_terms(self, ctx, x):
        x = np.atleast_1d(x)
        kw_rigid = x.size < 2 or x[1] >= self.parameters[1].bounds_x[1]
        if kw_rigid:
            return _hub_table(ctx, self)(float(x[0])), None
        return _hub_table_2d(ctx, self)(float(x[0]), float(x[1])), None

    def brake_changes(self, ctx, x) -> dict:
        # the upper bound is the clamped edge (as in the disc table)
        x0 = float(np.atleast_1d(x)[0])
        return {} if x0 >= self.parameters[0].bounds_x[1] else {self.change: self.parameters[0].from_x(x0)}

    def vary_plate(self, plate, value: float):
        """The plate with the inner edge ``InnerEdge(inf, k_phi)``, k_phi = *value* (N/rad)."""
        return dataclasses.replace(plate, edge=InnerEdge(math.inf, float(value)))

    def table_grid(self, ctx, n: int) -> np.ndarray:
        return _hub_brake_grid(ctx, self, n)

    def used_note(self, used: tuple) -> str:
        if not used:
            return "both springs rigid"
        rigid = [p.name for p in self.parameters if p.name not in used]
        return "elastic: " + ", ".join(used) + (f"; rigid: {', '.join(rigid)}" if rigid else "")


EFFECT = HubFlexibility(
    "hub_flexibility", "disc",
    (Parameter("rotational_stiffness", "N/rad", 1e3, 1e10, math.inf, log=True),
     Parameter("translational_stiffness", "N/m^2", 1e7, 1e14, math.inf, log=True)),
    ALL_KINDS, "elastic inner boundary (rotational and translational edge springs k_phi, k_w)", grid=29, brake_grid=12)


def _hub_brake_grid(ctx, eff: Effect, n: int) -> np.ndarray:
    """*n* values of log10 k_phi for the brake table of ``hub_flexibility``, evenly spaced in the disc's response.

    The measure is the largest change of log f over the brake's disc modes (every family
    |l| <= ``max_nodal_diameters``, k in ``nodal_circles``; radial finite elements of
    :mod:`squeal.studies.gap.discfreq`) along a fine grid, plus 15 % of it spread uniformly over the range
    (so that where the disc hardly changes, points are still placed). The upper bound is the
    clamped edge.
    """
    def build():
        plate = ctx.model.plate
        d = ctx.model.cfg["disc"]
        lo, hi = eff.parameters[0].bounds_x
        fine = np.linspace(lo, hi, 4 * (n - 1) + 1)
        count = int(max(d["nodal_circles"])) + 1
        logf = np.array([np.concatenate([
            np.log(family_frequencies(plate, m, count, translational_stiffness=math.inf,
                                      rotational_stiffness=math.inf if j == fine.size - 1 else 10.0 ** x))
            for m in range(int(d["max_nodal_diameters"]) + 1)]) for j, x in enumerate(fine)])
        step = np.max(np.abs(np.diff(logf, axis=0)), axis=1)
        arc = np.concatenate([[0.0], np.cumsum(step)])
        arc = arc + 0.15 * max(arc[-1], 1e-12) * (fine - lo) / (hi - lo)
        return np.interp(np.linspace(0.0, arc[-1], n), arc, fine)

    return ctx.cached(("hub_brake_grid", n, tuple(eff.parameters[0].bounds_x)), build)


def _family_table(model, n: int, count: int, kp_axis: np.ndarray, kw_axis: np.ndarray, elements: int | None = None) -> np.ndarray:
    """log(f / f_clamped) of the lowest *count* modes of family *n* on the (k_phi, k_w) grid (last value of each axis: rigid)."""
    def build():
        plate = model.plate
        base = family_frequencies(plate, n, count, translational_stiffness=math.inf, rotational_stiffness=math.inf,
                                  elements=elements)
        out = np.empty((kp_axis.size, kw_axis.size, count))
        for i, xp in enumerate(kp_axis):
            kp = math.inf if i == kp_axis.size - 1 else 10.0 ** xp
            for j, xw in enumerate(kw_axis):
                kw = math.inf if j == kw_axis.size - 1 else 10.0 ** xw
                out[i, j] = np.log(family_frequencies(plate, n, count, translational_stiffness=kw, rotational_stiffness=kp,
                                                      elements=elements) / base)
        return out

    return model.cached(("hub_family", n, count, tuple(kp_axis), tuple(kw_axis), elements), build)


def _hub_table(ctx, eff: Effect):
    """The disc-mode frequency factors as a function of log10 k_phi, k_w rigid (a cubic spline, cached per context)."""
    def build():
        lo, hi = eff.parameters[0].bounds_x
        xs = np.linspace(lo, hi, eff.grid)
        count = int(ctx.disc_k.max()) + 1
        kw_rigid = np.array([eff.parameters[1].bounds_x[1]])
        fam = {int(n): _family_table(ctx.model, int(n), count, xs, kw_rigid)[:, 0, :] for n in np.unique(ctx.disc_n)}
        Y = np.array([[fam[int(n)][g, int(k)] for k, n in zip(ctx.disc_k, ctx.disc_n)] for g in range(xs.size)])
        spline = CubicSpline(xs, Y, axis=0)
        return lambda x: np.exp(spline(float(np.clip(x, lo, hi))))

    return ctx.cached(("hub", eff.grid, tuple(eff.parameters[0].bounds_x)), build)


def _hub_table_2d(ctx, eff: Effect):
    """The factors as a function of (log10 k_phi, log10 k_w): bicubic splines per mode over the two-spring table."""
    def build():
        (plo, phi), (wlo, whi) = eff.parameters[0].bounds_x, eff.parameters[1].bounds_x
        xp, xw = np.linspace(plo, phi, _KPHI_GRID_2D), np.linspace(wlo, whi, _KW_GRID)
        count = int(ctx.disc_k.max()) + 1
        fam = {int(n): _family_table(ctx.model, int(n), count, xp, xw, _ELEMENTS_2D + int(n)) for n in np.unique(ctx.disc_n)}
        splines = {(int(n), k): RectBivariateSpline(xp, xw, fam[int(n)][:, :, k]) for n in fam for k in range(count)}
        keys = [(int(n), int(k)) for k, n in zip(ctx.disc_k, ctx.disc_n)]

        def factors(a, b):
            a, b = float(np.clip(a, plo, phi)), float(np.clip(b, wlo, whi))
            return np.exp(np.array([splines[key](a, b)[0, 0] for key in keys]))

        return factors

    return ctx.cached(("hub2", tuple(eff.parameters[0].bounds_x), tuple(eff.parameters[1].bounds_x)), build)

"""``hub_flexibility``: an elastic inner edge of the disc (rotational stiffness k_phi), on disc and brake rows.

Disc level: the elastic inner edge has rotational stiffness k_phi (N/rad per metre of edge, the
k_phi of :class:`~squeal.disc.InnerEdge`; translation kept rigid); absent: clamped. The
frequencies are the base (Bessel) ones times the ratio soft/clamped of the radial finite
elements (:mod:`squeal.studies.gap.discfreq`), tabulated on 0.25-decade steps and interpolated by a
cubic spline in log10 k_phi (interpolation error of log f below 2e-5 on the paper's disc).

Brake level (assembly-mode and squeal rows, through a disc variant of the brake,
:meth:`~squeal.studies.gap.model.GapModel.variant`): the plate with ``InnerEdge(inf, k_phi)``
(the brake change ``disc_rotational_stiffness``, N/rad). Its brake table (12 values of
log10 k_phi) is spaced evenly in the change of the disc's own frequencies (radial FE, cheap):
dense where the edge stiffness matters (1e4-1e7 N/rad on the paper's disc), sparse where the
edge is effectively clamped or pinned; the upper bound is the clamped edge itself.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.interpolate import CubicSpline

from ....disc import InnerEdge
from ..discfreq import family_frequencies
from .base import ALL_KINDS, Effect, Parameter

__all__ = ["HubFlexibility", "EFFECT"]


class HubFlexibility(Effect):
    """The elastic inner edge (see the module docstring)."""

    rank = 1
    change = "disc_rotational_stiffness"
    swaps_disc = True

    def disc_terms(self, ctx, x: float):
        return _hub_table(ctx, self)(x), None

    def brake_changes(self, ctx, x: float) -> dict:
        # the upper bound is the clamped edge (as in the disc table)
        return {} if x >= self.parameter.bounds_x[1] else {self.change: self.parameter.from_x(x)}

    def vary_plate(self, plate, value: float):
        """The plate with the inner edge ``InnerEdge(inf, k_phi)``, k_phi = *value* (N/rad)."""
        return dataclasses.replace(plate, edge=InnerEdge(math.inf, float(value)))

    def table_grid(self, ctx, n: int) -> np.ndarray:
        return _hub_brake_grid(ctx, self, n)


EFFECT = HubFlexibility("hub_flexibility", "disc", Parameter("rotational_stiffness", "N/rad", 1e3, 1e10, math.inf, log=True),
                        ALL_KINDS, "elastic inner boundary (rotational edge stiffness k_phi)", grid=29, brake_grid=12)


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
        lo, hi = eff.parameter.bounds_x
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

    return ctx.cached(("hub_brake_grid", n, eff.parameter.bounds_x), build)


def _hub_table(ctx, eff: Effect):
    """The disc-mode frequency factors as a function of log10 k_phi (a cubic spline over the table, cached per context)."""
    def build():
        plate = ctx.model.plate
        lo, hi = eff.parameter.bounds_x
        xs = np.linspace(lo, hi, eff.grid)
        ns = np.unique(ctx.disc_n)
        count = int(ctx.disc_k.max()) + 1
        base = {n: family_frequencies(plate, int(n), count, translational_stiffness=math.inf,
                                      rotational_stiffness=math.inf) for n in ns}
        Y = np.empty((xs.size, ctx.disc_k.size))
        for g, x in enumerate(xs):
            kp = math.inf if g == xs.size - 1 else 10.0 ** x  # the upper bound is the clamped (absent) edge
            fam = {n: family_frequencies(plate, int(n), count, translational_stiffness=math.inf, rotational_stiffness=kp)
                   for n in ns}
            Y[g] = [np.log(fam[n][k] / base[n][k]) for k, n in zip(ctx.disc_k, ctx.disc_n)]
        spline = CubicSpline(xs, Y, axis=0)
        return lambda x: np.exp(spline(float(np.clip(x, lo, hi))))

    return ctx.cached(("hub", eff.grid, eff.parameter.bounds_x), build)


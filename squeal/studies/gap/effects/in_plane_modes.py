"""``in_plane_modes``: the in-plane (membrane) modes of the annulus join the predictions, on disc and brake rows.

Disc level: the in-plane modes of the annulus (:class:`~squeal.disc.inplane.InPlaneDisc`, clamped
in-plane inner edge) join the predictions, their frequencies scaled by c in [0.85, 1.15]; absent:
no in-plane modes.

Brake level (assembly-mode and squeal rows, through a disc variant of the brake,
:meth:`~squeal.studies.gap.model.GapModel.variant`): the plate's modes plus the in-plane modes
(same k and l as the configured disc) at frequencies times c (the brake change
``disc_in_plane_factor``; 7 table values), stacked by :class:`~squeal.disc.CombinedModes`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ....disc.inplane import InPlaneDisc
from ..data import Predictions
from .base import ALL_KINDS, Effect, Parameter

__all__ = ["InPlaneModes", "EFFECT"]


class InPlaneModes(Effect):
    """The annulus' in-plane modes, frequencies scaled (see the module docstring)."""

    rank = 3
    change = "disc_in_plane_factor"
    swaps_disc = True

    def disc_terms(self, ctx, x):
        base = _in_plane(ctx)
        return None, base.with_frequencies(base.frequency_hz * float(x[0]))

    def extra_modes(self, plate, value: float, nodal_circles, max_nodal_diameters: int):
        """The in-plane modes of *plate* (same k and l) at frequencies times c = *value*."""
        ip = InPlaneDisc.from_plate(plate).modes(nodal_circles=nodal_circles, max_nodal_diameters=max_nodal_diameters)
        return dataclasses.replace(ip, omega=float(value) * ip.omega)


EFFECT = InPlaneModes("in_plane_modes", "disc", Parameter("in_plane_frequency_factor", "1", 0.85, 1.15, None),
                      ALL_KINDS, "in-plane modes of the annulus added", brake_grid=7)


def _in_plane(ctx) -> Predictions:
    """The in-plane modes of the annulus below 1.4 times the highest disc observation, as disc predictions (cached)."""
    def build():
        disc = InPlaneDisc.from_plate(ctx.model.plate)
        # a mode scaled by at most 1.15 pairs within the 15 % cap only below 1.15 / 0.85 of the top observation
        top = 2 * math.pi * 1.4 * ctx.disc_fmax
        f, k, l = [], [], []
        for n in range(min(int(ctx.disc_n.max()) + 2, 30) + 1):
            count = 3
            while True:
                omega = disc.family(n, count)[0]
                if omega[-1] >= top or count >= 12:
                    break
                count += 3
            for kk, w in enumerate(omega):
                if w < top:
                    for ll in ((0,) if n == 0 else (-n, n)):
                        f.append(w / (2 * math.pi))
                        k.append(kk)
                        l.append(ll)
            if omega[0] >= top:
                break
        n = len(f)
        index = {(kk, ll): i for i, (kk, ll) in enumerate(zip(k, l))}
        partner = np.array([index.get((kk, -ll), -1) if ll != 0 else -1 for kk, ll in zip(k, l)], dtype=int)
        ll = np.abs(np.array(l, dtype=float))
        return Predictions(np.array(f, float), np.full(n, "disc_mode", dtype=object), np.full(n, np.nan), ll,
                           np.full(n, ctx.disc_condition), np.full(n, np.nan), partner, np.full(n, "in_plane", dtype=object),
                           ll, np.full(n, "disc_in_plane", dtype=object))

    return ctx.cached("in_plane", build)

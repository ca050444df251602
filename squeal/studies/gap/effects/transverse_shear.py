"""``transverse_shear``: a thick disc, the Mindlin correction scaled by a shear flexibility factor s, on disc and brake rows.

Disc level: f = f_Kirchhoff (f_Mindlin / f_Kirchhoff)^s with the Mindlin plate of
:mod:`squeal.disc.mindlin` (shear factor pi^2/12, rotary inertia) at the same edge; s = 0 is
Kirchhoff (absent), s = 1 Mindlin; s in [0, 2] scales the shear-and-rotary-inertia correction (a
softer shear modulus or a thicker disc than assumed).

Brake level (assembly-mode and squeal rows, through a disc variant of the brake,
:meth:`~squeal.studies.gap.model.GapModel.variant`): the Mindlin modes of the same plate and edge
with frequencies omega_K^(1-s) omega_M^s (the brake change ``disc_shear_flexibility``; 5 table values).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ....disc.mindlin import MindlinPlate
from ....errors import ParameterError
from .base import ALL_KINDS, Effect, Parameter

__all__ = ["TransverseShear", "EFFECT"]


class TransverseShear(Effect):
    """The scaled Mindlin correction (see the module docstring)."""

    rank = 2
    change = "disc_shear_flexibility"
    swaps_disc = True

    def disc_terms(self, ctx, x):
        return _shear_ratio(ctx) ** float(x[0]), None

    def brake_changes(self, ctx, x) -> dict:
        v = self.parameter.from_x(float(x[0]))
        return {} if v == 0.0 else {self.change: v}

    def vary_modes(self, modes, plate, value: float, nodal_circles, max_nodal_diameters: int):
        """For s = *value* != 0: the Mindlin modes of *plate* with frequencies ``omega_K^(1 - s) omega_M^s``."""
        s = float(value)
        if s == 0.0:
            return modes
        thick = MindlinPlate.from_plate(plate).modes(nodal_circles=nodal_circles, max_nodal_diameters=max_nodal_diameters)
        if not (np.array_equal(thick.k, modes.k) and np.array_equal(thick.l, modes.l)):
            raise ParameterError("transverse_shear: the Mindlin and Kirchhoff mode sets differ in their (k, l) labels")
        return dataclasses.replace(thick, omega=np.asarray(modes.omega) ** (1.0 - s) * np.asarray(thick.omega) ** s)


EFFECT = TransverseShear("transverse_shear", "disc", Parameter("shear_flexibility", "1", 0.0, 2.0, 0.0),
                         ALL_KINDS, "thick disc: Mindlin shear and rotary inertia, scaled", brake_grid=5)


def _shear_ratio(ctx) -> np.ndarray:
    """f_Mindlin / f_Kirchhoff of each disc mode of the context (cached)."""
    def build():
        plate = MindlinPlate.from_plate(ctx.model.plate)
        count = int(ctx.disc_k.max()) + 1
        omega = {int(n): plate.family(int(n), count)[0] for n in np.unique(ctx.disc_n)}
        f = np.array([omega[int(n)][int(k)] for k, n in zip(ctx.disc_k, ctx.disc_n)]) / (2 * math.pi)
        return f / ctx.disc_f0

    return ctx.cached("shear", build)

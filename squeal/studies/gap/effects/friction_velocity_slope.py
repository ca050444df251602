"""``friction_velocity_slope``: a friction coefficient depending on the sliding speed, mu(v) = mu0 + mu' (v - v0), on squeal rows.

The damping term of :mod:`squeal.core.friction_law` with the static normal forces p A / (nodes
per pad) at the row's line pressure; mu' in [-0.25, 0.5] s/m (on the reference brake a falling
law steeper than about -0.15 s/m already makes the pads' tangential motion diverge:
stick-slip); absent 0. Acts on squeal rows only (no sliding in a modal test).

On the projected system (:meth:`~squeal.studies.gap.model.GapModel.system`) it adds the C term
``mu' diag(N_j) p / p0`` (:func:`~squeal.core.friction_law.velocity_slope_term`) with the
parameters ``friction_slope`` (s/m, the brake change of the effect) and ``line_pressure`` (Pa, the
row's), p0 the configured line pressure the static forces N_j were computed at; 0 when absent.
"""

from __future__ import annotations

import math

from ....affine import AffineOperator, Parameter as SystemParameter
from ....core.friction_law import normal_forces, velocity_slope_term
from ....stationary.brake_geometry import BrakeGeometry
from .base import Effect, Parameter

__all__ = ["FrictionVelocitySlope", "EFFECT"]


class FrictionVelocitySlope(Effect):
    """The linearised speed dependence of the friction coefficient (see the module docstring)."""

    rank = 5
    change = "friction_slope"

    def point_values(self, value: float, cond) -> dict:
        """mu' and the line pressure of the condition (0 outside a squeal row)."""
        return {"friction_slope": value, "line_pressure": cond.pressure if cond.kind == "squeal" else 0.0}

    def add_terms(self, system, analysis, model):
        """The C term ``friction_slope * line_pressure / p0`` times the unit-slope term of the static normal forces at p0."""
        brake = analysis.brake
        area = math.pi * BrakeGeometry().piston_radius ** 2
        p0 = float(model.cfg["contact"]["line_pressure_pa"])
        forces = normal_forces(brake, p0, area)
        return system.add_terms(
            C=AffineOperator.single(velocity_slope_term(brake, forces, analysis.projected.basis),
                                    f"friction_slope * line_pressure / {p0!r}"),
            parameters=(SystemParameter("friction_slope", 0.0, "s/m", "slope of the friction coefficient with sliding speed"),
                        SystemParameter("line_pressure", 0.0, "Pa", "brake line pressure", lower=0.0)))


EFFECT = FrictionVelocitySlope("friction_velocity_slope", "brake", Parameter("friction_slope", "s/m", -0.25, 0.5, 0.0),
                               ("squeal",), "friction coefficient depending on sliding speed, mu' (linearised)", grid=31)

"""``damping``: the modal damping ratio of the stationary parts (pad material loss), on assembly-mode and squeal rows.

The modal damping ratio of the stationary parts through the unit-ratio terms of the parameter
``stationary_damping_ratio`` of the coupled system (log, 1e-4 to 0.05; the brake change
``stationary_damping``); absent: the configured ratio. Tried when the data hold squeal rows or
measured decay rates (``sigma_per_s`` of assembly modes). It needs modal stationary damping (the
parameter is the system's own; the effect adds no term).
"""

from __future__ import annotations

import numpy as np

from ....core.coupling import STATIONARY_DAMPING
from ....errors import ParameterError
from .base import Effect, Parameter

__all__ = ["Damping", "EFFECT"]


class Damping(Effect):
    """The stationary parts' modal damping ratio (see the module docstring)."""

    rank = 7
    change = "stationary_damping"

    def applies(self, obs) -> bool:
        """Changes decay and growth rates: needs squeal rows or measured rates."""
        if not super().applies(obs):
            return False
        b = obs.kind != "disc_mode"
        return bool(np.any(obs.kind == "squeal") or np.any(np.isfinite(obs.sigma_per_s[b])))

    def absent_component(self, ctx, i: int) -> float | None:
        """The configured ratio (at least the lower bound)."""
        return self.parameter.to_x(max(ctx.model.cfg["analysis"]["stationary_damping_ratio"], self.parameter.low))

    def point_values(self, value: float, cond) -> dict:
        return {STATIONARY_DAMPING: value}

    def add_terms(self, system, analysis, model):
        """*system* itself, once checked to have the modal stationary damping parameter."""
        if STATIONARY_DAMPING not in system.parameter_names:
            raise ParameterError("the damping effect needs modal stationary damping (found "
                                 f"'{analysis.brake.stationary.damping.kind}')")
        return system


EFFECT = Damping("damping", "brake", Parameter("stationary_damping_ratio", "1", 1e-4, 0.05, None, log=True),
                 ("assembly_mode", "squeal"), "modal damping ratio of the stationary parts (pad material loss)", grid=9)

"""``pad_stiffness``: the friction-material modulus scaled, on assembly-mode and squeal rows.

The ``pad_modulus`` term (Pa) of the projected system times a factor in [0.3, 3] (log); absent 1.
``pad_modulus`` is a parameter of the system already: the effect adds no term.
"""

from __future__ import annotations

from ....errors import ParameterError
from .base import Effect, Parameter

__all__ = ["PadStiffness", "EFFECT"]


class PadStiffness(Effect):
    """The scaled pad modulus (see the module docstring)."""

    rank = 6
    change = "pad_modulus"

    def brake_changes(self, ctx, x) -> dict:
        """The pad modulus (Pa): the factor times the reference brake's nominal ``pad_modulus``."""
        v = self.parameter.from_x(float(x[0]))
        springs = ctx.model.brake().brake.system.nominal_values
        if "pad_modulus" not in springs:
            raise ParameterError("pad_stiffness needs the reference brake's 'pad_modulus' term; the model has "
                                 f"only {sorted(springs)}")
        return {"pad_modulus": v * springs["pad_modulus"]}


EFFECT = PadStiffness("pad_stiffness", "brake", Parameter("pad_modulus_factor", "1", 0.3, 3.0, 1.0, log=True),
                      ("assembly_mode", "squeal"), "friction-material modulus scaled")

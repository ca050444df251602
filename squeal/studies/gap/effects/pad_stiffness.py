"""``pad_stiffness``: the friction-material modulus scaled, on assembly-mode and squeal rows.

The ``pad_modulus`` term (Pa) of the projected system times a factor in [0.3, 3] (log); absent 1.
``pad_modulus`` is a parameter of the system already: the effect adds no term. It is also an
input of the reference brake's build: a softer or stiffer pad closes or opens contact nodes in
the static contact, and the modes of the brake with another contact set differ by up to a few
per cent from the base brake's with the term alone. So the base model re-solves the static
contact at the modulus and, where the contact set differs, predicts from a brake built with that
set (:meth:`~squeal.studies.gap.model.GapModel.contact_state`); the brake table is fine
(49 points, 5 % apart: its linear interpolation is exact to the noise where the growth rates
of neighbouring modes veer) and never interpolates across a change of contact set.
"""

from __future__ import annotations

from ....errors import ParameterError
from .base import Effect, Parameter

__all__ = ["PadStiffness", "EFFECT"]


class PadStiffness(Effect):
    """The scaled pad modulus (see the module docstring)."""

    rank = 6
    change = "pad_modulus"
    build_input = True

    def brake_changes(self, ctx, x) -> dict:
        """The pad modulus (Pa): the factor times the reference brake's nominal ``pad_modulus``."""
        v = self.parameter.from_x(float(x[0]))
        springs = ctx.model.brake().brake.system.nominal_values
        if "pad_modulus" not in springs:
            raise ParameterError("pad_stiffness needs the reference brake's 'pad_modulus' term; the model has "
                                 f"only {sorted(springs)}")
        return {"pad_modulus": v * springs["pad_modulus"]}


EFFECT = PadStiffness("pad_stiffness", "brake", Parameter("pad_modulus_factor", "1", 0.3, 3.0, 1.0, log=True),
                      ("assembly_mode", "squeal"), "friction-material modulus scaled", grid=49)

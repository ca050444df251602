"""The effect protocol: :class:`Parameter` (an effect's prior) and :class:`Effect`, the base class of every effect.

An effect module subclasses :class:`Effect`, overrides the hooks of its level (the defaults
are "no change") and defines its instance as ``EFFECT``; the package collects them
(:data:`squeal.studies.gap.effects.EFFECTS`). The hooks:

* which observations it applies to (:meth:`Effect.applies`), its absent value
  (:meth:`Effect.absent_x`);
* disc level: the change of the disc predictions (:meth:`Effect.disc_terms`);
* brake level: the brake change it makes (:attr:`Effect.change`, :meth:`Effect.brake_changes`),
  the parameter values it sets on the projected system (:meth:`Effect.point_values`) and the
  affine terms it adds to it (:meth:`Effect.add_terms`), or, for a change that swaps the disc
  (:attr:`Effect.swaps_disc`), how it changes the variant's plate and modes
  (:meth:`Effect.vary_plate`, :meth:`Effect.vary_modes`, :meth:`Effect.extra_modes`);
* tabulation: the brake-table grid (:meth:`Effect.table_grid`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ....errors import ParameterError

__all__ = ["Parameter", "Effect", "ALL_KINDS"]

#: Every observation kind: an effect that can change all of them needs this.
ALL_KINDS = ("disc_mode", "assembly_mode", "squeal")


@dataclass(frozen=True)
class Parameter:
    """One effect parameter: name, unit, bounds (in its own unit), the value meaning absent, log transform."""

    name: str
    unit: str
    low: float
    high: float
    absent: float | None
    log: bool = False

    def __post_init__(self):
        if not self.low < self.high:
            raise ParameterError(f"{self.name}: bounds must have low < high but found [{self.low}, {self.high}]")
        if self.log and self.low <= 0:
            raise ParameterError(f"{self.name}: a log parameter needs low > 0 but found {self.low}")

    def to_x(self, value: float) -> float:
        return math.log10(value) if self.log else float(value)

    def from_x(self, x: float) -> float:
        return 10.0 ** x if self.log else float(x)

    @property
    def bounds_x(self) -> tuple[float, float]:
        return self.to_x(self.low), self.to_x(self.high)


@dataclass(frozen=True)
class Effect:
    """A candidate effect (see its module's docstring for its physics).

    Attributes
    ----------
    name : str
    level : str
        ``disc`` or ``brake``.
    parameter : Parameter
    needs : tuple of str
        Observation kinds the effect can change; it is tried only when the data hold one.
    description : str
    grid : int
        Tabulation points over the parameter range.
    brake_grid : int or None
        Brake-table points of a disc-level effect that also acts on the brake (:attr:`on_brake`).
    """

    name: str
    level: str
    parameter: Parameter
    needs: tuple
    description: str
    grid: int = 13
    brake_grid: int | None = None

    #: Place in the library's order (:data:`squeal.studies.gap.effects.EFFECTS`); a new effect takes the next.
    rank: ClassVar[int] = 0
    #: The brake change the effect makes (the key of :meth:`brake_changes`, see
    #: :meth:`squeal.studies.gap.model.GapModel.spectrum`); ``None``: it does not change the brake.
    change: ClassVar[str | None] = None
    #: The change swaps the brake's disc (a variant brake, :meth:`squeal.studies.gap.model.GapModel.variant`)
    #: instead of setting parameters of the projected system.
    swaps_disc: ClassVar[bool] = False

    @property
    def on_brake(self) -> bool:
        """Changes the brake (assembly-mode and squeal predictions): brake-level effects and the disc effects that swap the brake's disc."""
        return self.change is not None

    @property
    def table_points(self) -> int:
        """Points of the brake table (before any override)."""
        return self.grid if self.level == "brake" else int(self.brake_grid or self.grid)

    def applies(self, obs) -> bool:
        """Whether the observations hold a row the effect can change (:attr:`needs`)."""
        return any(k in self.needs for k in set(obs.kind.tolist()))

    def absent_x(self, ctx) -> float | None:
        """The transformed value meaning absent (the base model), clipped to the range; ``None``: none."""
        if self.parameter.absent is None:
            return None
        return self.parameter.to_x(min(max(self.parameter.absent, self.parameter.low), self.parameter.high))

    # ------------------------------------------------------------------ disc level
    def disc_terms(self, ctx, x: float):
        """(factor per disc mode or None, extra Predictions or None) at transformed value *x*."""
        raise ParameterError(f"'{self.name}' is not a disc-level effect")

    # ------------------------------------------------------------------ brake level
    def brake_changes(self, ctx, x: float) -> dict:
        """Changes of the brake (:meth:`squeal.studies.gap.model.GapModel.spectrum`) at transformed value *x*; ``{}``: the base brake.

        Default: :attr:`change` at the parameter value.
        """
        if self.change is None:
            raise ParameterError(f"'{self.name}' is not a brake-level effect")
        return {self.change: self.parameter.from_x(x)}

    def point_values(self, value: float, cond) -> dict:
        """Parameter values of the projected system for the change *value* at condition *cond*.

        Default: the system parameter named as the change.
        """
        return {self.change: value}

    def add_terms(self, system, analysis, model):
        """The projected *system* of *analysis* (the variant brake) with the effect's own terms and parameters.

        Parameters
        ----------
        system : ParametricSystem
            The projected system, with the terms of the effects before this one.
        analysis : AnalysisModel
            The (variant) brake of :meth:`squeal.studies.gap.model.GapModel.variant`.
        model : GapModel
            The base model (configuration and plate).

        Default: *system* itself (the change is a parameter of the system already).
        """
        return system

    def vary_plate(self, plate, value: float):
        """The plate of a disc variant with this effect's change *value* (default: *plate* unchanged)."""
        return plate

    def vary_modes(self, modes, plate, value: float, nodal_circles, max_nodal_diameters: int):
        """The out-of-plane disc modes of a variant, from the (varied) *plate*'s *modes* (default: unchanged)."""
        return modes

    def extra_modes(self, plate, value: float, nodal_circles, max_nodal_diameters: int):
        """Disc modes the variant adds to the out-of-plane ones (stacked by :class:`~squeal.disc.CombinedModes`); ``None``: none."""
        return None

    # ------------------------------------------------------------------ tabulation
    def table_grid(self, ctx, n: int) -> np.ndarray:
        """*n* transformed parameter values of the brake table (default: evenly spaced over the range)."""
        lo, hi = self.parameter.bounds_x
        return np.linspace(lo, hi, n)

"""The effect protocol: :class:`Parameter` (one component of an effect's prior) and :class:`Effect`, the base class of every effect.

An effect has a parameter *vector* (:attr:`Effect.parameters`, one :class:`Parameter` per
component, each bounded, on a linear or log10 scale, with its value meaning absent); the hooks
take the transformed vector ``x`` (a float array, one entry per component). How the
components are chosen by the fit is the effect's :attr:`Effect.select`:

* ``"all"``: every component fitted (the one-parameter effects);
* ``"subsets"``: every subset of the candidate components (:meth:`Effect.candidates`) fitted,
  the others held at their absent values, and the subset chosen by AICc (a two-spring hub where
  either spring may stay rigid);
* ``"greedy"``: forward selection by AICc over the candidates (the harmonics of an asymmetry).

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
    parameters : Parameter or tuple of Parameter
        The components of the parameter vector (a single Parameter is a one-component vector).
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
    parameters: tuple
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
    #: The change is also an input of the reference brake's build (a ``[stationary]`` key, e.g.
    #: ``pad_modulus``): besides setting the term, it moves the static contact set, which the base
    #: model re-solves (:meth:`squeal.studies.gap.model.GapModel.contact_state`).
    build_input: ClassVar[bool] = False
    #: How the fit chooses the components: ``all``, ``subsets`` or ``greedy`` (see the module docstring).
    select: ClassVar[str] = "all"
    #: The effect sets some components itself (:meth:`inner`) at every value of the others the fit tries.
    profiled: ClassVar[bool] = False
    #: The component a brake table runs along (the others held at their absent values on brake rows).
    brake_index: ClassVar[int] = 0
    #: Grid points of a component's first search (index -> points) where the default grid is too coarse
    #: (an angle whose effect oscillates over its range); the fit uses the larger of the two.
    grid_points: ClassVar[dict] = {}

    def __post_init__(self):
        ps = (self.parameters,) if isinstance(self.parameters, Parameter) else tuple(self.parameters)
        if not ps or not all(isinstance(p, Parameter) for p in ps):
            raise ParameterError(f"{self.name}: parameters must be one Parameter or a non-empty tuple of them")
        if len({p.name for p in ps}) != len(ps):
            raise ParameterError(f"{self.name}: parameter names must be distinct: {[p.name for p in ps]}")
        if self.select not in ("all", "subsets", "greedy"):
            raise ParameterError(f"{self.name}: select must be 'all', 'subsets' or 'greedy' but found '{self.select}'")
        object.__setattr__(self, "parameters", ps)

    @property
    def parameter(self) -> Parameter:
        """The first component (the only one of a one-parameter effect)."""
        return self.parameters[0]

    @property
    def size(self) -> int:
        """Number of components."""
        return len(self.parameters)

    @property
    def bounds_x(self) -> np.ndarray:
        """(components, 2) transformed bounds."""
        return np.array([p.bounds_x for p in self.parameters])

    def values(self, x) -> np.ndarray:
        """The parameter values (each in its unit) of transformed vector *x*."""
        return np.array([p.from_x(float(v)) for p, v in zip(self.parameters, np.atleast_1d(x))])

    def default_x(self, ctx) -> np.ndarray:
        """The vector of the base model: each component at its absent value (the middle of its range when it has none)."""
        ax = self.absent_vector(ctx)
        mid = self.bounds_x.mean(axis=1)
        return np.where(np.isnan(ax), mid, ax)

    def absent_vector(self, ctx) -> np.ndarray:
        """Transformed absent value of every component (NaN: the component has none), clipped to its range."""
        out = []
        for i, p in enumerate(self.parameters):
            a = self.absent_component(ctx, i)
            out.append(math.nan if a is None else a)
        return np.array(out)

    def absent_component(self, ctx, i: int) -> float | None:
        """Transformed absent value of component *i*, clipped to its range; ``None``: none."""
        p = self.parameters[i]
        if p.absent is None:
            return None
        return p.to_x(min(max(p.absent, p.low), p.high))

    def candidates(self, ctx) -> tuple:
        """Indices of the components the fit may use on the context's data (default: all)."""
        return tuple(range(self.size))

    def moves(self, ctx) -> tuple:
        """The steps of a forward selection (``select = "greedy"``): tuples of components added together (default: one candidate each)."""
        return tuple((c,) for c in self.candidates(ctx))

    def move_allowed(self, move: tuple, active: tuple) -> bool:
        """Whether the forward selection may try *move* with the components *active* in the fit (default: always)."""
        return True

    def inner(self, ctx, x, ev, rows, weights):
        """Components the effect sets itself (``profiled``): (*x* with them set, their indices), from the
        evaluation *ev* at *x* (them absent), over the rows *rows* (bool mask) with *weights* 1/u_rel."""
        return x, ()

    def used_note(self, used: tuple) -> str:
        """A sentence on the components a fit used (names in *used*), for the report; ``""``: none."""
        return ""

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

    # ------------------------------------------------------------------ disc level
    def disc_terms(self, ctx, x):
        """(factor per disc mode or None, extra Predictions or None) at transformed vector *x*."""
        raise ParameterError(f"'{self.name}' is not a disc-level effect")

    # ------------------------------------------------------------------ brake level
    def brake_changes(self, ctx, x) -> dict:
        """Changes of the brake (:meth:`squeal.studies.gap.model.GapModel.spectrum`) at transformed vector *x*; ``{}``: the base brake.

        Default: :attr:`change` at the value of component :attr:`brake_index`.
        """
        if self.change is None:
            raise ParameterError(f"'{self.name}' is not a brake-level effect")
        i = self.brake_index
        return {self.change: self.parameters[i].from_x(float(np.atleast_1d(x)[i]))}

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
        """*n* transformed values of component :attr:`brake_index` for the brake table (default: evenly spaced over its range)."""
        lo, hi = self.parameters[self.brake_index].bounds_x
        return np.linspace(lo, hi, n)

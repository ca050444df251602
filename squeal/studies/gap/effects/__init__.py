"""The library of candidate unmodelled effects: physical extensions of the base model, one module per effect.

Every effect has a parameter vector (:attr:`~.base.Effect.parameters`), each component with a
range, a transform (log10 for stiffnesses and ratios) and a value meaning "absent" (the base
model); an effect with several components chooses those it needs by AICc
(:attr:`~.base.Effect.select`: all subsets for the two hub springs, forward selection for the
asymmetry's harmonics). Disc-level effects change the disc-mode predictions,
brake-level effects re-evaluate the projected brake with changed terms. They compose: a
second effect is evaluated on top of a fixed first one (disc factors multiply, brake term
changes are merged), which is how the second effect of a diagnosis is fitted.

The effects (each one's physics in its module's docstring), in the library's order:

Disc level (disc modal tests; the first three also on assembly-mode and squeal rows):

* :mod:`~.hub_flexibility`: elastic inner edge, rotational k_phi and translational k_w springs; absent: clamped.
* :mod:`~.transverse_shear`: a thick disc, the Mindlin correction scaled by s; absent: Kirchhoff.
* :mod:`~.in_plane_modes`: the annulus' in-plane modes join, frequencies times c; absent: none.
* :mod:`~.disc_asymmetry`: split doublets: harmonics (a mean shift, a split per family), a ring and a lumped mass; absent 0.

The three disc effects that also act on assembly-mode and squeal rows swap the brake's disc
(:attr:`~.base.Effect.swaps_disc`): the disc is coupled again to the base brake's reduced
stationary model (:meth:`~squeal.studies.gap.model.GapModel.variant`; stationary model, contact
set and reduction are never rebuilt) and the variant projected and solved like the base brake.

Brake level (assembly modal tests and squeal rows, on ``build_model(cfg, projected=True)``):

* :mod:`~.friction_velocity_slope`: mu(v) = mu0 + mu' (v - v0), linearised; squeal rows only.
* :mod:`~.pad_stiffness`: the ``pad_modulus`` term times a factor, with the static contact re-solved at the modulus; absent 1.
* :mod:`~.damping`: the modal damping ratio of the stationary parts; absent: the configured ratio.
* :mod:`~.gyroscopic`: the centrifugal stiffening of the spinning disc, scaled; squeal rows only.

Brake-level effects are tabulated on a grid of one component (:attr:`~.base.Effect.brake_index`)
and the spectra interpolated between grid values (:class:`~.evaluator.Evaluator`; not across a
change of the brake's contact set).

A new effect is one module here: a subclass of :class:`~.base.Effect` with its hooks and its
instance ``EFFECT`` (its :attr:`~.base.Effect.rank` places it in the library's order). The
package collects every module's ``EFFECT`` into :data:`EFFECTS`.
"""

from __future__ import annotations

import importlib
import pkgutil

from ....errors import ParameterError, nearest
from .base import Effect, Parameter
from .evaluator import Evaluator

__all__ = ["Parameter", "Effect", "EFFECTS", "CHANGES", "DISC_CHANGES", "DISC_ON_BRAKE", "effect", "Evaluator"]

_MODULES = [importlib.import_module(f"{__name__}.{m.name}") for m in pkgutil.iter_modules(__path__)]

_FOUND = sorted((m.EFFECT for m in _MODULES if isinstance(getattr(m, "EFFECT", None), Effect)), key=lambda e: e.rank)
if len({e.name for e in _FOUND}) != len(_FOUND) or len({e.rank for e in _FOUND}) != len(_FOUND):
    raise ParameterError(f"gap effects must have distinct names and ranks: {[(e.rank, e.name) for e in _FOUND]}")

#: The library: every module's ``EFFECT``, in the order of their ranks (the order of the issue).
EFFECTS: dict[str, Effect] = {e.name: e for e in _FOUND}

#: The brake changes of the library (:meth:`squeal.studies.gap.model.GapModel.spectrum`): change -> the effect making it.
CHANGES: dict[str, Effect] = {e.change: e for e in EFFECTS.values() if e.change is not None}

#: Brake changes that swap the disc (see :meth:`squeal.studies.gap.model.GapModel.variant`).
DISC_CHANGES = tuple(c for c, e in CHANGES.items() if e.swaps_disc)

#: Disc-level effects that also act on assembly-mode and squeal rows (through a disc variant of the brake).
DISC_ON_BRAKE = tuple(e.name for e in EFFECTS.values() if e.level == "disc" and e.on_brake)


def effect(name: str) -> Effect:
    """The library effect *name* (nearest name in the error)."""
    if name not in EFFECTS:
        raise ParameterError(f"unknown effect '{name}'{nearest(name, EFFECTS)}; valid: {list(EFFECTS)}")
    return EFFECTS[name]

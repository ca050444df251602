"""Evaluation of effects: predictions of one effect on top of fixed background effects, and the brake tables.

Brake-level effects (and the disc effects that swap the brake's disc) are tabulated on a grid
of one component of their parameter vector (:attr:`~squeal.studies.gap.effects.base.Effect.brake_index`,
the others at their absent values) (:meth:`~squeal.studies.gap.effects.base.Effect.table_grid`; one projected
re-evaluation per grid value and condition, cached in the
:class:`~squeal.studies.gap.model.Context`) and the spectra interpolated linearly between grid
values, each mode tracked from one grid value to the next by an assignment on its eigenvalue
(so that crossing modes keep their own growth rates). An interval of the grid across which the
brake's static contact set changes (:meth:`~squeal.studies.gap.model.GapModel.contact_state`: the
modes jump there) is not interpolated: the brake is solved at the value itself.
"""

from __future__ import annotations

import numpy as np
import scipy.optimize

from ..data import Predictions
from .base import Effect

__all__ = ["Evaluator"]


class Evaluator:
    """Predictions of one effect at transformed vector x, on top of fixed *background* effects.

    ``Evaluator(ctx, effect, background)(x) -> Predictions`` with *ctx* a
    :class:`~squeal.studies.gap.model.Context` and *background* ``(effect, x)`` pairs (x a vector);
    ``effect=None`` gives the background alone. *grid* overrides the number of tabulation points of a brake-level effect.
    """

    def __init__(self, ctx, eff: Effect | None, background=(), grid: int | None = None):
        self.ctx, self.effect, self.background = ctx, eff, tuple(background)
        self.grid = grid  # tabulation points of a brake effect (default: the effect's own)
        factor, extras, changes = None, [], {}
        for e, x in self.background:
            x = np.atleast_1d(np.asarray(x, dtype=float))
            if e.level == "disc" and ctx.has_disc:
                f, extra = e.disc_terms(ctx, x)
                if f is not None:
                    factor = f if factor is None else factor * f
                if extra is not None:
                    extras.append(extra)
            if e.on_brake and ctx.has_brake:
                changes.update(e.brake_changes(ctx, x))
        self._factor, self._extras, self._changes = factor, extras, changes
        self._disc_fixed = ctx.disc_predictions(factor, Predictions.concatenate(extras) if extras else None)
        self._brake_fixed = None
        self._table = None

    def brake_fixed(self):
        if self._brake_fixed is None and self.ctx.has_brake:
            self._brake_fixed = self.ctx.brake_predictions(self._changes)
        return self._brake_fixed

    def _disc_at(self, x):
        e = self.effect
        if e is None or x is None or e.level != "disc" or not self.ctx.has_disc:
            return self._disc_fixed
        f, extra = e.disc_terms(self.ctx, x)
        factor = self._factor if f is None else (f if self._factor is None else self._factor * f)
        extras = self._extras + ([extra] if extra is not None else [])
        return self.ctx.disc_predictions(factor, Predictions.concatenate(extras) if extras else None)

    def __call__(self, x=None) -> Predictions:
        e = self.effect
        x = None if x is None else np.atleast_1d(np.asarray(x, dtype=float))
        if e is None or x is None:
            return Predictions.concatenate([self._disc_fixed, self.brake_fixed()])
        brake = self._brake_at(x) if e.on_brake and self.ctx.has_brake else self.brake_fixed()
        return Predictions.concatenate([self._disc_at(x), brake])

    def exact(self, x=None) -> Predictions:
        """As ``self(x)`` but brake modes solved at *x* itself (not interpolated), with their participation."""
        e = self.effect
        x = None if x is None else np.atleast_1d(np.asarray(x, dtype=float))
        brake = None
        if self.ctx.has_brake:
            changes = dict(self._changes)
            if e is not None and x is not None and e.on_brake:
                changes.update(e.brake_changes(self.ctx, x))
            brake = self.ctx.brake_predictions(changes, participation=True)
        return Predictions.concatenate([self._disc_at(x), brake])

    def _brake_at(self, x) -> Predictions:
        if self._table is None:
            self._table = self._build_table()
        xs, parts, states = self._table
        v = float(np.clip(x[self.effect.brake_index], xs[0], xs[-1]))
        j = int(np.clip(np.searchsorted(xs, v) - 1, 0, xs.size - 2))
        if states[j] != states[j + 1]:  # the contact set changes inside the interval: no interpolation
            vec = self.effect.default_x(self.ctx)
            vec[self.effect.brake_index] = v
            return Predictions.concatenate([self.ctx.solve_condition(ci, self._changes_at(vec)) for ci in self.ctx.brake_conditions])
        t = (v - xs[j]) / (xs[j + 1] - xs[j])
        out = []
        for template, F, S in parts:
            out.append(template.with_frequencies((1 - t) * F[j] + t * F[j + 1], (1 - t) * S[j] + t * S[j + 1]))
        return Predictions.concatenate(out)

    def _build_table(self):
        e, ctx = self.effect, self.ctx
        n = e.table_points if self.grid is None else max(int(self.grid), 3)
        xs = e.table_grid(ctx, n)
        per_x, states = [], []
        for x in xs:
            vec = e.default_x(ctx)
            vec[e.brake_index] = x
            changes = self._changes_at(vec)
            states.append(ctx.model.contact_state(changes))
            per_x.append([ctx.solve_condition(ci, changes) for ci in ctx.brake_conditions])
        parts = []
        for c in range(len(ctx.brake_conditions)):
            m = min(len(p[c]) for p in per_x)
            template = _truncate(per_x[0][c], m)
            F = np.array([p[c].frequency_hz[:m] for p in per_x])
            S = np.array([p[c].sigma[:m] for p in per_x])
            _track(F, S)
            parts.append((template, F, S))
        return xs, parts, states

    def _changes_at(self, vec) -> dict:
        """The brake changes of the background and of the effect at the full vector *vec*."""
        changes = dict(self._changes)
        changes.update(self.effect.brake_changes(self.ctx, vec))
        return changes


def _track(F: np.ndarray, S: np.ndarray) -> None:
    """Reorder the columns of each grid row in place so that column j follows one mode along the grid.

    Consecutive rows are matched by an assignment on the eigenvalue distance
    ``|sigma_a - sigma_b| + |2 pi (f_a - f_b)|`` relative to the frequency: where two modes cross
    in frequency, each keeps its own growth rate (the frequency-sorted order would swap them).
    """
    for g in range(1, F.shape[0]):
        la = S[g - 1] + 2j * np.pi * F[g - 1]
        lb = S[g] + 2j * np.pi * F[g]
        cost = np.abs(la[:, None] - lb[None, :]) / np.maximum(np.abs(la[:, None]), 1e-300)
        _, col = scipy.optimize.linear_sum_assignment(cost)
        F[g], S[g] = F[g, col], S[g, col]


def _truncate(p: Predictions, m: int) -> Predictions:
    return Predictions(*[getattr(p, n)[:m] for n in Predictions._FIELDS])


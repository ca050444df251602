"""Errors of the time-domain verification; all are :class:`squeal.errors.SquealError` (a ValueError)."""

from __future__ import annotations

from squeal.errors import SquealError

__all__ = ["TransientError", "IntegrationLimitError", "NoUnstableModeError"]


class TransientError(SquealError):
    """Bad input to a simulation or an estimator (time span, state, signal)."""


class IntegrationLimitError(TransientError):
    """An integration hit its bound (RHS evaluations, wall-clock time) or failed."""


class NoUnstableModeError(TransientError):
    """:func:`transient.verify` found no predicted unstable mode above the threshold."""

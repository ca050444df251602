"""Domain errors.

Every error the library raises for bad input is a :class:`SquealError`, which subclasses
:class:`ValueError`, so callers can catch either. The CLI turns them into one line and
exit status 2.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = ["SquealError", "ParameterError", "ConfigError", "MeasurementError", "OutputError", "nearest"]


class SquealError(ValueError):
    """Base class of all input and domain errors of squeal."""


class ParameterError(SquealError):
    """A model parameter is out of range, of the wrong shape or not finite."""


class ConfigError(SquealError):
    """A configuration file is malformed: unknown key, wrong type, value out of range."""


class MeasurementError(SquealError):
    """A measurement file breaks the format of the measurement-set CSV."""


class OutputError(SquealError):
    """An output path cannot be written (a folder where a file is wanted, no permission, disk full)."""


def nearest(name: str, choices: Iterable[str]) -> str:
    """Return ``" (did you mean 'x'?)"`` for the closest of *choices*, or ``""``."""
    match = difflib.get_close_matches(name, list(choices), n=1, cutoff=0.0)
    return f" (did you mean '{match[0]}'?)" if match else ""

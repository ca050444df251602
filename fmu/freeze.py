"""Freezing a parametric brake model for the FMU: the arrays of ``terms.npz``.

The FMU (:func:`fmu.build.build_fmu`) stores the *separate* terms of a
:class:`~squeal.core.parametric.ParametricSystem` - the friction (d mu)^p, speed Omega^q and spring
terms - so that every input can change at run time; the damping of the disc and of the
stationary parts are added as terms at unit ratio (:mod:`squeal.core.damping_terms`), in groups, so
that the FMU's damping-ratio parameters act exactly.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from squeal.core.damping_terms import DampingTerms
from squeal.errors import ParameterError
from squeal.core.parametric import ParametricSystem

__all__ = ["GROUP_DISC", "GROUP_FROZEN", "GROUP_STATIONARY", "freeze"]

GROUP_FROZEN, GROUP_DISC, GROUP_STATIONARY = 0, 1, 2


def _check_terms(name: str, terms, n: int, springs: Mapping[str, float]):
    for t in terms:
        if np.shape(t.matrix) != (n, n):
            raise ParameterError(f"{name}: expected ({n}, {n}) but found {np.shape(t.matrix)}")
        if t.spring is not None and t.spring not in springs:
            raise ParameterError(f"{name} names unknown spring '{t.spring}'")


def freeze(system: ParametricSystem, *, disc_damping: DampingTerms | None = None,
           stationary_damping: DampingTerms | None = None) -> dict[str, np.ndarray]:
    """The arrays of ``terms.npz``: ``M0, M1, ...`` and ``M_mu, M_omega, M_spring, M_group, M_count`` per matrix.

    Terms keep the order of *system* (group 0), followed by the disc (1) and stationary (2)
    damping terms at unit ratio. Spring indices refer to ``system.springs``.
    """
    if not isinstance(system, ParametricSystem):
        raise ParameterError(f"freeze: expected a ParametricSystem, not {type(system).__name__}")
    springs = system.spring_values
    index = {name: j for j, (name, _) in enumerate(system.springs)}
    out: dict[str, np.ndarray] = {}
    for name in ("M", "C", "K"):
        entries = [(t, GROUP_FROZEN) for t in getattr(system, name)]
        for group, d in ((GROUP_DISC, disc_damping), (GROUP_STATIONARY, stationary_damping)):
            if d is None:
                continue
            if name == "M":
                continue
            extra = getattr(d, name)
            _check_terms(f"{'disc' if group == GROUP_DISC else 'stationary'} damping {name} term", extra, system.n, springs)
            entries += [(t, group) for t in extra]
        for i, (t, _) in enumerate(entries):
            m = t.matrix.toarray() if hasattr(t.matrix, "toarray") else np.asarray(t.matrix)
            if not np.all(np.isfinite(m)):
                raise ParameterError(f"{name} term {i} has non-finite entries")
            out[f"{name}{i}"] = np.ascontiguousarray(m)
        out[f"{name}_count"] = np.array(len(entries))
        out[f"{name}_mu"] = np.array([t.mu_power for t, _ in entries], dtype=np.int64)
        out[f"{name}_omega"] = np.array([t.omega_power for t, _ in entries], dtype=np.int64)
        out[f"{name}_spring"] = np.array([-1 if t.spring is None else index[t.spring] for t, _ in entries], dtype=np.int64)
        out[f"{name}_group"] = np.array([g for _, g in entries], dtype=np.int64)
    return out

"""The FMU's outputs computed by the library: modes in a band ranked by noise index.

* :func:`rank_modes`: the outputs (``n_unstable``, ``mode[i].sigma``, ...) from a
  :class:`~squeal.core.eigen.Spectrum`, ranked as the FMU ranks them;
* :func:`expected_outputs`: the same at an operating point of a parametric system, the reference
  against which the FMU is tested (:mod:`fmu.slave_core` computes them without squeal).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .eigen import spectrum
from .parametric import ParametricSystem

__all__ = ["expected_outputs", "rank_modes"]


def rank_modes(s, band_hz, n_outputs: int) -> dict:
    """The FMU's outputs from a :class:`~squeal.core.eigen.Spectrum` (before the band is applied)."""
    s = s.band(*band_hz)
    f, sigma, alpha = s.frequency_hz, s.sigma, s.noise_index
    order = np.lexsort((f, -alpha))
    unstable = s.unstable_mask()
    out = {"n_modes": len(s), "n_unstable": int(unstable.sum()),
           "max_noise_index": float(alpha.max()) if len(s) else 0.0,
           "max_sigma": float(sigma.max()) if len(s) else 0.0, "dominant_frequency": 0.0}
    if unstable.any():
        iu = np.flatnonzero(unstable)
        out["dominant_frequency"] = float(f[iu[np.lexsort((f[iu], -alpha[iu]))[0]]])
    modes = np.zeros((n_outputs, 3))
    k = min(n_outputs, len(s))
    modes[:k] = np.column_stack([sigma[order[:k]], f[order[:k]], alpha[order[:k]]])
    for i in range(n_outputs):
        out[f"mode[{i + 1}].sigma"], out[f"mode[{i + 1}].frequency"], out[f"mode[{i + 1}].noise_index"] = map(float, modes[i])
    return out


def expected_outputs(system: ParametricSystem, mu: float, omega: float, values: Mapping[str, float] | None = None, *,
                     band_hz=(0.0, 1.0e6), n_outputs: int = 20) -> dict:
    """The FMU's outputs by the library: ``spectrum(system.at(point), vectors=False)`` ranked as the FMU ranks them.

    *values*: named parameters (springs, damping ratios) other than their nominal values. Keys of
    the result are the FMU's variable names (``n_unstable``, ``mode[1].sigma``, ...).
    """
    point = system.point(mu, omega, values)
    return rank_modes(spectrum(system.at(point), point=point, vectors=False), band_hz, n_outputs)

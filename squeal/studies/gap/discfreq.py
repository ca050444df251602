"""Fast disc frequency tables for the disc-level effects.

The exact Bessel solver of :class:`~squeal.disc.AnnularPlate` spends most of its time on mode
shapes and root bracketing; a diagnosis needs only frequencies, at many parameter values. Here
they come from the conforming radial finite elements of :mod:`squeal.disc.radial_fe` (cubic
Hermite, converging as h^4; 40 + 2n elements put the modes below 20 kHz of the paper's disc
within 1e-6 of the Bessel roots), and an effect uses them only as *ratios* to the same
discretisation at the base edge, so what is left of the discretisation error cancels to first
order and the base frequencies stay the Bessel ones.
"""

from __future__ import annotations

import math

import numpy as np

from ...disc.radial_fe import radial_fe_eigenvalues

__all__ = ["family_frequencies"]


def family_frequencies(plate, n: int, count: int, *, translational_stiffness: float | None = None,
                       rotational_stiffness: float | None = None, elements: int | None = None) -> np.ndarray:
    """The lowest *count* natural frequencies (Hz) of nodal-diameter order *n* (radial FE).

    Edge stiffnesses default to the plate's own; rigid-body modes of a free edge are included (at ~0 Hz).
    """
    kw = plate.edge.translational_stiffness if translational_stiffness is None else translational_stiffness
    kp = plate.edge.rotational_stiffness if rotational_stiffness is None else rotational_stiffness
    lam = radial_fe_eigenvalues(n, plate.inner_radius, plate.outer_radius, plate.flexural_rigidity, plate.mass_per_area,
                                plate.poissons_ratio, kw, kp, 24 + 2 * n if elements is None else int(elements), count=count)
    return np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * math.pi)

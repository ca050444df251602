"""Gauss-Legendre points and orthonormal Legendre polynomials of the rig's Ritz plate."""

from __future__ import annotations

import functools
import math

import numpy as np
from numpy.polynomial import legendre as npleg

__all__ = ["legendre_table"]


@functools.cache
def legendre_table(degree: int, npts: int):
    """Gauss points x, weights and orthonormal P_j with derivatives 0..2 at x and at x = -1."""
    x, wx = npleg.leggauss(npts)
    pts = np.concatenate([x, [-1.0]])
    out = np.zeros((3, degree + 1, pts.size))
    for j in range(degree + 1):
        c = np.zeros(j + 1)
        c[j] = math.sqrt(j + 0.5)
        for d in range(min(j, 2) + 1):
            out[d, j] = npleg.legval(pts, npleg.legder(c, d))
    return x, wx, out

"""Counting the eigenvalues of a sparse quadratic eigenproblem inside a rectangle: the argument principle.

The number of eigenvalues of ``P(z) = z^2 M + z D + K`` inside a closed contour is the winding
number of ``det P(z)`` along it, and ``arg det P(z)`` is read from a sparse LU of P(z)
(:func:`splu_det_phase`: the pivots' arguments and the permutations' signs) at each sample
point. Relative to a set of known eigenvalues, whose phase ``sum arg(z - lambda_j)`` is
subtracted exactly, the residual phase turns only with the eigenvalues not known: its winding
number (:func:`count_eigenvalues`) is the number of eigenvalues inside that are not known (and
-1 per known one that is not an eigenvalue). :mod:`.region` uses it as an independent check of
its shift-invert Arnoldi passes.

What a finite set of samples cannot see: several unknown eigenvalues crowded near one step of
the contour whose phases together turn by a whole 2 pi within it (one alone subtends less than
pi and shows as a deviation). The step control keeps steps shorter than half the distance to
the outside of the Arnoldi passes' certified discs, so this needs several eigenvalues missed by
Arnoldi next to each other and next to the contour.

Also the sparse LU behind the default factorisation of :mod:`.region` (:func:`superlu`) and
the input check of the three matrices (:func:`sparse_qep`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from ..checks import square
from ..errors import ParameterError

__all__ = ["RegionCount", "count_eigenvalues", "splu_det_phase", "superlu", "sparse_qep", "with_conjugates",
           "clear_contour", "PHASE_DEVIATION"]

#: Deviation (rad) of the residual phase from its linear extrapolation above which a step of the count is halved.
PHASE_DEVIATION = np.pi / 4


@dataclass(frozen=True)
class RegionCount:
    """The argument-principle count along a rectangle (:func:`count_eigenvalues`).

    Attributes
    ----------
    contour : tuple of float
        (sigma_lo, sigma_hi, omega_lo, omega_hi) of the rectangle traversed (1/s, rad/s).
    known_inside : int
        Known eigenvalues (with conjugates) inside the contour.
    unknown_inside : int
        Winding number of det P(z) with the known eigenvalues' phase removed: eigenvalues of P
        inside that are not known, minus known ones that are not eigenvalues. 0 when the known
        set inside is complete.
    points : int
        Samples (one sparse LU each).
    max_deviation : float
        Largest deviation of an accepted step from the linear extrapolation (rad).
    resolved : bool
        Every step was refined to at most :data:`PHASE_DEVIATION` (else the sample budget ran out).
    seconds : float
        Wall time.
    """

    contour: tuple
    known_inside: int
    unknown_inside: int
    points: int
    max_deviation: float
    resolved: bool
    seconds: float

    @property
    def count(self) -> int:
        """Eigenvalues of P inside the contour."""
        return self.known_inside + self.unknown_inside


def superlu(A):
    """SuperLU of the sparse square *A* (complex or real) for a structurally symmetric pattern.

    Minimum degree on ``A^T + A`` with diagonal pivots preferred (SuperLU's symmetric mode,
    threshold 0.1): the matrices of a finite-element model are structurally symmetric, for which
    this fills far less and runs orders of magnitude faster than the default column ordering.
    """
    return spla.splu(sps.csc_matrix(A), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.1,
                     options=dict(SymmetricMode=True))


def _parity(perm: np.ndarray) -> int:
    """0 for an even permutation, 1 for an odd one (n minus the number of cycles)."""
    perm = np.asarray(perm)
    seen = np.zeros(perm.size, dtype=bool)
    cycles = 0
    for i in range(perm.size):
        if not seen[i]:
            cycles += 1
            j = i
            while not seen[j]:
                seen[j] = True
                j = perm[j]
    return (perm.size - cycles) % 2


def splu_det_phase(A: sps.csc_matrix) -> float:
    """``arg det A`` (rad, modulo 2 pi) from the SuperLU factors ``Pr A Pc = L U`` (unit diagonal L)."""
    lu = superlu(A)
    u = lu.U.diagonal()
    if np.any(u == 0):
        raise ParameterError("det phase: the matrix is singular")
    phase = np.prod(u / np.abs(u))
    if (_parity(lu.perm_r) + _parity(lu.perm_c)) % 2:
        phase = -phase
    return float(np.angle(phase))


def sparse_qep(M, D, K):
    """M, D, K checked (square, same size, finite) and as CSR matrices."""
    n = square("M", M).shape[0]
    square("D", D, n)
    square("K", K, n)
    return tuple(sps.csr_matrix(a) for a in (M, D, K))


def with_conjugates(lam, rtol):
    """*lam* plus the conjugate of each member whose conjugate is not already in it (P is real)."""
    lam = np.asarray(lam, dtype=complex)
    extra = [np.conj(x) for x in lam if not np.any(np.abs(lam - np.conj(x)) <= rtol * abs(x))]
    return np.concatenate([lam, np.asarray(extra, dtype=complex)])


def clear_contour(region, known, clearance):
    """The region's rectangle with each edge moved outwards until no known eigenvalue is within *clearance* of it."""
    s0, s1, w0, w1 = region.sigma_lo, region.sigma_hi, region.omega_lo, region.omega_hi
    re, im = known.real, known.imag
    for _ in range(1000):
        near_v = (im >= w0 - clearance) & (im <= w1 + clearance)
        near_h = (re >= s0 - clearance) & (re <= s1 + clearance)
        moves = (np.any(near_v & (np.abs(re - s0) < clearance)), np.any(near_v & (np.abs(re - s1) < clearance)),
                 np.any(near_h & (np.abs(im - w0) < clearance)), np.any(near_h & (np.abs(im - w1) < clearance)))
        if not any(moves):
            break
        s0, s1 = s0 - clearance * moves[0], s1 + clearance * moves[1]
        w0, w1 = w0 - clearance * moves[2], w1 + clearance * moves[3]
    return s0, s1, w0, w1


def count_eigenvalues(M, D, K, contour, known, *, discs=(), det_phase=splu_det_phase, max_points: int = 4000,
                      min_points_per_edge: int = 8) -> RegionCount:
    """Count the eigenvalues of P inside a rectangle by the argument principle, relative to *known* ones.

    The residual phase ``arg det P(z) - sum_j arg(z - lambda_j)`` (known lambda_j) is followed
    along the edges counter-clockwise with a step control: the phase at the end of a step is
    taken on the branch nearest to its linear extrapolation from the previous step, the step
    is accepted when it deviates from it by at most :data:`PHASE_DEVIATION` (else halved), and
    the next step is at most twice as long (deviations grow as the step squared). The smooth
    far field of the many eigenvalues outside (e.g. heavily damped ones, whose phase turns many
    times along a long edge) is thus followed with long steps and never aliased, and one
    unknown eigenvalue near a step (it subtends less than pi) shows as a deviation and is
    resolved by halving. Steps are also kept shorter than half the distance to the outside of
    the certified *discs*, where the eigenvalues not known are if Arnoldi missed none: each of
    those then subtends at most pi/2 from a step, and they do not crowd at one.

    Parameters
    ----------
    M, D, K : sparse (n, n)
    contour : tuple of float
        (sigma_lo, sigma_hi, omega_lo, omega_hi) (1/s, rad/s).
    known : array of complex
        Eigenvalues believed to be all of those inside, with any others near the contour and
        the conjugates where the contour crosses the real axis.
    discs : sequence of (complex, float)
        Certified discs (centre, radius) of the passes that found *known*.
    det_phase : callable
        ``det_phase(A)`` = arg det A (rad) of a complex sparse matrix; default SuperLU.
    max_points : int
        Budget of samples (sparse LUs); when it runs out the result has ``resolved=False``.
    min_points_per_edge : int
        Longest step: the edge length over this.

    Returns
    -------
    RegionCount
    """
    t0 = time.perf_counter()
    M, D, K = sparse_qep(M, D, K)
    known = np.asarray(known, dtype=complex)
    s0, s1, w0, w1 = (float(v) for v in contour)
    corners = [complex(s0, w0), complex(s1, w0), complex(s1, w1), complex(s0, w1)]

    def margin(z):
        return max([r - abs(z - c) for c, r in discs if r > 0], default=0.0)

    def phase(z):
        return det_phase(sps.csc_matrix(z * z * M + z * D + K)) - float(np.sum(np.angle(z - known)))

    points, total, worst, resolved = 0, 0.0, 0.0, True
    for e in range(4):
        za, zb = corners[e], corners[(e + 1) % 4]
        length = abs(zb - za)
        h_max = length / min_points_per_edge
        t, h, rate, p0 = 0.0, length / 1024, 0.0, phase(za)
        points += 1
        while t < length:
            h = min(h, length - t)
            h = min(h, max(0.5 * margin(za + (zb - za) * t / length), length / 1024))
            p1 = phase(za + (zb - za) * (t + h) / length)
            points += 1
            dev = (p1 - p0 - rate * h + np.pi) % (2 * np.pi) - np.pi  # against the linear extrapolation
            if abs(dev) > PHASE_DEVIATION and h > 1e-9 * length and points < max_points:
                h *= 0.5
                continue
            resolved &= abs(dev) <= PHASE_DEVIATION
            step = rate * h + dev
            worst, total, t, p0, rate = max(worst, abs(dev)), total + step, t + h, p1, step / h
            h = min(2 * h, h_max, h * np.sqrt(0.5 * PHASE_DEVIATION / abs(dev)) if dev else h_max)
    inside = int(np.sum((known.real > s0) & (known.real < s1) & (known.imag > w0) & (known.imag < w1)))
    return RegionCount((s0, s1, w0, w1), inside, int(round(total / (2 * np.pi))), points, float(worst), bool(resolved),
                       time.perf_counter() - t0)

"""All eigenvalues of a large sparse quadratic eigenproblem in a region of the complex plane.

``P(lambda) x = (lambda^2 M + lambda D + K) x = 0`` with sparse real M (symmetric positive
definite), D and K (general), lambda = sigma + i omega in 1/s and rad/s. The region is a frequency
band times a growth-rate window, ``omega in [2 pi f_lo, 2 pi f_hi]`` (omega > 0; the conjugates
follow from the real matrices) and ``sigma in [sigma_lo, sigma_hi]`` (:class:`Region`).

Shift-invert Arnoldi on the companion linearisation
    With ``z = [x; lambda x / gamma]`` the pencil ``A z = lambda B z``,
    ``A = [[0, gamma I], [-K, -gamma D]]``, ``B = [[I, 0], [0, gamma M]]``, has the eigenvalues of P
    (gamma = max(|s|, rho / 2), rho the previous certified radius, is the size of the eigenvalues
    sought: it balances the two blocks of z and changes no eigenvalue). The
    operator ``T = (A - s B)^-1 B`` has eigenvalues ``theta = 1 / (lambda - s)``, and one
    application ``[u; v] = T [a; b]`` is one solve with P(s) and two sparse products:
    ``P(s) u = -(gamma M b + (D + s M) a)``, ``v = (a + s u) / gamma`` (from the two block rows
    ``-s u + gamma v = a`` and ``-K u - gamma (D + s M) v = gamma M b``). ``P(s)`` is factorised
    once per shift (:func:`splu_factor`, SuperLU in its symmetric mode, or any callable) and ARPACK
    (``scipy.sparse.linalg.eigs``) finds the k eigenvalues of T of largest modulus: the k
    eigenvalues of P nearest to s, ``lambda = s + 1 / theta``, and ``x`` the first block of z.

Shifts that cover the region
    The shifts lie on the line ``Re s = c`` (default the middle of the window, so slightly off the
    imaginary axis). If the k returned eigenvalues are the k nearest to s, every eigenvalue in
    the open disc ``|lambda - s| < rho`` (rho: distance of the farthest returned one, the
    certified radius) has been found. Such a disc covers the whole window over the heights
    ``|omega - Im s| <= sqrt(rho^2 - w^2)``, ``w = max(c - sigma_lo, sigma_hi - c)``, so the
    rectangle is covered exactly when these intervals cover ``[omega_lo, omega_hi]`` (a 1-D
    check, exact for shifts on one vertical line). Shifts are placed from the bottom of the band
    upwards, each at 0.8 of the previous half-height beyond the covered part; a gap left where
    eigenvalues are denser gets a shift of its own, and k is doubled when a disc is too small to
    span the window. Eigenvalues found by two shifts are merged (one-to-one matching within a
    relative distance, the most central copy kept).

Every eigenpair's backward error
    ``r(lambda, x) = ||P(lambda) x||_inf / ||(|lambda|^2 |M| + |lambda| |D| + |K|) |x| ||_inf``,
    with the entrywise absolute values of the sparse matrices (:func:`backward_errors`): the
    smallest componentwise relative perturbation of M, D, K (within their sparsity) of which the
    pair is exact.

How we know none is missed
    Three checks, each resting on its own assumption:

    1. Coverage. The certified discs cover the region (checked above). Assumption: ARPACK's k
       converged Ritz values are the k eigenvalues of T of largest modulus. Implicitly restarted
       Arnoldi from a random start vector achieves this generically, but it is not a theorem for
       a non-normal operator: an eigenvector nearly orthogonal to the start vector, or one the
       restarts filtered out, can be skipped without any sign in the converged set.
    2. A second pass (default on): the region covered again with staggered shifts (the first at
       0.4 half-heights above the first pass's) and another random start vector; an eigenvalue in
       the region found by one pass but not the other is a disagreement. Both passes miss the
       same eigenvalue only if the failure of 1 repeats for other shifts and start vectors.
    3. A count (``count=True``, :func:`~squeal.core.eigencount.count_eigenvalues`): the argument principle. The number
       of eigenvalues inside a closed contour is the winding number of ``det P(z)`` along it,
       and ``arg det P(z)`` is read from the sparse LU of P(z) (the pivots' arguments and the
       permutations' signs), independently of Arnoldi. Along the region's boundary (each edge
       moved outwards, if needed, to keep clear of the eigenvalues found) the phase of the known
       eigenvalues, ``sum arg(z - lambda_j)``, is subtracted exactly; the rest turns only with
       the eigenvalues not found, so its winding number (0 when none was missed, -1 per spurious
       one) counts the missed ones. Its step control follows the smooth far field of the
       eigenvalues outside without aliasing it, with steps shorter than the distance to the
       outside of the certified discs. Assumption: no two unknown eigenvalues crowd at one step
       of the contour so closely that their phases together turn by a whole 2 pi within it (a
       single one subtends less than pi and is seen). A close pair deleted on purpose from the
       known set next to an edge can count as one: the count catches a lone miss, the second
       pass a clustered one.

    :attr:`RegionSolve.complete` is True when every check that ran holds. On cases small enough
    for a dense QZ solve the tests also compare the set with the dense one
    (:func:`solve_region_dense`); :func:`bench_region` does so on a full model.

The count costs one sparse LU per sample, and a model with many heavily damped eigenvalues
outside the window (the phase of det P then turns many times along the band's long edges) needs
hundreds: usually more than all Arnoldi passes together, hence optional.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from ..checks import finite
from ..mode_solve import in_region
from ..errors import ParameterError
from .eigen import solve_pencil
from .eigencount import RegionCount, clear_contour, count_eigenvalues, sparse_qep, splu_det_phase, superlu, with_conjugates
from .system import SecondOrderSystem

__all__ = ["Region", "Shift", "RegionTimings", "RegionSolve", "DenseRegion", "RegionBench", "solve_region",
           "backward_errors", "splu_factor", "solve_region_dense", "bench_region"]

@dataclass(frozen=True)
class Region:
    """A frequency band times a growth-rate window: ``f_lo <= omega / (2 pi) <= f_hi``, ``sigma_lo <= sigma <= sigma_hi``.

    Attributes
    ----------
    f_lo_hz, f_hi_hz : float
        Band (Hz), ``0 <= f_lo < f_hi``.
    sigma_lo, sigma_hi : float
        Window of real parts (1/s), ``sigma_lo < sigma_hi``.
    """

    f_lo_hz: float
    f_hi_hz: float
    sigma_lo: float
    sigma_hi: float

    def __post_init__(self):
        for name in ("f_lo_hz", "f_hi_hz", "sigma_lo", "sigma_hi"):
            object.__setattr__(self, name, finite(name, getattr(self, name)))
        if not 0.0 <= self.f_lo_hz < self.f_hi_hz:
            raise ParameterError(f"region: need 0 <= f_lo_hz < f_hi_hz but found {self.f_lo_hz}, {self.f_hi_hz}")
        if not self.sigma_lo < self.sigma_hi:
            raise ParameterError(f"region: need sigma_lo < sigma_hi but found {self.sigma_lo}, {self.sigma_hi}")

    @property
    def omega_lo(self) -> float:
        """Lower edge of the band (rad/s)."""
        return 2 * np.pi * self.f_lo_hz

    @property
    def omega_hi(self) -> float:
        """Upper edge of the band (rad/s)."""
        return 2 * np.pi * self.f_hi_hz

    def contains(self, lam) -> np.ndarray:
        """Mask of *lam* in the closed rectangle with omega > 1e-12 |lambda| (one of each conjugate pair)."""
        return in_region(lam, self.sigma_lo, self.sigma_hi, self.omega_lo, self.omega_hi)


@dataclass(frozen=True)
class Shift:
    """One shift-invert Arnoldi pass.

    Attributes
    ----------
    shift : complex
        s = c + i omega_s (1/s, rad/s).
    radius : float
        Certified radius rho: every eigenvalue with ``|lambda - s| < rho`` was found (under the
        assumption of the module docstring); 0 when ARPACK did not converge.
    k : int
        Eigenvalues requested.
    found : int
        Eigenvalues returned (converged).
    in_region : int
        Of those, inside the region.
    kept : int
        Of those, in the result (the rest were found by another shift too).
    solves : int
        Applications of the shift-invert operator (solves with the factor of P(s)).
    factor_seconds, arnoldi_seconds : float
        Wall time of the factorisation of P(s) and of ARPACK.
    pass_index : int
        1 for the first covering pass, 2 for the second.
    """

    shift: complex
    radius: float
    k: int
    found: int
    in_region: int
    kept: int
    solves: int
    factor_seconds: float
    arnoldi_seconds: float
    pass_index: int = 1


@dataclass(frozen=True)
class RegionTimings:
    """Wall times (s) of one :func:`solve_region`: factorisations, ARPACK, backward errors, count and total."""

    factor: float
    arnoldi: float
    residuals: float
    count: float
    total: float


@dataclass(frozen=True)
class RegionSolve:
    """All eigenvalues of P in a region, ascending in omega.

    Attributes
    ----------
    region : Region
    eigenvalues : ndarray of complex
        lambda = sigma + i omega (1/s, rad/s), omega > 0.
    vectors : ndarray (n, m) or None
        Right eigenvectors (unit 2-norm).
    backward_errors : ndarray
        r(lambda, x) of each pair (:func:`backward_errors`).
    shifts : tuple of Shift
    covered : bool
        The certified discs of each pass cover the region.
    disagreements : ndarray of complex
        Eigenvalues in the region found by one pass and not by the other (empty without a second pass).
    count : RegionCount or None
        The independent count, unless skipped.
    timings : RegionTimings
    found : ndarray of complex
        Every eigenvalue the passes found, in the region or not (one copy each).
    """

    region: Region
    eigenvalues: np.ndarray
    vectors: np.ndarray | None
    backward_errors: np.ndarray
    shifts: tuple
    covered: bool
    disagreements: np.ndarray
    count: RegionCount | None
    timings: RegionTimings
    found: np.ndarray

    def __len__(self) -> int:
        return self.eigenvalues.size

    @property
    def complete(self) -> bool:
        """Covered, both passes agree, and (when counted) the count found no eigenvalue missing and resolved its contour."""
        counted = self.count is None or (self.count.unknown_inside == 0 and self.count.resolved)
        return self.covered and self.disagreements.size == 0 and counted

    @property
    def unstable(self) -> np.ndarray:
        """Eigenvalues with sigma > 0 (1/s, rad/s)."""
        return self.eigenvalues[self.eigenvalues.real > 0]


def splu_factor(A: sps.csc_matrix) -> Callable[[np.ndarray], np.ndarray]:
    """Factorise the complex sparse *A* with SuperLU (:func:`~squeal.core.eigencount.superlu`) and return ``b -> A^-1 b``."""
    return superlu(A).solve


def backward_errors(M, D, K, lam, X) -> np.ndarray:
    """``||P(lam) x||_inf / ||(|lam|^2 |M| + |lam| |D| + |K|) |x| ||_inf`` for each pair (column of X).

    Computed with sparse products; the denominator uses the entrywise absolute values of the
    matrices and of x, so r is a componentwise-style relative backward error, invariant under a
    change of units of the unknowns (``x = S y``, S diagonal).
    """
    M, D, K = sparse_qep(M, D, K)
    lam = np.atleast_1d(np.asarray(lam, dtype=complex))
    X = np.asarray(X).reshape(M.shape[0], lam.size)
    R = (M @ X) * lam**2 + (D @ X) * lam + K @ X
    aX, a = np.abs(X), np.abs(lam)
    W = (abs(M) @ aX) * a**2 + (abs(D) @ aX) * a + abs(K) @ aX
    den = np.max(W, axis=0)
    return np.divide(np.max(np.abs(R), axis=0), den, out=np.full(lam.size, np.inf), where=den > 0)


def _operator(M, D, K, s, solve, gamma):
    """``T = (A - s B)^-1 B`` of the scaled companion pencil (module docstring) and a call counter."""
    n = M.shape[0]
    DsM = (D + s * M).tocsr()
    calls = [0]

    def matvec(z):
        z = np.asarray(z).reshape(-1)
        a, b = z[:n], z[n:]
        u = -solve(gamma * (M @ b) + DsM @ a)
        calls[0] += 1
        return np.concatenate([u, (a + s * u) / gamma])

    return spla.LinearOperator((2 * n, 2 * n), matvec=matvec, dtype=complex), calls


@dataclass(frozen=True)
class _Run:
    """One shift's raw result: eigenvalues, vectors (x part, unit norm), certified radius and costs."""

    shift: complex
    k: int
    lam: np.ndarray
    X: np.ndarray
    radius: float
    solves: int
    factor_seconds: float
    arnoldi_seconds: float
    pass_index: int


def _arnoldi(M, D, K, s, k, factor, v0, gamma, pass_index):
    """Shift-invert Arnoldi at *s*: the k eigenvalues of P nearest to s (ARPACK, to machine precision)."""
    n = M.shape[0]
    t0 = time.perf_counter()
    solve = factor((s * s * M + s * D + K).tocsc().astype(complex))
    t1 = time.perf_counter()
    op, calls = _operator(M, D, K, s, solve, gamma)
    ncv, maxiter = min(2 * n - 1, max(2 * k + 1, 20)), 20 * n
    for _ in range(2):
        try:
            theta, Z = spla.eigs(op, k=k, which="LM", v0=v0, ncv=ncv, tol=0.0, maxiter=maxiter)
            converged = True
            break
        except spla.ArpackNoConvergence as exc:
            theta, Z, converged = exc.eigenvalues, exc.eigenvectors, False
            ncv, maxiter = min(2 * n - 1, 2 * ncv), 3 * maxiter
    ok = np.abs(theta) > 0
    lam = s + 1.0 / theta[ok]
    X = Z[:n, ok]
    X = X / np.linalg.norm(X, axis=0)
    # the open disc strictly inside the farthest returned eigenvalue (rounding of its position aside)
    radius = float(np.max(np.abs(lam - s))) * (1.0 - 1e-8) if converged and lam.size else 0.0
    return _Run(s, k, lam, X, radius, calls[0], t1 - t0, time.perf_counter() - t1, pass_index)


def _first_gap(intervals, lo, hi):
    """The lowest part of [lo, hi] that no interval covers, as (a, b), or None."""
    cur = lo
    for a, b in sorted(intervals):
        if a > cur:
            return cur, min(a, hi)
        cur = max(cur, b)
        if cur >= hi:
            return None
    return None if cur >= hi else (cur, hi)


def _cover(M, D, K, lo, hi, c, w, k, k_max, factor, v0, max_shifts, h_guess, pass_index):
    """Shifts on Re s = c from the bottom of [lo, hi] up until their discs cover the rectangle (module docstring).

    Returns the runs, whether they cover, and the first run's half-height.
    """
    runs, intervals, rho = [], [], 0.5 * (hi - lo)
    while len(runs) < max_shifts:
        gap = _first_gap(intervals, lo, hi)
        if gap is None:
            break
        a, b = gap
        ws = a if h_guess is None else (0.5 * (a + b) if b < hi else min(a + 0.8 * h_guess, b))
        for nudge in range(4):
            s = complex(c, ws + nudge * 1e-7 * max(abs(complex(c, ws)), 1.0))
            try:
                run = _arnoldi(M, D, K, s, k, factor, v0, max(abs(s), 0.5 * rho, 1.0), pass_index)
                break
            except RuntimeError:  # SuperLU: P(s) exactly singular, s is an eigenvalue
                continue
        else:
            raise ParameterError(f"solve_region: P(s) is singular at s = {s} and next to it")
        runs.append(run)
        h = np.sqrt(run.radius**2 - w**2) if run.radius > w else 0.0
        if h > 0:
            intervals.append((s.imag - h, s.imag + h))
            h_guess, rho = h, run.radius
        elif k < k_max:
            k = min(k_max, 2 * k)
        else:
            break  # even k_max eigenvalues do not span the window here
    first = next((np.sqrt(r.radius**2 - w**2) for r in runs if r.radius > w), None)
    return runs, _first_gap(intervals, lo, hi) is None, first


def _merge(runs, rtol):
    """One copy of each eigenvalue found by several runs: [(run, index, lam)], the most central copy kept.

    Candidates are taken in order of ``|lam - s| / rho`` (most central first); one from another
    run within ``rtol |lam|`` of a kept eigenvalue is the same eigenvalue, each run matching
    each kept eigenvalue at most once (so that a close pair found by both runs stays a pair).
    """
    cand = sorted((abs(l - r.shift) / r.radius if r.radius > 0 else np.inf, j, i, l)
                  for j, r in enumerate(runs) for i, l in enumerate(r.lam))
    values = np.empty(len(cand), dtype=complex)
    matched = np.zeros((len(cand), len(runs)), dtype=bool)  # kept eigenvalue q already matched in run j
    kept = []
    for _, j, i, l in cand:
        d = np.abs(values[: len(kept)] - l)
        d[matched[: len(kept), j]] = np.inf
        q = int(np.argmin(d)) if kept else -1
        if q >= 0 and d[q] <= rtol * abs(l):
            matched[q, j] = True
        else:
            values[len(kept)] = l
            matched[len(kept), j] = True
            kept.append((j, i, l))
    return kept


def _unmatched(lam, others, rtol):
    """Members of *lam* with no member of *others* within rtol |lam|."""
    others = np.asarray(others, dtype=complex)
    return np.array([x for x in lam if not np.any(np.abs(others - x) <= rtol * abs(x))], dtype=complex)


def solve_region(M, D, K, region: Region, *, k: int = 20, shift_sigma: float | None = None, vectors: bool = True,
                 second_pass: bool = True, count: bool = False, factor=splu_factor, det_phase=splu_det_phase,
                 max_shifts: int = 200, k_max: int | None = None, match_rtol: float = 1e-6,
                 seed: int = 0) -> RegionSolve:
    """All eigenvalues of ``lambda^2 M + lambda D + K`` in *region*, by shift-invert Arnoldi (module docstring).

    Parameters
    ----------
    M, D, K : sparse or dense (n, n), real
        Mass (kg, symmetric positive definite), damping (N s/m) and stiffness (N/m), any pattern.
    region : Region
    k : int
        Eigenvalues per shift (doubled, up to *k_max*, where a disc does not span the window).
    shift_sigma : float, optional
        Real part c of the shifts (1/s); default the middle of the window.
    vectors : bool
        Return the eigenvectors (they are computed anyway for the backward errors).
    second_pass : bool
        Cover the region a second time with staggered shifts and another start vector, and
        report the eigenvalues in the region that only one pass found (:attr:`RegionSolve.disagreements`).
    count : bool
        Run the independent argument-principle count (:func:`count_eigenvalues`): one sparse LU
        per sample along the boundary, usually more than all Arnoldi passes together.
    factor : callable
        ``factor(A) -> solve`` for the complex sparse P(s) (CSC), ``solve(b) = A^-1 b``; default
        :func:`splu_factor`. E.g. a wrapper of another sparse direct solver.
    det_phase : callable
        ``det_phase(A) -> arg det A`` for the count; default :func:`splu_det_phase`.
    max_shifts : int
        Shifts per pass after which covering gives up (the result then has ``covered=False``).
    k_max : int, optional
        Largest k (default 8 k, at most 2n - 3).
    match_rtol : float
        Two eigenvalues from different shifts closer than this relative distance are one.
    seed : int
        Seed of ARPACK's start vectors.

    Returns
    -------
    RegionSolve
    """
    t_start = time.perf_counter()
    if not isinstance(region, Region):
        raise ParameterError(f"region must be a Region, not {type(region).__name__}")
    M, D, K = sparse_qep(M, D, K)
    n = M.shape[0]
    if any(np.iscomplexobj(a.data) for a in (M, D, K)):
        raise ParameterError("solve_region: M, D and K must be real (the conjugate eigenvalues are not returned)")
    k_max = min(2 * n - 3, 8 * int(k) if k_max is None else int(k_max))
    k = int(k)
    if not 1 <= k <= k_max:
        raise ParameterError(f"k must be in [1, {k_max}] but found {k}")
    c = 0.5 * (region.sigma_lo + region.sigma_hi) if shift_sigma is None else finite("shift_sigma", shift_sigma)
    w = max(c - region.sigma_lo, region.sigma_hi - c)
    rng = np.random.default_rng(seed)
    lo, hi = region.omega_lo, region.omega_hi
    runs, covered, first = _cover(M, D, K, lo, hi, c, w, k, k_max, factor, rng.standard_normal(2 * n) + 0j,
                                  max_shifts, None, 1)
    disagreements = np.zeros(0, dtype=complex)
    if second_pass:
        # staggered: the first shift of the second pass lies 0.4 half-heights above the first one's
        runs2, covered2, _ = _cover(M, D, K, lo, hi, c, w, k, k_max, factor, rng.standard_normal(2 * n) + 0j,
                                    max_shifts, None if first is None else 0.5 * first, 2)
        sets = [np.array([x for _, _, x in _merge(rr, match_rtol)], dtype=complex) for rr in (runs, runs2)]
        every = [np.concatenate([u.lam for u in rr]) for rr in (runs, runs2)]
        disagreements = np.concatenate([_unmatched(sets[0][region.contains(sets[0])], every[1], match_rtol),
                                        _unmatched(sets[1][region.contains(sets[1])], every[0], match_rtol)])
        runs, covered = runs + runs2, covered and covered2

    t_res = time.perf_counter()
    kept = _merge(runs, match_rtol)
    known = np.array([l for _, _, l in kept], dtype=complex)
    sel = [kept[q] for q in np.flatnonzero(region.contains(known))]
    sel.sort(key=lambda t: t[2].imag)
    lam = np.array([l for _, _, l in sel], dtype=complex)
    X = np.stack([runs[j].X[:, i] for j, i, _ in sel], axis=1) if sel else np.zeros((n, 0), dtype=complex)
    r = backward_errors(M, D, K, lam, X)
    per_run = np.bincount(np.array([j for j, _, _ in sel], dtype=int), minlength=len(runs))
    shifts = tuple(Shift(u.shift, u.radius, u.k, u.lam.size, int(region.contains(u.lam).sum()), int(per_run[j]),
                         u.solves, u.factor_seconds, u.arnoldi_seconds, u.pass_index) for j, u in enumerate(runs))
    t_count = time.perf_counter()
    result_count = None
    if count:
        full = with_conjugates(known, match_rtol)
        contour = clear_contour(region, full, 1e-6 * max(hi, abs(region.sigma_lo), abs(region.sigma_hi)))
        discs = [(u.shift, u.radius) for u in runs] + [(np.conj(u.shift), u.radius) for u in runs]
        result_count = count_eigenvalues(M, D, K, contour, full, discs=discs, det_phase=det_phase)
    t_end = time.perf_counter()
    timings = RegionTimings(sum(u.factor_seconds for u in runs), sum(u.arnoldi_seconds for u in runs),
                            t_count - t_res, t_end - t_count, t_end - t_start)
    if not covered:
        warnings.warn(f"solve_region: the shifts did not cover the region (max_shifts={max_shifts}, k_max={k_max})",
                      RuntimeWarning, stacklevel=2)
    return RegionSolve(region, lam, X if vectors else None, r, shifts, covered, disagreements, result_count, timings,
                       np.sort_complex(known))


@dataclass(frozen=True)
class DenseRegion:
    """The dense reference: eigenvalues of P in a region from QZ of the full companion pencil.

    Attributes
    ----------
    eigenvalues : ndarray of complex
        Ascending in omega (1/s, rad/s).
    vectors, left : ndarray (n, m) or None
        Right and left eigenvectors (when computed).
    backward_errors : ndarray or None
        r(lambda, x) as in :func:`backward_errors` (with vectors).
    seconds : float
        Wall time of the dense solve.
    """

    eigenvalues: np.ndarray
    vectors: np.ndarray | None
    left: np.ndarray | None
    backward_errors: np.ndarray | None
    seconds: float


def solve_region_dense(M, D, K, region: Region, *, solver=solve_pencil, vectors: bool = True,
                       left: bool = False) -> DenseRegion:
    """Eigenvalues of P in *region* from a dense solve of all 2n (a reference for small n; minutes at n ~ 5000).

    *solver* is one of :mod:`squeal.core.eigen`'s solvers (``solver(system, left=, vectors=)``),
    default the plain QZ of the companion pencil; :func:`~squeal.core.eigen.solve_pencil_scaled`
    equilibrates first (more accurate on badly scaled models, and it needs dense 2-norms).
    """
    M, D, K = sparse_qep(M, D, K)
    n = M.shape[0]
    t0 = time.perf_counter()
    system = SecondOrderSystem(M.toarray(), D.toarray(), K.toarray(), tuple(str(i) for i in range(n)))
    lam, X, Y = solver(system, left=left, vectors=vectors or left)
    seconds = time.perf_counter() - t0
    keep = np.flatnonzero(region.contains(lam))
    keep = keep[np.argsort(lam[keep].imag, kind="stable")]
    lam = lam[keep]
    if X is None:
        return DenseRegion(lam, None, None, None, seconds)
    X = X[:, keep] / np.linalg.norm(X[:, keep], axis=0)
    Y = None if Y is None else Y[:, keep] / np.linalg.norm(Y[:, keep], axis=0)
    return DenseRegion(lam, X, Y, backward_errors(M, D, K, lam, X), seconds)


@dataclass(frozen=True)
class RegionBench:
    """:func:`bench_region`'s measurements: the sparse region solve against a dense solve in the same run.

    Attributes
    ----------
    sparse : RegionSolve
    dense : DenseRegion
    speedup : float
        Dense seconds / sparse total seconds.
    missing : ndarray of complex
        Dense eigenvalues in the region with no sparse one within *rtol* |lambda|.
    spurious : ndarray of complex
        Sparse eigenvalues with no dense one within *rtol* |lambda|.
    max_distance : float
        Largest distance from a sparse eigenvalue to the nearest dense one, relative to |lambda|.
    above_window : ndarray of complex
        Dense eigenvalues in the band growing faster than the window's sigma_hi: unstable modes
        the region left out (empty when the window holds every growth rate of the band).
    """

    sparse: RegionSolve
    dense: DenseRegion
    speedup: float
    missing: np.ndarray
    spurious: np.ndarray
    max_distance: float
    above_window: np.ndarray


def bench_region(M, D, K, region: Region, *, rtol: float = 1e-6, dense_solver=solve_pencil, **kwargs) -> RegionBench:
    """Time :func:`solve_region` against the dense QZ of the companion pencil and compare the sets.

    Eigenvalues within *rtol* |lambda| of the region's boundary can fall on either side in
    the two solves; they are not reported as missing or spurious. *kwargs* go to
    :func:`solve_region`. The dense solve of a model with n ~ 5000 takes minutes: this is a
    benchmark, not a test.
    """
    sparse = solve_region(M, D, K, region, **kwargs)
    band = solve_region_dense(M, D, K, Region(region.f_lo_hz, region.f_hi_hz, region.sigma_lo, 1e300),
                              solver=dense_solver, vectors=False)
    above = band.eigenvalues.real > region.sigma_hi
    dense = DenseRegion(band.eigenvalues[~above], None, None, None, band.seconds)
    a, b = sparse.eigenvalues, dense.eigenvalues

    def nearest(x, ys):
        return np.min(np.abs(ys - x)) / abs(x) if ys.size else np.inf

    def inner(x):  # farther than rtol |x| from the boundary
        e = rtol * abs(x)
        return (region.sigma_lo + e <= x.real <= region.sigma_hi - e) and (region.omega_lo + e <= x.imag <= region.omega_hi - e)

    missing = np.array([x for x in b if inner(x) and nearest(x, a) > rtol], dtype=complex)
    spurious = np.array([x for x in a if inner(x) and nearest(x, b) > rtol], dtype=complex)
    dist = max((nearest(x, b) for x in a), default=0.0)
    return RegionBench(sparse, dense, dense.seconds / sparse.timings.total, missing, spurious, float(dist),
                       band.eigenvalues[above])

"""Complex eigenvalue analysis of a second-order system: spectrum, noise index, solvers.

Eigenvalues lambda = sigma + i omega of ``(lambda^2 M + lambda C + K) x = 0``; sigma > 0 is a
predicted instability (a squeal candidate) and the noise index is
alpha = sigma / sqrt(sigma^2 + omega^2) (paper section 6). Of each conjugate pair one member,
omega > 0, is kept.

Solvers are callables ``solver(system, left=False, vectors=True) -> (lam, X, Y)`` taking a
:class:`~squeal.core.system.SecondOrderSystem` and returning all 2n eigenvalues, right eigenvectors
(displacement part, columns) and optionally left eigenvectors:

* :func:`solve_pencil`: the naive ``scipy.linalg.eig(A, B)`` of the Appendix A pencil (QZ);
* :func:`solve_pencil_scaled`: the same QZ after an exact equilibration (a reference for accuracy);
* :func:`solve_standard`: ``M^-1`` applied by one LU factorisation, then the standard
  eigenproblem of the companion matrix (real arithmetic when the system is real) - the default.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from .parametric import OperatingPoint
from .system import SecondOrderSystem, _dense

__all__ = ["Spectrum", "solve_pencil", "solve_pencil_scaled", "solve_standard", "spectrum", "noise_index",
           "backward_errors", "condition_numbers", "companion_attainable_accuracy"]


def noise_index(lam: np.ndarray) -> np.ndarray:
    """alpha = sigma / |lambda| (dimensionless), 0 where lambda = 0."""
    lam = np.asarray(lam)
    mag = np.abs(lam)
    return np.divide(lam.real, mag, out=np.zeros(lam.shape), where=mag > 0)


def solve_pencil(system: SecondOrderSystem, left: bool = False, vectors: bool = True):
    """All eigenvalues of ``(A + lambda B) z = 0`` by QZ (``scipy.linalg.eig(A, B)``), the baseline."""
    return _qz(system, system, 1.0, None, left, vectors)


def solve_pencil_scaled(system: SecondOrderSystem, left: bool = False, vectors: bool = True):
    """QZ on the Appendix A pencil after an exact equilibration, a reference for accuracy.

    Two changes of units leave the eigenvalues unchanged and make QZ's norm-wise backward error
    small for every eigenvalue, not only the largest: each coordinate scaled so that K has a
    unit diagonal (``x = D y``, ``D_ii = |K_ii|^-1/2``), and time scaled by
    ``gamma = sqrt(||K_s|| / ||M_s||)`` (Fan, Lin & Van Dooren 2004, the scaling under which the
    companion linearisation is backward stable for the quadratic problem; Higham, Mackey &
    Tisseur 2008). ``lambda = gamma mu`` and ``x = D y`` map the results back. LAPACK zggev
    itself only permutes, so the raw pencil of a brake (K_ii from 1e6 to 1e10 N/m, M_ii from
    1e-5 to 2 kg) loses up to eps * cond ~ 1e-5 on its most non-normal eigenvalues.
    """
    M, C, K = (_dense(a) for a in (system.M, system.C, system.K))
    kd, md = np.abs(np.diag(K)), np.abs(np.diag(M))
    # a coordinate without stiffness (a free DOF) is scaled by its mass at the mean frequency
    ratio = kd.sum() / md.sum() if md.sum() > 0 else 1.0
    s = np.where(kd > 0, kd, md * ratio)
    s = np.where(s > 0, s, 1.0)
    d = 1.0 / np.sqrt(s)
    Ms, Cs, Ks = (d[:, None] * X * d[None, :] for X in (M, C, K))
    nm = np.linalg.norm(Ms, 2)
    gamma = np.sqrt(np.linalg.norm(Ks, 2) / nm) if nm > 0 else 1.0
    scaled = SecondOrderSystem(Ms * gamma**2, Cs * gamma, Ks, system.labels)
    return _qz(system, scaled, gamma, d, left, vectors)


def _qz(system, pencil_of, gamma, d, left, vectors):
    """QZ of the first-order pencil of *pencil_of*; eigenvalues times *gamma*, vectors times *d*."""
    fo = pencil_of.to_first_order()
    n = system.n
    if not vectors and not left:
        return -gamma * scipy.linalg.eigvals(fo.A, fo.B), None, None
    if left:
        mu, Y, X = scipy.linalg.eig(fo.A, fo.B, left=True, right=True)
    else:
        mu, X = scipy.linalg.eig(fo.A, fo.B)
        Y = None
    lam = -gamma * mu
    X = X[:n] if d is None else d[:, None] * X[:n]
    if Y is not None:
        Y = _refined_left(system, lam, Y[n:] if d is None else d[:, None] * Y[n:])
    return lam, X, Y


def _refined_left(system: SecondOrderSystem, lam: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Left vectors of the quadratic problem from the pencil's, refined by one inverse-iteration step.

    The pencil's left vector is y = [a; b] with a^H = b^H (C + lam M), so b is the quadratic
    problem's left vector (b^H (lam^2 M + lam C + K) = 0). QZ gets y to eps ||A|| but b is much
    smaller than a when |lam| ||M|| >> 1, so b alone carries a large relative error; one solve
    with P(lam)^H (nearly singular, as inverse iteration wants) restores a backward error of a few eps.
    """
    M, C, K = (_dense(a) for a in (system.M, system.C, system.K))
    out = np.array(Y, dtype=complex)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
        for j, lj in enumerate(lam):
            if not np.isfinite(lj):
                continue
            P = lj * lj * M + lj * C + K
            try:
                b = scipy.linalg.solve(P.conj().T, out[:, j], check_finite=False)
            except (np.linalg.LinAlgError, ValueError):
                continue  # exactly singular: the QZ vector is already exact
            nb = np.linalg.norm(b)
            if np.isfinite(nb) and nb > 0:
                out[:, j] = b / nb
    return out


def solve_standard(system: SecondOrderSystem, left: bool = False, vectors: bool = True):
    """Eigenvalues via the companion matrix ``[[0, I], [-M^-1 K, -M^-1 C]]`` (one LU of M).

    Real systems (the real cos/sin disc basis) are solved in real arithmetic (LAPACK dgeev),
    which returns exact conjugate pairs.
    """
    M, C, K = (_dense(a) for a in (system.M, system.C, system.K))
    n = system.n
    lu = scipy.linalg.lu_factor(M, check_finite=False)
    X = scipy.linalg.lu_solve(lu, np.hstack([K, C]), check_finite=False)
    dtype = X.dtype
    A = np.zeros((2 * n, 2 * n), dtype=dtype)
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -X[:, :n]
    A[n:, n:] = -X[:, n:]
    if left:
        lam, Wl, Xr = scipy.linalg.eig(A, left=True, right=True, check_finite=False)
        # w^H = y^H B for the pencil's left vector y = [a; b], and b (the quadratic problem's
        # left vector, b^H (lam^2 M + lam C + K) = 0) solves M^H b = w_2
        Y = scipy.linalg.lu_solve(lu, Wl[n:], trans=2, check_finite=False)
    elif not vectors:
        return scipy.linalg.eigvals(A, check_finite=False, overwrite_a=True), None, None
    else:
        lam, Xr = scipy.linalg.eig(A, check_finite=False, overwrite_a=True)
        Y = None
    return lam, Xr[:n], Y


def _norm_weight(system: SecondOrderSystem, lam: np.ndarray) -> tuple[np.ndarray, tuple]:
    """``|lam|^2 ||M|| + |lam| ||C|| + ||K||`` (2-norms) per eigenvalue, with the dense matrices."""
    M, C, K = (_dense(a) for a in (system.M, system.C, system.K))
    nM, nC, nK = (np.linalg.norm(a, 2) for a in (M, C, K))
    a = np.abs(np.asarray(lam))
    return a * a * nM + a * nC + nK, (M, C, K)


def backward_errors(system: SecondOrderSystem, lam, X) -> np.ndarray:
    """Norm-wise backward error of each eigenpair of ``P(lam) = lam^2 M + lam C + K`` (Tisseur 2000).

    ``eta_j = ||P(lam_j) x_j|| / ((|lam_j|^2 ||M|| + |lam_j| ||C|| + ||K||) ||x_j||)``: the
    smallest relative perturbation of M, C and K of which (lam_j, x_j) is an exact eigenpair.
    A backward-stable solve gives a small multiple of the machine epsilon.
    """
    lam = np.atleast_1d(np.asarray(lam))
    w, (M, C, K) = _norm_weight(system, lam)
    out = np.empty(lam.size)
    for j, l in enumerate(lam):
        x = X[:, j]
        out[j] = np.linalg.norm((l * l * M + l * C + K) @ x) / (w[j] * np.linalg.norm(x))
    return out


def condition_numbers(system: SecondOrderSystem, lam, X, Y) -> np.ndarray:
    """Relative condition number of each simple eigenvalue of the quadratic problem (Tisseur 2000).

    ``kappa_j = (|lam|^2 ||M|| + |lam| ||C|| + ||K||) ||x|| ||y|| / (|lam| |y^H (2 lam M + C) x|)``
    from the right and left vectors: a relative perturbation eta of M, C and K moves lam_j by at
    most about ``eta kappa_j |lam_j|``, so ``backward_errors * condition_numbers`` bounds the
    relative error of a computed eigenvalue (to first order).
    """
    lam = np.atleast_1d(np.asarray(lam))
    w, (M, C, K) = _norm_weight(system, lam)
    out = np.empty(lam.size)
    for j, l in enumerate(lam):
        x, y = X[:, j], Y[:, j]
        den = abs(l) * abs(y.conj() @ ((2 * l) * M + C) @ x)
        out[j] = np.inf if den == 0 else w[j] * np.linalg.norm(x) * np.linalg.norm(y) / den
    return out


def companion_attainable_accuracy(system: SecondOrderSystem) -> tuple[np.ndarray, np.ndarray]:
    """(lambda, eps * kappa / |lambda|) of the balanced companion matrix that :func:`solve_standard` uses.

    kappa of a simple eigenvalue of the balanced companion ``S_b`` from its left and right
    vectors, ``||S_b|| ||x|| ||y|| / |y^H x|`` (LAPACK dgeev balances as here): the relative
    accuracy a backward-stable solve can attain for each eigenvalue. All 2n eigenvalues.
    """
    M, C, K = (_dense(a) for a in (system.M, system.C, system.K))
    n = M.shape[0]
    S = np.zeros((2 * n, 2 * n), dtype=np.result_type(M, C, K, float))
    S[:n, n:] = np.eye(n)
    S[n:] = -np.linalg.solve(M, np.hstack([K, C]))
    Sb, _ = scipy.linalg.matrix_balance(S)
    lam, W, V = scipy.linalg.eig(Sb, left=True, right=True)
    kappa = np.linalg.norm(Sb, 2) * np.linalg.norm(W, axis=0) * np.linalg.norm(V, axis=0) / np.abs(np.sum(W.conj() * V, axis=0))
    return lam, np.finfo(float).eps * kappa / np.abs(lam)


@dataclass(frozen=True)
class Spectrum:
    """Eigenvalues with omega > 0 (one of each conjugate pair), ascending in frequency.

    Attributes
    ----------
    eigenvalues : ndarray of complex
        lambda = sigma + i omega (1/s, rad/s).
    vectors : ndarray (n, m) or None
        Right eigenvectors (displacement part), unit 2-norm, in the system's coordinates.
    left : ndarray (n, m) or None
        Left eigenvectors, when requested.
    point : OperatingPoint or None
    labels : tuple of str
    """

    eigenvalues: np.ndarray
    vectors: np.ndarray | None = None
    left: np.ndarray | None = None
    point: OperatingPoint | None = None
    labels: tuple = field(default=())

    def __len__(self) -> int:
        return self.eigenvalues.size

    @property
    def sigma(self) -> np.ndarray:
        """Real parts (1/s): growth rate if > 0."""
        return self.eigenvalues.real

    @property
    def omega(self) -> np.ndarray:
        """Imaginary parts (rad/s)."""
        return self.eigenvalues.imag

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.eigenvalues.imag / (2 * np.pi)

    @property
    def noise_index(self) -> np.ndarray:
        return noise_index(self.eigenvalues)

    def unstable_mask(self, tol: float = 1e-9) -> np.ndarray:
        """sigma > tol |lambda| (the tolerance keeps rounding noise out)."""
        return self.sigma > tol * np.abs(self.eigenvalues)

    def unstable(self, tol: float = 1e-9) -> np.ndarray:
        """Indices of unstable modes, largest noise index first."""
        idx = np.flatnonzero(self.unstable_mask(tol))
        return idx[np.argsort(-self.noise_index[idx], kind="stable")]

    def select(self, idx) -> "Spectrum":
        idx = np.asarray(idx)
        return Spectrum(
            self.eigenvalues[idx],
            None if self.vectors is None else self.vectors[:, idx],
            None if self.left is None else self.left[:, idx],
            self.point,
            self.labels,
        )

    def band(self, low_hz: float = 0.0, high_hz: float = np.inf) -> "Spectrum":
        """Modes with low_hz <= frequency <= high_hz."""
        f = self.frequency_hz
        return self.select(np.flatnonzero((f >= low_hz) & (f <= high_hz)))


def spectrum(system: SecondOrderSystem, solver=solve_standard, *, left: bool = False, point=None, tol: float = 1e-12,
             vectors: bool = True) -> Spectrum:
    """Solve *system* with *solver* and keep omega > 0 (one of each pair), ascending.

    Eigenvalues with |omega| <= tol |lambda| (over-damped or static) are dropped. With
    ``vectors=False`` only eigenvalues are computed (faster; no participation, no tracking).
    """
    lam, X, Y = solver(system, left=left, vectors=vectors)
    keep = lam.imag > tol * np.maximum(np.abs(lam), 1e-300)
    if X is None:
        lam = lam[keep]
        lam = lam[np.argsort(lam.imag, kind="stable")]
        return Spectrum(lam, None, None, point, system.labels)
    lam, X = lam[keep], X[:, keep]
    Y = None if Y is None else Y[:, keep]
    order = np.argsort(lam.imag, kind="stable")
    lam, X = lam[order], X[:, order]
    X = X / np.linalg.norm(X, axis=0)
    if Y is not None:
        Y = Y[:, order]
        Y = Y / np.linalg.norm(Y, axis=0)
    return Spectrum(lam, X, Y, point, system.labels)

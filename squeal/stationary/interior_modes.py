"""The fixed-interface modes of a Craig-Bampton reduction: the lowest eigenpairs of ``(K_ii, M_ii)``.

``K_ii Phi = M_ii Phi Lambda``, ``Phi^T M_ii Phi = I``, in shift-invert at 0 with the interior
factor (:func:`squeal.stationary.interior_factor.factorize_spd`; nothing dense of interior size
is inverted). :func:`fixed_interface_modes` keeps every mode up to a cut-off, or exactly
*n_modes*, by

* a block Krylov method with full M-reorthogonalisation and Rayleigh-Ritz (``"block"``, 16
  right-hand sides per solve): it grows its Krylov space until the first Ritz value above the
  cut-off has converged;
* ARPACK (``"arpack"``, :func:`scipy.sparse.linalg.eigsh` with ``OPinv = K_ii^{-1}``): it grows
  its request until the highest mode found passes the cut-off (the 3-D Weyl law N ~ f^3
  predicts the next request);
* a dense generalised eigen solve for an interior of at most :data:`DENSE_INTERIOR` DOFs.

:func:`m_orthonormal` (M-orthonormalisation against a basis) serves the block method and the
residual-inertia vectors (:mod:`squeal.stationary.static_modes`).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
import scipy.sparse.linalg as spla

__all__ = ["DENSE_INTERIOR", "EIGENSOLVERS", "fixed_interface_modes", "m_orthonormal"]

#: Interiors up to this size are solved with a dense generalised eigen solve (no inverse).
DENSE_INTERIOR = 400

#: Eigen solvers for the fixed-interface modes (``eigensolver=``).
EIGENSOLVERS = ("arpack", "block")


def _arpack_modes(Kii, Mii, fact, lam_cut, n_modes, n_start: int = 20):
    """ARPACK (eigsh) in shift-invert mode at 0 with ``OPinv = K_ii^{-1}``, one vector per solve."""
    ni = Kii.shape[0]
    op = fact.as_operator()
    v0 = np.random.default_rng(20240531).standard_normal(ni)
    k = n_modes if n_modes is not None else n_start
    kmax = ni - 2
    while True:
        k = max(1, min(k, kmax))
        lam, phi = spla.eigsh(Kii, k=k, M=Mii, sigma=0.0, which="LM", OPinv=op, v0=v0)
        order = np.argsort(lam)
        lam, phi = lam[order], phi[:, order]
        if n_modes is not None:
            return lam, phi
        if lam[-1] > lam_cut or k == kmax:
            keep = lam <= lam_cut
            return lam[keep], phi[:, keep]
        # N(f) ~ f^3 for a 3-D body: lambda ~ f^2, so N ~ lambda^1.5
        grow = (lam_cut / max(lam[-1], 1e-300)) ** 1.5
        k = int(min(4 * k, math.ceil(1.15 * k * grow) + 8))


def m_orthonormal(W: np.ndarray, Mii, Q: np.ndarray):
    """W made M-orthogonal to the M-orthonormal Q and M-orthonormal itself: ``(W, M W)``.

    Classical Gram-Schmidt twice in the M inner product (``Q^T M W`` as ``Q^T (M W)``: no
    ``M Q`` is stored), then an eigen decomposition of the Gram matrix drops the directions
    already in span(Q) and orthonormalises (a second, polishing pass drops any that lost
    orthogonality). Three products with M per block.
    """
    MW = Mii @ W
    scale = float(np.max(np.einsum("ij,ij->j", W, MW), initial=0.0))
    for _ in range(2):
        if Q.shape[1]:
            W = W - Q @ (Q.T @ MW)
            MW = Mii @ W
    for threshold in (1e-18 * scale, 1e-10):
        G = W.T @ MW
        d, V = scipy.linalg.eigh(0.5 * (G + G.T))
        keep = d > threshold
        S = V[:, keep] / np.sqrt(d[keep])
        W, MW = W @ S, MW @ S
    return W, MW


def _block_krylov_modes(Kii, Mii, fact, lam_cut, n_modes, block: int = 16, tol: float = 1e-6):
    """Block shift-invert Krylov with full M-reorthogonalisation and Rayleigh-Ritz.

    The Krylov space of ``K_ii^{-1} M_ii`` is grown *block* vectors at a time, so every
    factorised solve has *block* right-hand sides: a sparse triangular solve is memory bound, and
    on a mid-sized interior a block shares the reads of the factor (on the fine mesh the gain is
    small: README, "Performance"). After each block the pencil
    is projected on the M-orthonormal basis Q (preallocated, grown by doubling); it stops when
    the Ritz pairs up to and including the first one above the cut-off (or the first
    *n_modes*) have relative residuals ``|K x - theta M x| / |theta M x| <= tol``. Shift-invert at
    0 converges the lowest eigenvalues first, so a converged Ritz value above the cut-off means
    none below it is missing; the highest wanted pair is checked first and the others only once
    it has converged. A residual of 1e-6 puts the eigenvalue within ~1e-12 (it is quadratic in
    the residual) and needs fewer solves than 1e-9 (about 15 % fewer on the default reference
    brake).
    """
    ni = Kii.shape[0]
    s = min(block, ni)
    rng = np.random.default_rng(20240531)
    cap = ni - 1
    room = min(cap + s, 16 * s)
    Q = np.empty((ni, room))
    k = 0
    A = np.zeros((0, 0))  # Q^T K Q
    X = rng.standard_normal((ni, s))
    MX = Mii @ X

    def residuals(Y, th):
        x = Q[:, :k] @ Y
        Mx = Mii @ x
        R = Kii @ x - Mx * th
        return np.linalg.norm(R, axis=0) / np.maximum(np.abs(th) * np.linalg.norm(Mx, axis=0), 1e-300)

    while True:
        W, MW = m_orthonormal(fact.solve(MX), Mii, Q[:, :k])
        m = W.shape[1]
        if m:
            KW = Kii @ W
            if k + m > room:
                room = min(max(2 * room, k + m), cap + s)
                Q = np.concatenate([Q[:, :k], np.empty((ni, room - k))], axis=1)
            B = Q[:, :k].T @ KW
            A = np.block([[A, B], [B.T, W.T @ KW]]) if k else W.T @ KW
            A = 0.5 * (A + A.T)
            Q[:, k : k + m] = W
            k += m
        theta, Y = scipy.linalg.eigh(A)
        if n_modes is not None:
            want = n_keep = n_modes
        else:
            n_keep = int(np.searchsorted(theta, lam_cut, side="right"))
            want = n_keep + 1  # and the first Ritz value above the cut-off
        full = k >= cap
        if want <= theta.size or full:
            want, n_keep = min(want, theta.size), min(n_keep, theta.size)
            converged = full or (
                residuals(Y[:, want - 1 : want], theta[want - 1 : want])[0] <= tol  # the highest first: cheap
                and np.all(residuals(Y[:, :want], theta[:want]) <= tol)
            )
            if converged:
                return theta[:n_keep], Q[:, :k] @ Y[:, :n_keep]
        X, MX = W, MW
        if X.shape[1] < s:  # the block lost rank: top it up with fresh random directions
            extra = rng.standard_normal((ni, s - X.shape[1]))
            extra = extra - Q[:, :k] @ (Q[:, :k].T @ (Mii @ extra))
            X = np.hstack([X, extra])
            MX = Mii @ X
        if k + X.shape[1] > cap:
            X, MX = X[:, : max(cap - k, 1)], MX[:, : max(cap - k, 1)]


def fixed_interface_modes(Kii, Mii, fact, lam_cut: float | None, n_modes: int | None, method: str = "arpack"):
    """Lowest eigenpairs of (K_ii, M_ii): all below *lam_cut*, or exactly *n_modes*."""
    ni = Kii.shape[0]
    if n_modes == 0:
        return np.zeros(0), np.zeros((ni, 0))
    if ni <= DENSE_INTERIOR:
        lam, phi = scipy.linalg.eigh(Kii.toarray(), Mii.toarray())
        keep = np.arange(min(n_modes, ni)) if n_modes is not None else np.flatnonzero(lam <= lam_cut)
        return lam[keep], phi[:, keep]
    if method == "block":
        return _block_krylov_modes(Kii, Mii, fact, lam_cut, n_modes)
    return _arpack_modes(Kii, Mii, fact, lam_cut, n_modes)

"""The interior's static answers to the boundary in a Craig-Bampton reduction.

* :func:`constraint_modes`: ``Psi = -K_ii^{-1} K_ib``, solved in column blocks of at most
  :data:`CONSTRAINT_BLOCK_BYTES`, each block used at once for the boundary blocks of the reduced
  matrices (Psi is the only dense interior x boundary array; ``M_ii Psi`` is never formed whole).
* :func:`residual_inertia_vectors`: the interior's static response to the constraint modes'
  inertia, ``K_ii^{-1} (M_ii Psi + M_ib) x_b``, the leading term of the truncation error of
  plain Craig-Bampton, sampled by a randomised range finder (:data:`RESIDUAL_VECTORS` vectors by
  default) on a Gaussian block of boundary motions drawn on the full model's DOFs
  (:func:`boundary_sample`).

Both take the interior factor (:mod:`squeal.stationary.interior_factor`).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sps

from .interior_modes import m_orthonormal

__all__ = ["CONSTRAINT_BLOCK_BYTES", "RESIDUAL_VECTORS", "boundary_sample", "constraint_modes", "residual_inertia_vectors"]

#: Dense right-hand-side blocks of the constraint modes are at most this many bytes (column blocks
#: of ``Psi = -K_ii^{-1} K_ib``; the fine reference brake's 216,355 interior DOFs get blocks of 77
#: columns, the default one's 22,120 a single block). A PARDISO solve costs the same per
#: right-hand side in any block; SuperLU's gain little beyond ~100.
CONSTRAINT_BLOCK_BYTES = 2**27

#: Residual-inertia vectors of :func:`~squeal.stationary.reduction.craig_bampton` by default (see
#: :func:`residual_inertia_vectors`).
RESIDUAL_VECTORS = 32


def constraint_modes(fact, Kib, Mii, Mib, Kbb, Mbb, phi, block_columns: int | None = None):
    """Constraint modes ``Psi = -K_ii^{-1} K_ib`` in column blocks, and the boundary blocks of the reduction.

    Every block is solved, stored into ``Psi`` (the only dense interior x boundary array) and
    used at once: ``Y = M_ii Psi_J``, the upper block triangle ``Psi_{:J}^T Y`` of ``Psi^T M_ii
    Psi`` (the lower is its mirror: half the flops of the full product) and ``Y^T Phi``. No
    ``M_ii Psi`` of full size is formed. One block (the default for an interior up to
    :data:`CONSTRAINT_BLOCK_BYTES` / (8 n_b)) is the plain dense computation.

    Returns
    -------
    psi : (n_i, n_b) Fortran-ordered
    Kbb_red : ``K_bb + K_bi Psi`` (symmetrised)
    Mbb_red : ``M_bb + M_bi Psi + Psi^T M_ib + Psi^T M_ii Psi`` (symmetrised)
    Mbq : ``(M_bi + Psi^T M_ii) Phi``
    """
    ni, nb = Kib.shape
    nq = phi.shape[1]
    if block_columns is None:
        block_columns = max(16, int(CONSTRAINT_BLOCK_BYTES // (8 * max(ni, 1))))
    bs = max(1, min(int(block_columns), nb))
    Kib = sps.csc_matrix(Kib)
    KbiT, MbiT = Kib.T.tocsr(), sps.csr_matrix(Mib).T.tocsr()
    psi = np.empty((ni, nb), order="F")
    KbiPsi = np.empty((nb, nb))
    MbiPsi = np.empty((nb, nb))
    PtMP = np.empty((nb, nb))
    Mbq = np.empty((nb, nq))
    starts = list(range(0, nb, bs))
    for j0 in starts:
        j1 = min(nb, j0 + bs)
        X = np.ascontiguousarray(fact.solve(Kib[:, j0:j1].toarray(order="F")))  # sparse products want C order
        np.negative(X, out=X)
        KbiPsi[:, j0:j1] = KbiT @ X
        MbiPsi[:, j0:j1] = MbiT @ X
        Y = Mii @ X
        psi[:, j0:j1] = X
        del X
        PtMP[:j1, j0:j1] = psi[:, :j1].T @ Y
        Mbq[j0:j1] = Y.T @ phi
        del Y
    for j0 in starts:
        j1 = min(nb, j0 + bs)
        PtMP[j1:, j0:j1] = PtMP[j0:j1, j1:].T
    Kbb_red = Kbb + KbiPsi
    Kbb_red = 0.5 * (Kbb_red + Kbb_red.T)
    Mbb_red = Mbb + MbiPsi + MbiPsi.T + PtMP  # M_bb + M_bi Psi + Psi^T M_ib + Psi^T M_ii Psi
    Mbb_red = 0.5 * (Mbb_red + Mbb_red.T)
    Mbq += Mib.T @ phi
    return psi, Kbb_red, Mbb_red, Mbq


def boundary_sample(n: int, phys: np.ndarray, G_g, p: int, seed: int = 20261214) -> np.ndarray:
    """A Gaussian block of *p* boundary motions, drawn on the full model's DOFs (n_b x p).

    The draw ``r`` (n x p, fixed seed) is over the physical DOFs of the full model; the boundary
    coordinates take ``r[phys]`` (physical boundary DOFs) and ``G_g^T r`` (the generalised
    coordinates ``g = G_g^T x``). So the sample is the same physical motion whatever basis the
    coordinates have: the eigenvectors of a spring block with a repeated eigenvalue (the lateral
    piston seal of the reference brake: gap 2e-15) and the pivot DOFs chosen among tied candidates
    are decided by rounding, and so by the BLAS kernel and thread count; a draw made in those
    coordinates made the residual vectors, and with them the reduced model, depend on it (on the
    default reference brake the coupled eigenvalues moved by ~6e-4 relative between 1 and 2
    OpenBLAS threads, far above rounding).
    """
    r = np.random.default_rng(seed).standard_normal((n, p))
    parts = [r[np.asarray(phys, dtype=int)]]
    if G_g is not None and G_g.shape[1]:
        parts.append(np.asarray(sps.csc_matrix(G_g).T @ r))
    return np.vstack(parts)


def residual_inertia_vectors(fact, Kib, Mii, Mib, phi, p: int, seed: int = 20261214, sample=None) -> np.ndarray:
    """*p* vectors of the interior's static response to the inertia of the constraint modes.

    A boundary motion ``x_b`` drives the interior through ``Psi x_b`` and, at frequency omega,
    loads it with the inertia ``omega^2 (M_ii Psi + M_ib) x_b``; the fixed-interface modes above
    the cut-off answer it statically, ``K_ii^{-1} (M_ii Psi + M_ib) x_b``, and that is what plain
    Craig-Bampton leaves out (the leading term of its truncation error). The range of that map is
    sampled with a Gaussian block ``R`` (n_b x p, fixed seed: a randomised range finder), with
    ``Psi R = -K_ii^{-1} K_ib R``: 2p solves with the factor, no Psi needed. The vectors are
    M-orthonormalised against the modes *phi* and join them in the caller's Rayleigh-Ritz, so
    the reduction stays a Ritz method (reduced frequencies are upper bounds) with the interior
    block diagonal. The error below the band top falls as *p* grows (:data:`RESIDUAL_VECTORS`
    is the default); ``tests/test_reduction.py`` and ``squeal bench stationary`` measure it
    (README, "Stationary parts"). *sample* (n_b x p, from
    :func:`boundary_sample`) replaces the draw in the boundary coordinates, which depends on their
    basis.
    """
    if sample is None:
        R = np.random.default_rng(seed).standard_normal((Kib.shape[1], p))
    else:
        R = np.asarray(sample, dtype=float)
        if R.shape != (Kib.shape[1], p):
            raise AssertionError(f"residual-inertia sample: expected {(Kib.shape[1], p)} but found {R.shape}")
    psi_r = -fact.solve(np.asarray(Kib @ R))
    Y = fact.solve(np.asarray(Mii @ psi_r + Mib @ R))
    Y, _ = m_orthonormal(np.asarray(Y), Mii, phi)
    return Y

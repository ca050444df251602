"""The evaluation kernel of a mode-wise parametric reduction: numpy and scipy only (no squeal imports).

:class:`squeal.core.parametric_reduction.ParametricReduction` keeps every tracked mode's block
as a padded stack of projected terms (``pack``: see :func:`solve_modes`); this module turns the
terms' weights at a point into the modes' eigenvalues and reduced vectors. It is the base layer
of the library and is also shipped inside the FMU of a reduction (:func:`fmu.build.build_fmu`
copies this file as ``<module>_mode_solve.py``), so the FMU computes with the library's own code:
the same operations in the same order, hence the same bits.

``pack`` (a mapping of arrays):

``M``, ``C``, ``K`` : (n_terms, n_modes, m, m)
    Each term's projection onto each mode's block basis, padded with zeros to the largest block size m.
``pad`` : (n_modes, m) of bool
    True where an entry is padding (a decoupled DOF, put far above every eigenvalue of interest).
``anchors`` : (n_modes, n_snapshots) of complex
    Each mode's exact eigenvalue (1/s, rad/s) at each snapshot (NaN where it was not found).
``starts`` : (n_modes, n_snapshots, m) of complex
    Each mode's snapshot eigenvector in its block's coordinates.
``block`` : (n_modes,) of int, optional
    Each mode's block number (modes of one block share their terms).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.optimize

__all__ = ["combine", "distinct", "in_region", "nearest_ritz", "ritz_pairs", "present", "rqi", "size_classes", "snapshot_order", "solve_modes",
           "solve_padded", "starts", "unit_coordinates"]


def unit_coordinates(values, lower, upper) -> np.ndarray:
    """``(values - lower) / (upper - lower)`` elementwise: a point (or rows of points) in the unit box of the ranges."""
    return (np.asarray(values, dtype=float) - np.asarray(lower, dtype=float)) / (
        np.asarray(upper, dtype=float) - np.asarray(lower, dtype=float))


def snapshot_order(snapshots: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Indices of the *snapshots* (rows, unit coordinates) ordered by Euclidean distance to *x* (ties: first taken first)."""
    snapshots = np.asarray(snapshots, dtype=float).reshape(-1, np.size(x))
    return np.argsort(np.linalg.norm(snapshots - np.asarray(x, dtype=float), axis=1), kind="stable")


def combine(weights, stack: np.ndarray) -> np.ndarray:
    """``sum_i weights[i] stack[i]`` over the terms (zeros of one term's shape when there is no term)."""
    if not stack.shape[0]:
        return np.zeros(stack.shape[1:])
    return np.tensordot(np.array(weights), stack, axes=1)


def in_region(lam, sigma_lo: float, sigma_hi: float, omega_lo: float, omega_hi: float) -> np.ndarray:
    """``sigma_lo <= Re <= sigma_hi``, ``omega_lo <= Im <= omega_hi`` and ``Im > 1e-12 |lam|`` (one of each conjugate pair)."""
    lam = np.asarray(lam)
    return ((lam.real >= sigma_lo) & (lam.real <= sigma_hi) & (lam.imag >= omega_lo) & (lam.imag <= omega_hi)
            & (lam.imag > 1e-12 * np.abs(lam)))


def starts(anchors: np.ndarray, starts: np.ndarray, order: np.ndarray):
    """Per mode, its eigenvalue and reduced vector at the nearest snapshot where it was found."""
    lam = np.empty(anchors.shape[0], complex)
    X = np.empty((anchors.shape[0], starts.shape[2]), complex)
    for i in range(anchors.shape[0]):
        s = order[np.argmax(~np.isnan(anchors[i, order]))]
        lam[i], X[i] = anchors[i, s], starts[i, s]
    return lam, X


def rqi(M, D, K, lam, x, iterations: int, norms=None):
    """Batched two-sided Rayleigh quotient iteration for ``(lam^2 M + lam D + K) x = 0`` (one eigenvalue per batch entry).

    Each step: ``x <- P(lam)^-1 P'(lam) x``, ``y <- P(lam)^-T P'(lam)^T y`` and lam the root of
    ``y^T P(lam) x = 0`` nearest the current one. Converged: the small residual
    ``||P(lam) x|| / ((|lam|^2 ||M|| + |lam| ||D|| + ||K||) ||x||)`` below 100 eps.

    *norms*: the (||M||, ||D||, ||K||) of each entry for the criterion (default those of M, D, K; give
    those without the padding DOFs, whose large stiffness would make it loose). A converged entry
    is left as it is; the others iterate on.

    Returns (lam, x, y, converged) per batch entry.
    """
    eps = np.finfo(float).eps
    if norms is None:
        norms = np.linalg.norm(M, axis=(1, 2)), np.linalg.norm(D, axis=(1, 2)), np.linalg.norm(K, axis=(1, 2))
    lam = np.array(lam, dtype=complex)
    x = x / np.linalg.norm(x, axis=1, keepdims=True)
    y = x.copy()
    ok = np.zeros(lam.size, bool)
    act = np.arange(lam.size)  # entries still iterating (a converged one is left as it is)
    for _ in range(iterations):
        Ma, Da, Ka, la = M[act], D[act], K[act], lam[act][:, None, None]
        P = la ** 2 * Ma + la * Da + Ka
        dP = 2 * la * Ma + Da
        try:
            xa = np.linalg.solve(P, dP @ x[act][..., None])[..., 0]
            ya = np.linalg.solve(np.swapaxes(P, 1, 2), np.swapaxes(dP, 1, 2) @ y[act][..., None])[..., 0]
        except np.linalg.LinAlgError:  # an exactly singular P(lam): lam is an eigenvalue to working precision
            break
        xa = xa / np.linalg.norm(xa, axis=1, keepdims=True)
        ya = ya / np.linalg.norm(ya, axis=1, keepdims=True)
        yt, xc = ya[:, None, :], xa[..., None]
        a = (yt @ (Ma @ xc))[:, 0, 0]
        b = (yt @ (Da @ xc))[:, 0, 0]
        c = (yt @ (Ka @ xc))[:, 0, 0]
        disc = np.sqrt(b * b - 4 * a * c)
        r1, r2 = (-b + disc) / (2 * a), (-b - disc) / (2 * a)
        l0 = lam[act]
        lnew = np.where(np.abs(r1 - l0) <= np.abs(r2 - l0), r1, r2)
        lam[act], x[act], y[act] = lnew, xa, ya
        ln = lnew[:, None, None]
        res = np.linalg.norm(((ln ** 2 * Ma + ln * Da + Ka) @ xc)[..., 0], axis=1)
        al = np.abs(lnew)
        ok[act] = res <= 100 * eps * (al ** 2 * norms[0][act] + al * norms[1][act] + norms[2][act])
        act = act[~ok[act]]
        if not act.size:
            break
    return lam, x, y, ok & np.isfinite(lam)


def ritz_pairs(M, D, K, anchors):
    """The Ritz values of one block assigned one-to-one to *anchors* (the smallest total distance) by a
    dense eigen solve, with their right and left vectors: (lam (k,), X (k, m), Y (k, m))."""
    m = M.shape[0]
    A = np.block([[np.zeros((m, m)), np.eye(m)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    ritz, Z = np.linalg.eig(A)
    anchors = np.atleast_1d(np.asarray(anchors, dtype=complex))
    _, cols = scipy.optimize.linear_sum_assignment(np.abs(ritz[None, :] - anchors[:, None]))
    lam = ritz[cols]
    X = (Z[:m, cols] / np.linalg.norm(Z[:m, cols], axis=0)).T
    Y = np.array([scipy.linalg.svd((l * l * M + l * D + K).T)[2][-1].conj() for l in lam])
    return lam, X, Y


def nearest_ritz(M, D, K, anchor):
    """The Ritz value of one block nearest *anchor* by a dense eigen solve, with its right and left vectors."""
    lam, X, Y = ritz_pairs(M, D, K, [anchor])
    return lam[0], X[0], Y[0]


def distinct(lam, blocks, rtol: float = 1e-9) -> np.ndarray:
    """Per entry: no other entry of its block (*blocks*: block number per entry) has its eigenvalue to *rtol*."""
    lam = np.asarray(lam)
    same = (np.abs(lam[:, None] - lam[None, :]) <= rtol * np.abs(lam)[:, None]) & (blocks[:, None] == blocks[None, :])
    return same.sum(axis=1) == 1


def size_classes(sizes, ratio: float = 1.25):
    """[(indices, m)]: the entries grouped by size, each group's sizes within *ratio* of its smallest, m its largest."""
    sizes = np.asarray(sizes)
    order = np.argsort(sizes, kind="stable")
    out, start = [], 0
    for k in range(1, order.size + 1):
        if k == order.size or sizes[order[k]] > ratio * sizes[order[start]]:
            idx = np.sort(order[start:k])
            out.append((idx, int(sizes[idx].max())))
            start = k
    return out


def present(anchors: np.ndarray, order: np.ndarray, full=None) -> np.ndarray:
    """Per mode: found at the nearest snapshot with a region solve (*full*: per snapshot, default all).

    A mode absent there lay outside the snapshots' widened region at the snapshot nearest the
    point; it is taken as outside the region at the point too (the margin is for that)."""
    first = order[0] if full is None else next((s for s in order if full[s]), order[0])
    return ~np.isnan(anchors[:, first])


def solve_padded(Mb, Db, Kb, pad, anchors, starts_, order, *, iterations: int = 8, method: str = "rqi", blocks=None):
    """Every mode's eigenvalue and reduced right and left vectors from its assembled block (*Mb*, *Db*, *Kb*: (n_modes, m, m)).

    The padding DOFs get mass 1 and stiffness ``(100 max |anchor|)^2`` (decoupled, far above the
    region); each mode starts from its eigenvalue and vector at the first snapshot of *order*
    where it was found. ``method="rqi"``: :func:`rqi`, with :func:`nearest_ritz` for the modes it
    does not converge for; ``"eig"``: :func:`nearest_ritz` for every mode. *blocks* (the block number
    of each mode; modes of one block share their terms): where two modes of one block end on one
    eigenvalue (rotating or veering modes), the block's Ritz values are assigned one-to-one to its
    modes by distance to their starting eigenvalues (:func:`ritz_pairs`), so that none is lost.
    """
    if method not in ("rqi", "eig"):
        raise ValueError(f"solve_modes: method must be 'rqi' or 'eig' but found {method!r}")
    lam0, x0 = starts(anchors, starts_, order)
    big = (100.0 * np.nanmax(np.abs(anchors), initial=1.0)) ** 2
    norms = tuple(np.linalg.norm(A, axis=(1, 2)) for A in (Mb, Db, Kb))  # of the blocks themselves, before padding
    i, j = np.nonzero(pad)
    Mb, Kb = Mb.astype(np.result_type(Mb, Kb, Db)), Kb.astype(np.result_type(Mb, Kb, Db))
    Mb[i, j, j], Kb[i, j, j] = 1.0, big
    if method == "rqi":  # in classes of similar block size, each cut to its largest (the padding is trailing)
        lam, X, Y = lam0.copy(), np.zeros_like(x0), np.zeros_like(x0)
        ok = np.zeros(lam0.size, bool)
        for idx, m in size_classes((~pad).sum(axis=1)):
            c = np.ix_(idx, np.arange(m), np.arange(m))
            lam[idx], X[idx, :m], Y[idx, :m], ok[idx] = rqi(Mb[c], Db[c], Kb[c], lam0[idx], x0[idx, :m], iterations,
                                                            tuple(nrm[idx] for nrm in norms))
    else:
        lam, X, Y, ok = lam0.copy(), x0.copy(), x0.copy(), np.zeros(lam0.size, bool)
    for k in np.flatnonzero(~ok):
        lam[k], X[k], Y[k] = nearest_ritz(Mb[k], Db[k], Kb[k], lam0[k])
    if blocks is not None:  # two modes of one block on one Ritz value: the block's Ritz values one-to-one to its modes
        for b in np.unique(blocks[~distinct(lam, blocks)]):
            k = np.flatnonzero(blocks == b)
            lam[k], X[k], Y[k] = ritz_pairs(Mb[k[0]], Db[k[0]], Kb[k[0]], lam0[k])
    return lam, X, Y


def solve_modes(pack, weights, order, *, iterations: int = 8, method: str = "rqi"):
    """(eigenvalues (n_modes,), X (n_modes, m), Y (n_modes, m), present (n_modes,)) of the modes of *pack*
    (module docstring) at the point where the terms weigh *weights* = {"M": [...], "C": [...], "K": [...]},
    started from the snapshots in *order* (:func:`snapshot_order`). ``Y[i] @ P_i(lambda_i) ~ 0``: left
    vectors. A mode not :func:`present` there is not solved: its eigenvalue is NaN, its vectors 0."""
    here = present(pack["anchors"], order, pack.get("full"))
    n, m = pack["pad"].shape
    lam = np.full(n, np.nan, complex)
    X, Y = np.zeros((n, m), complex), np.zeros((n, m), complex)
    idx = np.flatnonzero(here)
    if idx.size:
        Mb, Db, Kb = (combine(weights[key], pack[key][:, idx]) for key in ("M", "C", "K"))
        lam[idx], X[idx], Y[idx] = solve_padded(Mb, Db, Kb, pack["pad"][idx], pack["anchors"][idx], pack["starts"][idx],
                                                order, iterations=iterations, method=method,
                                                blocks=None if pack.get("block") is None else np.asarray(pack["block"])[idx])
    return lam, X, Y, here

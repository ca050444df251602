"""The boundary of a Craig-Bampton reduction and the coordinates ``x'`` it is taken in.

:func:`boundary_dofs` gives the physical boundary (contact DOFs, extra DOFs and, in the physical
mode, every spring DOF). In the generalised mode (:mod:`squeal.stationary.reduction`,
"Generalised boundary") :func:`classify_boundary_springs` sorts the springs into exact and
projected ones and :func:`generalised_boundary` changes the coordinates (``x = P x'``, the
generalised spring coordinates of :mod:`squeal.stationary.spring_coordinates`) and transforms
M and K; :func:`physical_boundary` is the physical mode. A :class:`ReductionBoundary` holds
either, and :func:`interior_dofs` the rest of ``x'``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sps

from ..errors import ParameterError
from .model import StationaryModel
from .spring_coordinates import GeneralisedCoordinates, classify_springs, generalised_coordinates, nonzero_dofs

__all__ = ["ReductionBoundary", "boundary_dofs", "classify_boundary_springs", "generalised_boundary", "interior_dofs",
           "physical_boundary"]


def _extra_dofs(model: StationaryModel, extra) -> np.ndarray:
    if extra is None:
        return np.zeros(0, dtype=int)
    idx = []
    for e in list(extra):
        if isinstance(e, tuple):
            idx.append(model.dof(*e))
        else:
            try:
                k = int(e)
            except (TypeError, ValueError):
                raise ParameterError(f"boundary: expected DOF indices or (node, direction) pairs but found {e!r}") from None
            if not 0 <= k < model.n or k != e:
                raise ParameterError(f"boundary: DOF index {e!r} outside 0..{model.n - 1}")
            idx.append(k)
    return np.asarray(idx, dtype=int)


def boundary_dofs(model: StationaryModel, extra=None, springs: bool = True) -> np.ndarray:
    """Sorted full-model indices of the physical Craig-Bampton boundary.

    Every contact-node DOF (r, theta, z), with *springs* every DOF with a nonzero row or column
    in a spring matrix (the ``boundary_springs="physical"`` boundary), and *extra*: DOF
    indices, or ``(node, direction)`` pairs.
    """
    parts = [np.concatenate(model.contact_dofs()), _extra_dofs(model, extra)]
    if springs:
        for s in model.springs:
            parts.append(nonzero_dofs(s.matrix))
    return np.unique(np.concatenate(parts).astype(int))


@dataclass(frozen=True)
class ReductionBoundary:
    """The boundary of a reduction and the coordinates ``x'`` it lives in.

    ``x' = x`` (physical mode: *gc* None, every spring on b x b) or ``x' = [x_rest; g]``
    (generalised mode).

    Attributes
    ----------
    phys : ndarray of int
        Full indices of the physical boundary DOFs, ascending.
    b : ndarray of int
        ``x'`` indices of the boundary: the physical DOFs, then the g coordinates.
    exact : tuple of (SpringTerm, sparse G, ndarray w)
        The springs on their own g coordinates, with their factors ``K_j = G diag(w) G^T``.
    projected : tuple of SpringTerm
        Springs in ``K_ii`` at their values, reduced by projection.
    projected_x : tuple of (SpringTerm, sparse)
        The projected springs with their matrices in ``x'``, ``P^T K_j P``.
    physical_exact : tuple of SpringTerm
        The springs named in ``physical_springs`` (their DOFs on the physical boundary).
    gc : GeneralisedCoordinates or None
        The coordinate change (None in the physical mode).
    G_all : sparse csc (n, R0) or None
        The stacked factors of the exact springs.
    gnames : tuple of str
        The spring of every g coordinate, in order.
    """

    phys: np.ndarray
    b: np.ndarray
    exact: tuple = ()
    projected: tuple = ()
    projected_x: tuple = ()
    physical_exact: tuple = ()
    gc: GeneralisedCoordinates | None = None
    G_all: sps.csc_matrix | None = None
    gnames: tuple = ()

    @property
    def generalised(self) -> bool:
        """True in the generalised mode (the boundary holds g coordinates)."""
        return self.gc is not None

    @property
    def P(self):
        """The coordinate change ``x = P x'`` (sparse n x n), None in the physical mode."""
        return self.gc.P if self.gc is not None else None


def physical_boundary(model: StationaryModel, extra=None) -> ReductionBoundary:
    """The physical mode: contacts, every spring DOF and *extra* on the boundary, ``x' = x``."""
    b = boundary_dofs(model, extra)
    return ReductionBoundary(phys=b, b=b)


def classify_boundary_springs(model: StationaryModel, extra, physical_springs: tuple, max_spring_rank: int, rank_tol: float,
                              max_support: int):
    """Generalised mode: ``(phys, exact, projected)``, the physical boundary DOFs and the springs sorted.

    *phys* holds the contacts, *extra* and the DOFs of the *physical_springs*; the other springs
    are factorised (:func:`~squeal.stationary.spring_coordinates.classify_springs`): exact
    ``[(spring, G, w)]`` up to rank *max_spring_rank*, projected ``[spring]`` above.
    """
    phys = np.unique(np.concatenate([boundary_dofs(model, extra, springs=False)]  # contacts + extra + named springs
                                    + [nonzero_dofs(model.spring(name).matrix) for name in physical_springs]).astype(int))
    others = [s for s in model.springs if s.name not in physical_springs]
    exact, projected = classify_springs(others, max_spring_rank, rank_tol, max_support)
    return phys, exact, projected


def generalised_boundary(model: StationaryModel, M, K0, phys, exact, projected, physical_springs):
    """The coordinate change ``x = P x'``: ``(boundary, P^T M P, P^T K P)``, K with the projected springs at their values.

    Both transformed matrices are symmetrised (csr).
    """
    n = model.n
    mask = np.zeros(n, dtype=bool)
    mask[phys] = True
    G_all = sps.hstack([G for _, G, _ in exact], format="csc") if exact else sps.csc_matrix((n, 0))
    owner = np.concatenate([np.full(G.shape[1], k) for k, (_, G, _) in enumerate(exact)]).astype(int) if exact else np.zeros(0, dtype=int)
    gc = generalised_coordinates(G_all, mask)
    if gc.max_error > 1e-8:
        raise ParameterError(f"craig_bampton: the generalised coordinates are inaccurate (relative error {gc.max_error:.3g} of P^T G)")
    P = gc.P
    PT = P.T.tocsr()
    Mx = (PT @ M @ P).tocsr()
    K0x = (PT @ K0 @ P).tocsr()
    proj_x = [(s, (PT @ sps.csr_matrix(s.matrix) @ P).tocsr()) for s in projected]
    Kcb = K0x
    for s, Kp in proj_x:
        if s.value:
            Kcb = Kcb + s.value * Kp
    Mx, Kcb = ((0.5 * (A + A.T)).tocsr() for A in (Mx, Kcb))
    nr = gc.rest.size
    b = np.concatenate([gc.position(phys), nr + np.arange(gc.n_g)])
    boundary = ReductionBoundary(phys=phys, b=b, exact=tuple(exact), projected=tuple(projected), projected_x=tuple(proj_x),
                                 physical_exact=tuple(model.spring(name) for name in physical_springs), gc=gc, G_all=G_all,
                                 gnames=tuple(exact[owner[c]][0].name for c in gc.g_columns))
    return boundary, Mx, Kcb


def interior_dofs(model: StationaryModel, boundary: ReductionBoundary) -> np.ndarray:
    """The ``x'`` indices not on the boundary; refused when empty, or when a physical-mode spring reaches them."""
    inner = np.ones(model.n, dtype=bool)
    inner[boundary.b] = False
    i = np.flatnonzero(inner)
    if i.size == 0:
        raise ParameterError("craig_bampton: every DOF is a boundary DOF; there is nothing to reduce")
    if not boundary.generalised:
        # the spring terms must live on b x b only (then K_ii, K_ib and T do not depend on them)
        for s in model.springs:
            S = sps.csr_matrix(s.matrix)
            leak = abs(S[i]).sum() + abs(S[:, i]).sum()
            if leak != 0:
                raise ParameterError(f"spring '{s.name}' couples interior DOFs; it must touch boundary DOFs only")
    return i

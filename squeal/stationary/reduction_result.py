"""The result of a Craig-Bampton reduction: :class:`ReductionResult` and the reduced model assembled from the basis.

Given the boundary (:class:`~squeal.stationary.reduction_boundary.ReductionBoundary`), the
constraint modes Psi and the interior modes Phi (:mod:`squeal.stationary.reduction`), this
module assembles the reduced K and M, reduces every spring (exact on its g coordinates, on its
physical DOFs, or projected ``T^T K_j T``), fills the expansion ``P T'`` in row blocks, projects
a damping matrix and builds the reduced :class:`~squeal.stationary.model.StationaryModel`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sps

from .model import Damping, StationaryModel, spring
from .reduction_boundary import ReductionBoundary
from .spring_coordinates import nonzero_dofs
from .static_modes import CONSTRAINT_BLOCK_BYTES

__all__ = ["INTERFACE_COMPONENT", "ReductionResult", "basis_rows", "expansion", "reduced_damping", "reduced_matrices",
           "reduced_model", "reduced_springs", "spring_treatment", "without_projected"]

#: Component name of the generalised spring coordinates in the reduced model.
INTERFACE_COMPONENT = "interface"


@dataclass(frozen=True)
class ReductionResult:
    """A Craig-Bampton reduction.

    Attributes
    ----------
    model : StationaryModel
        The reduced model: the physical boundary DOFs (node, direction, component kept), the
        generalised spring coordinates (node -1, direction ``"q"``, component ``"interface"``),
        then the modal coordinates (node -1, ``"q"``, ``"modal"``), with ``expansion``
        (the full map back to the original DOFs), ``full_dof_component``, ``full_mass`` and
        ``full_stiffness`` (the original K0), ``full_dof_node`` and ``full_dof_direction`` set.
    boundary : ndarray of int
        Full-model indices of the physical boundary DOFs, in the order of the reduced model.
    interior : ndarray of int
        Full-model indices of the interior DOFs (rows of Psi and Phi).
    mode_frequencies_hz : ndarray
        Natural frequencies of the kept fixed-interface modes (Hz), ascending.
    residual_frequencies_hz : ndarray
        Ritz frequencies of the residual-inertia vectors (Hz), ascending, all above the kept
        modes; the modal coordinates are the fixed-interface modes, then these.
    cutoff_hz : float or None
        The cut-off used (None when ``n_modes`` was given).
    solver : str
        The factorisation back end used for ``K_ii``.
    seconds : dict
        Wall times: ``"springs"`` (factors), ``"coordinates"`` (P and the transformed matrices),
        ``"factorize"``, ``"modes"``, ``"constraint_modes"``, ``"total"``.
    boundary_springs : str
        ``"generalised"`` or ``"physical"``.
    exact_springs : tuple of str
        Springs kept exactly separate (changing them in the reduced model = reducing again).
    projected_springs : tuple of str
        Springs of rank above ``max_spring_rank``: in the basis at their values at reduction,
        reduced by Galerkin projection (exact only at those values).
    spring_ranks : dict
        Rank of every generalised exact spring (for a physical spring: the number of its DOFs).
    spring_treatment : dict
        ``"generalised"`` (exact, on its g coordinates), ``"physical"`` (exact, its DOFs on the
        boundary) or ``"projected"`` for every spring.
    pivots : ndarray of int
        Full-model indices of the DOFs replaced by the generalised coordinates (empty in the
        physical mode).
    generalised_springs : tuple of str
        The spring each generalised coordinate belongs to, in the order of the reduced model.
    coordinate_change : sparse (n_full, n_full) or None
        P with ``x = P x'``, ``x' = [x without the pivots (ascending); g]`` (None in the physical
        mode).
    """

    model: StationaryModel
    boundary: np.ndarray
    interior: np.ndarray
    mode_frequencies_hz: np.ndarray
    cutoff_hz: float | None
    solver: str
    seconds: dict = field(default_factory=dict)
    boundary_springs: str = "physical"
    exact_springs: tuple = ()
    projected_springs: tuple = ()
    spring_ranks: dict = field(default_factory=dict)
    spring_treatment: dict = field(default_factory=dict)
    pivots: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    generalised_springs: tuple = ()
    coordinate_change: object | None = None
    residual_frequencies_hz: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def n_modes(self) -> int:
        """Number of fixed-interface modes kept."""
        return int(self.mode_frequencies_hz.size)

    @property
    def n_residual(self) -> int:
        """Number of residual-inertia Ritz vectors (modal coordinates after the fixed-interface modes)."""
        return int(self.residual_frequencies_hz.size)

    @property
    def n_generalised(self) -> int:
        """Number of generalised spring coordinates."""
        return len(self.generalised_springs)

    @property
    def n_boundary(self) -> int:
        """Boundary size of the reduction: physical boundary DOFs + generalised coordinates."""
        return int(self.boundary.size) + self.n_generalised


def _restricted_product(A: sps.csr_matrix, rows_of, n_cols: int) -> np.ndarray:
    """``B^T A B`` for a sparse symmetric A and a dense basis B given row-wise (``rows_of(idx)``).

    Only the rows of B where A has entries are formed.
    """
    A = sps.csr_matrix(A)
    S = nonzero_dofs(A)
    if S.size == 0:
        return np.zeros((n_cols, n_cols))
    BS = rows_of(S)
    out = BS.T @ (A[S][:, S] @ BS)
    return 0.5 * (out + out.T)


def reduced_matrices(Kbb_red, Mbb_red, Mbq, lam):
    """The reduced K and M: ``[[K_bb_red, 0], [0, diag(lam)]]`` and ``[[M_bb_red, M_bq], [M_qb, I]]``."""
    nb, nq = Kbb_red.shape[0], lam.size
    nred = nb + nq
    Kred = np.zeros((nred, nred))
    Kred[:nb, :nb] = Kbb_red
    Kred[nb:, nb:] = np.diag(lam)
    Mred = np.zeros((nred, nred))
    Mred[:nb, :nb] = Mbb_red
    Mred[:nb, nb:] = Mbq
    Mred[nb:, :nb] = Mbq.T
    Mred[nb:, nb:] = np.eye(nq)
    return Kred, Mred


def basis_rows(n: int, b, i, psi, phi):
    """``(rows_of, bpos)``: the rows of the basis T' (``rows_of(idx)``, by x' index, dense) and the
    boundary position of every x' index (-1: interior)."""
    nb = b.size
    nred = nb + phi.shape[1]
    bpos = np.full(n, -1, dtype=np.int64)
    bpos[b] = np.arange(nb)
    ipos = np.full(n, -1, dtype=np.int64)
    ipos[i] = np.arange(i.size)

    def rows_of(idx):
        idx = np.asarray(idx, dtype=np.int64)
        out = np.zeros((idx.size, nred))
        isb = bpos[idx] >= 0
        out[np.flatnonzero(isb), bpos[idx[isb]]] = 1.0
        ii = ipos[idx[~isb]]
        out[np.flatnonzero(~isb), :nb] = psi[ii]
        out[np.flatnonzero(~isb), nb:] = phi[ii]
        return out

    return rows_of, bpos


def without_projected(Kred, projected_x, rows_of):
    """``(K0_red, {name: K_j,red})``: the projected springs reduced and taken out of K (they stay separate terms)."""
    nred = Kred.shape[0]
    proj_red = {}
    for s, Kp in projected_x:
        proj_red[s.name] = _restricted_product(Kp, rows_of, nred)
        if s.value:
            Kred -= s.value * proj_red[s.name]  # K0_red = T^T K0 T: the projected terms stay separate
    return 0.5 * (Kred + Kred.T), proj_red


def _generalised_springs(model: StationaryModel, boundary: ReductionBoundary, proj_red: dict, bpos, nred: int):
    """The reduced springs and their ranks in the generalised mode (exact on g, physical, or projected)."""
    ranks = {}
    col0 = 0
    factor_of = {}
    for s, G, w in boundary.exact:
        Hj = boundary.gc.H[:, col0 : col0 + G.shape[1]].tocoo()
        col0 += G.shape[1]
        Hred = sps.csr_matrix((Hj.data, (bpos[Hj.row], Hj.col)), shape=(nred, G.shape[1]))
        if Hj.nnz and np.any(bpos[Hj.row] < 0):
            raise AssertionError("craig_bampton: an exact spring touches an interior coordinate")
        factor_of[s.name] = (Hred, w)
        ranks[s.name] = int(G.shape[1])
    physical = {s.name for s in boundary.physical_exact}
    for s in boundary.physical_exact:
        ranks[s.name] = int(nonzero_dofs(s.matrix).size)
    springs = []
    phys = boundary.phys
    for s in model.springs:
        if s.name in factor_of:
            Hred, w = factor_of[s.name]
            Sred = (Hred @ sps.diags(w) @ Hred.T).tocsr()
            Sred = (0.5 * (Sred + Sred.T)).tocsr()
        elif s.name in physical:  # its DOFs are the first (physical) boundary coordinates
            Sbb = sps.csr_matrix(s.matrix)[phys][:, phys]
            Sred = sps.block_diag([Sbb, sps.csr_matrix((nred - phys.size, nred - phys.size))], format="csr")
        else:
            Sred = sps.csr_matrix(proj_red[s.name])
        springs.append(spring(s.name, s.value, Sred, s.unit, s.description))
    return springs, ranks


def _physical_springs(model: StationaryModel, b, nq: int):
    """The reduced springs and their ranks in the physical mode: every spring on its b x b block."""
    springs, ranks = [], {}
    for s in model.springs:
        Sbb = sps.csr_matrix(s.matrix)[b][:, b]
        ranks[s.name] = int(nonzero_dofs(s.matrix).size)
        Sred = sps.block_diag([Sbb, sps.csr_matrix((nq, nq))], format="csr")
        springs.append(spring(s.name, s.value, Sred, s.unit, s.description))
    return springs, ranks


def reduced_springs(model: StationaryModel, boundary: ReductionBoundary, proj_red: dict, bpos, nred: int):
    """``(springs, ranks)``: every spring of *model* in the reduced coordinates, and its rank.

    *proj_red* holds the reduced projected springs (:func:`without_projected`), *bpos* the
    boundary position of every ``x'`` index (:func:`basis_rows`), *nred* the reduced size.
    """
    if boundary.generalised:
        return _generalised_springs(model, boundary, proj_red, bpos, nred)
    return _physical_springs(model, boundary.b, nred - boundary.b.size)


def expansion(n: int, nred: int, boundary: ReductionBoundary, rows_of) -> np.ndarray:
    """The full map back to the original DOFs, ``P T'`` (dense n x n_red), filled in row blocks."""
    T = np.empty((n, nred))
    gc = boundary.gc
    rest = np.arange(n) if gc is None else gc.rest  # T_full = P T': identity rows of P on x_rest, and the pivot rows
    step = max(1, int(CONSTRAINT_BLOCK_BYTES // (8 * nred)))
    for r0 in range(0, rest.size, step):  # in row blocks: no second n x n_red temporary
        T[rest[r0 : r0 + step]] = rows_of(np.arange(r0, min(rest.size, r0 + step)))
    if gc is not None:
        Pp = gc.P[gc.pivots].tocsr()
        cols = np.unique(Pp.indices)
        T[gc.pivots] = Pp[:, cols] @ rows_of(cols)
    return T


def reduced_damping(damping: Damping, T) -> Damping:
    """A damping matrix projected on the basis (``T^T C T``); modal and Rayleigh damping as they are."""
    if damping.kind != "matrix":
        return damping
    C = sps.csr_matrix(damping.matrix)
    Cred = T.T @ (C @ T)
    return Damping(kind="matrix", ratio=damping.ratio, alpha=damping.alpha, beta=damping.beta, matrix=0.5 * (Cred + Cred.T))


def reduced_model(model: StationaryModel, boundary: ReductionBoundary, Mred, Kred, springs, damping, T,
                  keep_expansion: bool) -> StationaryModel:
    """The reduced model: physical boundary DOFs, g coordinates, modal coordinates."""
    phys = boundary.phys
    comp = model.dof_component
    ng = len(boundary.gnames)
    nq = Kred.shape[0] - phys.size - ng
    red_comp = tuple(comp[k] if comp is not None else "" for k in phys) + (INTERFACE_COMPONENT,) * ng + ("modal",) * nq
    return StationaryModel(
        mass=Mred,
        stiffness=Kred,
        parameters=tuple(springs),
        damping=damping,
        nodes=model.nodes,
        dof_node=np.concatenate([model.dof_node[phys], -np.ones(ng + nq, dtype=int)]),
        dof_direction=tuple(model.dof_direction[k] for k in phys) + ("q",) * (ng + nq),
        contacts=model.contacts,
        dof_component=red_comp,
        expansion=T if keep_expansion else None,
        full_dof_component=model.dof_component,
        full_mass=model.mass,
        full_stiffness=model.K0,
        full_springs=tuple((s.name, s.matrix) for s in boundary.projected) if keep_expansion else (),
        name=f"{model.name} (Craig-Bampton)",
        full_dof_node=model.dof_node if keep_expansion else None,
        full_dof_direction=model.dof_direction if keep_expansion else None,
    )


def spring_treatment(model: StationaryModel, boundary: ReductionBoundary) -> dict:
    """``"generalised"``, ``"physical"`` or ``"projected"`` for every spring."""
    if not boundary.generalised:
        return {s.name: "physical" for s in model.springs}
    generalised = {s.name for s, _, _ in boundary.exact}
    physical = {s.name for s in boundary.physical_exact}
    return {s.name: ("generalised" if s.name in generalised else "physical" if s.name in physical else "projected")
            for s in model.springs}

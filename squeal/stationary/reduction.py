"""Craig-Bampton reduction of the stationary model with the interface springs kept separate.

Basis
-----
Partition the coordinates into boundary b (kept) and interior i. The basis is::

    x = T [x_b; q],   T = [[I, 0], [Psi, Phi]]   (rows in b, i order),
    Psi = -K_ii^{-1} K_ib          (static constraint modes),
    K_ii Phi = M_ii Phi Lambda     (fixed-interface modes, Phi^T M_ii Phi = I),

and the reduced matrices are ``T^T M T`` and ``T^T K T``.

Generalised boundary (``boundary_springs="generalised"``, the default)
------------------------------------------------------------------------
Area-averaged (RBE3-like) interface springs are low-rank: ``K_j = G_j diag(w_j) G_j^T`` with a
few columns per patch and direction, but every patch DOF has a nonzero row. Making all those
DOFs physical boundary DOFs gives thousands of boundary DOFs; instead the boundary holds the
*generalised* coordinates ``g = G^T x`` of the springs:

1. Each spring matrix is factorised, :func:`~squeal.stationary.spring_coordinates.low_rank_factor`
   (dense ``eigh`` per connected block of its nonzero rows, eigenvalues above ``tol`` times the
   largest). A spring of rank at most ``max_spring_rank`` (default 24) is an **exact** spring;
   one of higher rank (the friction layer ``friction_layer_factor``: its whole element
   stiffness) is a **projected** spring.
2. The exact springs' columns are stacked, ``G`` (n x R). For every block of G (columns that
   share rows) R pivot DOFs are chosen among its rows, never a contact DOF or an extra boundary
   DOF (those stay physical), by QR with column pivoting on ``G[candidates].T``, so that
   ``G_piv`` (R x R) is well conditioned. The new coordinates are ``x' = [x without the pivots;
   g]``, ``x = P x'``: P is the identity on the other DOFs and the pivot rows are
   ``x_piv = G_piv^{-T} (g - G_rest^T x_rest)`` (sparse: R rows with patch-size entries). P is
   invertible, so ``(P^T K P, P^T M P)`` has the same eigenvalues as (K, M) (a congruence), and
   ``G^T P = [0, I]``: every exact spring acts on its own g coordinates only,
   ``P^T K_j P = E_g diag(w_j) E_g^T``, exactly. (Columns that are dependent on the candidate
   rows are combinations of the kept g plus a part on the physical boundary; still exact.)
3. Craig-Bampton on ``x'`` with the boundary = contact DOFs + g + extra DOFs. The exact springs
   live on b x b, so ``K_ii`` and ``K_ib`` do not depend on their values; neither do Psi, Phi and
   T, and ``T^T K_j T`` is their b x b block (T's boundary rows are ``[I, 0]``) for every value:
   changing an exact spring in the reduced model is the same as reducing the model rebuilt with
   the new value.
4. Projected springs are structural stiffness that the interior modes must see: they enter
   ``K_ii``, ``K_ib`` (and so Psi and Phi) at the model's current values and are reduced as
   ``T^T K_j T`` (dense). The reduced model keeps ``K_red(k) = K0_red + sum_j k_j K_j,red`` for
   every term (``K0_red = T^T K0 T``, without the projected springs), which is exact at the
   values used for the reduction and a Galerkin projection (Ritz: frequencies are upper bounds)
   at other values of a projected spring. The projection error grows with the change of the
   projected value and with the share of the structure the term covers (``tests/test_reduction.py``
   compares against the model reduced again at the new layer factor, which isolates the
   projection from the mode truncation). Reduce again for a large change of a projected term, or
   name it in ``physical_springs`` (its DOFs then join the boundary and it is exact).

The reduced model's coordinates are: the physical boundary DOFs (contacts and extra, ascending
full index), the g coordinates (node -1, direction ``"q"``, component ``"interface"``) and the
modal coordinates (node -1, ``"q"``, ``"modal"``). Its ``expansion`` is the full map back to the
original DOFs, ``P T`` (dense n_full x n_reduced), with ``full_mass``, ``full_stiffness`` (the
original K0) and ``full_dof_component``.

Physical boundary (``boundary_springs="physical"``)
----------------------------------------------------
The previous behaviour: the boundary holds every contact-node DOF, every DOF with a nonzero row
or column of any spring matrix and the extra DOFs; every spring is exact (its b x b block), and a
spring that touches an interior DOF is refused.

Cost
----
One sparse factorisation of ``K_ii`` serves both the constraint modes (all boundary columns as
right-hand sides, in batches) and the shift-invert eigen solve at shift 0 (``K_ii^{-1} M_ii``):
by default a block Krylov method with full reorthogonalisation and Rayleigh-Ritz (16
right-hand sides per solve), or ARPACK (:func:`scipy.sparse.linalg.eigsh` with ``OPinv =
K_ii^{-1}``, ``eigensolver="arpack"``). ``solver="auto"`` uses SuperLU in symmetric mode
(minimum degree on ``A^T + A``) up to :data:`~squeal.stationary.interior_factor.SPLU_AUTO_LIMIT`
interior DOFs and PARDISO above (when installed). Nothing dense of interior size is inverted.
The reduced matrices are dense (boundary + modes); the expansion is dense (n_full x n_reduced,
8 bytes per entry: pass ``keep_expansion=False`` to drop it for a huge mesh).

Memory: the constraint modes are solved in column blocks of at most
:data:`~squeal.stationary.static_modes.CONSTRAINT_BLOCK_BYTES`
(:func:`~squeal.stationary.static_modes.constraint_modes`) and every block is used at once for
``M_ii Psi_J``, its part of the upper block triangle of ``Psi^T M_ii Psi`` and ``Psi_J^T M_ii
Phi``: Psi (n_i x n_b) is the only dense interior x boundary array, ``M_ii Psi`` is never formed
whole, and the transformed sparse matrices are released once their blocks are taken. The
expansion, when kept, is filled in row blocks (Psi and T, nothing more). On a large mesh the
sparse triangular solves (one per boundary column, per Krylov vector and per residual vector)
dominate the time: each reads the whole factor again, so blocks of right-hand sides amortise
little. Time and peak memory of the fine reference brake are measured by ``squeal bench
stationary`` (README, "Performance").

Interior factor: above :data:`~squeal.stationary.interior_factor.SPLU_AUTO_LIMIT` interior DOFs
``interior="auto"`` factorises the physical interior with the pivots held and applies
``K'_ii^{-1}`` by a Woodbury correction of rank 2 x pivots (a smaller factor, the same operator
up to rounding: :mod:`squeal.stationary.interior_factor`). Below the limit the direct factor is
kept.

Cut-off: fixed-interface modes up to ``cutoff_hz`` (default 2.5 x ``band_top_hz``, i.e.
25 kHz for a 10 kHz analysis band) are kept. The block method grows its Krylov space until the
first Ritz value above the cut-off has converged; ARPACK grows its request until the highest
mode found passes the cut-off (the 3-D Weyl law N ~ f^3 predicts the next request). Whether 2.5 x
is enough depends on the structure, and a generalised boundary (fewer constraints than a
physical one) needs more modes: with plain Craig-Bampton at 25 kHz the default reference
brake misses the 0.5 % target below 10 kHz. Hence the default adds
:data:`~squeal.stationary.static_modes.RESIDUAL_VECTORS` residual-inertia Ritz vectors
(:func:`~squeal.stationary.static_modes.residual_inertia_vectors`: the interior's static answer
to the constraint modes' inertia, the leading term of the truncation error; 2 x 32 solves),
which bring it within the target. The accuracy with and without them is measured by ``squeal
bench stationary`` and ``tests/test_reduction.py`` (README, "Stationary parts"); the time of the
default and fine reductions by ``squeal bench stationary`` (README, "Performance").

Modules
-------
This module holds the driver, :func:`craig_bampton` with its :class:`CraigBamptonOptions`; the
steps live in :mod:`~squeal.stationary.reduction_boundary` (the boundary and the coordinates
``x'``), :mod:`~squeal.stationary.spring_coordinates` (spring factors and the coordinate change),
:mod:`~squeal.stationary.interior_factor` (the factor of ``K_ii``),
:mod:`~squeal.stationary.interior_modes` (the fixed-interface modes),
:mod:`~squeal.stationary.static_modes` (constraint modes and residual-inertia vectors) and
:mod:`~squeal.stationary.reduction_result` (the reduced model and :class:`ReductionResult`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, fields, replace

import numpy as np
import scipy.linalg
import scipy.sparse as sps

from ..checks import positive
from ..errors import ParameterError, nearest
from .damping import complex_stiffness_factor, damping_matrix
from .interior_factor import INTERIOR_METHODS, SPLU_AUTO_LIMIT, factorize_spd, woodbury_interior
from .interior_modes import EIGENSOLVERS, fixed_interface_modes
from .model import StationaryModel
from .reduction_boundary import (ReductionBoundary, classify_boundary_springs, generalised_boundary, interior_dofs,
                                 physical_boundary)
from .reduction_result import (ReductionResult, basis_rows, expansion, reduced_damping, reduced_matrices, reduced_model,
                               reduced_springs, spring_treatment, without_projected)
from .static_modes import RESIDUAL_VECTORS, boundary_sample, constraint_modes, residual_inertia_vectors

__all__ = ["BOUNDARY_SPRINGS", "CraigBamptonOptions", "complex_stiffness_factor", "craig_bampton", "damping_matrix"]

#: ``boundary_springs=`` choices of :func:`craig_bampton`.
BOUNDARY_SPRINGS = ("generalised", "physical")


def _count(name: str, value, low: int) -> None:
    """Refuse *value* unless it is an integer >= *low* (a bool is no count)."""
    if isinstance(value, bool) or int(value) != value or value < low:
        raise ParameterError(f"{name} must be an integer >= {low} but found {value!r}")


@dataclass(frozen=True)
class CraigBamptonOptions:
    """The tuning of :func:`craig_bampton`, checked on construction (a ParameterError names the option).

    Attributes
    ----------
    cutoff_hz : float, optional
        Keep the fixed-interface modes up to this frequency (Hz). Default ``cutoff_factor *
        band_top_hz``.
    band_top_hz : float
        Top of the analysis band (Hz), default 10 kHz.
    n_modes : int, optional
        Keep exactly this many fixed-interface modes instead of a cut-off (give one or the other).
    solver : ``"auto"``, ``"pardiso"``, ``"splu"`` or callable
        Factorisation of ``K_ii`` (:func:`squeal.stationary.linsolve.factorize`; ``"splu"`` is
        run in symmetric mode with a minimum-degree ordering of ``A^T + A``). ``"auto"``: SuperLU
        up to :data:`~squeal.stationary.interior_factor.SPLU_AUTO_LIMIT` interior DOFs, PARDISO
        above when it is installed.
    cutoff_factor : float
        Cut-off over band top when ``cutoff_hz`` is not given (default 2.5).
    keep_expansion : bool
        Store the full expansion (dense, n_full x n_reduced) as the reduced model's ``expansion``.
    eigensolver : ``"block"`` or ``"arpack"``
        Fixed-interface modes by the block shift-invert Krylov method (default; 16 vectors per
        solve, several times faster than ARPACK on the test bar and the default reference
        brake) or by ARPACK (:func:`scipy.sparse.linalg.eigsh`,
        shift-invert at 0, one vector per solve). Interiors of at most
        :data:`~squeal.stationary.interior_modes.DENSE_INTERIOR` DOFs use a dense solve.
    boundary_springs : ``"generalised"`` or ``"physical"``
        Spring DOFs on the boundary as generalised coordinates ``g = G^T x`` (default; springs
        of rank above *max_spring_rank* are projected) or as physical DOFs (every spring DOF a
        boundary DOF, every spring exact: the behaviour before the generalised boundary).
    max_spring_rank : int
        Springs up to this rank are exact (generalised mode), default 24.
    rank_tol : float
        Relative eigenvalue threshold of the spring factors
        (:func:`~squeal.stationary.spring_coordinates.low_rank_factor`).
    max_support : int
        Largest connected block of a spring matrix factorised densely
        (:func:`~squeal.stationary.spring_coordinates.low_rank_factor`).
    physical_springs : str or tuple of str
        Generalised mode: springs whose DOFs (every nonzero row) are physical boundary DOFs,
        exact whatever their rank (e.g. ``("friction_layer_factor",)``: exact at every layer
        factor, at the cost of the layer's DOFs on the boundary). A single name is taken as a
        tuple of one; :func:`craig_bampton` refuses a name its model does not have.
    block_columns : int, optional
        Constraint modes per block of right-hand sides
        (:func:`~squeal.stationary.static_modes.constraint_modes`). Default: as many as fit
        :data:`~squeal.stationary.static_modes.CONSTRAINT_BLOCK_BYTES` per dense block (all of
        them for the default reference brake, 77 for the fine one). The result does not depend
        on it beyond rounding.
    residual_vectors : int, optional
        Residual-inertia vectors added to the fixed-interface modes (see
        :func:`~squeal.stationary.static_modes.residual_inertia_vectors`); 0: plain
        Craig-Bampton. Default :data:`~squeal.stationary.static_modes.RESIDUAL_VECTORS` with a
        cut-off, 0 when *n_modes* is given (then the modal coordinates are exactly those modes):
        :attr:`effective_residual_vectors`.
    interior : ``"auto"``, ``"direct"`` or ``"woodbury"``
        How ``K_ii`` of the generalised boundary is factorised: directly (``"direct"``), or
        through the physical interior and a Woodbury correction of rank 2 x pivots
        (:func:`~squeal.stationary.interior_factor.woodbury_interior`: a smaller factor, the
        same operator up to rounding). ``"auto"``: Woodbury above
        :data:`~squeal.stationary.interior_factor.SPLU_AUTO_LIMIT` interior DOFs (the fine
        mesh), direct below (the default mesh is unchanged bit for bit).
    """

    cutoff_hz: float | None = None
    band_top_hz: float = 10e3
    n_modes: int | None = None
    solver: object = "auto"
    cutoff_factor: float = 2.5
    keep_expansion: bool = True
    eigensolver: str = "block"
    boundary_springs: str = "generalised"
    max_spring_rank: int = 24
    rank_tol: float = 1e-10
    max_support: int = 2000
    physical_springs: tuple = ()
    block_columns: int | None = None
    residual_vectors: int | None = None
    interior: str = "auto"

    def __post_init__(self):
        if self.interior not in INTERIOR_METHODS:
            raise ParameterError(f"interior '{self.interior}' is not one of {INTERIOR_METHODS}"
                                 f"{nearest(str(self.interior), INTERIOR_METHODS)}")
        if self.residual_vectors is not None:
            _count("residual_vectors", self.residual_vectors, 0)
        if self.block_columns is not None:
            _count("block_columns", self.block_columns, 1)
        if self.eigensolver not in EIGENSOLVERS:
            raise ParameterError(f"eigensolver '{self.eigensolver}' is not one of {EIGENSOLVERS}{nearest(self.eigensolver, EIGENSOLVERS)}")
        if self.boundary_springs not in BOUNDARY_SPRINGS:
            raise ParameterError(f"boundary_springs '{self.boundary_springs}' is not one of {BOUNDARY_SPRINGS}"
                                 f"{nearest(str(self.boundary_springs), BOUNDARY_SPRINGS)}")
        _count("max_spring_rank", self.max_spring_rank, 0)
        object.__setattr__(self, "max_spring_rank", int(self.max_spring_rank))
        if self.n_modes is not None and self.cutoff_hz is not None:
            raise ParameterError("craig_bampton: give cutoff_hz or n_modes, not both")
        if self.n_modes is not None:
            _count("n_modes", self.n_modes, 0)
            object.__setattr__(self, "n_modes", int(self.n_modes))
        _ = self.effective_cutoff_hz  # refuses a cut-off that is not a positive number
        names = (self.physical_springs,) if isinstance(self.physical_springs, str) else tuple(self.physical_springs)
        object.__setattr__(self, "physical_springs", names)
        if names and not self.generalised:
            raise ParameterError("physical_springs: only with boundary_springs='generalised' "
                                 "(in the physical mode every spring is physical)")

    @property
    def generalised(self) -> bool:
        """The boundary holds the generalised spring coordinates (``boundary_springs="generalised"``)."""
        return self.boundary_springs == "generalised"

    @property
    def effective_cutoff_hz(self) -> float | None:
        """The cut-off used (Hz): *cutoff_hz*, else ``cutoff_factor * band_top_hz``; None with *n_modes*."""
        if self.n_modes is not None:
            return None
        if self.cutoff_hz is not None:
            return positive("cutoff_hz", self.cutoff_hz)
        return positive("cutoff_factor", self.cutoff_factor) * positive("band_top_hz", self.band_top_hz)

    @property
    def effective_residual_vectors(self) -> int:
        """Residual-inertia vectors used: *residual_vectors*, else :data:`~squeal.stationary.static_modes.RESIDUAL_VECTORS`
        with a cut-off and 0 with *n_modes*."""
        if self.residual_vectors is None:
            return 0 if self.n_modes is not None else RESIDUAL_VECTORS
        return int(self.residual_vectors)


def _options(options: CraigBamptonOptions | None, kwargs: dict) -> CraigBamptonOptions:
    """*options* with the keyword arguments of :func:`craig_bampton` applied (unknown names refused)."""
    if options is not None and not isinstance(options, CraigBamptonOptions):
        raise TypeError(f"craig_bampton: options must be a CraigBamptonOptions but found {type(options).__name__}")
    known = [f.name for f in fields(CraigBamptonOptions)]
    for name in kwargs:
        if name not in known:
            raise TypeError(f"craig_bampton() got an unexpected keyword argument '{name}'{nearest(name, known)}")
    if options is None:
        return CraigBamptonOptions(**kwargs)
    return replace(options, **kwargs) if kwargs else options


def _partition(K, M, b, i):
    """The blocks ``K_ii, K_ib, M_ii, M_ib`` (sparse csc) and ``K_bb, M_bb`` (dense)."""
    Kr, Mr = K[i], M[i]
    Kii, Kib = Kr[:, i].tocsc(), Kr[:, b].tocsc()
    Mii, Mib = Mr[:, i].tocsc(), Mr[:, b].tocsc()
    return Kii, Kib, Mii, Mib, K[b][:, b].toarray(), M[b][:, b].toarray()


def _factorize_interior(Kii, K0, bnd: ReductionBoundary, i, opts: CraigBamptonOptions):
    """The factor of ``K_ii``: direct, or through the physical interior and a Woodbury correction."""
    woodbury = bnd.generalised and bnd.gc.pivots.size > 0 and (opts.interior == "woodbury" or (opts.interior == "auto" and i.size > SPLU_AUTO_LIMIT))
    try:
        if woodbury:  # the stiffness K_ii is the transform of: K0 and the projected springs
            Kphys = K0 + sum((s_.value * sps.csr_matrix(s_.matrix) for s_ in bnd.projected if s_.value), sps.csr_matrix(K0.shape))
            return woodbury_interior(Kphys, bnd.P, bnd.gc.rest, bnd.gc.pivots, i, opts.solver)
        return factorize_spd(Kii, opts.solver)
    except ParameterError as exc:
        raise ParameterError(
            f"craig_bampton: K_ii (the stiffness with all boundary DOFs fixed) cannot be factorised: {exc}. "
            "Is a part of the model held by no boundary DOF?"
        ) from None


def _held_fixed_interface_modes(Kii, Mii, fact, opts: CraigBamptonOptions):
    """The fixed-interface modes (eigenvalues in (rad/s)^2); refused when one is a rigid-body mode."""
    cut = opts.effective_cutoff_hz
    lam_cut = (2 * math.pi * cut) ** 2 if cut is not None else None
    lam, phi = fixed_interface_modes(Kii, Mii, fact, lam_cut, opts.n_modes, opts.eigensolver)
    if lam.size and not lam.min() > 1e-10 * lam.max():  # f below 1e-5 of the highest kept mode: a rigid-body mode, or worse
        raise ParameterError(
            f"craig_bampton: K_ii is singular or not positive definite (fixed-interface eigenvalue {lam.min():.3g} (rad/s)^2): "
            "is a part of the model held by no boundary DOF?"
        )
    return lam, phi


def _with_residual_vectors(phi, fact, Kib, Mii, Mib, bnd: ReductionBoundary, n: int, p: int):
    """*phi* and, where the interior has room, *p* residual-inertia vectors after it."""
    if p and Mii.shape[0] > phi.shape[1] + p:
        sample = boundary_sample(n, bnd.phys, bnd.G_all[:, bnd.gc.g_columns] if bnd.generalised else None, p)
        phi = np.hstack([phi, residual_inertia_vectors(fact, Kib, Mii, Mib, phi, p, sample=sample)])
    return phi


def _rayleigh_ritz(Kii, Mii, lam, phi):
    """Rayleigh-Ritz in span(phi): exactly M-orthonormal, K-diagonal modes ``(lam, phi)``.

    With residual vectors the first Ritz values are the fixed-interface modes, the rest lie above them.
    """
    if phi.shape[1]:
        Mq = phi.T @ (Mii @ phi)
        Kq = phi.T @ (Kii @ phi)
        lam, V = scipy.linalg.eigh(0.5 * (Kq + Kq.T), 0.5 * (Mq + Mq.T))
        phi = phi @ V
    return lam, phi


def craig_bampton(model: StationaryModel, boundary=None, options: CraigBamptonOptions | None = None, **kwargs) -> ReductionResult:
    """Craig-Bampton reduction of *model* (see the module docstring).

    Parameters
    ----------
    model : StationaryModel
        The full model (sparse M, K0, springs).
    boundary : iterable, optional
        Extra boundary DOFs (indices or ``(node, direction)`` pairs) kept physical besides the
        contact DOFs.
    options : CraigBamptonOptions, optional
        The tuning (cut-off, eigen solver, interior factor, residual vectors, ...); default
        ``CraigBamptonOptions()``.
    **kwargs
        Fields of :class:`CraigBamptonOptions` (``cutoff_hz=``, ``n_modes=``, ``solver=``, ...),
        applied over *options*.

    Returns
    -------
    ReductionResult
    """
    opts = _options(options, kwargs)
    t_start = time.perf_counter()
    n = model.n
    K0 = sps.csr_matrix(model.K0)
    M = sps.csr_matrix(model.mass)
    for name in opts.physical_springs:
        model.spring(name)  # refuses an unknown name
    if opts.generalised:
        phys, exact, projected = classify_boundary_springs(model, boundary, opts.physical_springs, opts.max_spring_rank,
                                                           opts.rank_tol, opts.max_support)
        t_springs = time.perf_counter()
        bnd, Mx, Kcb = generalised_boundary(model, M, K0, phys, exact, projected, opts.physical_springs)
    else:
        bnd = physical_boundary(model, boundary)
        t_springs = time.perf_counter()
        Mx, Kcb = M, K0
    t_coord = time.perf_counter()

    i = interior_dofs(model, bnd)
    Kii, Kib, Mii, Mib, Kbb, Mbb = _partition(Kcb, Mx, bnd.b, i)
    del Mx, Kcb  # the transformed matrices are not needed past their blocks

    t0 = time.perf_counter()
    fact = _factorize_interior(Kii, K0, bnd, i, opts)
    t1 = time.perf_counter()

    lam, phi = _held_fixed_interface_modes(Kii, Mii, fact, opts)
    n_fixed = lam.size
    phi = _with_residual_vectors(phi, fact, Kib, Mii, Mib, bnd, n, opts.effective_residual_vectors)
    lam, phi = _rayleigh_ritz(Kii, Mii, lam, phi)
    del Kii  # the factor is all the constraint modes need
    t2 = time.perf_counter()

    psi, Kbb_red, Mbb_red, Mbq = constraint_modes(fact, Kib, Mii, Mib, Kbb, Mbb, phi, opts.block_columns)
    solver_used = fact.method
    fact.close()
    del fact, Kib, Mii, Mib, Kbb, Mbb
    t3 = time.perf_counter()

    Kred, Mred = reduced_matrices(Kbb_red, Mbb_red, Mbq, lam)
    del Kbb_red, Mbb_red, Mbq
    nred = Kred.shape[0]
    rows_of, bpos = basis_rows(n, bnd.b, i, psi, phi)
    Kred, proj_red = without_projected(Kred, bnd.projected_x, rows_of)
    springs, ranks = reduced_springs(model, bnd, proj_red, bpos, nred)
    T = expansion(n, nred, bnd, rows_of) if opts.keep_expansion or model.damping.kind == "matrix" else None
    reduced = reduced_model(model, bnd, Mred, Kred, springs, reduced_damping(model.damping, T), T, opts.keep_expansion)
    treatment = spring_treatment(model, bnd)
    t4 = time.perf_counter()
    return ReductionResult(
        model=reduced,
        boundary=np.asarray(bnd.phys, dtype=int),
        interior=np.asarray(bnd.gc.rest[i] if bnd.generalised else i, dtype=int),
        mode_frequencies_hz=np.sqrt(lam[:n_fixed]) / (2 * math.pi),
        cutoff_hz=opts.effective_cutoff_hz,
        residual_frequencies_hz=np.sqrt(lam[n_fixed:]) / (2 * math.pi),
        solver=solver_used,
        seconds={"springs": t_springs - t_start, "coordinates": t_coord - t_springs, "factorize": t1 - t0, "modes": t2 - t1,
                 "constraint_modes": t3 - t2, "total": t4 - t_start},
        boundary_springs=opts.boundary_springs,
        exact_springs=tuple(s.name for s in model.springs if treatment[s.name] != "projected"),
        projected_springs=tuple(s.name for s in bnd.projected),
        spring_ranks=ranks,
        spring_treatment=treatment,
        pivots=bnd.gc.pivots if bnd.generalised else np.zeros(0, dtype=int),
        generalised_springs=bnd.gnames,
        coordinate_change=bnd.P,
    )

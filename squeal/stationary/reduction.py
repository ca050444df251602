"""Craig-Bampton reduction of the stationary model with the interface springs kept separate.

Partition the DOFs into boundary b (kept physical) and interior i. The basis is::

    x = T [x_b; q],   T = [[I, 0], [Psi, Phi]]   (rows in b, i order),
    Psi = -K_ii^{-1} K_ib          (static constraint modes),
    K_ii Phi = M_ii Phi Lambda     (fixed-interface modes, Phi^T M_ii Phi = I),

and the reduced matrices are ``T^T M T`` and ``T^T K T``. The boundary holds every contact-node
DOF (r, theta, z), every DOF that a spring term touches (rows and columns with a nonzero entry
of ``Spring.matrix``) and any extra DOFs the caller names.

Springs stay separate, exactly. Each unit-stiffness matrix K_j is zero outside the b x b block,
so ``K_ii`` and ``K_ib`` of ``K = K0 + sum k_j K_j`` do not depend on the spring values; neither
do Psi, Phi and T. Hence ``T^T K T = T^T K0 T + sum k_j T^T K_j T`` with
``T^T K_j T = [[K_j,bb, 0], [0, 0]]`` (T's boundary rows are ``[I, 0]``), for every value of k_j:
changing a spring in the reduced model is the same as reducing the model rebuilt with the new
value. :func:`craig_bampton` checks the zero blocks and refuses a model that breaks them.

Cost: one sparse factorisation of ``K_ii`` (:mod:`squeal.stationary.linsolve`, PARDISO when
available) serves both the constraint modes (all boundary columns as right-hand sides, in
batches) and the shift-invert eigen solve at shift 0 (``K_ii^{-1} M_ii``): by default ARPACK
(:func:`scipy.sparse.linalg.eigsh` with ``OPinv = K_ii^{-1}``), or with ``eigensolver="block"``
a block Krylov method with full reorthogonalisation and Rayleigh-Ritz (16 right-hand sides per
solve, which suits PARDISO).
Nothing dense of interior size is inverted. The reduced matrices are dense (boundary + modes);
the expansion T is dense (n_full x n_reduced, 8 bytes per entry: pass ``keep_expansion=False``
to drop it for a huge mesh).

Cut-off: fixed-interface modes up to ``cutoff_hz`` (default 2.5 x ``band_top_hz``, i.e.
25 kHz for a 10 kHz analysis band) are kept. The block method grows its Krylov space until the
first Ritz value above the cut-off has converged; ARPACK grows its request until the highest
mode found passes the cut-off (the 3-D Weyl law N ~ f^3 predicts the next request). Whether 2.5 x
is enough depends on the structure: for the test bar of ``tests/test_reduction.py`` the error at
7.3 kHz is 0.61 % with 25 kHz and 0.21 % with 35 kHz.

Measured (2 cores, OPENBLAS_NUM_THREADS=1, default 25 kHz cut-off): a 44,500-DOF bar with 534
boundary DOFs reduces in 13.9 s with PARDISO (factorise 0.4 s, modes 2.8 s, constraint modes
9.8 s) and 27.6 s with SuperLU; a 28,900-DOF bar with 55 modes below 90 kHz needs 6.7 s for
the modes by the block method and 15.9 s by ARPACK.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from ..checks import positive
from ..errors import ParameterError, nearest
from .damping import complex_stiffness_factor, damping_matrix
from .linsolve import factorize
from .model import Damping, Spring, StationaryModel

__all__ = ["ReductionResult", "craig_bampton", "boundary_dofs", "damping_matrix", "complex_stiffness_factor"]

#: Interiors up to this size are solved with a dense generalised eigen solve (no inverse).
DENSE_INTERIOR = 400


@dataclass(frozen=True)
class ReductionResult:
    """A Craig-Bampton reduction.

    Attributes
    ----------
    model : StationaryModel
        The reduced model: the boundary DOFs (node, direction, component kept) followed by the
        modal coordinates (node -1, direction ``"q"``, component ``"modal"``), with
        ``expansion`` (T), ``full_dof_component``, ``full_mass`` and ``full_stiffness`` (K0) set.
    boundary : ndarray of int
        Full-model indices of the boundary DOFs, in the order of the reduced model.
    interior : ndarray of int
        Full-model indices of the interior DOFs (rows of Psi and Phi).
    mode_frequencies_hz : ndarray
        Natural frequencies of the kept fixed-interface modes (Hz), ascending.
    cutoff_hz : float or None
        The cut-off used (None when ``n_modes`` was given).
    solver : str
        The factorisation back end used for ``K_ii``.
    seconds : dict
        Wall times: ``"factorize"``, ``"modes"``, ``"constraint_modes"``, ``"total"``.
    """

    model: StationaryModel
    boundary: np.ndarray
    interior: np.ndarray
    mode_frequencies_hz: np.ndarray
    cutoff_hz: float | None
    solver: str
    seconds: dict = field(default_factory=dict)

    @property
    def n_modes(self) -> int:
        return int(self.mode_frequencies_hz.size)


def _nonzero_dofs(A: sps.spmatrix) -> np.ndarray:
    A = sps.coo_matrix(A)
    nz = A.data != 0
    return np.unique(np.concatenate([A.row[nz], A.col[nz]]))


def boundary_dofs(model: StationaryModel, extra=None) -> np.ndarray:
    """Sorted full-model indices of the Craig-Bampton boundary.

    Every contact-node DOF (r, theta, z), every DOF with a nonzero row or column in a spring
    matrix, and *extra*: DOF indices, or ``(node, direction)`` pairs.
    """
    parts = [np.concatenate(model.contact_dofs())]
    for s in model.springs:
        parts.append(_nonzero_dofs(s.matrix))
    if extra is not None:
        extra = list(extra)
        idx = []
        for e in extra:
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
        parts.append(np.asarray(idx, dtype=int))
    return np.unique(np.concatenate(parts).astype(int))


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


def _m_orthonormal(W: np.ndarray, Mii, Q: np.ndarray) -> np.ndarray:
    """W made M-orthogonal to Q and M-orthonormal; directions already in span(Q) are dropped."""
    scale = float(np.max(np.einsum("ij,ij->j", W, Mii @ W), initial=0.0))
    for _ in range(2):  # classical Gram-Schmidt, twice, in the M inner product
        if Q.shape[1]:
            W = W - Q @ (Q.T @ (Mii @ W))
    for threshold in (1e-18 * scale, 1e-10):  # drop dependent directions, then polish
        G = W.T @ (Mii @ W)
        d, V = scipy.linalg.eigh(0.5 * (G + G.T))
        keep = d > threshold
        W = W @ (V[:, keep] / np.sqrt(d[keep]))
        if Q.shape[1] and threshold != 1e-10:
            W = W - Q @ (Q.T @ (Mii @ W))
    return W


def _block_krylov_modes(Kii, Mii, fact, lam_cut, n_modes, block: int = 16, tol: float = 1e-9):
    """Block shift-invert Krylov with full M-reorthogonalisation and Rayleigh-Ritz.

    The Krylov space of ``K_ii^{-1} M_ii`` is grown *block* vectors at a time, so every
    factorised solve has *block* right-hand sides: a sparse triangular solve is memory bound and
    a block of 16 costs little more than one vector (measured, 28,500 interior DOFs: PARDISO
    113 ms for one right-hand side, 7.4 ms each in a block of 100). After each block the pencil
    is projected on the M-orthonormal basis Q; it stops when the Ritz pairs up to and including
    the first one above the cut-off (or the first *n_modes*) have relative residuals
    ``|K x - theta M x| / |theta M x| <= tol``. Shift-invert at 0 converges the lowest
    eigenvalues first, so a converged Ritz value above the cut-off means none below it is missing.
    """
    ni = Kii.shape[0]
    s = min(block, ni)
    rng = np.random.default_rng(20240531)
    Q = np.zeros((ni, 0))
    A = np.zeros((0, 0))  # Q^T K Q
    X = rng.standard_normal((ni, s))
    cap = ni - 1
    while True:
        W = _m_orthonormal(fact.solve(Mii @ X), Mii, Q)
        KW = Kii @ W
        A = np.block([[A, Q.T @ KW], [KW.T @ Q, W.T @ KW]]) if Q.shape[1] else W.T @ KW
        A = 0.5 * (A + A.T)
        Q = np.hstack([Q, W])
        theta, Y = scipy.linalg.eigh(A)
        if n_modes is not None:
            want = n_keep = n_modes
        else:
            n_keep = int(np.searchsorted(theta, lam_cut, side="right"))
            want = n_keep + 1  # and the first Ritz value above the cut-off
        full = Q.shape[1] >= cap
        if want <= theta.size or full:
            want, n_keep = min(want, theta.size), min(n_keep, theta.size)
            x = Q @ Y[:, :want]
            Mx = Mii @ x
            R = Kii @ x - Mx * theta[:want]
            rel = np.linalg.norm(R, axis=0) / np.maximum(np.abs(theta[:want]) * np.linalg.norm(Mx, axis=0), 1e-300)
            if np.all(rel <= tol) or full:
                return theta[:n_keep], x[:, :n_keep]
        X = W
        if X.shape[1] < s:  # the block lost rank: top it up with fresh random directions
            extra = rng.standard_normal((ni, s - X.shape[1]))
            X = np.hstack([X, extra - Q @ (Q.T @ (Mii @ extra))])
        if Q.shape[1] + X.shape[1] > cap:
            X = X[:, : max(cap - Q.shape[1], 1)]


#: Eigen solvers for the fixed-interface modes (``eigensolver=``).
EIGENSOLVERS = ("arpack", "block")


def _fixed_interface_modes(Kii, Mii, fact, lam_cut: float | None, n_modes: int | None, method: str = "arpack"):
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


def craig_bampton(
    model: StationaryModel,
    boundary=None,
    cutoff_hz: float | None = None,
    band_top_hz: float = 10e3,
    n_modes: int | None = None,
    solver="auto",
    *,
    cutoff_factor: float = 2.5,
    keep_expansion: bool = True,
    eigensolver: str = "arpack",
) -> ReductionResult:
    """Craig-Bampton reduction of *model* (see the module docstring).

    Parameters
    ----------
    model : StationaryModel
        The full model (sparse M, K0, springs).
    boundary : iterable, optional
        Extra boundary DOFs (indices or ``(node, direction)`` pairs) besides the contact and
        spring DOFs, which are always boundary.
    cutoff_hz : float, optional
        Keep the fixed-interface modes up to this frequency. Default ``cutoff_factor *
        band_top_hz``.
    band_top_hz : float
        Top of the analysis band (Hz), default 10 kHz.
    n_modes : int, optional
        Keep exactly this many fixed-interface modes instead of a cut-off (give one or the other).
    solver : ``"auto"``, ``"pardiso"``, ``"splu"`` or callable
        Factorisation of ``K_ii`` (:func:`squeal.stationary.linsolve.factorize`).
    cutoff_factor : float
        Cut-off over band top when ``cutoff_hz`` is not given (default 2.5).
    keep_expansion : bool
        Store T (dense, n_full x n_reduced) as the reduced model's ``expansion``.
    eigensolver : ``"arpack"`` or ``"block"``
        Fixed-interface modes by ARPACK (default: :func:`scipy.sparse.linalg.eigsh`, shift-invert
        at 0, one vector per solve) or by the block shift-invert Krylov method (16 vectors per
        solve; 2.4 x faster for 55 modes of a 28,900-DOF bar). Interiors of at most
        :data:`DENSE_INTERIOR` DOFs use a dense solve.

    Returns
    -------
    ReductionResult
    """
    t_start = time.perf_counter()
    if eigensolver not in EIGENSOLVERS:
        raise ParameterError(f"eigensolver '{eigensolver}' is not one of {EIGENSOLVERS}{nearest(eigensolver, EIGENSOLVERS)}")
    if n_modes is not None and cutoff_hz is not None:
        raise ParameterError("craig_bampton: give cutoff_hz or n_modes, not both")
    if n_modes is not None:
        if isinstance(n_modes, bool) or int(n_modes) != n_modes or n_modes < 0:
            raise ParameterError(f"n_modes must be an integer >= 0 but found {n_modes!r}")
        n_modes = int(n_modes)
        cut = None
    else:
        cut = positive("cutoff_hz", cutoff_hz) if cutoff_hz is not None else positive("cutoff_factor", cutoff_factor) * positive("band_top_hz", band_top_hz)

    b = boundary_dofs(model, boundary)
    n = model.n
    inner = np.ones(n, dtype=bool)
    inner[b] = False
    i = np.flatnonzero(inner)
    if i.size == 0:
        raise ParameterError("craig_bampton: every DOF is a boundary DOF; there is nothing to reduce")

    # the spring terms must live on b x b only (then K_ii, K_ib and T do not depend on them)
    for s in model.springs:
        S = sps.csr_matrix(s.matrix)
        leak = abs(S[i]).sum() + abs(S[:, i]).sum()
        if leak != 0:
            raise ParameterError(f"spring '{s.name}' couples interior DOFs; it must touch boundary DOFs only")

    K0 = sps.csr_matrix(model.stiffness)
    M = sps.csr_matrix(model.mass)
    Kr, Mr = K0[i], M[i]
    Kii, Kib = Kr[:, i].tocsc(), Kr[:, b].tocsc()
    Mii, Mib = Mr[:, i].tocsc(), Mr[:, b].tocsc()
    Kbb = K0[b][:, b].toarray()
    Mbb = M[b][:, b].toarray()

    t0 = time.perf_counter()
    try:
        fact = factorize(Kii, solver, spd=True)
    except ParameterError as exc:
        raise ParameterError(
            f"craig_bampton: K_ii (the stiffness with all boundary DOFs fixed) cannot be factorised: {exc}. "
            "Is a part of the model held by no boundary DOF?"
        ) from None
    t1 = time.perf_counter()

    lam_cut = (2 * math.pi * cut) ** 2 if cut is not None else None
    lam, phi = _fixed_interface_modes(Kii, Mii, fact, lam_cut, n_modes, eigensolver)
    if lam.size:
        if not lam.min() > 1e-10 * lam.max():  # f below 1e-5 of the highest kept mode: a rigid-body mode, or worse
            raise ParameterError(
                f"craig_bampton: K_ii is singular or not positive definite (fixed-interface eigenvalue {lam.min():.3g} (rad/s)^2): "
                "is a part of the model held by no boundary DOF?"
            )
    # Rayleigh-Ritz in the span: exactly M-orthonormal, K-diagonal modes
    if lam.size:
        Mq = phi.T @ (Mii @ phi)
        Kq = phi.T @ (Kii @ phi)
        lam, V = scipy.linalg.eigh(0.5 * (Kq + Kq.T), 0.5 * (Mq + Mq.T))
        phi = phi @ V
    t2 = time.perf_counter()

    psi = -fact.solve(Kib)  # (n_i, n_b), batched right-hand sides
    fact.close()
    t3 = time.perf_counter()

    nb, nq = b.size, lam.size
    # K_red = [[K_bb + K_bi Psi, 0], [0, Lambda]]   (K_ib + K_ii Psi = 0 removes the coupling)
    Kbb_red = Kbb + Kib.T @ psi
    Kbb_red = 0.5 * (Kbb_red + Kbb_red.T)
    MiiPsi = Mii @ psi
    MbiPsi = Mib.T @ psi
    Mbb_red = Mbb + MbiPsi + MbiPsi.T + psi.T @ MiiPsi  # M_bb + M_bi Psi + Psi^T M_ib + Psi^T M_ii Psi
    Mbb_red = 0.5 * (Mbb_red + Mbb_red.T)
    Mbq = (Mib.T @ phi) + MiiPsi.T @ phi  # (M_bi + Psi^T M_ii) Phi
    Kred = np.zeros((nb + nq, nb + nq))
    Kred[:nb, :nb] = Kbb_red
    Kred[nb:, nb:] = np.diag(lam)
    Mred = np.zeros((nb + nq, nb + nq))
    Mred[:nb, :nb] = Mbb_red
    Mred[:nb, nb:] = Mbq
    Mred[nb:, :nb] = Mbq.T
    Mred[nb:, nb:] = np.eye(nq)

    T = None
    if keep_expansion or model.damping.kind == "matrix":
        T = np.zeros((n, nb + nq))
        T[b, np.arange(nb)] = 1.0
        T[i, :nb] = psi
        T[i, nb:] = phi

    springs = []
    for s in model.springs:
        Sbb = sps.csr_matrix(s.matrix)[b][:, b]
        Sred = sps.block_diag([Sbb, sps.csr_matrix((nq, nq))], format="csr")
        springs.append(Spring(s.name, s.value, Sred, s.unit, s.description))

    damping = model.damping
    if damping.kind == "matrix":
        C = sps.csr_matrix(damping.matrix)
        Cred = T.T @ (C @ T)
        damping = Damping(kind="matrix", ratio=damping.ratio, alpha=damping.alpha, beta=damping.beta, matrix=0.5 * (Cred + Cred.T))

    comp = model.dof_component
    red_comp = tuple(comp[k] if comp is not None else "" for k in b) + ("modal",) * nq
    reduced = StationaryModel(
        mass=Mred,
        stiffness=Kred,
        springs=tuple(springs),
        damping=damping,
        nodes=model.nodes,
        dof_node=np.concatenate([model.dof_node[b], -np.ones(nq, dtype=int)]),
        dof_direction=tuple(model.dof_direction[k] for k in b) + ("q",) * nq,
        contacts=model.contacts,
        dof_component=red_comp,
        expansion=T if keep_expansion else None,
        full_dof_component=model.dof_component,
        full_mass=model.mass,
        full_stiffness=model.stiffness,
        name=f"{model.name} (Craig-Bampton)",
    )
    t4 = time.perf_counter()
    return ReductionResult(
        model=reduced,
        boundary=b,
        interior=i,
        mode_frequencies_hz=np.sqrt(lam) / (2 * math.pi),
        cutoff_hz=cut,
        solver=fact.method,
        seconds=dict(factorize=t1 - t0, modes=t2 - t1, constraint_modes=t3 - t2, total=t4 - t_start),
    )

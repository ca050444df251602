"""The mode-wise reduced model of a parametric QEP: its blocks, its evaluation, and the errors of its pairs.

Built by :func:`squeal.core.parametric_reduction.reduce_parametric` (the method is described
there); this module holds what a built reduction is and does: :class:`ModeBlock` (one mode's
basis and projected terms), :class:`ParametricReduction` (the blocks packed into one batch, the
evaluation at a point by :mod:`squeal.mode_solve`, lifting, the checks of a point against the
ranges) and :func:`pair_errors` (backward errors and first-order eigenvalue error bounds of
lifted pairs against the full sparse model).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sps

from .. import mode_solve
from ..errors import ParameterError, nearest
from .eigen import Spectrum
from .parametric import OperatingPoint, ParametricSystem
from .region import Region, backward_errors

__all__ = ["ModeBlock", "ParametricReduction", "ReductionStep", "PairErrors", "pair_errors"]


@dataclass(frozen=True)
class ModeBlock:
    """The basis of one mode (or of a cluster of close modes) and its projected terms.

    Attributes
    ----------
    basis : ndarray (n, m)
        Real, orthonormal columns spanning the real and imaginary parts of the modes' snapshot eigenvectors.
    system : ParametricSystem
        The model projected onto *basis* (``V^T A_i V`` for every term; m DOFs).
    anchors : ndarray (n_snapshots, count) of complex
        The block's modes' exact eigenvalues (1/s, rad/s) at each snapshot (NaN where a mode was not found).
    starts : ndarray (n_snapshots, count, m) of complex
        The modes' snapshot eigenvectors in the block's coordinates (``V^T x``; zero where not found).
    modes : tuple of int
        The numbers of the block's modes (in the order of the anchors' columns).
    """

    basis: np.ndarray
    system: ParametricSystem
    anchors: np.ndarray
    starts: np.ndarray
    modes: tuple = ()

    def __post_init__(self):
        if self.basis.ndim != 2 or self.basis.shape[1] != self.system.n:
            raise ParameterError(f"mode block: basis {self.basis.shape} does not match the projected system ({self.system.n} DOFs)")

    @property
    def size(self) -> int:
        return self.basis.shape[1]

    @property
    def count(self) -> int:
        """Modes in this block."""
        return self.anchors.shape[1]


@dataclass(frozen=True)
class ReductionStep:
    """One greedy step: the snapshots added and the largest estimates over the training points after them."""

    points: tuple
    modes: int
    max_eigenvalue_error: float
    max_backward_error: float
    seconds_snapshot: float
    seconds_estimate: float


@dataclass(frozen=True)
class PairErrors:
    """Backward errors and first-order eigenvalue error bounds of lifted pairs at one point."""

    eigenvalues: np.ndarray
    backward_errors: np.ndarray
    eigenvalue_errors: np.ndarray


def _abs_qep(system: ParametricSystem, point: OperatingPoint):
    M, D, K = (sps.csr_matrix(A) if sps.issparse(A) else sps.csr_matrix(np.asarray(A)) for A in system.matrices(point))
    return M, D, K


def pair_errors(system: ParametricSystem, point: OperatingPoint, lam, X, W=None) -> PairErrors:
    """Backward error of each pair (lam_j, X[:, j]) of the full *system* at *point*, and, with the left
    vectors *W* (``w^T P(lam) ~ 0``), the first-order bound of the eigenvalue error (module docstring)."""
    M, D, K = _abs_qep(system, point)
    lam = np.atleast_1d(np.asarray(lam, dtype=complex))
    eta = backward_errors(M, D, K, lam, X)
    if W is None:
        return PairErrors(lam, eta, np.full(lam.size, np.nan))
    a = np.abs(lam)
    aX, aW = np.abs(X), np.abs(W)
    scale = np.sum(aW * ((abs(M) @ aX) * a**2 + (abs(D) @ aX) * a + abs(K) @ aX), axis=0)
    deriv = np.abs(np.sum(W * ((M @ X) * (2 * lam) + D @ X), axis=0))
    err = np.divide(eta * scale, deriv, out=np.full(lam.size, np.inf), where=deriv > 0)
    return PairErrors(lam, eta, err)


@dataclass(frozen=True, eq=False)
class ParametricReduction:
    """Mode-wise reduced model of a parametric QEP over a parameter box (module docstring).

    Attributes
    ----------
    system : ParametricSystem
        The full model (kept for lifting checks: :meth:`errors`).
    region : Region
        Where the eigenvalues are sought; :meth:`solve` returns those inside it.
    ranges : tuple of (name, lower, upper)
        The parameters varied (``mu``, ``Omega`` or named parameters) and their ranges.
    base : OperatingPoint
        The values of every other parameter.
    blocks : tuple of ModeBlock
    snapshots : tuple of dict
        The snapshot points ({name: value} of the varied parameters), in the order taken.
    steps : tuple of ReductionStep
        The greedy history.
    converged : bool
        Every training estimate within the tolerances.
    margin_ok : bool
        The widened region's margin exceeds the largest motion of a mode between neighbouring snapshots.
    seconds : float
        Wall time of the build (s).
    full : tuple of bool
        Per snapshot: a region solve (else only some modes were refined there); empty: all.
    """

    system: ParametricSystem
    region: Region
    ranges: tuple
    base: OperatingPoint
    blocks: tuple
    snapshots: tuple
    steps: tuple = ()
    converged: bool = False
    margin_ok: bool = True
    seconds: float = 0.0
    full: tuple = ()
    _pack: dict = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        # every mode one entry of a batch: its block's terms padded to the largest block size
        owner = [(b, c) for b, blk in enumerate(self.blocks) for c in range(blk.count)]
        m_max = max((blk.size for blk in self.blocks), default=0)
        n_snap = len(self.snapshots)
        pack = {"owner": owner, "m": m_max,
                "pad": np.ones((len(owner), m_max), bool),
                "anchors": np.full((len(owner), n_snap), np.nan, complex),
                "starts": np.zeros((len(owner), n_snap, m_max), complex),
                "full": np.array(self.full if self.full else (True,) * n_snap, dtype=bool),
                "block": np.array([b for b, _ in owner], dtype=np.int64)}
        for key in ("M", "C", "K"):
            n_terms = len(getattr(self.system, key).matrices)
            pack[key] = np.zeros((n_terms, len(owner), m_max, m_max))
        for i, (b, c) in enumerate(owner):
            blk = self.blocks[b]
            m = blk.size
            pack["pad"][i, :m] = False
            pack["anchors"][i] = blk.anchors[:, c]
            pack["starts"][i, :, :m] = blk.starts[:, c, :]
            for key in ("M", "C", "K"):
                for j, A in enumerate(getattr(blk.system, key).matrices):
                    if np.iscomplexobj(A) and pack[key].dtype != complex:
                        pack[key] = pack[key].astype(complex)
                    pack[key][j, i, :m, :m] = np.asarray(A)
        object.__setattr__(self, "_pack", pack)

    @property
    def n(self) -> int:
        return self.system.n

    @property
    def labels(self) -> tuple:
        return self.system.labels

    @property
    def size(self) -> int:
        """Total number of basis columns over the blocks."""
        return sum(b.size for b in self.blocks)

    @property
    def modes(self) -> int:
        return sum(b.count for b in self.blocks)

    @property
    def varied(self) -> tuple[str, ...]:
        """Names of the varied parameters."""
        return tuple(r[0] for r in self.ranges)

    @property
    def parameters(self) -> tuple:
        """The full model's named parameters (``mu``, ``Omega`` excluded), nominal = the base values."""
        base = dict(self.base.values)
        return tuple(dataclasses.replace(p, value=base.get(p.name, p.value)) for p in self.system.parameters)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return self.system.parameter_names

    @property
    def nominal_values(self) -> dict[str, float]:
        """{name: base value} of the named parameters (``mu``, ``Omega`` excluded)."""
        return dict(self.base.values)

    def point(self, mu: float | None = None, omega: float | None = None,
              values: Mapping[str, float] | None = None) -> OperatingPoint:
        """The base point with mu, Omega and named values replaced: as :meth:`ParametricSystem.point`
        (mu and Omega default to the base's), refused unless :meth:`check` accepts it."""
        new = dict(values or {})
        if mu is not None:
            new["mu"] = mu
        if omega is not None:
            new["Omega"] = omega
        return _point(self.system, self.base, self.ranges, new)

    def at_values(self, values: Mapping[str, float]) -> OperatingPoint:
        """The point with {name: value} of varied parameters (``mu``/``Omega`` by these names)."""
        return _point(self.system, self.base, self.ranges, values)

    def check(self, point: OperatingPoint) -> None:
        """Refuse *point* unless every varied parameter is in its range and every other one at its base value."""
        v, b = point.parameter_values(), self.base.parameter_values()
        for name, lo, hi in self.ranges:
            if not lo - 1e-12 * abs(hi - lo) <= v[name] <= hi + 1e-12 * abs(hi - lo):
                raise ParameterError(f"parameter '{name}' = {v[name]:g} is outside the reduction's range [{lo:g}, {hi:g}]")
        for name, value in b.items():
            if name not in self.varied and v.get(name, value) != value:
                raise ParameterError(f"parameter '{name}' = {v[name]:g} differs from {value:g}, where the reduction holds it "
                                     f"(it varies only {list(self.varied)}: reduce over '{name}' too)")

    def fingerprint_arrays(self):
        """The arrays a result of this reduction depends on (for a resume check)."""
        for blk in self.blocks:
            yield blk.basis
            yield blk.anchors

    def coordinates(self, point: OperatingPoint) -> np.ndarray:
        v = point.parameter_values()
        return mode_solve.unit_coordinates([v[name] for name, _, _ in self.ranges], *self._bounds())

    def _bounds(self):
        return [lo for _, lo, _ in self.ranges], [hi for _, _, hi in self.ranges]

    def _nearest_snapshot(self, point: OperatingPoint) -> np.ndarray:
        """Snapshot indices ordered by distance to *point* in the box's unit coordinates."""
        snaps = mode_solve.unit_coordinates([[s[name] for name, _, _ in self.ranges] for s in self.snapshots], *self._bounds())
        return mode_solve.snapshot_order(snaps, self.coordinates(point))

    def solve_modes(self, point: OperatingPoint, *, iterations: int = 8, method: str = "rqi"):
        """Every tracked mode's eigenvalue and reduced right and left vectors at *point*.

        Per mode, its block's projected QEP ``P_b(lambda) = lambda^2 M_b + lambda D_b + K_b`` (all
        modes in one batch, padded to one size with decoupled DOFs far above the region) is solved
        for the one eigenvalue of the mode: two-sided Rayleigh quotient iteration from its
        eigenvalue and vector at the nearest snapshot (``method="rqi"``, locally cubic), with a
        dense eigen solve of the block for the modes it does not converge for, or that solve for
        every mode (``method="eig"``: the Ritz value nearest the anchor).

        Returns
        -------
        (eigenvalues (nmodes,), X (nmodes, m), Y (nmodes, m))
            Y holds left vectors, ``Y[i] @ P_b(lambda_i) ~ 0``. Mode i belongs to block
            ``self._pack["owner"][i][0]`` (its first ``blocks[b].size`` entries are the coordinates).
        """
        if method not in ("rqi", "eig"):
            raise ParameterError(f"solve_modes: method must be 'rqi' or 'eig' but found {method!r}")
        self.check(point)
        values = point.parameter_values()
        weights = {key: getattr(self.system, key).weights(values) for key in ("M", "C", "K")}
        lam, X, Y, _ = mode_solve.solve_modes(self._pack, weights, self._nearest_snapshot(point), iterations=iterations,
                                              method=method)
        return lam, X, Y

    def solve(self, point: OperatingPoint, solver=None, left: bool = False, vectors: bool = True,
              everything: bool = False, method: str = "rqi") -> Spectrum:
        """The eigenvalues in the region at *point* (all tracked modes with *everything*), ascending in
        frequency, with the lifted right (and *left*) vectors unless not *vectors*.

        *solver* is accepted for the interface of :class:`~squeal.core.subspace.ProjectedSystem` and ignored.
        """
        lam, Xr, Yr = self.solve_modes(point, method=method)
        keep = np.isfinite(lam) if everything else self.region.contains(lam)  # NaN: a mode absent at this point
        order = [i for i in np.argsort(lam.imag, kind="stable") if keep[i]]
        lam = lam[order]
        if not vectors and not left:
            return Spectrum(lam, None, None, point, self.labels)
        owner = self._pack["owner"]

        def lift(R):
            if not order:
                return np.zeros((self.n, 0), complex)
            Z = np.column_stack([self.blocks[owner[i][0]].basis @ R[i, : self.blocks[owner[i][0]].size] for i in order])
            return Z / np.linalg.norm(Z, axis=0)

        return Spectrum(lam, lift(Xr) if vectors else None, lift(Yr) if left else None, point, self.labels)

    def errors(self, point: OperatingPoint, everything: bool = True) -> PairErrors:
        """Backward errors and eigenvalue error bounds of the lifted pairs at *point* (sparse products with the full model)."""
        s = self.solve(point, left=True, everything=everything)
        return pair_errors(self.system, point, s.eigenvalues, s.vectors, s.left)


def _point(system: ParametricSystem, base: OperatingPoint, ranges, values: Mapping[str, float]) -> OperatingPoint:
    """The base point with *values* replaced; refused where a value is out of the ranges or a fixed one changes."""
    full = base.parameter_values()
    names = [r[0] for r in ranges]
    for name, v in values.items():
        if name not in full:
            raise ParameterError(f"unknown parameter '{name}'{nearest(name, full)}; valid: {sorted(full)}")
        if name not in names and float(v) != full[name]:
            raise ParameterError(f"parameter '{name}' = {float(v):g} differs from {full[name]:g}, where the reduction holds it "
                                 f"(it varies only {names}: reduce over '{name}' too)")
        full[name] = float(v)
    for name, lo, hi in ranges:
        if not lo - 1e-12 * abs(hi - lo) <= full[name] <= hi + 1e-12 * abs(hi - lo):
            raise ParameterError(f"parameter '{name}' = {full[name]:g} is outside the reduction's range [{lo:g}, {hi:g}]")
    mu, omega = full.pop("mu"), full.pop("Omega")
    return system.point(mu, omega, full)



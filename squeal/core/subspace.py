"""The fast path: projection onto the real modes of the frictionless, static coupled system.

This is the subspace method of the commercial CEA codes (Abaqus' ``*COMPLEX FREQUENCY``,
Nastran SOL 107 with modal reduction): solve the real symmetric problem at mu = 0, Omega = 0
without damping, keep the modes up to a cut-off, and solve the complex problem in their span.
Every parametric term is projected once, so a new operating point costs one small eigen solve.
Its accuracy against the full solve is measured by ``squeal bench``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .eigen import Spectrum, solve_standard, spectrum
from ..errors import ParameterError
from .parametric import OperatingPoint, ParametricSystem

__all__ = ["ProjectedSystem", "project_modes"]


@dataclass(frozen=True)
class ProjectedSystem:
    """A parametric system in the span of V (``x = V q``), with the basis frequencies (rad/s)."""

    system: ParametricSystem
    basis: np.ndarray
    basis_omega: np.ndarray
    labels: tuple = ()

    def solve(self, point: OperatingPoint, solver=solve_standard, left: bool = False, vectors: bool = True) -> Spectrum:
        """Spectrum at *point*, eigenvectors expanded back to the full coordinates (unless not *vectors*)."""
        s = spectrum(self.system.at(point), solver, left=left, point=point, vectors=vectors)
        if s.vectors is None:
            return Spectrum(s.eigenvalues, None, None, point, self.labels)
        X = self.basis @ s.vectors
        X = X / np.linalg.norm(X, axis=0)
        Y = None
        if s.left is not None:
            Y = self.basis @ s.left
            Y = Y / np.linalg.norm(Y, axis=0)
        return Spectrum(s.eigenvalues, X, Y, point, self.labels)


def project_modes(system: ParametricSystem, *, cutoff_hz: float | None = None, n_modes: int | None = None,
                  springs=None, enrich_at: OperatingPoint | None = None, enrich_hz: float | None = None,
                  solver=solve_standard) -> ProjectedSystem:
    """Project *system* onto the undamped modes at mu = 0, Omega = 0 (real symmetric problem).

    Parameters
    ----------
    system : ParametricSystem
        Real (cos/sin disc basis) or complex; at mu = 0, Omega = 0 its M and K are Hermitian.
    cutoff_hz : float, optional
        Keep modes up to this frequency (Hz).
    n_modes : int, optional
        Or keep this many lowest modes.
    springs : mapping, optional
        Parameter values (springs, ...) at which the basis is computed (default: the system's nominal values).
    enrich_at : OperatingPoint, optional
        Add the real and imaginary parts of the complex modes at this operating point (full
        solve, modes up to *enrich_hz*) to the basis. The projected problem then reproduces
        those modes exactly at that point and stays close nearby; real modes alone miss the
        friction-coupled mode shapes and give far larger sigma errors at another (mu, Omega,
        stiffness). The accuracy away from the enrichment point is measured by ``squeal bench
        eigen`` (README, "Performance").
    enrich_hz : float, optional
        Highest frequency of the enrichment modes (default: *cutoff_hz*).
    """
    if (cutoff_hz is None) == (n_modes is None):
        raise ParameterError("project_modes: give exactly one of cutoff_hz and n_modes")
    point = system.point(0.0, 0.0, springs)
    M, _, K = system.matrices(point)
    M = 0.5 * (M + M.conj().T)
    K = 0.5 * (K + K.conj().T)
    if n_modes is not None:
        if not 1 <= n_modes <= system.n:
            raise ParameterError(f"n_modes must be in [1, {system.n}] but found {n_modes}")
        w2, V = scipy.linalg.eigh(K, M, subset_by_index=[0, n_modes - 1])
    else:
        top = (2 * np.pi * float(cutoff_hz)) ** 2
        w2, V = scipy.linalg.eigh(K, M, subset_by_value=[-np.inf, top])
        if w2.size == 0:
            raise ParameterError(f"no mode below the cut-off {cutoff_hz} Hz")
    if enrich_at is not None:
        top = enrich_hz if enrich_hz is not None else cutoff_hz
        if top is None:
            raise ParameterError("project_modes: enrichment needs enrich_hz or cutoff_hz")
        ref = spectrum(system.at(enrich_at), solver).band(0.0, float(top))
        X = ref.vectors
        # M-orthonormal basis of span[V, Re X, Im X] (rank-revealing: drop dependent columns)
        W = np.hstack([V, X.real, X.imag]) if np.iscomplexobj(X) and not np.iscomplexobj(M) else np.hstack([V, X])
        Q, R = np.linalg.qr(W)
        keep = np.abs(np.diag(R)) > 1e-10 * np.abs(R[0, 0])
        V = Q[:, keep]
        w2 = np.full(V.shape[1], np.nan)
    labels = tuple(f"basis mode {i}" for i in range(V.shape[1]))
    return ProjectedSystem(system.project(V, labels=labels), V, np.sqrt(np.clip(w2, 0, None)), system.labels)

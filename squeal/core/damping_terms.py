"""Damping ratios as parameters: the damping of the disc and of the stationary parts as terms at unit ratio.

The FMU (:mod:`fmu.freeze`, :func:`fmu.build.build_fmu`), the propensity study and the gap
diagnosis change damping ratios without re-assembling the brake. This module holds:

* :class:`DampingTerms` and :func:`brake_damping`: the damping of the disc and of the stationary
  parts as terms *at unit ratio*, so that a damping-ratio parameter acts exactly;
* :func:`with_damping`: a parametric system with the ratios changed by those terms;
* :func:`spring_metadata`: units and descriptions of the interface springs of a brake;
* :func:`expected_outputs`: the FMU's outputs computed by the library (:func:`squeal.core.eigen.spectrum`),
  the reference of the tests.

Damping as a parameter
----------------------
Both damping models enter the assembled system linearly in their ratio:

* disc: ``2 xi omega_m`` on the disc rows and columns of C and ``2 i xi omega_m l Omega`` in K
  (Eq. 20; in the real cos/sin form after the transform by Q);
* stationary (modal): ``C_st = xi M Phi diag(2 omega) Phi^T M`` enters as ``L C_st T`` (two terms,
  mu^0 and mu^1).

The projection basis of :func:`squeal.core.subspace.project_modes` is computed from M and K at
mu = 0, Omega = 0, where no damping term appears, so projecting the unit-ratio terms with the
same basis is exact too: the FMU's C(xi) = C_frozen + (xi - xi_built) C_unit is the projected
system one would build at ratio xi, up to rounding. At the built ratios the extra weight is
exactly zero and the terms are skipped, so the FMU reproduces the frozen system bit for bit.
Stationary damping of kind ``rayleigh``, ``matrix`` or ``structural`` has no single ratio: it
stays frozen and the FMU gets no stationary-ratio parameter. Kind ``none`` is treated as modal
damping at ratio 0 (the parameter then switches modal damping on).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .eigen import spectrum
from ..errors import ParameterError
from .coupling import couple
from .parametric import ParametricSystem, Term
from ..stationary.damping import damping_matrix
from ..stationary.model import Damping

__all__ = [
    "DampingTerms",
    "brake_damping",
    "disc_damping_terms",
    "expected_outputs",
    "rank_modes",
    "spring_metadata",
    "stationary_damping_terms",
    "with_damping",
]


@dataclass(frozen=True)
class DampingTerms:
    """Terms proportional to one damping ratio, at unit ratio, in the frozen model's coordinates.

    Attributes
    ----------
    ratio : float
        The ratio at which the frozen system already contains this damping (the parameter's start value).
    C, K : tuple of Term
        d C / d ratio and d K / d ratio (the disc damping also has a K term in Omega).
    """

    ratio: float
    C: tuple = ()
    K: tuple = ()

    def __post_init__(self):
        r = float(self.ratio)
        if not np.isfinite(r) or not 0.0 <= r <= 1.0:
            raise ParameterError(f"damping ratio must lie in [0, 1] but found {self.ratio}")
        object.__setattr__(self, "ratio", r)
        object.__setattr__(self, "C", tuple(self.C))
        object.__setattr__(self, "K", tuple(self.K))

    def project(self, V: np.ndarray, labels=None) -> DampingTerms:
        """Galerkin projection ``V^H X V`` of every term (the basis of a :class:`~squeal.core.subspace.ProjectedSystem`)."""
        n = V.shape[0]
        sys = ParametricSystem(tuple(f"x{i}" for i in range(n)), (), self.C, self.K)
        p = sys.project(V, labels=labels)
        return DampingTerms(self.ratio, p.C, p.K)


def with_damping(system: ParametricSystem, disc_damping: DampingTerms | None = None, disc_ratio: float | None = None,
                 stationary_damping: DampingTerms | None = None, stationary_ratio: float | None = None) -> ParametricSystem:
    """*system* with the damping ratios changed to *disc_ratio* / *stationary_ratio* (by the unit-ratio terms)."""
    C, K = list(system.C), list(system.K)
    for d, r in ((disc_damping, disc_ratio), (stationary_damping, stationary_ratio)):
        if d is None or r is None:
            continue
        s = float(r) - d.ratio
        if s == 0.0:
            continue
        C += [Term(s * t.matrix, t.mu_power, t.omega_power, t.spring) for t in d.C]
        K += [Term(s * t.matrix, t.mu_power, t.omega_power, t.spring) for t in d.K]
    return ParametricSystem(system.labels, system.M, tuple(C), tuple(K), system.springs)


def disc_damping_terms(brake, ratio: float, basis: np.ndarray | None = None) -> DampingTerms:
    """The disc's damping at unit ratio for a :class:`~squeal.core.coupling.CoupledBrake` built at *ratio*.

    ``2 omega_m`` on the disc rows/columns of C and ``2 i omega_m l`` times Omega in K (the
    Eq. 20 blocks divided by xi), taken to the real form by ``brake.Q`` when ``brake.real``, and
    projected on *basis* (``ProjectedSystem.basis``) when given.
    """
    nxi = brake.n
    sy = brake.disc_slice
    omega = np.asarray(brake.disc_omega, dtype=float)
    l = np.asarray(brake.disc_l, dtype=float)
    Dc = np.zeros((nxi, nxi), dtype=complex)
    Dk = np.zeros((nxi, nxi), dtype=complex)
    Dc[sy, sy] = np.diag(2.0 * omega)
    Dk[sy, sy] = np.diag(2j * omega * l)
    sys = ParametricSystem(brake.system.labels, (), (Term(Dc),), (Term(Dk, omega_power=1),))
    if brake.real:
        sys = sys.transform(brake.Q, real=True)
    d = DampingTerms(ratio, sys.C, sys.K)
    return d if basis is None else d.project(basis)


def stationary_damping_terms(brake, disc, basis: np.ndarray | None = None) -> DampingTerms | None:
    """Modal damping of the stationary parts at unit ratio (``None`` for Rayleigh, matrix or structural damping).

    Formed by assembling the brake twice with :func:`squeal.core.coupling.couple` - with the unit-ratio
    modal C and with C = 0 - and keeping the difference of the damping terms (Eq. 24 is linear
    in C). *disc* must be the disc modes the brake was assembled with.
    """
    st = brake.stationary
    kind = st.damping.kind
    if kind not in ("modal", "none"):
        return None
    ratio = st.damping.ratio if kind == "modal" else 0.0
    C1 = damping_matrix(dataclasses.replace(st, damping=Damping("modal", 1.0)))
    C1 = C1.toarray() if hasattr(C1, "toarray") else np.asarray(C1)
    kw = {"contact_mask": brake.contact_mask, "mu_profile": brake.mu_profile, "real": brake.real}
    a = couple(st, disc, damping=C1, **kw).system
    b = couple(st, disc, damping=np.zeros_like(C1), **kw).system
    if len(b.M) != len(brake.system.M) or not all(
            np.allclose(x.matrix, y.matrix, rtol=1e-12, atol=0) for x, y in zip(b.M, brake.system.M)):
        raise ParameterError("stationary_damping_terms: the disc does not match the one the brake was assembled with")
    if len(a.C) != len(b.C):
        raise ParameterError("stationary_damping_terms: the two assemblies have different damping terms")
    terms = []
    for ta, tb in zip(a.C, b.C):
        if (ta.mu_power, ta.omega_power, ta.spring) != (tb.mu_power, tb.omega_power, tb.spring):
            raise ParameterError("stationary_damping_terms: the two assemblies have different damping terms")
        diff = ta.matrix - tb.matrix
        if np.any(diff != 0):
            terms.append(Term(diff, ta.mu_power, ta.omega_power, ta.spring))
    d = DampingTerms(ratio, tuple(terms), ())
    return d if basis is None else d.project(basis)


def brake_damping(brake, disc, basis: np.ndarray | None = None) -> tuple[DampingTerms, DampingTerms | None]:
    """(disc, stationary) :class:`DampingTerms` of a brake assembled with *disc* (a ``PlateModes``).

    Give ``basis=model.projected.basis`` to freeze a projected system.
    """
    xi = np.atleast_1d(np.asarray(disc.damping_ratio, dtype=float))
    if xi.size and not np.all(xi == xi[0]):
        raise ParameterError("brake_damping: the disc modes have different damping ratios; one ratio parameter "
                             "cannot scale them")
    ratio = float(xi[0]) if xi.size else 0.0
    return disc_damping_terms(brake, ratio, basis), stationary_damping_terms(brake, disc, basis)


def spring_metadata(brake) -> tuple[dict[str, str], dict[str, str]]:
    """({spring: unit}, {spring: description}) of a brake's (or a stationary model's) interface springs."""
    st = getattr(brake, "stationary", brake)
    units = {s.name: s.unit for s in st.springs}
    descriptions = {s.name: s.description for s in st.springs if s.description}
    return units, descriptions


def rank_modes(s, band_hz, n_outputs: int) -> dict:
    """The FMU's outputs from a :class:`~squeal.core.eigen.Spectrum` (before the band is applied)."""
    s = s.band(*band_hz)
    f, sigma, alpha = s.frequency_hz, s.sigma, s.noise_index
    order = np.lexsort((f, -alpha))
    unstable = s.unstable_mask()
    out = {"n_modes": len(s), "n_unstable": int(unstable.sum()),
           "max_noise_index": float(alpha.max()) if len(s) else 0.0,
           "max_sigma": float(sigma.max()) if len(s) else 0.0, "dominant_frequency": 0.0}
    if unstable.any():
        iu = np.flatnonzero(unstable)
        out["dominant_frequency"] = float(f[iu[np.lexsort((f[iu], -alpha[iu]))[0]]])
    modes = np.zeros((n_outputs, 3))
    k = min(n_outputs, len(s))
    modes[:k] = np.column_stack([sigma[order[:k]], f[order[:k]], alpha[order[:k]]])
    for i in range(n_outputs):
        out[f"mode[{i + 1}].sigma"], out[f"mode[{i + 1}].frequency"], out[f"mode[{i + 1}].noise_index"] = map(float, modes[i])
    return out


def expected_outputs(system: ParametricSystem, mu: float, omega: float, springs: Mapping[str, float] | None = None, *,
                     band_hz=(0.0, 1.0e6), n_outputs: int = 20, disc_damping: DampingTerms | None = None,
                     disc_ratio: float | None = None, stationary_damping: DampingTerms | None = None,
                     stationary_ratio: float | None = None) -> dict:
    """The FMU's outputs by the library: ``spectrum(system.at(point), vectors=False)`` ranked as the FMU ranks them.

    Keys are the FMU's variable names (``n_unstable``, ``mode[1].sigma``, ...).
    """
    sys = with_damping(system, disc_damping, disc_ratio, stationary_damping, stationary_ratio)
    point = sys.point(mu, omega, springs)
    return rank_modes(spectrum(sys.at(point), point=point, vectors=False), band_hz, n_outputs)



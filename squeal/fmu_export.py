"""Freezing a parametric brake model for the FMU (``fmu/``), and the library's answers to compare with.

The FMU (:func:`fmu.build.build_fmu`) stores the *separate* terms of a
:class:`~squeal.parametric.ParametricSystem` - the friction (d mu)^p, speed Omega^q and spring
terms - so that every input can change at run time. This module holds the squeal side of it:

* :func:`freeze`: the arrays of ``terms.npz`` (one matrix per term, with its powers, its spring
  index and its group);
* :class:`DampingTerms` and :func:`brake_damping`: the damping of the disc and of the stationary
  parts as terms *at unit ratio*, so that the FMU's damping-ratio parameters act exactly;
* :func:`spring_metadata`: units and descriptions of the interface springs of a brake;
* :func:`expected_outputs`: the FMU's outputs computed by the library (:func:`squeal.eigen.spectrum`),
  the reference of the tests;
* :func:`build_from_config`: what ``squeal fmu build`` does.

Damping as a parameter
----------------------
Both damping models enter the assembled system linearly in their ratio:

* disc: ``2 xi omega_m`` on the disc rows and columns of C and ``2 i xi omega_m l Omega`` in K
  (Eq. 20; in the real cos/sin form after the transform by Q);
* stationary (modal): ``C_st = xi M Phi diag(2 omega) Phi^T M`` enters as ``L C_st T`` (two terms,
  mu^0 and mu^1).

The projection basis of :func:`squeal.subspace.project_modes` is computed from M and K at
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
from .errors import ParameterError
from .parametric import ParametricSystem, Term

__all__ = [
    "GROUP_DISC",
    "GROUP_FROZEN",
    "GROUP_STATIONARY",
    "DampingTerms",
    "brake_damping",
    "build_from_config",
    "disc_damping_terms",
    "expected_outputs",
    "freeze",
    "rank_modes",
    "spring_metadata",
    "stationary_damping_terms",
    "with_damping",
]

GROUP_FROZEN, GROUP_DISC, GROUP_STATIONARY = 0, 1, 2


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
        """Galerkin projection ``V^H X V`` of every term (the basis of a :class:`~squeal.subspace.ProjectedSystem`)."""
        n = V.shape[0]
        sys = ParametricSystem(tuple(f"x{i}" for i in range(n)), (), self.C, self.K)
        p = sys.project(V, labels=labels)
        return DampingTerms(self.ratio, p.C, p.K)


def _check_terms(name: str, terms, n: int, springs: Mapping[str, float]):
    for t in terms:
        if np.shape(t.matrix) != (n, n):
            raise ParameterError(f"{name}: expected ({n}, {n}) but found {np.shape(t.matrix)}")
        if t.spring is not None and t.spring not in springs:
            raise ParameterError(f"{name} names unknown spring '{t.spring}'")


def freeze(system: ParametricSystem, *, disc_damping: DampingTerms | None = None,
           stationary_damping: DampingTerms | None = None) -> dict[str, np.ndarray]:
    """The arrays of ``terms.npz``: ``M0, M1, ...`` and ``M_mu, M_omega, M_spring, M_group, M_count`` per matrix.

    Terms keep the order of *system* (group 0), followed by the disc (1) and stationary (2)
    damping terms at unit ratio. Spring indices refer to ``system.springs``.
    """
    if not isinstance(system, ParametricSystem):
        raise ParameterError(f"freeze: expected a ParametricSystem, not {type(system).__name__}")
    springs = system.spring_values
    index = {name: j for j, (name, _) in enumerate(system.springs)}
    out: dict[str, np.ndarray] = {}
    for name in ("M", "C", "K"):
        entries = [(t, GROUP_FROZEN) for t in getattr(system, name)]
        for group, d in ((GROUP_DISC, disc_damping), (GROUP_STATIONARY, stationary_damping)):
            if d is None:
                continue
            if name == "M":
                continue
            extra = getattr(d, name)
            _check_terms(f"{'disc' if group == GROUP_DISC else 'stationary'} damping {name} term", extra, system.n, springs)
            entries += [(t, group) for t in extra]
        for i, (t, _) in enumerate(entries):
            m = t.matrix.toarray() if hasattr(t.matrix, "toarray") else np.asarray(t.matrix)
            if not np.all(np.isfinite(m)):
                raise ParameterError(f"{name} term {i} has non-finite entries")
            out[f"{name}{i}"] = np.ascontiguousarray(m)
        out[f"{name}_count"] = np.array(len(entries))
        out[f"{name}_mu"] = np.array([t.mu_power for t, _ in entries], dtype=np.int64)
        out[f"{name}_omega"] = np.array([t.omega_power for t, _ in entries], dtype=np.int64)
        out[f"{name}_spring"] = np.array([-1 if t.spring is None else index[t.spring] for t, _ in entries], dtype=np.int64)
        out[f"{name}_group"] = np.array([g for _, g in entries], dtype=np.int64)
    return out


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
    """The disc's damping at unit ratio for a :class:`~squeal.coupling.CoupledBrake` built at *ratio*.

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

    Formed by assembling the brake twice with :func:`squeal.coupling.couple` - with the unit-ratio
    modal C and with C = 0 - and keeping the difference of the damping terms (Eq. 24 is linear
    in C). *disc* must be the disc modes the brake was assembled with.
    """
    from .coupling import couple
    from .stationary.damping import damping_matrix
    from .stationary.model import Damping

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
    """The FMU's outputs from a :class:`~squeal.eigen.Spectrum` (before the band is applied)."""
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


def build_from_config(cfg: dict, path, *, n_outputs: int = 20, model_name: str = "SquealBrake", progress=None,
                      model=None, fmi_version: int = 2):
    """``squeal fmu build``: build_model(cfg, projected=True), then :func:`fmu.build.build_fmu` of its projected system.

    The disc and stationary damping ratios become parameters (exact, see the module docstring),
    the band limits come from ``[analysis] band_hz``, the start values of mu and Omega from the
    first ``friction_coefficient`` and the first ``disc_speeds``. Returns (path, info).
    """
    import time

    from fmu.build import _model_identifier, build_fmu

    from .analysis import build_model

    say = progress or (lambda step: None)
    # refuse bad arguments before the (long) model build
    if isinstance(n_outputs, bool) or not isinstance(n_outputs, int) or not 1 <= n_outputs <= 10000:
        raise ParameterError(f"n_outputs must be an integer in [1, 10000] but found {n_outputs!r}")
    if not str(path).endswith(".fmu"):
        raise ParameterError(f"the FMU path must end in .fmu but found '{path}'")
    if fmi_version not in (2, 3):
        raise ParameterError(f"fmi_version must be 2 or 3 but found {fmi_version!r}")
    _model_identifier(model_name)
    t0 = time.perf_counter()
    if model is None:
        model = build_model(cfg, projected=True, progress=say)
    if model.projected is None:
        raise ParameterError("build_from_config: the model has no projected system")
    say("damping terms")
    disc_d, st_d = brake_damping(model.brake, model.brake.disc, model.projected.basis)
    units, descriptions = spring_metadata(model.brake)
    a = cfg["analysis"]
    say("FMU")
    t1 = time.perf_counter()
    out = build_fmu(model.projected.system, path, n_outputs=n_outputs, band_hz=tuple(a["band_hz"]),
                    disc_damping=disc_d, stationary_damping=st_d, spring_units=units,
                    spring_descriptions=descriptions, mu=a["friction_coefficient"][0], omega=a["disc_speeds"][0],
                    model_name=model_name, fmi_version=fmi_version)
    info = {**model.info, "seconds_fmu": time.perf_counter() - t1, "seconds_fmu_total": time.perf_counter() - t0}
    return out, info

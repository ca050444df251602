"""``verify``: predicted unstable modes against time integration (docs/formulation.md, ladder rungs 5-6).

For each of the top predicted unstable modes (largest noise index above the threshold):

1. start the motion on that mode alone: the real part of its first-order eigenvector
   ``Re[phi, lambda phi]`` (the prediction chooses the excitation, the span and the sampling;
   nothing else of it reaches the estimate);
2. integrate Eq. 24 (:func:`transient.linear.simulate`, the matrices of the eigen solve);
3. integrate the untransformed disc-frame equations from the same physical state
   (:class:`transient.discframe.DiscFrameModel`);
4. estimate sigma and omega from each record of contact-node displacements by the matrix
   pencil (:func:`transient.estimate.estimate_mode`), with the data-based uncertainty, and
   compare the physical trajectories of the two simulations sample by sample.

Where modes above the band grow so much faster that they would overtake the record (the reduced
reference brake: friction-layer modes at 16-90 kHz with sigma up to ~7.6e4 1/s), both
integrations run on the invariant subspace of the modes up to 1.2 x the band top
(:mod:`transient.filtering`; ``spectral_filter``).

With no unstable mode, ``stable="least_damped"`` verifies the decay of the least-damped modes
instead (``"error"``, the default, refuses).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sps

from squeal.core.eigen import Spectrum, solve_standard, spectrum
from squeal.core.system import SecondOrderSystem

from .discframe import DiscFrameModel
from .errors import NoUnstableModeError, TransientError
from .estimate import EnvelopeFit, ModeEstimate, envelope_fit, estimate_mode
from .integrate import Limits, Response
from .linear import LinearModel, mode_state, simulate, simulate_system
from .filtering import band_filter
from .rational import pade_inverse
from squeal.io import atomic_write

__all__ = ["ModeCheck", "VerificationResult", "verify", "verify_system", "check_arguments", "plot_verification",
           "span_for", "integration_sigma_bound"]


@dataclass(frozen=True)
class ModeCheck:
    """One predicted mode against its simulations.

    predicted : eigenvalue lambda = sigma + i omega of the eigen solve.
    eq24, disc_frame : estimates from the Eq. 24 and disc-frame records (disc_frame None if skipped).
    trajectory_difference : max over samples of |x_eq24 - x_disc| / max |x_eq24| (contact displacements).
    index : position of the mode in the spectrum of the point (after the band selection, if any).
    filter_removed : with a spectral filter, the largest fraction of the state removed by one
        projection in either simulation (rounding and integrator error only: ~1e-11..1e-7).
    sigma_bound : resolution (1/s) of the measured sigma (``eq24``): the estimator's data-based
        spread plus the integrator's bound (:func:`integration_sigma_bound`). A difference from
        the prediction below it cannot be resolved by the record.

    For :func:`verify_system` ``eq24`` / ``eq24_response`` are the estimate and record of the
    integrated system itself (there is no Eq. 24 and no disc frame).
    """

    index: int
    predicted: complex
    noise_index: float
    eq24: ModeEstimate
    eq24_response: Response
    disc_frame: ModeEstimate | None = None
    disc_response: Response | None = None
    trajectory_difference: float | None = None
    envelope: EnvelopeFit | None = None
    disc_envelope: EnvelopeFit | None = None
    filter_removed: float | None = None
    sigma_bound: float | None = None

    @staticmethod
    def _rel(a: float, b: float) -> float:
        return abs(a - b) / abs(b) if b != 0 else float("inf")

    @property
    def sigma_error(self) -> float:
        """|sigma_eq24 - sigma_predicted| / |sigma_predicted|."""
        return self._rel(self.eq24.sigma, self.predicted.real)

    @property
    def omega_error(self) -> float:
        return self._rel(self.eq24.omega, self.predicted.imag)

    def resolved(self, sigma_tol: float = 0.02) -> bool:
        """The record resolves sigma to *sigma_tol* relative: ``sigma_bound <= sigma_tol |sigma_predicted|``
        (True when no bound is known)."""
        return self.sigma_bound is None or self.sigma_bound <= sigma_tol * abs(self.predicted.real)

    @property
    def growth_confirmed(self) -> bool | None:
        """The record shows the mode grows: measured sigma above its resolution (None without a bound)."""
        return None if self.sigma_bound is None else bool(self.eq24.sigma > self.sigma_bound)

    @property
    def disc_sigma_error(self) -> float | None:
        return None if self.disc_frame is None else self._rel(self.disc_frame.sigma, self.predicted.real)

    @property
    def disc_omega_error(self) -> float | None:
        return None if self.disc_frame is None else self._rel(self.disc_frame.omega, self.predicted.imag)

    def to_dict(self) -> dict:
        def est(e):
            return None if e is None else {"sigma": e.sigma, "omega": e.omega, "sigma_err": e.sigma_err,
                                           "omega_err": e.omega_err, "frequency_hz": e.frequency_hz,
                                           "energy_share": e.energy_share, "residual": e.residual}

        return {
            "index": self.index, "predicted_sigma": self.predicted.real, "predicted_omega": self.predicted.imag,
            "predicted_frequency_hz": self.predicted.imag / (2 * math.pi), "noise_index": self.noise_index,
            "eq24": est(self.eq24), "disc_frame": est(self.disc_frame),
            "sigma_rel_error": self.sigma_error, "omega_rel_error": self.omega_error,
            "disc_sigma_rel_error": self.disc_sigma_error, "disc_omega_rel_error": self.disc_omega_error,
            "trajectory_difference": self.trajectory_difference, "filter_removed": self.filter_removed,
            "sigma_bound": self.sigma_bound, "resolved": self.resolved(), "growth_confirmed": self.growth_confirmed,
            "method": self.eq24_response.method,
            "t_end": float(self.eq24_response.t[-1]), "samples": int(self.eq24_response.t.size),
            "seconds_eq24": self.eq24_response.wall_time,
            "seconds_disc_frame": None if self.disc_response is None else self.disc_response.wall_time,
        }


@dataclass(frozen=True)
class VerificationResult:
    """Predicted against simulated modes at one operating point.

    point : the OperatingPoint (None for :func:`verify_system` without one).
    stable : True when no mode passed the threshold and the least-damped ones were checked.
    integrated : what was integrated: ``"eq24"`` (:func:`verify`: Eq. 24, and the disc frame where
        asked) or ``"system"`` (:func:`verify_system`: the second-order system itself); names the
        table's column of the simulated sigma.
    """

    point: object
    checks: tuple
    stable: bool
    seconds: float
    notes: tuple = field(default=())
    integrated: str = "eq24"

    def __post_init__(self):
        if self.integrated not in ("eq24", "system"):
            raise TransientError(f"integrated must be 'eq24' or 'system' but found {self.integrated!r}")

    def passed(self, sigma_tol: float = 0.02, omega_tol: float = 1e-3, disc_sigma_tol: float = 0.03) -> bool:
        """Every check within the tolerances of issue 5 (relative), and resolved to *sigma_tol*
        (:meth:`ModeCheck.resolved`: a record that cannot resolve sigma confirms nothing)."""
        for c in self.checks:
            if not (c.sigma_error <= sigma_tol and c.omega_error <= omega_tol and c.resolved(sigma_tol)):
                return False
            if c.disc_frame is not None and not c.disc_sigma_error <= disc_sigma_tol:
                return False
        return True

    def table(self) -> str:
        """A plain-text table: predicted and simulated sigma, omega and relative errors (the disc-frame
        and trajectory columns only for :func:`verify`, where they exist)."""
        nan = float("nan")
        eq24 = self.integrated == "eq24"
        sim = "sigma_eq24" if eq24 else "sigma_sim"
        head = f"{'f_Hz':>10} {'sigma_pred':>11} {sim:>11} {'rel':>8} "
        head += (f"{'sigma_disc':>11} {'rel':>8} {'omega_rel':>9} {'disc_om':>9} {'traj':>8} " if eq24
                 else f"{'omega_rel':>9} ")
        rows = [_where(self.point) + (" (stable: least-damped modes)" if self.stable else ""), head + f"{'sig_bound':>9}"]
        for c in self.checks:
            d = c.disc_frame
            row = f"{c.predicted.imag / (2 * math.pi):>10.2f} {c.predicted.real:>11.5g} {c.eq24.sigma:>11.5g} {c.sigma_error:>8.1e} "
            if eq24:
                row += (f"{(d.sigma if d else nan):>11.5g} {(c.disc_sigma_error if d else nan):>8.1e} {c.omega_error:>9.1e} "
                        f"{(c.disc_omega_error if d else nan):>9.1e} "
                        f"{(c.trajectory_difference if c.trajectory_difference is not None else nan):>8.1e} ")
            else:
                row += f"{c.omega_error:>9.1e} "
            rows.append(row + f"{(c.sigma_bound if c.sigma_bound is not None else nan):>9.2e}")
        return "\n".join(rows)

    def to_dict(self) -> dict:
        p = self.point
        return {"integrated": self.integrated, "mu": getattr(p, "mu", None), "omega": getattr(p, "omega", None),
                "parameters": dict(p.values) if p is not None else {},
                "stable": self.stable, "seconds": self.seconds, "notes": list(self.notes),
                "passed": self.passed(), "modes": [c.to_dict() for c in self.checks]}


def span_for(eigenvalue: complex, *, growth: float = 1.0, min_cycles: float = 40, max_cycles: float = 300,
             samples_per_period: int = 16) -> tuple[float, float]:
    """(t_end, dt) for a mode: ``growth / |sigma|`` clipped to [min_cycles, max_cycles] periods."""
    lam = complex(eigenvalue)
    if not (np.isfinite(lam) and lam.imag > 0):
        raise TransientError(f"need an oscillating mode (omega > 0) but found {lam}")
    if not (0 < min_cycles <= max_cycles) or samples_per_period < 4:
        raise TransientError("need 0 < min_cycles <= max_cycles and samples_per_period >= 4")
    period = 2 * math.pi / lam.imag
    t = growth / abs(lam.real) if lam.real != 0 else math.inf
    t = min(max(t, min_cycles * period), max_cycles * period)
    return t, period / samples_per_period


def check_arguments(top, noise_index_threshold=0.0, disc_frame_cycles=None,
                    names=("top", "noise_index_threshold", "disc_frame_cycles")) -> None:
    """Refuse bad arguments of :func:`verify` (before any model is built); *names* label them in the message."""
    if disc_frame_cycles is not None and not (math.isfinite(float(disc_frame_cycles)) and disc_frame_cycles >= 5):
        raise TransientError(f"{names[2]} must be a number of periods >= 5 but found {disc_frame_cycles}")
    if not (isinstance(top, (int, np.integer)) and not isinstance(top, bool) and top >= 1):
        raise TransientError(f"{names[0]} must be an integer >= 1 but found {top!r}")
    if not math.isfinite(float(noise_index_threshold)):
        raise TransientError(f"{names[1]} must be finite but found {noise_index_threshold}")


def verify(brake, point, *, top: int = 3, noise_index_threshold: float = 0.0, band_hz=None, disc=None, damping=None,
           disc_frame: bool = True, stable: str = "error", growth: float = 1.0, min_cycles: float = 40,
           max_cycles: float = 300, samples_per_period: int = 16, method: str = "auto", rtol: float = 1e-10,
           limits: Limits = Limits(), solver=solve_standard, spectral_filter: str = "auto",
           filter_cutoff_hz: float | None = None, disc_frame_cycles: float | None = None) -> VerificationResult:
    """Verify the top predicted unstable modes of *brake* at *point* by time integration.

    Parameters
    ----------
    brake : CoupledBrake
    point : OperatingPoint (``brake.system.point(mu, Omega, springs)``)
    top : how many modes (largest noise index first).
    noise_index_threshold : only modes with noise index above it count as unstable.
    band_hz : (low, high), optional
        Only modes with a frequency in this band (Hz) are candidates (e.g. the analysis band:
        a reduced model has spurious unstable modes far above it).
    disc, damping : the disc modes and the stationary damping matrix the brake was coupled with,
        needed by the disc-frame equations (default: ``brake.disc`` / ``brake.damping`` when the
        brake carries them, else the damping of ``brake.stationary.damping``); they are checked
        against the brake's Eq. 24 at Omega = 0.
    disc_frame : also integrate the disc-frame equations (step 6).
    stable : ``"error"`` (no unstable mode -> :class:`NoUnstableModeError`) or ``"least_damped"``.
    growth, min_cycles, max_cycles, samples_per_period : span and sampling (:func:`span_for`).
    method, rtol, limits : integration (every run is bounded by *limits*); ``"auto"``: DOP853, or
        where the model is stiff the exact ``expm`` stepping for Eq. 24 and Radau for the
        disc frame (:func:`~transient.integrate.choose_method`).
    solver : eigen solver for the prediction.
    spectral_filter : ``"auto"``, ``"band"`` or ``"none"``
        ``"band"``: integrate on the invariant subspace of the modes up to *filter_cutoff_hz*
        (default 1.2 x the band top, the projection cut-off of the subspace method), see
        :mod:`transient.filtering`: the same matrices, with the out-of-band modes (on the
        reference brake: strongly unstable friction-layer modes above 16 kHz) removed at every
        step. ``"auto"``: ``"band"`` when *band_hz* is given and a mode above the cut-off grows
        that it would overtake a chosen mode's record (the span check refuses it), else ``"none"``.
    disc_frame_cycles : float, optional
        Limit the disc-frame record to this many periods of the mode (default: the span of the
        Eq. 24 record). Its explicit integration is paced by the highest mode of the model
        (~130 kHz on the reference brake: ~1e5 steps per 10 ms), not by the mode under test.
    """
    start = time.perf_counter()
    check_arguments(top, noise_index_threshold, disc_frame_cycles)
    st_damping = getattr(getattr(brake, "stationary", None), "damping", None)
    if getattr(st_damping, "kind", None) == "structural":
        # (1 + i eta) K holds for harmonic motion at omega > 0 only; in the time domain it is
        # non-causal (the conjugate roots grow), so a record cannot confirm its eigenvalues
        raise TransientError("structural (hysteretic) damping has no time-domain form: verify a model with modal, "
                             "Rayleigh or matrix damping ([stationary.damping] kind)")
    _check_stable(stable)
    thr = float(noise_index_threshold)
    if spectral_filter not in ("auto", "band", "none"):
        raise TransientError(f"spectral_filter must be 'auto', 'band' or 'none' but found '{spectral_filter}'")
    system = brake.system.at(point)
    spec = spectrum(system, solver, point=point)
    sigma_top = float(spec.sigma.max())  # over all modes, in band or not
    notes = []
    flt = None
    if band_hz is not None:
        lo, hi = (float(v) for v in band_hz)
        if not (0 <= lo < hi):
            raise TransientError(f"band_hz must be (low, high) with 0 <= low < high but found {band_hz}")
    cut_hz = None
    if spectral_filter != "none":
        if filter_cutoff_hz is None and band_hz is None:
            if spectral_filter == "band":
                raise TransientError("spectral_filter='band' needs band_hz or filter_cutoff_hz")
        else:
            cut_hz = float(filter_cutoff_hz) if filter_cutoff_hz is not None else 1.2 * hi
            if not (math.isfinite(cut_hz) and cut_hz > 0):
                raise TransientError(f"filter_cutoff_hz must be a positive frequency (Hz) but found {filter_cutoff_hz}")
    full_spec = spec
    if band_hz is not None:
        spec = spec.band(lo, hi)
        if len(spec) == 0:
            raise NoUnstableModeError(f"no mode at all in the band {lo:g}-{hi:g} Hz")
    chosen, is_stable = _choose(spec, top, thr, stable, _where(point), notes)
    model = LinearModel(system)
    flt = None
    if cut_hz is not None and spectral_filter == "band":
        flt, sigma_top = _band_filter(model, cut_hz, notes)
    plans = None  # spans first: a mode that cannot be verified is refused before any expensive set-up
    while plans is None:
        try:
            plans = _plans(spec, chosen, sigma_top, growth, min_cycles, max_cycles, samples_per_period, notes)
        except TransientError:
            # "auto": the out-of-band modes above the cut-off would overtake the record; filter them
            if flt is not None or cut_hz is None or not (full_spec.frequency_hz > cut_hz).any():
                raise
            flt, sigma_top = _band_filter(model, cut_hz, notes)
    if flt is not None and any(lam.imag > flt.cutoff for _, lam, _, _ in plans):
        raise TransientError(f"filter_cutoff_hz = {cut_hz:g} Hz lies below a mode to verify: raise it above the band")
    df_model = DiscFrameModel.from_brake(brake, point, disc=disc, damping=damping) if disc_frame else None
    df_flt = None if (flt is None or df_model is None) else df_model.ground_filter(brake, flt)

    def run(i, lam, z0, t_end, dt):
        return simulate(brake, point, z0, t_end, dt=dt, method=method, rtol=rtol, limits=limits, model=model,
                        spectral_filter=flt)

    def disc_frame_check(i, lam, z0, r24, env):
        rdf = edf = diff = envd = None
        if df_model is not None:
            n_df = r24.t.size
            if disc_frame_cycles is not None:
                n_df = min(n_df, int(math.ceil(float(disc_frame_cycles) * 2 * math.pi / lam.imag / r24.dt)) + 1)
            rdf = df_model.simulate(df_model.state_from_brake(brake, z0), float(r24.t[n_df - 1]), n_samples=n_df,
                                    method=method, rtol=rtol, limits=limits, spectral_filter=df_flt)
            edf = estimate_mode(rdf.t, rdf.displacement)
            x24 = r24.displacement[:n_df]
            diff = float(np.max(np.abs(rdf.displacement - x24)) / np.max(np.abs(x24)))
            envd = _envelope(rdf, env.channel if env is not None else None)
        removed = None
        if flt is not None:
            removed = max(r.extra["filter"].max_removed for r in (r24, rdf) if r is not None)
        return dict(disc_frame=edf, disc_response=rdf, trajectory_difference=diff, disc_envelope=envd,
                    filter_removed=removed)

    checks = _check_modes(spec, plans, run, rtol, disc_frame_check)
    if flt is not None and checks:
        notes.append(f"largest fraction of the state removed by one projection: {max(c.filter_removed for c in checks):.2g}")
    return VerificationResult(point, tuple(checks), is_stable, time.perf_counter() - start, tuple(notes))


def verify_system(system: SecondOrderSystem, eigenvalues, vectors, *, point=None, top: int = 3,
                  noise_index_threshold: float = 0.0, stable: str = "error", growth: float = 1.0,
                  min_cycles: float = 40, max_cycles: float = 300, samples_per_period: int = 16,
                  method: str = "auto", rtol: float = 1e-10, limits: Limits = Limits(), channels: int = 8,
                  sigma_max: float | None = None, pade_order: int = 2) -> VerificationResult:
    """Verify predicted unstable modes of a (large, sparse) second-order system by time integration.

    ``M x'' + C x' + K x = 0`` (``system``, e.g. an imported FE brake at one point:
    ``FEBrake.system.at(FEBrake.point(...))``) is integrated, untransformed, from the real part of
    each chosen mode's state ``Re[phi, lambda phi]``; sigma and omega are read from the record by
    the matrix pencil (:func:`~transient.estimate.estimate_mode`) and compared with the prediction,
    with the resolution :attr:`ModeCheck.sigma_bound` (estimator spread plus integrator bound).
    A sparse system is stepped by the implicit [m/m] Pade scheme on the sample grid (sparse LUs of
    ``M + c C + c^2 K``, no dense state matrix, :class:`~transient.rational.PadeStepper`): stable at
    any step however high the model's top frequency, and with an error of sigma relative to sigma
    (1.6e-4 at 16 samples per period, m = 2), so that growth rates far below the integrator's
    absolute accuracy of other schemes stay resolvable.

    Parameters
    ----------
    system : SecondOrderSystem
        Real (or complex) M, C, K, dense or scipy.sparse.
    eigenvalues : array (m,) of complex
        Predicted eigenvalues (1/s, rad/s), e.g. ``RegionSolve.eigenvalues``; those with omega <= 0 are ignored.
    vectors : array (n, m)
        Their right eigenvectors (displacement part), e.g. ``RegionSolve.vectors``.
    point : OperatingPoint, optional
        Recorded in the result.
    top : how many unstable modes (largest noise index first).
    noise_index_threshold : only modes with noise index above it count as unstable.
    stable : ``"error"`` (no unstable mode -> :class:`NoUnstableModeError`) or ``"least_damped"``.
    growth, min_cycles, max_cycles, samples_per_period : span and sampling (:func:`span_for`).
    method : ``"auto"`` (``"pade"`` for a sparse system, else as :func:`~transient.linear.simulate_system`),
        ``"pade"``, ``"expm"`` or a ``solve_ivp`` method.
    rtol : relative tolerance of ``solve_ivp`` methods.
    limits : bounds on every run.
    channels : DOFs recorded per mode: those of the largest |phi| (the estimator uses their leading
        principal components).
    sigma_max : float, optional
        Largest growth rate (1/s) of the whole model when known (e.g. from a wider region solve).
        The spans are shortened so that faster-growing modes cannot overtake a record; only the
        given eigenvalues (and this) are accounted for.
    pade_order : m of the Pade scheme.

    Returns
    -------
    VerificationResult
    """
    start = time.perf_counter()
    check_arguments(top, noise_index_threshold)
    _check_stable(stable)
    if not (isinstance(channels, (int, np.integer)) and channels >= 1):
        raise TransientError(f"channels must be an integer >= 1 but found {channels!r}")
    lam = np.asarray(eigenvalues, dtype=complex).reshape(-1)
    X = np.asarray(vectors)
    if X.ndim != 2 or X.shape != (system.n, lam.size):
        raise TransientError(f"vectors: expected shape ({system.n}, {lam.size}) (one column per eigenvalue) "
                             f"but found {X.shape}")
    if not (np.all(np.isfinite(lam)) and np.all(np.isfinite(X))):
        raise TransientError("eigenvalues and vectors must be finite")
    keep = np.flatnonzero(lam.imag > 0)
    keep = keep[np.argsort(lam.imag[keep], kind="stable")]
    if keep.size == 0:
        raise NoUnstableModeError("no oscillating mode (omega > 0) among the eigenvalues given")
    norms = np.linalg.norm(X[:, keep], axis=0)
    if not np.all(norms > 0):
        raise TransientError("an eigenvector is zero")
    spec = Spectrum(lam[keep], X[:, keep] / norms, None, point, system.labels)
    notes = []
    sigma_top = float(spec.sigma.max())
    if sigma_max is not None:
        sigma_top = max(sigma_top, float(sigma_max))
    else:
        notes.append(f"spans account for the growth of the {spec.eigenvalues.size} modes given only "
                     f"(largest sigma {sigma_top:.4g} 1/s; sigma_max= for faster modes outside them)")
    chosen, is_stable = _choose(spec, top, float(noise_index_threshold), stable, _where(point), notes)
    plans = _plans(spec, chosen, sigma_top, growth, min_cycles, max_cycles, samples_per_period, notes)
    sparse = any(sps.issparse(a) for a in (system.M, system.C, system.K))
    model = None if (sparse or method == "pade") else LinearModel(system)

    def run(i, lam_i, z0, t_end, dt):
        dofs = np.sort(np.argsort(-np.abs(spec.vectors[:, i]), kind="stable")[:channels])
        P = np.zeros((dofs.size, system.n))
        P[np.arange(dofs.size), dofs] = 1.0
        return simulate_system(system, z0, t_end, dt=dt, observe=P, labels=[system.labels[j] for j in dofs],
                               method=method, rtol=rtol, limits=limits, model=model, pade_order=pade_order)

    checks = _check_modes(spec, plans, run, rtol)
    return VerificationResult(point, tuple(checks), is_stable, time.perf_counter() - start, tuple(notes),
                              integrated="system")


def _check_stable(stable) -> None:
    if stable not in ("error", "least_damped"):
        raise TransientError(f"stable must be 'error' or 'least_damped' but found '{stable}'")


def _where(point) -> str:
    if point is None:
        return "the system"
    return f"mu = {point.mu:g}, Omega = {point.omega:g} rad/s"


def _choose(spec, top: int, threshold: float, stable: str, where: str, notes: list) -> tuple[np.ndarray, bool]:
    """(indices into *spec* of the modes to check, no unstable mode) for :func:`verify` and :func:`verify_system`."""
    unstable = spec.unstable()
    unstable = unstable[spec.noise_index[unstable] > threshold]
    if unstable.size:
        return unstable[:top], False
    if stable == "error":
        raise NoUnstableModeError(
            f"no unstable mode to verify at {where} (noise index threshold {threshold:g}; largest noise index "
            f"{spec.noise_index.max():.3g}); use stable='least_damped' to check the decay of the least-damped modes"
        )
    notes.append("no unstable mode: the least-damped modes are checked (decay)")
    return np.argsort(-spec.sigma, kind="stable")[:top], True


def _check_modes(spec, plans, run, rtol: float, more=None) -> list:
    """Per plan (index, lambda, t_end, dt): start the mode alone (:func:`mode_state`), ``run(i, lam, z0, t_end, dt)``
    -> Response, estimate sigma and omega from its record with their resolution; ``more(i, lam, z0, response,
    envelope)`` -> further :class:`ModeCheck` fields (the disc frame of :func:`verify`)."""
    checks = []
    for i, lam, t_end, dt in plans:
        z0 = mode_state(lam, spec.vectors[:, i])
        r = run(i, lam, z0, t_end, dt)
        e = estimate_mode(r.t, r.displacement)
        env = _envelope(r)
        fields = more(i, lam, z0, r, env) if more is not None else {}
        bound = e.sigma_err + integration_sigma_bound(r, e.eigenvalue, rtol)
        checks.append(ModeCheck(int(i), lam, float(spec.noise_index[i]), e, r, envelope=env, sigma_bound=bound,
                                **fields))
    return checks


#: Unit round-off of float64.
EPS = float(np.finfo(float).eps)


def integration_sigma_bound(response: Response, lam: complex, rtol: float) -> float:
    """Bound (1/s) on the error of a growth rate *lam* read from *response*, due to the integrator.

    The record's log amplitude over the span T is off by at most a relative error ``e``, so its
    slope by ``e / T``; plus, for the Pade stepping, the exact bias of the recurrence at *lam*:

    * ``"pade<m>"``: ``|Re lam - Re lam*| + steps * max(eps, r) / T`` with ``R_m(h lam*) = e^(h lam)``
      (:func:`~transient.rational.pade_inverse`): the exact error of the recurrence for a mode
      recorded with the pole *lam* (the measured one), r the measured relative residual of a
      step's solves (:class:`~transient.rational.PadeLog`);
    * ``"expm"`` (exact propagator): ``steps * eps / T``;
    * ``solve_ivp`` methods: ``nfev * rtol / T`` (local error ~rtol per step, fewer steps than evaluations).
    """
    T = float(response.t[-1])
    log = response.extra.get("pade")
    if log is not None:
        bias = abs(complex(lam).real - pade_inverse(lam, log.dt, log.order).real)
        return bias + (log.order + 1) * EPS * abs(complex(lam)) + log.steps * max(EPS, log.step_residual) / T
    if response.method == "expm":
        return (response.t.size - 1) * EPS / T
    return response.nfev * float(rtol) / T


def _plans(spec, chosen, sigma_top, growth, min_cycles, max_cycles, samples_per_period, notes):
    plans, mine = [], []
    for i in chosen:
        lam = complex(spec.eigenvalues[i])
        t_end, dt = span_for(lam, growth=growth, min_cycles=min_cycles, max_cycles=max_cycles,
                             samples_per_period=samples_per_period)
        plans.append((i, lam, _dominance_limit(lam, sigma_top, t_end, mine), dt))
    notes.extend(mine)
    return plans


def _band_filter(model: LinearModel, cut_hz: float, notes: list):
    """(SpectralFilter, largest kept sigma) for the modes up to *cut_hz*, with a note."""
    flt = band_filter(model.S, 2 * math.pi * cut_hz)
    removed = flt.removed[flt.removed.imag >= 0]
    notes.append(
        f"spectral filter: integrated on the invariant subspace of the {flt.kept.size} eigenvalues with |f| <= "
        f"{cut_hz:.6g} Hz; removed {flt.removed.size} above it, the fastest growing at "
        f"{abs(removed[np.argmax(removed.real)].imag) / (2 * math.pi):.0f} Hz with sigma {flt.sigma_removed:.4g} 1/s"
        if removed.size else f"spectral filter at {cut_hz:.6g} Hz: nothing removed")
    return flt, flt.sigma_kept


#: ln of how much a faster-growing mode, excited only by rounding and integration error
#: (~1e-10 relative), may grow relative to the mode under test during a run (e^10 ~ 2e4: it
#: stays below ~1e-6 of it).
DOMINANCE_BUDGET = 10.0


def _dominance_limit(lam: complex, sigma_top: float, t_end: float, notes: list) -> float:
    """Shorten the span so that modes growing faster than *lam* cannot take over the record."""
    gap = sigma_top - lam.real
    if gap <= 0 or gap * t_end <= DOMINANCE_BUDGET:
        return t_end
    limit = DOMINANCE_BUDGET / gap
    period = 2 * math.pi / lam.imag
    if limit < 5 * period:
        raise TransientError(
            f"the mode at {lam.imag / (2 * math.pi):.1f} Hz (sigma {lam.real:.4g} 1/s) cannot be verified in the time "
            f"domain: a mode growing faster by {gap:.4g} 1/s (largest sigma {sigma_top:.4g} 1/s) would overtake its "
            f"record after {limit:.3g} s, fewer than 5 periods; give band_hz with spectral_filter='band' (integration on "
            "the invariant subspace of the band), verify the faster modes (no band) or remove them from the model"
        )
    notes.append(f"{lam.imag / (2 * math.pi):.1f} Hz: span shortened to {limit:.4g} s ({limit / period:.0f} periods) "
                 "so that faster-growing modes stay negligible")
    return limit


def _envelope(r: Response, channel: int | None = None) -> EnvelopeFit | None:
    try:
        return envelope_fit(r.t, r.displacement, channel=channel)
    except TransientError:
        return None


def plot_verification(result: VerificationResult, path) -> None:
    """PNG: per mode, the log-envelope of the simulated records against the predicted exponential
    (left) and their deviation from it (right)."""
    from matplotlib.figure import Figure  # no pyplot: no global back-end state is touched

    checks = result.checks
    if not checks:
        raise TransientError("nothing to plot: the result has no checks")
    fig = Figure(figsize=(12, 3.3 * len(checks)))
    axes = fig.subplots(len(checks), 2, squeeze=False)
    fig.suptitle(f"Time-domain verification, {_where(result.point)}"
                 + (" (stable: decay of the least-damped modes)" if result.stable else ""), fontsize=12)
    for row, c in zip(axes, checks):
        lam = c.predicted
        ax, axd = row
        for env, label, style in ((c.envelope, "Eq. 24 (transformed)", dict(color="C0", lw=2.2)),
                                  (c.disc_envelope, "disc frame (untransformed)", dict(color="C1", lw=1.2, ls="--"))):
            if env is None:
                continue
            t_ms = 1e3 * env.t
            anchor = env.log_amplitude[0] - lam.real * env.t[0]
            ax.plot(t_ms, env.log_amplitude - anchor, label=label, **style)
            axd.plot(t_ms, env.log_amplitude - anchor - lam.real * env.t, label=label, **style)
        if c.envelope is not None:
            t = np.array([c.envelope.t[0], c.envelope.t[-1]])
            ax.plot(1e3 * t, lam.real * t, color="k", lw=0.9, ls=":", label=f"predicted e^(sigma t), sigma = {lam.real:.4g} 1/s")
        axd.axhline(0.0, color="k", lw=0.9, ls=":")
        ax.set_xlabel("t (ms)")
        ax.set_ylabel("log envelope (rel. to start)")
        axd.set_xlabel("t (ms)")
        axd.set_ylabel("log envelope - predicted")
        err_d = "" if c.disc_frame is None else f"; disc frame sigma {c.disc_frame.sigma:.5g} ({c.disc_sigma_error:.1e})"
        ax.set_title(f"{lam.imag / (2 * math.pi):.1f} Hz: sigma pred {lam.real:.5g}, Eq. 24 {c.eq24.sigma:.5g} "
                     f"(rel {c.sigma_error:.1e}){err_d}", fontsize=8.5)
        traj = "" if c.trajectory_difference is None else f", trajectories differ by {c.trajectory_difference:.1e}"
        axd.set_title(f"omega pred {lam.imag:.6g} rad/s, Eq. 24 rel err {c.omega_error:.1e}{traj}", fontsize=8.5)
        ax.legend(fontsize=7.5, loc="best")
        ax.grid(alpha=0.3)
        axd.grid(alpha=0.3)
        axd.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))

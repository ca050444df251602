"""Time integration of the assembled moving-load system, Eq. 24 (docs/formulation.md, ladder rung 5).

The state is ``z = [xi, xi']`` and ``B z' = -A z`` with (A, B) from
:meth:`squeal.core.system.SecondOrderSystem.to_first_order`, exactly the pencil the eigen solver
uses: ``z' = S z`` with ``S = -B^{-1} A`` formed once by an LU solve of B. Its top block row is
``[0, I]`` (checked), so a right-hand side costs one ``n x 2n`` product.

With the real cos/sin disc basis (``couple(..., real=True)``) all matrices are real and so is the
response. With the complex (paper) form a conjugate-symmetric initial state gives a real
physical response; :attr:`Response.imag_residual` reports how real it came out.

``method="expm"`` steps the exact propagator ``expm(S dt)`` on the sample grid instead of
``solve_ivp``; :func:`benchmark_expm` compares the two (accuracy, speed).
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg
import scipy.sparse as sps

from squeal.errors import nearest
from squeal.core.system import SecondOrderSystem

from .errors import IntegrationLimitError, TransientError
from .filtering import FilterLog
from .integrate import Limits, Response, check_state, choose_method, integrate, sample_times, spectral_radius
from .rational import PadeStepper

__all__ = ["LinearModel", "simulate_system", "simulate", "mode_state", "random_state", "dof_state",
           "brake_observation", "benchmark_expm"]


class LinearModel:
    """``z' = S z`` for a :class:`SecondOrderSystem`, S from its first-order pencil (Appendix A)."""

    def __init__(self, system: SecondOrderSystem):
        self.system = system
        fo = system.to_first_order()
        n = system.n
        self.n = n
        lu = scipy.linalg.lu_factor(np.asarray(fo.B), check_finite=False)
        S = -scipy.linalg.lu_solve(lu, np.asarray(fo.A), check_finite=False)
        if not np.all(np.isfinite(S)):
            raise TransientError("the mass matrix is singular: the state matrix -B^-1 A is not finite")
        self.S = S
        top = S[:n]
        self._structured = bool(np.array_equal(top[:, :n], np.zeros((n, n))) and np.array_equal(top[:, n:], np.eye(n)))
        self._lower = np.ascontiguousarray(S[n:])
        self._radius = None
        self._expm = {}
        self.filter_log = None

    @property
    def is_real(self) -> bool:
        return np.isrealobj(self.S)

    def spectral_radius(self) -> float:
        """Estimate of max |lambda| of S (power iteration; for choosing the integrator)."""
        if self._radius is None:
            self._radius = spectral_radius(lambda v: self.rhs(0.0, v), 2 * self.n)
        return self._radius

    def jac(self, t, z):
        return self.S

    def rhs(self, t, z):
        if not self._structured:
            return self.S @ z
        n = self.n
        return np.concatenate([z[n:], self._lower @ z], axis=0)

    def propagator(self, dt: float) -> np.ndarray:
        """``expm(S dt)`` (cached per dt: the modes of one operating point share it when sampled alike)."""
        E = self._expm.get(dt)
        if E is None:
            E = scipy.linalg.expm(self.S * dt)
            self._expm = {dt: E}
        return E

    def filtered_propagator(self, spectral_filter, dt: float) -> np.ndarray:
        """``expm(S_s dt)`` of the scaled ``S_s = D S D^-1`` of *spectral_filter* (cached per dt)."""
        key = ("filtered", dt, id(spectral_filter))
        E = self._expm.get(key)
        if E is None:
            if spectral_filter.n != self.n:
                raise TransientError(f"spectral filter for {spectral_filter.n} DOFs, model has {self.n}")
            d = np.ones(2 * self.n)
            d[self.n:] = 1.0 / spectral_filter.w_ref
            E = scipy.linalg.expm(((d[:, None] * self.S) / d[None, :]) * dt)
            self._expm = {key: E}
        return E

    def propagate(self, z0: np.ndarray, t: np.ndarray, limits: Limits = Limits(), observe=None,
                  spectral_filter=None) -> np.ndarray:
        """Exact stepping ``z_{k+1} = expm(S dt) z_k`` on the uniform grid *t*: the states (nt, nz), or
        ``observe @ z_k`` (nt, no) when *observe* (no, nz) is given (no state history kept).

        With *spectral_filter* (:class:`~transient.filtering.SpectralFilter`) the stepping is done in
        its scaled coordinates and every step is projected onto its invariant subspace; what the
        projections removed is left in :attr:`filter_log`."""
        start = time.perf_counter()
        flt = spectral_filter
        dt = float(t[1] - t[0])
        if flt is None:
            E = self.propagator(dt)
            z = z0.astype(np.result_type(E, z0))
            view = lambda zz: zz  # noqa: E731
        else:
            if not self.is_real:
                raise TransientError("the spectral filter needs the real form of Eq. 24")
            E = self.filtered_propagator(flt, dt)
            z, removed = flt.project_scaled(flt.scale(z0))
            worst = removed
            view = flt.unscale
        first = view(z) if observe is None else observe @ view(z)
        out = np.empty((t.size,) + first.shape, dtype=np.result_type(first, E))
        out[0] = first
        for k in range(1, t.size):
            z = E @ z
            if flt is not None:
                z, removed = flt.project_scaled(z)
                worst = max(worst, removed)
            out[k] = view(z) if observe is None else observe @ view(z)
            if k % 256 == 0 and time.perf_counter() - start > limits.wall_time:
                raise IntegrationLimitError(f"expm stepping: wall-clock limit of {limits.wall_time:g} s reached at "
                                            f"t = {t[k]:.6g} of {t[-1]:.6g} s")
        if not np.all(np.isfinite(out)):
            raise IntegrationLimitError("expm stepping: the solution became non-finite (overflow): shorten the span")
        self.filter_log = None if flt is None else FilterLog(t.size, float(worst))
        return out


def _run(model: LinearModel, z0, t, method, rtol, limits, what, spectral_filter=None):
    if spectral_filter is not None:
        if method not in ("auto", "expm"):
            raise TransientError(f"with a spectral filter the method is 'expm' (exact stepping), not '{method}'")
        method = "expm"
    if method == "expm":
        start = time.perf_counter()
        Z = model.propagate(z0, t, limits, spectral_filter=spectral_filter)
        return Z, t.size - 1, time.perf_counter() - start, method
    if method == "auto":
        # stiff (explicit steps bounded by the highest mode, not by the motion): the exact propagator
        method = choose_method(method, model.spectral_radius(), float(t[-1]))
        if method != "DOP853":
            return _run(model, z0, t, "expm", rtol, limits, what)
    Z, nfev, seconds = integrate(model.rhs, z0, t, method=method, rtol=rtol, limits=limits, jac=model.jac, what=what)
    return Z, nfev, seconds, method


def _real(name: str, a: np.ndarray) -> tuple[np.ndarray, float]:
    if np.isrealobj(a):
        return a, 0.0
    scale = float(np.max(np.abs(a.real))) if a.size else 0.0
    res = float(np.max(np.abs(a.imag))) / scale if scale > 0 else 0.0
    return np.ascontiguousarray(a.real), res


def _initial(model: LinearModel, z0) -> np.ndarray:
    z0 = check_state("initial state", z0, 2 * model.n)
    if not model.is_real:
        return z0.astype(complex)
    if np.iscomplexobj(z0):
        if np.any(z0.imag):
            raise TransientError("a complex initial state for a real system: give its real part (the physical state)")
        z0 = z0.real
    return z0.astype(float)


def simulate_system(system: SecondOrderSystem, z0, t_end: float, *, dt: float | None = None,
                    n_samples: int | None = None, observe=None, labels=None, method: str = "auto",
                    rtol: float = 1e-10, limits: Limits = Limits(), keep_state: bool = False,
                    model: LinearModel | None = None, spectral_filter=None, pade_order: int = 2) -> Response:
    """Integrate ``M x'' + C x' + K x = 0`` from ``z0 = [x0, v0]`` over ``[0, t_end]``.

    Parameters
    ----------
    system : SecondOrderSystem
    z0 : array (2n,)
        Initial displacements and velocities (real for a real system).
    t_end : float
        Span (s), > 0.
    dt, n_samples : sample spacing (s) or number of samples (one of them).
    observe : array (nd, n), optional
        Physical quantities ``observe @ x`` to record (default: every DOF).
    labels : names of the observed quantities.
    method : ``solve_ivp`` method (``"DOP853"``, ``"RK45"``, ``"Radau"``, ...), ``"expm"`` (exact
        propagator on the sample grid), ``"pade"`` (implicit [m/m] Pade stepping on the sample grid
        with sparse LUs of ``M + c C + c^2 K``, :class:`~transient.rational.PadeStepper`: never forms the
        dense state matrix) or ``"auto"``: ``"pade"`` when M, C or K is sparse, else DOP853, or
        ``"expm"`` when the explicit stability limit would need more than 20 000 steps
        (:func:`~transient.integrate.choose_method`).
    rtol : relative tolerance (``solve_ivp`` methods).
    limits : :class:`~transient.integrate.Limits`.
    keep_state : also return the state history.
    model : a prepared :class:`LinearModel` of *system* (reuse across runs).
    spectral_filter : :class:`~transient.filtering.SpectralFilter`, optional
        Exact stepping restricted to its invariant subspace (see :mod:`transient.filtering`);
        ``Response.extra["filter"]`` holds the :class:`~transient.filtering.FilterLog`.
    pade_order : m of the [m/m] approximant for ``"pade"``; ``Response.extra["pade"]`` holds its
        :class:`~transient.rational.PadeLog`.
    """
    if method == "pade" or (method == "auto" and model is None and spectral_filter is None
                            and any(sps.issparse(a) for a in (system.M, system.C, system.K))):
        return _simulate_pade(system, z0, t_end, dt, n_samples, observe, labels, pade_order, limits, keep_state,
                              spectral_filter)
    model = model or LinearModel(system)
    t = sample_times(t_end, dt, n_samples)
    z0 = _initial(model, z0)
    Z, nfev, seconds, method = _run(model, z0, t, method, rtol, limits, "Eq. 24 integration", spectral_filter)
    obs, labels = _observed(system, Z[:, : model.n], observe, labels)
    disp, res = _real("displacement", obs)
    extra = {} if spectral_filter is None else {"filter": model.filter_log}
    return Response(t, disp, labels, frame="system", method=method, nfev=nfev, wall_time=seconds,
                    imag_residual=res, state=Z if keep_state else None, extra=extra)


def _observed(system, X, observe, labels):
    if observe is None:
        return X, tuple(labels or system.labels)
    observe = np.asarray(observe)
    return X @ observe.T, tuple(labels or (f"output {i}" for i in range(observe.shape[0])))


def _simulate_pade(system, z0, t_end, dt, n_samples, observe, labels, order, limits, keep_state, spectral_filter):
    if spectral_filter is not None:
        raise TransientError("the spectral filter needs the dense state matrix: use method='expm', not 'pade'")
    t = sample_times(t_end, dt, n_samples)
    n = system.n
    z0 = check_state("initial state", z0, 2 * n)
    if not np.any(z0):
        raise TransientError("the initial state is zero; the linear response would stay zero")
    stepper = PadeStepper(system, float(t[1] - t[0]), order=order)
    start = time.perf_counter()
    if observe is not None:
        observe = observe.toarray() if sps.issparse(observe) else np.asarray(observe)
        labels = tuple(labels or (f"output {i}" for i in range(observe.shape[0])))
    obs, Z = stepper.propagate(z0, t, observe=observe, keep_state=keep_state,
                               wall_time=max(limits.wall_time - stepper.setup_seconds, 1e-9))
    seconds = time.perf_counter() - start + stepper.setup_seconds
    labels = tuple(labels or system.labels)
    disp, res = _real("displacement", obs)
    return Response(t, disp, labels, frame="system", method=f"pade{order}", nfev=t.size - 1, wall_time=seconds,
                    imag_residual=res, state=Z, extra={"pade": stepper.log(t.size - 1)})


def brake_observation(brake) -> tuple[np.ndarray, tuple[str, ...]]:
    """Rows of ``T Q`` giving the r, theta, z displacement of each active contact node from xi_system."""
    st = brake.stationary
    mask = brake.contact_mask
    iu, iv, iw = (a[mask] for a in st.contact_dofs())
    TQ = brake.T @ brake.Q
    P = TQ[np.concatenate([iu, iv, iw])]
    pads = [st.contacts.pad[i] for i in np.flatnonzero(mask)]
    nodes = st.contacts.nodes[mask]
    labels = tuple(f"{p}:{nd}:{d}" for d in ("r", "theta", "z") for p, nd in zip(pads, nodes))
    if brake.real:
        P, res = _real("observation", P)
        if res > 1e-12:
            raise TransientError(f"the real-form observation operator is not real (relative imaginary part {res:.2g})")
    return P, labels


def _disc_points(disc, points):
    points = np.atleast_2d(np.asarray(points, dtype=float))
    if points.ndim != 2 or points.shape[1] != 2 or not np.all(np.isfinite(points)):
        raise TransientError(f"disc_points: expected (n, 2) finite (r, theta) but found shape {points.shape}")
    psi, _ = disc.surface_displacements(points[:, 0], points[:, 1], np.ones(len(points)))
    return points, np.asarray(psi, dtype=complex)


def simulate(brake, point, z0, t_end: float, *, dt: float | None = None, n_samples: int | None = None,
             disc=None, disc_points=None, method: str = "auto", rtol: float = 1e-10,
             limits: Limits = Limits(), keep_state: bool = False, model: LinearModel | None = None,
             spectral_filter=None) -> Response:
    """Integrate Eq. 24 of a :class:`~squeal.core.coupling.CoupledBrake` at *point* from ``z0`` (system coordinates).

    Records the contact-node displacements (``x = T Q xi``) and, with *disc* (the disc modes the
    brake was coupled with) and *disc_points* ((r, theta) rows, ground-fixed), the disc
    deflection ``psi(r, theta) y`` there. Other parameters as :func:`simulate_system`.
    """
    system = brake.system.at(point)
    P, labels = brake_observation(brake)
    model = model or LinearModel(system)
    r = simulate_system(system, z0, t_end, dt=dt, n_samples=n_samples, observe=P, labels=labels,
                        method=method, rtol=rtol, limits=limits, keep_state=keep_state or disc_points is not None,
                        model=model, spectral_filter=spectral_filter)
    disc_series = pts = None
    res = r.imag_residual
    if disc_points is not None:
        if disc is None:
            disc = getattr(brake, "disc", None)
        if disc is None:
            raise TransientError("disc_points need the disc modes: pass disc=")
        pts, psi = _disc_points(disc, disc_points)
        y = r.state[:, : brake.n] @ brake.Q[brake.disc_slice].T
        disc_series, res2 = _real("disc deflection", y @ psi.T)
        res = max(res, res2)
    return Response(r.t, r.displacement, labels, disc_series, pts, "eq24", r.method, r.nfev, r.wall_time, res,
                    r.state if keep_state else None, dict(r.extra))


def mode_state(eigenvalue: complex, vector: np.ndarray, amplitude: float = 1e-6) -> np.ndarray:
    """The real part of the first-order eigenvector ``[phi, lambda phi]``, scaled to max |x| = *amplitude*.

    ``Re(c [phi, lambda phi])`` starts exactly the mode and its conjugate. The phase c makes the
    largest displacement entry real, so the real part is not accidentally small.
    """
    phi = check_state("eigenvector", np.asarray(vector, dtype=complex))
    lam = complex(eigenvalue)
    if not np.isfinite(lam):
        raise TransientError(f"eigenvalue must be finite but found {lam}")
    k = int(np.argmax(np.abs(phi)))
    if abs(phi[k]) == 0:
        raise TransientError("eigenvector is zero")
    phi = phi * (abs(phi[k]) / phi[k])
    z = np.concatenate([phi, lam * phi]).real
    return z * (float(amplitude) / float(np.max(np.abs(z[: phi.size]))))


def random_state(n: int, amplitude: float = 1e-6, seed: int | None = 0, velocity: float = 0.0) -> np.ndarray:
    """Random displacements (normal, max |x| = *amplitude*) and velocities (max |v| = *velocity*)."""
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(n)
    v = rng.standard_normal(n)
    return np.concatenate([amplitude * x / np.max(np.abs(x)), velocity * v / np.max(np.abs(v))])


def dof_state(labels, displacements: dict, velocities: dict | None = None) -> np.ndarray:
    """State with the given displacements / velocities on DOFs named by *labels*, zero elsewhere."""
    labels = tuple(labels)
    index = {s: i for i, s in enumerate(labels)}
    z = np.zeros(2 * len(labels))
    for off, values in ((0, displacements), (len(labels), velocities or {})):
        for name, v in values.items():
            if name not in index:
                raise TransientError(f"unknown DOF '{name}'{nearest(name, labels)}")
            z[off + index[name]] = float(v)
    return z


def benchmark_expm(system: SecondOrderSystem, t_end: float, *, n_samples: int = 2001, z0=None,
                   method: str = "DOP853", rtol: float = 1e-10, seed: int = 0, limits: Limits = Limits()) -> dict:
    """``solve_ivp`` against exact matrix-exponential stepping on the same grid (linear case).

    Returns a dict: ``n_state``, ``n_samples``, ``dt`` (s), ``method``, ``rtol``, ``nfev``,
    ``seconds_solve_ivp``, ``seconds_expm`` (``expm`` plus the steps), ``seconds_expm_setup``,
    ``speed_ratio`` (solve_ivp time / expm time), ``max_rel_error`` (max over samples of
    |z_ivp - z_expm| / max |z_expm|), ``final_rel_error``.
    """
    model = LinearModel(system)
    t = sample_times(t_end, n_samples=n_samples)
    z0 = _initial(model, random_state(model.n, 1e-6, seed) if z0 is None else z0)
    start = time.perf_counter()
    model.propagator(float(t[1] - t[0]))
    setup = time.perf_counter() - start
    Ze = model.propagate(z0, t, limits)
    t_expm = time.perf_counter() - start
    Zi, nfev, t_ivp = integrate(model.rhs, z0, t, method=method, rtol=rtol, limits=limits, what="benchmark")
    scale = float(np.max(np.linalg.norm(Ze, axis=1)))
    err = np.linalg.norm(Zi - Ze, axis=1) / scale
    return {
        "n_state": int(z0.size), "n_samples": int(t.size), "dt": float(t[1] - t[0]), "t_end": float(t[-1]),
        "method": method, "rtol": float(rtol), "nfev": int(nfev),
        "seconds_solve_ivp": float(t_ivp), "seconds_expm": float(t_expm), "seconds_expm_setup": float(setup),
        "speed_ratio": float(t_ivp / t_expm) if t_expm > 0 else float("inf"),
        "max_rel_error": float(err.max()), "final_rel_error": float(err[-1]),
    }

"""Bounded integration: one wrapper round ``scipy.integrate.solve_ivp`` for every model here.

Every integration has a finite ``max_step``, a bound on right-hand-side evaluations and a
wall-clock limit; hitting one raises :class:`~transient.errors.IntegrationLimitError` with the
time reached, so nothing can hang. The result of a simulation is a :class:`Response`: sampled
physical (real) quantities, never the internal state unless asked for.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from .errors import IntegrationLimitError, TransientError

__all__ = ["Response", "Limits", "integrate", "sample_times", "check_state", "spectral_radius", "choose_method"]

EXPLICIT = ("RK45", "RK23", "DOP853")
IMPLICIT = ("Radau", "BDF", "LSODA")


@dataclass(frozen=True)
class Limits:
    """Bounds on one integration.

    max_rhs : int
        Largest number of right-hand-side evaluations (a column of a vectorised call counts one).
    wall_time : float
        Wall-clock limit (s).
    max_step : float or None
        Largest step (s); ``None``: the sample spacing of the output grid.

    Exact ``expm`` stepping (:mod:`transient.linear`) takes one step per sample and is bounded
    by *wall_time* only.
    """

    max_rhs: int = 2_000_000
    wall_time: float = 120.0
    max_step: float | None = None

    def __post_init__(self):
        if not (isinstance(self.max_rhs, (int, np.integer)) and self.max_rhs > 0):
            raise TransientError(f"max_rhs must be a positive integer but found {self.max_rhs!r}")
        if not (math.isfinite(self.wall_time) and self.wall_time > 0):
            raise TransientError(f"wall_time must be a finite number > 0 (s) but found {self.wall_time!r}")
        if self.max_step is not None and not (math.isfinite(self.max_step) and self.max_step > 0):
            raise TransientError(f"max_step must be a finite number > 0 (s) but found {self.max_step!r}")


@dataclass(frozen=True)
class Response:
    """Sampled physical response of a simulation.

    Attributes
    ----------
    t : ndarray (nt,)
        Sample times (s), uniform, from 0.
    displacement : ndarray (nt, nd)
        Physical displacements (m, real): for a brake the r, theta, z displacements of the
        contact nodes in the order ``[u_1..u_j, v_1..v_j, w_1..w_j]``; for a plain system the
        observed DOFs.
    labels : tuple of str
        Name of each displacement column (``"pad:node:z"``).
    disc : ndarray (nt, np) or None
        Disc deflection (m) at ground-fixed points ``disc_points`` (r, theta) on z = +h/2.
    disc_points : ndarray (np, 2) or None
    frame : str
        ``"eq24"`` (the transformed, time-invariant system), ``"disc"`` (the untransformed
        disc-frame equations), ``"contact"`` (disc frame with penalty contact) or ``"system"``.
    method : str
        Integrator (``solve_ivp`` method or ``"expm"``).
    nfev : int
        Right-hand-side evaluations.
    wall_time : float
        Seconds spent integrating.
    imag_residual : float
        max |Im| / max |Re| of the physical quantities before the real part was taken (0 when
        the computation is real).
    state : ndarray (nt, nz) or None
        The integrated state, when asked for.
    extra : dict
        Model-specific series (e.g. ``"normal_force"`` of the contact model).
    """

    t: np.ndarray
    displacement: np.ndarray
    labels: tuple
    disc: np.ndarray | None = None
    disc_points: np.ndarray | None = None
    frame: str = "system"
    method: str = ""
    nfev: int = 0
    wall_time: float = 0.0
    imag_residual: float = 0.0
    state: np.ndarray | None = None
    extra: dict = field(default_factory=dict, compare=False)

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])

    def channels(self) -> np.ndarray:
        """All physical series side by side, (nt, nd + np): the input of the estimators."""
        if self.disc is None:
            return self.displacement
        return np.hstack([self.displacement, self.disc])

    def select(self, direction: str) -> np.ndarray:
        """Displacement columns whose label ends in ``:direction`` (e.g. ``"z"``)."""
        idx = [i for i, s in enumerate(self.labels) if s.endswith(":" + direction)]
        if not idx:
            raise TransientError(f"no displacement labelled ':{direction}'; labels are e.g. {list(self.labels[:3])}")
        return self.displacement[:, idx]

    def amplitude(self) -> np.ndarray:
        """max over channels of |displacement| at each sample (m)."""
        return np.max(np.abs(self.displacement), axis=1)


def check_state(name: str, z: np.ndarray, n: int | None = None) -> np.ndarray:
    z = np.asarray(z)
    if z.ndim != 1 or (n is not None and z.size != n):
        raise TransientError(f"{name}: expected a vector of {n} entries but found shape {z.shape}")
    if not np.all(np.isfinite(z)):
        raise TransientError(f"{name} has non-finite entries (NaN or inf)")
    return z


def sample_times(t_end: float, dt: float | None = None, n_samples: int | None = None) -> np.ndarray:
    """Uniform grid 0..t_end with spacing *dt* or *n_samples* points (refuses a bad span)."""
    try:
        t_end = float(t_end)
    except (TypeError, ValueError):
        raise TransientError(f"time span must be a number but found {t_end!r}") from None
    if not math.isfinite(t_end) or t_end <= 0:
        raise TransientError(f"time span must be finite and > 0 (s) but found {t_end}")
    if (dt is None) == (n_samples is None):
        raise TransientError("give exactly one of dt and n_samples")
    if n_samples is None:
        if not (math.isfinite(dt) and dt > 0):
            raise TransientError(f"sample spacing dt must be finite and > 0 but found {dt}")
        n_samples = int(math.floor(t_end / dt + 1e-9)) + 1
        if n_samples > 5_000_000:
            raise TransientError(f"{n_samples} samples (t_end / dt) is too many: raise dt or shorten the span")
        return dt * np.arange(n_samples)
    if n_samples < 2:
        raise TransientError(f"n_samples must be >= 2 but found {n_samples}")
    return np.linspace(0.0, t_end, int(n_samples))


def spectral_radius(apply, n: int, iterations: int = 40, seed: int = 0) -> float:
    """Estimate of the largest |eigenvalue| of the linear map *apply* on R^n: ``||A^k v|| ^ (1/k)``
    by power iteration (no eigen solve; a conjugate pair on top makes single ratios oscillate,
    their geometric mean converges)."""
    v = np.random.default_rng(seed).standard_normal(n)
    v /= np.linalg.norm(v)
    logs = []
    for _ in range(iterations):
        w = np.asarray(apply(v)).reshape(-1)
        nw = float(np.linalg.norm(w))
        if nw == 0 or not math.isfinite(nw):
            break
        logs.append(math.log(nw))
        v = w / nw
    return math.exp(sum(logs) / len(logs)) if logs else 0.0


def choose_method(method: str, radius: float, t_end: float, explicit_steps: int = 20_000) -> str:
    """``"auto"``: DOP853 unless its stability limit (|h lambda_max| ~ 3) needs more than
    *explicit_steps* steps over the span, then the implicit Radau (stiff, e.g. the high modes of
    a reduced model)."""
    if method != "auto":
        return method
    return "DOP853" if radius * t_end / 3.0 <= explicit_steps else "Radau"


def integrate(fun, z0: np.ndarray, t: np.ndarray, *, method: str = "DOP853", rtol: float = 1e-10,
              atol=None, limits: Limits = Limits(), jac=None, what: str = "integration"):
    """``solve_ivp(fun, (0, t[-1]), z0, t_eval=t)`` under *limits*; returns ``(Z (nt, nz), nfev, seconds)``.

    *fun* must accept a state of shape (nz,) or (nz, k) (vectorised). *atol* defaults to
    ``rtol * 1e-3 * max|z0|`` so that the relative tolerance governs a growing solution.
    """
    z0 = check_state(f"{what}: initial state", z0)
    if not np.any(z0):
        raise TransientError(f"{what}: the initial state is zero; the linear response would stay zero")
    if method not in EXPLICIT + IMPLICIT:
        raise TransientError(f"method '{method}' is not one of {EXPLICIT + IMPLICIT} (or 'auto', 'expm' where offered)")
    if not (0 < rtol < 1):
        raise TransientError(f"rtol must lie in (0, 1) but found {rtol}")
    t = np.asarray(t, dtype=float)
    t_end = float(t[-1])
    if not (math.isfinite(t_end) and t_end > 0):
        raise TransientError(f"{what}: time span must be finite and > 0 but found {t_end}")
    if atol is None:
        atol = rtol * 1e-3 * float(np.max(np.abs(z0)))
    max_step = limits.max_step if limits.max_step is not None else (float(t[1] - t[0]) if t.size > 1 else t_end)
    count = [0]
    start = time.perf_counter()

    def wrapped(tt, z):
        count[0] += 1 if z.ndim == 1 else z.shape[1]
        if count[0] > limits.max_rhs:
            raise IntegrationLimitError(
                f"{what}: more than max_rhs = {limits.max_rhs} right-hand-side evaluations at t = {tt:.6g} of "
                f"{t_end:.6g} s; raise max_rhs or shorten the span"
            )
        if time.perf_counter() - start > limits.wall_time:
            raise IntegrationLimitError(
                f"{what}: wall-clock limit of {limits.wall_time:g} s reached at t = {tt:.6g} of {t_end:.6g} s "
                f"({count[0]} evaluations); raise wall_time or shorten the span"
            )
        return fun(tt, z)

    kwargs = dict(method=method, t_eval=t, rtol=rtol, atol=atol, max_step=max_step, vectorized=True)
    if method in IMPLICIT and jac is not None:
        kwargs["jac"] = jac
    sol = solve_ivp(wrapped, (0.0, t_end), z0, **kwargs)
    seconds = time.perf_counter() - start
    if sol.status != 0:
        raise IntegrationLimitError(f"{what}: solve_ivp ({method}) failed at t = {sol.t[-1] if sol.t.size else 0:.6g} s: {sol.message}")
    Z = sol.y.T
    if not np.all(np.isfinite(Z)):
        raise IntegrationLimitError(f"{what}: the solution became non-finite (overflow): shorten the span")
    return Z, count[0], seconds

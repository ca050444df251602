"""Implicit stepping of a large sparse ``M x'' + C x' + K x = 0``: the diagonal Pade approximant of exp.

The explicit integrators of :mod:`transient.integrate` are paced by the highest mode of the model
(a finite-element brake: ~1e6 rad/s), and the exact propagator ``expm(S dt)`` of
:mod:`transient.linear` needs the dense ``2n x 2n`` state matrix (``S = -B^-1 A`` is dense even for
sparse M, C, K). Here the step is ``z_{k+1} = R_m(h S) z_k`` with ``R_m(x) = N_m(x) / N_m(-x)``
the [m/m] Pade approximant of ``e^x``, ``N_m(x) = sum_k (2m-k)! m! / ((2m)! k! (m-k)!) x^k``,
applied through its partial fractions

    R_m(x) = (-1)^m + sum_j r_j / (x - p_j),     N_m(-p_j) = 0,

so one step is one sparse solve per pole and never forms S: with ``c = h / p``,
``(I - c S) [u; w] = [x; v]`` is ``(M + c C + c^2 K) w = M v - c K x``, ``u = x + c w``; the
matrices ``M + c C + c^2 K`` are factorised once per run (SuperLU, symmetric mode). For a real
system the poles come in conjugate pairs and a real state needs one complex solve per pair
(``2 Re``); m = 2 (the default: 4th order) costs one complex solve per step.

Properties that make it suited to verifying growth rates:

* the recurrence has the eigenvectors of the equations and the eigenvalues
  ``mu = log(R_m(h lambda)) / h`` exactly (:meth:`PadeStepper.discrete_eigenvalue`): the only
  discretisation error is this known map, ``mu - lambda ~ -(-1)^m C_m h^(2m) lambda^(2m+1)``,
  ``C_m = (m!)^2 / ((2m)! (2m+1)!)`` (1/720 for m = 2);
* ``|R_m(i y)| = 1`` for every real y (A-stable, no numerical damping or growth on the imaginary
  axis): the error of sigma is *relative to sigma*, about ``(2m+1) C_m (h omega)^(2m)`` (1.6e-4
  at 16 steps per period, m = 2), so a mode with a tiny growth rate is not swamped by an absolute
  error of the integrator;
* modes far above 1/h are neither amplified nor damped artificially fast (``|R_m| -> 1``): a
  stiff model needs no step below the sample spacing.

What is left is rounding: the LU is computed once, its backward error perturbs the recurrence
by a fixed ~ eps * ||P(c)|| per step; :attr:`PadeStepper.step_residual` is the measured relative
residual of the first step's solves.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sps

from squeal.core.eigencount import superlu
from squeal.core.system import SecondOrderSystem

from .errors import IntegrationLimitError, TransientError

__all__ = ["PadeStepper", "PadeLog", "pade_poles", "pade_discrete_eigenvalue", "pade_inverse",
           "PADE_ORDERS"]

#: Orders m of the [m/m] approximant offered (the partial fractions stay well conditioned).
PADE_ORDERS = (1, 2, 3, 4)


def _numerator(m: int) -> np.polynomial.Polynomial:
    f = math.factorial
    return np.polynomial.Polynomial([f(2 * m - k) * f(m) / (f(2 * m) * f(k) * f(m - k)) for k in range(m + 1)])


def pade_poles(m: int) -> tuple[np.ndarray, np.ndarray]:
    """(poles p_j, residues r_j) of the [m/m] Pade approximant of exp: ``R_m(x) = (-1)^m + sum r_j / (x - p_j)``."""
    if m not in PADE_ORDERS:
        raise TransientError(f"Pade order must be one of {PADE_ORDERS} but found {m!r}")
    num = _numerator(m)
    den = np.polynomial.Polynomial(num.coef * (-1.0) ** np.arange(m + 1))
    p = den.roots().astype(complex)
    return p, num(p) / den.deriv()(p)


def pade_discrete_eigenvalue(lam, dt: float, order: int = 2) -> complex:
    """``log(R_m(dt lambda)) / dt`` (principal branch): the eigenvalue the [m/m] recurrence with step
    *dt* has where the equations have the eigenvalue *lam* (1/s, rad/s)."""
    pade_poles(order)  # checks the order
    num = _numerator(order)
    x = float(dt) * complex(lam)
    w = complex(num(x) / num(-x))
    return complex(math.log(abs(w)), math.atan2(w.imag, w.real)) / float(dt) if abs(w) > 0 else complex(-math.inf)


def pade_inverse(mu, dt: float, order: int = 2) -> complex:
    """The eigenvalue lambda of the equations whose recurrence eigenvalue is *mu*:
    ``R_m(dt lambda) = e^(dt mu)``, the root of ``N_m(x) - e^(dt mu) N_m(-x)`` nearest ``dt mu``, / dt.

    The exact inverse of :func:`pade_discrete_eigenvalue` (near the imaginary axis, ``|dt omega| < pi``):
    ``Re(mu - pade_inverse(mu))`` is the integrator's error of a growth rate read from a record of
    the recurrence with the pole *mu*."""
    pade_poles(order)
    num = _numerator(order)
    x0 = float(dt) * complex(mu)
    w = np.exp(x0)
    signs = (-1.0) ** np.arange(order + 1)
    roots = np.polynomial.Polynomial(num.coef - w * num.coef * signs).roots()
    return complex(roots[np.argmin(np.abs(roots - x0))]) / float(dt)


@dataclass(frozen=True)
class PadeLog:
    """One run of :class:`PadeStepper`: order, step (s), steps, setup seconds, measured solve residual."""

    order: int
    dt: float
    steps: int
    setup_seconds: float
    step_residual: float


def _csc(a):
    return sps.csc_matrix(a) if sps.issparse(a) else sps.csc_matrix(np.asarray(a))


class PadeStepper:
    """``z_{k+1} = R_m(dt S) z_k`` for a (sparse) :class:`SecondOrderSystem`, see the module docstring.

    Parameters
    ----------
    system : SecondOrderSystem
        Dense or sparse, real or complex.
    dt : float
        Step (s), > 0.
    order : int
        m of the [m/m] approximant (:data:`PADE_ORDERS`), 2 by default (4th order).
    factor : callable
        ``factor(A) -> object with .solve(b)`` for the sparse (CSC) ``M + c C + c^2 K``;
        default SuperLU in its symmetric mode (:func:`squeal.core.eigencount.superlu`).
    """

    def __init__(self, system: SecondOrderSystem, dt: float, *, order: int = 2, factor=superlu):
        start = time.perf_counter()
        dt = float(dt)
        if not (math.isfinite(dt) and dt > 0):
            raise TransientError(f"step dt must be finite and > 0 (s) but found {dt}")
        poles, residues = pade_poles(order)
        self.system, self.dt, self.order, self.n = system, dt, order, system.n
        self.M, self.C, self.K = (_csc(a) for a in (system.M, system.C, system.K))
        self.is_real = not any(np.iscomplexobj(a.data) for a in (self.M, self.C, self.K))
        # a real system: one pole of each conjugate pair (weight 2, real part taken), the real pole once
        keep = poles.imag >= -1e-12 if self.is_real else np.ones(poles.size, dtype=bool)
        self._poles, self._residues = poles, residues
        self._terms = []
        for p, r in zip(poles[keep], residues[keep]):
            real_pole = abs(p.imag) <= 1e-12
            c = dt / (p.real if real_pole else p)
            A = self.M + c * self.C + (c * c) * self.K
            lu = factor(sps.csc_matrix(A.real if real_pole and self.is_real else A))
            weight = -r / p if not real_pole else complex(-r / p.real).real
            self._terms.append((c, lu, weight, 1.0 if (real_pole or not self.is_real) else 2.0, A))
        self.setup_seconds = time.perf_counter() - start
        self.step_residual = None

    def discrete_eigenvalue(self, lam) -> complex:
        """The recurrence's eigenvalue for the eigenvalue *lam* of the equations (:func:`pade_discrete_eigenvalue`)."""
        return pade_discrete_eigenvalue(lam, self.dt, self.order)

    def step(self, x: np.ndarray, v: np.ndarray, measure: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """One step from displacements *x* and velocities *v* (a complex state of a real system: its
        real and imaginary parts stepped separately)."""
        if self.is_real and (np.iscomplexobj(x) or np.iscomplexobj(v)):
            xr, vr = self.step(np.real(x), np.real(v), measure)
            xi, vi = self.step(np.imag(x), np.imag(v))
            return xr + 1j * xi, vr + 1j * vi
        sign = (-1.0) ** self.order
        xn, vn = sign * x, sign * v
        Mv, Kx = self.M @ v, self.K @ x
        worst = 0.0
        for c, lu, weight, mult, A in self._terms:
            b = Mv - c * Kx
            w = lu.solve(b if np.isrealobj(A.data) else b.astype(complex))
            if measure:
                worst = max(worst, float(np.linalg.norm(A @ w - b, np.inf) /
                                         max(abs(A).dot(np.abs(w)).max(), np.abs(b).max(), 1e-300)))
            u = x + c * w
            if mult == 2.0:
                xn = xn + 2.0 * (weight * u).real
                vn = vn + 2.0 * (weight * w).real
            else:
                xn = xn + weight * u
                vn = vn + weight * w
        if measure:
            self.step_residual = worst
        return xn, vn

    def propagate(self, z0: np.ndarray, t: np.ndarray, *, observe=None, wall_time: float = math.inf,
                  keep_state: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """(observations (nt, no), states (nt, 2n) or None) on the uniform grid *t* (spacing dt).

        *observe* (no, n) maps displacements to the recorded quantities (default every DOF).
        """
        start = time.perf_counter()
        n = self.n
        t = np.asarray(t, dtype=float)
        if t.size > 1 and abs((t[1] - t[0]) - self.dt) > 1e-9 * self.dt:
            raise TransientError(f"the sample spacing {t[1] - t[0]:.6g} s differs from the stepper's dt {self.dt:.6g} s")
        z0 = np.asarray(z0)
        if z0.shape != (2 * n,):
            raise TransientError(f"initial state: expected {2 * n} entries but found shape {z0.shape}")
        dtype = complex if (np.iscomplexobj(z0) or not self.is_real) else float
        x, v = z0[:n].astype(dtype), z0[n:].astype(dtype)
        view = (lambda xx: xx) if observe is None else (lambda xx: observe @ xx)  # noqa: E731
        first = view(x)
        out = np.empty((t.size,) + np.shape(first), dtype=np.result_type(first, dtype))
        out[0] = first
        states = None
        if keep_state:
            states = np.empty((t.size, 2 * n), dtype=dtype)
            states[0] = np.concatenate([x, v])
        for k in range(1, t.size):
            x, v = self.step(x, v, measure=(k == 1))
            out[k] = view(x)
            if states is not None:
                states[k] = np.concatenate([x, v])
            if k % 64 == 0 and time.perf_counter() - start > wall_time:
                raise IntegrationLimitError(f"Pade stepping: wall-clock limit of {wall_time:g} s reached at "
                                            f"t = {t[k]:.6g} of {t[-1]:.6g} s")
        if not np.all(np.isfinite(out)):
            raise IntegrationLimitError("Pade stepping: the solution became non-finite (overflow): shorten the span")
        return out, states

    def log(self, steps: int) -> PadeLog:
        return PadeLog(self.order, self.dt, int(steps), float(self.setup_seconds), float(self.step_residual or 0.0))

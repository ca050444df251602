"""Nonlinear extension: contact that cannot pull, so that unstable motion saturates.

The disc-frame equations of :mod:`transient.discframe` with the rigid contact constraint
replaced by a stiff penalty spring per contact node and a preload, all in perturbation form
about the pressed, steadily sliding state::

    M x'' + C x' + K x = P_w^T p + P_v^T diag(mu~) p
    eta'' + D eta' + W eta = -R(t) S'_r^T p
    g = P_w x - S_r R(t)^T eta                       relative normal displacement, pad minus disc
    N_i = max(0, N0_i - s_i (k_c g_i + c_c g_i'))     compression of node i (>= 0: cannot pull)
    p_i = s_i (N_i - N0_i)                           change of the z-force on the pad

N0_i is the static compression (e.g. the line pressure over the contact nodes:
:func:`preload_from_pressure`); friction follows the normal force (``mu~ p``), so a node that
lifts off carries neither. In compression the law is linear, ``p = -(k_c g + c_c g')``: as
k_c grows the linear model tends to the rigid constraint of Eq. 24. ``max`` is smoothed as
``(a + sqrt(a^2 + (eps N0)^2)) / 2`` (shifted so that g = 0 stays the equilibrium), which
keeps the right-hand side smooth for the adaptive integrator; ``linear=True`` drops it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from squeal.stationary.contact import pad_preload

from .discframe import DiscFrame
from .errors import TransientError
from .estimate import estimate_mode
from .integrate import Limits, Response, check_state, integrate, sample_times

__all__ = ["ContactModel", "LimitCycle", "limit_cycle", "preload_from_pressure"]


def preload_from_pressure(stationary, line_pressure: float, piston_area: float, contact_mask=None) -> np.ndarray:
    """Static compression per active contact node (N): ``p A`` shared equally by each pad's nodes
    (:func:`squeal.stationary.contact.pad_preload`; bad input raises :class:`TransientError`)."""
    return pad_preload(stationary, line_pressure, piston_area, contact_mask, error=TransientError)


class ContactModel(DiscFrame):
    """Disc-frame brake with unilateral penalty contact; state ``z = [x, eta, x', eta']`` (real).

    Parameters (besides those of :class:`~transient.discframe.DiscFrame`)
    ----------
    preload : float or array (j,)
        Static compression N0 of each active contact node (N), > 0.
    stiffness : float, optional
        Penalty stiffness k_c per node (N/m); default ``10 max K[w, w]`` (stiff against the pads).
    contact_damping_ratio : float
        c_c as a share of the critical damping ``2 sqrt(k_c m_w)`` of a node (m_w: the largest
        mass diagonal of the w DOFs); default 5 %: the impacts of re-contact then ring down
        instead of forcing tiny steps.
    smoothing : float
        eps of the smoothed max, relative to N0.
    linear : bool
        Keep the linear law even in tension (the reference that grows without bound).
    """

    frame = "contact"

    def __init__(self, stationary, disc, point, *, preload, damping=None, contact_mask=None, mu_profile=None,
                 stiffness: float | None = None, contact_damping_ratio: float = 0.05, smoothing: float = 1e-2,
                 linear: bool = False):
        super().__init__(stationary, disc, point, damping=damping, contact_mask=contact_mask, mu_profile=mu_profile)
        N0 = np.broadcast_to(np.asarray(preload, dtype=float), (self.j,)).copy()
        if not (np.all(np.isfinite(N0)) and np.all(N0 > 0)):
            raise TransientError("preload must be finite and > 0 at every contact node (the contact starts closed)")
        self.N0 = N0
        K = np.asarray(self.K.todense()) if not isinstance(self.K, np.ndarray) else self.K
        kc = 10.0 * float(np.max(np.diag(K)[self.iw])) if stiffness is None else float(stiffness)
        if not (np.isfinite(kc) and kc > 0):
            raise TransientError(f"contact stiffness must be finite and > 0 but found {kc}")
        zeta = float(contact_damping_ratio)
        if not (np.isfinite(zeta) and zeta >= 0):
            raise TransientError(f"contact damping ratio must be finite and >= 0 but found {zeta}")
        M = np.asarray(self.M.todense()) if not isinstance(self.M, np.ndarray) else self.M
        cc = 2.0 * zeta * np.sqrt(kc * float(np.max(np.diag(M)[self.iw])))
        if not (np.isfinite(smoothing) and 0 < smoothing < 1):
            raise TransientError(f"smoothing must lie in (0, 1) but found {smoothing}")
        self.kc, self.cc, self.linear = kc, cc, bool(linear)
        self.eps = smoothing * N0
        self.N_eq = self._smax(N0)
        n = self.n
        Minv = np.linalg.inv(M)
        C = self.C if isinstance(self.C, np.ndarray) else self.C.toarray()
        self._A = -Minv @ np.hstack([C, K])  # x'' = A [x'; x] + G p
        self._G = Minv[:, self.iw] + Minv[:, self.iv] * self.mu_tilde[None, :]
        self.nz = 2 * (n + self.N)

    def _smax(self, a):
        e = self.eps[:, None] if a.ndim == 2 else self.eps
        return 0.5 * (a + np.sqrt(a * a + e * e))

    def normal(self, t, z):
        """(compression N (j,...), force change p (j,...), gap g) of the state(s) z at time t."""
        n, N = self.n, self.N
        x, eta = z[:n], z[n:n + N]
        dx, deta = z[n + N:2 * n + N], z[2 * n + N:]
        R0, R1, _ = self.rotations(t)
        g = x[self.iw] - self.Sr @ (R0 @ eta)
        dg = dx[self.iw] - self.Sr @ (R0 @ deta + R1 @ eta)
        s = self.side[:, None] if z.ndim == 2 else self.side
        N0 = self.N0[:, None] if z.ndim == 2 else self.N0
        demand = N0 - s * (self.kc * g + self.cc * dg)
        if self.linear:
            return demand, s * (demand - N0), g
        Neq = self.N_eq[:, None] if z.ndim == 2 else self.N_eq
        comp = self._smax(demand)
        return comp, s * (comp - Neq), g

    def rhs(self, t, z):
        n, N = self.n, self.N
        eta = z[n:n + N]
        dx, deta = z[n + N:2 * n + N], z[2 * n + N:]
        _, p, _ = self.normal(t, z)
        R0 = self.rotations(t)[0]
        ddx = self._A @ np.concatenate([dx, z[:n]], axis=0) + self._G @ p
        ddeta = -(self.Dd @ deta + self.Wd @ eta) - R0.T @ (self.Spr.T @ p)
        return np.concatenate([dx, deta, ddx, ddeta], axis=0)

    def state_from_ground(self, xi_c, dxi_c, p=None, dp=None) -> np.ndarray:
        """State at t = 0 of a physical state in Eq. 24's complex coordinates [u, v, y, o]:
        q = y, q' = y' + i l Omega y, and the pads on the disc (w_p = S y, w_p' = S y') pressed
        in by ``-p / k_c`` (and ``-p' / k_c``) when the contact-force change p is given, so that
        the penalty springs start carrying the force of the rigid contact."""
        xi_c = np.asarray(xi_c, dtype=complex)
        dxi_c = np.asarray(dxi_c, dtype=complex)
        j, N = self.j, self.N
        sy, so = slice(2 * j, 2 * j + N), slice(2 * j + N, None)

        def stationary(v, force):
            x = np.zeros(self.n, dtype=complex)
            x[self.iu], x[self.iv], x[self.io], x[self.iw] = v[:j], v[j:2 * j], v[so], self.S @ v[sy]
            if force is not None:
                x[self.iw] -= np.asarray(force) / self.kc
            return x

        y, dy = xi_c[sy], dxi_c[sy]
        z = np.concatenate([stationary(xi_c, p), self.QdH @ y, stationary(dxi_c, dp),
                            self.QdH @ (dy + 1j * self.l * self.Omega * y)])
        scale = max(float(np.max(np.abs(z))), 1e-300)
        if float(np.max(np.abs(z.imag))) > 1e-9 * scale:
            raise TransientError("the initial state is not physical (real): its disc part is not conjugate-symmetric")
        return z.real.copy()

    def state_from_brake(self, brake, z_sys: np.ndarray) -> np.ndarray:
        """:meth:`state_from_ground` of a state of ``brake.system`` at this model's point, with the
        contact force ``p = P_w (M x'' + C x' + K x)`` of Eq. 24's motion from that state."""
        z_sys = check_state("initial state", z_sys, 2 * brake.n)
        nb = brake.n
        sys = brake.system.at(self.point)
        Ms, Cs, Ks = (np.asarray(a) for a in (sys.M, sys.C, sys.K))
        xi, dxi = z_sys[:nb], z_sys[nb:]
        ddxi = -np.linalg.solve(Ms, Cs @ dxi + Ks @ xi)
        dddxi = -np.linalg.solve(Ms, Cs @ ddxi + Ks @ dxi)
        TQ = brake.T @ brake.Q
        X = [TQ @ v for v in (xi, dxi, ddxi, dddxi)]
        Mst = self.M
        p = (Mst @ X[2] + self.C @ X[1] + self.K @ X[0])[self.iw]
        dp = (Mst @ X[3] + self.C @ X[2] + self.K @ X[1])[self.iw]
        return self.state_from_ground(brake.Q @ xi, brake.Q @ dxi, p, dp)

    def labels(self) -> tuple[str, ...]:
        st = self.stationary
        pads = [st.contacts.pad[i] for i in np.flatnonzero(self.mask)]
        nodes = st.contacts.nodes[self.mask]
        return tuple(f"{p}:{nd}:{d}" for d in ("r", "theta", "z") for p, nd in zip(pads, nodes))

    def simulate(self, z0, t_end: float, *, dt: float | None = None, n_samples: int | None = None,
                 method: str = "DOP853", rtol: float = 1e-8, limits: Limits = Limits(),
                 keep_state: bool = False) -> Response:
        """Integrate from z0; displacements of the pad contact nodes, and in ``extra`` the
        compression ``"normal_force"`` (nt, j) (N) and the ``"gap"`` (nt, j) (m)."""
        t = sample_times(t_end, dt, n_samples)
        z0 = check_state("initial state", z0, self.nz)
        Z, nfev, seconds = integrate(self.rhs, np.asarray(z0, dtype=float), t, method=method, rtol=rtol,
                                     limits=limits, what="contact integration")
        comp = np.empty((t.size, self.j))
        gap = np.empty((t.size, self.j))
        for k in range(t.size):
            c, _, g = self.normal(t[k], Z[k])
            comp[k], gap[k] = c, g
        x = Z[:, : self.n]
        disp = np.hstack([x[:, self.iu], x[:, self.iv], x[:, self.iw]])
        return Response(t, disp, self.labels(), frame=self.frame, method=method, nfev=nfev, wall_time=seconds,
                        state=Z if keep_state else None,
                        extra={"normal_force": comp, "gap": gap, "preload": self.N0.copy(), "linear": self.linear})


@dataclass(frozen=True)
class LimitCycle:
    """Amplitude and frequency at the end of a contact simulation.

    amplitude : largest |displacement| (r, theta or z) of a pad contact node over the last window (m).
    normal_amplitude : the same of the z (normal) displacements only (m).
    previous_amplitude : the same over the window before it (m); ratio near 1: saturated.
    frequency : fundamental angular frequency (rad/s) from the upward zero crossings of the
        strongest channel in the last window; frequency_err: their standard deviation.
    growth_rate : sigma of the dominant pole of the last window (matrix pencil; ~0 on a cycle).
    separated : share of (sample, node) pairs of the last window without compression.
    """

    amplitude: float
    previous_amplitude: float
    normal_amplitude: float
    frequency: float
    frequency_err: float
    growth_rate: float
    separated: float

    @property
    def ratio(self) -> float:
        return self.amplitude / self.previous_amplitude if self.previous_amplitude > 0 else float("inf")

    @property
    def frequency_hz(self) -> float:
        return self.frequency / (2 * np.pi)


def limit_cycle(response: Response, window: float = 0.2) -> LimitCycle:
    """:class:`LimitCycle` of the last *window* share of a :class:`Response` of :class:`ContactModel`."""
    if not 0 < window <= 0.5:
        raise TransientError(f"window must lie in (0, 0.5] but found {window}")
    t = response.t
    w = response.displacement
    nt = t.size
    i1 = int((1 - window) * nt)
    i0 = int((1 - 2 * window) * nt)
    if nt - i1 < 32:
        raise TransientError("the record is too short for a limit-cycle window")
    last, prev = w[i1:], w[i0:i1]
    amp = float(np.max(np.abs(last)))
    amp_prev = float(np.max(np.abs(prev)))
    amp_z = float(np.max(np.abs(response.select("z")[i1:])))
    c = int(np.argmax(np.sqrt(np.mean(last**2, axis=0))))
    y = last[:, c] - last[:, c].mean()
    tt = t[i1:]
    up = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    if up.size < 3:
        raise TransientError("fewer than three periods in the limit-cycle window: simulate longer")
    tc = tt[up] - y[up] * (tt[up + 1] - tt[up]) / (y[up + 1] - y[up])
    periods = np.diff(tc)
    om = 2 * np.pi / periods.mean()
    om_err = float(om * periods.std() / periods.mean())
    sigma = estimate_mode(tt, last - last.mean(axis=0)).sigma
    sep = 0.0
    if "normal_force" in response.extra:
        N = response.extra["normal_force"][i1:]
        N0 = response.extra["preload"]
        sep = float(np.mean(N < 1e-2 * N0[None, :]))
    return LimitCycle(amp, amp_prev, amp_z, float(om), om_err, float(sigma), sep)

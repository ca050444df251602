"""The original, untransformed equations in the disc frame (docs/formulation.md, ladder rung 6).

Nothing of Eq. 19-24 is used here: the disc is described by its own modal coordinates q(t)
(disc frame, no ``q = diag(e^{i l Omega t}) y``), and the contact points move over it.

Equations (docs/formulation.md, section 'Disc equations in the disc frame'; d = sign Omega,
mu~_i = d s_i mu_i, P_* select stationary DOFs)::

    M x'' + C x' + K x = P_w^T p + P_v^T diag(mu~) p            stationary, with friction
    q'' + diag(2 xi omega) q' + diag(omega^2) q = -E(t) S'^H p   disc, E(t) = diag(e^{i l Omega t})
    P_w x = S E(t)^* q                                           contact: pad follows the disc

with S, S' = S + diag(mu~) U the normal and friction-weighted surface displacements of the disc
modes at the (ground-fixed) contact points. In the real cos/sin basis of every +-l pair
(``q = Q_d eta``, the state stays real) the moving contact is ``A(t) = S_r R(t)^T`` with the
rotation ``R(t)^T = Q_d^H E(t)^* Q_d``, and the force on the disc is ``-R(t) S'_r^T p``.

Elimination, like Eq. 24 but time-dependent: coordinates ``xi = [u_p, v_p, eta, x_o]`` and
``x = T(t) xi`` (w_p = A(t) eta), so ``x' = T xi' + T' xi`` and ``x'' = T xi'' + 2 T' xi' + T'' xi``;
p is the w-row of the stationary equations, and the row operator
``L(t) = [P_u; P_v - diag(mu~) P_w; R S'_r^T P_w; P_o]`` removes it::

    Mt(t) xi'' = -( L(t) [M (2 T' xi' + T'' xi) + C (T xi' + T' xi) + K T xi] + D eta' + W eta )

with ``Mt(t) = L(t) M T(t) + D_M``. Since ``T(t) = T0 Et^T`` and ``L(t) = Et L0`` with the
orthogonal ``Et = blockdiag(I, I, R(t), I)``, ``Mt(t) = Et Mt(0) Et^T`` exactly: one inverse of
``Mt(0)`` serves every time (``mass_solve="factored"``); ``mass_solve="direct"`` assembles and
factors ``Mt(t)`` at every evaluation instead (small models; an independent check).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse as sps

from squeal.core.coupling import disc_kinds, disc_pairing

from .errors import TransientError
from .integrate import Limits, Response, check_state, choose_method, integrate, sample_times, spectral_radius
from .errors import IntegrationLimitError
from .filtering import FilterLog
from squeal.stationary.damping import damping_matrix

__all__ = ["DiscFrame", "DiscFrameModel"]


#: Up to this many stationary DOFs the matrices are held dense (a dense product of a small
#: matrix is faster than a sparse one; reduced models are dense anyway).
DENSE_LIMIT = 2500


def _op(a, n: int):
    """Dense ndarray up to DENSE_LIMIT DOFs, else sparse CSR (dense input stays dense)."""
    if sps.issparse(a):
        return a.toarray() if n <= DENSE_LIMIT else a.tocsr()
    return np.asarray(a)


def _real(name: str, a: np.ndarray, tol: float = 1e-10) -> np.ndarray:
    a = np.asarray(a)
    if np.iscomplexobj(a):
        scale = max(float(np.max(np.abs(a))), 1e-300)
        if float(np.max(np.abs(a.imag))) > tol * scale:
            raise TransientError(f"{name} is not real in the cos/sin disc basis")
        a = a.real
    return np.ascontiguousarray(a)


class DiscFrame:
    """What the disc-frame models share: stationary matrices, disc modes at the contacts, rotations.

    Parameters
    ----------
    stationary : StationaryModel
    disc : DiscModes (:class:`squeal.disc.protocol.DiscModes`: ``omega``, ``damping_ratio``, ``kind``, ``k``, ``l``,
        ``surface_displacements``)
    point : OperatingPoint
        mu, Omega, spring values.
    damping : array (n, n), sparse or None
        Stationary damping matrix C (None: zero).
    contact_mask, mu_profile : as :func:`squeal.core.coupling.couple`.
    """

    def __init__(self, stationary, disc, point, *, damping=None, contact_mask=None, mu_profile=None):
        self.stationary = stationary
        self.disc = disc
        self.point = point
        n = stationary.n
        nc = len(stationary.contacts)
        mask = np.ones(nc, dtype=bool) if contact_mask is None else np.asarray(contact_mask, dtype=bool)
        if mask.shape != (nc,) or not mask.any():
            raise TransientError(f"contact_mask: expected ({nc},) booleans with at least one True")
        self.mask = mask
        iu, iv, iw = (a[mask] for a in stationary.contact_dofs())
        self.iu, self.iv, self.iw = iu, iv, iw
        j = int(mask.sum())
        self.j = j
        contact = np.zeros(n, dtype=bool)
        contact[np.concatenate([iu, iv, iw])] = True
        self.io = np.flatnonzero(~contact)
        profile = np.ones(j) if mu_profile is None else np.asarray(mu_profile, dtype=float)
        if profile.shape != (j,):
            raise TransientError(f"mu_profile: expected {j} values but found shape {profile.shape}")
        r, th = (a[mask] for a in stationary.contact_coordinates())
        self.side = stationary.contacts.side[mask].astype(float)
        self.r, self.theta = r, th
        S, U = disc.surface_displacements(r, th, self.side)
        S = np.asarray(S, dtype=complex)
        U = np.asarray(U, dtype=complex)
        self.mu_tilde = point.direction * point.mu * self.side * profile
        Sp = S + self.mu_tilde[:, None] * U
        self.S, self.Sp = S, Sp
        self.l = np.asarray(disc.l, dtype=float)
        self.k = np.asarray(disc.k)
        N = self.l.size
        self.N = N
        self.Qd = disc_pairing(self.k, np.asarray(disc.l), disc_kinds(disc))
        self.QdH = self.Qd.conj().T
        self.Sr = _real("S Q_d", S @ self.Qd)
        self.Spr = _real("S' Q_d", Sp @ self.Qd)
        omega = np.asarray(disc.omega, dtype=float)
        xi = np.asarray(disc.damping_ratio, dtype=float) * np.ones(N)
        self.disc_omega = omega
        self.Dd = _real("disc damping", self.QdH @ np.diag(2 * xi * omega) @ self.Qd)
        self.Wd = _real("disc stiffness", self.QdH @ np.diag(omega**2) @ self.Qd)
        self.Omega = float(point.omega)
        self.M = _op(stationary.mass, n)
        self.K = _op(stationary.stiffness_matrix({k: v for k, v in point.values if k in stationary.spring_names}), n)
        self.C = _op(sps.csr_matrix((n, n)) if damping is None else damping, n)
        if self.C.shape != (n, n):
            raise TransientError(f"damping: expected ({n}, {n}) but found {self.C.shape}")
        if np.iscomplexobj(self.C) or np.iscomplexobj(self.K):
            raise TransientError("the disc-frame models need real stationary matrices (no structural damping)")
        self.n = n
        self._rot_t = None

    # ---------------------------------------------------------------- rotations
    def rotations(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``R(t)^T = Q_d^H E(t)^* Q_d`` and its first two time derivatives (real N x N); R = (R^T)^T.

        Cached for the last (t, Omega) (a right-hand side asks several times)."""
        if self._rot_t != (t, self.Omega):
            g = -1j * self.l * self.Omega
            f = np.exp(g * t)
            self._rot = tuple((self.QdH @ ((f * g**p)[:, None] * self.Qd)).real for p in (0, 1, 2))
            self._rot_t = (t, self.Omega)
        return self._rot

    def rot(self, t: float, v: np.ndarray, sign: int, power: int = 0) -> np.ndarray:
        """R(t) v (sign +1, power 0) or d^power/dt^power R(t)^T v (sign -1)."""
        R = self.rotations(t)
        if sign > 0:
            if power:
                raise TransientError("only R(t) itself is needed, not its derivatives")
            return R[0].T @ v
        return R[power] @ v

    def phases(self, t: np.ndarray) -> np.ndarray:
        """``e^{-i l Omega t}`` for every sample, (nt, N): the ground-frame view of disc-frame q."""
        return np.exp(-1j * np.outer(t, self.l * self.Omega))

    def ground(self, t: np.ndarray, eta: np.ndarray, shapes: np.ndarray) -> np.ndarray:
        """Deflection ``shapes E(t)^* Q_d eta`` at each sample: eta (nt, N), shapes (np, N) complex."""
        q = eta @ self.Qd.T  # (nt, N)
        return np.real((q * self.phases(t)) @ shapes.T)


class DiscFrameModel(DiscFrame):
    """The eliminated disc-frame DAE of the module docstring, ``z = [xi, xi']`` real.

    ``mass_solve``: ``"factored"`` (one LU of Mt(0), exact identity) or ``"direct"``.
    """

    frame = "disc"

    def __init__(self, stationary, disc, point, *, damping=None, contact_mask=None, mu_profile=None,
                 mass_solve: str = "factored"):
        super().__init__(stationary, disc, point, damping=damping, contact_mask=contact_mask, mu_profile=mu_profile)
        if mass_solve not in ("factored", "direct"):
            raise TransientError(f"mass_solve must be 'factored' or 'direct' but found '{mass_solve}'")
        self.mass_solve = mass_solve
        j, N, no = self.j, self.N, self.io.size
        self.su, self.sv = slice(0, j), slice(j, 2 * j)
        self.se, self.so = slice(2 * j, 2 * j + N), slice(2 * j + N, 2 * j + N + no)
        self.nxi = 2 * j + N + no
        M0 = self.mass(0.0)
        self._M0inv = np.linalg.inv(M0)  # n x n; a product per evaluation (cheaper than an LU solve call)
        if not np.all(np.isfinite(self._M0inv)):
            raise TransientError("the eliminated mass matrix Mt(0) is singular")
        dense = all(isinstance(a, np.ndarray) for a in (self.M, self.C, self.K))
        self._MCK = np.hstack([self.M, self.C, self.K]) if dense else None
        self._G = self._Gd = None
        if dense and mass_solve == "factored":
            # L(t) = Et L0 and T(t) = T0 Et^T (module docstring): the time-independent products
            # Mt(0)^-1 L0 {M, C, K} T0 once, so that a right-hand side costs two nxi x nxi products
            I = np.eye(self.nxi)
            T0 = self.T(0.0, I)
            Mh, Ch, Kh = (self.L(0.0, np.asarray(A @ T0)) for A in (self.M, self.C, self.K))
            self._G = self._M0inv @ np.hstack([Mh[:, self.se], Ch, Kh])
            self._Gd = np.ascontiguousarray(self._M0inv[:, self.se])

    # ------------------------------------------------------------- structure
    def T(self, t: float, xi: np.ndarray, power: int = 0) -> np.ndarray:
        """``d^power/dt^power T(t)`` applied to xi (shape (nxi,) or (nxi, k)); gives x-space vectors."""
        shape = (self.n,) + xi.shape[1:]
        x = np.zeros(shape)
        if power == 0:
            x[self.iu] = xi[self.su]
            x[self.iv] = xi[self.sv]
            x[self.io] = xi[self.so]
        x[self.iw] = self.Sr @ self.rot(t, xi[self.se], -1, power)
        return x

    def L(self, t: float, f: np.ndarray) -> np.ndarray:
        """The row operator ``L(t)`` applied to x-space vectors f."""
        out = np.empty((self.nxi,) + f.shape[1:])
        fw = f[self.iw]
        mt = self.mu_tilde[:, None] if f.ndim == 2 else self.mu_tilde
        out[self.su] = f[self.iu]
        out[self.sv] = f[self.iv] - mt * fw
        out[self.se] = self.rot(t, self.Spr.T @ fw, +1)
        out[self.so] = f[self.io]
        return out

    def mass(self, t: float) -> np.ndarray:
        """``Mt(t) = L(t) M T(t) + D_M`` assembled column by column (dense)."""
        I = np.eye(self.nxi)
        MT = self.M @ self.T(t, I)
        out = self.L(t, np.asarray(MT))
        out[self.se, self.se] += np.eye(self.N)
        return out

    def matrices(self, t: float = 0.0):
        """(Mt, Ct, Kt) of ``Mt xi'' + Ct xi' + Kt xi = 0`` at time t (dense, for checks)."""
        I = np.eye(self.nxi)
        T0, T1, T2 = (self.T(t, I, p) for p in (0, 1, 2))
        Mt = self.mass(t)
        Ct = self.L(t, np.asarray(self.M @ (2 * T1)) + np.asarray(self.C @ T0))
        Kt = self.L(t, np.asarray(self.M @ T2) + np.asarray(self.C @ T1) + np.asarray(self.K @ T0))
        Ct[self.se, self.se] += self.Dd
        Kt[self.se, self.se] += self.Wd
        return Mt, Ct, Kt

    def solve_mass(self, t: float, b: np.ndarray) -> np.ndarray:
        if self.mass_solve == "direct":
            return np.linalg.solve(self.mass(t), b)
        b = b.copy()
        b[self.se] = self.rot(t, b[self.se], -1)  # Et^T b
        a = self._M0inv @ b
        a[self.se] = self.rot(t, a[self.se], +1)  # Et a
        return a

    def rhs(self, t, z):
        """``[xi', xi'']`` of the eliminated equations; *z* of shape (2 nxi,) or (2 nxi, k).

        With the factored mass solve and dense matrices: ``xi'' = -Et G [2 R1 eta' + R2 eta;
        Et^T xi' + T1 xi; Et^T xi] - Et Mt(0)^-1 Et^T D`` with the precomputed
        ``G = Mt(0)^-1 L0 [M T0 (disc columns), C T0, K T0]`` (the same equations as
        :meth:`rhs_assembled`, products reassociated; they agree to rounding, see the tests)."""
        if self._G is None:
            return self.rhs_assembled(t, z)
        nxi, se = self.nxi, self.se
        xi, dxi = z[:nxi], z[nxi:]
        R0, R1, R2 = self.rotations(t)
        eta, deta = xi[se], dxi[se]
        wc = np.array(dxi, dtype=float)
        wc[se] = R0 @ deta + R1 @ eta
        wk = np.array(xi, dtype=float)
        wk[se] = R0 @ eta
        a = self._G @ np.concatenate([2 * (R1 @ deta) + R2 @ eta, wc, wk], axis=0)
        a += self._Gd @ (R0 @ (self.Dd @ deta + self.Wd @ eta))
        a[se] = R0.T @ a[se]
        return np.concatenate([dxi, -a], axis=0)

    def rhs_assembled(self, t, z):
        """The right-hand side term by term: ``x = T(t) xi`` and its derivatives, the stationary
        forces ``M x'' + C x' + K x``, the row operator ``L(t)`` and the mass solve."""
        nxi, iw, se = self.nxi, self.iw, self.se
        xi, dxi = z[:nxi], z[nxi:]
        R0, R1, R2 = self.rotations(t)
        eta, deta = xi[se], dxi[se]
        x = self.T(t, xi)  # u, v, o and w_p = S_r R^T eta
        xd = self.T(t, dxi)
        xd[iw] += self.Sr @ (R1 @ eta)
        xa = np.zeros_like(x)
        xa[iw] = self.Sr @ (2 * (R1 @ deta) + R2 @ eta)
        if self._MCK is not None:
            f = self._MCK @ np.concatenate([xa, xd, x], axis=0)
        else:
            f = self.M @ xa + self.C @ xd + self.K @ x
        b = self.L(t, f)
        b[se] += self.Dd @ deta + self.Wd @ eta
        return np.concatenate([dxi, -self.solve_mass(t, b)], axis=0)

    def jac(self, t, z):
        """The (dense) Jacobian of the linear right-hand side at time t (for implicit methods)."""
        return self.rhs(t, np.eye(2 * self.nxi))

    # ----------------------------------------------------------- states and outputs
    def state_from_ground(self, xi_c: np.ndarray, dxi_c: np.ndarray) -> np.ndarray:
        """Disc-frame state at t = 0 of a physical state given in Eq. 24's complex coordinates
        ``[u, v, y, o]`` (y: ground-frame disc coordinates, w = psi y).

        At t = 0, q = y and, from q = E(t) y, q' = y' + i l Omega y (the disc material velocity).
        """
        xi_c = np.asarray(xi_c, dtype=complex)
        dxi_c = np.asarray(dxi_c, dtype=complex)
        y, dy = xi_c[self.se], dxi_c[self.se]
        q, dq = y, dy + 1j * self.l * self.Omega * y
        xi = np.empty(self.nxi, dtype=complex)
        dxi = np.empty(self.nxi, dtype=complex)
        for out, src, disc_part in ((xi, xi_c, q), (dxi, dxi_c, dq)):
            out[:] = src
            out[self.se] = self.QdH @ disc_part
        z = np.concatenate([xi, dxi])
        scale = max(float(np.max(np.abs(z))), 1e-300)
        if float(np.max(np.abs(z.imag))) > 1e-9 * scale:
            raise TransientError("the initial state is not physical (real): its disc part is not conjugate-symmetric")
        return z.real.copy()

    def state_from_brake(self, brake, z_sys: np.ndarray) -> np.ndarray:
        """:meth:`state_from_ground` of a state ``[xi_sys, xi_sys']`` of ``brake.system``."""
        z_sys = check_state("initial state", z_sys, 2 * brake.n)
        if brake.n != self.nxi:
            raise TransientError(f"the brake has {brake.n} coordinates, the disc-frame model {self.nxi}")
        nb = brake.n
        return self.state_from_ground(brake.Q @ z_sys[:nb], brake.Q @ z_sys[nb:])

    def outputs(self, t: np.ndarray, Z: np.ndarray):
        """Contact displacements ``[u, v, w_p]`` (nt, 3j) of the disc-frame states Z (nt, 2 nxi)."""
        xi = Z[:, : self.nxi]
        w = self.ground(t, xi[:, self.se], self.S)
        return np.hstack([xi[:, self.su], xi[:, self.sv], w])

    def labels(self) -> tuple[str, ...]:
        st = self.stationary
        pads = [st.contacts.pad[i] for i in np.flatnonzero(self.mask)]
        nodes = st.contacts.nodes[self.mask]
        return tuple(f"{p}:{nd}:{d}" for d in ("r", "theta", "z") for p, nd in zip(pads, nodes))

    def to_ground(self, t: float, z: np.ndarray) -> np.ndarray:
        """A disc-frame state at time t in ground-frame disc coordinates (the physical change of frame):
        ``eta_g = R(t)^T eta``, ``eta_g' = R^T eta' + (R^T)' eta``; the stationary part is unchanged."""
        R0, R1, _ = self.rotations(t)
        nxi, se = self.nxi, self.se
        sd = slice(nxi + se.start, nxi + se.stop)
        g = np.array(z, dtype=float)
        g[se] = R0 @ z[se]
        g[sd] = R0 @ z[sd] + R1 @ z[se]
        return g

    def from_ground(self, t: float, g: np.ndarray) -> np.ndarray:
        """The inverse of :meth:`to_ground`: ``eta = R eta_g``, ``eta' = R eta_g' + R' eta_g``."""
        R0, R1, _ = self.rotations(t)
        nxi, se = self.nxi, self.se
        sd = slice(nxi + se.start, nxi + se.stop)
        z = np.array(g, dtype=float)
        z[se] = R0.T @ g[se]
        z[sd] = R0.T @ g[sd] + R1.T @ g[se]
        return z

    def ground_filter(self, brake, spectral_filter):
        """A :class:`~transient.filtering.SpectralFilter` of ``brake``'s Eq. 24 (system coordinates)
        expressed in this model's ground-frame coordinates ``[u, v, Q_d^H y, x_o]``."""
        if brake.n != self.nxi:
            raise TransientError(f"the brake has {brake.n} coordinates, the disc-frame model {self.nxi}")
        Qf = np.eye(self.nxi, dtype=complex)
        Qf[self.se, self.se] = self.Qd
        X = Qf.conj().T @ brake.Q  # xi_ground = X xi_sys
        return spectral_filter.transformed(_real("the map from Eq. 24 to ground-frame coordinates", X))

    def _project(self, flt, t: float, z: np.ndarray) -> tuple[np.ndarray, float]:
        g, removed = flt.project(self.to_ground(t, z))
        return self.from_ground(t, g), removed

    def simulate(self, z0, t_end: float, *, dt: float | None = None, n_samples: int | None = None,
                 disc_points=None, method: str = "auto", rtol: float = 1e-10, limits: Limits = Limits(),
                 keep_state: bool = False, spectral_filter=None) -> Response:
        """Integrate from the disc-frame state z0 (see :meth:`state_from_brake`); physical outputs only.

        ``method="auto"``: DOP853, or Radau (Jacobian :meth:`jac`) when the frozen-time
        spectral radius makes the explicit method too slow.

        With *spectral_filter* (ground-frame coordinates, :meth:`ground_filter`) the integration
        runs in segments (:meth:`~transient.filtering.SpectralFilter.segment`) and the state is
        projected onto the filter's subspace at their ends (:mod:`transient.filtering`);
        ``Response.extra["filter"]`` holds the :class:`~transient.filtering.FilterLog`."""
        t = sample_times(t_end, dt, n_samples)
        z0 = check_state("initial state", z0, 2 * self.nxi)
        if np.iscomplexobj(z0):
            raise TransientError("the disc-frame state is real (cos/sin disc basis)")
        if method == "auto":
            radius = spectral_radius(lambda v: self.rhs(0.0, v), 2 * self.nxi)
            method = choose_method(method, radius, float(t[-1]))
        extra = {}
        if spectral_filter is None:
            Z, nfev, seconds = integrate(self.rhs, z0.astype(float), t, method=method, rtol=rtol, limits=limits,
                                         jac=self.jac, what="disc-frame integration")
        else:
            Z, nfev, seconds, log = self._segments(spectral_filter, z0.astype(float), t, method, rtol, limits)
            extra["filter"] = log
        disc_series = pts = None
        if disc_points is not None:
            pts = np.atleast_2d(np.asarray(disc_points, dtype=float))
            if pts.shape[1:] != (2,) or not np.all(np.isfinite(pts)):
                raise TransientError(f"disc_points: expected (n, 2) finite (r, theta) but found shape {pts.shape}")
            psi, _ = self.disc.surface_displacements(pts[:, 0], pts[:, 1], np.ones(len(pts)))
            disc_series = self.ground(t, Z[:, self.se], np.asarray(psi, dtype=complex))
        return Response(t, self.outputs(t, Z), self.labels(), disc_series, pts, self.frame, method, nfev, seconds,
                        0.0, Z if keep_state else None, extra)

    def _segments(self, flt, z0, t, method, rtol, limits):
        if flt.n != self.nxi:
            raise TransientError(f"spectral filter for {flt.n} coordinates, the disc-frame model has {self.nxi}")
        seg = flt.segment(float(t[1] - t[0]))
        z, worst = self._project(flt, 0.0, z0)
        Z = np.empty((t.size, z.size))
        Z[0] = z
        nfev, seconds, k, count = 0, 0.0, 0, 1
        while k < t.size - 1:
            k2 = min(k + seg, t.size - 1)
            t0 = float(t[k])
            Zs, nf, sec = integrate(lambda s, y: self.rhs(t0 + s, y), z, t[k: k2 + 1] - t0, method=method, rtol=rtol,
                                    limits=limits, jac=lambda s, y: self.jac(t0 + s, y),
                                    what="disc-frame integration (filtered segment)")
            nfev += nf
            seconds += sec
            if seconds > limits.wall_time:
                raise IntegrationLimitError(f"disc-frame integration: wall-clock limit of {limits.wall_time:g} s "
                                            f"reached at t = {t[k2]:.6g} of {t[-1]:.6g} s")
            z, removed = self._project(flt, float(t[k2]), Zs[-1])
            worst = max(worst, removed)
            count += 1
            Z[k + 1: k2] = Zs[1:-1]
            Z[k2] = z
            k = k2
        return Z, nfev, seconds, FilterLog(count, float(worst))

    # ------------------------------------------------------------------ inputs
    @classmethod
    def from_brake(cls, brake, point, *, disc=None, damping=None, mass_solve: str = "factored",
                   check: bool = True) -> "DiscFrameModel":
        """The disc-frame model of the brake's inputs (stationary model, contacts, friction profile).

        The disc modes and the damping matrix are not kept by :class:`~squeal.core.coupling.CoupledBrake`:
        pass them (``disc``, ``damping``) or they are taken from ``brake.disc`` / ``brake.damping``
        when present, else the damping is formed from ``stationary.damping`` as ``couple`` does.
        With *check*, the model at Omega = 0 (where the two frames coincide) must equal
        Eq. 24 of the brake at Omega = 0: a wrong disc or damping is refused, not verified.
        """
        disc = disc if disc is not None else getattr(brake, "disc", None)
        if disc is None:
            raise TransientError("the disc-frame equations need the disc modes the brake was coupled with: pass disc=")
        if damping is None:
            damping = getattr(brake, "damping", None)
        if damping is None:
            damping = damping_matrix(brake.stationary)
        model = cls(brake.stationary, disc, point, damping=damping, contact_mask=brake.contact_mask,
                    mu_profile=brake.mu_profile, mass_solve=mass_solve)
        if check:
            model.check_against(brake)
        return model

    def check_against(self, brake, rtol: float = 1e-8) -> None:
        """Mt, Ct, Kt at Omega = 0 against the brake's Eq. 24 terms at Omega = 0 (same mu, springs)."""
        if brake.n != self.nxi:
            raise TransientError(f"the brake has {brake.n} coordinates, the disc-frame model {self.nxi}: different contacts or disc")
        if not (np.array_equal(np.asarray(brake.disc_l), np.asarray(self.disc.l))
                and np.allclose(brake.disc_omega, self.disc_omega, rtol=1e-12)):
            raise TransientError("disc modes differ from those the brake was coupled with (l or omega)")
        saved = self.Omega
        self.Omega = 0.0
        try:
            mine = self.matrices(0.0)
        finally:
            self.Omega = saved
        at_rest = dataclasses.replace(self.point, omega=0.0)
        Qf = np.eye(self.nxi, dtype=complex)
        Qf[self.se, self.se] = self.Qd
        B = brake.Q.conj().T @ Qf  # xi_sys = B xi_mine (both unitary bases)
        for name, terms, X in zip("MCK", (brake.system.M, brake.system.C, brake.system.K), mine):
            ref = terms.evaluate(at_rest.parameter_values(), brake.n)
            ref = ref.toarray() if hasattr(ref, "toarray") else np.asarray(ref)
            ref = B.conj().T @ ref @ B
            scale = max(float(np.max(np.abs(ref))), 1e-300)
            err = float(np.max(np.abs(ref - X))) / scale
            if err > rtol:
                raise TransientError(
                    f"the disc-frame model's {name} at Omega = 0 differs from the brake's Eq. 24 by {err:.3g} (relative): "
                    "the disc, damping or springs are not those the brake was coupled with"
                )

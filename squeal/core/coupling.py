"""The moving-load coupling of disc and stationary parts: Eq. 24 assembled as parametric terms.

Conventions follow ``docs/formulation.md`` (sections 'Conventions', 'Friction signs', 'Eq. 24 in compact form'):

* ground-fixed cylindrical axes, disc spinning at Omega about +z, disc-frame angle
  phi = theta - Omega t;
* contact node i at (r_i, theta_i) on side s_i (+1: pad above the disc, on z = +h/2);
* friction on the pad: f_theta,i = mu~_i p_i with mu~_i = d s_i mu_i, d = sign(Omega);
* ``S(i, m)``: the disc's normal surface displacement of mode m at contact i (Eq. 18);
  ``S' = S + diag(mu~) U`` with U the tangential surface displacement, so that the friction
  couple of both pads adds up (the printed Eq. 10 makes them cancel; see docs/formulation.md,
  section 'The friction couple');
* ``xi = [u_p, v_p, y, x_o]``, ``x = T xi`` (``w_p = S y``, Eq. 23), and the row operator
  ``L = [P_u; P_v - diag(mu~) P_w; S'^H P_w; P_o]``::

      M24 = L M T + D_M,   C24 = L C T + D_C,   K24 = L K T + D_K

  with the disc blocks (Eq. 20) D_M = I, D_C = diag(2 xi omega + 2 i l Omega),
  D_K = diag(omega^2 - l^2 Omega^2 + 2 i xi omega l Omega) on the y rows and columns.

L = L0 + (d mu) L1 and K = K0 + sum_j k_j K_j, so every matrix is an affine operator
(:class:`~squeal.affine.AffineOperator`) whose coefficients are products of ``mu * direction(Omega)``,
``Omega``, ``Omega**2``, the spring names k_j and the damping ratios
(:class:`~squeal.core.parametric.ParametricSystem`):

* the disc's damping ratio xi, when every disc mode has the same one, is the parameter
  ``disc_damping_ratio``: terms ``2 omega_m`` in C and ``2 i omega_m l`` Omega in K (Eq. 20 divided
  by xi);
* the stationary parts' modal damping ratio (kinds ``modal`` and ``none``, the latter at ratio 0)
  is ``stationary_damping_ratio``: the term ``L C_1 T`` with C_1 the modal damping at unit ratio
  (:func:`~squeal.stationary.damping.damping_matrix`); structural damping (``1 + i eta``,
  eta = 2 ratio) makes it a factor ``1 + 2j stationary_damping_ratio`` on every stationary
  stiffness term; Rayleigh and matrix damping and an explicitly given C are constant terms.

Real form: pairing the disc modes (k, +l), (k, -l) into cos/sin modes by the unitary
``Q = [[1, -i], [1, i]] / sqrt 2`` makes every term real (the physics is real), which halves the
work of the eigen solve and makes the spectrum exactly closed under conjugation.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sps

from ..affine import AffineOperator, Parameter
from ..disc.protocol import MODE_KINDS, check_disc_modes
from ..errors import ParameterError
from ..expression import Expression
from .parametric import FRICTION, ParametricSystem
from ..stationary.damping import MODAL_DENSE_LIMIT, damping_matrix
from ..stationary.model import Damping

#: The damping-ratio parameters of an assembled brake (when the damping is one ratio).
DISC_DAMPING, STATIONARY_DAMPING = "disc_damping_ratio", "stationary_damping_ratio"

__all__ = ["CoupledBrake", "couple", "disc_pairing", "disc_kinds", "KIND_TAGS", "DISC_DAMPING", "STATIONARY_DAMPING"]


def _dense(a) -> np.ndarray:
    return a.toarray() if sps.issparse(a) else np.asarray(a)


#: Short tags of the disc-mode kinds in DOF labels ('' for out-of-plane, the plate's only kind).
KIND_TAGS = dict(zip(MODE_KINDS, ("", "ir", "it")))


def disc_kinds(disc) -> list[str]:
    """The kind of each disc mode, *disc* checked against :class:`~squeal.disc.protocol.DiscModes`."""
    return check_disc_modes(disc)


def disc_pairing(k: np.ndarray, l: np.ndarray, kind=None) -> np.ndarray:
    """Unitary Q (N x N) taking complex disc coordinates y to real cos/sin coordinates eta.

    ``y = Q eta``. Modes with l = 0 are kept; each (k, +l), (k, -l) pair of the same *kind*
    (e.g. out-of-plane and in-plane modes of one family share k and l) becomes
    ``y_+ = (eta_c - i eta_s)/sqrt 2``, ``y_- = (eta_c + i eta_s)/sqrt 2``.
    """
    n = len(k)
    kind = [""] * n if kind is None else [str(x) for x in kind]
    if len(kind) != n:
        raise ParameterError(f"kind: expected ({n},) but found ({len(kind)},)")
    Q = np.zeros((n, n), dtype=complex)
    used = np.zeros(n, dtype=bool)
    index = {}
    for i, key in enumerate(zip(kind, (int(x) for x in k), (int(x) for x in l))):
        if key in index:
            raise ParameterError(f"disc modes {index[key]} and {i} have the same label {key}: (kind, k, l) must be unique")
        index[key] = i
    for i, (kk, ll) in enumerate(zip(k, l)):
        if used[i]:
            continue
        if ll == 0:
            Q[i, i] = 1.0
            used[i] = True
            continue
        j = index.get((kind[i], int(kk), -int(ll)))
        if j is None:
            raise ParameterError(f"disc mode {kind[i] or ''}({kk},{ll}) has no partner ({kk},{-ll}) for the real form")
        p, m = (i, j) if ll > 0 else (j, i)
        s = 1 / np.sqrt(2)
        Q[p, p], Q[p, m] = s, -1j * s  # column p is eta_c, column m is eta_s
        Q[m, p], Q[m, m] = s, 1j * s
        used[i] = used[j] = True
    return Q


@dataclass(frozen=True)
class CoupledBrake:
    """The assembled moving-load system of Eq. 24 with what is needed to interpret its modes.

    Attributes
    ----------
    system : ParametricSystem
        The terms of M24, C24, K24 on xi = [u_p, v_p, y (or eta), x_o].
    T : ndarray (n_stationary, n_xi)
        x = T xi in the complex disc basis (``w_p = S y``).
    Q : ndarray (n_xi, n_xi)
        xi_complex = Q xi_system (identity unless ``real``).
    disc_slice : slice
        Position of the disc coordinates in xi.
    disc_l, disc_k : ndarray
        Labels of the disc modes (complex basis).
    disc_omega : ndarray
        Disc natural frequencies (rad/s).
    stationary : StationaryModel
    contact_mask : ndarray of bool
        The contacts that couple (True) among ``stationary.contacts``.
    mu_profile : ndarray
        Relative friction coefficient per active contact (mu_i = mu * profile_i).
    real : bool
    disc : DiscModes
        The disc model used (e.g. :class:`~squeal.disc.PlateModes`).
    damping : matrix
        The stationary damping matrix C (N s/m) at the nominal damping ratio.
    """

    system: ParametricSystem
    T: np.ndarray
    Q: np.ndarray
    disc_slice: slice
    disc_k: np.ndarray
    disc_l: np.ndarray
    disc_omega: np.ndarray
    stationary: object
    contact_mask: np.ndarray
    mu_profile: np.ndarray
    real: bool
    disc: object = None
    damping: object = None

    @property
    def n(self) -> int:
        return self.system.n


def couple(
    stationary,
    disc,
    *,
    damping=None,
    contact_mask=None,
    mu_profile=None,
    real: bool = True,
) -> CoupledBrake:
    """Assemble Eq. 24 for a stationary model and a disc.

    Parameters
    ----------
    stationary : StationaryModel
        Full or Craig-Bampton-reduced model; its contact nodes must be DOFs of it.
    disc : DiscModes
        Any disc-mode set of the protocol :class:`~squeal.disc.protocol.DiscModes` (``kind``,
        ``k``, ``l``, ``omega`` in rad/s, ``damping_ratio``,
        ``surface_displacements(r, theta, side) -> (normal, tangential)``, rows: points), e.g.
        :class:`~squeal.disc.PlateModes`; (kind, k, l) unique.
    damping : array_like (n, n) or None
        The stationary damping matrix C (N s/m), a constant term. ``None``: from
        ``stationary.damping`` (a ratio parameter for modal damping, see the module docstring).
    contact_mask : array of bool, optional
        Contacts that touch the disc (e.g. from the static contact analysis); others drop out
        of the coupling and become ordinary DOFs. Default: all.
    mu_profile : array, optional
        mu_i / mu for each active contact (default 1: uniform friction).
    real : bool
        Use the real cos/sin disc basis (exact, faster); ``False`` keeps the paper's complex form.
        Structural damping of the stationary model (``Damping(kind="structural")``) multiplies
        every stationary stiffness term by ``1 + i eta``: the system is then complex at every point.
    """
    n = stationary.n
    nc_all = len(stationary.contacts)
    mask = np.ones(nc_all, dtype=bool) if contact_mask is None else np.asarray(contact_mask, dtype=bool)
    if mask.shape != (nc_all,):
        raise ParameterError(f"contact_mask: expected ({nc_all},) but found {mask.shape}")
    if not mask.any():
        raise ParameterError("contact set is empty: no contact node touches the disc")
    iu_all, iv_all, iw_all = stationary.contact_dofs()
    iu, iv, iw = iu_all[mask], iv_all[mask], iw_all[mask]
    j = int(mask.sum())
    profile = np.ones(j) if mu_profile is None else np.asarray(mu_profile, dtype=float)
    if profile.shape != (j,) or not np.all(np.isfinite(profile)) or np.any(profile < 0):
        raise ParameterError(f"mu_profile: expected {j} finite values >= 0 but found shape {profile.shape}")
    r_all, th_all = stationary.contact_coordinates()
    r, th = r_all[mask], th_all[mask]
    side = stationary.contacts.side[mask].astype(float)
    kinds = disc_kinds(disc)
    S, U = disc.surface_displacements(r, th, side)
    S = np.asarray(S, dtype=complex)
    U = np.asarray(U, dtype=complex)
    N = S.shape[1]
    contact_set = np.zeros(n, dtype=bool)
    contact_set[np.concatenate([iu, iv, iw])] = True
    io = np.flatnonzero(~contact_set)
    no = io.size
    nxi = 3 * j - j + N + no  # u, v, y, o
    su, sv, sy, so = slice(0, j), slice(j, 2 * j), slice(2 * j, 2 * j + N), slice(2 * j + N, nxi)

    T = np.zeros((n, nxi), dtype=complex)
    T[iu, np.arange(j)] = 1.0
    T[iv, j + np.arange(j)] = 1.0
    T[iw, sy] = S
    T[io, 2 * j + N + np.arange(no)] = 1.0

    def rows0(X: np.ndarray) -> np.ndarray:
        """L0 X: rows u, v, y (S^H w), o."""
        out = np.empty((nxi, X.shape[1]), dtype=complex)
        out[su] = X[iu]
        out[sv] = X[iv]
        out[sy] = S.conj().T @ X[iw]
        out[so] = X[io]
        return out

    sw = side * profile  # mu~ = (d mu) * s * profile

    def rows1(X: np.ndarray) -> np.ndarray:
        """L1 X, the part of L proportional to d mu: -diag(s w) P_w on v rows, U^H diag(s w) P_w on y rows."""
        out = np.zeros((nxi, X.shape[1]), dtype=complex)
        out[sv] = -sw[:, None] * X[iw]
        out[sy] = U.conj().T @ (sw[:, None] * X[iw])
        return out

    def rows(op: AffineOperator) -> AffineOperator:
        """L A T of every term: L0 A T with the term's coefficient, L1 A T with it times d mu."""
        mats, coefs = [], []
        for c, A in op:
            AT = _dense(A @ T) if sps.issparse(A) else np.asarray(A) @ T
            mats += [rows0(AT), rows1(AT)]
            coefs += [c, Expression(FRICTION) * c]
        return AffineOperator(tuple(mats), tuple(coefs))

    parameters = list(stationary.parameters)
    kind = getattr(getattr(stationary, "damping", None), "kind", "none")
    ratio = float(stationary.damping.ratio) if kind in ("modal", "structural") else 0.0
    ratio_term = Parameter(STATIONARY_DAMPING, ratio, "1", "damping ratio of the stationary parts' modes"
                           + (" (structural: eta = 2 ratio)" if kind == "structural" else ""), lower=0.0, upper=1.0)
    if damping is not None:
        if np.shape(damping) != (n, n):
            raise ParameterError(f"damping: expected ({n}, {n}) but found {np.shape(damping)}")
        C_op = AffineOperator.single(damping)
    elif kind == "modal" or (kind == "none" and n <= MODAL_DENSE_LIMIT):
        # modal damping is linear in its ratio: the unit-ratio matrix times the parameter (kind
        # 'none' at ratio 0: the parameter switches modal damping on)
        unit = damping_matrix(dataclasses.replace(stationary, damping=Damping("modal", 1.0)))
        C_op = AffineOperator.single(unit, STATIONARY_DAMPING)
        parameters.append(ratio_term)
    else:
        C = damping_matrix(stationary)
        C_op = AffineOperator.single(sps.csr_matrix((n, n)) if C is None else C)
    K_op = stationary.stiffness
    if kind == "structural" and damping is None:
        # structural (hysteretic) damping: every stationary stiffness term times (1 + i eta), right
        # for the omega > 0 roots the spectrum keeps; the system is then complex in any basis
        K_op = K_op.scaled(Expression(f"1 + 2j * {STATIONARY_DAMPING}"))
        parameters.append(ratio_term)

    omega = np.asarray(disc.omega, dtype=float)
    xi = np.asarray(disc.damping_ratio, dtype=float) * np.ones(N)
    l = np.asarray(disc.l, dtype=float)

    def disc_block(values) -> np.ndarray:
        out = np.zeros((nxi, nxi), dtype=complex)
        out[sy, sy] = np.diag(values)
        return out

    M_terms = rows(AffineOperator.single(stationary.mass)) + AffineOperator.single(disc_block(np.ones(N)))
    if N and np.all(xi == xi[0]) and 0.0 <= xi[0] <= 1.0:
        # one ratio for every disc mode: a parameter (Eq. 20 divided by xi)
        parameters.append(Parameter(DISC_DAMPING, float(xi[0]), "1", "modal damping ratio of every disc mode",
                                    lower=0.0, upper=1.0))
        disc_C = AffineOperator((disc_block(2 * omega), disc_block(2j * l)), (DISC_DAMPING, "Omega"))
        disc_K = AffineOperator((disc_block(omega**2), disc_block(2j * omega * l), disc_block(-(l**2))),
                                (1.0, f"{DISC_DAMPING} * Omega", "Omega ** 2"))
    else:
        disc_C = AffineOperator((disc_block(2 * xi * omega), disc_block(2j * l)), (1.0, "Omega"))
        disc_K = AffineOperator((disc_block(omega**2), disc_block(2j * xi * omega * l), disc_block(-(l**2))),
                                (1.0, "Omega", "Omega ** 2"))
    C_terms = rows(C_op) + disc_C
    K_terms = rows(K_op) + disc_K
    pad_names = [stationary.contacts.pad[i] for i in np.flatnonzero(mask)]
    nodes = stationary.contacts.nodes[mask]
    labels = (
        [f"{p}:{nd}:r" for p, nd in zip(pad_names, nodes)]
        + [f"{p}:{nd}:theta" for p, nd in zip(pad_names, nodes)]
        + [f"disc:{KIND_TAGS[t]}({kk},{ll})" for t, kk, ll in zip(kinds, disc.k, disc.l)]
        + [f"{stationary.dof_direction[i]}:{stationary.dof_node[i]}:{i}" for i in io]
    )
    system = ParametricSystem(tuple(labels), M_terms, C_terms, K_terms, tuple(parameters))
    Q = np.eye(nxi, dtype=complex)
    if real:
        Q[sy, sy] = disc_pairing(np.asarray(disc.k), np.asarray(disc.l), kinds)
        system = system.transform(Q, real=True)
        labels_real = list(labels)
        for i in range(N):
            col = Q[sy, sy][:, i]
            m = int(np.argmax(np.abs(col)))
            kind = "" if disc.l[m] == 0 else ("c" if np.isrealobj(col[m]) or abs(col[m].imag) < 1e-12 else "s")
            labels_real[2 * j + i] = f"disc:{KIND_TAGS[kinds[m]]}({disc.k[m]},{abs(int(disc.l[m]))}){kind}"
        system = dataclasses.replace(system, labels=tuple(labels_real))
    C_used = C_op.evaluate({STATIONARY_DAMPING: ratio}, n)
    return CoupledBrake(system, T, Q, sy, np.asarray(disc.k), np.asarray(disc.l, dtype=int), omega, stationary, mask, profile,
                        real, disc, C_used)

"""``disc_asymmetry``: a circumferential variation of the disc (harmonics of mass and stiffness, or a lumped mass), on disc modal tests.

A disc whose mass and stiffness vary around it (thickness variation, cooling vanes, a balancing
pattern, a lumped mass) splits its doublets. Write the variation as harmonics,
``rho(theta) = rho0 (1 + sum_n eps_n cos n(theta - theta_n))`` and likewise the stiffness with
``delta_n``. To first order (degenerate perturbation theory on the doublet ``cos l theta``,
``sin l theta`` of family l; docs/formulation.md, "Harmonic asymmetry"): only the harmonics
n = 0 and n = 2l act on the l doublet; n = 0 shifts both members, n = 2l splits them
symmetrically, ``f (1 -+ s_l / 2)`` with the relative split ``s_l = |eps_2l - kappa_l delta_2l| / 2``
(``kappa_l`` the share of the doublet's strain energy that follows ``cos^2 l theta`` minus the
share that follows ``sin^2 l theta``; it is 1 for the mass). Frequencies alone see only that
combination, so the family is written in what they see:

* ``mean_shift`` c: every disc mode times (1 + c), c in [-0.05, 0.05] (the n = 0 harmonic, a
  uniform change of mass or stiffness);
* ``ring_mass_ratio`` eta_0: the n = 0 harmonic of a variation concentrated at the outer radius
  (a ring of mass eta_0 M_disc there, what the mean of a set of balancing masses or rim vanes
  adds), in [0, 0.1]: every mode at ``f (1 + eta_0 M q)^(-1/2)`` with ``q = phi(b)^2 / 2``
  (|l| > 0; ``phi(b)^2`` for l = 0), the mean of the doublet's first-order shifts;
* ``split_l<l>`` s_l, l = 1..12: the members of the l doublet at ``f (1 -+ s_l / 2)``, s_l in
  [-0.05, 0.05] (the harmonic of order 2l; its mass-equivalent amplitude is ``eps_2l = 2 |s_l|``; the sign
  says which member drops, which matters only beside a lumped mass);
* ``mass_radius_ratio`` r_m / b in [0.6, 1] (absent: 1, the outer radius): where the ring and the
  lumped mass sit (balancing masses and vanes sit inside the rim; the modes of high l, whose
  amplitude grows steeply towards the rim, feel a mass there far less);
* ``lumped_mass_ratio`` eta: a lumped mass eta M_disc at r_m (the total of the lumped masses), in [0, 0.1], the member
  of the family with one parameter for every family: to first order (Rayleigh) the member of each
  doublet with an antinode at the mass drops to ``f (1 + eta M phi(b)^2)^(-1/2)`` with
  ``phi(b)^2 = 2 |psi(b)|^2`` (|l| > 0; |psi(b)|^2 for l = 0) of the mass-normalised plate
  modes (at r_m in place of b), the other member is unchanged;
* ``mass2_share``, ``mass2_angle`` and ``mass3_share``, ``mass3_angle``: the lumped mass split
  into two or three masses on the same radius (a balancing pattern): shares q_2, q_3 of the
  total eta (the first keeps ``1 - q_2 - q_3``) and angles (rad) from the first. Written as
  shares of a total so that the search moves mass between the masses at a fixed total (the
  mean shift of the doublets, which one mass already fits). The masses and the modes are
  solved by Rayleigh-Ritz on the base plate's modes (K = diag(omega^2), M = I + sum_j m_j
  phi(r_m, theta_j) phi(r_m, theta_j)^T, every coupling kept): to first order the masses load
  the l doublet with eigenvalues ``Phi_l (T +- |Z_l|) / 2`` (``Phi_l = M phi(r_m)^2``,
  ``T = sum_j eta_j``, ``Z_l = sum_j eta_j exp(2 i l theta_j)``), so two or three masses split
  every family by its own amount from three or five numbers and a held-out member is
  predicted from the other families, not only from its partner; the Ritz solve adds what the
  first order misses at these sizes (the near-degenerate (0,0) and (0,1) of a thin disc, the
  second order of the high families). Angles matter modulo pi (``2 l theta``) and a mirror
  pattern has the same spectrum: the second angle is searched over [0, pi/2], the third over
  [0, pi), on grids of 2 and 3 degrees (the highest family's ``2 l theta`` moves 36 and 54
  degrees a step) before the local search.

What it represents: any circumferential variation small enough for first order (splits of a
few per cent) with a symmetric split per family; up to three lumped masses on one radius with
their angles (a pattern of balancing masses, splitting every family from a few numbers). What it cannot: the frequency shift of the
second order of the harmonics (coupling between families by harmonics n != 2l), a split that is not symmetric
about the mean beyond the one mean shift, a crack or a local stiffness change that also moves
the mean of single families, masses at different radii (one radius for all). Tried only when the data hold a doublet observed as two rows (or
unlabelled rows). Disc level only (it does not change the brake).
"""

from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np
import scipy.linalg
import scipy.optimize
from scipy.interpolate import CubicSpline

from .base import Effect, Parameter

__all__ = ["DiscAsymmetry", "EFFECT", "MAX_SPLIT_FAMILY", "MASS2"]

#: Highest nodal-diameter family with its own split component.
MAX_SPLIT_FAMILY = 12
#: The lumped masses' Rayleigh-Ritz basis: nodal circles beyond the highest observed, nodal diameters beyond the context's.
RITZ_EXTRA = (1, 4)
#: Index of the second mass's share (then its angle, the third's share and angle), after the splits.
MASS2 = 4 + MAX_SPLIT_FAMILY


class DiscAsymmetry(Effect):
    """The harmonic asymmetry and the outer lumped mass (see the module docstring)."""

    rank = 4
    select = "greedy"
    profiled = True
    #: The masses' angles on grids of 2 and 3 degrees (the module docstring).
    grid_points = {MASS2 + 1: 46, MASS2 + 3: 61}

    def applies(self, obs) -> bool:
        """Needs a doublet seen twice, or unlabelled rows that may be one."""
        if not super().applies(obs):
            return False
        d = obs.kind == "disc_mode"
        labels = [(int(k), int(l)) for k, l in zip(obs.k[d], obs.l[d]) if np.isfinite(k) and np.isfinite(l) and l > 0]
        return bool(np.any(~np.isfinite(obs.l[d]))) or len(labels) != len(set(labels))

    def candidates(self, ctx) -> tuple:
        """The lumped masses, the ring, their radius, the mean shift (the splits are set by :meth:`inner`)."""
        return (0, 1, 2, 3, MASS2, MASS2 + 1, MASS2 + 2, MASS2 + 3)

    def moves(self, ctx) -> tuple:
        """The lumped mass or the ring, each at the outer radius or with its radius; the mean shift; a second
        and a third mass with its angle."""
        return ((0,), (1,), (3,), (0, 2), (1, 2), (MASS2, MASS2 + 1), (MASS2 + 2, MASS2 + 3))

    def move_allowed(self, move: tuple, active: tuple) -> bool:
        """A second mass once the lumped mass is in, a third once the second is (before, their shares change nothing)."""
        if MASS2 in move:
            return 0 in active
        if MASS2 + 2 in move:
            return MASS2 in active
        return True

    def inner(self, ctx, x, ev, rows, weights):
        """The split of every family with a splittable doublet the rows *rows* see, by linear least squares.

        With the other components fixed, the relative error of a row paired with member sigma = +-1
        of the l doublet is ``e = g (1 - sigma s_l / 2) - 1`` (g: prediction over observation at
        s_l = 0), linear in s_l: ``s_l = sum w^2 g sigma (g - 1) / 2 / sum (w g / 2)^2`` over the
        rows of the family (every k: the harmonic is uniform in r), clipped to its range, and kept
        when it lowers the weighted sum of squares by more than 2 (its AIC price). One member seen
        is enough: the split is symmetric about the family's mean, so one member and the mean
        place the other (what a held-out member is predicted from). Since a single member also
        carries its noise (and the model's error of the mean) into its mirror, every split is
        shrunk towards 0 by the empirical-Bayes factor of a normal prior: ``s_l = sum(...) /
        (sum(...) + 1 / tau^2)``, tau^2 the mean of ``s_hat^2 - var(s_hat)`` over the families seen
        with both members (no such family, or tau^2 <= 0: no split).
        """
        m = ctx.disc_k.size
        part = ev.pairing.partner
        split = _splittable(ctx)
        pf = ev.predictions.frequency_hz
        f_obs = ev.predictions.frequency_hz[part] / (1.0 + ev.e)  # the observed frequency of every paired row
        num: dict = {}
        den: dict = {}
        signs: dict = {}
        for i in np.flatnonzero(rows & (part >= 0) & (part < m)):
            j = int(part[i])
            n = int(ctx.disc_n[j])
            if not (0 < n <= MAX_SPLIT_FAMILY and split[j]):
                continue
            g = pf[j] / f_obs[i]
            sig = float(ctx.disc_sign[j])
            num[n] = num.get(n, 0.0) + weights[i] ** 2 * g * sig * (g - 1.0) / 2.0
            den[n] = den.get(n, 0.0) + (weights[i] * g / 2.0) ** 2
            signs.setdefault(n, set()).add(sig)
        # empirical Bayes: the spread of the splits from the families seen with both members
        both = [n for n in num if len(signs[n]) == 2]
        tau2 = float(np.mean([(num[n] / den[n]) ** 2 - 1.0 / den[n] for n in both])) if both else 0.0
        y = np.array(x, dtype=float)
        used = []
        if not tau2 > 0:
            return y, ()
        lo, hi = self.parameters[4].bounds_x
        for n in sorted(num):
            s_l = float(np.clip(num[n] / (den[n] + 1.0 / tau2), lo, hi))
            drop = 2.0 * s_l * num[n] - s_l**2 * den[n]
            if drop > 2.0:
                y[3 + n] = s_l
                used.append(3 + n)
        return y, tuple(used)

    def disc_terms(self, ctx, x):
        x = np.atleast_1d(x)
        eta, ring, rho, c = float(x[0]), float(x[1]), float(x[2]), float(x[3])
        q2, q3 = float(x[MASS2]), float(x[MASS2 + 2])
        q1 = max(1.0 - q2 - q3, 0.0)
        masses = [(eta * q1, 0.0), (eta * q2, float(x[MASS2 + 1])), (eta * q3, float(x[MASS2 + 3]))]
        masses = [(m, t) for m, t in masses if m != 0.0]
        n = ctx.disc_n
        splittable = _splittable(ctx) | (n == 0)
        f = _masses_cached(ctx, masses, rho, splittable) if masses else np.ones(n.size)
        phi2 = _amplitude(ctx, rho) if ring != 0.0 else 0.0
        if ring != 0.0:
            f = f / np.sqrt(1.0 + ring * np.where(ctx.disc_n > 0, 0.5, 1.0) * phi2)
        if c != 0.0:
            f = f * (1.0 + c)
        s = x[4:4 + MAX_SPLIT_FAMILY]
        if np.any(s != 0.0):  # family l's members at f (1 -+ s_l / 2)
            sl = np.where((n > 0) & (n <= s.size) & splittable, s[np.clip(n - 1, 0, s.size - 1)], 0.0)
            f = f * (1.0 - 0.5 * ctx.disc_sign * sl)
        return f, None

    def used_note(self, used: tuple) -> str:
        parts = []
        where = "inside the rim" if "mass_radius_ratio" in used else "at the outer radius"
        count = ("lumped_mass_ratio" in used) * (1 + sum(1 for u in ("mass2_share", "mass3_share") if u in used))
        if count:
            parts.append(f"{'a lumped mass' if count == 1 else f'{count} lumped masses at their angles'} {where}")
        if "ring_mass_ratio" in used:
            parts.append(f"harmonic order 0 {where} (a ring mass)")
        if "mean_shift" in used:
            parts.append("harmonic order 0 (uniform mean shift)")
        orders = [2 * int(u[len("split_l"):]) for u in used if u.startswith("split_l")]
        if orders:
            parts.append("harmonic orders " + ", ".join(str(o) for o in sorted(orders)) + " (splits of families "
                         + ", ".join(str(o // 2) for o in sorted(orders)) + ")")
        return "needed " + "; ".join(parts) if parts else "nothing needed"


EFFECT = DiscAsymmetry(
    "disc_asymmetry", "disc",
    (Parameter("lumped_mass_ratio", "1", 0.0, 0.1, 0.0), Parameter("ring_mass_ratio", "1", 0.0, 0.1, 0.0),
     Parameter("mass_radius_ratio", "1", 0.6, 1.0, 1.0), Parameter("mean_shift", "1", -0.05, 0.05, 0.0))
    + tuple(Parameter(f"split_l{l}", "1", -0.05, 0.05, 0.0) for l in range(1, MAX_SPLIT_FAMILY + 1))
    + (Parameter("mass2_share", "1", 0.0, 0.5, 0.0), Parameter("mass2_angle", "rad", 0.0, 0.5 * math.pi, None),
       Parameter("mass3_share", "1", 0.0, 0.5, 0.0), Parameter("mass3_angle", "rad", 0.0, math.pi, None)),
    ("disc_mode",), "circumferential variation: harmonic splits per family, mean shift, or up to three lumped masses")


def _splittable(ctx) -> np.ndarray:
    """Doublets of the context's disc modes an asymmetry may split: those observed as two rows, or all when some rows carry no label."""
    def build():
        k_obs, l_obs = ctx.disc_labels
        counts: dict = {}
        for k, l in zip(k_obs, l_obs):
            if np.isfinite(k) and np.isfinite(l):
                counts[(int(k), int(l))] = counts.get((int(k), int(l)), 0) + 1
        unlabelled = bool(np.any(~np.isfinite(l_obs)))
        return np.array([unlabelled or counts.get((int(k), int(n)), 0) >= 2 for k, n in zip(ctx.disc_k, ctx.disc_n)],
                        dtype=bool)

    return ctx.cached("splittable", build)


def _ritz_basis(ctx):
    """The plate modes the lumped masses are solved on: the nodal circles observed and :data:`RITZ_EXTRA` more
    nodal diameters than the context's (what carries a point mass's coupling between families: the high
    families need the higher ones); real cos / sin functions.

    Returns ``(omega2, n, trig, radial, of_ctx, groups, slots, order)``: omega^2 (rad/s)^2, nodal diameters,
    +1 cos / -1 sin / 0 axisymmetric, ``radial(rho)`` the mass-normalised radial amplitude times sqrt(M_disc)
    at r = rho b (the square of a cos function's antinode value is ``M_disc phi^2``, dimensionless), the basis
    function of each context disc mode, the (functions, families) indicator, each assignment slot's family
    and the functions family by family (cos first).
    """
    def build():
        p = ctx.model.plate
        k_obs = ctx.disc_labels[0]
        top = int(np.nanmax(k_obs)) if np.any(np.isfinite(k_obs)) else 0
        modes = p.modes(nodal_circles=range(top + RITZ_EXTRA[0] + 1), max_nodal_diameters=int(ctx.disc_n.max()) + RITZ_EXTRA[1])
        modes = modes.select(modes.l >= 0)
        cols = [(i, 1 if l > 0 else 0) for i, l in enumerate(modes.l)] + [(i, -1) for i, l in enumerate(modes.l) if l > 0]
        idx = np.array([i for i, _ in cols])
        trig = np.array([t for _, t in cols])
        scale = np.where(modes.l[idx, None] > 0, math.sqrt(2.0), 1.0) * math.sqrt(_disc_mass(p) / (p.mass_per_area * p.outer_radius**2))
        radial = _radius_table(ctx, lambda r: scale * modes.radial(r)[idx])  # (functions, radii)
        omega2 = modes.omega[idx] ** 2
        k, n = modes.k[idx].astype(int), np.abs(modes.l[idx]).astype(int)
        # which Ritz label each of the context's disc modes is: (k, n) with cos for l > 0, sin for l < 0
        col = {(int(a), int(b), int(t)): j for j, (a, b, t) in enumerate(zip(k, n, trig))}
        # (-1: above the basis, unchanged by the masses)
        of_ctx = np.array([col.get((int(a), int(b), int(np.sign(sg)) if b > 0 else 0), -1)
                           for a, b, sg in zip(ctx.disc_k, ctx.disc_n, ctx.disc_sign)])
        # families: the basis functions of each (k, n) (cos first: the lower member), one assignment slot per function
        fams = sorted(set(zip(k.tolist(), n.tolist())))
        order = [np.array(sorted(np.flatnonzero((k == a) & (n == b)), key=lambda j: -trig[j])) for a, b in fams]
        groups = np.zeros((k.size, len(fams)))
        for c, members in enumerate(order):
            groups[members, c] = 1.0
        slots = np.repeat(np.arange(len(fams)), [m.size for m in order])
        return omega2, n, trig, radial, of_ctx, groups, slots, np.concatenate(order)

    return ctx.cached("asymmetry_ritz_basis", build)


#: Lumped-mass solves kept per context (the searches over the other components revisit the same masses).
_MASS_CACHE = 256


def _masses_cached(ctx, masses, rho: float, splittable) -> np.ndarray:
    """:func:`_masses_factor`, memoised per context on the masses and their radius (least recently used first out)."""
    cache = ctx.cached("asymmetry_masses", OrderedDict)
    key = (tuple((round(m, 15), round(t, 12)) for m, t in masses), round(float(rho), 12))
    out = cache.get(key)
    if out is None:
        out = cache[key] = _masses_factor(ctx, masses, rho, splittable)
        out.setflags(write=False)  # shared: callers make new arrays
        if len(cache) > _MASS_CACHE:
            cache.popitem(last=False)
    else:
        cache.move_to_end(key)
    return out


def _masses_factor(ctx, masses, rho: float, splittable) -> np.ndarray:
    """Frequency factor of every context disc mode with lumped masses ``(eta_j, theta_j)`` at r = rho b: Rayleigh-Ritz.

    On the real plate modes of :func:`_ritz_basis` (K = diag(omega^2), M = I + sum_j eta_j v_j v_j^T with v_j
    the functions' values at the mass times sqrt(M_disc)): every coupling between the basis modes is kept, so
    the near-degenerate (0,0) and (0,1) of a thin disc and the second order of the high families follow
    (first order: ``Phi_l (T +- |Z_l|) / 2``, the module docstring). Each Ritz mode takes the label of
    the family holding most of it (an assignment, two Ritz modes per doublet); in a doublet the lower one
    is the member of positive l (the member that drops for one mass). A doublet observed as one row
    (not *splittable*) keeps the mean of its two members.
    """
    omega2, n, trig, radial, of_ctx, groups, slots, members = _ritz_basis(ctx)
    amp = radial(rho)
    eta = np.array([m for m, _ in masses])
    nt = np.outer([t for _, t in masses], n)
    V = amp * np.where(trig > 0, np.cos(nt), np.where(trig < 0, np.sin(nt), 1.0))  # (masses, functions)
    M = np.eye(omega2.size) + (V.T * eta) @ V
    # the symmetric-definite pencil (diag(omega^2), M) through the Cholesky factor of M
    Linv = scipy.linalg.solve_triangular(np.linalg.cholesky(M), np.eye(omega2.size), lower=True, check_finite=False)
    w2, Y = np.linalg.eigh((Linv * omega2) @ Linv.T)
    X = Linv.T @ Y  # M-orthonormal: the squared coefficients are the basis modes' shares
    S = (X**2).T @ groups  # (Ritz modes, families)
    rows, cs = scipy.optimize.linear_sum_assignment(-S[:, slots])
    # each family's Ritz values ascending onto its functions (cos first): sorted by family, then value
    fam_of = slots[cs]
    srt = np.lexsort((w2[rows], fam_of))
    factor_of = np.ones(omega2.size + 1)  # the last: modes above the basis
    factor_of[members] = np.sqrt(w2[rows[srt]] / omega2[members])
    f = factor_of[of_ctx]
    partner = ctx.disc_partner
    mean = np.where(partner >= 0, 0.5 * (f + f[np.maximum(partner, 0)]), f)
    return np.where(splittable, f, mean)


def _amplitude(ctx, rho: float) -> np.ndarray:
    """M_disc phi(r_m)^2 of each disc mode at r_m = rho b (dimensionless): the first-order sensitivity to a lumped mass there.

    Tabulated on 41 radii over the range of ``mass_radius_ratio`` and interpolated by a cubic spline.
    """
    def build():
        p = ctx.model.plate
        n = ctx.disc_n[:, None]
        return _radius_table(ctx, lambda r: _disc_mass(p) * np.where(n > 0, 2.0, 1.0) * ctx.disc_modes.radial(r) ** 2
                             / (p.mass_per_area * p.outer_radius**2))

    return ctx.cached("asymmetry_amplitude", build)(rho)


def _disc_mass(p) -> float:
    """Mass of the annular plate *p* (kg)."""
    return p.mass_per_area * math.pi * (p.outer_radius**2 - p.inner_radius**2)


def _radius_table(ctx, values):
    """``values(r)`` (rows, radii) tabulated on 41 radii over the range of ``mass_radius_ratio``, as a function of
    rho = r / b: a cubic spline in rho, the table itself at the outer radius."""
    p = ctx.model.plate
    lo, hi = EFFECT.parameters[2].low, EFFECT.parameters[2].high
    rhos = np.linspace(lo, hi, 41)
    table = values(np.clip(rhos * p.outer_radius, p.inner_radius, p.outer_radius))
    spline = CubicSpline(rhos, table, axis=1)
    return lambda v: table[:, -1] if v >= hi else spline(float(np.clip(v, lo, hi)))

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
* ``lumped_mass_ratio`` eta: a lumped mass eta M_disc at r_m, in [0, 0.1], the member
  of the family with one parameter for every family: to first order (Rayleigh) the member of each
  doublet with an antinode at the mass drops to ``f (1 + eta M phi(b)^2)^(-1/2)`` with
  ``phi(b)^2 = 2 |psi(b)|^2`` (|l| > 0; |psi(b)|^2 for l = 0) of the mass-normalised plate
  modes (at r_m in place of b), the other member is unchanged.

All are absent at 0. The fit chooses the components by forward selection on AICc
(:attr:`~.base.Effect.select` ``"greedy"``; each one added must lower the AICc by more than 2),
among the lumped mass, the mean shift and the splits of the families whose doublet is observed
as two rows (all families when some rows carry no label), and reports the harmonic orders it
needed. A doublet observed as one row keeps the mean of its split (both members at
``f (1 + eta M phi(b)^2 / 2)^(-1/2)`` for the mass; unchanged by the splits), so the fit
cannot split a doublet merely to let a single noisy row choose the nearer member.

What it represents: any circumferential variation small enough for first order (splits of a
few per cent) with a symmetric split per family. What it cannot: the frequency shift of the
second order (coupling between families by harmonics n != 2l), a split that is not symmetric
about the mean beyond the one mean shift, a crack or a local stiffness change that also moves
the mean of single families. Tried only when the data hold a doublet observed as two rows (or
unlabelled rows). Disc level only (it does not change the brake).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline

from .base import Effect, Parameter

__all__ = ["DiscAsymmetry", "EFFECT", "MAX_SPLIT_FAMILY"]

#: Highest nodal-diameter family with its own split component.
MAX_SPLIT_FAMILY = 12


class DiscAsymmetry(Effect):
    """The harmonic asymmetry and the outer lumped mass (see the module docstring)."""

    rank = 4
    select = "greedy"
    profiled = True

    def applies(self, obs) -> bool:
        """Needs a doublet seen twice, or unlabelled rows that may be one."""
        if not super().applies(obs):
            return False
        d = obs.kind == "disc_mode"
        labels = [(int(k), int(l)) for k, l in zip(obs.k[d], obs.l[d]) if np.isfinite(k) and np.isfinite(l) and l > 0]
        return bool(np.any(~np.isfinite(obs.l[d]))) or len(labels) != len(set(labels))

    def candidates(self, ctx) -> tuple:
        """The lumped mass, the ring, their radius, the mean shift (the splits are set by :meth:`inner`)."""
        return (0, 1, 2, 3)

    def moves(self, ctx) -> tuple:
        """The lumped mass or the ring, each at the outer radius or with its radius; the mean shift."""
        return ((0,), (1,), (3,), (0, 2), (1, 2))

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
        phi2 = _amplitude(ctx, rho) if eta != 0.0 or ring != 0.0 else 0.0
        splittable = _splittable(ctx) | (ctx.disc_n == 0)
        f = np.where((ctx.disc_sign > 0) | (ctx.disc_n == 0), 1.0 / np.sqrt(1.0 + eta * phi2), 1.0)
        # a doublet observed as one row keeps its mean shift: both members move together
        f = np.where(splittable, f, 1.0 / np.sqrt(1.0 + 0.5 * eta * phi2))
        if ring != 0.0:
            f = f / np.sqrt(1.0 + ring * np.where(ctx.disc_n > 0, 0.5, 1.0) * phi2)
        if c != 0.0:
            f = f * (1.0 + c)
        s = x[4:]
        if np.any(s != 0.0):  # family l's members at f (1 -+ s_l / 2)
            n = ctx.disc_n
            sl = np.where((n > 0) & (n <= s.size) & splittable, s[np.clip(n - 1, 0, s.size - 1)], 0.0)
            f = f * (1.0 - 0.5 * ctx.disc_sign * sl)
        return f, None

    def used_note(self, used: tuple) -> str:
        parts = []
        where = "inside the rim" if "mass_radius_ratio" in used else "at the outer radius"
        if "lumped_mass_ratio" in used:
            parts.append(f"a lumped mass {where}")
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
    + tuple(Parameter(f"split_l{l}", "1", -0.05, 0.05, 0.0) for l in range(1, MAX_SPLIT_FAMILY + 1)),
    ("disc_mode",), "circumferential variation: harmonic splits per family, mean shift, or an outer lumped mass")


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


def _amplitude(ctx, rho: float) -> np.ndarray:
    """M_disc phi(r_m)^2 of each disc mode at r_m = rho b (dimensionless): the first-order sensitivity to a lumped mass there.

    Tabulated on 41 radii over the range of ``mass_radius_ratio`` and interpolated by a cubic spline.
    """
    def build():
        p = ctx.model.plate
        lo, hi = EFFECT.parameters[2].low, EFFECT.parameters[2].high
        rhos = np.linspace(lo, hi, 41)
        r = np.clip(rhos * p.outer_radius, p.inner_radius, p.outer_radius)
        R = ctx.disc_modes.radial(r)  # (modes, radii)
        psi2 = R**2 / (p.mass_per_area * p.outer_radius**2)
        mass = p.mass_per_area * math.pi * (p.outer_radius**2 - p.inner_radius**2)
        table = mass * np.where(ctx.disc_n[:, None] > 0, 2.0 * psi2, psi2)
        spline = CubicSpline(rhos, table, axis=1)
        return lambda v: table[:, -1] if v >= hi else spline(float(np.clip(v, lo, hi)))

    return ctx.cached("asymmetry_amplitude", build)(rho)

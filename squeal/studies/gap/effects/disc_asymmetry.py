"""``disc_asymmetry``: split doublets, a lumped mass eta M_disc at the outer radius, on disc modal tests.

A lumped mass eta M_disc at the outer radius (theta = 0), to first order (Rayleigh): the member
of each doublet with an antinode there drops to ``f (1 + eta M phi(b)^2)^(-1/2)`` with
``phi(b)^2 = 2 |psi(b)|^2`` (|l| > 0; |psi(b)|^2 for l = 0) of the mass-normalised plate modes,
the other member is unchanged: doublets split in proportion to the outer-edge amplitude of each
mode. eta in [0, 0.1]; absent 0. Tried only when the data hold a doublet observed as two rows (or
unlabelled rows); a doublet observed as one row is shifted by the mean of its split (both members
at ``f (1 + eta M phi(b)^2 / 2)^(-1/2)``), so the fit cannot split a doublet merely to let a
single noisy row choose the nearer member. Disc level only (it does not change the brake).
"""

from __future__ import annotations

import math

import numpy as np

from .base import Effect, Parameter

__all__ = ["DiscAsymmetry", "EFFECT"]


class DiscAsymmetry(Effect):
    """The outer lumped mass (see the module docstring)."""

    rank = 4

    def applies(self, obs) -> bool:
        """Needs a doublet seen twice, or unlabelled rows that may be one."""
        if not super().applies(obs):
            return False
        d = obs.kind == "disc_mode"
        labels = [(int(k), int(l)) for k, l in zip(obs.k[d], obs.l[d]) if np.isfinite(k) and np.isfinite(l) and l > 0]
        return bool(np.any(~np.isfinite(obs.l[d]))) or len(labels) != len(set(labels))

    def disc_terms(self, ctx, x: float):
        phi2 = _outer_amplitude(ctx)
        f = np.where((ctx.disc_sign > 0) | (ctx.disc_n == 0), 1.0 / np.sqrt(1.0 + x * phi2), 1.0)
        # a doublet observed as one row keeps its mean shift: both members move together
        f = np.where(_splittable(ctx) | (ctx.disc_n == 0), f, 1.0 / np.sqrt(1.0 + 0.5 * x * phi2))
        return f, None


EFFECT = DiscAsymmetry("disc_asymmetry", "disc", Parameter("outer_mass_ratio", "1", 0.0, 0.1, 0.0),
                       ("disc_mode",), "split doublets: lumped mass at the outer radius")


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


def _outer_amplitude(ctx) -> np.ndarray:
    """M_disc phi(b)^2 of each disc mode (dimensionless): the first-order sensitivity to an outer lumped mass."""
    def build():
        p = ctx.model.plate
        R = ctx.disc_modes.radial(np.array([p.outer_radius]))[:, 0]
        psi2 = R**2 / (p.mass_per_area * p.outer_radius**2)
        mass = p.mass_per_area * math.pi * (p.outer_radius**2 - p.inner_radius**2)
        return mass * np.where(ctx.disc_n > 0, 2.0 * psi2, psi2)

    return ctx.cached("outer", build)

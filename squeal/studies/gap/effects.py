"""The library of candidate unmodelled effects: physical extensions of the base model.

Every effect has one parameter, a range, a transform (log10 for stiffnesses and ratios), and a
value meaning "absent" (the base model). Disc-level effects change the disc-mode predictions,
brake-level effects re-evaluate the projected brake with changed terms. They compose: a
second effect is evaluated on top of a fixed first one (disc factors multiply, brake term
changes are merged), which is how the second effect of a diagnosis is fitted.

Disc level (disc modal tests):

* ``hub_flexibility``: elastic inner edge, rotational stiffness k_phi (N/rad per metre of edge,
  the k_phi of :class:`~squeal.disc.InnerEdge`; translation kept rigid); absent: clamped. The
  frequencies are the base (Bessel) ones times the ratio soft/clamped of the radial finite
  elements (:mod:`squeal.studies.gap.discfreq`), tabulated on 0.25-decade steps and interpolated by a
  cubic spline in log10 k_phi (interpolation error of log f below 2e-5 on the paper's disc).
* ``transverse_shear``: a thick disc, f = f_Kirchhoff (f_Mindlin / f_Kirchhoff)^s with the
  Mindlin plate of :mod:`squeal.disc.mindlin` (shear factor pi^2/12, rotary inertia) at the same
  edge; s = 0 is Kirchhoff (absent), s = 1 Mindlin; s in [0, 2] scales the shear-and-rotary-inertia
  correction (a softer shear modulus or a thicker disc than assumed).
* ``in_plane_modes``: the in-plane (membrane) modes of the annulus
  (:class:`~squeal.disc.inplane.InPlaneDisc`, clamped in-plane inner edge) join the
  predictions, their frequencies scaled by c in [0.85, 1.15]; absent: no in-plane modes.
* ``disc_asymmetry``: a lumped mass eta M_disc at the outer radius (theta = 0), to first order
  (Rayleigh): the member of each doublet with an antinode there drops to
  ``f (1 + eta M phi(b)^2)^(-1/2)`` with ``phi(b)^2 = 2 |psi(b)|^2`` (|l| > 0; |psi(b)|^2 for
  l = 0) of the mass-normalised plate modes, the other member is unchanged: doublets split in
  proportion to the outer-edge amplitude of each mode. eta in [0, 0.1]; absent 0. Tried only when
  the data hold a doublet observed as two rows (or unlabelled rows); a doublet observed as one
  row is shifted by the mean of its split (both members at ``f (1 + eta M phi(b)^2 / 2)^(-1/2)``),
  so the fit cannot split a doublet merely to let a single noisy row choose the nearer member.

The same three disc effects act on assembly-mode and squeal rows too: there the brake's disc is
swapped and coupled again to the base brake's reduced stationary model
(:meth:`~squeal.studies.gap.model.GapModel.variant`; stationary model, contact set and reduction are
never rebuilt) and the variant projected and solved like the base brake:

* ``hub_flexibility``: the plate with ``InnerEdge(inf, k_phi)``. Its brake table (12 values of
  log10 k_phi) is spaced evenly in the change of the disc's own frequencies (radial FE, cheap):
  dense where the edge stiffness matters (1e4-1e7 N/rad on the paper's disc), sparse where the
  edge is effectively clamped or pinned; the upper bound is the clamped edge itself.
* ``transverse_shear``: the Mindlin modes with frequencies omega_K^(1-s) omega_M^s (5 values).
* ``in_plane_modes``: the plate's modes plus the in-plane modes (same k and l as the configured
  disc) at frequencies times c (7 values).

Brake level (assembly modal tests and squeal rows, on ``build_model(cfg, projected=True)``):

* ``pad_stiffness``: the ``pad_modulus`` term (Pa) times a factor in [0.3, 3] (log); absent 1.
* ``damping``: the modal damping ratio of the stationary parts through the unit-ratio terms of
  the parameter ``stationary_damping_ratio`` of the coupled system (log, 1e-4 to 0.05); absent: the configured ratio.
  Tried when the data hold squeal rows or measured decay rates (``sigma_per_s`` of assembly modes).
* ``friction_velocity_slope``: mu(v) = mu0 + mu' (v - v0), the damping term of
  :mod:`squeal.core.friction_law` with the static normal forces p A / (nodes per pad) at the row's
  line pressure; mu' in [-0.25, 0.5] s/m (on the reference brake a falling law steeper than
  about -0.15 s/m already makes the pads' tangential motion diverge: stick-slip); absent 0. Acts on squeal rows only (no sliding in a
  modal test).
* ``gyroscopic``: speed terms the paper neglects, here the centrifugal stiffening of the
  spinning disc: ``g lambda_kl Omega^2`` on each disc mode's modal stiffness, lambda_kl the
  Southwell coefficient of the plate's membrane prestress (Lame's spinning annulus held at
  the hub, first-order geometric stiffness of the Kirchhoff shapes:
  :func:`squeal.studies.gap.model.southwell_coefficients`); g = 1 is the physical value, g in [0, 3];
  absent 0. Acts on squeal rows only.

Brake-level effects are tabulated on a grid of their parameter (one projected re-evaluation
per grid value and condition, cached in the :class:`~squeal.studies.gap.model.Context`) and the
spectra interpolated linearly between grid values, each mode tracked from one grid value to
the next by an assignment on its eigenvalue (so that crossing modes keep their own growth rates).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import ParameterError, nearest
from .model import Context, Predictions
import scipy.optimize
from .discfreq import family_frequencies
from scipy.interpolate import CubicSpline
from ...disc.mindlin import MindlinPlate
from ...disc.inplane import InPlaneDisc

__all__ = ["Parameter", "Effect", "EFFECTS", "DISC_ON_BRAKE", "effect", "Evaluator"]

#: Disc-level effects that also act on assembly-mode and squeal rows (through a disc variant of the brake).
DISC_ON_BRAKE = ("hub_flexibility", "transverse_shear", "in_plane_modes")
_ALL_KINDS = ("disc_mode", "assembly_mode", "squeal")


@dataclass(frozen=True)
class Parameter:
    """One effect parameter: name, unit, bounds (in its own unit), the value meaning absent, log transform."""

    name: str
    unit: str
    low: float
    high: float
    absent: float | None
    log: bool = False

    def __post_init__(self):
        if not self.low < self.high:
            raise ParameterError(f"{self.name}: bounds must have low < high but found [{self.low}, {self.high}]")
        if self.log and self.low <= 0:
            raise ParameterError(f"{self.name}: a log parameter needs low > 0 but found {self.low}")

    def to_x(self, value: float) -> float:
        return math.log10(value) if self.log else float(value)

    def from_x(self, x: float) -> float:
        return 10.0 ** x if self.log else float(x)

    @property
    def bounds_x(self) -> tuple[float, float]:
        return self.to_x(self.low), self.to_x(self.high)


@dataclass(frozen=True)
class Effect:
    """A candidate effect (see the module docstring for each one's physics).

    Attributes
    ----------
    name : str
    level : str
        ``disc`` or ``brake``.
    parameter : Parameter
    needs : tuple of str
        Observation kinds the effect can change; it is tried only when the data hold one.
    description : str
    grid : int
        Tabulation points over the parameter range.
    brake_grid : int or None
        Brake-table points of a disc-level effect that also acts on the brake (:attr:`on_brake`).
    """

    name: str
    level: str
    parameter: Parameter
    needs: tuple
    description: str
    grid: int = 13
    brake_grid: int | None = None

    @property
    def on_brake(self) -> bool:
        """Changes the brake (assembly-mode and squeal predictions): brake-level effects and the disc effects of :data:`DISC_ON_BRAKE`."""
        return self.level == "brake" or self.name in DISC_ON_BRAKE

    @property
    def table_points(self) -> int:
        """Points of the brake table (before any override)."""
        return self.grid if self.level == "brake" else int(self.brake_grid or self.grid)

    def applies(self, obs) -> bool:
        if not any(k in self.needs for k in set(obs.kind.tolist())):
            return False
        if self.name == "disc_asymmetry":  # needs a doublet seen twice, or unlabelled rows that may be one
            d = obs.kind == "disc_mode"
            labels = [(int(k), int(l)) for k, l in zip(obs.k[d], obs.l[d]) if np.isfinite(k) and np.isfinite(l) and l > 0]
            return bool(np.any(~np.isfinite(obs.l[d]))) or len(labels) != len(set(labels))
        if self.name == "damping":  # changes decay and growth rates: needs squeal rows or measured rates
            b = obs.kind != "disc_mode"
            return bool(np.any(obs.kind == "squeal") or np.any(np.isfinite(obs.sigma_per_s[b])))
        return True

    def absent_x(self, ctx: Context) -> float | None:
        if self.name == "damping":
            return self.parameter.to_x(max(ctx.model.cfg["analysis"]["stationary_damping_ratio"], self.parameter.low))
        if self.parameter.absent is None:
            return None
        return self.parameter.to_x(min(max(self.parameter.absent, self.parameter.low), self.parameter.high))

    # ------------------------------------------------------------------ disc level
    def disc_terms(self, ctx: Context, x: float):
        """(factor per disc mode or None, extra Predictions or None) at transformed value *x*."""
        if self.name == "hub_flexibility":
            return _hub_table(ctx, self)(x), None
        if self.name == "transverse_shear":
            return _shear_ratio(ctx) ** x, None
        if self.name == "disc_asymmetry":
            phi2 = _outer_amplitude(ctx)
            f = np.where((ctx.disc_sign > 0) | (ctx.disc_n == 0), 1.0 / np.sqrt(1.0 + x * phi2), 1.0)
            # a doublet observed as one row keeps its mean shift: both members move together
            f = np.where(ctx.splittable | (ctx.disc_n == 0), f, 1.0 / np.sqrt(1.0 + 0.5 * x * phi2))
            return f, None
        if self.name == "in_plane_modes":
            base = _in_plane(ctx)
            return None, base.with_frequencies(base.frequency_hz * x)
        raise ParameterError(f"'{self.name}' is not a disc-level effect")

    # ------------------------------------------------------------------ brake level
    def brake_changes(self, ctx: Context, x: float) -> dict:
        """Changes of the brake (:meth:`squeal.studies.gap.model.GapModel.spectrum`) at transformed value *x*; ``{}``: the base brake."""
        v = self.parameter.from_x(x)
        if self.name == "hub_flexibility":  # the upper bound is the clamped edge (as in the disc table)
            return {} if x >= self.parameter.bounds_x[1] else {"disc_rotational_stiffness": v}
        if self.name == "transverse_shear":
            return {} if v == 0.0 else {"disc_shear_flexibility": v}
        if self.name == "in_plane_modes":
            return {"disc_in_plane_factor": v}
        if self.name == "pad_stiffness":
            springs = ctx.model.brake().brake.system.nominal_values
            if "pad_modulus" not in springs:
                raise ParameterError("pad_stiffness needs the reference brake's 'pad_modulus' term; the model has "
                                     f"only {sorted(springs)}")
            return {"pad_modulus": v * springs["pad_modulus"]}
        if self.name == "damping":
            return {"stationary_damping": v}
        if self.name == "friction_velocity_slope":
            return {"friction_slope": v}
        if self.name == "gyroscopic":
            return {"gyroscopic": v}
        raise ParameterError(f"'{self.name}' is not a brake-level effect")


#: The library, in the order of the issue.
EFFECTS: dict[str, Effect] = {e.name: e for e in (
    Effect("hub_flexibility", "disc", Parameter("rotational_stiffness", "N/rad", 1e3, 1e10, math.inf, log=True),
           _ALL_KINDS, "elastic inner boundary (rotational edge stiffness k_phi)", grid=29, brake_grid=12),
    Effect("transverse_shear", "disc", Parameter("shear_flexibility", "1", 0.0, 2.0, 0.0),
           _ALL_KINDS, "thick disc: Mindlin shear and rotary inertia, scaled", brake_grid=5),
    Effect("in_plane_modes", "disc", Parameter("in_plane_frequency_factor", "1", 0.85, 1.15, None),
           _ALL_KINDS, "in-plane modes of the annulus added", brake_grid=7),
    Effect("disc_asymmetry", "disc", Parameter("outer_mass_ratio", "1", 0.0, 0.1, 0.0),
           ("disc_mode",), "split doublets: lumped mass at the outer radius"),
    Effect("friction_velocity_slope", "brake", Parameter("friction_slope", "s/m", -0.25, 0.5, 0.0),
           ("squeal",), "friction coefficient depending on sliding speed, mu' (linearised)", grid=31),
    Effect("pad_stiffness", "brake", Parameter("pad_modulus_factor", "1", 0.3, 3.0, 1.0, log=True),
           ("assembly_mode", "squeal"), "friction-material modulus scaled"),
    Effect("damping", "brake", Parameter("stationary_damping_ratio", "1", 1e-4, 0.05, None, log=True),
           ("assembly_mode", "squeal"), "modal damping ratio of the stationary parts (pad material loss)", grid=9),
    Effect("gyroscopic", "brake", Parameter("southwell_scale", "1", 0.0, 3.0, 0.0),
           ("squeal",), "centrifugal stiffening of the spinning disc (speed terms), scale on the physical value", grid=7),
)}


def effect(name: str) -> Effect:
    """The library effect *name* (nearest name in the error)."""
    if name not in EFFECTS:
        raise ParameterError(f"unknown effect '{name}'{nearest(name, EFFECTS)}; valid: {list(EFFECTS)}")
    return EFFECTS[name]


# ---------------------------------------------------------------------- evaluation
class Evaluator:
    """Predictions of one effect at transformed value x, on top of fixed *background* effects.

    ``Evaluator(ctx, effect, background)(x) -> Predictions``; ``effect=None`` gives the background alone.
    *grid* overrides the number of tabulation points of a brake-level effect.
    """

    def __init__(self, ctx: Context, eff: Effect | None, background=(), grid: int | None = None):
        self.ctx, self.effect, self.background = ctx, eff, tuple(background)
        self.grid = grid  # tabulation points of a brake effect (default: the effect's own)
        factor, extras, changes = None, [], {}
        for e, x in self.background:
            if e.level == "disc" and ctx.has_disc:
                f, extra = e.disc_terms(ctx, x)
                if f is not None:
                    factor = f if factor is None else factor * f
                if extra is not None:
                    extras.append(extra)
            if e.on_brake and ctx.has_brake:
                changes.update(e.brake_changes(ctx, x))
        self._factor, self._extras, self._changes = factor, extras, changes
        self._disc_fixed = ctx.disc_predictions(factor, Predictions.concatenate(extras) if extras else None)
        self._brake_fixed = None
        self._table = None

    def brake_fixed(self):
        if self._brake_fixed is None and self.ctx.has_brake:
            self._brake_fixed = self.ctx.brake_predictions(self._changes)
        return self._brake_fixed

    def _disc_at(self, x):
        e = self.effect
        if e is None or x is None or e.level != "disc" or not self.ctx.has_disc:
            return self._disc_fixed
        f, extra = e.disc_terms(self.ctx, x)
        factor = self._factor if f is None else (f if self._factor is None else self._factor * f)
        extras = self._extras + ([extra] if extra is not None else [])
        return self.ctx.disc_predictions(factor, Predictions.concatenate(extras) if extras else None)

    def __call__(self, x: float | None = None) -> Predictions:
        e = self.effect
        if e is None or x is None:
            return Predictions.concatenate([self._disc_fixed, self.brake_fixed()])
        brake = self._brake_at(x) if e.on_brake and self.ctx.has_brake else self.brake_fixed()
        return Predictions.concatenate([self._disc_at(x), brake])

    def exact(self, x: float | None = None) -> Predictions:
        """As ``self(x)`` but brake modes solved at *x* itself (not interpolated), with their participation."""
        e = self.effect
        brake = None
        if self.ctx.has_brake:
            changes = dict(self._changes)
            if e is not None and x is not None and e.on_brake:
                changes.update(e.brake_changes(self.ctx, x))
            brake = self.ctx.brake_predictions(changes, participation=True)
        return Predictions.concatenate([self._disc_at(x), brake])

    def _brake_at(self, x: float) -> Predictions:
        if self._table is None:
            self._table = self._build_table()
        xs, parts = self._table
        x = float(np.clip(x, xs[0], xs[-1]))
        j = int(np.clip(np.searchsorted(xs, x) - 1, 0, xs.size - 2))
        t = (x - xs[j]) / (xs[j + 1] - xs[j])
        out = []
        for template, F, S in parts:
            out.append(template.with_frequencies((1 - t) * F[j] + t * F[j + 1], (1 - t) * S[j] + t * S[j + 1]))
        return Predictions.concatenate(out)

    def _build_table(self):
        e, ctx = self.effect, self.ctx
        lo, hi = e.parameter.bounds_x
        n = e.table_points if self.grid is None else max(int(self.grid), 3)
        xs = _hub_brake_grid(ctx, e, n) if e.name == "hub_flexibility" else np.linspace(lo, hi, n)
        per_x = []
        for x in xs:
            changes = dict(self._changes)
            changes.update(e.brake_changes(ctx, x))
            per_x.append([ctx.solve_condition(ci, changes) for ci in ctx.brake_conditions])
        parts = []
        for c in range(len(ctx.brake_conditions)):
            m = min(len(p[c]) for p in per_x)
            template = _truncate(per_x[0][c], m)
            F = np.array([p[c].frequency_hz[:m] for p in per_x])
            S = np.array([p[c].sigma[:m] for p in per_x])
            _track(F, S)
            parts.append((template, F, S))
        return xs, parts


def _track(F: np.ndarray, S: np.ndarray) -> None:
    """Reorder the columns of each grid row in place so that column j follows one mode along the grid.

    Consecutive rows are matched by an assignment on the eigenvalue distance
    ``|sigma_a - sigma_b| + |2 pi (f_a - f_b)|`` relative to the frequency: where two modes cross
    in frequency, each keeps its own growth rate (the frequency-sorted order would swap them).
    """
    for g in range(1, F.shape[0]):
        la = S[g - 1] + 2j * np.pi * F[g - 1]
        lb = S[g] + 2j * np.pi * F[g]
        cost = np.abs(la[:, None] - lb[None, :]) / np.maximum(np.abs(la[:, None]), 1e-300)
        _, col = scipy.optimize.linear_sum_assignment(cost)
        F[g], S[g] = F[g, col], S[g, col]


def _hub_brake_grid(ctx: Context, eff: Effect, n: int) -> np.ndarray:
    """*n* values of log10 k_phi for the brake table of ``hub_flexibility``, evenly spaced in the disc's response.

    The measure is the largest change of log f over the brake's disc modes (every family
    |l| <= ``max_nodal_diameters``, k in ``nodal_circles``; radial finite elements of
    :mod:`squeal.studies.gap.discfreq`) along a fine grid, plus 15 % of it spread uniformly over the range
    (so that where the disc hardly changes, points are still placed). The upper bound is the
    clamped edge.
    """
    def build():
        plate = ctx.model.plate
        d = ctx.model.cfg["disc"]
        lo, hi = eff.parameter.bounds_x
        fine = np.linspace(lo, hi, 4 * (n - 1) + 1)
        count = int(max(d["nodal_circles"])) + 1
        logf = np.array([np.concatenate([
            np.log(family_frequencies(plate, m, count, translational_stiffness=math.inf,
                                      rotational_stiffness=math.inf if j == fine.size - 1 else 10.0 ** x))
            for m in range(int(d["max_nodal_diameters"]) + 1)]) for j, x in enumerate(fine)])
        step = np.max(np.abs(np.diff(logf, axis=0)), axis=1)
        arc = np.concatenate([[0.0], np.cumsum(step)])
        arc = arc + 0.15 * max(arc[-1], 1e-12) * (fine - lo) / (hi - lo)
        return np.interp(np.linspace(0.0, arc[-1], n), arc, fine)

    return ctx.cached(("hub_brake_grid", n, eff.parameter.bounds_x), build)


def _truncate(p: Predictions, m: int) -> Predictions:
    return Predictions(*[getattr(p, n)[:m] for n in Predictions._FIELDS])


# ---------------------------------------------------------------------- disc tables
def _hub_table(ctx: Context, eff: Effect):
    def build():
        plate = ctx.model.plate
        lo, hi = eff.parameter.bounds_x
        xs = np.linspace(lo, hi, eff.grid)
        ns = np.unique(ctx.disc_n)
        count = int(ctx.disc_k.max()) + 1
        base = {n: family_frequencies(plate, int(n), count, translational_stiffness=math.inf,
                                      rotational_stiffness=math.inf) for n in ns}
        Y = np.empty((xs.size, ctx.disc_k.size))
        for g, x in enumerate(xs):
            kp = math.inf if g == xs.size - 1 else 10.0 ** x  # the upper bound is the clamped (absent) edge
            fam = {n: family_frequencies(plate, int(n), count, translational_stiffness=math.inf, rotational_stiffness=kp)
                   for n in ns}
            Y[g] = [np.log(fam[n][k] / base[n][k]) for k, n in zip(ctx.disc_k, ctx.disc_n)]
        spline = CubicSpline(xs, Y, axis=0)
        return lambda x: np.exp(spline(float(np.clip(x, lo, hi))))

    return ctx.cached(("hub", eff.grid, eff.parameter.bounds_x), build)


def _shear_ratio(ctx: Context) -> np.ndarray:
    def build():
        plate = MindlinPlate.from_plate(ctx.model.plate)
        count = int(ctx.disc_k.max()) + 1
        omega = {int(n): plate.family(int(n), count)[0] for n in np.unique(ctx.disc_n)}
        f = np.array([omega[int(n)][int(k)] for k, n in zip(ctx.disc_k, ctx.disc_n)]) / (2 * math.pi)
        return f / ctx.disc_f0

    return ctx.cached("shear", build)


def _outer_amplitude(ctx: Context) -> np.ndarray:
    """M_disc phi(b)^2 of each disc mode (dimensionless): the first-order sensitivity to an outer lumped mass."""
    def build():
        p = ctx.model.plate
        R = ctx.disc_modes.radial(np.array([p.outer_radius]))[:, 0]
        psi2 = R**2 / (p.mass_per_area * p.outer_radius**2)
        mass = p.mass_per_area * math.pi * (p.outer_radius**2 - p.inner_radius**2)
        return mass * np.where(ctx.disc_n > 0, 2.0 * psi2, psi2)

    return ctx.cached("outer", build)


def _in_plane(ctx: Context) -> Predictions:
    def build():
        disc = InPlaneDisc.from_plate(ctx.model.plate)
        # a mode scaled by at most 1.15 pairs within the 15 % cap only below 1.15 / 0.85 of the top observation
        top = 2 * math.pi * 1.4 * ctx.disc_fmax
        f, k, l = [], [], []
        for n in range(min(int(ctx.disc_n.max()) + 2, 30) + 1):
            count = 3
            while True:
                omega = disc.family(n, count)[0]
                if omega[-1] >= top or count >= 12:
                    break
                count += 3
            for kk, w in enumerate(omega):
                if w < top:
                    for ll in ((0,) if n == 0 else (-n, n)):
                        f.append(w / (2 * math.pi))
                        k.append(kk)
                        l.append(ll)
            if omega[0] >= top:
                break
        n = len(f)
        index = {(kk, ll): i for i, (kk, ll) in enumerate(zip(k, l))}
        partner = np.array([index.get((kk, -ll), -1) if ll != 0 else -1 for kk, ll in zip(k, l)], dtype=int)
        ll = np.abs(np.array(l, dtype=float))
        return Predictions(np.array(f, float), np.full(n, "disc_mode", dtype=object), np.full(n, np.nan), ll,
                           np.full(n, ctx.disc_condition), np.full(n, np.nan), partner, np.full(n, "in_plane", dtype=object),
                           ll, np.full(n, "disc_in_plane", dtype=object))

    return ctx.cached("in_plane", build)

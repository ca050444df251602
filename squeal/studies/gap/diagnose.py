"""Which unmodelled effect causes the gap: cross-validated fits, an information criterion, a decision.

For every candidate effect (a parameter vector x, each component transformed: log10 for stiffnesses):

1. **Residuals.** At each x the predictions are re-paired with *all* observations
   (:func:`squeal.studies.gap.pairing.pair`) and each row gets its relative error e_i (the cap c when
   unpaired) and the weighted residual r_i = e_i / max(u_i/f_i, 1e-3); an assembly-mode or squeal
   row with a measured growth or decay rate adds r_s = (sigma_pred - sigma_obs) / (0.1 |sigma_obs| + 0.5 1/s)
   when paired (its relative error (sigma_pred - sigma_obs) / max(|sigma_obs|, 1) enters the gap).
   The gap of a set is the RMS of its e_i together with, for every paired row with a measured
   rate, the frequency-equivalent growth-rate error ``r_s * max(u_i/f_i, 1e-3)``: a decay-rate
   residual of one standard deviation counts like a frequency residual of one standard
   deviation. (The raw relative rate errors are reported in the ``growth_rate`` group of
   ``where``; they are folded in for every paired row, not only for fully matched sets, so that
   before and after are always sums over the same entries.)
2. **Fit.** Bounded search of the weighted sum of squares over the fitted rows (re-pairing at
   every evaluation), the components chosen by the effect's rule (:class:`_Fitter`): one
   component on a grid of 41 values over its range, then Brent's bounded method in the bracket
   around the best grid value; two on a grid and Nelder-Mead; an effect's inner components
   (the asymmetry's splits) by linear least squares at every value of the others.
3. **Cross-validation.** K = min(5, n) folds, stratified by frequency (each block of K rows
   neighbouring in frequency dealt to the K folds in an order shuffled by *seed*); each fold is fitted on
   the other rows and its own rows' residuals are the held-out ones. The held-out gap before is
   the base model's gap (it has nothing to fit), after is the gap of the held-out residuals.
4. **Information criterion.** AICc of the full-data fit with the weighted residuals and an
   unknown variance: ``n ln(RSS/n) + 2p + 2p(p+1)/(n-p-1)``, p the components the fit uses (at
   least 1 for a one-parameter effect), against p = 0 for the base.
5. **Standard error.** From the full-data fit with the pairing held: ``cov(x) = s^2 (J^T J)^-1``
   over the components used (not at a bound), J = dr/dx by central differences,
   s^2 = RSS/(m - p) over the m rows with a residual.
6. **Verdict.** The held-out gap left by the winner (and the second effect when it beats noise
   on top of it) against the noise level (:func:`noise_level`): ``explained`` at most
   :data:`VERDICT_NOISE_FACTOR` times it, else ``partly explained`` (:func:`verdict_of`).

Decision rule: an effect *beats noise* when (a) its held-out weighted sum of squares is lower
than the base's by more than 9 (a 3-sigma chi-square change for one parameter, on rows the fit
never saw), (b) its AICc is lower than the base's by more than 2, and (c) its full-data fit is
not the absent value. (a) uses the stated uncertainties, (b) does not (unknown variance), so an
understated noise cannot make an effect win on its own. Over the eight candidates, (a) alone
lets noise through with probability <= 8 x P(chi2_1 > 9) = 2.2 %. The omnibus check "the base
model's weighted chi-square is below its 99 % quantile for all n rows" is reported
(``noise["base_consistent_with_noise"]``) but does not veto: it spreads a targeted signal over
every row, growth rates included, and so missed effects that the targeted test (a) finds on
held-out rows (virtual-rig gyroscopic cases: held-out chi-square drops 43-65 while the base's
omnibus chi-square sat below its 99 % quantile). Effects are ranked by the held-out gap after;
the winner is the best-ranked effect that beats noise, else ``none``. The second effect is fitted the same way on top of the winner: on every fold on top of the
winner's fit on that fold's training rows, and judged against the winner's held-out residuals
(its held-out gap before is the winner's held-out gap after); a winner that changes the brake,
on brake rows, is held at its full-data fit instead (new brake tables per fold would be needed;
the held-out rows then leak into its one parameter). On brake rows, a second effect that changes
the brake on top of a winner that changes it is tabulated on half the points, since its spectra
are new.
"""

from __future__ import annotations

import itertools
import math
import time
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize
import scipy.stats

from ...errors import MeasurementError, ParameterError
from .effects import EFFECTS, Effect, Evaluator, effect as get_effect
from .data import Observations, Predictions
from .model import GapModel
from .pairing import DEFAULT_CAP, SIGMA_ABS, SIGMA_REL, UNCERTAINTY_FLOOR, Pairing, gap, pair
from .report import result_json
from .where import squeal_scores, unmatched, where_groups

__all__ = ["SIGMA_REL", "Evaluation", "EffectResult", "DiagnosisResult", "diagnose", "evaluate", "verdict_of", "noise_level"]

#: Held-out weighted chi-square drop an effect must exceed (3 sigma for one parameter).
HELDOUT_CHI2_DROP = 9.0
#: AICc drop an effect must exceed (and a component added to a fit).
IC_DROP = 2.0
#: AICc drop (stated uncertainties) a component must bring to join a fit of a multi-component effect.
COMPONENT_IC_DROP = 0.0
#: A remaining held-out gap at most this many times the noise level counts as explained.
VERDICT_NOISE_FACTOR = 2.0
_GRID = 41


@dataclass(frozen=True)
class Evaluation:
    """Residuals of every observation against one set of predictions.

    Attributes
    ----------
    predictions : Predictions
    pairing : Pairing
    e : ndarray
        Relative frequency error (cap where unpaired).
    e_sigma : ndarray
        Relative growth-rate error ``(sigma_pred - sigma_obs) / max(|sigma_obs|, 1)`` of paired rows
        with a measured sigma (NaN elsewhere), as reported.
    e_sigma_gap : ndarray
        The same in frequency-equivalent units, as it enters the gap: the weighted growth-rate
        residual times the row's relative frequency uncertainty (so one standard deviation of
        decay-rate scatter counts like one standard deviation of frequency scatter).
    sq : ndarray
        Weighted squared residual per row (frequency plus growth rate).
    """

    predictions: Predictions
    pairing: Pairing
    e: np.ndarray
    e_sigma: np.ndarray
    e_sigma_gap: np.ndarray
    sq: np.ndarray


def evaluate(obs: Observations, pred: Predictions, cap: float = DEFAULT_CAP) -> Evaluation:
    """Pair and compute the residuals (see the module docstring)."""
    p = pair(obs, pred, cap=cap, eligible=pred.eligible)
    e = p.error
    es = np.full(len(obs), np.nan)
    ok = p.paired & np.isfinite(obs.sigma_per_s) & (obs.kind != "disc_mode")
    if ok.any():
        ok[ok] = np.isfinite(pred.sigma[p.partner[ok]])
    if ok.any():
        so = obs.sigma_per_s[ok]
        es[ok] = (pred.sigma[p.partner[ok]] - so) / np.maximum(np.abs(so), 1.0)
    w = 1.0 / np.maximum(obs.rel_sigma, UNCERTAINTY_FLOOR)
    rs = np.zeros(len(obs))
    if ok.any():
        rs[ok] = (pred.sigma[p.partner[ok]] - so) / (SIGMA_REL * np.abs(so) + SIGMA_ABS)
    sq = (e * w) ** 2 + rs**2
    es_gap = np.where(ok, rs / w, np.nan)
    return Evaluation(pred, p, e, es, es_gap, sq)


def gap_of(e: np.ndarray, e_sigma_gap: np.ndarray) -> float:
    """The gap of a set: RMS of the relative frequency errors and the frequency-equivalent growth-rate errors."""
    return gap(np.concatenate([e, e_sigma_gap[np.isfinite(e_sigma_gap)]]))


def _aicc(rss: float, n: int, p: int) -> float:
    rss = max(rss, 1e-300)
    corr = 2 * p * (p + 1) / (n - p - 1) if n - p - 1 > 0 else (0.0 if p == 0 else math.inf)
    return n * math.log(rss / n) + 2 * p + corr


@dataclass(frozen=True)
class EffectResult:
    """One candidate effect, fitted and judged.

    Attributes
    ----------
    name, level : str
    names, units : tuple of str
        The components of the effect's parameter vector.
    values, stderrs : tuple of float
        Full-data fit of every component and its standard error (parameter unit); stderr NaN at a
        bound or for a component the fit did not use (held at its absent value).
    xs, x_stderrs : tuple of float
        The same in the transformed coordinates (log10 for log parameters).
    logs : tuple of bool
    used : tuple of str
        The components the full-data fit uses (not at their absent values): the parameters the
        AICc counts.
    heldout_gap_before, heldout_gap_after : float
    shrink : float
        1 - after / before.
    criterion : float
        AICc(effect) - AICc(base): negative is better.
    heldout_chi2_drop : float
        Held-out weighted sum of squares, base minus effect.
    significant : bool
        Beats noise by the decision rule.
    gap_after : float
        Gap of all rows at the full-data fit.
    at_bound, at_absent : bool
        A used component at a bound of its range; no component used (the fit is the base model).
    sensitivity_share : float
        Share of the base residual's squared norm along the effect's change of the residuals
        (absent -> fitted), over rows paired in both: 1 means the effect's signature is exactly
        the residual pattern.
    fold_values : tuple of dict
        Per fold: {component: value} of the components that fold's fit used.
    note : str
        The effect's sentence on the components used (e.g. the harmonic orders an asymmetry needed).
    """

    name: str
    level: str
    names: tuple
    units: tuple
    values: tuple
    stderrs: tuple
    xs: tuple
    x_stderrs: tuple
    logs: tuple
    used: tuple
    heldout_gap_before: float
    heldout_gap_after: float
    shrink: float
    criterion: float
    heldout_chi2_drop: float
    significant: bool
    gap_after: float
    at_bound: bool
    at_absent: bool
    sensitivity_share: float
    fold_values: tuple = ()
    reason: str = ""
    note: str = ""

    def _main(self) -> int:
        return self.names.index(self.used[0]) if self.used else 0

    @property
    def parameter(self) -> str:
        """The first component used (the first component when none is)."""
        return self.names[self._main()]

    @property
    def value(self) -> float:
        return self.values[self._main()]

    @property
    def stderr(self) -> float:
        return self.stderrs[self._main()]

    @property
    def unit(self) -> str:
        return self.units[self._main()]

    @property
    def x_stderr(self) -> float:
        """Standard error of the first component used, in its transformed coordinate."""
        return self.x_stderrs[self._main()]

    @property
    def x(self) -> np.ndarray:
        """The full transformed vector of the full-data fit (what a second effect is fitted on top of)."""
        return np.array(self.xs)

    @property
    def parameters(self) -> dict:
        """{component: (value, standard error)} in the parameter's unit, of the components used (the first when none is)."""
        idx = [self.names.index(u) for u in self.used] or [0]
        return {self.names[i]: (self.values[i], self.stderrs[i]) for i in idx}

    def describe(self, stderr: bool = True) -> str:
        """The fitted components as text, e.g. ``rotational_stiffness = 2.4e+06 +- 5e+04 N/rad``."""
        out = []
        for name, (v, se) in self.parameters.items():
            u = self.units[self.names.index(name)]
            out.append(f"{name} = {v:.4g}" + (f" +- {se:.2g}" if stderr and np.isfinite(se) else "") + f" {u}")
        if not self.used:
            out = [f"{out[0]} (absent)"]
        return ", ".join(out)

    def to_json(self) -> dict:
        comps = {}
        for i, name in enumerate(self.names):
            if name not in self.used and i != (0 if not self.used else -1):
                continue
            comps[name] = {"value": self.values[i], "stderr": self.stderrs[i], "unit": self.units[i],
                           "used": name in self.used,
                           **({"log10_value": self.xs[i], "log10_stderr": self.x_stderrs[i]} if self.logs[i] else {})}
        return {
            "name": self.name, "level": self.level, "parameters": comps, "used": list(self.used),
            "absent": [n for n in self.names if n not in self.used], "note": self.note,
            "heldout_gap_before": self.heldout_gap_before, "heldout_gap_after": self.heldout_gap_after,
            "shrink": self.shrink, "criterion_delta_aicc": self.criterion, "heldout_chi2_drop": self.heldout_chi2_drop,
            "significant": self.significant, "gap_after_full_fit": self.gap_after, "at_bound": self.at_bound,
            "at_absent": self.at_absent, "sensitivity_share": self.sensitivity_share,
            "fold_values": [dict(f) for f in self.fold_values], "reason": self.reason,
        }


@dataclass(frozen=True)
class DiagnosisResult:
    """What :func:`diagnose` found (see :meth:`to_json` for the issue's JSON object).

    Attributes
    ----------
    diagnosis : str
        The winning effect's name, or ``none``.
    effects : tuple of EffectResult
        Every candidate tried, ranked by held-out gap after.
    where : dict
        ``before`` / ``after`` (the winner at its full-data fit): groups of :func:`~squeal.studies.gap.where.where_groups`.
    unmatched : dict
        ``before`` / ``after``: observations and predictions left unpaired.
    second : EffectResult or None
        The best effect fitted on top of the winner (its ``significant`` says whether it beats noise there).
    squeal : dict
        ``before`` / ``after``: squeal matches and false alarms.
    base_gap, after_gap : float
        Gap of all rows for the base model and with the winner at its full-data fit.
    noise : dict
        RMS relative uncertainty, the base model's weighted chi-square, and whether the gap exceeds noise.
    observations : Observations
    before, after : Evaluation
    info : dict
        Times (s), row and fold counts, notes.
    after_both_gap : float or None
        Held-out gap with the winner and the second effect.
    verdict : dict
        What is left of the gap (:func:`_verdict`): ``verdict`` (``explained``, ``partly explained``,
        ``unexplained`` or ``no gap``), ``remaining_gap``, ``noise_level``, ``explained_fraction``,
        ``effects`` (the winner, and the second effect when it beats noise on top of it) and
        ``carried_by`` (the groups that still carry the remaining residual).
    """

    diagnosis: str
    effects: tuple
    where: dict
    unmatched: dict
    second: EffectResult | None
    squeal: dict
    base_gap: float
    after_gap: float
    noise: dict
    observations: Observations
    before: Evaluation
    after: Evaluation
    info: dict = field(default_factory=dict)
    after_both_gap: float | None = None
    verdict: dict = field(default_factory=dict)

    @property
    def winner(self) -> EffectResult | None:
        return next((e for e in self.effects if e.name == self.diagnosis), None)

    def to_json(self) -> dict:
        return result_json(self)


def _row_sets(n: int, folds) -> list[np.ndarray]:
    """The fitted row sets: each fold's training rows, then all rows."""
    sets = []
    for test in folds:
        train = np.ones(n, dtype=bool)
        train[test] = False
        sets.append(train)
    return sets + [np.ones(n, dtype=bool)]


class _Fitter:
    """Cached evaluations of one effect on top of a background, and fits on fixed sets of rows.

    Every parameter vector's weighted sums of squares over each row set are kept (shared by all
    fits), its full :class:`Evaluation` only for the last :attr:`KEEP` vectors, so the memory
    does not grow with rows x evaluations.

    A fit chooses the components by the effect's :attr:`~squeal.studies.gap.effects.base.Effect.select`
    (all; every subset of the candidates; forward selection), the components left out held at
    their absent values, the choice by AICc over the fitted rows with the stated uncertainties
    (``chi2 + 2p + 2p(p+1)/(m-p-1)``; a larger set must lower it by more than
    :data:`COMPONENT_IC_DROP`); each set of components is fitted by a bounded search: one
    component on a grid of 41 values and Brent's method in the bracket around the best, two on
    a 15 x 15 grid and the Nelder-Mead method from its three best local minima (a simplex of one grid step), more by coordinate passes of the former.
    """

    KEEP = 8

    def __init__(self, obs, evaluator: Evaluator, eff: Effect, cap: float, row_sets=()):
        self.obs, self.ev, self.eff, self.cap = obs, evaluator, eff, cap
        self.ctx = evaluator.ctx
        self.row_sets = list(row_sets) or [np.ones(len(obs), dtype=bool)]
        self._sums: dict = {}
        self._recent: OrderedDict = OrderedDict()
        self._profile: dict = {}
        self._inner_on = False  # the effect's inner components are set (a greedy move of their own)
        self._w = 1.0 / np.maximum(obs.rel_sigma, UNCERTAINTY_FLOOR)
        self._x0 = eff.default_x(self.ctx)
        self._absent = eff.absent_vector(self.ctx)
        b = eff.bounds_x
        self._tol = 1e-3 * (b[:, 1] - b[:, 0])

    @staticmethod
    def _key(x):
        return None if x is None else tuple(round(float(v), 12) for v in np.atleast_1d(x))

    def __call__(self, x) -> Evaluation:
        key = self._key(x)
        ev = self._recent.get(key)
        if ev is None:
            ev = evaluate(self.obs, self.ev(x), self.cap)
            self._recent[key] = ev
            if len(self._recent) > self.KEEP:
                self._recent.popitem(last=False)
            self._sums.setdefault(key, [(float(ev.sq[r].sum()), int(r.sum() + np.isfinite(ev.e_sigma[r]).sum()))
                                        for r in self.row_sets])
        else:
            self._recent.move_to_end(key)
        return ev

    def _sums_of(self, x, which: int):
        key = self._key(x)
        if key not in self._sums:
            self(x)
        return self._sums[key][which]

    def _entry(self, x, which: int):
        """(weighted sum of squares, residual count, inner components used, full vector) over row set *which*.

        For an effect with inner components (:meth:`~squeal.studies.gap.effects.base.Effect.inner`)
        they are set first, from the evaluation at *x* with them absent, on the rows of the set.
        """
        if not (self.eff.profiled and self._inner_on):
            rss, m = self._sums_of(x, which)
            return rss, m, (), x
        key = (self._key(x), which)
        out = self._profile.get(key)
        if out is None:
            ev0 = self(x)
            y, inner = self.eff.inner(self.ctx, np.array(x, dtype=float), ev0, self.row_sets[which], self._w)
            rss, m = self._sums_of(y, which)
            out = self._profile[key] = (rss, m, tuple(inner), y)
        return out

    def _ssq(self, x, which: int) -> float:
        return self._entry(x, which)[0]

    def used(self, x, active) -> tuple:
        """The active components not at their absent values (indices)."""
        return tuple(i for i in active if not (np.isfinite(self._absent[i]) and abs(x[i] - self._absent[i]) < self._tol[i]))

    def _aicc(self, x, which: int, active) -> float:
        """AICc of the components chosen: with the stated uncertainties (the weighted sum of squares is a chi-square)."""
        rss, m, inner, _ = self._entry(x, which)
        p = len(self.used(x, active)) + len(inner)
        corr = 2 * p * (p + 1) / (m - p - 1) if m - p - 1 > 0 else (0.0 if p == 0 else math.inf)
        return rss + 2 * p + corr

    # ---------------------------------------------------------------- searches
    def _line(self, x, i: int, which: int, points: int = _GRID):
        """Best x over component *i* alone (the others held): grid, then Brent in the bracket."""
        lo, hi = self.eff.bounds_x[i]
        xs = np.linspace(lo, hi, max(points, self.eff.grid_points.get(i, 0)))

        def at(v):
            y = np.array(x, dtype=float)
            y[i] = v
            return y

        vals = np.array([self._ssq(at(v), which) for v in xs])
        j = int(np.argmin(vals))
        a, b = xs[max(j - 1, 0)], xs[min(j + 1, xs.size - 1)]
        res = scipy.optimize.minimize_scalar(lambda v: self._ssq(at(v), which), bounds=(a, b), method="bounded",
                                             options={"xatol": 1e-5 * (hi - lo), "maxiter": 40})
        return at(float(res.x)) if res.fun < vals[j] else at(float(xs[j]))

    def _plane(self, x, pair, which: int, points: int = 15):
        """Best x over two components: a grid, then the Nelder-Mead method (bounded) from its best local minima."""
        i, k = pair
        (li, hi_), (lk, hk) = self.eff.bounds_x[i], self.eff.bounds_x[k]

        def at(u):
            y = np.array(x, dtype=float)
            y[i], y[k] = u
            return y

        gp = self.eff.grid_points
        gi, gk = np.linspace(li, hi_, max(points, gp.get(i, 0))), np.linspace(lk, hk, max(points, gp.get(k, 0)))
        G = np.array([[self._ssq(at((a, b)), which) for b in gk] for a in gi])
        # Nelder-Mead (a simplex of one grid step) from the best point and from the two next-best local
        # minima of the grid: it follows the narrow curved valleys of correlated components (two edge
        # springs) that coordinate directions miss, and more than one valley may hold the minimum
        pad = np.pad(G, 1, constant_values=np.inf)
        local = np.ones_like(G, dtype=bool)
        for di in (-1, 0, 1):
            for dk in (-1, 0, 1):
                if di or dk:
                    local &= G <= pad[1 + di:1 + di + G.shape[0], 1 + dk:1 + dk + G.shape[1]]
        greedy = self.eff.select == "greedy"  # a forward selection's trial: the best valley only, to a chi-square of 1e-3
        order = np.argsort(np.where(local, G, np.inf), axis=None)[:1 if greedy else 3]
        starts = [(float(gi[q // gk.size]), float(gk[q % gk.size])) for q in order if np.isfinite(G.flat[q])]
        starts.append((float(x[i]), float(x[k])))  # the starting point is a candidate too
        step = np.array([(hi_ - li) / (gi.size - 1), (hk - lk) / (gk.size - 1)])
        # (its decisions step by 2 in the chi-square, not by round-off)
        tol = {"xatol": (1e-2 if greedy else 1e-4) * max(step), "fatol": 1e-3 if greedy else 1e-6, "maxfev": 80 if greedy else 400}
        best, bu = math.inf, starts[0]
        for u0 in starts:
            u0 = np.array(u0)
            simplex = np.clip(np.array([u0, u0 + [step[0], 0.0], u0 + [0.0, step[1]]]), [li, lk], [hi_, hk])
            if np.linalg.matrix_rank(simplex[1:] - simplex[0]) < 2:
                simplex = np.array([u0, u0 - [step[0], 0.0], u0 - [0.0, step[1]]])
            res = scipy.optimize.minimize(lambda u: self._ssq(at(u), which), u0, method="Nelder-Mead",
                                          bounds=[(li, hi_), (lk, hk)],
                                          options={"initial_simplex": simplex, **tol})
            for u, v in ((res.x, float(res.fun)), (u0, self._ssq(at(u0), which))):
                if v < best:
                    best, bu = v, tuple(u)
        return at(bu)

    def _fit_set(self, x, active, which: int):
        """Best x over the components *active* (the others held at their values in *x*)."""
        active = tuple(active)
        if not active:
            return np.array(x, dtype=float)
        if len(active) == 1:
            return self._line(x, active[0], which)
        if len(active) == 2:
            return self._plane(x, active, which, points=15 if self.eff.select != "greedy" else 9)
        y = np.array(x, dtype=float)
        for _ in range(2):  # coordinate passes (the greedy components act on separate modes: nearly separable)
            prev = self._ssq(y, which)
            for i in active:
                y = self._line(y, i, which, points=17)
            if prev - self._ssq(y, which) < 1e-6 * max(prev, 1e-300):
                break
        return y

    def fit(self, which: int):
        """Best (x, active components) over the row set *which* (an index into ``row_sets``)."""
        eff, x0 = self.eff, self._x0
        cands = tuple(eff.candidates(self.ctx))
        if eff.select == "all":
            return self._fit_set(x0, cands, which), cands
        if eff.select == "subsets":
            best_x, best_a, best_ic = x0, (), self._aicc(x0, which, ())
            for size in range(1, len(cands) + 1):
                for sub in itertools.combinations(cands, size):
                    x = self._fit_set(x0, sub, which)
                    ic = self._aicc(x, which, sub)
                    if ic < best_ic - (COMPONENT_IC_DROP if len(self.used(x, sub)) > len(self.used(best_x, best_a)) else 0.0):
                        best_x, best_a, best_ic = x, sub, ic
            return best_x, best_a
        # greedy: forward selection over the effect's moves (one or two components each; the inner
        # components of a profiled effect are one move of their own)
        self._inner_on = False
        x, active, ic = x0, (), self._aicc(x0, which, ())
        moves = tuple(eff.moves(self.ctx)) + ((("inner",),) if eff.profiled else ())
        while True:
            trial = []
            for move in moves:
                if move == ("inner",):
                    if self._inner_on:
                        continue
                    self._inner_on = True
                    y = self._fit_set(x, active, which)
                    trial.append((self._aicc(y, which, active), move, y))
                    self._inner_on = False
                    continue
                new = tuple(c for c in move if c not in active)
                if not new or not eff.move_allowed(move, active):
                    continue
                y = self._line(x, new[0], which, points=17) if len(new) == 1 else self._plane(x, new, which, points=9)
                trial.append((self._aicc(y, which, active + new), new, y))
            if not trial:
                break
            t_ic, new, y = min(trial, key=lambda t: t[0])
            if not t_ic < ic - COMPONENT_IC_DROP:
                break
            if new == ("inner",):
                self._inner_on = True
            else:
                active = active + new
            x = self._fit_set(y, active, which)
            ic = self._aicc(x, which, active)
        _, _, inner, full = self._entry(x, which)
        self._inner_on = False
        return np.array(full, dtype=float), active + tuple(inner)

    def stderr(self, x, used) -> np.ndarray:
        """Standard errors of the used components of x from the weighted residuals with the pairing of x held (NaN elsewhere)."""
        out = np.full(self.eff.size, math.nan)
        b = self.eff.bounds_x
        h = 1e-3 * (b[:, 1] - b[:, 0])
        free = [i for i in used if b[i, 0] <= x[i] - h[i] and x[i] + h[i] <= b[i, 1]]
        if not free:
            return out
        ev = self(x)
        w = 1.0 / np.maximum(self.obs.rel_sigma, UNCERTAINTY_FLOOR)
        p = ev.pairing.paired
        if p.sum() < 2:
            return out
        part = ev.pairing.partner[p]
        fo = self.obs.frequency_hz[p]

        def r(xx):
            pr = self.ev(xx)
            res = (pr.frequency_hz[part] / fo - 1.0) * w[p]
            sig = np.isfinite(ev.e_sigma[p])
            if sig.any():
                so = self.obs.sigma_per_s[p][sig]
                res = np.concatenate([res, (pr.sigma[part[sig]] - so) / (SIGMA_REL * np.abs(so) + SIGMA_ABS)])
            return res

        r0 = r(x)
        cols = []
        for i in free:
            up, dn = np.array(x, dtype=float), np.array(x, dtype=float)
            up[i] += h[i]
            dn[i] -= h[i]
            cols.append((r(up) - r(dn)) / (2 * h[i]))
        J = np.array(cols).T
        m = r0.size
        if m <= len(free):
            return out
        JtJ = J.T @ J
        try:
            cov = np.linalg.inv(JtJ) * float(r0 @ r0) / (m - len(free))
        except np.linalg.LinAlgError:
            return out
        d = np.diag(cov)
        for j, i in enumerate(free):
            out[i] = math.sqrt(d[j]) if d[j] > 0 else math.nan
        return out


def _folds(n: int, folds: int, seed: int, frequency=None) -> list[np.ndarray]:
    """K = min(folds, n) folds, stratified by frequency when *frequency* is given.

    Stratified: the rows in ascending frequency are cut into blocks of K neighbours and each
    block's rows are dealt to the K folds in an order shuffled by *seed*, so every fold holds rows
    from across the spectrum (a fold cannot take, say, all the low modes that carry a soft hub).
    Without *frequency*: the rows shuffled by *seed*, dealt in turn.
    """
    K = min(int(folds), n)  # folds >= 2 and n >= 3 are checked by diagnose
    rng = np.random.default_rng(seed)
    if frequency is None:
        order = rng.permutation(n)
        return [np.sort(order[i::K]) for i in range(K)]
    by_f = np.argsort(np.asarray(frequency, dtype=float), kind="stable")
    fold = np.empty(n, dtype=int)
    for start in range(0, n, K):
        block = by_f[start:start + K]
        fold[block] = rng.permutation(K)[:block.size]
    return [np.flatnonzero(fold == i) for i in range(K) if np.any(fold == i)]


def _judge(obs, fitter: _Fitter, base: Evaluation, folds, ctx, cap, fold_fitters=None, held_base=None) -> EffectResult:
    """Fit and judge one effect (see the module docstring).

    *fold_fitters*: one fitter per fold (a second effect on top of the winner's fit on that fold's
    training rows), else *fitter* for every fold. *held_base*: the held-out (e, e_sigma_gap, sq) the
    effect is judged against (the winner's, for a second effect), else the base model's residuals.
    The held-out residuals and each fold's full vector are left on *fitter* (``held``, ``fold_xs``).
    """
    eff = fitter.eff
    n = len(obs)
    held_e = np.empty(n)
    held_es = np.full(n, np.nan)
    held_sq = np.empty(n)
    fold_values = []
    fold_xs = []
    for which, test in enumerate(folds):  # the fitter's row sets: each fold's training rows, then all rows
        ff = fitter if fold_fitters is None else fold_fitters[which]
        x, active = ff.fit(which)
        vals = eff.values(x)
        fold_values.append(tuple((eff.parameters[i].name, float(vals[i])) for i in ff.used(x, active)))
        fold_xs.append(np.array(x, dtype=float))
        ev = ff(x)
        held_e[test], held_es[test], held_sq[test] = ev.e[test], ev.e_sigma_gap[test], ev.sq[test]
    fitter.held, fitter.fold_xs = (held_e, held_es, held_sq), fold_xs
    x, active = fitter.fit(len(folds))
    full = fitter(x)
    used = fitter.used(x, active)
    b = eff.bounds_x
    tol = fitter._tol
    at_bound = any(x[i] - b[i, 0] < tol[i] or b[i, 1] - x[i] < tol[i] for i in active)
    at_absent = not used
    xse = fitter.stderr(x, used)
    values = eff.values(x)
    se = np.array([(values[i] * math.log(10.0) * xse[i]) if eff.parameters[i].log else xse[i] for i in range(eff.size)])
    before = gap_of(base.e, base.e_sigma_gap) if held_base is None else gap_of(held_base[0], held_base[1])
    after = gap_of(held_e, held_es)
    m = int(n + np.isfinite(full.e_sigma).sum())
    p_used = max(len(used), 1 if eff.select == "all" else 0)
    crit = _aicc(float(full.sq.sum()), m, p_used) - _aicc(float(base.sq.sum()), int(n + np.isfinite(base.e_sigma).sum()), 0)
    drop = float((base.sq.sum() if held_base is None else held_base[2].sum()) - held_sq.sum())
    reasons = []
    if drop <= HELDOUT_CHI2_DROP:
        reasons.append(f"held-out chi-square drop {drop:.3g} <= {HELDOUT_CHI2_DROP:g}")
    if crit >= -IC_DROP:
        reasons.append(f"AICc change {crit:.3g} >= -{IC_DROP:g}")
    if at_absent:
        reasons.append("fitted at the absent value")
    both = (base.pairing.paired & full.pairing.paired)
    d = full.e[both] - base.e[both]
    eb = base.e[both]
    share = float((eb @ d) ** 2 / ((eb @ eb) * (d @ d))) if both.any() and (d @ d) > 0 and (eb @ eb) > 0 else 0.0
    names = tuple(p.name for p in eff.parameters)
    used_names = tuple(names[i] for i in used)
    return EffectResult(
        eff.name, eff.level, names, tuple(p.unit for p in eff.parameters), tuple(float(v) for v in values),
        tuple(float(v) for v in se), tuple(float(v) for v in x), tuple(float(v) for v in xse),
        tuple(p.log for p in eff.parameters), used_names,
        before, after, 1.0 - after / before if before > 0 else 0.0, crit, drop, not reasons,
        gap_of(full.e, full.e_sigma_gap), bool(at_bound), bool(at_absent), share,
        tuple(fold_values), "; ".join(reasons) if reasons else "beats noise", eff.used_note(used_names),
    )


def noise_level(obs: Observations) -> float:
    """The gap that measurement noise alone leaves: the RMS of the rows' relative uncertainties (floored as the weights are)."""
    return float(np.sqrt(np.mean(np.maximum(obs.rel_sigma, UNCERTAINTY_FLOOR) ** 2)))


def verdict_of(diagnosis: str, before: float, remaining: float, noise: float, gap_exceeds_noise: bool = True) -> dict:
    """The verdict on a gap: how much of it the diagnosed effects explain.

    Parameters
    ----------
    diagnosis : str
        The winning effect, or ``none``.
    before, remaining : float
        The held-out gap of the base model and the held-out gap left with the diagnosed effects.
    noise : float
        The gap noise alone leaves (:func:`noise_level`).
    gap_exceeds_noise : bool
        For ``none``: whether the base model's gap exceeds the noise.

    Returns
    -------
    dict
        ``verdict``: ``explained`` when what remains is at the noise level (at most
        :data:`VERDICT_NOISE_FACTOR` times it), ``partly explained`` when an effect is found but
        more remains; with ``none``: ``unexplained`` (a gap above the noise that no effect reduces)
        or ``no gap``. ``explained_fraction`` = 1 - remaining / before (0 for ``none``),
        ``remaining_gap``, ``noise_level``, ``remaining_over_noise``.
    """
    if diagnosis == "none":
        v = "unexplained" if gap_exceeds_noise else "no gap"
        remaining = before
    else:
        v = "explained" if remaining <= VERDICT_NOISE_FACTOR * noise else "partly explained"
    frac = 0.0 if diagnosis == "none" or before <= 0 else float(min(max(1.0 - remaining / before, 0.0), 1.0))
    return {"verdict": v, "remaining_gap": float(remaining), "noise_level": float(noise),
            "remaining_over_noise": float(remaining / noise) if noise > 0 else math.inf, "explained_fraction": frac}


def _verdict(obs, diagnosis, winner, second, base_gap, noise, remaining_eval) -> dict:
    """The verdict of a diagnosis (:func:`verdict_of`) with the effects it counts and where the remaining residual lies."""
    used = []
    remaining = base_gap
    if winner is not None:
        used = [winner.name]
        remaining = winner.heldout_gap_after
        if second is not None and second.significant:
            used.append(second.name)
            remaining = second.heldout_gap_after
    out = verdict_of(diagnosis, base_gap, remaining, noise_level(obs), bool(noise.get("gap_exceeds_noise")))
    out["effects"] = used
    groups = where_groups(obs, remaining_eval)
    out["carried_by"] = [
        {k: g[k] for k in ("grouping", "group", "rows", "rms_relative_error", "share_of_squared_residual", "score", "lines")}
        for g in groups if g["score"] is not None and g["grouping"] != "kind" and g["rows"] >= 2 and g["score"] > 1.5
        and g["share_of_squared_residual"] > 0.25]
    out["carried_by"].sort(key=lambda g: -g["share_of_squared_residual"])
    return out


def _chi2_consistent(obs: Observations, base: Evaluation) -> bool:
    if not obs.uncertainty_given.all():
        return False
    n = int(len(obs) + np.isfinite(base.e_sigma).sum())
    return float(base.sq.sum()) <= float(scipy.stats.chi2.ppf(0.99, n))


def diagnose(measurements, base: GapModel | None = None, effects=None, folds: int = 5, seed: int = 0, progress=None,
             cap: float = DEFAULT_CAP) -> DiagnosisResult:
    """Diagnose the sim-to-real gap of a measurement set against a base model.

    Parameters
    ----------
    measurements : MeasurementSet
        From :func:`squeal.measurements.read_measurements`.
    base : GapModel, optional
        The base model (default: the paper's model). Reuse one across calls to share its brake
        build and caches.
    effects : iterable of str, optional
        Candidate effect names (default: every library effect that the data can see).
    folds : int
        Cross-validation folds, >= 2 (K = min(folds, n)).
    seed : int
        Shuffles the rows into folds.
    progress : callable, optional
        ``progress(done, total)`` after each fitted effect.
    cap : float
        The pairing cap c.

    Returns
    -------
    DiagnosisResult
    """
    t0 = time.perf_counter()
    if isinstance(folds, bool) or not isinstance(folds, (int, np.integer)) or folds < 2:
        raise ParameterError(f"folds must be an integer >= 2 (cross-validation needs two folds) but found {folds!r}")
    base = GapModel.from_config(None) if base is None else base
    obs = base.observations(measurements)
    path = getattr(measurements, "path", "")
    if len(obs) < 3:
        raise MeasurementError(f"{path}: {len(obs)} row(s); a diagnosis needs at least 3 observations to pair")
    names = list(EFFECTS) if effects is None else list(effects)
    cands = [get_effect(nm) for nm in names]
    skipped = [e.name for e in cands if not e.applies(obs)]
    cands = [e for e in cands if e.applies(obs)]
    ctx = base.context(obs)
    t_ctx = time.perf_counter()
    base_eval = evaluate(obs, Evaluator(ctx, None).exact(), cap)
    if not base_eval.pairing.paired.any():
        raise MeasurementError(f"{path}: nothing to pair: no observation lies within {100 * cap:g} % of a predicted mode "
                               "of the base model (check the kinds and units of the rows)")
    fold_sets = _folds(len(obs), folds, seed, obs.frequency_hz)
    row_sets = _row_sets(len(obs), fold_sets)
    consistent = _chi2_consistent(obs, base_eval)
    results = []
    notes = [f"{nm}: not tried (the data hold no row it changes)" for nm in skipped] if effects is not None else []
    total = len(cands) * 2
    done = 0
    for eff in cands:
        try:
            fitter = _Fitter(obs, Evaluator(ctx, eff), eff, cap, row_sets)
            results.append((_judge(obs, fitter, base_eval, fold_sets, ctx, cap), fitter))
        except (ImportError, ParameterError) as exc:
            notes.append(f"{eff.name}: not evaluated ({exc})")
        done += 1
        if progress:
            progress(done, total)
    results.sort(key=lambda t: t[0].heldout_gap_after)
    winner = next((r for r in results if r[0].significant), None)
    diagnosis = winner[0].name if winner else "none"
    after_eval = evaluate(obs, winner[1].ev.exact(winner[0].x), cap) if winner else base_eval
    second = None
    after_both = None
    after_signatures = {}
    remaining_eval = after_eval
    if winner:
        w = winner[0]
        others = [e for e in cands if e.name != w.name]
        # the winner refitted on every fold under the second effect, unless that would need new brake
        # tables per fold (a winner that changes the brake, on brake rows): then it is held at its
        # full-data fit for every fold, which leaks the held-out rows into it (optimistic, one parameter)
        honest = not (ctx.has_brake and EFFECTS[w.name].on_brake)
        sub = []
        sub_fitters = {}
        for eff in others:
            try:
                # an effect on the brake on top of a winner on the brake needs new spectra: a coarser table
                grid = (max(5, eff.table_points // 2) if ctx.has_brake and eff.on_brake and EFFECTS[w.name].on_brake
                        else None)
                fitter = _Fitter(obs, Evaluator(ctx, eff, [(EFFECTS[w.name], w.x)], grid=grid), eff, cap, row_sets)
                fold_fitters, held = None, None
                if honest:  # each fold's second fit on top of the winner's fit on the same training rows
                    fold_fitters = [_Fitter(obs, Evaluator(ctx, eff, [(EFFECTS[w.name], xk)], grid=grid), eff, cap, row_sets)
                                    for xk in winner[1].fold_xs]
                    held = winner[1].held
                sub.append(_judge(obs, fitter, after_eval, fold_sets, ctx, cap, fold_fitters, held))
                sub_fitters[eff.name] = fitter
            except (ImportError, ParameterError) as exc:
                notes.append(f"{eff.name} on top of {w.name}: not evaluated ({exc})")
            done += 1
            if progress:
                progress(done, total)
        sub.sort(key=lambda r: r.heldout_gap_after)
        if sub:  # its heldout_gap_before is the gap with the winner at its full-data fit
            second = sub[0]
            after_both = second.heldout_gap_after
            for res in sub:
                full = sub_fitters[res.name](res.x)
                after_signatures[res.name] = (full.e - after_eval.e, full.pairing.paired & after_eval.pairing.paired)
            if second.significant:
                remaining_eval = evaluate(obs, sub_fitters[second.name].ev.exact(second.x), cap)
    if progress:
        progress(total, total)

    signatures = {}
    for res, fitter in results:
        full = fitter(res.x)
        signatures[res.name] = (full.e - base_eval.e, full.pairing.paired & base_eval.pairing.paired)
    wh = {"before": where_groups(obs, base_eval, signatures), "after": where_groups(obs, after_eval, after_signatures)}
    um = {"before": unmatched(obs, base_eval), "after": unmatched(obs, after_eval)}
    sq = {"before": squeal_scores(obs, base_eval), "after": squeal_scores(obs, after_eval)}
    noise = {
        "rms_relative_uncertainty": float(np.sqrt(np.mean(obs.rel_sigma**2))),
        "uncertainty_given_all_rows": bool(obs.uncertainty_given.all()),
        "base_weighted_chi2": float(base_eval.sq.sum()),
        "base_consistent_with_noise": bool(consistent),
        # without stated uncertainties for every row: a base gap above 3 x the RMS relative uncertainty
        "gap_exceeds_noise": bool(not consistent if obs.uncertainty_given.all()
                                  else gap_of(base_eval.e, base_eval.e_sigma_gap) > 3 * np.sqrt(np.mean(obs.rel_sigma**2))),
    }
    verdict = _verdict(obs, diagnosis, winner[0] if winner else None, second,
                       gap_of(base_eval.e, base_eval.e_sigma_gap), noise, remaining_eval)
    info = {"seconds_total": time.perf_counter() - t0, "seconds_context": t_ctx - t0, "rows": len(obs),
            "folds": len(fold_sets), "notes": notes, "brake_built": base.brake_built, "path": path, "cap": cap}
    return DiagnosisResult(diagnosis, tuple(r[0] for r in results), wh, um, second, sq,
                           gap_of(base_eval.e, base_eval.e_sigma_gap),
                           gap_of(after_eval.e, after_eval.e_sigma_gap), noise, obs, base_eval,
                           after_eval, info, after_both, verdict)

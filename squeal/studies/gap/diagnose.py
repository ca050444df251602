"""Which unmodelled effect causes the gap: cross-validated fits, an information criterion, a decision.

For every candidate effect (one parameter x, transformed: log10 for stiffnesses):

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
2. **Fit.** Bounded 1-D search: the weighted sum of squares over the fitted rows on a grid of 41
   values over the parameter range, then Brent's bounded method in the bracket around the best
   grid value (re-pairing at every evaluation).
3. **Cross-validation.** K = min(5, n) folds (rows shuffled by *seed*); each fold is fitted on
   the other rows and its own rows' residuals are the held-out ones. The held-out gap before is
   the base model's gap (it has nothing to fit), after is the gap of the held-out residuals.
4. **Information criterion.** AICc of the full-data fit with the weighted residuals and an
   unknown variance: ``n ln(RSS/n) + 2p + 2p(p+1)/(n-p-1)``, against p = 0 for the base.
5. **Standard error.** From the full-data fit with the pairing held: ``se(x) = sqrt(s^2 / J^T J)``,
   J = dr/dx by central differences, s^2 = RSS/(m - 1) over the m rows with a residual.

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
the winner is the best-ranked effect that beats noise, else ``none``. The second effect is fitted the same way on top of the winner (the winner held at its
full-data fit; on brake rows, a second effect that changes the brake on top of a winner that
changes it, on a table of half the points, since its spectra are new).
"""

from __future__ import annotations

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

__all__ = ["SIGMA_REL", "Evaluation", "EffectResult", "DiagnosisResult", "diagnose", "evaluate"]

#: Held-out weighted chi-square drop an effect must exceed (3 sigma for one parameter).
HELDOUT_CHI2_DROP = 9.0
#: AICc drop an effect must exceed.
IC_DROP = 2.0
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
    parameter, unit : str
    value, stderr : float
        Full-data fit and its standard error (parameter unit); stderr NaN at a bound.
    x, x_stderr : float
        The same in the transformed coordinate (log10 for log parameters).
    log : bool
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
    sensitivity_share : float
        Share of the base residual's squared norm along the effect's change of the residuals
        (absent -> fitted), over rows paired in both: 1 means the effect's signature is exactly
        the residual pattern.
    fold_values : tuple of float
    """

    name: str
    level: str
    parameter: str
    unit: str
    value: float
    stderr: float
    x: float
    x_stderr: float
    log: bool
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

    @property
    def parameters(self) -> dict:
        """{parameter name: (value, standard error)} in the parameter's unit."""
        return {self.parameter: (self.value, self.stderr)}

    def to_json(self) -> dict:
        return {
            "name": self.name, "level": self.level,
            "parameters": {self.parameter: {"value": self.value, "stderr": self.stderr, "unit": self.unit,
                                            **({"log10_value": self.x, "log10_stderr": self.x_stderr} if self.log else {})}},
            "heldout_gap_before": self.heldout_gap_before, "heldout_gap_after": self.heldout_gap_after,
            "shrink": self.shrink, "criterion_delta_aicc": self.criterion, "heldout_chi2_drop": self.heldout_chi2_drop,
            "significant": self.significant, "gap_after_full_fit": self.gap_after, "at_bound": self.at_bound,
            "at_absent": self.at_absent, "sensitivity_share": self.sensitivity_share,
            "fold_values": list(self.fold_values), "reason": self.reason,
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
    """Cached evaluations of one effect on top of a background, and 1-D fits on fixed sets of rows.

    Every parameter value's weighted sums of squares over each row set are kept (the grid is
    shared by all fits), its full :class:`Evaluation` only for the last :attr:`KEEP` values, so the
    memory does not grow with rows x evaluations.
    """

    KEEP = 8

    def __init__(self, obs, evaluator: Evaluator, eff: Effect | None, cap: float, row_sets=()):
        self.obs, self.ev, self.eff, self.cap = obs, evaluator, eff, cap
        self.row_sets = list(row_sets) or [np.ones(len(obs), dtype=bool)]
        self._sums: dict = {}
        self._recent: OrderedDict = OrderedDict()

    def __call__(self, x: float | None) -> Evaluation:
        key = None if x is None else round(float(x), 12)
        ev = self._recent.get(key)
        if ev is None:
            ev = evaluate(self.obs, self.ev(x), self.cap)
            self._recent[key] = ev
            if len(self._recent) > self.KEEP:
                self._recent.popitem(last=False)
            self._sums.setdefault(key, [float(ev.sq[r].sum()) for r in self.row_sets])
        else:
            self._recent.move_to_end(key)
        return ev

    def _ssq(self, x: float, which: int) -> float:
        key = round(float(x), 12)
        if key not in self._sums:
            self(x)
        return self._sums[key][which]

    def fit(self, which: int) -> float:
        """Best x over the row set *which* (an index into ``row_sets``)."""
        lo, hi = self.eff.parameter.bounds_x
        xs = np.linspace(lo, hi, _GRID)
        s = np.array([self._ssq(x, which) for x in xs])
        j = int(np.argmin(s))
        a, b = xs[max(j - 1, 0)], xs[min(j + 1, xs.size - 1)]
        res = scipy.optimize.minimize_scalar(lambda x: self._ssq(x, which), bounds=(a, b), method="bounded",
                                             options={"xatol": 1e-5 * (hi - lo), "maxiter": 40})
        return float(res.x) if res.fun < s[j] else float(xs[j])

    def stderr(self, x: float) -> float:
        """Standard error of x from the weighted residuals with the pairing of x held."""
        lo, hi = self.eff.parameter.bounds_x
        h = 1e-3 * (hi - lo)
        if x - h < lo or x + h > hi:
            return math.nan
        ev = self(x)
        w = 1.0 / np.maximum(self.obs.rel_sigma, UNCERTAINTY_FLOOR)
        p = ev.pairing.paired
        if p.sum() < 2:
            return math.nan
        part = ev.pairing.partner[p]
        fo = self.obs.frequency_hz[p]

        def r(xx):
            pr = self.ev(xx)
            out = (pr.frequency_hz[part] / fo - 1.0) * w[p]
            sig = np.isfinite(ev.e_sigma[p])
            if sig.any():
                so = self.obs.sigma_per_s[p][sig]
                out = np.concatenate([out, (pr.sigma[part[sig]] - so) / (SIGMA_REL * np.abs(so) + SIGMA_ABS)])
            return out

        r0 = r(x)
        J = (r(x + h) - r(x - h)) / (2 * h)
        jj = float(J @ J)
        m = r0.size
        if jj <= 0 or m < 2:
            return math.nan
        s2 = float(r0 @ r0) / (m - 1)
        return math.sqrt(s2 / jj)


def _folds(n: int, folds: int, seed: int) -> list[np.ndarray]:
    K = min(int(folds), n)  # folds >= 2 and n >= 3 are checked by diagnose
    order = np.random.default_rng(seed).permutation(n)
    return [np.sort(order[i::K]) for i in range(K)]


def _judge(obs, fitter: _Fitter, base: Evaluation, folds, ctx, cap) -> EffectResult:
    eff = fitter.eff
    n = len(obs)
    held_e = np.empty(n)
    held_es = np.full(n, np.nan)
    held_sq = np.empty(n)
    held_paired = np.zeros(n, dtype=bool)
    fold_values = []
    for which, test in enumerate(folds):  # the fitter's row sets: each fold's training rows, then all rows
        x = fitter.fit(which)
        fold_values.append(eff.parameter.from_x(x))
        ev = fitter(x)
        held_e[test], held_es[test], held_sq[test] = ev.e[test], ev.e_sigma_gap[test], ev.sq[test]
        held_paired[test] = ev.pairing.paired[test]
    x = fitter.fit(len(folds))
    full = fitter(x)
    lo, hi = eff.parameter.bounds_x
    tol = 1e-3 * (hi - lo)
    at_bound = x - lo < tol or hi - x < tol
    ax = eff.absent_x(ctx)
    at_absent = ax is not None and abs(x - ax) < tol
    xse = math.nan if at_bound else fitter.stderr(x)
    value = eff.parameter.from_x(x)
    se = (value * math.log(10.0) * xse) if eff.parameter.log else xse
    before = gap_of(base.e, base.e_sigma_gap)
    after = gap_of(held_e, held_es)
    m = int(n + np.isfinite(full.e_sigma).sum())
    crit = _aicc(float(full.sq.sum()), m, 1) - _aicc(float(base.sq.sum()), int(n + np.isfinite(base.e_sigma).sum()), 0)
    drop = float(base.sq.sum() - held_sq.sum())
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
    return EffectResult(
        eff.name, eff.level, eff.parameter.name, eff.parameter.unit, value, se, x, xse, eff.parameter.log,
        before, after, 1.0 - after / before if before > 0 else 0.0, crit, drop, not reasons,
        gap_of(full.e, full.e_sigma_gap), bool(at_bound), bool(at_absent), share,
        tuple(fold_values), "; ".join(reasons) if reasons else "beats noise",
    )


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
    fold_sets = _folds(len(obs), folds, seed)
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
    if winner:
        w = winner[0]
        others = [e for e in cands if e.name != w.name]
        sub = []
        for eff in others:
            try:
                # an effect on the brake on top of a winner on the brake needs new spectra: a coarser table
                grid = (max(5, eff.table_points // 2) if ctx.has_brake and eff.on_brake and EFFECTS[w.name].on_brake
                        else None)
                fitter = _Fitter(obs, Evaluator(ctx, eff, [(EFFECTS[w.name], w.x)], grid=grid), eff, cap, row_sets)
                sub.append(_judge(obs, fitter, after_eval, fold_sets, ctx, cap))
            except (ImportError, ParameterError) as exc:
                notes.append(f"{eff.name} on top of {w.name}: not evaluated ({exc})")
            done += 1
            if progress:
                progress(done, total)
        sub.sort(key=lambda r: r.heldout_gap_after)
        if sub:  # its heldout_gap_before is the gap with the winner at its full-data fit
            second = sub[0]
            after_both = second.heldout_gap_after
    if progress:
        progress(total, total)

    signatures = {}
    for res, fitter in results:
        full = fitter(res.x)
        signatures[res.name] = (full.e - base_eval.e, full.pairing.paired & base_eval.pairing.paired)
    wh = {"before": where_groups(obs, base_eval, signatures), "after": where_groups(obs, after_eval)}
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
    info = {"seconds_total": time.perf_counter() - t0, "seconds_context": t_ctx - t0, "rows": len(obs),
            "folds": len(fold_sets), "notes": notes, "brake_built": base.brake_built, "path": path, "cap": cap}
    return DiagnosisResult(diagnosis, tuple(r[0] for r in results), wh, um, second, sq,
                           gap_of(base_eval.e, base_eval.e_sigma_gap),
                           gap_of(after_eval.e, after_eval.e_sigma_gap), noise, obs, base_eval,
                           after_eval, info, after_both)

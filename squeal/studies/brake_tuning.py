"""Tuning the uncertain interface stiffnesses to observed squeal bands (paper section 5, step 8).

The paper tunes the Table III parameters until its predictions match test data. We search the
stiffnesses (log scale, within given ranges) for the unstable frequencies near zero speed to lie
in target bands: by default Table IV's experimental squeal bands plus the 200 Hz the paper says
its predictions sit above them. Cost of a candidate::

    sum over bands (distance from the band to the nearest unstable frequency / 100 Hz)^2
    + false_alarm_weight * (unstable modes in the 1-6 kHz squeal range farther than 300 Hz from every band)

with each band's term capped at (1000 Hz / 100 Hz)^2. Candidates are scored on the projected
fast path (a scrambled Sobol sample, then a coordinate search around the best); the winner is
re-solved with the full solve, and that is what is reported.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from scipy.stats import qmc

__all__ = ["TABLE3_SPRINGS", "MAX_SAMPLES", "BandTarget", "TuningResult", "band_report", "tune_springs"]

#: The interface stiffnesses of Table III (with the friction-layer factor), where a model has them.
#: Most quasi-random candidates of :func:`tune_springs`: the Sobol' design is drawn whole
#: (2^20 points x 8 stiffnesses: 64 MB), and at the re-evaluation time of a projected solve
#: (README, "Performance") that is hours already.
MAX_SAMPLES = 1 << 20

TABLE3_SPRINGS = (
    "friction_layer_factor", "brake_fluid", "piston_backplate_z", "piston_backplate_theta",
    "trailing_abutment_theta", "leading_abutment_theta", "leading_abutment_r", "guide_pin_z",
)


@dataclass(frozen=True)
class BandTarget:
    low_hz: float
    high_hz: float
    label: str = ""


@dataclass(frozen=True)
class TuningResult:
    """Best stiffnesses found, with the band-by-band outcome of the full solve there."""

    springs: dict
    cost: float
    bands: list
    unstable_hz: np.ndarray
    evaluations: int
    default_bands: list
    default_cost: float


def band_report(unstable_hz, targets, tolerance_hz: float = 100.0) -> list[dict]:
    """For each target band, the nearest unstable frequency, its distance and hit/miss."""
    f = np.asarray(unstable_hz, dtype=float)
    out = []
    for t in targets:
        if f.size:
            d = np.where(f < t.low_hz, t.low_hz - f, np.where(f > t.high_hz, f - t.high_hz, 0.0))
            i = int(np.argmin(d))
            out.append({"band": [t.low_hz, t.high_hz], "label": t.label, "nearest_unstable_hz": float(f[i]),
                        "distance_hz": float(d[i]), "hit": bool(d[i] <= tolerance_hz)})
        else:
            out.append({"band": [t.low_hz, t.high_hz], "label": t.label, "nearest_unstable_hz": None,
                        "distance_hz": math.inf, "hit": False})
    return out


def _cost(unstable_hz, targets, false_alarm_weight: float) -> float:
    rep = band_report(unstable_hz, targets)
    c = sum(min(r["distance_hz"] / 100.0, 10.0) ** 2 for r in rep)
    f = np.asarray(unstable_hz)
    far = [x for x in f if 1000 <= x <= 6000 and all(x < t.low_hz - 300 or x > t.high_hz + 300 for t in targets)]
    return c + false_alarm_weight * len(far)


def tune_springs(
    solve_unstable: Callable[[dict], np.ndarray],
    defaults: Mapping[str, float],
    targets,
    *,
    decades: float = 1.0,
    factor_range=(0.3, 3.0),
    samples: int = 256,
    refine_rounds: int = 2,
    false_alarm_weight: float = 0.25,
    seed: int = 0,
    verify: Callable[[dict], np.ndarray] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> TuningResult:
    """Search stiffnesses so that unstable frequencies fall in *targets*.

    Parameters
    ----------
    solve_unstable : callable
        ``solve_unstable(springs) -> unstable frequencies (Hz)`` (the fast path).
    defaults : mapping
        The stiffnesses to tune with their starting values (N/m, N m/rad; the friction-layer
        factor dimensionless).
    decades : float
        Each stiffness ranges over default x 10^(+-decades).
    factor_range : (low, high)
        Range of ``friction_layer_factor``.
    verify : callable, optional
        Full solve of the winner (default: *solve_unstable*).
    """
    names = list(defaults)
    if not names:
        raise ParameterError("tune_springs: no stiffness to tune")
    if isinstance(samples, bool) or int(samples) != samples or not 1 <= samples <= MAX_SAMPLES:
        raise ParameterError(f"tune_springs: samples must be an integer in [1, {MAX_SAMPLES}] but found {samples!r}")
    lo, hi = [], []
    for n in names:
        v = float(defaults[n])
        if v <= 0:
            raise ParameterError(f"tune_springs: default of '{n}' must be > 0 but found {v}")
        if n == "friction_layer_factor":
            lo.append(math.log10(factor_range[0]))
            hi.append(math.log10(factor_range[1]))
        else:
            lo.append(math.log10(v) - decades)
            hi.append(math.log10(v) + decades)
    lo, hi = np.array(lo), np.array(hi)
    total = 2 ** max(int(math.ceil(math.log2(max(samples, 2)))), 1) + refine_rounds * 2 * len(names) * 2 + 2
    count = [0]

    def evaluate(x):
        springs = {n: 10.0 ** xi for n, xi in zip(names, x)}
        c = _cost(solve_unstable(springs), targets, false_alarm_weight)
        count[0] += 1
        if progress:
            progress(count[0], total)
        return c

    x0 = np.log10([float(defaults[n]) for n in names])
    best_x, best_c = x0, evaluate(x0)
    m = max(int(math.ceil(math.log2(max(samples, 2)))), 1)  # Sobol' balance needs a power of 2
    pts = qmc.scale(qmc.Sobol(len(names), scramble=True, seed=seed).random_base2(m), lo, hi)
    for x in pts:
        c = evaluate(x)
        if c < best_c:
            best_x, best_c = x, c
    step = 0.25 * (hi - lo)
    for _ in range(refine_rounds):
        for i in range(len(names)):
            for sgn in (1, -1):
                x = best_x.copy()
                x[i] = np.clip(x[i] + sgn * step[i], lo[i], hi[i])
                c = evaluate(x)
                if c < best_c:
                    best_x, best_c = x, c
        step = step / 2
    springs = {n: float(10.0 ** xi) for n, xi in zip(names, best_x)}
    check = verify or solve_unstable
    u = np.sort(np.asarray(check(springs)))
    u0 = np.sort(np.asarray(check(dict(defaults))))
    return TuningResult(springs, _cost(u, targets, false_alarm_weight), band_report(u, targets), u, count[0],
                        band_report(u0, targets), _cost(u0, targets, false_alarm_weight))

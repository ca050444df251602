"""The result of a propensity run: probabilities per band with intervals, noise-index distributions,
Table IV comparison, Sobol' indices, JSON and PNG output.

Probability of squeal in a band: the fraction of samples with at least one unstable mode
(sigma > 0) whose frequency lies in the band, over the independent rows of the design (all rows,
or Saltelli's base rows A and B; see :mod:`squeal.studies.propensity.spec`), failed samples excluded
(and counted in ``failures``). A run with failed samples is *incomplete*: the evaluated samples
are no random sample of the inputs, so :meth:`PropensityResult.summary` withholds the statistics
and the JSON says ``"complete": false`` (``squeal propensity`` then exits with status 2; resume
the run to try the failed samples again). The interval is Clopper-Pearson (exact binomial, conservative) at
``spec.confidence``.

Sobol' indices (SALib, first order S1 and total ST, bootstrap intervals) are computed for the
largest noise index in the report band (a continuous measure of squeal propensity) and for the
indicator of each band. A Saltelli block with a failed row is left out whole, so the estimator
keeps its structure; an output without variance (never or always unstable) has no indices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...errors import ParameterError
from ...io import to_jsonable, write_json
from .spec import Design, PropensitySpec
from scipy.stats import binomtest
from .plots import plot_result

__all__ = ["PropensityResult", "summarise", "binomial_interval", "sobol_indices"]


def binomial_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Clopper-Pearson interval of a proportion k / n (NaN, NaN for n = 0)."""
    if n == 0:
        return math.nan, math.nan
    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="exact")
    return float(ci.low), float(ci.high)


def _probability(hit: np.ndarray, rows: np.ndarray, confidence: float) -> dict:
    k, n = int(hit[rows].sum()), int(rows.size)
    lo, hi = binomial_interval(k, n, confidence)
    return {"samples": n, "unstable": k, "probability": k / n if n else math.nan, "ci_low": lo, "ci_high": hi}


def sobol_indices(spec: PropensitySpec, des: Design, y: np.ndarray, ok: np.ndarray, seed: int = 0) -> dict | None:
    """S1, ST and their intervals per input for the output *y* (n_rows,) of a Saltelli design."""
    from SALib.analyze import sobol as sa

    d = len(spec.inputs)
    step = d + 2
    good = (ok & np.isfinite(y)).reshape(des.n_base, step).all(axis=1)
    blocks = np.flatnonzero(good)
    out = {"blocks_used": int(blocks.size), "blocks_total": int(des.n_base)}
    if blocks.size < 2:
        return {**out, "note": "fewer than 2 complete Saltelli blocks"}
    Y = y.reshape(des.n_base, step)[blocks].ravel()
    if float(np.var(Y)) <= 1e-300:
        return {**out, "note": "output has no variance"}
    problem = {"num_vars": d, "names": list(spec.names), "bounds": [[0.0, 1.0]] * d}
    r = sa.analyze(problem, Y, calc_second_order=False, conf_level=spec.confidence, seed=int(seed))
    out["indices"] = {n: {"S1": float(r["S1"][j]), "S1_conf": float(r["S1_conf"][j]),
                          "ST": float(r["ST"][j]), "ST_conf": float(r["ST_conf"][j])} for j, n in enumerate(spec.names)}
    return out


@dataclass(frozen=True)
class PropensityResult:
    """Squeal propensity of a Monte Carlo run.

    Attributes
    ----------
    spec : PropensitySpec
    design : Design
        The rows and their input values (``design.values``, (n_rows, d), SI units).
    ok : ndarray of bool (n_rows,)
        Evaluated successfully (False: failed after the retries, see *failures*).
    attempts : ndarray of int (n_rows,)
    max_sigma : ndarray (n_rows,)
        Largest real part in the report band (1/s); NaN where failed.
    max_noise_index : ndarray (n_rows,)
        Largest noise index in the report band; NaN where failed.
    hit : ndarray of bool (n_rows, n_bands)
        At least one unstable mode in the band.
    band_noise_index : ndarray (n_rows, n_bands)
        Largest noise index of the unstable modes in the band (NaN: none).
    unstable : tuple of ndarray (k, 3)
        Per row: [frequency_hz, sigma_per_s, noise_index] of its unstable modes.
    failures : tuple of dict
        index, attempts, error, inputs of every failed sample.
    bands : tuple of dict
        Per band: low_hz, high_hz, label, samples, unstable, probability, ci_low, ci_high
        (base rows) and probability_all_rows; with Table IV, level_db.
    any_band, outside_bands : dict
        The same for "an unstable mode in the report band" and "... outside every band".
    noise_index : dict
        Quantiles of the noise index: overall maximum and per band (of the unstable samples).
    sobol : dict or None
        output name -> :func:`sobol_indices` (``max_noise_index`` and each band label).
    """

    spec: PropensitySpec
    design: Design
    n_samples: int
    seed: int
    run_hash: str
    ok: np.ndarray
    attempts: np.ndarray
    max_sigma: np.ndarray
    max_noise_index: np.ndarray
    hit: np.ndarray
    band_noise_index: np.ndarray
    unstable: tuple
    failures: tuple
    bands: tuple
    any_band: dict
    outside_bands: dict
    noise_index: dict
    sobol: dict | None = None
    executor: str = ""
    seconds: dict = field(default_factory=dict)
    resumed: int = 0

    def __post_init__(self):
        n, nb = self.design.n_rows, len(self.spec.bands_hz)
        for name, shape in (("ok", (n,)), ("attempts", (n,)), ("max_sigma", (n,)), ("max_noise_index", (n,)),
                            ("hit", (n, nb)), ("band_noise_index", (n, nb))):
            if np.shape(getattr(self, name)) != shape:
                raise ParameterError(f"PropensityResult.{name}: expected {shape} but found {np.shape(getattr(self, name))}")
        if len(self.unstable) != n:
            raise ParameterError(f"PropensityResult.unstable: expected {n} rows but found {len(self.unstable)}")

    @property
    def complete(self) -> bool:
        """Every sample was evaluated. Otherwise the probabilities are over the evaluated samples
        only, which are no random sample of the inputs (failures cluster where the model is
        singular or the solver struggles), so :meth:`summary` withholds them."""
        return not self.failures

    @property
    def probabilities(self) -> np.ndarray:
        """P(at least one unstable mode) per band (base rows)."""
        return np.array([b["probability"] for b in self.bands])

    def to_dict(self, samples: bool = False) -> dict:
        d = {"hash": self.run_hash, "design": self.design.kind, "rows": self.design.n_rows,
             "n_base": self.design.n_base, "samples_requested": self.n_samples, "seed": self.seed,
             "evaluated": int(self.ok.sum()), "failed": len(self.failures), "complete": self.complete,
             "resumed": self.resumed,
             "executor": self.executor, "seconds": self.seconds, "spec": self.spec.to_dict(),
             "bands": list(self.bands), "any_band": self.any_band, "outside_bands": self.outside_bands,
             "noise_index": self.noise_index, "sobol": self.sobol, "failures": list(self.failures)}
        if samples:
            d["samples"] = [{"inputs": dict(zip(self.spec.names, self.design.values[i])), "ok": bool(self.ok[i]),
                             "unstable": self.unstable[i]} for i in range(self.design.n_rows)]
        return to_jsonable(d)

    def write_json(self, path) -> Path:
        return write_json(path, self.to_dict())

    def summary(self) -> str:
        """The text report of ``squeal propensity``."""
        s = self.spec
        conf = f"{100 * s.confidence:g} %"
        lines = [f"{self.design.kind} design: {self.design.n_rows} evaluations"
                 + (f" (Saltelli, {self.design.n_base} base x {len(s.inputs) + 2}; probabilities from the "
                    f"{2 * self.design.n_base} base rows)" if self.design.n_base else "")
                 + f", {int(self.ok.sum())} evaluated, {len(self.failures)} failed"
                 + (f", {self.resumed} from the resumed file" if self.resumed else "")
                 + (f"; {self.executor}, {self.seconds.get('evaluation', 0):.1f} s" if self.executor else "")]
        lines.append("inputs: " + "; ".join(f"{d.name} {d.kind}({', '.join(f'{k} {v:g}' for k, v in d.to_dict().items() if k != 'distribution' and v is not None)})"
                                          for d in s.inputs))
        if not self.complete:
            lines.append(f"\nINCOMPLETE: {len(self.failures)} of {self.design.n_rows} samples failed; no probabilities, "
                         "noise-index quantiles or Sobol' indices are reported (the evaluated samples are no random "
                         "sample of the inputs). Fix the cause and continue the run: failed samples are tried again.")
            lines += [f"failed sample {f['index']} after {f['attempts']} attempts: {f['error']}" for f in self.failures]
            return "\n".join(lines)
        lines.append(f"\nP(at least one unstable mode) per band, {conf} Clopper-Pearson interval"
                     + (f"; Table IV bands + {s.shift_hz:g} Hz (squeal was observed in each)" if s.table4 else "") + ":")
        lines.append(f"{'band':>16} {'P':>7} {'interval':>17} {'unstable/n':>11} {'alpha p50':>10} {'alpha p95':>10}"
                     + ("  Table IV level" if s.table4 else ""))
        for b, q in zip(self.bands, self.noise_index["bands"]):
            lines.append(f"{b['label']:>16} {b['probability']:>7.3f} [{b['ci_low']:.3f}, {b['ci_high']:.3f}]"
                         f" {b['unstable']:>5}/{b['samples']:<5} {_fmt(q['p50']):>10} {_fmt(q['p95']):>10}"
                         + (f"  {b['level_db']:g} dB" if "level_db" in b else ""))
        for name, b in (("any mode in the report band", self.any_band), ("outside every band", self.outside_bands)):
            lines.append(f"{name:>28}: P {b['probability']:.3f} [{b['ci_low']:.3f}, {b['ci_high']:.3f}]")
        q = self.noise_index["max"]
        lines.append(f"largest noise index per sample: p5 {_fmt(q['p5'])}, p50 {_fmt(q['p50'])}, p95 {_fmt(q['p95'])}")
        if self.sobol:
            lines.append(f"\nSobol' indices (S1 first order, ST total, +- {conf} bootstrap half-width):")
            for out, r in self.sobol.items():
                if "indices" not in r:
                    lines.append(f"  {out}: {r.get('note', 'not computed')}")
                    continue
                lines.append(f"  {out} ({r['blocks_used']}/{r['blocks_total']} blocks):")
                for n, v in r["indices"].items():
                    lines.append(f"    {n:<26} S1 {v['S1']:7.3f} +- {v['S1_conf']:.3f}   ST {v['ST']:7.3f} +- {v['ST_conf']:.3f}")
        for f in self.failures:
            lines.append(f"failed sample {f['index']} after {f['attempts']} attempts: {f['error']}")
        return "\n".join(lines)

    def plot(self, folder) -> list[Path]:
        """PNG figures in *folder*: probabilities, noise-index distributions, Sobol' indices."""
        return plot_result(self, Path(folder))


def _fmt(v) -> str:
    return "-" if v is None or not np.isfinite(v) else f"{v:.3g}"


def _quantiles(x: np.ndarray) -> dict:
    x = x[np.isfinite(x)]
    if not x.size:
        return {"count": 0, "p5": math.nan, "p50": math.nan, "p95": math.nan, "max": math.nan}
    p = np.percentile(x, [5, 50, 95])
    return {"count": int(x.size), "p5": float(p[0]), "p50": float(p[1]), "p95": float(p[2]), "max": float(x.max())}


def summarise(spec: PropensitySpec, des: Design, records: dict, *, n_samples: int, seed: int, run_hash: str,
              executor: str = "", seconds=None, resumed: int = 0) -> PropensityResult:
    """The :class:`PropensityResult` of the per-sample *records* ({index: JSON-lines record})."""
    n, nb = des.n_rows, len(spec.bands_hz)
    missing = [i for i in range(n) if i not in records]
    if missing:
        raise ParameterError(f"summarise: {len(missing)} rows have no record (first {missing[:5]})")
    ok = np.array([records[i]["status"] == "ok" for i in range(n)])
    attempts = np.array([int(records[i].get("attempts", 1)) for i in range(n)])
    nan = lambda v: math.nan if v is None else float(v)  # noqa: E731
    max_sigma = np.array([nan(records[i].get("max_sigma_per_s")) if ok[i] else math.nan for i in range(n)])
    max_alpha = np.array([nan(records[i].get("max_noise_index")) if ok[i] else math.nan for i in range(n)])
    unstable = tuple(np.asarray(records[i].get("unstable", []) if ok[i] else [], dtype=float).reshape(-1, 3)
                     for i in range(n))
    bands = np.array(spec.bands_hz, dtype=float).reshape(nb, 2)
    hit = np.zeros((n, nb), dtype=bool)
    band_alpha = np.full((n, nb), math.nan)
    outside = np.zeros(n, dtype=bool)
    for i, u in enumerate(unstable):
        if not u.size:
            continue
        inside = (u[:, 0][:, None] >= bands[:, 0]) & (u[:, 0][:, None] <= bands[:, 1])  # (k, nb)
        hit[i] = inside.any(axis=0)
        for j in np.flatnonzero(hit[i]):
            band_alpha[i, j] = u[inside[:, j], 2].max()
        outside[i] = bool((~inside.any(axis=1)).any())
    any_unstable = np.array([u.size > 0 for u in unstable])
    base = np.intersect1d(des.base_rows, np.flatnonzero(ok))
    okrows = np.flatnonzero(ok)
    band_rows = []
    for j, ((lo, hi), label) in enumerate(zip(spec.bands_hz, spec.band_labels)):
        b = {"low_hz": lo, "high_hz": hi, "label": label, **_probability(hit[:, j], base, spec.confidence),
             "probability_all_rows": float(hit[okrows, j].mean()) if okrows.size else math.nan}
        if spec.table4 and j < len(spec.levels_db):
            b["level_db"] = spec.levels_db[j]
        band_rows.append(b)
    noise = {"max": _quantiles(max_alpha[ok]), "bands": [_quantiles(band_alpha[ok, j]) for j in range(nb)]}
    sob = None
    if des.kind == "saltelli":
        sob = {"max_noise_index": sobol_indices(spec, des, max_alpha, ok, seed)}
        for j, label in enumerate(spec.band_labels):
            sob[label] = sobol_indices(spec, des, hit[:, j].astype(float), ok, seed)
    failures = tuple({"index": i, "attempts": int(records[i].get("attempts", 0)), "error": records[i].get("error", ""),
                      "inputs": records[i].get("inputs", {})} for i in range(n) if not ok[i])
    return PropensityResult(spec, des, n_samples, seed, run_hash, ok, attempts, max_sigma, max_alpha, hit, band_alpha,
                            unstable, failures, tuple(band_rows), _probability(any_unstable, base, spec.confidence),
                            _probability(outside, base, spec.confidence), noise, sob, executor, dict(seconds or {}),
                            resumed)

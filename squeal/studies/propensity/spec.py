"""What a propensity run samples: input distributions, the design (random, low-discrepancy, Saltelli), bands.

Distributions map a unit-uniform number to a value by the inverse CDF (``ppf``), so the same
code turns a pseudo-random, a scrambled Sobol' / Halton or a Saltelli design in ``[0, 1)^d`` into
input values. Truncation to ``[low, high]`` is exact: ``u -> F^-1(F(low) + u (F(high) - F(low)))``.

Design and Sobol' indices
-------------------------
Without Sobol' indices, the rows of the design are the Monte Carlo sample (``random``: numpy's
PCG64 from the seed; ``sobol`` / ``halton``: scrambled ``scipy.stats.qmc`` sequences from the
seed). With Sobol' indices the sample set *is* the Saltelli design of SALib
(``SALib.sample.sobol.sample``, first-order and total indices, scrambled Sobol' base): ``n_base``
blocks of ``d + 2`` rows ``A_j, AB_j^1 .. AB_j^d, B_j``. Every row has the input distribution
(AB rows take their columns from the independent A and B), so all rows are used for the
noise-index distributions and an all-rows point estimate, but rows of a block share values and
are not independent. The probabilities and their binomial confidence intervals are therefore
computed from the ``2 n_base`` base rows A and B only (mutually independent draws), which keeps
the interval honest; ``--samples N`` is the evaluation budget and ``n_base`` the largest power
of two with ``n_base (d + 2) <= N`` (Sobol' balance needs powers of two). A plain ``sobol`` design
of N not a power of two takes the first N points of the scrambled sequence (its balance is best
at powers of two).
"""

from __future__ import annotations

import hashlib
import json
import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ...distributions import (ALLOWED_LOW, DISTRIBUTIONS, FIXED_INPUTS, SAMPLINGS, Distribution, check_bands,
                             check_inputs, check_support)
from ...errors import ConfigError, ParameterError, nearest
from ...paper import table4_bands
from ...model.config import declared_springs
from scipy.stats import qmc

__all__ = ["Distribution", "PropensitySpec", "Design", "DISTRIBUTIONS", "SAMPLINGS", "FIXED_INPUTS",
           "check_inputs", "check_bands", "spec_from_config", "design", "ALLOWED_LOW", "check_support"]

@dataclass(frozen=True)
class PropensitySpec:
    """Inputs, design and bands of a propensity run.

    Attributes
    ----------
    inputs : tuple of Distribution
    sampling : ``"random"``, ``"sobol"`` or ``"halton"``
        The Monte Carlo design when Sobol' indices are not requested.
    sobol_indices : bool
        Use the Saltelli design and compute first-order and total indices (module docstring).
    bands_hz : tuple of (low, high)
        The bands of the probabilities (Hz; display unit). From Table IV: each band + shift,
        widened by :data:`TABLE4_TOLERANCE_HZ` on both sides (the label is the unwidened band).
    band_labels : tuple of str
    report_band_hz : (low, high)
        Modes outside are ignored (Hz).
    retries : int
        Extra attempts of a sample whose evaluation raises.
    confidence : float
        Level of the probability intervals (Clopper-Pearson).
    table4 : bool
        The bands are Table IV's shifted by *shift_hz* (then compared with it).
    shift_hz : float
    """

    inputs: tuple
    sampling: str = "sobol"
    sobol_indices: bool = False
    bands_hz: tuple = ()
    band_labels: tuple = ()
    report_band_hz: tuple = (0.0, math.inf)
    retries: int = 2
    confidence: float = 0.95
    table4: bool = False
    shift_hz: float = 0.0
    levels_db: tuple = field(default=())

    def __post_init__(self):
        inputs = tuple(self.inputs)
        if not inputs:
            raise ParameterError("propensity: no uncertain inputs")
        names = [d.name for d in inputs]
        if len(set(names)) != len(names):
            raise ParameterError(f"propensity: input names repeat: {names}")
        object.__setattr__(self, "inputs", inputs)
        if self.sampling not in SAMPLINGS:
            raise ParameterError(f"sampling '{self.sampling}' is not one of {list(SAMPLINGS)}{nearest(self.sampling, SAMPLINGS)}")
        bands = tuple((float(lo), float(hi)) for lo, hi in self.bands_hz)
        for lo, hi in bands:
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi):
                raise ParameterError(f"propensity band [{lo:g}, {hi:g}] Hz must have 0 <= low < high")
        object.__setattr__(self, "bands_hz", bands)
        labels = tuple(self.band_labels) or tuple(f"{lo:.0f}-{hi:.0f} Hz" for lo, hi in bands)
        if len(labels) != len(bands):
            raise ParameterError(f"band_labels: expected {len(bands)} but found {len(labels)}")
        object.__setattr__(self, "band_labels", labels)
        rb = tuple(float(v) for v in self.report_band_hz)
        if len(rb) != 2 or not rb[0] < rb[1]:
            raise ParameterError(f"report_band_hz must be (low, high) with low < high but found {self.report_band_hz}")
        object.__setattr__(self, "report_band_hz", rb)
        if isinstance(self.retries, bool) or int(self.retries) != self.retries or not 0 <= self.retries <= 100:
            raise ParameterError(f"retries must be an integer in [0, 100] but found {self.retries!r}")
        if not 0.5 <= float(self.confidence) < 1.0:
            raise ParameterError(f"confidence must lie in [0.5, 1) but found {self.confidence}")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.inputs)

    def values(self, U: np.ndarray) -> np.ndarray:
        """Input values (n, d) at the unit-cube points *U* (n, d)."""
        U = np.asarray(U, dtype=float)
        if U.ndim != 2 or U.shape[1] != len(self.inputs):
            raise ParameterError(f"design: expected (n, {len(self.inputs)}) but found {U.shape}")
        return np.column_stack([d.ppf(U[:, j]) for j, d in enumerate(self.inputs)])

    def to_dict(self) -> dict:
        return {"inputs": {d.name: d.to_dict() for d in self.inputs}, "sampling": self.sampling,
                "sobol_indices": self.sobol_indices, "bands_hz": [list(b) for b in self.bands_hz],
                "band_labels": list(self.band_labels), "report_band_hz": list(self.report_band_hz),
                "retries": int(self.retries), "confidence": float(self.confidence), "table4": self.table4,
                "shift_hz": self.shift_hz, "levels_db": list(self.levels_db)}

    def fingerprint(self, n_samples: int, seed: int, model: str = "") -> str:
        """sha256 of the spec, the sample count, the seed and a model fingerprint (resume check)."""
        text = json.dumps({"spec": self.to_dict(), "n": int(n_samples), "seed": int(seed), "model": model},
                          sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Design:
    """The rows to evaluate.

    Attributes
    ----------
    kind : ``"random"``, ``"sobol"``, ``"halton"`` or ``"saltelli"``
    values : ndarray (n_rows, d)
        Input values of every row.
    base_rows : ndarray of int
        Rows that form an independent sample (all rows, or Saltelli's A and B rows).
    n_base : int
        Saltelli base count (0 for a plain design).
    """

    kind: str
    values: np.ndarray
    base_rows: np.ndarray
    n_base: int = 0

    def __post_init__(self):
        v = np.asarray(self.values, dtype=float)
        if v.ndim != 2:
            raise ParameterError(f"design values: expected (n, d) but found {v.shape}")
        object.__setattr__(self, "values", v)

    @property
    def n_rows(self) -> int:
        return self.values.shape[0]


def design(spec: PropensitySpec, n_samples: int, seed: int) -> Design:
    """The design of *n_samples* evaluations (module docstring); reproducible from *seed*."""
    if isinstance(n_samples, bool) or int(n_samples) != n_samples or n_samples < 1:
        raise ParameterError(f"samples must be an integer >= 1 but found {n_samples!r}")
    n, d = int(n_samples), len(spec.inputs)
    if spec.sobol_indices:
        from SALib.sample import sobol as saltelli

        n_base = 1 << int(math.floor(math.log2(max(n // (d + 2), 1))))
        if n_base * (d + 2) > n or n_base < 2:
            raise ParameterError(f"samples: Sobol' indices of {d} inputs need at least {4 * (d + 2)} evaluations "
                                 f"(2 base rows x (d + 2)) but found {n}")
        problem = {"num_vars": d, "names": list(spec.names), "bounds": [[0.0, 1.0]] * d}
        U = saltelli.sample(problem, n_base, calc_second_order=False, scramble=True, seed=int(seed))
        U = np.clip(U, 0.0, np.nextafter(1.0, 0.0))
        block = np.arange(n_base) * (d + 2)
        base = np.sort(np.concatenate([block, block + d + 1]))
        return Design("saltelli", spec.values(U), base, n_base)
    if spec.sampling == "random":
        U = np.random.default_rng(int(seed)).random((n, d))
    else:
        eng = (qmc.Sobol if spec.sampling == "sobol" else qmc.Halton)(d, scramble=True, seed=int(seed))
        with warnings.catch_warnings():  # Sobol' n not a power of 2: the first n points (documented above)
            warnings.simplefilter("ignore", UserWarning)
            U = eng.random(n)
    return Design(spec.sampling, spec.values(U), np.arange(n), 0)


#: Illustrative inputs when ``[propensity.inputs]`` is empty: the paper's friction-material
#: range (5.4-10.8 GPa), mu about the paper's 0.7, a log-normal stationary damping ratio
#: about the paper's 0.1 %.
DEFAULT_INPUTS = {
    "mu": {"distribution": "uniform", "low": 0.6, "high": 0.8},
    "pad_modulus": {"distribution": "uniform", "low": 5.4e9, "high": 10.8e9},
    "stationary_damping_ratio": {"distribution": "lognormal", "median": 0.001, "log_std": 0.5},
}


#: Table IV bands are widened by this on both sides, as the hit test of
#: :func:`squeal.studies.analyze.compare_table4` (the paper reads its figures to about 0.1 kHz; two of
#: its "bands" are single frequencies).
TABLE4_TOLERANCE_HZ = 100.0


def spec_from_config(cfg: dict, valid_names=None) -> PropensitySpec:
    """The :class:`PropensitySpec` of a validated configuration's ``[propensity]`` section.

    *valid_names* (the model's inputs) is used to refuse unknown input names with the nearest
    one; for the reference brake it is known without building the model.
    """
    p = cfg["propensity"]
    where = cfg.get("_path", "configuration")
    inputs = p["inputs"] or DEFAULT_INPUTS
    if valid_names is None:
        springs = declared_springs(cfg)
        valid_names = None if springs is None else FIXED_INPUTS + springs
    if valid_names is not None:
        for name in inputs:
            if name not in valid_names:
                raise ConfigError(f"{where}: [propensity.inputs] unknown input '{name}'{nearest(name, valid_names)}")
    dists = tuple(Distribution(n, e["distribution"], *[e[k] for k in DISTRIBUTIONS[e["distribution"]][0]],
                               **{k: e[k] for k in ("low", "high") if e.get(k) is not None and e["distribution"] != "uniform"})
                  for n, e in inputs.items())
    bands = p["bands_hz"]
    if bands:
        pairs = tuple((lo, hi) for lo, hi in bands)
        labels, table4, levels = (), False, ()
    else:
        rows = table4_bands()
        s, tol = p["shift_hz"], TABLE4_TOLERANCE_HZ
        pairs = tuple((r["low_hz"] + s - tol, r["high_hz"] + s + tol) for r in rows)
        labels = tuple(f"{r['low_hz'] + s:.0f}-{r['high_hz'] + s:.0f} Hz" for r in rows)
        table4, levels = True, tuple(r["level_db"] for r in rows)
    return PropensitySpec(dists, p["sampling"], p["sobol_indices"], pairs, labels, tuple(cfg["analysis"]["band_hz"]),
                          p["retries"], p["confidence"], table4, p["shift_hz"] if table4 else 0.0, levels)

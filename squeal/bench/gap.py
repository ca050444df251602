"""``squeal bench gap``: the sim-to-real gap diagnosis on blind virtual-rig cases (issue 8).

Cases are drawn with a fixed seed from :mod:`squeal.bench.rig` (the truth generators), written as
measurement CSVs with their base-model TOML, and diagnosed by :func:`squeal.studies.gap.diagnose`
without the truth. One :class:`squeal.studies.gap.GapModel` is built per base configuration and reused
across the cases that share it. This module is the only one that imports both the rig and the
diagnosis.

Printed: one line per case, the confusion matrix (true effect x diagnosed), identification
accuracy over the cases with an effect (target >= 90 %), ``none`` on no-effect data
(target >= 90 %), parameter recovery where the truth and the fitted parameter mean the same
thing (see :func:`parameter_recovery`), the median held-out shrink of the winning effect over
the correctly identified effect cases (target >= 70 %), total time.
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numpy as np

from ..studies import gap as _diagnosis
from .report import peak_rss_mib
from .rig import EFFECTS as RIG_EFFECTS, generate_case
from ..model.config import load_config
from ..measurements import read_measurements
from .rig import write_case

__all__ = ["BENCH_EFFECTS", "run_gap_bench", "parameter_recovery", "bench_gap"]

#: Effects of the blind cases (each with CASES_PER_EFFECT cases) besides the no-effect ones: every rig truth.
BENCH_EFFECTS = tuple(e for e in RIG_EFFECTS if e != "none")
CASES_PER_EFFECT = 4
NONE_CASES = 6  # two each of a disc modal test, an assembly modal test, squeal tests
SEED = 20260813


def _fitted(parameters: dict, *keys) -> float | None:
    """The value of the first fitted parameter whose name contains one of *keys* (case-insensitive)."""
    for name, val in parameters.items():
        low = name.lower()
        if any(k in low for k in keys):
            v = val[0] if isinstance(val, (tuple, list)) else val
            try:
                v = float(v)
            except (TypeError, ValueError):
                continue
            if math.isfinite(v):
                return v
    return None


def parameter_recovery(effect: str, truth: dict, fitted: dict) -> dict | None:
    """Error of a fitted parameter against the truth, where the two mean the same thing.

    * ``hub_flexibility``: the plate's rotational edge stiffness k_phi against the solid's
      ``radial h^2 / 12`` (radial springs spread over the inner face resist rotation with that
      stiffness); error in decades, ``|log10(fit / truth)|``. (k_w likewise if k_phi is not fitted.)
    * ``pad_stiffness``: the friction-material modulus (or its scale on 8 GPa); relative error.
    * ``damping``: the stationary damping ratio; relative error.
    * ``friction_velocity_slope``: mu' (s/m); relative error.
    * ``transverse_shear``: the shear flexibility factor s of the Mindlin effect against 1 (the
      3-D solid has the full shear flexibility of Mindlin's theory at its own thickness); absolute error.

    * ``disc_asymmetry`` (cases with one balancing mass only): the lumped mass at the outer radius
      as a share of the disc mass, against the rig's mass moved to r = b with the (0,5) mode's
      amplitude ratio, ``m W(r_p)^2 / W(b)^2 / M_disc``; relative error. Several masses at different
      angles split the doublets in a way no single outer mass reproduces: not compared.

    * ``gyroscopic``: the Southwell scale g of ``g l^2 Omega^2`` against the rig's least-squares
      ``lambda_0n ~ g n^2`` over n = 1..9 of the spinning Ritz plate at the top speed; relative error
      (the true lambda_0n are not exactly proportional to n^2: 1.6 at n = 1, 19 at n = 9).

    ``in_plane_modes`` is not compared: the diagnosis scales the in-plane frequencies by a factor
    whose true value is 1 only if its in-plane model were exact.
    """
    if effect == "hub_flexibility":
        v = _fitted(fitted, "k_phi", "rotational")
        if v is not None and v > 0:
            return {"quantity": "k_phi", "truth": truth["k_phi"], "fitted": v, "error": abs(math.log10(v / truth["k_phi"])),
                    "unit": "decades"}
        v = _fitted(fitted, "k_w", "translational")
        if v is not None and v > 0:
            return {"quantity": "k_w", "truth": truth["k_w"], "fitted": v, "error": abs(math.log10(v / truth["k_w"])),
                    "unit": "decades"}
    elif effect == "pad_stiffness":
        v = _fitted(fitted, "scale", "factor", "pad", "modulus")
        if v is not None and v > 0:
            scale = v / 8e9 if v > 1e3 else v  # a modulus in Pa or a scale on 8 GPa
            t = truth["pad_modulus_scale"]
            return {"quantity": "pad_modulus_scale", "truth": t, "fitted": scale, "error": abs(scale / t - 1), "unit": "relative"}
    elif effect == "damping":
        v = _fitted(fitted, "ratio", "damping", "zeta", "xi")
        if v is not None:
            t = truth["stationary_damping_ratio"]
            return {"quantity": "stationary_damping_ratio", "truth": t, "fitted": v, "error": abs(v / t - 1), "unit": "relative"}
    elif effect == "friction_velocity_slope":
        v = _fitted(fitted, "slope")
        if v is not None:
            t = truth["friction_slope"]
            return {"quantity": "friction_slope", "truth": t, "fitted": v, "error": abs(v / t - 1), "unit": "relative"}
    elif effect == "disc_asymmetry" and "outer_equivalent_mass_ratio" in truth:
        v = _fitted(fitted, "mass_ratio", "mass")
        if v is not None:
            t = truth["outer_equivalent_mass_ratio"]
            return {"quantity": "outer_mass_ratio", "truth": t, "fitted": v, "error": abs(v / t - 1), "unit": "relative"}
    elif effect == "gyroscopic":
        v = _fitted(fitted, "southwell", "scale")
        if v is not None and "top_speed_rad_s" in truth:
            # the rig's truth is the physical centrifugal stiffening; the diagnosis fits a scale on it
            return {"quantity": "southwell_scale", "truth": 1.0, "fitted": v, "error": abs(v - 1.0), "unit": "absolute"}
    elif effect == "transverse_shear":
        v = _fitted(fitted, "shear")
        if v is not None:
            return {"quantity": "shear_flexibility_s", "truth": 1.0, "fitted": v, "error": abs(v - 1.0), "unit": "absolute"}
    return None


def _draw_cases(rng, effects, per_effect: int, none_cases: int):
    plan = [e for e in effects for _ in range(per_effect)] + ["none"] * none_cases
    order = rng.permutation(len(plan))
    cases = []
    for j, i in enumerate(order):
        e = plan[i]
        kind = None
        if e == "none":  # disc, assembly and squeal tests in turn, deterministically
            kind = ("disc", "assembly", "squeal")[sum(1 for c in cases if c.effect == "none") % 3]
        cases.append(generate_case(e, rng, kind=kind))
    return cases


def _print_matrix(report, truths, diagnosed, labels):
    cols = list(labels) + sorted(set(diagnosed) - set(labels))
    short = {c: c[:9] for c in cols}
    w = max(len(t) for t in labels) + 2
    report.line("  confusion matrix (rows: true effect, columns: diagnosed)")
    report.line("  " + " " * w + " ".join(f"{short[c]:>9}" for c in cols))
    for t in labels:
        counts = [sum(1 for a, b in zip(truths, diagnosed) if a == t and b == c) for c in cols]
        if sum(counts):
            report.line(f"  {t:<{w}}" + " ".join(f"{n:>9}" for n in counts))


def run_gap_bench(report, *, effects=BENCH_EFFECTS, per_effect: int = CASES_PER_EFFECT, none_cases: int = NONE_CASES,
                  seed: int = SEED, workdir: str | Path | None = None, api=None, folds: int = 5) -> dict:
    """Generate, write and diagnose the blind cases; print and record the summary.

    Parameters
    ----------
    api : module, optional
        What provides ``diagnose`` and ``GapModel`` (default :mod:`squeal.studies.gap`).
    workdir : path, optional
        Where the cases' CSV and TOML go (default: a temporary folder, removed afterwards).
    """
    if api is None:
        api = _diagnosis
    t_start = time.perf_counter()
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    cases = _draw_cases(rng, effects, per_effect, none_cases)
    t_gen = time.perf_counter() - t0
    report.line(f"  {len(cases)} blind cases ({per_effect} per effect x {len(effects)} effects + {none_cases} none), "
                f"seed {seed}, generated in {t_gen:.1f} s")
    tmp = None
    if workdir is None:
        tmp = tempfile.TemporaryDirectory(prefix="squeal-bench-gap-")
        workdir = tmp.name
    workdir = Path(workdir)
    bases: dict = {}
    rows = []
    try:
        for i, case in enumerate(cases):
            name = f"case{i + 1:02d}"
            paths = write_case(case, workdir, name)
            ms = read_measurements(paths["measurements"])
            key = case.model_config
            t1 = time.perf_counter()
            if key not in bases:
                cfg = load_config(paths["model"]) if "model" in paths else None
                bases[key] = api.GapModel.from_config(cfg)
            result = api.diagnose(ms, bases[key], folds=folds, seed=0)
            dt = time.perf_counter() - t1
            winner = result.diagnosis
            eff = {e.name: e for e in result.effects}
            top = eff.get(winner)
            shrink = float(top.shrink) if top is not None else float("nan")
            own = eff.get(case.effect)
            own_shrink = float(own.shrink) if own is not None else float("nan")
            rec = parameter_recovery(case.effect, case.truth["parameters"], dict(top.parameters)) \
                if top is not None and winner == case.effect else None
            rows.append({"case": name, "truth": case.effect, "diagnosis": winner, "shrink": shrink, "seconds": dt,
                         "rows": len(ms), "recovery": rec, "true_effect_shrink": own_shrink, "truth_parameters": case.truth["parameters"],
                         "gap_before": float(top.heldout_gap_before) if top is not None else float("nan"),
                         "gap_after": float(top.heldout_gap_after) if top is not None else float("nan"),
                         "second": getattr(getattr(result, "second", None), "name", None)})
            ok = "ok " if winner == case.effect else "MISS"
            extra = f", held-out gap {rows[-1]['gap_before']:.4f} -> {rows[-1]['gap_after']:.4f} (shrink {100 * shrink:.0f} %)" \
                if top is not None else ""
            rtxt = f", {rec['quantity']} error {rec['error']:.3g} {rec['unit']}" if rec else ""
            report.line(f"  {ok} {name}: truth {case.effect:<16} diagnosed {winner:<16} {len(ms):2d} rows, "
                        f"{dt:5.1f} s{extra}{rtxt}")
    finally:
        if tmp is not None:
            tmp.cleanup()
    truths = [r["truth"] for r in rows]
    diag = [r["diagnosis"] for r in rows]
    _print_matrix(report, truths, diag, list(effects) + ["none"])
    eff_rows = [r for r in rows if r["truth"] != "none"]
    none_rows = [r for r in rows if r["truth"] == "none"]
    acc = np.mean([r["diagnosis"] == r["truth"] for r in eff_rows]) if eff_rows else float("nan")
    none_ok = np.mean([r["diagnosis"] == "none" for r in none_rows]) if none_rows else float("nan")
    shrinks = [r["shrink"] for r in eff_rows if r["diagnosis"] == r["truth"] and math.isfinite(r["shrink"])]
    med = float(np.median(shrinks)) if shrinks else float("nan")
    own = [r["true_effect_shrink"] for r in eff_rows if math.isfinite(r["true_effect_shrink"])]
    med_own = float(np.median(own)) if own else float("nan")
    t_total = time.perf_counter() - t_start
    report.target("identification accuracy >= 90 % (cases with an effect)", bool(acc >= 0.9),
                  f"{100 * acc:.0f} % ({sum(r['diagnosis'] == r['truth'] for r in eff_rows)}/{len(eff_rows)})")
    report.target("'none' on no-effect data >= 90 %", bool(none_ok >= 0.9),
                  f"{100 * none_ok:.0f} % ({sum(r['diagnosis'] == 'none' for r in none_rows)}/{len(none_rows)})")
    report.target("median held-out shrink >= 70 % (correctly identified effect cases)", bool(med >= 0.7),
                  f"{100 * med:.0f} % over {len(shrinks)} cases" if shrinks else "no correctly identified case")
    report.line(f"  median held-out shrink of the true effect over all {len(own)} effect cases where it was evaluated: "
                f"{100 * med_own:.0f} %")
    by_q: dict = {}
    for r in rows:
        if r["recovery"]:
            by_q.setdefault((r["truth"], r["recovery"]["quantity"], r["recovery"]["unit"]), []).append(r["recovery"]["error"])
    if by_q:
        report.line("  parameter recovery (correctly identified cases; median / max error):")
        for (e, q, unit), errs in by_q.items():
            report.line(f"    {e}: {q}: {np.median(errs):.3g} / {np.max(errs):.3g} {unit} over {len(errs)} cases")
    else:
        report.line("  parameter recovery: no comparable parameter in the correctly identified cases")
    m = report.results.get("machine", {})
    report.line(f"  total {t_total:.1f} s (generation {t_gen:.1f} s, {len(bases)} base models) on {m.get('cpu', '?')}, "
                f"{m.get('cores', '?')} cores; peak RSS {peak_rss_mib():.0f} MiB")
    summary = {"cases": rows, "accuracy": float(acc), "none_accuracy": float(none_ok), "median_shrink": med, "median_true_effect_shrink": med_own,
               "seconds_total": t_total, "seconds_generation": t_gen, "seed": seed,
               "recovery": {f"{e}:{q}": {"median": float(np.median(v)), "max": float(np.max(v)), "unit": u, "n": len(v)}
                            for (e, q, u), v in by_q.items()}}
    report.record("gap", summary)
    return summary


def bench_gap(report):
    """Issue 8: 38 blind virtual-rig cases (8 effects x 4 + 6 none) through ``squeal.studies.gap.diagnose``."""
    run_gap_bench(report)

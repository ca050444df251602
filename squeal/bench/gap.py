"""``squeal bench gap``: the sim-to-real gap diagnosis on blind virtual-rig cases (issue 8).

Cases are drawn with a fixed seed from :mod:`squeal.bench.rig` (the truth generators), written as
measurement CSVs with their base-model TOML, and diagnosed by :func:`squeal.studies.gap.diagnose`
without the truth. One :class:`squeal.studies.gap.GapModel` is built per base configuration and reused
across the cases that share it. This module is the only one that imports both the rig and the
diagnosis.

Besides four cases of each library effect's truth and six without an effect, the richer truths
(:data:`RICHER`): the two-spring hub, the harmonic asymmetry, a rig that mixes the two, and a
truth outside every family.

Printed: one line per case (truth, diagnosis, held-out gap and shrink, the verdict, what is left
against the noise), the confusion matrix (true effect x diagnosed), identification accuracy over
the cases with an effect (a mixed case counts when the winner is one of its two effects; target
>= 90 %), ``none`` on no-effect data (target >= 90 %), parameter recovery where the truth and the
fitted parameter mean the same thing (see :func:`parameter_recovery`), the median held-out
shrink of the winning effect over the correctly identified effect cases (target >= 80 %), the
shrink of every case inside its family (target >= 70 %; its ceiling ``1 - noise / gap before``
printed beside it: a perfect model still leaves the noise on held-out rows), the verdicts of
the cases outside every family (target: never ``explained``), total time.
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

#: Effects of the blind cases (each with CASES_PER_EFFECT cases) besides the no-effect ones: every library effect's truth.
BENCH_EFFECTS = tuple(e for e in RIG_EFFECTS if e not in ("none", "mixed", "outside"))
#: The richer truths: (rig effect, variant, cases).
RICHER = (("hub_flexibility", "two_spring", 3), ("disc_asymmetry", "harmonic", 3), ("mixed", None, 3), ("outside", None, 3))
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
      stiffness), or against the two-spring plate's k_phi; error in decades,
      ``|log10(fit / truth)|``. (k_w likewise if k_phi is not fitted; for the two-spring truth
      both, as ``k_phi`` and ``k_w``.)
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
    if effect == "hub_flexibility" and truth.get("variant") == "two_spring":
        out = {}
        for q, keys in (("k_phi", ("k_phi", "rotational")), ("k_w", ("k_w", "translational"))):
            v = _fitted(fitted, *keys)
            if v is not None and v > 0 and math.isfinite(v):
                out[q] = abs(math.log10(v / truth[q]))
        if out:
            q = max(out, key=out.get)
            return {"quantity": "+".join(sorted(out)), "truth": truth[q], "fitted": None, "error": out[q], "unit": "decades (worst)"}
        return None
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
    elif effect == "disc_asymmetry" and "outer_equivalent_mass_ratio" in truth and len(fitted) == 1:
        v = _fitted(fitted, "lumped", "outer", "mass_ratio", "mass")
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


def _draw_cases(rng, effects, per_effect: int, none_cases: int, richer=()):
    plan = ([(e, None) for e in effects for _ in range(per_effect)] + [(e, v) for e, v, n in richer for _ in range(n)]
            + [("none", None)] * none_cases)
    order = rng.permutation(len(plan))
    cases = []
    for j, i in enumerate(order):
        e, variant = plan[i]
        kind = None
        if e == "none":  # disc, assembly and squeal tests in turn, deterministically
            kind = ("disc", "assembly", "squeal")[sum(1 for c in cases if c.effect == "none") % 3]
        cases.append(generate_case(e, rng, kind=kind, variant=variant))
    return cases


def _truth_effects(case) -> tuple:
    """The library effects a case's truth holds (both for a mixed case; none for ``none`` and ``outside``)."""
    if case.effect == "mixed":
        return tuple(case.truth["effects"])
    return () if case.effect in ("none", "outside") else (case.effect,)


def _label(case) -> str:
    v = case.truth["parameters"].get("variant")
    return f"{case.effect}/{v}" if v and v != "solid" and v != "masses" else case.effect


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
                  seed: int = SEED, workdir: str | Path | None = None, api=None, folds: int = 5, richer=RICHER) -> dict:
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
    cases = _draw_cases(rng, effects, per_effect, none_cases, richer)
    t_gen = time.perf_counter() - t0
    extra = "".join(f" + {n} {e}{'/' + v if v else ''}" for e, v, n in richer)
    report.line(f"  {len(cases)} blind cases ({per_effect} per effect x {len(effects)} effects{extra} + {none_cases} none), "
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
            truths = _truth_effects(case)
            own = [eff[t] for t in truths if t in eff]
            own_shrink = float(max(o.shrink for o in own)) if own else float("nan")
            identified = (winner in truths) if truths else (winner == "none" if case.effect == "none" else None)
            rec = parameter_recovery(case.effect, case.truth["parameters"], dict(top.parameters)) \
                if top is not None and winner == case.effect else None
            verdict = dict(getattr(result, "verdict", {}) or {})
            v_name = verdict.get("verdict", "?")
            before = float(top.heldout_gap_before) if top is not None else float(getattr(result, "base_gap", float("nan")))
            noise = verdict.get("noise_level", float("nan"))
            second = getattr(result, "second", None)
            rows.append({"case": name, "truth": case.effect, "label": _label(case), "truth_effects": list(truths),
                         "diagnosis": winner, "identified": identified, "shrink": shrink, "seconds": dt,
                         "rows": len(ms), "recovery": rec, "true_effect_shrink": own_shrink, "truth_parameters": case.truth["parameters"],
                         "gap_before": before,
                         "gap_after": float(top.heldout_gap_after) if top is not None else float("nan"),
                         "second": getattr(second, "name", None),
                         "second_significant": bool(getattr(second, "significant", False)),
                         "verdict": v_name, "remaining_gap": verdict.get("remaining_gap", float("nan")),
                         "explained_fraction": verdict.get("explained_fraction", float("nan")), "noise": noise,
                         "shrink_ceiling": 1.0 - noise / before if before and math.isfinite(before) and before > 0 else float("nan"),
                         "used": list(getattr(top, "used", ()) or ()) if top is not None else []})
            ok = {True: "ok ", False: "MISS", None: "   "}[identified]
            extra = f", held-out gap {rows[-1]['gap_before']:.4f} -> {rows[-1]['gap_after']:.4f} (shrink {100 * shrink:.0f} %, " \
                    f"ceiling {100 * rows[-1]['shrink_ceiling']:.0f} %)" if top is not None else ""
            both = f" + {rows[-1]['second']}" if rows[-1]["second_significant"] else ""
            rtxt = f", {rec['quantity']} error {rec['error']:.3g} {rec['unit']}" if rec else ""
            report.line(f"  {ok} {name}: truth {rows[-1]['label']:<26} diagnosed {winner + both:<32} {len(ms):2d} rows, "
                        f"{dt:5.1f} s{extra}; {v_name} (remaining {100 * rows[-1]['remaining_gap']:.2f} % = "
                        f"{rows[-1]['remaining_gap'] / noise:.1f} x noise){rtxt}")
    finally:
        if tmp is not None:
            tmp.cleanup()
    truths = [r["truth"] for r in rows]
    diag = [r["diagnosis"] for r in rows]
    _print_matrix(report, truths, diag, list(dict.fromkeys(list(effects) + [e for e, _, _ in richer] + ["none"])))
    eff_rows = [r for r in rows if r["truth_effects"]]
    none_rows = [r for r in rows if r["truth"] == "none"]
    out_rows = [r for r in rows if r["truth"] == "outside"]
    acc = np.mean([bool(r["identified"]) for r in eff_rows]) if eff_rows else float("nan")
    none_ok = np.mean([r["diagnosis"] == "none" for r in none_rows]) if none_rows else float("nan")
    shrinks = [r["shrink"] for r in eff_rows if r["identified"] and math.isfinite(r["shrink"])]
    med = float(np.median(shrinks)) if shrinks else float("nan")
    own = [r["true_effect_shrink"] for r in eff_rows if math.isfinite(r["true_effect_shrink"])]
    med_own = float(np.median(own)) if own else float("nan")
    inside = [r for r in eff_rows]
    low = [r for r in inside if not (r["identified"] and r["shrink"] >= 0.7)]
    # a held-out gap cannot fall below the noise: a case whose shrink reaches 1 - noise / gap before
    # (less 10 points) is at its ceiling, whatever the 70 % say
    at_ceiling = [r for r in low if r["identified"] and math.isfinite(r["shrink"]) and r["shrink"] >= r["shrink_ceiling"] - 0.1]
    out_ok = [r["verdict"] != "explained" for r in out_rows]
    t_total = time.perf_counter() - t_start
    report.target("identification accuracy >= 90 % (cases with an effect)", bool(acc >= 0.9),
                  f"{100 * acc:.0f} % ({sum(bool(r['identified']) for r in eff_rows)}/{len(eff_rows)})")
    report.target("'none' on no-effect data >= 90 %", bool(none_ok >= 0.9),
                  f"{100 * none_ok:.0f} % ({sum(r['diagnosis'] == 'none' for r in none_rows)}/{len(none_rows)})")
    report.target("median held-out shrink >= 80 % (correctly identified effect cases)", bool(med >= 0.8),
                  f"{100 * med:.0f} % over {len(shrinks)} cases" if shrinks else "no correctly identified case")
    report.target("held-out shrink >= 70 % in every case inside its family", not low and bool(inside),
                  f"{len(inside) - len(low)}/{len(inside)}" + (": below in " + ", ".join(
                      f"{r['case']} ({r['label']} {100 * r['shrink']:.0f} %, ceiling {100 * r['shrink_ceiling']:.0f} %)"
                      for r in low) if low else ""))
    report.line(f"  of the {len(low)} cases below 70 %: {len(at_ceiling)} at their noise ceiling (shrink >= 1 - noise / gap "
                f"before - 0.1: " + (", ".join(r["case"] for r in at_ceiling) or "none") + "), "
                f"{len(low) - len(at_ceiling)} below it (" + (", ".join(r["case"] for r in low if r not in at_ceiling) or "none") + ")")
    if out_rows:
        report.target("cases outside every family never 'explained'", all(out_ok),
                      f"{sum(out_ok)}/{len(out_rows)}: " + ", ".join(f"{r['case']} {r['verdict']}" for r in out_rows))
    verdicts: dict = {}
    for r in rows:
        verdicts.setdefault(r["label"], []).append(r["verdict"])
    report.line("  verdicts per truth: " + "; ".join(
        f"{k}: " + ", ".join(f"{n} {v}" for v, n in sorted({v: vs.count(v) for v in vs}.items())) for k, vs in verdicts.items()))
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
               "inside_below_70": [r["case"] for r in low], "inside_below_70_at_ceiling": [r["case"] for r in at_ceiling], "outside_not_explained": float(np.mean(out_ok)) if out_ok else float("nan"),
               "seconds_total": t_total, "seconds_generation": t_gen, "seed": seed,
               "recovery": {f"{e}:{q}": {"median": float(np.median(v)), "max": float(np.max(v)), "unit": u, "n": len(v)}
                            for (e, q, u), v in by_q.items()}}
    report.record("gap", summary)
    return summary


def bench_gap(report):
    """Issues 8 and 18: 50 blind virtual-rig cases (8 effects x 4, 12 richer truths, 6 none) through ``squeal.studies.gap.diagnose``."""
    run_gap_bench(report)

"""``squeal bench fe-brake``: the imported TU Berlin M0 brake (issue 16's targets), ratios measured in one run.

* The exact sparse region solve at Omega = 4 pi against the published eigenvalues (every one to 4
  significant digits in real and imaginary part; the unstable set in 0-6.5 kHz the published one),
  and against a dense solve of the whole 9338 x 9338 companion (LAPACK ``dgeev`` of the library's
  :func:`~squeal.core.eigen.solve_standard`, minutes) in the same run: its time and the sets.
* The mode-wise parametric reduction over Omega in [2 pi, 8 pi] (two snapshot processes, one BLAS
  thread each): its build time, and at Omega values that were not snapshots its eigenvalue error
  (max over the exact eigenvalues in the region of the distance to the nearest reduced one,
  relative to the largest |lambda|), the stability of every unstable mode, the backward error of
  the lifted eigenvectors and the time of one evaluation.
* The same over the friction factor (friction_scale in [0.8, 1.2] on the DR and KR terms, Omega =
  4 pi), where modes veer and many turn unstable (2 to 23 in the region): converged, and the same
  checks at values that were not snapshots.
* The FMU of the reduction (doStep with a changed Omega) and a 200-point tracked Omega sweep.

The paper's Table 2 (Graebner et al. 2016, MATLAB on a 4-core i7) is printed beside our numbers.
Needs a clone (the example ``examples/tu-berlin-m0.toml`` and its matrices).
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import numpy as np

from ..core.eigen import solve_standard
from ..core.region import backward_errors, bench_region, solve_region
from ..model.build import fe_reduction, fe_region
from ..model.case import Case
from ..model.fe_config import load_fe_config
from ..studies.sweep import sweep
from ..threads import limit

__all__ = ["bench_fe_brake", "EXAMPLE", "PUBLISHED_UNSTABLE", "PUBLISHED_STABLE", "matches_to_4_digits"]

#: The example in the clone this module runs from (editable install), else in the working directory (a clone).
EXAMPLE = next((p for p in (Path(__file__).resolve().parents[2] / "examples" / "tu-berlin-m0.toml",
                            Path.cwd() / "examples" / "tu-berlin-m0.toml") if p.is_file()),
               Path.cwd() / "examples" / "tu-berlin-m0.toml")
#: BrakeSqueal0.1 notebook, exact solve at Omega = 4 pi (1/s, rad/s), as printed in issue 16 (real, imaginary part).
PUBLISHED_UNSTABLE = (("119.2", "26258"), ("74.83", "17400"), ("5.474", "4932"), ("0.5738", "36380"), ("9.59e-5", "5131"))
PUBLISHED_STABLE = (("-0.04333", "10095"), ("-1.122", "1409"), ("-1.433", "3521"), ("-1.834", "3337"), ("-1.913", "16339"),
                    ("-2.367", "4038"), ("-3.983", "39192"), ("-6.571", "22890"))
#: Omega values (rad/s) of the accuracy check: none is a snapshot of the reduction (checked).
TEST_OMEGAS = tuple(np.pi * np.array([2.17, 3.3, 4.45, 5.9, 7.1, 7.83]))
#: The friction factor's range of the second reduction (the example's propensity input) and its test values.
FRICTION_RANGE = (0.8, 1.2)
TEST_FRICTION = (0.83, 0.97, 1.07, 1.13, 1.19)


def _printed_digits(text: str) -> int:
    """Significant digits of a printed number ("9.59e-5": 3, "26258": 5, "0.5738": 4)."""
    mantissa = text.lower().split("e")[0].lstrip("+-").replace(".", "").lstrip("0")
    return max(len(mantissa), 1)


def _agrees(x: float, text: str, digits: int) -> bool:
    """x rounded to min(digits, printed digits) significant digits equals the printed value."""
    v = float(text)
    d = min(digits, _printed_digits(text))
    unit = 10.0 ** (np.floor(np.log10(abs(v))) - (d - 1))
    return abs(x - v) <= 0.5 * unit * (1 + 1e-9)


def matches_to_4_digits(found: complex, published: tuple[str, str]) -> bool:
    """Real and imaginary part of *found* agree with the *published* texts to 4 significant digits
    (to the digits printed where fewer: "9.59e-5" has 3)."""
    return all(_agrees(x, t, 4) for x, t in zip((found.real, found.imag), published))


def bench_fe_brake(report) -> None:
    if not EXAMPLE.is_file():
        report.target("TU Berlin M0 example found", False, f"{EXAMPLE} missing: run squeal bench fe-brake in a clone's folder")
        return
    with limit(1):  # one BLAS thread: SuperLU and the small dense solves do not gain from more, and a
        _run(report)  # loaded machine with several threads makes the sparse LU many times slower


def _run(report) -> None:
    cfg = load_fe_config(EXAMPLE)
    case = Case.from_config(cfg)
    brake = cfg["fe_brake"]
    region = fe_region(case)
    report.line(f"  {brake.name}: {brake.n} DOFs, {len(brake.terms)} terms; region {region.f_lo_hz:g}-{region.f_hi_hz:g} Hz x "
                f"sigma {region.sigma_lo:g}..{region.sigma_hi:g} 1/s; one BLAS thread")
    # ---- exact solve at 4 pi against the published eigenvalues and a dense solve
    M, D, K = brake.matrices({"Omega": 4 * np.pi})
    rb = bench_region(M, D, K, region, dense_solver=solve_standard)
    ex = rb.sparse
    lam = ex.eigenvalues
    pub = PUBLISHED_UNSTABLE + PUBLISHED_STABLE
    near = [lam[np.argmin(np.abs(lam - complex(float(a), float(b))))] for a, b in pub]
    ok4 = [matches_to_4_digits(f, p) for f, p in zip(near, pub)]
    unstable = lam[lam.real > 0]
    same_unstable = unstable.size == len(PUBLISHED_UNSTABLE) and all(
        any(matches_to_4_digits(u, p) for p in PUBLISHED_UNSTABLE) for u in unstable)
    report.record("fe_exact", {"eigenvalues": [[z.real, z.imag] for z in lam], "complete": ex.complete,
                               "seconds": ex.timings.total, "max_backward_error": float(ex.backward_errors.max())})
    for (a, b), f, ok in zip(pub, near, ok4):
        report.line(f"    published {a:>9} + {b:>5}i   found {f.real:>12.6g} {f.imag:+.7g}i  {'ok' if ok else 'DIFFERS'}")
    report.target("published eigenvalues at Omega = 4 pi, every one to 4 significant digits", all(ok4),
                  f"{sum(ok4)}/{len(pub)} (exact region solve {ex.timings.total:.1f} s, {len(lam)} eigenvalues in the region, "
                  f"max backward error {ex.backward_errors.max():.1e}, coverage certified and passes agree: {ex.complete})")
    report.target("nothing unstable in 0-6.5 kHz that is not in the exact solve", same_unstable and rb.spurious.size == 0,
                  f"{unstable.size} unstable found, {len(PUBLISHED_UNSTABLE)} published; against the dense solve "
                  f"{rb.missing.size} missing, {rb.spurious.size} spurious")
    report.record("fe_dense", {"seconds": rb.dense.seconds, "speedup": rb.speedup, "missing": rb.missing.size,
                               "spurious": rb.spurious.size, "max_distance": rb.max_distance})
    report.target("exact region solve against a dense solve of the 9338 x 9338 companion, same sets",
                  rb.missing.size == 0 and rb.spurious.size == 0,
                  f"dense (dgeev) {rb.dense.seconds:.0f} s, region solve {ex.timings.total:.1f} s: ratio {rb.speedup:.0f}; "
                  f"largest relative distance {rb.max_distance:.1e}")
    # ---- parametric reduction over Omega
    t0 = time.perf_counter()
    red = fe_reduction(case, ranges={"Omega": (2 * np.pi, 8 * np.pi)}, workers=2)
    build = time.perf_counter() - t0
    report.record("fe_reduction", {"seconds": build, "snapshots": len(red.snapshots), "modes": red.modes,
                                   "basis_columns": red.size, "converged": red.converged, "margin_ok": red.margin_ok,
                                   "steps": [[s.max_eigenvalue_error, s.max_backward_error, s.seconds_snapshot,
                                              s.seconds_estimate] for s in red.steps]})
    report.target("reduced model over Omega in [2 pi, 8 pi] built in <= 30 s on 2 cores", build <= 30 and red.converged,
                  f"{build:.1f} s: {len(red.snapshots)} snapshots (two processes), {red.modes} modes, {red.size} basis "
                  f"columns (largest block {max(b.size for b in red.blocks)}), converged {red.converged}, margin ok "
                  f"{red.margin_ok}")
    errs, etas, signs, evals = _accuracy(red, brake, region, "Omega", TEST_OMEGAS)
    report.record("fe_reduction_accuracy", {"omegas": list(TEST_OMEGAS), "err_lambda": errs, "backward_error": etas,
                                            "stability_right": signs, "evaluation_s": evals})
    report.target("err_lambda <= 1e-8 at Omega values that were not snapshots", max(errs) <= 1e-8,
                  f"max {max(errs):.1e} over {len(TEST_OMEGAS)} values of Omega")
    report.target("every unstable eigenvalue present with the right sign of its real part", all(signs),
                  f"{sum(signs)}/{len(signs)} test values of Omega")
    report.target("backward error of the lifted eigenvectors <= 1e-10", max(etas) <= 1e-10, f"max {max(etas):.1e}")
    pooled = statistics.median([t for ts in evals for t in ts])
    per = [statistics.median(ts) for ts in evals]
    report.target("evaluation at a new Omega <= 10 ms", pooled <= 0.010,
                  f"median {1e3 * pooled:.1f} ms over {len(TEST_OMEGAS)} values of Omega x 30 (per Omega "
                  f"{1e3 * min(per):.1f}-{1e3 * max(per):.1f} ms, fastest {1e3 * min(min(ts) for ts in evals):.1f} ms; "
                  "eigenvalues; the paper's POD: 16 ms at d = 40 on 4 cores)")
    # ---- parametric reduction over the friction factor (the propensity study's input; an FMU input)
    lo, hi = FRICTION_RANGE
    t0 = time.perf_counter()
    red_f = fe_reduction(case, ranges={"friction_scale": FRICTION_RANGE}, workers=2)
    build_f = time.perf_counter() - t0
    solves_f = sum(red_f.full)  # snapshots with a region solve (the others refined some modes only)
    fe, fb, fs, ft = _accuracy(red_f, brake, region, "friction_scale", TEST_FRICTION, repeats=5)
    report.record("fe_reduction_friction", {"range": list(FRICTION_RANGE), "seconds": build_f, "converged": red_f.converged,
                                            "snapshots": len(red_f.snapshots), "region_solves": solves_f,
                                            "modes": red_f.modes, "basis_columns": red_f.size, "values": list(TEST_FRICTION),
                                            "err_lambda": fe, "backward_error": fb, "stability_right": fs,
                                            "evaluation_s": ft})
    report.target(f"reduced model over friction_scale in [{lo:g}, {hi:g}] (Omega = 4 pi) reaches its tolerances",
                  red_f.converged and max(fe) <= 1e-8 and max(fb) <= 1e-10 and all(fs),
                  f"{build_f:.1f} s: {solves_f} region solves + {len(red_f.snapshots) - solves_f} "
                  f"refinements, {red_f.modes} modes, {red_f.size} columns; at {len(TEST_FRICTION)} other values: "
                  f"err_lambda {max(fe):.1e}, backward error {max(fb):.1e}, unstable signs {sum(fs)}/{len(fs)}, "
                  f"evaluation {1e3 * statistics.median([t for ts in ft for t in ts]):.1f} ms")
    # ---- FMU and sweep
    from fmu.bench import bench_reduction_fmu

    f = bench_reduction_fmu(red, band_hz=case.band_hz)
    report.record("fe_fmu", f)
    report.target("FMU doStep <= 20 ms on this model", f["step_ok"] and f["ok_steps"] > 0,
                  f"median {1e3 * f['step_changed_median_s']:.1f} ms (max {1e3 * f['step_changed_max_s']:.1f} ms) over "
                  f"{f['repeats']} new Omega values; outputs vs library: max relative difference {f['max_relative_difference']:.1e}")
    omegas = np.linspace(2 * np.pi, 8 * np.pi, 200)
    t = time.perf_counter()
    sw = sweep(red, "omega", omegas, band_hz=case.band_hz, workers=1)
    t_sw = time.perf_counter() - t
    report.record("fe_sweep", {"seconds": t_sw, "tracks": int(sw.eigenvalues.shape[0])})
    report.target("200-point tracked Omega sweep <= 10 s", t_sw <= 10,
                  f"{t_sw:.2f} s, {sw.eigenvalues.shape[0]} tracks (vectors lifted, MAC tracking)")
    report.line("  paper (Table 2, MATLAB, 4-core i7): full solve in the region 7.1 s per Omega; modal reduction d = 300: 8.7 s "
                "build, 2.3 s per evaluation; POD k = 3, d = 40: 10.5 s, 0.016 s; POD k = 9, d = 85: 31.5 s, 0.09 s")
    report.line(f"  ours (this machine, one BLAS thread): exact region solve {ex.timings.total:.1f} s per Omega; mode-wise "
                f"reduction {build:.1f} s build ({len(red.snapshots)} snapshots, {red.size} columns in {len(red.blocks)} blocks), "
                f"{1e3 * statistics.median([t for ts in evals for t in ts]):.1f} ms per evaluation at err_lambda <= {max(errs):.0e}")


def _accuracy(red, brake, region, name: str, values, repeats: int = 30):
    """At each of *values* of the varied parameter *name* (none a snapshot): the eigenvalue error against the
    exact region solve (relative to the largest |lambda|), the lifted pairs' largest backward error, whether
    every unstable eigenvalue is present with the right sign, and *repeats* evaluation times (s)."""
    snaps = [s[name] for s in red.snapshots]
    nominal = dict(red.base.values)
    errs, etas, signs, evals = [], [], [], []
    for v in values:
        assert min(abs(v - s) for s in snaps) > 1e-6, "a test point is a snapshot"
        p = red.at_values({name: v})
        Mo, Do, Ko = brake.matrices({"Omega": red.base.omega, **nominal, name: v})
        exact = solve_region(Mo, Do, Ko, region).eigenvalues
        s = red.solve(p)
        errs.append(max(np.min(np.abs(s.eigenvalues - z)) for z in exact) / np.abs(exact).max())
        etas.append(float(backward_errors(Mo, Do, Ko, s.eigenvalues, s.vectors).max()))
        ok = True
        for z in exact[exact.real > 0]:
            ok &= bool(s.eigenvalues[np.argmin(np.abs(s.eigenvalues - z))].real > 0)
        ok &= int((s.eigenvalues.real > 0).sum()) == int((exact.real > 0).sum())
        signs.append(ok)
        red.solve(p, vectors=False)
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            red.solve(p, vectors=False)
            times.append(time.perf_counter() - t)
        evals.append(times)
    return errs, etas, signs, evals

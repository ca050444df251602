"""The benchmarks of ``squeal bench`` (registered into :data:`squeal.bench.BENCHMARKS`)."""

from __future__ import annotations

import time

import numpy as np
import scipy.optimize

from .bench import best_of, peak_rss_mib, register

# The eigen benchmark's model is built once per process and shared.
_MODEL = {}


def _default_model(report):
    if "model" not in _MODEL:
        from .analysis import build_model
        from .config import default_config

        t0 = time.perf_counter()
        _MODEL["model"] = build_model(default_config(), projected=True)
        report.line(f"  default model built in {time.perf_counter() - t0:.1f} s: {_MODEL['model'].info}")
    return _MODEL["model"]


def match_eigenvalues(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pair the eigenvalues of *a* and *b* (assignment on |a_i - b_j|); returns index arrays."""
    cost = np.abs(a[:, None] - b[None, :])
    return scipy.optimize.linear_sum_assignment(cost)


@register("eigen")
def bench_eigen(report):
    """Issue 4: full solve vs naive QZ; projected path accuracy; re-evaluation; 200-point sweep."""
    from .eigen import solve_pencil, solve_standard, spectrum
    from .sweep import sweep

    model = _default_model(report)
    system = model.brake.system
    point = model.point(0.7, 6.2)
    sys_at = system.at(point)
    n = system.n
    report.line(f"  coupled DOFs n = {n} (first-order pencil {2 * n} x {2 * n}); projected basis {model.projected.basis.shape[1]}")
    # (a) full solve against the naive scipy.linalg.eig(A, B) of the Appendix A pencil, complex form
    from .coupling import couple

    b = model.brake
    cplx = couple(b.stationary, b.disc, damping=b.damping, contact_mask=b.contact_mask, mu_profile=b.mu_profile, real=False)
    sys_c = cplx.system.at(point)
    t0 = time.perf_counter()
    naive = spectrum(sys_c, solve_pencil)
    t_naive = time.perf_counter() - t0
    t_full = best_of(lambda: spectrum(sys_at, solve_standard), repeat=2)
    full = spectrum(sys_at, solve_standard)
    i, j = match_eigenvalues(naive.eigenvalues, full.eigenvalues)
    err = np.max(np.abs(naive.eigenvalues[i] - full.eigenvalues[j]) / np.abs(naive.eigenvalues[i]))
    report.record("eigen_naive_s", t_naive)
    report.record("eigen_full_s", t_full)
    report.target("full solve >= 20x faster than naive eig(A, B)", t_naive / t_full >= 20,
                  f"naive QZ {t_naive:.2f} s, full (real companion, dgeev) {t_full:.3f} s, ratio {t_naive / t_full:.1f}")
    fi = naive.frequency_hz[i]
    inband = (fi >= 500) & (fi <= 10000)
    err_band = np.max((np.abs(naive.eigenvalues[i] - full.eigenvalues[j]) / np.abs(naive.eigenvalues[i]))[inband])
    report.target("full solve eigenvalues equal naive to 1e-8 relative", err <= 1e-8 and len(naive) == len(full),
                  f"max relative difference {err:.2e} over {len(full)} eigenvalues ({err_band:.2e} over the "
                  f"{int(inband.sum())} in 500-10000 Hz)")
    # projected path accuracy in the band, away from the point where its basis was enriched
    lo, hi = 500.0, 10000.0
    names = list(system.spring_values)
    new = model.point(0.55, 3.0, {names[0]: 1.3 * system.spring_values[names[0]]} if names else None)
    report.line(f"  projected path checked at mu = 0.55, Omega = 3 rad/s" + (f", {names[0]} x 1.3" if names else "")
                + " (its basis is enriched at mu = 0.7, Omega = 6.2)")
    proj = model.projected.solve(new)
    fb, pb = spectrum(system.at(new), solve_standard).band(lo, hi), proj.band(lo - 200, hi + 200)
    i, j = match_eigenvalues(fb.eigenvalues, pb.eigenvalues)
    df = np.max(np.abs(pb.frequency_hz[j] / fb.frequency_hz[i] - 1))
    ds = np.max(np.abs(pb.sigma[j] - fb.sigma[i])) / max(np.max(np.abs(fb.sigma)), 1e-300)
    report.target("projected path: frequency within 0.5 %", df <= 5e-3 and len(i) == len(fb),
                  f"max {100 * df:.3f} % over {len(fb)} modes in {lo:g}-{hi:g} Hz")
    report.target("projected path: sigma within 1 % of the largest |sigma|", ds <= 1e-2,
                  f"max {100 * ds:.3f} % (largest |sigma| {np.max(np.abs(fb.sigma)):.4g} 1/s)")
    # (b) re-evaluation at a new operating point
    t_re = best_of(lambda: model.projected.solve(new, vectors=False), repeat=5)
    t_rv = best_of(lambda: model.projected.solve(new), repeat=3)
    report.target("re-evaluation at new (mu, Omega, stiffness) under 100 ms (projected)", t_re < 0.1,
                  f"{1e3 * t_re:.1f} ms for eigenvalues ({1e3 * t_rv:.1f} ms with eigenvectors) of a "
                  f"{model.projected.basis.shape[1]}-mode basis")
    # (c) 200-point mu sweep with tracking on all cores
    t0 = time.perf_counter()
    sw = sweep(model.projected.system, "mu", np.linspace(0.0, 1.0, 200), omega=6.2, band_hz=(lo, hi))
    t_sw = time.perf_counter() - t0
    report.target("200-point mu sweep with tracking under 30 s", t_sw < 30,
                  f"{t_sw:.1f} s, {sw.eigenvalues.shape[0]} tracks")
    report.record("peak_rss_mib", peak_rss_mib())


@register("stationary")
def bench_stationary(report):
    """Issue 3: build and reduce the default model and the fine one: DOFs, time, peak memory."""
    from .stationary.brake import reference_brake
    from .stationary.reduction import craig_bampton

    for mesh, limit_s in (("default", 30.0), ("fine", 300.0)):
        t0 = time.perf_counter()
        model = reference_brake(mesh)
        t_build = time.perf_counter() - t0
        t1 = time.perf_counter()
        red = craig_bampton(model, band_top_hz=10e3)
        t_red = time.perf_counter() - t1
        total = t_build + t_red
        rss = peak_rss_mib()
        report.line(f"  {mesh}: {model.n} DOFs, {len(model.contacts)} contact nodes -> reduced {red.model.n} "
                    f"({red.n_modes} fixed-interface modes, solver {red.solver}); build {t_build:.1f} s, "
                    f"reduction {t_red:.1f} s, peak RSS {rss:.0f} MiB")
        report.target(f"{mesh} model built and reduced under {limit_s:g} s", total < limit_s, f"{total:.1f} s")
        if mesh == "fine":
            report.target("fine model >= 200,000 DOFs under 8 GB", model.n >= 200_000 and rss < 8192,
                          f"{model.n} DOFs, peak RSS {rss / 1024:.2f} GiB")
        del model, red


@register("fmu")
def bench_fmu(report):
    """Issue 6: a doStep with changed inputs on the default brake's projected system, and the build."""
    from fmu.bench import bench_fmu as run_fmu

    model = _default_model(report)
    r = run_fmu(model.projected.system, mu=0.7, omega=6.2, band_hz=(500.0, 10000.0))
    report.record("fmu", r)
    report.target("FMU doStep with changed inputs under 100 ms", r["step_changed_median_s"] < 0.1,
                  f"median {1e3 * r['step_changed_median_s']:.1f} ms (max {1e3 * r['step_changed_max_s']:.1f} ms) "
                  f"for {r['n']} projected DOFs; library solve {1e3 * r['library_solve_median_s']:.1f} ms")
    report.target("FMU build under 30 s", r["build_s"] < 30, f"{r['build_s']:.2f} s (frozen model built beforehand)")


@register("transient")
def bench_transient(report):
    """Issue 5: verification of the default case, and solve_ivp against exact expm stepping."""
    from transient import benchmark_expm, verify

    from .minimal import two_dof, two_dof_threshold

    sys2 = two_dof(c=0.0)
    r = benchmark_expm(sys2.at(sys2.point(1.3 * two_dof_threshold(), 0.0)), t_end=0.05)
    report.record("transient_expm_2dof", r)
    report.line(f"  2-DOF: solve_ivp ({r['method']}, rtol {r['rtol']:g}) {r['seconds_solve_ivp']:.3f} s, expm stepping "
                f"{r['seconds_expm']:.3f} s (ratio {r['speed_ratio']:.1f}), max relative difference {r['max_rel_error']:.2e}")
    model = _default_model(report)
    t0 = time.perf_counter()
    try:
        res = verify(model.brake, model.point(0.7, 6.2), top=3, band_hz=(500.0, 10000.0))
        ok = res.passed()
        detail = f"{time.perf_counter() - t0:.1f} s; " + "; ".join(
            f"{c.predicted.imag / (2 * np.pi):.0f} Hz: sigma {100 * c.sigma_error:.2f} %" for c in res.checks)
    except ValueError as exc:  # e.g. out-of-band modes that grow far faster than the band's
        ok, detail = False, f"not verifiable: {exc}"
    report.target("default case: top 3 unstable modes verified in the time domain under 60 s",
                  ok and time.perf_counter() - t0 < 60, detail)

"""The benchmarks of ``squeal bench`` but ``gap`` (listed in :data:`squeal.bench.BENCHMARKS`)."""

from __future__ import annotations

import os
import time

import numpy as np
import scipy.linalg
import scipy.optimize

from .report import best_of, peak_rss_mib
from ..core.eigen import companion_attainable_accuracy
from ..core.system import _dense
from ..model.build import build_model
from ..model.config import default_config
from ..core.eigen import solve_pencil, solve_pencil_scaled, solve_standard, spectrum
from ..studies.sweep import sweep
from ..core.coupling import couple
from ..stationary.brake import reference_brake
from ..stationary.linsolve import pardiso_available
from ..stationary.interior_factor import SPLU_AUTO_LIMIT, factorize_spd
from ..stationary.reduction import craig_bampton
import scipy.sparse.linalg as spla
from fmu.bench import bench_fmu as run_fmu
from transient import benchmark_expm, verify
from ..core.minimal import two_dof, two_dof_threshold
from ..studies.propensity import DaskExecutor, LocalExecutor, SerialExecutor, brake_evaluator, run_propensity, spec_from_config
from ..disc import AnnularPlate, InnerEdge
from ..disc.axisymmetric import KINDS, TopHatDisc
from ..threads import DEFAULT_THREADS, current

# The eigen benchmark's model is built once per process and shared.
_MODEL = {}


def _default_model(report):
    if "model" not in _MODEL:
        t0 = time.perf_counter()
        _MODEL["model"] = build_model(default_config(), projected=True)
        report.line(f"  default model built in {time.perf_counter() - t0:.1f} s: {_MODEL['model'].info}")
    return _MODEL["model"]


def match_eigenvalues(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pair the eigenvalues of *a* and *b* (assignment on |a_i - b_j|); returns index arrays."""
    cost = np.abs(a[:, None] - b[None, :])
    return scipy.optimize.linear_sum_assignment(cost)


def _attainable_accuracy(sys_pencil, sys_real):
    """((lambda, eps * kappa / |lambda|) of the naive pencil, the same of the balanced companion).

    kappa of a simple eigenvalue of ``A + lambda B`` from its left and right vectors:
    ``(||A|| + |lambda| ||B||) ||x|| ||y|| / |y^H B x|``; of the balanced real companion S_b:
    ``||S_b|| ||x|| ||y|| / |y^H x|`` (LAPACK dgeev balances, zggev only permutes). Positive omega only.
    """
    eps = np.finfo(float).eps
    fo = sys_pencil.to_first_order()
    A, B = np.asarray(fo.A), np.asarray(fo.B)
    mu, Y, X = scipy.linalg.eig(A, B, left=True, right=True)
    lam = -mu
    yBx = np.abs(np.sum(Y.conj() * (B @ X), axis=0))
    kn = (np.linalg.norm(A, 2) + np.abs(lam) * np.linalg.norm(B, 2)) * np.linalg.norm(X, axis=0) * np.linalg.norm(Y, axis=0)
    lf, af = companion_attainable_accuracy(sys_real)
    pn, pf = lam.imag > 0, lf.imag > 0
    return ((lam[pn], eps * kn[pn] / yBx[pn] / np.abs(lam[pn])), (lf[pf], af[pf]))


def bench_eigen(report):
    """Issue 4: full solve vs naive QZ; projected path accuracy; re-evaluation; 200-point sweep."""
    model = _default_model(report)
    system = model.brake.system
    point = model.point(0.7, 6.2)
    sys_at = system.at(point)
    n = system.n
    report.line(f"  coupled DOFs n = {n} (first-order pencil {2 * n} x {2 * n}); projected basis {model.projected.basis.shape[1]}")
    # (a) full solve against the naive scipy.linalg.eig(A, B) of the Appendix A pencil, complex form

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
    report.line(f"  full vs raw naive QZ: max relative difference {err:.2e} over {len(full)} eigenvalues ({err_band:.2e} "
                f"over the {int(inband.sum())} in 500-10000 Hz): the raw pencil's own QZ error, see the bound below")
    # the same QZ on the same pencil after an exact change of units (DOFs scaled to a unit K
    # diagonal, time by gamma): the reference the 1e-8 target is judged against
    eq = spectrum(sys_c, solve_pencil_scaled)
    i2, j2 = match_eigenvalues(eq.eigenvalues, full.eigenvalues)
    rel2 = np.abs(eq.eigenvalues[i2] - full.eigenvalues[j2]) / np.abs(eq.eigenvalues[i2])
    f2 = eq.frequency_hz[i2]
    b2 = (f2 >= 500) & (f2 <= 10000)
    report.record("eigen_full_vs_equilibrated_qz", float(rel2.max()))
    report.target("full solve eigenvalues equal naive QZ (equilibrated pencil) to 1e-8 relative",
                  rel2.max() <= 1e-8 and len(eq) == len(full),
                  f"max relative difference {rel2.max():.2e} over {len(full)} eigenvalues ({rel2[b2].max():.2e} in band)")
    # what limits that agreement: the attainable accuracy eps * kappa of each eigenvalue of the
    # unbalanced naive pencil (zggev only permutes) against the balanced real companion (dgeev)
    bound_n, bound_f = _attainable_accuracy(sys_c, sys_at)
    bi, bj = match_eigenvalues(naive.eigenvalues[i], bound_n[0])
    fi_, fj_ = match_eigenvalues(full.eigenvalues[j], bound_f[0])
    bn = np.empty(len(i))
    bn[bi] = bound_n[1][bj]
    bf = np.empty(len(j))
    bf[fi_] = bound_f[1][fj_]
    rel = np.abs(naive.eigenvalues[i] - full.eigenvalues[j]) / np.abs(naive.eigenvalues[i])
    ratio = rel / (bn + bf)
    w = int(np.argmax(rel))
    report.line(f"  eps*cond bound: naive pencil median {np.median(bn):.1e} (in band {np.median(bn[inband]):.1e}, max "
                f"{bn[inband].max():.1e}), full path median {np.median(bf):.1e} (max {bf.max():.1e}); worst difference "
                f"{rel[w]:.2e} at {fi[w]:.0f} Hz, where eps*cond = {bn[w]:.1e} (naive) + {bf[w]:.1e} (full)")
    # sqrt(2n): the growth factor of a norm-wise backward error of QZ / QR on a 2n x 2n problem
    report.target("full vs naive difference within sqrt(2n) x the attainable accuracy eps*cond of each eigenvalue",
                  bool(ratio.max() <= np.sqrt(2 * n)),
                  f"max difference / bound {ratio.max():.2f} ({ratio[inband].max():.3f} in band), sqrt(2n) = {np.sqrt(2 * n):.1f}")
    # projected path accuracy in the band, away from the point where its basis was enriched
    lo, hi = 500.0, 10000.0
    names = list(model.brake.stationary.spring_names)
    new = model.point(0.55, 3.0, {names[0]: 1.3 * system.nominal_values[names[0]]} if names else None)
    report.line("  projected path checked at mu = 0.55, Omega = 3 rad/s" + (f", {names[0]} x 1.3" if names else "")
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


def bench_stationary(report):
    """Issue 3: build and Craig-Bampton-reduce the default and the fine reference brake.

    Prints per mesh the DOFs, contact nodes, reduced size, build and reduction time (with the
    reduction's stages), the sparse solver used and the peak RSS of the process, with PASS/MISS
    against the targets: default under 30 s; fine (>= 200,000 DOFs) under 5 minutes and 8 GB. The
    fine mesh is reduced without the dense expansion (``keep_expansion=False``: n_full x n_reduced
    doubles, 2.7 GB). ``solver="auto"`` uses PARDISO for it when pypardiso is installed
    (``pip install '.[fast]'``), else SuperLU (slower, with a larger factor of the fine interior);
    above 50,000 interior DOFs through the Woodbury interior. After
    each timing (not counted in it): the reduced frequencies below 10 kHz against the full model's
    (eigsh, shift-invert with the same back end; the fine one only with PARDISO), target 0.5 %,
    and for the default mesh plain Craig-Bampton beside them.
    """
    for mesh, limit_s in (("default", 30.0), ("fine", 300.0)):
        fine = mesh == "fine"
        if fine and not pardiso_available():
            report.line(f"  fine: pypardiso is not installed (pip install '.[fast]'): its {SPLU_AUTO_LIMIT:,}+ DOF interior "
                        "is factorised by SuperLU (slower, ~4.5 GB factor)")
        load = os.getloadavg()[0]
        t0, c0 = time.perf_counter(), time.process_time()
        model = reference_brake(mesh)
        t_build = time.perf_counter() - t0
        t1 = time.perf_counter()
        red = craig_bampton(model, band_top_hz=10e3, keep_expansion=not fine)
        t_red = time.perf_counter() - t1
        cpu = time.process_time() - c0  # all threads: with other jobs on the 2 cores, wall time > CPU time
        total = t_build + t_red
        rss = peak_rss_mib()
        sec = red.seconds
        report.record(f"stationary_{mesh}", {"dofs": model.n, "contact_nodes": len(model.contacts), "reduced": red.model.n,
                                             "modes": red.n_modes, "build_s": t_build, "reduction_s": t_red,
                                             "stages_s": dict(sec), "solver": red.solver, "peak_rss_mib": rss, "load": load,
                                             "cpu_s": cpu})
        report.line(f"  {mesh}: {model.n:,} DOFs, {len(model.contacts)} contact nodes -> reduced {red.model.n} "
                    f"(boundary {red.n_boundary}, {red.n_modes} fixed-interface modes), solver {red.solver}; "
                    f"build {t_build:.1f} s, reduction {t_red:.1f} s (factorise {sec['factorize']:.1f}, modes {sec['modes']:.1f}, "
                    f"constraint modes {sec['constraint_modes']:.1f}); CPU {cpu:.1f} s; peak RSS {rss:,.0f} MiB; load {load:.1f} at start"
                    + (", expansion not kept" if fine else ""))
        report.target(f"{mesh} model built and reduced under {limit_s:g} s", total < limit_s, f"{total:.1f} s")
        if not fine or pardiso_available():  # the fine model's eigsh wants PARDISO's factor
            _bench_reduction_accuracy(report, model, red, mesh)
        if fine:
            report.target("fine model >= 200,000 DOFs under 8 GB", model.n >= 200_000 and rss < 8192,
                          f"{model.n:,} DOFs, peak RSS {rss / 1024:.2f} GiB")
        del model, red


def _bench_reduction_accuracy(report, model, red, mesh: str, band_top_hz: float = 10e3):
    """Reduced frequencies below the band top against the full sparse model (eigsh), and plain CB beside them."""
    t0 = time.perf_counter()
    K = model.stiffness_matrix().tocsc()
    fact = factorize_spd(K, "auto")  # shift-invert at 0 with the reduction's own back end
    k = 20
    while True:  # enough eigenpairs to pass the band top
        lam = spla.eigsh(K, k=k, M=model.mass.tocsc(), sigma=0.0, OPinv=fact.as_operator(), return_eigenvectors=False, tol=1e-12)
        full = np.sqrt(np.sort(np.abs(lam))) / (2 * np.pi)
        if full[-1] > band_top_hz or k >= model.n - 2:
            break
        k = min(2 * k, model.n - 2)
    t_full = time.perf_counter() - t0
    sel = full < band_top_hz

    def band_error(r):
        M, K = (_dense(a) for a in (r.model.mass, r.model.stiffness_matrix()))
        w = scipy.linalg.eigh(K, M, eigvals_only=True, subset_by_index=[0, int(sel.sum()) - 1])
        return np.sqrt(np.abs(w)) / (2 * np.pi) / full[sel] - 1

    fact.close()
    plain = mesh != "fine"  # plain Craig-Bampton beside it, where a second reduction is cheap
    err = band_error(red)
    text = (f"  {mesh}: {int(sel.sum())} modes below {band_top_hz:g} Hz (full eigsh {t_full:.1f} s); largest error "
            f"{100 * err.max():.4f} % with {red.n_residual} residual-inertia vectors ({red.model.n} DOFs, {red.solver}), "
            f"lowest {100 * err.min():.2e} %")
    rec = {"max_error": float(err.max()), "min_error": float(err.min()), "modes": int(sel.sum())}
    if plain:
        e0 = band_error(craig_bampton(model, band_top_hz=band_top_hz, keep_expansion=False, residual_vectors=0))
        text += f"; plain Craig-Bampton {100 * e0.max():.3f} % ({red.model.n - red.n_residual} DOFs)"
        rec["plain_max_error"] = float(e0.max())
    report.line(text)
    report.record(f"stationary_{mesh}_accuracy", rec)
    # a Ritz method gives upper bounds; the Woodbury interior's rounding may put one 1e-4 below
    report.target(f"{mesh}: reduced frequencies within 0.5 % of the full model below the band top (default cut-off)",
                  bool(err.max() <= 5e-3 and err.min() > -1e-4), f"max {100 * err.max():.4f} %")


def bench_fmu(report):
    """Issue 6: a doStep with changed inputs on the default brake's projected system, and the build."""
    model = _default_model(report)
    r = run_fmu(model.projected.system, mu=0.7, omega=6.2, band_hz=(500.0, 10000.0))
    report.record("fmu", r)
    report.target("FMU doStep with changed inputs under 100 ms", r["step_changed_median_s"] < 0.1,
                  f"median {1e3 * r['step_changed_median_s']:.1f} ms (max {1e3 * r['step_changed_max_s']:.1f} ms) "
                  f"for {r['n']} projected DOFs; library solve {1e3 * r['library_solve_median_s']:.1f} ms")
    report.target("FMU build under 30 s", r["build_s"] < 30, f"{r['build_s']:.2f} s (frozen model built beforehand)")


def bench_transient(report):
    """Issue 5: verification of the default case, and solve_ivp against exact expm stepping."""
    sys2 = two_dof(c=0.0)
    r = benchmark_expm(sys2.at(sys2.point(1.3 * two_dof_threshold(), 0.0)), t_end=0.05)
    report.record("transient_expm_2dof", r)
    report.line(f"  2-DOF: solve_ivp ({r['method']}, rtol {r['rtol']:g}) {r['seconds_solve_ivp']:.3f} s, expm stepping "
                f"{r['seconds_expm']:.3f} s (ratio {r['speed_ratio']:.1f}), max relative difference {r['max_rel_error']:.2e}")
    model = _default_model(report)
    t0 = time.perf_counter()
    try:
        # the band filter removes the friction-layer modes above 12 kHz (transient.filtering); the
        # disc-frame records cover 10 periods (their explicit steps are paced by the ~130 kHz top mode)
        res = verify(model.brake, model.point(0.7, 6.2), top=3, band_hz=(500.0, 10000.0), disc_frame_cycles=10)
        ok = res.passed()
        for note in res.notes:
            report.line(f"  note: {note}")
        detail = f"{time.perf_counter() - t0:.1f} s; " + "; ".join(
            f"{c.predicted.imag / (2 * np.pi):.0f} Hz: sigma Eq. 24 {c.sigma_error:.1e}, disc frame "
            f"{c.disc_sigma_error:.1e} (relative)" for c in res.checks)
    except ValueError as exc:  # e.g. out-of-band modes that grow far faster than the band's
        ok, detail = False, f"not verifiable: {exc}"
    report.target("default case: top 3 unstable modes verified in the time domain under 60 s",
                  ok and time.perf_counter() - t0 < 60, detail)


def bench_propensity(report):
    """Issue 9: Monte Carlo samples per second on the default brake (1, 2 local workers, 2-worker LocalCluster)."""
    model = _default_model(report)
    cfg = default_config()
    t0 = time.perf_counter()
    evaluator = brake_evaluator(model, cfg)
    spec = spec_from_config(cfg)  # the built-in example inputs, Table IV bands + 200 Hz
    report.line(f"  evaluator (projected system, damping ratios as parameters) {time.perf_counter() - t0:.1f} s; "
                f"inputs {', '.join(spec.names)}; {model.projected.basis.shape[1]} projected DOFs")
    # accuracy of a re-evaluation at the paper's lowest pad modulus: (a) against the full solve of
    # the same coupled model (the projection basis alone), (b) against the model rebuilt at that
    # modulus (Craig-Bampton of the projected pad term and the static contact state too)
    values = {"mu": 0.7, "pad_modulus": 5.4e9, "stationary_damping_ratio": 0.002}
    lam = evaluator(values)
    t_sample = best_of(lambda: evaluator(values), 3)

    def errors(ref):
        f = lam.imag / (2 * np.pi)
        sel = lam[(f >= 300.0) & (f <= 10200.0)]
        i, j = match_eigenvalues(ref.eigenvalues, sel)
        df = np.max(np.abs(sel[j].imag / ref.eigenvalues[i].imag - 1))
        ds = np.max(np.abs(sel[j].real - ref.eigenvalues[i].real)) / max(np.max(np.abs(ref.sigma)), 1e-300)
        inb = sel[(sel.imag >= 2 * np.pi * 500.0) & (sel.imag <= 2 * np.pi * 10000.0)]
        n_u = int(np.sum(inb.real > 1e-9 * np.abs(inb))), int(ref.unstable_mask().sum())
        return df, ds, len(i) == len(ref), n_u

    full_sys = model.brake.system  # the same parameters, not projected
    at = {k: values[k] for k in ("pad_modulus", "stationary_damping_ratio")}
    full = spectrum(full_sys.at(full_sys.point(0.7, evaluator.omega, at))).band(500.0, 10000.0)
    df, ds, same_n, _ = errors(full)
    report.target("re-evaluation at pad_modulus 5.4 GPa, damping 0.2 %: projected vs full solve of the coupled model, "
                  "frequency within 0.5 %, sigma within 1 % of the largest |sigma|", df <= 5e-3 and ds <= 1e-2 and same_n,
                  f"max {100 * df:.3f} %, {100 * ds:.3f} % over {len(full)} modes in 500-10000 Hz; a sample {1e3 * t_sample:.0f} ms")
    cfg2 = default_config()
    cfg2["stationary"]["pad_modulus"] = values["pad_modulus"]
    cfg2["analysis"]["stationary_damping_ratio"] = values["stationary_damping_ratio"]
    t1 = time.perf_counter()
    rebuilt = build_model(cfg2, projected=False)
    ref = spectrum(rebuilt.brake.system.at(rebuilt.point(0.7, evaluator.omega))).band(500.0, 10000.0)
    df, ds, _, (nu, nu_ref) = errors(ref)
    report.line(f"  the same against the model rebuilt at 5.4 GPa ({time.perf_counter() - t1:.0f} s; static contact "
                f"re-solved: {rebuilt.info.get('contact_nodes_active')} active contact nodes, nominal "
                f"{model.info.get('contact_nodes_active')}): frequency max {100 * df:.2f} %, sigma max {100 * ds:.1f} % "
                f"of the largest |sigma|, unstable modes {nu} vs {nu_ref} (a re-evaluation keeps the nominal contact "
                f"state and the Craig-Bampton basis)")
    del rebuilt

    def timed(executor, n, seed):
        marks = []
        t = time.perf_counter()
        res = run_propensity(evaluator, spec, n, seed=seed, executor=executor,
                             progress=lambda done, total: marks.append((time.perf_counter() - t, done)))
        total = time.perf_counter() - t
        first = next((m for m in marks if m[1] > 0), marks[-1])
        steady = (n - first[1]) / max(total - first[0], 1e-9) if n > first[1] else n / total
        startup = max(total - n / steady, 0.0)
        return res, total, steady, startup

    rows = {}

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    report.line(f"  load average {load:.1f} on {os.cpu_count()} cores (other jobs share the machine)")
    cpu0 = time.process_time()
    runs = [("1 local worker (in process)", SerialExecutor(), 64), ("2 local workers", LocalExecutor(2), 256)]
    for label, ex, n in runs:
        res, total, rate, startup = timed(ex, n, 1)
        rows[label] = (rate, startup)
        report.line(f"  {label}: {n} samples in {total:.1f} s, {rate:.1f} samples/s steady, start-up {startup:.1f} s")
        if isinstance(ex, SerialExecutor):
            cpu = (time.process_time() - cpu0) / n
            report.line(f"    CPU time {1e3 * cpu:.0f} ms per sample: {os.cpu_count()} idle cores would do 10,000 "
                        f"samples in {10000 * cpu / (os.cpu_count() or 1) / 60:.1f} min")
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        report.line("  Dask not installed (pip install 'squeal[dask]'): LocalCluster skipped")
    else:
        t = time.perf_counter()
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
                Client(cluster) as client:
            t_cluster = time.perf_counter() - t
            res_d, total, rate, startup = timed(DaskExecutor(client=client), 256, 1)
        rows["2-worker Dask LocalCluster"] = (rate, startup)
        same = np.array_equal(res_d.hit, res.hit) and np.array_equal(res_d.max_sigma, res.max_sigma, equal_nan=True)
        report.line(f"  2-worker Dask LocalCluster (processes): 256 samples in {total:.1f} s, {rate:.1f} samples/s "
                    f"steady, start-up {startup:.1f} s (+ cluster {t_cluster:.1f} s); same numbers as the local pool: {same}")
    report.line("  P(unstable mode) per band (2 local workers, 256 samples): " + "; ".join(
        f"{b['label']} {b['probability']:.2f} [{b['ci_low']:.2f}, {b['ci_high']:.2f}]" for b in res.bands))
    best = max(rows, key=lambda k: rows[k][0])
    rate, startup = rows[best]
    projected = startup + 10000 / rate
    report.record("propensity", {k: {"samples_per_s": v[0], "startup_s": v[1]} for k, v in rows.items()})
    report.target("10,000 samples within 15 minutes", projected <= 900,
                  f"projected {projected / 60:.1f} min with {best} ({rate:.1f} samples/s; "
                  + ", ".join(f"{k} {v[0]:.1f}/s" for k, v in rows.items()) + ")")


def bench_disc(report):
    """Issue 7: all modes up to 16 kHz of the default top-hat disc (axisymmetric solid) against the Kirchhoff plate."""
    f_max = 16e3
    disc = TopHatDisc()
    solve = lambda: disc.modes(None, None, max_frequency=2 * np.pi * f_max)  # noqa: E731
    t_ax = best_of(solve, repeat=2)
    modes = solve()
    mesh = disc.mesh()
    plate = AnnularPlate(0.045, 0.133, 0.012, 1.2e11, 0.211, 7200.0, InnerEdge.clamped())
    kmax, lmax = 2, 10
    while True:  # widen until the last nodal-circle and nodal-diameter families lie above f_max
        pm = plate.modes(range(kmax + 1), lmax)
        if pm.frequency_hz[pm.k == kmax].min() > f_max and pm.frequency_hz[np.abs(pm.l) == lmax].min() > f_max:
            break
        kmax, lmax = kmax + 1, lmax + 2
    t_pl = best_of(lambda: plate.modes(range(kmax + 1), lmax), repeat=2)
    n_pl = int(np.sum(pm.frequency_hz < f_max))
    counts = ", ".join(f"{k} {int(np.sum(modes.kind == k))}" for k in KINDS)
    report.line(f"  top-hat disc: {mesh.n_elements} 9-node elements, {3 * mesh.n_nodes} DOFs per family; "
                f"{len(modes)} modes below {f_max / 1e3:.0f} kHz in families l = 0..{int(np.abs(modes.l).max())} ({counts})")
    report.line(f"  Kirchhoff plate (a = 45 mm, clamped): {n_pl} modes below {f_max / 1e3:.0f} kHz")
    report.line(f"  time: axisymmetric solid {t_ax:.2f} s, plate {t_pl:.3f} s, ratio {t_ax / t_pl:.1f}")
    report.record("disc_axisymmetric_s", t_ax)
    report.record("disc_plate_s", t_pl)
    report.record("disc_time_ratio", t_ax / t_pl)
    report.record("disc_modes_below_16khz", {"axisymmetric": len(modes), "plate": n_pl})
    report.target("all top-hat modes up to 16 kHz", len(modes) > 0 and modes.frequency_hz.max() < f_max,
                  f"{len(modes)} modes, highest {modes.frequency_hz.max():.0f} Hz, {t_ax:.2f} s")
    try:  # the slow test: a 3-D solid (scikit-fem, 20-node hexahedra) of the same disc
        from ..disc.solid3d import solid_3d_comparison

        t0 = time.perf_counter()
        rows = solid_3d_comparison(disc, families=range(5), band_hz=9000.0, element_size=0.004, sectors=16)
        t_3d = time.perf_counter() - t0
    except ImportError as exc:
        report.line(f"  3-D check skipped: {exc}")
        return
    errs = [abs(float(np.mean(f3)) / fa - 1.0) for _, _, fa, f3 in rows]
    for (lab, kind, fa, f3), e in zip(rows, errs):
        report.line(f"    {lab:8s} {kind:20s} axisymmetric {fa:8.1f} Hz   3-D {' / '.join(f'{x:.1f}' for x in f3)} Hz   {100 * e:.2f} %")
    report.record("disc_3d_max_error", max(errs))
    report.target("3-D solid within 2 % for the modes of l = 0..4 below 9 kHz", max(errs) <= 0.02,
                  f"{len(rows)} modes, max {100 * max(errs):.2f} %, 3-D model {t_3d:.1f} s")


def bench_threads(report):
    """Issue 14: the same solves with one BLAS thread and with the BLAS default (one per core), in this process.

    threadpoolctl's ``threadpool_limits`` switches the count around each timing, so both run on
    the same model, machine and load; the ratio decides :data:`squeal.threads.DEFAULT_THREADS`.
    """
    from threadpoolctl import threadpool_limits

    model = _default_model(report)
    point = model.point(0.7, 6.2)
    sys_full = model.brake.system.at(point)
    sys_proj = model.projected.system.at(point)
    M, _, K = (_dense(a) for a in model.brake.system.matrices(model.brake.system.point(0.0, 0.0)))
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on every platform
        cores = os.cpu_count() or 1
    setting = current()
    report.line(f"  squeal's setting: {setting.describe() if setting else 'not configured (library use)'}; "
                f"default {DEFAULT_THREADS}; BLAS default {cores} (one per core)")
    cases = {
        f"full eigen solve (companion {2 * sys_full.n} x {2 * sys_full.n})": lambda: spectrum(sys_full, solve_standard),
        f"projected eigen solve ({2 * sys_proj.n} x {2 * sys_proj.n}), eigenvalues only":
            lambda: spectrum(sys_proj, solve_standard, vectors=False),
        f"real modes at mu = 0 (eigh, {M.shape[0]} DOFs)": lambda: scipy.linalg.eigh(K, M),
    }
    out = {}
    for name, fn in cases.items():
        t = {}
        for n in sorted({1, cores}):
            with threadpool_limits(limits=n):
                t[n] = best_of(fn, repeat=3)
        ratio = t[cores] / t[1]
        out[name] = {"seconds_1_thread": t[1], f"seconds_{cores}_threads": t[cores], "ratio_default_over_1": ratio}
        report.line(f"  {name}: 1 thread {1e3 * t[1]:.1f} ms, {cores} threads {1e3 * t[cores]:.1f} ms "
                    f"(ratio {ratio:.2f}; < 1: threads help)")
    report.record("threads", {"cores": cores, "setting": setting.describe() if setting else None, "cases": out})

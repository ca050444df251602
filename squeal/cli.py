"""The ``squeal`` command: one entry point, one subcommand per job.

Bad input of any kind prints one line ``squeal: error: ...`` on standard error and exits with
status 2, without a traceback and without leaving partial output files.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from .errors import SquealError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse's own default prints the usage too)
        self.exit(2, f"squeal: error: {message}\n")


def _cmd_disc(args) -> int:
    from .model.config import disc_from_config, load_config, plate_from_config
    from .core.coupling import disc_kinds
    from .errors import ParameterError

    cfg = load_config(args.config)
    if args.json:
        from .io import check_output

        check_output(args.json, "--json")
    plate = plate_from_config(cfg)
    d = cfg["disc"]
    if args.fit and (d["model"] != "plate" or d["in_plane_modes"]):
        raise ParameterError("--fit tunes the Kirchhoff plate's edge springs and thickness: use [disc] model = \"plate\" "
                             "without in_plane_modes (the top-hat disc: squeal.disc.fit.fit_top_hat)")
    modes = disc_from_config(cfg)
    out = {"plate": _plate_dict(plate), "model": d["model"], "modes": _modes_list(modes)}
    print(_plate_line(plate) if d["model"] == "plate" else f"disc model '{d['model']}' of the [disc] section")
    print(f"{len(modes)} modes (k in {sorted(set(modes.k.tolist()))}, |l| <= {d['max_nodal_diameters']})")
    if d["model"] == "plate" and not d["in_plane_modes"]:
        print(f"{'k':>3} {'l':>4} {'frequency_hz':>14}")
        for k, l, f in zip(modes.k, modes.l, modes.frequency_hz):
            print(f"{k:>3} {l:>4} {f:>14.1f}")
    else:  # beside the Kirchhoff plate of the same [disc] section, where the label has one
        ref = plate.modes(nodal_circles=sorted({int(k) for k in modes.k if k < 100}), max_nodal_diameters=d["max_nodal_diameters"])
        kirchhoff = {(int(k), int(l)): f for k, l, f in zip(ref.k, ref.l, ref.frequency_hz)}
        kinds = np.asarray(disc_kinds(modes))
        print(f"{'k':>3} {'l':>4} {'kind':<20} {'frequency_hz':>14} {'kirchhoff_hz':>13} {'shift_%':>8}")
        for k, l, t, f in zip(modes.k, modes.l, kinds, modes.frequency_hz):
            fk = kirchhoff.get((int(k), int(l))) if t == "out_of_plane" else None
            tail = f"{fk:>13.1f} {100 * (f / fk - 1):>8.2f}" if fk else ""
            print(f"{k:>3} {l:>4} {t:<20} {f:>14.1f} {tail}")
    if args.fit:
        from .measurements import read_measurements
        from .progress import Progress
        from .studies.tuning import fit_disc

        meas = read_measurements(args.fit)
        bar = Progress(1, "fitting")
        fit = fit_disc(plate, meas, progress=bar)
        bar.close()
        print()
        print(f"Fit to {args.fit} ({len(fit.rows)} disc modes): bounded least squares on relative residuals")
        for name, unit in (("translational_stiffness", "N/m^2"), ("rotational_stiffness", "N/rad"), ("thickness", "m")):
            if any(name in b for b in fit.at_bound):
                print(f"  {name:<24} {fit.values[name]:.4g} {unit} (at its bound: no standard error)")
            elif not math.isfinite(fit.std_errors[name]):
                print(f"  {name:<24} {fit.values[name]:.4g} {unit} (no standard error: as many rows as parameters "
                      "or a singular fit)")
            else:
                print(f"  {name:<24} {fit.values[name]:.4g} +- {fit.std_errors[name]:.2g} {unit}")
        print(f"  RMS relative residual {100 * fit.rms:.2f} %, worst {100 * fit.max_abs_residual:.2f} %")
        print(f"{'k':>3} {'l':>4} {'measured_hz':>12} {'model_hz':>10} {'residual_%':>11}  label")
        for r in fit.rows:
            print(f"{r.k:>3} {r.l:>4} {r.measured_hz:>12.1f} {r.model_hz:>10.1f} {100 * r.residual:>11.2f}  {r.label}")
        out["fit"] = {
            "measurements": str(args.fit),
            "values": fit.values,
            "std_errors": fit.std_errors,
            "log10_std_errors": fit.log10_std_errors,
            "at_bound": list(fit.at_bound),
            "rms_relative_residual": fit.rms,
            "rows": [
                {"line": r.line, "label": r.label, "k": r.k, "l": r.l, "measured_hz": r.measured_hz,
                 "model_hz": r.model_hz, "residual": r.residual}
                for r in fit.rows
            ],
            "fitted_plate": _plate_dict(fit.plate),
        }
    if args.json:
        from .io import write_json

        write_json(args.json, out)
        print(f"wrote {args.json}")
    return 0


def _say(quiet):
    import time

    t0 = time.perf_counter()

    def say(step):
        if not quiet:
            print(f"[{time.perf_counter() - t0:6.1f} s] {step}", file=sys.stderr, flush=True)

    return say


def _load(args):
    from .model.config import load_config

    return load_config(getattr(args, "config", None))


def _cmd_analyze(args) -> int:
    from pathlib import Path

    from .model.build import build_model, solve_point
    from .paper import table4_bands
    from .studies.analyze import compare_table4
    from .io import OutputSet, check_output, write_json
    from .plots import plot_noise_index

    cfg = _load(args)
    if args.solver:
        cfg["analysis"]["solver"] = args.solver
    outdir = Path(args.out)
    json_path = Path(args.json) if args.json else outdir / "analysis.json"
    check_output(json_path, "--json" if args.json else "--out")
    check_output(outdir / "noise_index.png", "--out")
    a = cfg["analysis"]
    say = _say(args.quiet)
    model = build_model(cfg, progress=say)
    info = model.info
    print(f"stationary DOFs {info['stationary_dofs']}"
          + (f", reduced {info['reduced_dofs']} ({info['fixed_interface_modes']} fixed-interface modes)" if "reduced_dofs" in info else "")
          + (f", contact nodes {info['contact_nodes_active']}/{info['contact_nodes_total']}" if "contact_nodes_total" in info else "")
          + f", disc modes {info['disc_modes']}, coupled DOFs {info['coupled_dofs']}"
          + (f", projected {info['projected_dofs']}" if "projected_dofs" in info else ""))
    band = tuple(a["band_hz"])
    results = []
    for omega in a["disc_speeds"]:
        for mu in a["friction_coefficient"]:
            say(f"eigen solve mu = {mu:g}, Omega = {omega:g} rad/s")
            results.append(solve_point(model, model.point(mu, omega), band))
    out = {"config": cfg.get("_path", "built-in default"), "model": info, "band_hz": list(band), "operating_points": []}
    for r in results:
        s, p = r.spectrum, r.spectrum.point
        u = s.unstable()
        print(f"\nmu = {p.mu:g}, Omega = {p.omega:g} rad/s: {len(s)} modes in {band[0]:g}-{band[1]:g} Hz, {u.size} unstable")
        if u.size:
            print(f"{'frequency_hz':>12} {'sigma_per_s':>12} {'noise_index':>12}  {'dominant':<20} nodal diameters (share of disc energy)")
        for i in u:
            part = r.participation[i]
            nd = ", ".join(f"{l} ({sh:.2f})" for l, sh in part.nodal_diameters[:2])
            print(f"{s.frequency_hz[i]:>12.1f} {s.sigma[i]:>12.4g} {s.noise_index[i]:>12.4g}  {part.dominant:<20} {nd}")
        d = r.to_dict()
        d["table4"] = compare_table4(s.frequency_hz[u])
        out["operating_points"].append(d)
    print("\nTable IV (experimental squeal, paper) + 200 Hz against the predicted unstable frequencies:")
    for r, d in zip(results, out["operating_points"]):
        hits = sum(b["hit"] for b in d["table4"])
        line = "; ".join(
            f"{b['target_low_hz']:.0f}-{b['target_high_hz']:.0f} Hz: {'hit' if b['hit'] else 'miss'}"
            + (f" ({b['nearest_unstable_hz']:.0f})" if np.isfinite(b["nearest_unstable_hz"]) else "")
            for b in d["table4"])
        print(f"  Omega = {r.spectrum.point.omega:g}, mu = {r.spectrum.point.mu:g}: {hits}/4 bands hit. {line}")
    with OutputSet():
        plot_noise_index(results, outdir / "noise_index.png", bands=table4_bands(), title="Predicted unstable modes")
        write_json(json_path, out)
    print(f"wrote {json_path} and {outdir / 'noise_index.png'}")
    return 0


def _cmd_discs(args) -> int:
    from pathlib import Path

    from .studies.discs import DEFAULT_VARIANTS, compare_discs, plot_comparison, variants_named
    from .io import OutputSet, check_output, write_json

    variants = variants_named(args.variants) if args.variants else DEFAULT_VARIANTS
    cfg = _load(args)
    outdir = Path(args.out)
    json_path = Path(args.json) if args.json else outdir / "discs.json"
    check_output(json_path, "--json" if args.json else "--out")
    check_output(outdir / "discs.png", "--out")
    result = compare_discs(cfg, variants, progress=_say(args.quiet))
    print("\n".join(result.summary()))
    with OutputSet():
        write_json(json_path, result.to_dict())
        plot_comparison(result, outdir / "discs.png")
    print(f"wrote {json_path} and {outdir / 'discs.png'}")
    return 0


def _parse_values(text: str) -> np.ndarray:
    """'a:b:n' (n points from a to b) or 'v1,v2,...'."""
    from .errors import ParameterError

    try:
        if ":" in text:
            a, b, n = text.split(":")
            vals = np.linspace(float(a), float(b), int(n))
        else:
            vals = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise ParameterError(f"--values '{text}' is not 'start:stop:count' or a comma-separated list") from None
    if vals.size == 0 or not np.all(np.isfinite(vals)):
        raise ParameterError(f"--values '{text}' gives no finite values")
    return vals


def _cmd_sweep(args) -> int:
    from pathlib import Path

    from .model.build import build_model
    from .model.config import declared_springs
    from .errors import ParameterError, nearest
    from .io import OutputSet, check_output
    from .plots import plot_sweep
    from .progress import Progress
    from .studies.sweep import sweep

    cfg = _load(args)
    values = _parse_values(args.values)
    springs = declared_springs(cfg)  # the reference brake's and an imported model's are known before the build
    if springs is not None and args.param not in ("mu", "omega") + springs:
        valid = ("mu", "omega") + springs
        raise ParameterError(f"--param '{args.param}' is not mu, omega or a stiffness of the model"
                             f"{nearest(args.param, valid)}; valid: {', '.join(valid)}")
    if args.param != "omega" and np.any(values < 0):  # mu and stiffnesses (Omega's sign is the sense of rotation)
        what = "mu" if args.param == "mu" else f"stiffness '{args.param}'"
        raise ParameterError(f"--values '{args.values}': {what} must be >= 0 but found {values.min():g}")
    out = Path(args.out)
    stem = f"sweep_{args.param}"
    for ext in ("csv", "json", "png"):
        check_output(out / f"{stem}.{ext}", "--out")
    say = _say(args.quiet)
    model = build_model(cfg, projected=not args.full, progress=say)
    system = model.brake.system if args.full else model.projected.system
    if args.param not in ("mu", "omega"):
        system.point(0.0, 0.0, {args.param: 1.0})  # unknown stiffness: refused with the nearest name
    a = cfg["analysis"]
    mu = a["friction_coefficient"][0] if args.mu is None else args.mu
    omega = a["disc_speeds"][-1] if args.omega is None else args.omega
    say(f"sweep of {args.param} over {values.size} points")
    bar = Progress(values.size, "sweep")
    sw = sweep(system, args.param, values, mu=mu, omega=omega, band_hz=tuple(a["band_hz"]), progress=bar)
    bar.close()
    unit = {"mu": "", "omega": "rad/s"}.get(args.param, "N/m")
    with OutputSet():
        sw.write_csv(out / f"{stem}.csv")
        sw.write_json(out / f"{stem}.json")
        plot_sweep(sw, out / f"{stem}.png", unit=unit, band_hz=tuple(a["band_hz"]))
    unstable = np.nanmax(sw.sigma, axis=1) > 0
    print(f"{sw.eigenvalues.shape[0]} tracked modes, {int(unstable.sum())} unstable somewhere in the sweep")
    for t in np.flatnonzero(unstable):
        k = int(np.nanargmax(sw.sigma[t]))
        first = int(np.flatnonzero(sw.sigma[t] > 0)[0])
        print(f"  track {t}: unstable from {args.param} = {values[first]:.4g}; max sigma {sw.sigma[t, k]:.4g} 1/s "
              f"at {sw.frequency_hz[t, k]:.1f} Hz ({args.param} = {values[k]:.4g})")
    print(f"wrote {out / (stem + '.csv')}, {out / (stem + '.json')}, {out / (stem + '.png')}")
    return 0


def _cmd_tune(args) -> int:
    from pathlib import Path

    from .model.build import build_model
    from .paper import table4_bands
    from .studies.brake_tuning import MAX_SAMPLES, TABLE3_SPRINGS, BandTarget, tune_springs
    from .core.eigen import spectrum
    from .errors import ParameterError
    from .io import OutputSet, atomic_write, check_output, write_json
    from .progress import Progress

    cfg = _load(args)
    if not 1 <= args.samples <= MAX_SAMPLES:
        raise ParameterError(f"--samples must be in [1, {MAX_SAMPLES}] but found {args.samples}")
    if not math.isfinite(args.shift):
        raise ParameterError(f"--shift must be a finite number of Hz but found {args.shift}")
    out = Path(args.out)
    for name in ("tuned.json", "tuned_springs.toml"):
        check_output(out / name, "--out")
    say = _say(args.quiet)
    model = build_model(cfg, projected=True, progress=say)
    values = model.brake.system.spring_values
    defaults = {n: values[n] for n in TABLE3_SPRINGS if n in values and values[n] > 0}
    mu = cfg["analysis"]["friction_coefficient"][0]
    omega = min(cfg["analysis"]["disc_speeds"], key=abs)
    targets = [BandTarget(b["low_hz"] + args.shift, b["high_hz"] + args.shift, f"{b['level_db']:g} dB") for b in table4_bands()]

    def fast(springs):
        s = model.projected.solve(model.point(mu, omega, springs)).band(500, 8000)
        return s.frequency_hz[s.unstable_mask()]

    def full(springs):
        s = spectrum(model.brake.system.at(model.point(mu, omega, springs))).band(500, 8000)
        return s.frequency_hz[s.unstable_mask()]

    say(f"tuning {len(defaults)} stiffnesses over {args.samples} samples (mu = {mu:g}, Omega = {omega:g} rad/s)")
    bar = Progress(args.samples, "tune")
    res = tune_springs(fast, defaults, targets, samples=args.samples, seed=args.seed, verify=full, progress=bar)
    bar.close()
    print(f"targets: Table IV bands + {args.shift:g} Hz; cost {res.default_cost:.2f} at the defaults -> {res.cost:.2f} "
          f"after {res.evaluations} evaluations (full solve at the end points)")
    print(f"{'band_hz':>13} {'default: nearest':>17} {'tuned: nearest':>15}  result")
    for b0, b1 in zip(res.default_bands, res.bands):
        lo, hi = b1["band"]
        n0 = "-" if b0["nearest_unstable_hz"] is None else f"{b0['nearest_unstable_hz']:.0f}"
        n1 = "-" if b1["nearest_unstable_hz"] is None else f"{b1['nearest_unstable_hz']:.0f}"
        print(f"{lo:>6.0f}-{hi:<6.0f} {n0:>17} {n1:>15}  {'hit' if b1['hit'] else 'miss by %.0f Hz' % b1['distance_hz']}")
    print("tuned stiffnesses:")
    for n, v in res.springs.items():
        print(f"  {n:<26} {v:.4g}  (default {defaults[n]:.4g})")
    text = "[springs]\n" + "".join(f"{n} = {v:.6g}\n" for n, v in res.springs.items())
    with OutputSet():
        write_json(out / "tuned.json", {"springs": res.springs, "defaults": defaults, "bands": res.bands,
                                        "default_bands": res.default_bands, "unstable_hz": res.unstable_hz,
                                        "mu": mu, "omega_rad_s": omega, "cost": res.cost, "default_cost": res.default_cost})
        atomic_write(out / "tuned_springs.toml", lambda tmp: Path(tmp).write_text(text))
    print(f"wrote {out / 'tuned.json'} and {out / 'tuned_springs.toml'} (a [springs] table for a configuration)")
    return 0


def _cmd_bench(args) -> int:
    from .bench import BENCHMARKS, run
    from .errors import ParameterError, nearest

    names = args.names or ["all"]
    for n in names:
        if n != "all" and n not in BENCHMARKS:
            raise ParameterError(f"unknown benchmark '{n}'{nearest(n, BENCHMARKS)}; valid: {sorted(BENCHMARKS)}")
    if args.json:
        from .io import check_output

        check_output(args.json, "--json")
    report = run(names)
    if args.json:
        from .io import write_json

        write_json(args.json, report.results)
    print(f"\n{len(report.failed)} target(s) missed" + (f": {', '.join(report.failed)}" if report.failed else ""))
    return 0


def _cmd_verify(args) -> int:
    from pathlib import Path

    from transient import plot_verification, verify
    from transient.verify import check_arguments

    from .model.build import build_model
    from .io import OutputSet, check_output, write_json

    cfg = _load(args)
    check_arguments(args.top, args.threshold, args.disc_cycles,
                    names=("--top", "--threshold", "--disc-cycles"))
    a = cfg["analysis"]
    out = Path(args.out)
    for omega in a["disc_speeds"]:
        for mu in a["friction_coefficient"]:
            for ext in ("png", "json"):
                check_output(out / f"verify_mu{mu:g}_omega{omega:g}.{ext}", "--out")
    say = _say(args.quiet)
    model = build_model(cfg, projected=False, progress=say)
    with OutputSet() as outputs:  # every point's figure and JSON, committed together at the end
        for omega in a["disc_speeds"]:
            for mu in a["friction_coefficient"]:
                point = model.point(mu, omega)
                say(f"time integration of the top {args.top} unstable modes at mu = {mu:g}, Omega = {omega:g} rad/s")
                res = verify(model.brake, point, top=args.top, noise_index_threshold=args.threshold,
                             band_hz=tuple(a["band_hz"]), stable="least_damped", disc_frame_cycles=args.disc_cycles)
                print(res.table())
                for note in res.notes:
                    print(f"  note: {note}")
                stem = f"verify_mu{mu:g}_omega{omega:g}"
                plot_verification(res, out / f"{stem}.png")
                write_json(out / f"{stem}.json", res.to_dict())
    print(f"wrote {', '.join(str(p) for p in outputs.paths)}")
    return 0


def _cmd_fmu_build(args) -> int:
    from fmu.build import _model_identifier

    from .errors import ParameterError
    from fmu.export import build_from_config
    from .io import check_output

    cfg = _load(args)
    try:
        _model_identifier(args.model_name)  # the FMI modelIdentifier: a C identifier
    except ParameterError as exc:
        raise ParameterError(f"--model-name: {exc}") from None
    check_output(args.output, "-o/--output")
    say = _say(args.quiet)
    path, info = build_from_config(cfg, args.output, n_outputs=args.outputs, model_name=args.model_name,
                                   progress=say, fmi_version=args.fmi)
    dofs = info.get("projected_dofs", "?")
    print(f"wrote {path}: FMI {args.fmi}.0 co-simulation, {dofs} projected DOFs, {args.outputs} ranked modes; "
          f"model {info.get('seconds_total', 0.0):.1f} s, FMU {info['seconds_fmu']:.1f} s")
    return 0


def _cmd_diagnose(args) -> int:
    from .studies.gap import GapModel, diagnose
    from .errors import ParameterError
    from .studies.gap.report import text_report
    from .io import OutputSet, check_output, write_json
    from .measurements import read_measurements
    from .progress import Progress

    if args.json:
        check_output(args.json, "--json")
    if args.plots:
        check_output(args.plots, "--plots", folder=True)
    meas = read_measurements(args.measurements)  # a malformed file is refused before anything is built
    n = len(meas.kind)
    folds = 5 if args.folds is None else args.folds
    if args.folds is not None and not 2 <= args.folds <= max(n, 2):
        raise ParameterError(f"--folds must be in [2, {max(n, 2)}] (at most one fold per row of "
                             f"{args.measurements}) but found {args.folds}")
    base = GapModel.from_config(_load(args))
    bar = Progress(1, "diagnosis")
    result = diagnose(meas, base, folds=folds, seed=args.seed, progress=bar)
    bar.close()
    print(text_report(result))
    written = []
    with OutputSet():
        if args.json:
            written.append(str(write_json(args.json, result.to_json())))
        if args.plots:
            from .studies.gap.plots import plot_residuals

            written += [str(p) for p in plot_residuals(result, args.plots)]
    if written:
        print(f"wrote {', '.join(written)}")
    return 0


def _cmd_propensity(args) -> int:
    import hashlib
    import json
    from pathlib import Path

    from .model.build import build_model
    from .io import OutputSet, check_output
    from .progress import Progress
    from .studies.propensity import (DaskExecutor, LocalExecutor, SerialExecutor, brake_evaluator, design, read_stream,
                             run_propensity, spec_from_config)

    cfg = _load(args)
    spec = spec_from_config(cfg)  # everything is checked before the (long) model build
    seed = cfg["propensity"]["seed"] if args.seed is None else args.seed
    if seed < 0:
        raise SquealError(f"--seed must be >= 0 but found {seed}")
    des = design(spec, args.samples, seed)
    model_cfg = {k: v for k, v in cfg.items() if not k.startswith("_") and k != "propensity"}
    fingerprint = hashlib.sha256(json.dumps(model_cfg, sort_keys=True, default=str).encode()).hexdigest()[:16]
    out = Path(args.out)
    check_output(out, "--out")
    check_output(out.with_suffix(".json"), "--out")
    if args.plots:
        check_output(args.plots, "--plots", folder=True)
    if out.exists() and not args.resume:
        raise SquealError(f"{out} exists; continue it with --resume or remove it")
    if args.resume and out.exists():
        read_stream(out, spec.fingerprint(args.samples, seed, fingerprint))
    if args.scheduler:
        executor = DaskExecutor(args.scheduler)
    elif args.workers is not None and args.workers < 1:
        raise SquealError(f"--workers must be >= 1 but found {args.workers}")
    else:
        executor = SerialExecutor() if args.workers == 1 else LocalExecutor(args.workers)
    say = _say(args.quiet)
    try:
        model = build_model(cfg, projected=True, progress=say)
        say("damping terms")
        evaluator = brake_evaluator(model, cfg)
        say(f"{des.n_rows} samples of {len(spec.inputs)} inputs ({des.kind}) on {executor.name}")
        bar = Progress(des.n_rows, "propensity")
        res = run_propensity(evaluator, spec, args.samples, seed=seed, executor=executor, out=out, resume=args.resume,
                             progress=bar, model_fingerprint=fingerprint)
        bar.close()
    finally:
        executor.close()
    print(f"mu {evaluator.mu:g} and Omega {evaluator.omega:g} rad/s unless sampled; modes in "
          f"{spec.report_band_hz[0]:g}-{spec.report_band_hz[1]:g} Hz")
    print(res.summary())
    summary = out.with_suffix(".json")
    written = [str(out), str(summary)]
    with OutputSet():
        res.write_json(summary)
        if args.plots and res.complete:
            written += [str(p) for p in res.plot(args.plots)]
    print(f"wrote {', '.join(written)}")
    if not res.complete:
        f = res.failures[0]
        raise SquealError(f"{len(res.failures)} of {res.design.n_rows} samples failed (first: sample {f['index']}, "
                          f"{f['error']}); no probabilities reported; {out} holds the finished samples: fix the "
                          f"cause and continue with --resume")
    return 0


def _plate_dict(plate) -> dict:
    return {
        "inner_radius_m": plate.inner_radius,
        "outer_radius_m": plate.outer_radius,
        "thickness_m": plate.thickness,
        "youngs_modulus_pa": plate.youngs_modulus,
        "poissons_ratio": plate.poissons_ratio,
        "density_kg_m3": plate.density,
        "inner_edge": plate.edge.describe(),
        "translational_stiffness_n_m2": plate.edge.translational_stiffness if math.isfinite(plate.edge.translational_stiffness) else "inf",
        "rotational_stiffness_n_rad": plate.edge.rotational_stiffness if math.isfinite(plate.edge.rotational_stiffness) else "inf",
        "damping_ratio": plate.damping_ratio,
    }


def _modes_list(modes) -> list:
    from .core.coupling import disc_kinds

    kinds = disc_kinds(modes)
    return [{"k": int(k), "l": int(l), "kind": str(t), "frequency_hz": float(f)}
            for k, l, t, f in zip(modes.k, modes.l, kinds, modes.frequency_hz)]


def _plate_line(plate) -> str:
    return (
        f"Disc: Kirchhoff annular plate a = {1e3 * plate.inner_radius:g} mm, b = {1e3 * plate.outer_radius:g} mm, "
        f"h = {1e3 * plate.thickness:g} mm, E = {plate.youngs_modulus / 1e9:g} GPa, nu = {plate.poissons_ratio:g}, "
        f"rho = {plate.density:g} kg/m^3, inner edge {plate.edge.describe()}"
    )


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="squeal", description="Disc-brake squeal by the moving-load complex eigenvalue method.")
    parser.add_argument("--threads", metavar="N", default=None, help=_THREADS_HELP)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    p = sub.add_parser("disc", help="natural modes of the annular-plate disc; --fit tunes it to measured modes")
    p.add_argument("config", nargs="?", help="TOML configuration (default: the paper's disc, clamped inner edge)")
    p.add_argument("--fit", metavar="MEASURED.csv", help="fit k_w, k_phi and thickness to the disc_mode rows")
    p.add_argument("--json", metavar="FILE", help="write the result as JSON")
    p.set_defaults(func=_cmd_disc)

    p = sub.add_parser("analyze", help="complex eigenvalue analysis of the brake: unstable modes, noise index, plots")
    p.add_argument("config", nargs="?", help="TOML configuration (default: reference brake, paper's disc and conditions)")
    p.add_argument("--out", default="squeal-out", help="folder for the plots and the JSON result (default squeal-out)")
    p.add_argument("--json", metavar="FILE", help="JSON result (default OUT/analysis.json)")
    p.add_argument("--solver", choices=("full", "projected"), help="override [analysis] solver")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=_cmd_analyze)

    p = sub.add_parser("discs", help="the brake with each disc model (plate, Mindlin, axisymmetric, in-plane modes): "
                                     "unstable modes that move, appear or vanish")
    p.add_argument("config", nargs="?", help="TOML configuration (default: reference brake, paper's disc and conditions)")
    p.add_argument("--out", default="squeal-out", help="folder for the plot and the JSON result (default squeal-out)")
    p.add_argument("--json", metavar="FILE", help="JSON result (default OUT/discs.json)")
    p.add_argument("--variants", metavar="A,B,...", help="disc variants, the first the reference (default: plate,"
                   "plate+inplane,mindlin,axisymmetric,axisymmetric+inplane)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=_cmd_discs)

    p = sub.add_parser("sweep", help="sweep mu, Omega or a stiffness with mode tracking; CSV, JSON and PNG")
    p.add_argument("config", nargs="?", help="TOML configuration (default: as for analyze)")
    p.add_argument("--param", default="mu", help="mu, omega or a stiffness name (default mu)")
    p.add_argument("--values", default="0:1:101", help="start:stop:count or v1,v2,... (default 0:1:101)")
    p.add_argument("--mu", type=float, help="fixed mu when sweeping something else")
    p.add_argument("--omega", type=float, help="fixed Omega (rad/s) when sweeping something else")
    p.add_argument("--full", action="store_true", help="full solve at every point instead of the projected fast path")
    p.add_argument("--out", default="squeal-out", help="output folder")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("verify", help="time integration (Eq. 24 and the disc-frame equations) of the predicted unstable modes")
    p.add_argument("config", nargs="?")
    p.add_argument("--top", type=int, default=3, help="unstable modes to verify, by noise index (default 3)")
    p.add_argument("--threshold", type=float, default=0.0, help="noise-index threshold (default 0)")
    p.add_argument("--disc-cycles", type=float, default=10.0,
                   help="periods of each disc-frame record (default 10; its explicit steps follow the model's top mode)")
    p.add_argument("--out", default="squeal-out")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_cmd_verify)

    p = sub.add_parser("tune", help="tune the Table III stiffnesses so unstable modes fall in the Table IV bands + 200 Hz")
    p.add_argument("config", nargs="?")
    p.add_argument("--samples", type=int, default=256, help="quasi-random candidates (default 256)")
    p.add_argument("--shift", type=float, default=200.0, help="Hz added to the experimental bands (default 200)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="squeal-out")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_cmd_tune)

    p = sub.add_parser("fmu", help="FMI co-simulation unit (FMU) of the brake model")
    fsub = p.add_subparsers(dest="fmu_command", required=True, parser_class=_Parser)
    b = fsub.add_parser("build", help="freeze the projected brake model into an FMU (needs pythonfmu)")
    b.add_argument("config", nargs="?", help="TOML configuration (default: reference brake, paper's disc and conditions)")
    b.add_argument("-o", "--output", required=True, metavar="FILE.fmu", help="the FMU to write")
    b.add_argument("--outputs", type=int, default=20, metavar="N", help="ranked modes among the outputs (default 20)")
    b.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version: 2 (pythonfmu, default) or 3 (pythonfmu3)")
    b.add_argument("--model-name", default="SquealBrake", help="modelName / modelIdentifier (default SquealBrake)")
    b.add_argument("--quiet", action="store_true", help="no progress lines")
    b.set_defaults(func=_cmd_fmu_build)

    p = sub.add_parser("propensity", help="squeal probability per band under parameter scatter (Monte Carlo, Sobol' indices)")
    p.add_argument("config", nargs="?", help="TOML configuration with a [propensity] section (default: built-in example)")
    p.add_argument("--samples", type=int, required=True, metavar="N", help="evaluations (the Saltelli design may use fewer)")
    p.add_argument("--seed", type=int, help="seed of the design (default [propensity] seed)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler (tcp://host:8786) instead of local cores")
    p.add_argument("--workers", type=int, help="local processes (default all cores; 1: in this process)")
    p.add_argument("--out", default="squeal-out/propensity.jsonl", metavar="FILE",
                   help="samples streamed as JSON lines (default squeal-out/propensity.jsonl); summary FILE.json")
    p.add_argument("--resume", action="store_true", help="continue FILE: skip the finished samples (same configuration and seed)")
    p.add_argument("--plots", metavar="DIR", help="write PNG figures to DIR")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=_cmd_propensity)

    p = sub.add_parser("diagnose", help="sim-to-real gap: where the model disagrees with test data and which effect causes it")
    p.add_argument("measurements", metavar="MEASUREMENTS.csv", help="measurement set (disc_mode, assembly_mode, squeal rows)")
    p.add_argument("--model", dest="config", metavar="CONFIG", help="base model configuration (default: the paper's model)")
    p.add_argument("--json", metavar="FILE", help="write the diagnosis as JSON")
    p.add_argument("--plots", metavar="DIR", help="write the residual plots (PNG) to DIR")
    p.add_argument("--folds", type=int, help="cross-validation folds, 2 to the row count (default 5, at most one per row)")
    p.add_argument("--seed", type=int, default=0, help="seed of the fold split (default 0)")
    p.set_defaults(func=_cmd_diagnose)

    p = sub.add_parser("bench", help="benchmarks: speed and memory as ratios against baselines, with the machine")
    p.add_argument("names", nargs="*", help="eigen, stationary, ... or all (default)")
    p.add_argument("--json", metavar="FILE", help="write the results as JSON")
    p.set_defaults(func=_cmd_bench)
    _add_threads_option(sub)
    return parser


_THREADS_HELP = ("BLAS/OpenMP threads of this process (default: SQUEAL_THREADS, else OPENBLAS/OMP/MKL_NUM_THREADS "
                 "when set, else 1; pool workers get 1 each)")


def _add_threads_option(subparsers) -> None:
    """``--threads`` after any subcommand too (``squeal analyze --threads 2``); unset there, the top level's holds."""
    for p in subparsers.choices.values():
        p.add_argument("--threads", metavar="N", default=argparse.SUPPRESS, help=_THREADS_HELP)
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                _add_threads_option(action)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 success, 2 bad input)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
        return int(exc.code or 0)
    try:
        from .threads import configure

        configure(args.threads)  # refuses a bad --threads / SQUEAL_THREADS before any work
        return args.func(args)
    except SquealError as exc:
        print(f"squeal: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("squeal: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

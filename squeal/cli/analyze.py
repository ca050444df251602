"""``squeal analyze``: complex eigenvalue analysis of the brake at every configured operating point, against Table IV.

:func:`add_parser` declares the arguments; :func:`run` does the work and the report.
"""

from __future__ import annotations

import numpy as np

from . import common
from .common import load, progress_lines


def add_parser(sub) -> None:
    p = sub.add_parser("analyze", help="complex eigenvalue analysis of the brake: unstable modes, noise index, plots",
                       parents=[common.config("TOML configuration (default: reference brake, paper's disc and conditions)"),
                                common.out("folder for the plots and the JSON result (default squeal-out)"),
                                common.json_out("JSON result (default OUT/analysis.json)"), common.quiet()])
    p.add_argument("--solver", choices=("full", "projected"), help="override [analysis] solver")
    p.add_argument("--modes", action="store_true", help="also write the mode shapes of every unstable mode (pictures, "
                   "GIF, VTU series as squeal modes does) into OUT/modes/")
    p.add_argument("--frames", type=int, default=24, metavar="N", help="with --modes: phase steps over one period "
                   "(default 24)")
    p.set_defaults(func=run)


def run(args) -> int:
    from pathlib import Path

    from ..model.build import build_model, solve_point
    from ..model.case import Case
    from ..paper import table4_bands
    from ..studies.analyze import compare_table4
    from ..io import OutputSet, check_output, write_json
    from ..plots import plot_noise_index

    if args.modes:
        from .modes import check_frames

        check_frames(args.frames)
    cfg = load(args)
    if args.solver:
        cfg["analysis"]["solver"] = args.solver
    case = Case.from_config(cfg)
    if args.modes:
        from .modes import check_drawable

        check_drawable(case)
    outdir = Path(args.out)
    json_path = Path(args.json) if args.json else outdir / "analysis.json"
    check_output(json_path, "--json" if args.json else "--out")
    check_output(outdir / "noise_index.png", "--out")
    say = progress_lines(args.quiet)
    model = build_model(case, progress=say)
    if model.is_fe:
        return _run_fe(model, case, outdir, json_path, say, args)
    info = model.info
    print(f"stationary DOFs {info['stationary_dofs']}"
          + (f", reduced {info['reduced_dofs']} ({info['fixed_interface_modes']} fixed-interface modes)" if "reduced_dofs" in info else "")
          + (f", contact nodes {info['contact_nodes_active']}/{info['contact_nodes_total']}" if "contact_nodes_total" in info else "")
          + f", disc modes {info['disc_modes']}, coupled DOFs {info['coupled_dofs']}"
          + (f", projected {info['projected_dofs']}" if "projected_dofs" in info else ""))
    band = case.band_hz
    results = []
    for p in case.operating_points:
        say(f"eigen solve mu = {p.mu:g}, Omega = {p.omega:g} rad/s")
        results.append(solve_point(model, model.point(p.mu, p.omega), band))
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
        if args.modes:
            _write_modes(model, results, outdir, args.frames, say)
    print(f"wrote {json_path} and {outdir / 'noise_index.png'}")
    return 0


def _write_modes(model, results, outdir, frames, say) -> None:
    """``--modes``: the pictures and VTU series of every unstable mode, one folder per operating point."""
    from ..studies.mode_shapes import mode_shape
    from .modes import describe, write_mode_outputs

    for r in results:
        p = r.spectrum.point
        folder = outdir / "modes" / f"mu{p.mu:g}_Omega{p.omega:g}"
        for i in r.spectrum.unstable():
            say(f"mode shape {i + 1} at mu = {p.mu:g}, Omega = {p.omega:g} rad/s")
            shape = mode_shape(model, r, int(i))
            write_mode_outputs(shape, folder, frames)
            print(f"  mu = {p.mu:g}, Omega = {p.omega:g}: {describe(shape)}")
    print(f"mode shapes in {outdir / 'modes'}")


def _run_fe(model, case, outdir, json_path, say, args) -> int:
    """``squeal analyze`` on an imported FE brake: the exact region solve (or the reduction) at every operating point."""
    from ..io import OutputSet, write_json
    from ..model.build import fe_region, solve_point
    from ..plots import plot_noise_index

    cfg, brake = case.config, model.brake
    region = fe_region(case)
    print(f"FE brake '{brake.name}': {brake.n} DOFs, {len(brake.terms)} matrix terms; region {region.f_lo_hz:g}-"
          f"{region.f_hi_hz:g} Hz x sigma {region.sigma_lo:g}..{region.sigma_hi:g} 1/s; "
          + ("exact sparse region solve" if model.projected is None else
             f"parametric reduction ({model.projected.modes} modes, {len(model.projected.snapshots)} snapshots)"))
    results = []
    for p in case.operating_points:
        say(f"region solve mu = {p.mu:g}, Omega = {p.omega:g} rad/s")
        results.append(solve_point(model, model.point(p.mu, p.omega), case.band_hz))
    out = {"config": cfg.get("_path"), "model": {"name": brake.name, **model.info}, "band_hz": list(case.band_hz),
           "sigma_range_per_s": [region.sigma_lo, region.sigma_hi], "operating_points": []}
    for r in results:
        s, p = r.spectrum, r.spectrum.point
        u = s.unstable()
        check = ""
        if r.region is not None:
            check = ("; coverage certified, both passes agree" if r.region.complete
                     else f"; NOT complete (covered {r.region.covered}, {r.region.disagreements.size} disagreements)")
        print(f"\nmu = {p.mu:g}, Omega = {p.omega:g} rad/s: {len(s)} eigenvalues in the region, {u.size} unstable{check}")
        if u.size:
            print(f"{'frequency_hz':>12} {'sigma_per_s':>12} {'omega_rad_s':>12} {'noise_index':>12} {'backward_error':>14}")
        for i in u:
            print(f"{s.frequency_hz[i]:>12.1f} {s.sigma[i]:>12.5g} {s.omega[i]:>12.6g} {s.noise_index[i]:>12.4g} "
                  f"{r.backward_errors[i]:>14.2e}")
        d = r.to_dict()
        if r.region is not None:
            d["complete"] = bool(r.region.complete)
        out["operating_points"].append(d)
    with OutputSet():
        plot_noise_index(results, outdir / "noise_index.png", title=f"Unstable modes of {brake.name}")
        write_json(json_path, out)
        if args.modes:
            _write_modes(model, results, outdir, args.frames, say)
    print(f"wrote {json_path} and {outdir / 'noise_index.png'}")
    return 0

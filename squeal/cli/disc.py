"""``squeal disc``: the natural modes of the disc model; ``--fit`` tunes the Kirchhoff plate to measured modes.

:func:`add_parser` declares the arguments; :func:`run` does the work and the report.
"""

from __future__ import annotations

import math

import numpy as np

from . import common


def add_parser(sub) -> None:
    p = sub.add_parser("disc", help="natural modes of the annular-plate disc; --fit tunes it to measured modes",
                       parents=[common.config("TOML configuration (default: the paper's disc, clamped inner edge)")])
    p.add_argument("--fit", metavar="MEASURED.csv", help="fit k_w, k_phi and thickness to the disc_mode rows")
    p.add_argument("--json", metavar="FILE", help="write the result as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..model.config import disc_from_config, load_config, plate_from_config
    from ..core.coupling import disc_kinds
    from ..errors import ParameterError

    cfg = load_config(args.config)
    if args.json:
        from ..io import check_output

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
    else:  # beside the Kirchhoff plate of the same [disc] section, for the out-of-plane modes
        kinds = np.asarray(disc_kinds(modes))
        oop = sorted({int(k) for k, t in zip(modes.k, kinds) if t == "out_of_plane"})
        ref = plate.modes(nodal_circles=oop, max_nodal_diameters=d["max_nodal_diameters"])
        kirchhoff = {(int(k), int(l)): f for k, l, f in zip(ref.k, ref.l, ref.frequency_hz)}
        print(f"{'k':>3} {'l':>4} {'kind':<20} {'frequency_hz':>14} {'kirchhoff_hz':>13} {'shift_%':>8}")
        for k, l, t, f in zip(modes.k, modes.l, kinds, modes.frequency_hz):
            fk = kirchhoff.get((int(k), int(l))) if t == "out_of_plane" else None
            tail = f"{fk:>13.1f} {100 * (f / fk - 1):>8.2f}" if fk else ""
            print(f"{k:>3} {l:>4} {t:<20} {f:>14.1f} {tail}")
    if args.fit:
        from ..measurements import read_measurements
        from ..progress import Progress
        from ..studies.tuning import fit_disc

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
        from ..io import write_json

        write_json(args.json, out)
        print(f"wrote {args.json}")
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
    from ..core.coupling import disc_kinds

    kinds = disc_kinds(modes)
    return [{"k": int(k), "l": int(l), "kind": str(t), "frequency_hz": float(f)}
            for k, l, t, f in zip(modes.k, modes.l, kinds, modes.frequency_hz)]


def _plate_line(plate) -> str:
    return (
        f"Disc: Kirchhoff annular plate a = {1e3 * plate.inner_radius:g} mm, b = {1e3 * plate.outer_radius:g} mm, "
        f"h = {1e3 * plate.thickness:g} mm, E = {plate.youngs_modulus / 1e9:g} GPa, nu = {plate.poissons_ratio:g}, "
        f"rho = {plate.density:g} kg/m^3, inner edge {plate.edge.describe()}"
    )

"""``squeal sweep``: mu, Omega or a stiffness swept with mode tracking; CSV, JSON and PNG.

:func:`add_parser` declares the arguments; :func:`run` does the work and the report.
"""

from __future__ import annotations

import numpy as np

from . import common
from .common import load_case, progress_lines


def add_parser(sub) -> None:
    p = sub.add_parser("sweep", help="sweep mu, Omega or a stiffness with mode tracking; CSV, JSON and PNG",
                       parents=[common.config("TOML configuration (default: as for analyze)"), common.out("output folder"),
                                common.quiet(None)])
    p.add_argument("--param", default="mu", help="mu, omega or a stiffness name (default mu)")
    p.add_argument("--values", default="0:1:101", help="start:stop:count or v1,v2,... (default 0:1:101)")
    p.add_argument("--mu", type=float, help="fixed mu when sweeping something else")
    p.add_argument("--omega", type=float, help="fixed Omega (rad/s) when sweeping something else")
    p.add_argument("--full", action="store_true", help="full solve at every point instead of the projected fast path")
    p.set_defaults(func=run)


def parse_values(text: str) -> np.ndarray:
    """'a:b:n' (n points from a to b) or 'v1,v2,...'."""
    from ..errors import ParameterError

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


def run(args) -> int:
    from pathlib import Path

    from ..model.build import build_model
    from ..model.config import declared_springs
    from ..errors import ParameterError, nearest
    from ..io import OutputSet, check_output
    from ..plots import plot_sweep
    from ..progress import Progress
    from ..studies.sweep import sweep

    case = load_case(args)
    cfg = case.config
    values = parse_values(args.values)
    if "fe_brake" in cfg:
        return _run_fe(args, case, values)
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
    say = progress_lines(args.quiet)
    model = build_model(case, projected=not args.full, progress=say)
    system = model.brake.system if args.full else model.projected.system
    if args.param not in ("mu", "omega"):
        system.point(0.0, 0.0, {args.param: 1.0})  # unknown stiffness: refused with the nearest name
    mu = case.nominal.mu if args.mu is None else args.mu
    omega = case.nominal.omega if args.omega is None else args.omega
    say(f"sweep of {args.param} over {values.size} points")
    bar = Progress(values.size, "sweep")
    sw = sweep(system, args.param, values, mu=mu, omega=omega, band_hz=case.band_hz, progress=bar)
    bar.close()
    unit = {"mu": "", "omega": "rad/s"}.get(args.param, "N/m")
    with OutputSet():
        sw.write_csv(out / f"{stem}.csv")
        sw.write_json(out / f"{stem}.json")
        plot_sweep(sw, out / f"{stem}.png", unit=unit, band_hz=case.band_hz)
    _report(sw, args, values, out, stem)
    return 0


def _report(sw, args, values, out, stem) -> None:
    unstable = np.nanmax(sw.sigma, axis=1) > 0
    print(f"{sw.eigenvalues.shape[0]} tracked modes, {int(unstable.sum())} unstable somewhere in the sweep")
    for t in np.flatnonzero(unstable):
        k = int(np.nanargmax(sw.sigma[t]))
        first = int(np.flatnonzero(sw.sigma[t] > 0)[0])
        print(f"  track {t}: unstable from {args.param} = {values[first]:.4g}; max sigma {sw.sigma[t, k]:.4g} 1/s "
              f"at {sw.frequency_hz[t, k]:.1f} Hz ({args.param} = {values[k]:.4g})")
    print(f"wrote {out / (stem + '.csv')}, {out / (stem + '.json')}, {out / (stem + '.png')}")


def _run_fe(args, case, values) -> int:
    """``squeal sweep`` on an imported FE brake: the parametric reduction over the swept values' range (or
    with --full the exact region solve at every point), tracked."""
    from pathlib import Path

    from ..errors import ParameterError, nearest
    from ..io import OutputSet, check_output
    from ..model.build import RegionSolver, fe_reduction, fe_region
    from ..plots import plot_sweep
    from ..progress import Progress
    from ..studies.sweep import sweep

    brake = case.config["fe_brake"]
    valid = ("mu", "omega") + tuple(n for n in brake.parameter_names if n not in ("mu", "Omega"))
    if args.param not in valid:
        raise ParameterError(f"--param '{args.param}' is not mu, omega or a declared parameter of {brake.name}"
                             f"{nearest(args.param, valid)}; valid: {', '.join(valid)}")
    name = {"omega": "Omega"}.get(args.param, args.param)
    if name in brake.parameter_names:
        for v in values:
            try:
                brake.parameter(name).check(v)
            except ValueError as exc:
                raise ParameterError(f"--values '{args.values}': {exc}") from None
    out = Path(args.out)
    stem = f"sweep_{args.param}"
    for ext in ("csv", "json", "png"):
        check_output(out / f"{stem}.{ext}", "--out")
    say = progress_lines(args.quiet)
    mu = case.nominal.mu if args.mu is None else args.mu
    omega = case.nominal.omega if args.omega is None else args.omega
    if args.full:
        model = RegionSolver(brake.system, fe_region(case))
    else:
        lo, hi = float(values.min()), float(values.max())
        if lo == hi:
            raise ParameterError(f"--values '{args.values}': a sweep of the reduced model needs two different values "
                                 "(or --full)")
        model = fe_reduction(case, ranges={name: (lo, hi)}, mu=mu, omega=omega, progress=say)
        say(f"reduction: {model.modes} modes, {len(model.snapshots)} snapshots, converged {model.converged}")
    say(f"sweep of {args.param} over {values.size} points")
    bar = Progress(values.size, "sweep")
    sw = sweep(model, args.param, values, mu=mu, omega=omega, band_hz=case.band_hz, workers=1, progress=bar)
    bar.close()
    unit = {"mu": "", "omega": "rad/s"}.get(args.param, brake.parameter(name).unit if name in brake.parameter_names else "")
    with OutputSet():
        sw.write_csv(out / f"{stem}.csv")
        sw.write_json(out / f"{stem}.json")
        plot_sweep(sw, out / f"{stem}.png", unit=unit, band_hz=case.band_hz)
    _report(sw, args, values, out, stem)
    return 0

"""``squeal diagnose``: the sim-to-real gap, where the model disagrees with test data and which effect causes it.

:func:`add_parser` declares the arguments; :func:`run` does the work and the report.
"""

from __future__ import annotations

from .common import load


def add_parser(sub) -> None:
    p = sub.add_parser("diagnose", help="sim-to-real gap: where the model disagrees with test data and which effect causes it")
    p.add_argument("measurements", metavar="MEASUREMENTS.csv", help="measurement set (disc_mode, assembly_mode, squeal rows)")
    p.add_argument("--model", dest="config", metavar="CONFIG", help="base model configuration (default: the paper's model)")
    p.add_argument("--json", metavar="FILE", help="write the diagnosis as JSON")
    p.add_argument("--plots", metavar="DIR", help="write the residual plots (PNG) to DIR")
    p.add_argument("--folds", type=int, help="cross-validation folds, 2 to the row count (default 5, at most one per row)")
    p.add_argument("--seed", type=int, default=0, help="seed of the fold split (default 0)")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..studies.gap import GapModel, diagnose
    from ..errors import ParameterError
    from ..studies.gap.report import text_report
    from ..io import OutputSet, check_output, write_json
    from ..measurements import read_measurements
    from ..progress import Progress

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
    base = GapModel.from_config(load(args, fe="diagnose"))
    bar = Progress(1, "diagnosis")
    result = diagnose(meas, base, folds=folds, seed=args.seed, progress=bar)
    bar.close()
    print(text_report(result))
    written = []
    with OutputSet():
        if args.json:
            written.append(str(write_json(args.json, result.to_json())))
        if args.plots:
            from ..studies.gap.plots import plot_residuals

            written += [str(p) for p in plot_residuals(result, args.plots)]
    if written:
        print(f"wrote {', '.join(written)}")
    return 0

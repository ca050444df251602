"""``squeal fmu build``: the projected brake model frozen into an FMI co-simulation unit.

:func:`add_parser` declares the arguments; :func:`run` does the work and the report.
"""

from __future__ import annotations

from . import common
from .common import load_case, progress_lines


def add_parser(sub) -> None:
    p = sub.add_parser("fmu", help="FMI co-simulation unit (FMU) of the brake model")
    fsub = p.add_subparsers(dest="fmu_command", required=True, parser_class=common.Parser)
    b = fsub.add_parser("build", help="freeze the projected brake model into an FMU (needs pythonfmu)",
                        parents=[common.config("TOML configuration (default: reference brake, paper's disc and conditions)")])
    b.add_argument("-o", "--output", required=True, metavar="FILE.fmu", help="the FMU to write")
    b.add_argument("--outputs", type=int, default=20, metavar="N", help="ranked modes among the outputs (default 20)")
    b.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version: 2 (pythonfmu, default) or 3 (pythonfmu3)")
    b.add_argument("--model-name", default="SquealBrake", help="modelName / modelIdentifier (default SquealBrake)")
    b.add_argument("--quiet", action="store_true", help="no progress lines")
    b.set_defaults(func=run_build)


def run_build(args) -> int:
    from fmu.build import _model_identifier

    from ..errors import ParameterError
    from fmu.export import build_from_config
    from ..io import check_output

    case = load_case(args)
    try:
        _model_identifier(args.model_name)  # the FMI modelIdentifier: a C identifier
    except ParameterError as exc:
        raise ParameterError(f"--model-name: {exc}") from None
    check_output(args.output, "-o/--output")
    say = progress_lines(args.quiet)
    path, info = build_from_config(case, args.output, n_outputs=args.outputs, model_name=args.model_name,
                                   progress=say, fmi_version=args.fmi)
    dofs = (f"{info['projected_dofs']} projected DOFs" if "projected_dofs" in info else
            f"{info['reduced_modes']} reduced modes ({info['reduced_basis']} basis columns, {info['snapshots']} snapshots)"
            if "reduced_modes" in info else "? DOFs")
    print(f"wrote {path}: FMI {args.fmi}.0 co-simulation, {dofs}, {args.outputs} ranked modes; "
          f"model {info.get('seconds_total', 0.0):.1f} s, FMU {info['seconds_fmu']:.1f} s")
    return 0

"""``squeal discs``: the brake with each disc model; unstable modes that move, appear or vanish.

:func:`add_parser` declares the arguments; :func:`run` does the work and the report.
"""

from __future__ import annotations

from . import common
from .common import load, progress_lines


def add_parser(sub) -> None:
    p = sub.add_parser("discs", help="the brake with each disc model (plate, Mindlin, axisymmetric, in-plane modes): "
                                     "unstable modes that move, appear or vanish",
                       parents=[common.config("TOML configuration (default: reference brake, paper's disc and conditions)"),
                                common.out("folder for the plot and the JSON result (default squeal-out)"),
                                common.json_out("JSON result (default OUT/discs.json)"), common.quiet()])
    p.add_argument("--variants", metavar="A,B,...", help="disc variants, the first the reference (default: plate,"
                   "plate+inplane,mindlin,axisymmetric,axisymmetric+inplane)")
    p.set_defaults(func=run)


def run(args) -> int:
    from pathlib import Path

    from ..studies.discs import DEFAULT_VARIANTS, compare_discs, plot_comparison, variants_named
    from ..io import OutputSet, check_output, write_json

    variants = variants_named(args.variants) if args.variants else DEFAULT_VARIANTS
    cfg = load(args, fe="discs")
    outdir = Path(args.out)
    json_path = Path(args.json) if args.json else outdir / "discs.json"
    check_output(json_path, "--json" if args.json else "--out")
    check_output(outdir / "discs.png", "--out")
    result = compare_discs(cfg, variants, progress=progress_lines(args.quiet))
    print("\n".join(result.summary()))
    with OutputSet():
        write_json(json_path, result.to_dict())
        plot_comparison(result, outdir / "discs.png")
    print(f"wrote {json_path} and {outdir / 'discs.png'}")
    return 0

"""``squeal bench``: the benchmarks, speed and memory as ratios against baselines, with the machine.

:func:`add_parser` declares the arguments; :func:`run` does the work and the report.
"""

from __future__ import annotations



def add_parser(sub) -> None:
    p = sub.add_parser("bench", help="benchmarks: speed and memory as ratios against baselines, with the machine")
    p.add_argument("names", nargs="*", help="eigen, stationary, ... or all (default)")
    p.add_argument("--json", metavar="FILE", help="write the results as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..bench import BENCHMARKS, run
    from ..errors import ParameterError, nearest

    names = args.names or ["all"]
    for n in names:
        if n != "all" and n not in BENCHMARKS:
            raise ParameterError(f"unknown benchmark '{n}'{nearest(n, BENCHMARKS)}; valid: {sorted(BENCHMARKS)}")
    if args.json:
        from ..io import check_output

        check_output(args.json, "--json")
    report = run(names)
    if args.json:
        from ..io import write_json

        write_json(args.json, report.results)
    print(f"\n{len(report.failed)} target(s) missed" + (f": {', '.join(report.failed)}" if report.failed else ""))
    return 0

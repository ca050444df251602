"""The ``squeal`` command: one entry point, one subcommand per job, one module per subcommand.

Each command module (``disc``, ``analyze``, ``modes``, ``discs``, ``sweep``, ``verify``, ``tune``,
``fmu``, ``propensity``, ``diagnose``, ``bench``) has ``add_parser(sub)``, which declares its arguments
(with the shared parent parsers of :mod:`squeal.cli.common`), and a ``run(args)`` that does the
work and prints the report. The command modules import what their work needs inside ``run``, so
that ``squeal --help`` and a refused argument do not load the model, the studies or the FMU.

Bad input of any kind prints one line ``squeal: error: ...`` on standard error and exits with
status 2, without a traceback and without leaving partial output files.
"""

from __future__ import annotations

import argparse
import sys

from ..errors import SquealError
from ..threads import configure
from . import analyze, bench, common, diagnose, disc, discs, fmu, modes, propensity, sweep, tune, verify

__all__ = ["main", "build_parser"]

#: the subcommands in the order ``squeal --help`` lists them
COMMANDS = (disc, analyze, modes, discs, sweep, verify, tune, fmu, propensity, diagnose, bench)


def build_parser() -> argparse.ArgumentParser:
    parser = common.Parser(prog="squeal", description="Disc-brake squeal by the moving-load complex eigenvalue method.")
    parser.add_argument("--threads", metavar="N", default=None, help=common.THREADS_HELP)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=common.Parser)
    for command in COMMANDS:
        command.add_parser(sub)
    common.add_threads_option(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 success, 2 bad input)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
        return int(exc.code or 0)
    try:
        configure(args.threads)  # refuses a bad --threads / SQUEAL_THREADS before any work
        return args.func(args)
    except SquealError as exc:
        print(f"squeal: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("squeal: interrupted", file=sys.stderr)
        return 130

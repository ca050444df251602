"""What the commands share: the parser class, the shared parent parsers and the progress lines.

The parent parsers (``config``, ``out``, ``json_out``, ``quiet``) are made per command, because
each command words its help (and ``--out``'s default) for its own outputs. ``--threads`` is not
a parent: :func:`add_threads_option` gives it to every subcommand after they are all defined, so
that it works before or after any subcommand (``squeal --threads 2 analyze`` and
``squeal analyze --threads 2``).
"""

from __future__ import annotations

import argparse
import sys
import time

__all__ = ["Parser", "config", "out", "json_out", "quiet", "add_threads_option", "THREADS_HELP", "load",
           "load_case", "progress_lines"]

THREADS_HELP = ("BLAS/OpenMP threads of this process (default: SQUEAL_THREADS, else OPENBLAS/OMP/MKL_NUM_THREADS "
                "when set, else 1; pool workers get 1 each)")


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse's own default prints the usage too)
        self.exit(2, f"squeal: error: {message}\n")


def _parent() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(add_help=False)


def config(help: str | None = None) -> argparse.ArgumentParser:
    """The optional positional TOML configuration (absent: the built-in default)."""
    p = _parent()
    p.add_argument("config", nargs="?", help=help)
    return p


def out(help: str | None = None, default: str = "squeal-out", metavar: str | None = None) -> argparse.ArgumentParser:
    """``--out``: the folder (or file) the command writes to."""
    p = _parent()
    p.add_argument("--out", default=default, metavar=metavar, help=help)
    return p


def json_out(help: str = "write the result as JSON") -> argparse.ArgumentParser:
    """``--json FILE``."""
    p = _parent()
    p.add_argument("--json", metavar="FILE", help=help)
    return p


def quiet(help: str | None = "no progress lines") -> argparse.ArgumentParser:
    """``--quiet``: no progress lines on standard error."""
    p = _parent()
    p.add_argument("--quiet", action="store_true", help=help)
    return p


def add_threads_option(subparsers) -> None:
    """``--threads`` after any subcommand too (``squeal analyze --threads 2``); unset there, the top level's holds."""
    for p in subparsers.choices.values():
        p.add_argument("--threads", metavar="N", default=argparse.SUPPRESS, help=THREADS_HELP)
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                add_threads_option(action)


def load(args, fe: str | None = None):
    """The configuration named by ``args.config`` (None: the built-in default), loaded and checked.

    *fe*: the command's name when it cannot run on an imported FE brake (refused with the reason).
    """
    from ..errors import ConfigError
    from ..model.fe_config import load_any_config

    cfg = load_any_config(getattr(args, "config", None))
    if fe and "fe_brake" in cfg:
        raise ConfigError(f"{cfg['_path']}: squeal {fe} needs the paper's moving-load model (disc modes coupled to a "
                          "stationary model); this file is an imported FE brake ([fe_brake]): use analyze, sweep, "
                          "verify, propensity or fmu build")
    return cfg


def load_case(args, fe: str | None = None):
    """The :class:`~squeal.model.case.Case` of the configuration named by ``args.config`` (*fe*: as :func:`load`)."""
    from ..model.case import Case

    return Case.from_config(load(args, fe))


def progress_lines(quiet: bool):
    """A ``say(step)`` that prints ``[  12.3 s] step`` on standard error, or nothing when *quiet*."""
    t0 = time.perf_counter()

    def say(step):
        if not quiet:
            print(f"[{time.perf_counter() - t0:6.1f} s] {step}", file=sys.stderr, flush=True)

    return say

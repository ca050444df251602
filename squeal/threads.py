"""BLAS and OpenMP threads: one setting for the ``squeal`` command, its worker pools and ``squeal bench``.

The dense problems of squeal (a coupled brake of a few hundred DOFs, its companion matrix of
twice that, Craig-Bampton blocks of a few thousand) are small for a threaded BLAS: threads
gain little on an idle machine and cost a great deal on a loaded one, where a spinning BLAS
thread waits for a core that another job holds (issue 14: on a loaded 2-core machine ``squeal
analyze`` and ``squeal fmu build`` ran several times slower with the default OpenBLAS threads
than with one). Hence :data:`DEFAULT_THREADS` = 1 unless asked otherwise; ``squeal bench
threads`` measures the ratio on the machine at hand (README, "Performance").

The setting, first found wins:

1. ``squeal --threads N`` (any subcommand);
2. the environment variable :data:`ENV` (``SQUEAL_THREADS=N``);
3. an explicit ``OPENBLAS_NUM_THREADS`` / ``OMP_NUM_THREADS`` / ``MKL_NUM_THREADS``: left to the
   BLAS (the user has chosen);
4. :data:`DEFAULT_THREADS`.

Worker processes of the pools (:func:`worker_env`, used by :mod:`squeal.studies.sweep` and the local
propensity executor) get one thread each whatever the setting: the pool already uses the cores.
The numerical results do not depend on the thread count beyond rounding
(``tests/test_threads.py``).
"""

from __future__ import annotations

import contextlib
import os
from dataclasses import dataclass

import numpy  # noqa: F401  (loaded here so that threadpoolctl finds and limits numpy's and scipy's BLAS)
import scipy.linalg  # noqa: F401

from .errors import ParameterError

__all__ = ["ENV", "BLAS_ENV", "DEFAULT_THREADS", "ThreadSetting", "parse_threads", "resolve", "configure", "current",
           "worker_env", "blas_info", "limit"]

#: squeal's own variable: the BLAS/OpenMP threads of the squeal process.
ENV = "SQUEAL_THREADS"

#: The variables the thread pools of OpenMP, OpenBLAS and MKL read when they start.
BLAS_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")

#: Threads when nothing is asked (see the module docstring).
DEFAULT_THREADS = 1


@dataclass(frozen=True)
class ThreadSetting:
    """The thread count squeal applied and where it came from.

    Attributes
    ----------
    threads : int or None
        BLAS/OpenMP threads of this process; None: left to the BLAS (an explicit ``*_NUM_THREADS``).
    source : str
        ``"--threads"``, ``"SQUEAL_THREADS"``, the name of the BLAS variable, or ``"default"``.
    """

    threads: int | None
    source: str

    def describe(self) -> str:
        if self.threads is None:
            return f"left to the BLAS ({self.source}={os.environ.get(self.source)})"
        return f"{self.threads} ({self.source})"


def parse_threads(value, name: str = "--threads") -> int:
    """*value* (int or text) as a thread count >= 1; a :class:`ParameterError` naming *name* otherwise."""
    text = str(value).strip()
    try:
        n = int(text)
    except ValueError:
        n = None
    if isinstance(value, bool) or n is None or n < 1:
        raise ParameterError(f"{name} must be an integer >= 1 (BLAS threads) but found {value!r}")
    return n


def resolve(cli_value=None, environ=None) -> ThreadSetting:
    """The setting from ``--threads`` (*cli_value*), then :data:`ENV`, then the BLAS variables, then the default."""
    env = os.environ if environ is None else environ
    if cli_value is not None:
        return ThreadSetting(parse_threads(cli_value, "--threads"), "--threads")
    if env.get(ENV) is not None:
        return ThreadSetting(parse_threads(env[ENV], ENV), ENV)
    for k in BLAS_ENV:
        if env.get(k):
            return ThreadSetting(None, k)
    return ThreadSetting(DEFAULT_THREADS, "default")


_CURRENT: list = []  # the setting configure() applied last


def configure(cli_value=None) -> ThreadSetting:
    """Resolve the setting (:func:`resolve`) and apply it to this process; returns it.

    With a count, the BLAS variables are set (libraries loaded later and child processes read
    them) and the BLAS libraries already loaded are limited by threadpoolctl (numpy's and
    scipy's OpenBLAS are loaded first, so both are covered).
    """
    setting = resolve(cli_value)
    if setting.threads is not None:
        for k in BLAS_ENV:
            os.environ[k] = str(setting.threads)
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=setting.threads)  # a call, not a context: stays for the process
    _CURRENT[:] = [setting]
    return setting


def current() -> ThreadSetting | None:
    """The setting :func:`configure` applied in this process, or None."""
    return _CURRENT[0] if _CURRENT else None


@contextlib.contextmanager
def worker_env(threads: int = 1):
    """Within the block, processes spawned inherit *threads* BLAS/OpenMP threads each (restored after)."""
    saved = {k: os.environ.get(k) for k in BLAS_ENV}
    try:
        for k in BLAS_ENV:
            os.environ[k] = str(threads)
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def limit(threads: int):
    """Context manager: at most *threads* BLAS/OpenMP threads in this process inside the block (threadpoolctl)."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=parse_threads(threads, "threads"))


def blas_info() -> list[dict]:
    """The thread pools loaded in this process (threadpoolctl): library, version, kernel, threads."""
    from threadpoolctl import threadpool_info

    # BLAS and OpenMP pools only: other libraries register pools too (scipy.io's fast_matrix_market
    # as "scipy_mmio", whose "version" is a function), which squeal neither uses nor limits
    return [{"library": d.get("internal_api"), "version": str(d.get("version")), "architecture": d.get("architecture"),
             "threading_layer": d.get("threading_layer"), "threads": d.get("num_threads"),
             "file": os.path.basename(d.get("filepath") or "")}
            for d in threadpool_info() if d.get("user_api") in ("blas", "openmp")]

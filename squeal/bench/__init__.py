"""``squeal bench``: speed and memory, measured as ratios against a baseline run in the same process.

Each benchmark is a function ``bench_NAME(report) -> None`` listed in :data:`BENCHMARKS` (an
explicit table: name -> (module, function), imported when the benchmark runs, so that ``squeal
bench eigen`` does not load the gap diagnosis). It records lines and numbers through the
:class:`~squeal.bench.report.Report`. The machine is described first (processor, cores, memory,
BLAS, and the BLAS thread pools in use with squeal's thread setting), so that a number can be
read with its context. The virtual rig (:mod:`squeal.bench.rig`) is the truth of ``bench gap``.
"""

from __future__ import annotations

import importlib

from .report import Report, best_of, machine, peak_rss_mib

__all__ = ["Report", "BENCHMARKS", "machine", "run", "best_of", "peak_rss_mib"]

#: name -> (module of squeal.bench, function); the order of ``squeal bench all``.
BENCHMARKS: dict[str, tuple[str, str]] = {
    "gap": ("gap", "bench_gap"),
    "eigen": ("suite", "bench_eigen"),
    "stationary": ("suite", "bench_stationary"),
    "fmu": ("suite", "bench_fmu"),
    "transient": ("suite", "bench_transient"),
    "propensity": ("suite", "bench_propensity"),
    "disc": ("suite", "bench_disc"),
    "threads": ("suite", "bench_threads"),
    "fe-brake": ("fe_brake", "bench_fe_brake"),
}


def benchmark(name: str):
    """The function of benchmark *name* (a key of :data:`BENCHMARKS`)."""
    module, function = BENCHMARKS[name]
    return getattr(importlib.import_module(f"{__name__}.{module}"), function)


def run(names: list[str], report: Report | None = None) -> Report:
    """Run the named benchmarks (``all`` for every one)."""
    report = report or Report()
    m = report.results["machine"]
    report.line(f"machine: {m['cpu']}, {m['cores']} cores, {m['memory_gib']} GiB, Python {m['python']}, "
                f"numpy {m['numpy']}, scipy {m['scipy']}, BLAS {m['blas']}")
    libs = "; ".join(f"{d['library']} {d['version']} ({d['architecture']}, {d['threading_layer']}, {d['file']}): "
                     f"{d['threads']} thread(s)" for d in m["blas_libraries"]) or "none found"
    report.line(f"threads: {m['threads']['setting']}; thread pools (threadpoolctl): {libs}")
    if names == ["all"] or not names:
        names = list(BENCHMARKS)
    for name in names:
        report.line(f"\n== bench {name}")
        benchmark(name)(report)
    return report

"""The report of ``squeal bench``: the machine, timings, memory and targets of the benchmarks.

Each benchmark is a function ``bench_NAME(report) -> None`` listed in :data:`squeal.bench.BENCHMARKS`;
it records lines and numbers through the :class:`Report`. The machine is described first
(processor, cores, memory, BLAS, and the BLAS thread pools in use with squeal's thread setting), so that a
number can be read with its context.
"""

from __future__ import annotations

import os
import platform
import resource
import sys
import time
from collections.abc import Callable
from contextlib import contextmanager

import numpy as np
import scipy

from ..threads import blas_info, current

__all__ = ["Report", "machine", "peak_rss_mib", "best_of"]


def machine() -> dict:
    """Processor, cores, memory, Python, numpy and BLAS of this machine."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    mem = None
    try:
        mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    except (ValueError, OSError, AttributeError):
        pass
    blas = "unknown"
    try:
        cfg = np.show_config(mode="dicts")
        b = cfg["Build Dependencies"]["blas"]
        blas = f"{b.get('name')} {b.get('version')}"
    except Exception:  # noqa: BLE001 - informational only
        pass
    pools = blas_info()
    setting = current()
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "memory_gib": round(mem, 1) if mem else None,
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "blas": blas,
        "blas_libraries": pools,
        "threads": {"setting": setting.describe() if setting else "not configured (library use)",
                    "in_use": sorted({d["threads"] for d in pools if d["threads"] is not None})},
        "platform": platform.platform(),
    }


def peak_rss_mib() -> float:
    """Peak resident memory of this process so far (MiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


class Report:
    """Collects timings and results; prints as it goes."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stdout
        self.results: dict = {"machine": machine()}
        self.failed: list[str] = []

    def line(self, text: str = "") -> None:
        print(text, file=self.stream, flush=True)

    def record(self, key: str, value) -> None:
        self.results[key] = value

    def target(self, name: str, ok: bool, detail: str) -> None:
        """A target of an issue: printed as PASS/MISS with the measured numbers."""
        self.results.setdefault("targets", {})[name] = {"ok": bool(ok), "detail": detail}
        if not ok:
            self.failed.append(name)
        self.line(f"  [{'PASS' if ok else 'MISS'}] {name}: {detail}")

    @contextmanager
    def timer(self, key: str):
        t0 = time.perf_counter()
        out = {}
        yield out
        out["seconds"] = time.perf_counter() - t0
        self.results[key] = out["seconds"]


def best_of(fn: Callable, repeat: int = 3) -> float:
    """Best wall time of *repeat* calls (s)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)

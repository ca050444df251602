"""FMI 2.0 co-simulation FMU of a frozen squeal model (built with pythonfmu).

* :func:`fmu.build.build_fmu`: freeze a :class:`~squeal.core.parametric.ParametricSystem` and build the FMU;
* :func:`fmu.bench.bench_fmu`: time a doStep with changed inputs and the build;
* ``fmu/slave.py``: the slave packaged into the FMU (needs only numpy and scipy at run time).

See ``fmu/README.md``.
"""

from .build import build_fmu
from .bench import bench_fmu as _bench

__all__ = ["bench_fmu", "build_fmu"]


def bench_fmu(system, **kwargs) -> dict:
    """See :func:`fmu.bench.bench_fmu` (imported lazily: it needs fmpy)."""
    return _bench(system, **kwargs)

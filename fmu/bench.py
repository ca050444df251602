"""Timings of the FMU: the build, and a doStep with changed inputs (set inputs, doStep, get all outputs).

:func:`bench_fmu` for the FMU of a ParametricSystem, :func:`bench_reduction_fmu` for that of a ParametricReduction.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from squeal.affine import AffineOperator, Parameter
from squeal.core.eigen import spectrum
from squeal.core.parametric import FRICTION, ParametricSystem
from squeal.core.mode_basis import ParametricReduction
from squeal.core.ranking import rank_modes
from squeal.errors import ParameterError

from .build import _VARIABLE_OF, build_fmu

__all__ = ["BUILD_TARGET_S", "REDUCTION_STEP_TARGET_S", "STEP_TARGET_S", "bench_fmu", "bench_reduction_fmu"]

#: Targets of issue 6: a doStep with changed inputs, and the build of the FMU.
STEP_TARGET_S = 0.100
BUILD_TARGET_S = 30.0
#: Target of issue 16: a doStep with changed inputs of the FMU of the FE brake's reduction (one BLAS thread).
REDUCTION_STEP_TARGET_S = 0.020


def bench_fmu(system: ParametricSystem, *, repeats: int = 20, mu: float = 0.5, omega: float = 10.0,
              workdir=None, **build_kwargs) -> dict:
    """Build the FMU of *system*, run it with fmpy in this process and time it.

    Returns a dict with the model size (``n``, ``terms``, ``fmu_bytes``), ``build_s``,
    ``instantiate_s`` (instantiate + initialise, including the first solve), per-step times in
    seconds for changed inputs (``step_changed_median_s``, ``..._max_s``, ``..._min_s``) and
    unchanged inputs (``step_unchanged_median_s``), the library's direct solve of the same points
    (``library_solve_median_s``) and the targets (``step_ok``, ``build_ok``).
    """
    with tempfile.TemporaryDirectory(prefix="squeal_fmu_bench_") as tmp:
        tmp = Path(workdir or tmp)
        t0 = time.perf_counter()
        path = build_fmu(system, tmp / "bench.fmu", mu=mu, omega=omega, **build_kwargs)
        build_s = time.perf_counter() - t0
        points = []
        for i in range(repeats):
            m = mu * (1.0 + 1e-3 * (i + 1))  # new mu: a solve
            point = system.point(m, omega)
            points.append(({"mu": m, "omega": omega}, lambda point=point: spectrum(system.at(point), point=point,
                                                                                   vectors=False)))
        timed = _time_steps(path, tmp, points)
    n_terms = len(system.M) + len(system.C) + len(system.K)
    med = statistics.median(timed["changed"])
    return {
        "n": system.n,
        "companion_size": 2 * system.n,
        "terms": n_terms,
        "parameters": len(system.parameters),
        "fmu_bytes": timed["fmu_bytes"],
        "build_s": build_s,
        "instantiate_s": timed["instantiate_s"],
        "repeats": repeats,
        **_summary(timed),
        "step_target_s": STEP_TARGET_S,
        "build_target_s": BUILD_TARGET_S,
        "step_ok": med < STEP_TARGET_S,
        "build_ok": build_s < BUILD_TARGET_S,
    }


def _summary(timed) -> dict:
    """Median, min and max of the changed steps, median of the unchanged ones and of the library's solves (s)."""
    return {"step_changed_median_s": statistics.median(timed["changed"]), "step_changed_min_s": min(timed["changed"]),
            "step_changed_max_s": max(timed["changed"]), "step_unchanged_median_s": statistics.median(timed["unchanged"]),
            "library_solve_median_s": statistics.median(timed["library"])}


def _time_steps(path: Path, tmp: Path, points) -> dict:
    """Run the FMU at *path* with fmpy in this process: per (inputs {variable: value}, library solve) of *points*,
    one step with the changed inputs and one with the same inputs again, and the library's solve (s)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    reals = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    ints = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Integer"]
    at_status = ints.index(vr["status"])
    unzipped = extract(str(path), unzipdir=str(tmp / "unzipped"))
    t0 = time.perf_counter()
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="bench")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    inst_s = time.perf_counter() - t0
    changed, unchanged, lib, status, outputs, solved = [], [], [], [], [], []
    names = {v.valueReference: v.name for v in md.modelVariables}
    t, h = 0.0, 1e-3

    def step(inputs, t):
        """One step as an importer does it: set the inputs, doStep, read every output (s)."""
        t0 = time.perf_counter()
        fmu.setReal([vr[k] for k in inputs], list(inputs.values()))
        fmu.doStep(t, h)
        outputs.append(dict(zip((names[r] for r in reals), fmu.getReal(reals))))
        status.append(fmu.getInteger(ints)[at_status])
        return time.perf_counter() - t0

    try:
        for inputs, solve in points:
            changed.append(step(inputs, t))
            unchanged.append(step(inputs, t + h))  # the same inputs again: cached outputs
            t += 2 * h
            t0 = time.perf_counter()
            solved.append(solve())
            lib.append(time.perf_counter() - t0)
        fmu.terminate()
    finally:
        fmu.freeInstance()
    return {"changed": changed, "unchanged": unchanged, "library": lib, "instantiate_s": inst_s,
            "fmu_bytes": path.stat().st_size, "ok_steps": sum(1 for s in status if s == 0),
            "outputs": outputs[::2], "solved": solved,
            "band_hz": (float(_start(md, "band_low")), float(_start(md, "band_high"))),
            "n_outputs": sum(1 for v in md.modelVariables if v.name.endswith("].sigma"))}


def _start(md, name):
    """The start value of the variable *name* of the model description *md*."""
    return next(v.start for v in md.modelVariables if v.name == name)


def bench_reduction_fmu(reduction: ParametricReduction, *, repeats: int = 20, workdir=None, **build_kwargs) -> dict:
    """Build the FMU of a :class:`~squeal.core.parametric_reduction.ParametricReduction`, run it with fmpy in
    this process and time a doStep with changed inputs (set the inputs, doStep, read every output).

    The inputs sweep the varied parameters' ranges (*repeats* points, the k-th parameter at the
    fractions ``((i + 1/2) / repeats * (k + 1)) mod 1`` of its range). Returns a dict: the model
    (``n``, ``modes``, ``basis_columns``, ``largest_block``, ``terms``, ``fmu_bytes``), ``build_s``,
    ``instantiate_s``, per-step times in seconds (``step_changed_median_s``, ``..._min_s``,
    ``..._max_s``, ``step_unchanged_median_s``), ``library_solve_median_s`` (``reduction.solve(point,
    vectors=False)`` at the same points), ``ok_steps`` (steps with status 0) and the target
    (``step_target_s`` = :data:`REDUCTION_STEP_TARGET_S`, ``step_ok``). Run with one BLAS thread
    (``OPENBLAS_NUM_THREADS=1`` before numpy is imported, or :mod:`squeal.threads`) for the issue's number.
    """
    if not isinstance(reduction, ParametricReduction):
        raise ParameterError(f"bench_reduction_fmu: expected a ParametricReduction, not {type(reduction).__name__}")
    with tempfile.TemporaryDirectory(prefix="squeal_fmu_bench_") as tmp:
        tmp = Path(workdir or tmp)
        t0 = time.perf_counter()
        path = build_fmu(reduction, tmp / "bench.fmu", **build_kwargs)
        build_s = time.perf_counter() - t0
        points = []
        for i in range(repeats):
            values = {name: lo + (hi - lo) * (((i + 0.5) / repeats * (k + 1)) % 1.0)
                      for k, (name, lo, hi) in enumerate(reduction.ranges)}
            point = reduction.at_values(values)
            points.append(({_VARIABLE_OF.get(k, k): x for k, x in values.items()},
                           lambda point=point: reduction.solve(point, vectors=False)))
        timed = _time_steps(path, tmp, points)
    med = statistics.median(timed["changed"])
    worst = 0.0
    for got, s in zip(timed["outputs"], timed["solved"]):
        want = rank_modes(s, timed["band_hz"], timed["n_outputs"])
        worst = max([worst] + [abs(got[k] - w) / max(abs(w), 1e-300) for k, w in want.items() if k in got and w != got[k]])
    return {
        "n": reduction.n,
        "modes": reduction.modes,
        "basis_columns": reduction.size,
        "largest_block": max(b.size for b in reduction.blocks),
        "terms": len(reduction.system.M) + len(reduction.system.C) + len(reduction.system.K),
        "varied": [r[0] for r in reduction.ranges],
        "fmu_bytes": timed["fmu_bytes"],
        "build_s": build_s,
        "instantiate_s": timed["instantiate_s"],
        "repeats": repeats,
        "ok_steps": timed["ok_steps"],
        "max_relative_difference": worst,  # the FMU's outputs against the library's at the same inputs (0: bit for bit)
        **_summary(timed),
        "step_target_s": REDUCTION_STEP_TARGET_S,
        "step_ok": med <= REDUCTION_STEP_TARGET_S,
    }


def synthetic_system(n: int, n_springs: int = 8, seed: int = 0) -> ParametricSystem:
    """A random real parametric system of *n* DOFs shaped like a projected brake (for timing only).

    M = I + mu M1, C = C0 + mu C1 + Omega G, K = K0 + mu K1 + Omega K2 + Omega^2 K3 + sum k_j K_j.
    """
    rng = np.random.default_rng(seed)

    def sym(scale):
        a = rng.standard_normal((n, n)) * scale / n
        return a + a.T

    def skew(scale):
        a = rng.standard_normal((n, n)) * scale / n
        return a - a.T

    w2 = (2 * np.pi * np.linspace(500.0, 20000.0, n)) ** 2
    K0 = np.diag(w2)
    springs = tuple(Parameter(f"k{j}", 1e7, "N/m", lower=0.0) for j in range(n_springs))
    K = AffineOperator((K0, sym(1e6), sym(1e2), -np.eye(n)) + tuple(sym(1e-2) for _ in springs),
                       (1.0, FRICTION, "Omega", "Omega ** 2") + tuple(p.name for p in springs))
    C = AffineOperator((2e-3 * np.sqrt(K0), sym(1.0), skew(1.0)), (1.0, FRICTION, "Omega"))
    M = AffineOperator((np.eye(n), sym(1e-3)), (1.0, FRICTION))
    return ParametricSystem(tuple(f"q{i}" for i in range(n)), M, C, K, springs)

"""Timings of the FMU: the build, and a doStep with changed inputs (set inputs, doStep, get all outputs)."""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from squeal.affine import AffineOperator, Parameter
from squeal.core.eigen import spectrum
from squeal.core.parametric import FRICTION, ParametricSystem

from .build import build_fmu

__all__ = ["BUILD_TARGET_S", "STEP_TARGET_S", "bench_fmu"]

#: Targets of issue 6: a doStep with changed inputs, and the build of the FMU.
STEP_TARGET_S = 0.100
BUILD_TARGET_S = 30.0


def bench_fmu(system: ParametricSystem, *, repeats: int = 20, mu: float = 0.5, omega: float = 10.0,
              workdir=None, **build_kwargs) -> dict:
    """Build the FMU of *system*, run it with fmpy in this process and time it.

    Returns a dict with the model size (``n``, ``terms``, ``fmu_bytes``), ``build_s``,
    ``instantiate_s`` (instantiate + initialise, including the first solve), per-step times in
    seconds for changed inputs (``step_changed_median_s``, ``..._max_s``, ``..._min_s``) and
    unchanged inputs (``step_unchanged_median_s``), the library's direct solve of the same points
    (``library_solve_median_s``) and the targets (``step_ok``, ``build_ok``).
    """
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    with tempfile.TemporaryDirectory(prefix="squeal_fmu_bench_") as tmp:
        tmp = Path(workdir or tmp)
        t0 = time.perf_counter()
        path = build_fmu(system, tmp / "bench.fmu", mu=mu, omega=omega, **build_kwargs)
        build_s = time.perf_counter() - t0
        md = read_model_description(str(path))
        vr = {v.name: v.valueReference for v in md.modelVariables}
        reals = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
        ints = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Integer"]
        unzipped = extract(str(path), unzipdir=str(tmp / "unzipped"))
        t0 = time.perf_counter()
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                        instanceName="bench")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        inst_s = time.perf_counter() - t0
        changed, unchanged, lib = [], [], []
        t, h = 0.0, 1e-3

        def step(m, t):
            """One step as an importer does it: set the inputs, doStep, read every output (s)."""
            t0 = time.perf_counter()
            fmu.setReal([vr["mu"], vr["omega"]], [m, omega])
            fmu.doStep(t, h)
            fmu.getReal(reals)
            fmu.getInteger(ints)
            return time.perf_counter() - t0

        try:
            for i in range(repeats):
                m = mu * (1.0 + 1e-3 * (i + 1))
                changed.append(step(m, t))  # new mu: a solve
                unchanged.append(step(m, t + h))  # the same inputs again: cached outputs
                t += 2 * h
                point = system.point(m, omega)
                t0 = time.perf_counter()
                spectrum(system.at(point), point=point, vectors=False)
                lib.append(time.perf_counter() - t0)
            fmu.terminate()
        finally:
            fmu.freeInstance()
        n_terms = len(system.M) + len(system.C) + len(system.K)
        med = statistics.median(changed)
        return {
            "n": system.n,
            "companion_size": 2 * system.n,
            "terms": n_terms,
            "parameters": len(system.parameters),
            "fmu_bytes": path.stat().st_size,
            "build_s": build_s,
            "instantiate_s": inst_s,
            "repeats": repeats,
            "step_changed_median_s": med,
            "step_changed_min_s": min(changed),
            "step_changed_max_s": max(changed),
            "step_unchanged_median_s": statistics.median(unchanged),
            "library_solve_median_s": statistics.median(lib),
            "step_target_s": STEP_TARGET_S,
            "build_target_s": BUILD_TARGET_S,
            "step_ok": med < STEP_TARGET_S,
            "build_ok": build_s < BUILD_TARGET_S,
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

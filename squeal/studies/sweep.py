"""Parameter sweeps with mode tracking by eigenvector correlation, spread over the local cores.

Modes are followed from step to step by the modal assurance criterion (MAC) of their
eigenvectors, solved as an assignment problem, not by sort order: when two modes coalesce and
split into a growing and a decaying one (the flutter of mode coupling), each track keeps its
identity and its sign of sigma.
"""

from __future__ import annotations

import csv
import math
import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from ..core.eigen import Spectrum, noise_index, solve_standard, spectrum
from ..errors import ParameterError
from ..io import atomic_write, write_json
from ..core.parametric import ParametricSystem
from ..threads import BLAS_ENV, worker_env
import signal
import sys
import threading
import time

__all__ = ["Sweep", "sweep", "track", "mac", "die_with_parent"]


def mac(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Modal assurance criterion |a^H b|^2 / (|a|^2 |b|^2) between the columns of A and B."""
    num = np.abs(A.conj().T @ B) ** 2
    den = np.outer(np.sum(np.abs(A) ** 2, axis=0), np.sum(np.abs(B) ** 2, axis=0))
    return num / np.maximum(den, 1e-300)


def track(spectra: Sequence[Spectrum], min_mac: float = 0.2, frequency_weight: float = 0.2) -> np.ndarray:
    """Follow modes through *spectra*; returns eigenvalues of shape (n_tracks, n_steps), NaN where absent.

    The cost of pairing mode i of the previous step with mode j of this one is
    ``1 - MAC(v_i, v_j) + frequency_weight * |f_i - f_j| / f_i``; pairs with MAC below
    *min_mac* are not made (the mode left the band or appeared).
    """
    if not spectra:
        raise ParameterError("track: no spectra")
    n_steps = len(spectra)
    rows: list[list[complex]] = []
    last_vec: list[np.ndarray] = []
    last_f: list[float] = []
    open_tracks: list[int] = []
    for step, s in enumerate(spectra):
        if s.vectors is None:
            raise ParameterError("track: spectra need eigenvectors")
        cur = list(range(len(s)))
        assigned = {}
        if open_tracks and cur:
            P = np.column_stack([last_vec[t] for t in open_tracks])
            m = mac(P, s.vectors)
            fp = np.array([last_f[t] for t in open_tracks])
            cost = 1 - m + frequency_weight * np.abs(fp[:, None] - s.omega[None, :]) / np.maximum(fp[:, None], 1e-300)
            ri, ci = scipy.optimize.linear_sum_assignment(cost)
            for a, b in zip(ri, ci):
                if m[a, b] >= min_mac:
                    assigned[b] = open_tracks[a]
        still_open = []
        for j in cur:
            t = assigned.get(j)
            if t is None:
                t = len(rows)
                rows.append([complex(np.nan, np.nan)] * n_steps)
                last_vec.append(None)
                last_f.append(0.0)
            rows[t][step] = s.eigenvalues[j]
            last_vec[t] = s.vectors[:, j]
            last_f[t] = s.omega[j]
            still_open.append(t)
        open_tracks = still_open
    return np.array(rows, dtype=complex).reshape(len(rows), n_steps)


@dataclass(frozen=True)
class Sweep:
    """Tracked eigenvalues along a swept parameter.

    Attributes
    ----------
    parameter : str
        ``"mu"``, ``"omega"`` (rad/s) or a stiffness name.
    values : ndarray (n_steps,)
    eigenvalues : ndarray (n_tracks, n_steps)
        NaN where a track is absent.
    """

    parameter: str
    values: np.ndarray
    eigenvalues: np.ndarray

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.eigenvalues.imag / (2 * np.pi)

    @property
    def sigma(self) -> np.ndarray:
        return self.eigenvalues.real

    @property
    def noise_index(self) -> np.ndarray:
        with np.errstate(invalid="ignore"):
            return noise_index(np.nan_to_num(self.eigenvalues)) * np.where(np.isnan(self.eigenvalues.real), np.nan, 1)

    def write_csv(self, path) -> None:
        """One row per (track, step): parameter value, frequency_hz, sigma_per_s, noise_index."""

        def write(tmp):
            with open(tmp, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["track", self.parameter, "frequency_hz", "sigma_per_s", "noise_index"])
                for t in range(self.eigenvalues.shape[0]):
                    for s, v in enumerate(self.values):
                        lam = self.eigenvalues[t, s]
                        if not math.isnan(lam.real):
                            w.writerow([t, f"{v:.10g}", f"{lam.imag / (2 * np.pi):.8g}", f"{lam.real:.8g}",
                                        f"{noise_index(np.array([lam]))[0]:.8g}"])

        atomic_write(path, write)

    def to_dict(self) -> dict:
        return {
            "parameter": self.parameter,
            "values": self.values,
            "tracks": [
                {"frequency_hz": self.frequency_hz[t], "sigma_per_s": self.sigma[t], "noise_index": self.noise_index[t]}
                for t in range(self.eigenvalues.shape[0])
            ],
        }

    def write_json(self, path) -> None:
        write_json(path, self.to_dict())


def _solve_points(system, points, band, solver):
    out = []
    for p in points:
        s = spectrum(system.at(p), solver, point=p) if isinstance(system, ParametricSystem) else system.solve(p)
        if band is not None:
            s = s.band(*band)
        out.append(s)
    return out


_POOL_ENV = BLAS_ENV


def one_blas_thread_env():
    """Within the block, processes spawned inherit one BLAS/OpenMP thread each (:func:`squeal.threads.worker_env`)."""
    return worker_env(1)


def die_with_parent(parent_pid: int) -> None:
    """Worker-process initializer: end this process when the process *parent_pid* ends, even by SIGKILL.

    On Linux ``prctl(PR_SET_PDEATHSIG, SIGTERM)`` (the kernel signals the worker when the thread
    that spawned it exits; pools spawn from the calling thread); everywhere a daemon thread that
    checks ``os.getppid()`` every second (a worker whose parent died is re-parented) and exits.
    """
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM), 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(1)

    def watch():
        while True:
            time.sleep(1.0)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="squeal-parent-watchdog", daemon=True).start()


def _map_parallel(fn, chunks, workers, progress):
    """Run fn(chunk) over *chunks* in *workers* spawned processes with one BLAS thread each."""
    with one_blas_thread_env():
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=die_with_parent,
                                 initargs=(os.getpid(),)) as pool:
            futures = [pool.submit(fn, *c) for c in chunks]
            results = []
            for i, f in enumerate(futures, start=1):
                results.append(f.result())
                if progress:
                    progress(i, len(futures))
    return results


def sweep(
    system: ParametricSystem,
    parameter: str,
    values,
    *,
    mu: float = 0.0,
    omega: float = 0.0,
    springs=None,
    band_hz: tuple[float, float] | None = None,
    solver: Callable = solve_standard,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Sweep:
    """Solve *system* along *values* of *parameter* and track the modes.

    Parameters
    ----------
    system : ParametricSystem or a reduced model
        Full or projected (:attr:`ProjectedSystem.system`: tracking then runs on the small
        modal coordinates, which is fast and exact for the projected problem), solved by
        *solver*; or any model with ``point(mu, omega, values)`` and ``solve(point) -> Spectrum``
        (e.g. a :class:`~squeal.core.parametric_reduction.ParametricReduction`: lifted vectors;
        *solver* unused).
    parameter : str
        ``"mu"``, ``"omega"`` or a stiffness name of *system*.
    values : sequence of float
    mu, omega, springs :
        The fixed values of the other inputs.
    band_hz : (low, high), optional
        Keep only modes in this band (Hz).
    workers : int, optional
        Processes (default: all cores; 1 runs in this process).
    """
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or values.size == 0 or not np.all(np.isfinite(values)):
        raise ParameterError(f"sweep values of '{parameter}' must be a non-empty list of finite numbers")
    base = dict(springs or {})
    points = []
    for v in values:
        if parameter == "mu":
            points.append(system.point(v, omega, base))
        elif parameter == "omega":
            points.append(system.point(mu, v, base))
        else:
            points.append(system.point(mu, omega, {**base, parameter: v}))
    workers = workers or os.cpu_count() or 1
    if workers <= 1 or len(points) < 4 * workers:
        spectra = []
        for i, p in enumerate(points, start=1):
            spectra.extend(_solve_points(system, [p], band_hz, solver))
            if progress:
                progress(i, len(points))
    else:
        n_chunks = min(len(points), 8 * workers)
        edges = np.linspace(0, len(points), n_chunks + 1).astype(int)
        chunks = [(system, points[a:b], band_hz, solver) for a, b in zip(edges[:-1], edges[1:])]
        spectra = [s for part in _map_parallel(_solve_points, chunks, workers, progress) for s in part]
    return Sweep(parameter, values, track(spectra))

"""Running the samples: evaluators, local and Dask executors, the streamed JSON-lines file, resume.

An *evaluator* is a picklable callable ``evaluator(values: dict) -> eigenvalues`` (complex,
1/s; one of each conjugate pair or all, only omega > 0 is used). :class:`SystemEvaluator`
re-evaluates any :class:`~squeal.core.parametric.ParametricSystem` (the 2-DOF model of
:mod:`squeal.core.minimal`, or a projected brake), whose named parameters (springs, damping ratios)
are inputs besides mu and omega; :func:`brake_evaluator` takes mu and Omega from the Case. Every sample is a
weighted sum of stored matrices and one eigenvalue solve; nothing is re-assembled.

Executors ship the evaluator to each worker once: :class:`LocalExecutor` by the process
pool's initializer (spawned processes, one BLAS thread each, as :mod:`squeal.studies.sweep`),
:class:`DaskExecutor` by ``client.scatter(evaluator, broadcast=True)``. Samples go out in
chunks; a sample that raises is retried ``spec.retries`` times inside the worker and then
returned as failed with its error text. Results come back in completion order and are
appended, one JSON line each, to the output file (flushed per line); the final result is
ordered by sample index, so it does not depend on the executor or the worker count.

What a re-evaluation keeps
--------------------------
A sample changes the weights of the stored terms only. Kept from the nominal build are the
projection basis (real modes at mu = 0 plus the complex modes at the first mu and last Omega),
the Craig-Bampton basis (``pad_modulus`` and ``friction_layer_factor`` are high-rank,
*projected* terms of the reduction: Galerkin, not exact, away from the nominal value), the
static contact state (the nodes in contact at the nominal pad modulus and line pressure) and
the shape of the modal damping (the modes of the nominal springs, scaled by the sampled ratio).
At the paper's lowest pad modulus the projected re-evaluation agrees closely with the full
solve of the same coupled model (``squeal bench propensity`` measures it), but the model
rebuilt at that modulus (contact re-solved, a few nodes more in contact, Craig-Bampton again)
differs by per cents in frequency and far more in sigma, mostly through the contact state.
The scatter of the pad modulus is therefore a scatter at a fixed contact state; build the
model at the centre of the range, or one model per modulus interval, where the contact state
matters.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import OutputError, ParameterError, SquealError, nearest
from ..sweep import die_with_parent, one_blas_thread_env
from .spec import FIXED_INPUTS, Design, PropensitySpec, check_support, design
from ...core.eigen import spectrum
from ...core.parametric import ParametricSystem
from ...model.case import Case, as_case
from ...core.eigen import noise_index
import multiprocessing
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from .results import summarise

__all__ = ["SystemEvaluator", "brake_evaluator", "LocalExecutor", "DaskExecutor", "SerialExecutor",
           "evaluate_sample", "read_stream", "FORMAT_VERSION"]

FORMAT_VERSION = 1


@dataclass(frozen=True)
class SystemEvaluator:
    """Eigenvalues of a parametric system at sampled inputs.

    Attributes
    ----------
    system : ParametricSystem
        E.g. ``model.projected.system`` or :func:`squeal.core.minimal.two_dof`. Its named
        parameters (springs, ``disc_damping_ratio``, ``stationary_damping_ratio``, ...) are inputs
        besides ``mu`` and ``omega``.
    mu, omega : float
        Values of mu and Omega (rad/s) when they are not sampled.
    fingerprint : str
        Hash of the stored matrices, coefficients and nominal values (part of the resume check).
    """

    system: object
    mu: float = 0.0
    omega: float = 0.0
    fingerprint: str = ""

    def __post_init__(self):
        if not self.fingerprint:
            h = hashlib.sha256()
            if hasattr(self.system, "fingerprint_arrays"):  # a reduced model: its bases and anchors
                for A in self.system.fingerprint_arrays():
                    h.update(np.ascontiguousarray(A).tobytes())
            else:
                for name in ("M", "C", "K"):
                    for c, A in getattr(self.system, name):
                        h.update(np.ascontiguousarray(A).tobytes())
                        h.update(c.text.encode())
            h.update(repr(sorted(self.system.nominal_values.items())).encode())
            h.update(repr((float(self.mu), float(self.omega))).encode())
            object.__setattr__(self, "fingerprint", h.hexdigest()[:16])

    @property
    def input_names(self) -> tuple[str, ...]:
        return ("mu", "omega") + self.system.parameter_names

    def check(self, names: Iterable[str]) -> None:
        """Refuse input names the model does not have (nearest name given)."""
        valid = self.input_names
        varied = getattr(self.system, "varied", None)  # a reduced model answers only over its ranges
        for n in names:
            if n not in valid:
                hint = " (not a parameter of this model)" if n in FIXED_INPUTS else nearest(n, valid)
                raise ParameterError(f"unknown propensity input '{n}'{hint}; valid: {list(valid)}")
            if varied is not None and {"omega": "Omega"}.get(n, n) not in varied:
                raise ParameterError(f"propensity input '{n}' is held fixed by the reduced model, which varies only "
                                     f"{list(varied)}: add it to [reduction] parameters")

    def __call__(self, values: dict) -> np.ndarray:
        values = dict(values)
        mu = values.pop("mu", self.mu)
        omega = values.pop("omega", self.omega)
        point = self.system.point(mu, omega, values)
        if not isinstance(self.system, ParametricSystem):  # a reduced model
            return self.system.solve(point, vectors=False).eigenvalues
        return spectrum(self.system.at(point), point=point, vectors=False).eigenvalues


def brake_evaluator(model, cfg: dict | Case, omega: float | None = None) -> SystemEvaluator:
    """A :class:`SystemEvaluator` of an :class:`~squeal.model.build.AnalysisModel`'s projected system.

    mu and Omega default to the Case's ``nominal`` point (:class:`squeal.model.case.Case`: the
    first friction coefficient and the last disc speed, where the projection basis is enriched);
    *cfg* is the configuration or its Case. The damping ratios are inputs as parameters of the
    projected system (exact: their terms are projected on the same basis).
    """
    case = as_case(cfg)
    if model.projected is None:
        raise ParameterError("brake_evaluator: the model has no projected system (build_model(cfg, projected=True))")
    return SystemEvaluator(model.projected.system, case.nominal.mu, case.nominal.omega if omega is None else omega)


def evaluate_sample(evaluator: Callable, index: int, values: dict, report_band_hz, retries: int) -> dict:
    """One sample with retries: the JSON-lines record (unstable modes in the report band, or the error)."""
    lo, hi = report_band_hz
    error = ""
    for attempt in range(1, int(retries) + 2):
        try:
            lam = np.asarray(evaluator(dict(values)), dtype=complex).ravel()
            f = lam.imag / (2 * np.pi)
            lam = lam[(f >= lo) & (f <= hi) & (lam.imag > 0)]
            if not np.all(np.isfinite(lam)):
                raise FloatingPointError("non-finite eigenvalues")
            alpha = noise_index(lam)
            unstable = lam.real > 1e-9 * np.abs(lam)  # as Spectrum.unstable_mask: rounding noise is not squeal
            order = np.argsort(lam.imag[unstable])
            u = lam[unstable][order]
            return {"index": int(index), "status": "ok", "attempts": attempt, "inputs": values,
                    "n_modes": int(lam.size),
                    "max_sigma_per_s": float(lam.real.max()) if lam.size else None,
                    "max_noise_index": float(alpha.max()) if lam.size else None,
                    "unstable": [[float(z.imag / (2 * np.pi)), float(z.real), float(a)]
                                 for z, a in zip(u, alpha[unstable][order])]}
        except Exception as exc:  # noqa: BLE001 - any failure of a sample is retried, then reported
            error = f"{type(exc).__name__}: {exc}".splitlines()[0][:500]
            last_tb = traceback.format_exc(limit=3)
    return {"index": int(index), "status": "failed", "attempts": int(retries) + 1, "inputs": values, "error": error,
            "traceback": last_tb[-2000:]}


# --- workers -------------------------------------------------------------------------------------

_WORKER: dict = {}


def _init_worker(evaluator, parent_pid=None):
    if parent_pid is not None:
        die_with_parent(parent_pid)  # a SIGKILLed run leaves no workers behind
    _WORKER["evaluator"] = evaluator


def _run_chunk(chunk, report_band_hz, retries, evaluator=None):
    ev = evaluator if evaluator is not None else _WORKER["evaluator"]
    return [evaluate_sample(ev, i, v, report_band_hz, retries) for i, v in chunk]


class SerialExecutor:
    """In this process, one sample after another (``workers = 1``)."""

    name = "serial"
    workers = 1

    def map_chunks(self, evaluator, chunks, report_band_hz, retries):
        for c in chunks:
            yield _run_chunk(c, report_band_hz, retries, evaluator)

    def close(self):
        pass


class LocalExecutor:
    """A pool of *workers* spawned processes (default all cores), the evaluator sent once to each."""

    name = "local"

    def __init__(self, workers: int | None = None):
        w = workers or os.cpu_count() or 1
        if isinstance(w, bool) or int(w) != w or w < 1:
            raise ParameterError(f"workers must be an integer >= 1 but found {workers!r}")
        self.workers = int(w)

    def map_chunks(self, evaluator, chunks, report_band_hz, retries):
        with one_blas_thread_env():
            ctx = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(self.workers, mp_context=ctx, initializer=_init_worker,
                                     initargs=(evaluator, os.getpid())) as pool:
                chunks = iter(chunks)
                pending = set()
                # keep 2 chunks per worker in flight: streaming without queueing the whole run
                for c in chunks:
                    pending.add(pool.submit(_run_chunk, c, report_band_hz, retries))
                    if len(pending) >= 2 * self.workers:
                        break
                while pending:
                    done, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for f in done:
                        try:
                            yield f.result()
                        except BrokenProcessPool:
                            raise SquealError("propensity: a worker process died (out of memory?); the finished "
                                              "samples are in the output file, continue with --resume") from None
                        nxt = next(chunks, None)
                        if nxt is not None:
                            pending.add(pool.submit(_run_chunk, nxt, report_band_hz, retries))

    def close(self):
        pass


class DaskExecutor:
    """A Dask distributed cluster: ``DaskExecutor("tcp://host:8786")`` or ``DaskExecutor(client=client)``.

    The evaluator is scattered to every worker once (``broadcast=True``); each chunk is a task.
    """

    name = "dask"

    def __init__(self, address: str | None = None, *, client=None):
        try:
            from distributed import Client
        except ImportError:
            raise SquealError("--scheduler needs dask distributed: pip install 'squeal[dask]'") from None
        if client is None:
            if not address:
                raise ParameterError("DaskExecutor: give a scheduler address or a client")
            try:
                client = Client(address, timeout="20s")
            except (OSError, TimeoutError) as exc:
                raise SquealError(f"cannot connect to the Dask scheduler at {address}: {exc}".splitlines()[0]) from None
            self._own = True
        else:
            self._own = False
        self.client = client
        self.workers = max(len(client.scheduler_info().get("workers", {})), 1)

    def map_chunks(self, evaluator, chunks, report_band_hz, retries):
        from distributed import as_completed

        ev = self.client.scatter(evaluator, broadcast=True)
        chunks = iter(chunks)
        first = [self.client.submit(_run_chunk, c, report_band_hz, retries, ev, pure=False)
                 for _, c in zip(range(4 * self.workers), chunks)]
        seq = as_completed(first)
        for f in seq:
            yield f.result()
            f.release()
            nxt = next(chunks, None)
            if nxt is not None:
                seq.add(self.client.submit(_run_chunk, nxt, report_band_hz, retries, ev, pure=False))

    def close(self):
        if self._own:
            self.client.close()


# --- the stream file -----------------------------------------------------------------------------

def read_stream(path, expected_hash: str | None = None) -> tuple[dict, dict[int, dict]]:
    """(header, {index: record}) of a JSON-lines output file; a torn last line is ignored.

    Raises :class:`~squeal.errors.SquealError` when the header's hash is not *expected_hash*.
    A later record of an index replaces an earlier one (a retried sample on resume).
    """
    path = Path(path)
    header, records = None, {}
    with open(path, "rb") as fh:
        lines = fh.read().split(b"\n")
    for k, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except ValueError:
            if k >= len(lines) - 2:  # the line being written when the run was killed
                break
            raise SquealError(f"{path}: line {k + 1} is not JSON; not a propensity output file") from None
        if header is None:
            if rec.get("type") != "header":
                raise SquealError(f"{path}: no header line; not a propensity output file")
            header = rec
            if expected_hash is not None and rec.get("hash") != expected_hash:
                raise SquealError(f"{path} was written by a run with another configuration, sample count or seed "
                                  f"(hash {rec.get('hash')}, this run {expected_hash}); refusing to resume: "
                                  f"remove the file or give another --out")
            continue
        records[int(rec["index"])] = rec
    if header is None:
        raise SquealError(f"{path}: empty; not a propensity output file")
    return header, records


def _truncate_torn_tail(path: Path) -> None:
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with open(path, "r+b") as fh:
            fh.truncate(data.rfind(b"\n") + 1)


def _chunks(todo: list[int], values: np.ndarray, names, size: int):
    for a in range(0, len(todo), size):
        yield [(i, {n: float(values[i, j]) for j, n in enumerate(names)}) for i in todo[a:a + size]]


def run_propensity(model_or_evaluator, spec: PropensitySpec, n_samples: int, *, seed: int = 0, executor=None,
                   out=None, resume: bool = False, progress=None, chunk_size: int | None = None,
                   model_fingerprint: str | None = None):
    """Monte Carlo squeal propensity: evaluate the design, stream the samples, summarise.

    Parameters
    ----------
    model_or_evaluator : AnalysisModel or callable
        An evaluator ``f(values) -> eigenvalues`` (e.g. :class:`SystemEvaluator`), or an
        :class:`~squeal.model.build.AnalysisModel` with a projected system (then
        ``SystemEvaluator(model.projected.system)`` without damping inputs; use
        :func:`brake_evaluator` for those).
    spec : PropensitySpec
    n_samples : int
        Evaluations (the Saltelli design may use fewer, see :mod:`squeal.studies.propensity.spec`).
    seed : int
    executor : SerialExecutor, LocalExecutor or DaskExecutor, optional
        Default: :class:`LocalExecutor` on all cores.
    out : path, optional
        JSON-lines file: a header (hash of spec, count, seed, model) and one line per finished
        sample (index, inputs, status, unstable modes as [frequency_hz, sigma_per_s, noise_index]).
        Without *resume* it must not exist.
    resume : bool
        Continue *out*: done indices are skipped (failed ones are tried again), the hash must match.
    progress : callable, optional
        ``progress(done, total)``.
    chunk_size : int, optional
        Samples per task (default: about 8 tasks per worker, at most 64 samples).
    model_fingerprint : str, optional
        Identifies the model in the hash (default: the evaluator's ``fingerprint`` attribute).

    Returns
    -------
    PropensityResult
    """
    evaluator = model_or_evaluator
    if hasattr(model_or_evaluator, "projected") and hasattr(model_or_evaluator, "brake"):
        if model_or_evaluator.projected is None:
            raise ParameterError("run_propensity: the model has no projected system")
        evaluator = SystemEvaluator(model_or_evaluator.projected.system)
    if not callable(evaluator):
        raise ParameterError(f"run_propensity: expected an evaluator (callable) or an AnalysisModel, "
                             f"not {type(evaluator).__name__}")
    if hasattr(evaluator, "check"):
        evaluator.check(spec.names)
    if isinstance(evaluator, SystemEvaluator):  # its inputs are a brake's: mu >= 0, stiffness > 0, ...
        for d in spec.inputs:
            check_support(d)
    t0 = time.perf_counter()
    des: Design = design(spec, n_samples, seed)
    fp = model_fingerprint if model_fingerprint is not None else str(getattr(evaluator, "fingerprint", "")
                                                                     or type(evaluator).__qualname__)
    run_hash = spec.fingerprint(n_samples, seed, fp)
    records: dict[int, dict] = {}
    fh = None
    if out is not None:
        out = Path(out)
        if resume and out.exists():
            _, records = read_stream(out, run_hash)
            records = {i: r for i, r in records.items() if r["status"] == "ok" and i < des.n_rows}
            _truncate_torn_tail(out)
            fh = open(out, "a", encoding="utf-8")
        else:
            if out.exists() and not resume:
                raise SquealError(f"{out} exists; continue it with --resume (resume=True) or remove it")
            out.parent.mkdir(parents=True, exist_ok=True)
            fh = open(out, "w", encoding="utf-8")
            header = {"type": "header", "version": FORMAT_VERSION, "hash": run_hash, "design": des.kind,
                      "n_rows": des.n_rows, "n_samples": int(n_samples), "seed": int(seed), "names": list(spec.names)}
            fh.write(json.dumps(header) + "\n")
            fh.flush()
    elif resume:
        raise ParameterError("run_propensity: resume needs an output file (out=...)")
    executor = executor if executor is not None else LocalExecutor()
    todo = [i for i in range(des.n_rows) if i not in records]
    resumed = des.n_rows - len(todo)
    workers = max(int(getattr(executor, "workers", 1)), 1)
    size = chunk_size or max(1, min(64, math.ceil(len(todo) / (8 * workers)) if todo else 1))
    done = resumed
    if progress:
        progress(done, des.n_rows)
    t_eval = time.perf_counter()
    try:
        if todo:
            for part in executor.map_chunks(evaluator, _chunks(todo, des.values, spec.names, size),
                                            spec.report_band_hz, spec.retries):
                for rec in part:
                    records[rec["index"]] = rec
                    if fh is not None:
                        try:
                            fh.write(json.dumps(rec) + "\n")
                            fh.flush()
                        except OSError as exc:
                            raise OutputError(f"cannot write {out}: {exc.strerror or exc}; the samples before are "
                                              "in it, continue with --resume") from None
                done += len(part)
                if progress:
                    progress(done, des.n_rows)
    finally:
        if fh is not None:
            fh.close()
    seconds = {"total": time.perf_counter() - t0, "evaluation": time.perf_counter() - t_eval}
    return summarise(spec, des, records, n_samples=int(n_samples), seed=int(seed), run_hash=run_hash,
                     executor=f"{executor.name} ({workers} worker{'s' if workers > 1 else ''})", seconds=seconds,
                     resumed=resumed)

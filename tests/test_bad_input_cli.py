"""Bad command-line input and output trouble (issue 14, item 6: the CLI, output and job cases).

Every refusal here must come before any model is built: ``build_model`` is replaced by a
function that fails the test, so these tests take milliseconds. The exceptions are the worker
test (a process pool is started and its parent SIGKILLed) and the 100,000-row pairing.
"""

from __future__ import annotations

import dataclasses
import errno
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

import squeal.model.build
from squeal.cli import main
from squeal.errors import OutputError, ParameterError
from squeal.studies.gap import pairing
from squeal.studies.gap.data import Observations, Predictions
from squeal.io import OutputSet, atomic_write, check_output, write_json

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _no_build(monkeypatch):
    """Any model build in these tests is a failure: the checks must come first."""
    def refuse(*a, **k):
        raise AssertionError("a model was built before the bad input was refused")

    monkeypatch.setattr(squeal.model.build, "build_model", refuse)


def _refused(capsys, argv, *words):
    """main(argv) exits 2 with one line 'squeal: error: ...' containing *words*, no traceback."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("squeal: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    for w in words:
        assert str(w) in err, (w, err)
    return err


def _files(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


# ---------------------------------------------------------------------- 1. output paths
def _output_cases(tmp: Path):
    f = tmp / "a_file"
    d = tmp / "a_folder"
    csv = tmp / "m.csv"
    return [
        (["analyze", "--out", str(f)], "--out", f),
        (["analyze", "--json", str(d)], "--json", d),
        (["analyze", "--out", str(f / "sub")], "--out", f),
        (["discs", "--out", str(f)], "--out", f),
        (["discs", "--json", str(d)], "--json", d),
        (["sweep", "--out", str(f)], "--out", f),
        (["verify", "--out", str(f)], "--out", f),
        (["tune", "--out", str(f)], "--out", f),
        (["fmu", "build", "-o", str(d)], "-o/--output", d),
        (["propensity", "--samples", "8", "--out", str(d)], "--out", d),
        (["propensity", "--samples", "8", "--out", str(f / "p.jsonl")], "--out", f),
        (["propensity", "--samples", "8", "--out", str(tmp / "p.jsonl"), "--plots", str(f)], "--plots", f),
        (["diagnose", str(csv), "--json", str(d)], "--json", d),
        (["diagnose", str(csv), "--plots", str(f)], "--plots", f),
        (["disc", "--json", str(d)], "--json", d),
        (["bench", "eigen", "--json", str(d)], "--json", d),
    ]


@pytest.mark.parametrize("case", range(16))
def test_output_paths_are_refused_before_computing(tmp_path, capsys, case):
    (tmp_path / "a_file").write_text("keep\n")
    (tmp_path / "a_folder").mkdir()
    (tmp_path / "m.csv").write_text("kind,frequency_hz\ndisc_mode,700\ndisc_mode,1200\ndisc_mode,2000\n")
    argv, arg, path = _output_cases(tmp_path)[case]
    before = _files(tmp_path)
    _refused(capsys, argv, arg, path)  # before any build: the fixture fails a build
    assert _files(tmp_path) == before and (tmp_path / "a_file").read_text() == "keep\n"


def test_an_unwritable_folder_is_refused(tmp_path, capsys):
    # /proc refuses new entries even to root (a chmod'ed folder does not stop root)
    _refused(capsys, ["analyze", "--out", "/proc/squeal-out"], "--out", "/proc", "cannot write in")
    if os.name == "posix" and os.geteuid() != 0:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        try:
            _refused(capsys, ["disc", "--json", str(ro / "d.json")], "--json", "cannot write in")
        finally:
            ro.chmod(0o700)


def test_a_full_disk_names_the_file_and_leaves_nothing(tmp_path, capsys, monkeypatch):
    import squeal.io

    def full(obj, fh, **kw):
        fh.write('{"half": ')
        fh.flush()
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(squeal.io.json, "dump", full)
    out = tmp_path / "d.json"
    _refused(capsys, ["disc", "--json", str(out)], f"cannot write {out}", os.strerror(errno.ENOSPC))
    assert _files(tmp_path) == []  # no output, no temporary


def test_check_output_accepts_what_can_be_written(tmp_path):
    assert check_output(tmp_path / "new" / "deeper" / "x.json", "--json") == tmp_path / "new" / "deeper" / "x.json"
    assert check_output(tmp_path / "plots", "--plots", folder=True)
    assert _files(tmp_path) == []  # nothing created by the check


# ---------------------------------------------------------------------- 2. output sets
def test_an_output_set_is_committed_only_when_every_write_succeeded(tmp_path):
    a, b = tmp_path / "r.json", tmp_path / "r.png"
    write_json(a, {"old": 1})
    b.write_bytes(b"old png")

    def broken(tmp):
        Path(tmp).write_bytes(b"half a p")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    with pytest.raises(OutputError, match=f"cannot write {b}"):
        with OutputSet():
            write_json(a, {"new": 2})
            assert json.loads(a.read_text()) == {"old": 1}  # not renamed before the set ends
            atomic_write(b, broken)
    assert json.loads(a.read_text()) == {"old": 1} and b.read_bytes() == b"old png"
    assert _files(tmp_path) == ["r.json", "r.png"]  # temporaries removed

    with pytest.raises(KeyboardInterrupt):  # an interrupt between two outputs
        with OutputSet():
            write_json(a, {"new": 2})
            raise KeyboardInterrupt
    assert json.loads(a.read_text()) == {"old": 1} and _files(tmp_path) == ["r.json", "r.png"]

    with OutputSet() as outs:
        write_json(a, {"new": 2})
        atomic_write(b, lambda tmp: Path(tmp).write_bytes(b"new png"))
    assert outs.paths == [a, b]
    assert json.loads(a.read_text()) == {"new": 2} and b.read_bytes() == b"new png"
    assert _files(tmp_path) == ["r.json", "r.png"]


# ---------------------------------------------------------------------- 3. file mode
@pytest.mark.skipif(os.name != "posix", reason="POSIX file modes")
@pytest.mark.parametrize("umask, mode", [(0o027, 0o640), (0o002, 0o664), (0o077, 0o600)])
def test_outputs_get_the_umask_mode(tmp_path, umask, mode):
    old = os.umask(umask)
    try:
        p = write_json(tmp_path / "x.json", {"a": 1})
        with OutputSet():
            q = write_json(tmp_path / "y.json", {"a": 1})
    finally:
        os.umask(old)
    assert (p.stat().st_mode & 0o777) == mode and (q.stat().st_mode & 0o777) == mode


# ---------------------------------------------------------------------- 4. silent clamping
@pytest.mark.parametrize("n", ["0", "-5"])
def test_tune_sample_count_is_checked(capsys, n):
    _refused(capsys, ["tune", "--samples", n], "--samples", "[1, ", n)


@pytest.mark.parametrize("folds", ["0", "1", "4", "1000"])
def test_diagnose_fold_count_is_checked(tmp_path, capsys, folds):
    csv = tmp_path / "m.csv"
    csv.write_text("kind,frequency_hz\ndisc_mode,700\ndisc_mode,1200\ndisc_mode,2000\n")
    _refused(capsys, ["diagnose", str(csv), "--folds", folds], "--folds", "[2, 3]", csv, folds)


def test_diagnose_library_refuses_fewer_than_two_folds():
    from squeal.studies.gap import diagnose

    with pytest.raises(ParameterError, match="folds must be an integer >= 2"):
        diagnose(None, object(), folds=1)


def test_a_disc_fit_needs_as_many_distinct_modes_as_parameters(tmp_path, capsys):
    csv = tmp_path / "one.csv"
    csv.write_text("kind,frequency_hz,nodal_circles,nodal_diameters\ndisc_mode,1500,0,2\ndisc_mode,1502,0,2\n"
                   "disc_mode,3100,0,3\n")
    _refused(capsys, ["disc", "--fit", str(csv)], csv, "3 disc_mode row(s) of 2 distinct mode(s)", "3 parameters")


# ---------------------------------------------------------------------- 5. checks before the build
def test_sweep_param_typo_is_refused_with_the_nearest_name(capsys):
    _refused(capsys, ["sweep", "--param", "brake_fluidd"], "--param 'brake_fluidd'", "did you mean 'brake_fluid'")
    _refused(capsys, ["sweep", "--param", "mu", "--values=-0.5:1:11"], "--values", "mu must be >= 0")


def test_sweep_param_names_of_an_imported_model_are_its_springs(tmp_path, capsys):
    from squeal.model.config import declared_springs
    from squeal.model.config import validate

    assert "guide_pin_z" in declared_springs(validate({}))
    cfg = validate({})
    cfg["stationary"] = {"model": "import", "table": {"springs": {"bolt": {}}}}
    assert declared_springs(cfg) == ("bolt",)


@pytest.mark.parametrize("argv, words", [
    (["verify", "--top", "0"], ("--top", ">= 1", "0")),
    (["verify", "--disc-cycles", "-1"], ("--disc-cycles", ">= 5", "-1")),
    (["verify", "--threshold", "nan"], ("--threshold", "finite")),
    (["fmu", "build", "-o", "x.fmu", "--model-name", "1brake"], ("--model-name", "'1brake'", "identifier")),
    (["fmu", "build", "-o", "x.fmu", "--model-name", "my-brake"], ("--model-name", "identifier")),
])
def test_arguments_are_checked_before_the_build(tmp_path, capsys, monkeypatch, argv, words):
    monkeypatch.chdir(tmp_path)
    _refused(capsys, argv, *words)
    assert _files(tmp_path) == []


# ---------------------------------------------------------------------- 6. propensity ranges and failures
@pytest.mark.parametrize("table, key, words", [
    ('[propensity.inputs.mu]\ndistribution = "uniform"\nlow = -0.1\nhigh = 0.5\n', "mu", (">= 0", "-0.1")),
    ('[propensity.inputs.mu]\ndistribution = "normal"\nmean = 0.3\nstd = 0.1\n', "mu", (">= 0", "-inf")),
    ('[propensity.inputs.brake_fluid]\ndistribution = "normal"\nmean = 1e8\nstd = 1e7\nlow = 0\n',
     "brake_fluid", ("> 0", "lognormal")),
    ('[propensity.inputs.stationary_damping_ratio]\ndistribution = "uniform"\nlow = -0.001\nhigh = 0.01\n',
     "stationary_damping_ratio", (">= 0", "-0.001")),
])
def test_a_distribution_leaving_the_allowed_range_is_refused(tmp_path, capsys, table, key, words):
    path = tmp_path / "p.toml"
    path.write_text(table)
    _refused(capsys, ["propensity", str(path), "--samples", "8", "--out", str(tmp_path / "o.jsonl")],
             path, f"[propensity.inputs.{key}]", *words)
    assert _files(tmp_path) == ["p.toml"]


def test_supports_inside_the_range_are_accepted():
    from squeal.studies.propensity import Distribution
    from squeal.studies.propensity.spec import check_support

    for d in (Distribution("mu", "uniform", 0.0, 0.8), Distribution("omega", "normal", 0.0, 10.0),
              Distribution("brake_fluid", "lognormal", 1e8, 0.3), Distribution("guide_pin_z", "normal", 1e7, 1e6, low=1e5)):
        check_support(d)


def test_a_brake_evaluator_refuses_a_support_outside_the_range():
    from squeal.core.minimal import two_dof
    from squeal.studies.propensity import Distribution, PropensitySpec, SerialExecutor, SystemEvaluator, run_propensity

    spec = PropensitySpec((Distribution("mu", "uniform", -0.2, 0.8),), bands_hz=((100.0, 300.0),))
    with pytest.raises(ParameterError, match="input 'mu': a friction coefficient must be >= 0"):
        run_propensity(SystemEvaluator(two_dof()), spec, 8, executor=SerialExecutor())


class _FailsAbove:
    """The 2-DOF evaluator, failing for mu > 0.4 (a stand-in for a solver that breaks down)."""

    def __init__(self):
        from squeal.core.minimal import two_dof
        from squeal.studies.propensity import SystemEvaluator

        self.inner = SystemEvaluator(two_dof())
        self.mu, self.omega = 0.3, 0.0

    def check(self, names):
        self.inner.check(names)

    def __call__(self, values):
        if values["mu"] > 0.4:
            raise np.linalg.LinAlgError("eigenvalues did not converge")
        return self.inner(values)


def test_failed_samples_withhold_the_probabilities(tmp_path, capsys, monkeypatch):
    import squeal.studies.propensity

    monkeypatch.setattr(squeal.model.build, "build_model", lambda *a, **k: None)
    monkeypatch.setattr(squeal.studies.propensity, "brake_evaluator", lambda model, cfg: _FailsAbove())
    cfg = tmp_path / "p.toml"
    cfg.write_text('[propensity]\nsampling = "random"\nbands_hz = [[100, 300]]\n'
                   '[propensity.inputs.mu]\ndistribution = "uniform"\nlow = 0.1\nhigh = 0.5\n')
    out = tmp_path / "p.jsonl"
    assert main(["propensity", str(cfg), "--samples", "40", "--workers", "1", "--out", str(out), "--quiet",
                 "--plots", str(tmp_path / "plots")]) == 2
    captured = capsys.readouterr()
    err = captured.err
    assert err.startswith("squeal: error: ") and err.count("\n") == 1
    assert "samples failed" in err and "LinAlgError" in err and str(out) in err and "--resume" in err
    assert "INCOMPLETE" in captured.out and "P(at least one unstable mode)" not in captured.out
    summary = json.loads(out.with_suffix(".json").read_text())
    assert summary["complete"] is False and summary["failed"] == len(summary["failures"]) > 0
    assert not (tmp_path / "plots").exists()  # no figures of probabilities


# ---------------------------------------------------------------------- 7. workers die with their parent
def _children(pid: int) -> set[int]:
    out = set()
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.add(int(d.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_pool_workers_die_with_a_killed_parent(tmp_path):
    (tmp_path / "slow_eval.py").write_text(textwrap.dedent("""
        import time
        from squeal.core.minimal import two_dof
        from squeal.studies.propensity import SystemEvaluator

        class Slow(SystemEvaluator):
            def __call__(self, values):
                time.sleep(0.05)
                return super().__call__(values)
    """))
    script = textwrap.dedent(f"""
        from slow_eval import Slow
        from squeal.core.minimal import two_dof
        from squeal.studies.propensity import Distribution, LocalExecutor, PropensitySpec, run_propensity
        spec = PropensitySpec((Distribution("mu", "uniform", 0.1, 0.5),), sampling="random", bands_hz=((100.0, 300.0),))
        run_propensity(Slow(two_dof()), spec, 4000, seed=1, executor=LocalExecutor(2), out={str(tmp_path / "o.jsonl")!r},
                       chunk_size=4, model_fingerprint="two_dof")
    """)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), str(ROOT)]))
    proc = subprocess.Popen([sys.executable, "-c", script], env=env)
    workers: set[int] = set()
    try:
        t0 = time.time()
        while time.time() - t0 < 25:  # until both workers are running samples
            if (tmp_path / "o.jsonl").exists() and (tmp_path / "o.jsonl").read_text().count("\n") > 8:
                workers = {p for p in _children(proc.pid) if "spawn_main" in Path(f"/proc/{p}/cmdline").read_text()}
                if len(workers) >= 2:
                    break
            time.sleep(0.05)
        assert len(workers) >= 2, "the pool did not start"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        t1 = time.time()
        while time.time() - t1 < 5 and any(_alive(p) for p in workers):
            time.sleep(0.05)
        assert not any(_alive(p) for p in workers), "pool workers outlived their SIGKILLed parent"
    finally:
        if proc.poll() is None:
            proc.kill()
        for p in workers:
            if _alive(p):
                os.kill(p, signal.SIGKILL)


# ---------------------------------------------------------------------- 8. bounded pairing
def _obs(f, k, rel, kind="disc_mode", sigma=None):
    n = f.size
    nan = np.full(n, np.nan)
    return Observations(f, rel, np.ones(n, bool), k, nan.copy(), np.full(n, kind), np.zeros(n, int),
                        nan.copy() if sigma is None else sigma, np.arange(2, n + 2), np.array([""] * n, dtype=object), ())


def _pred(f, k, kind="disc_mode", sigma=None):
    m = f.size
    nan = np.full(m, np.nan)
    return Predictions(f, np.full(m, kind, dtype=object), k, nan.copy(), np.zeros(m, int),
                       nan.copy() if sigma is None else sigma, np.full(m, -1), np.full(m, "out_of_plane", dtype=object),
                       nan.copy(), np.full(m, "disc", dtype=object))


def _problem(rng, n, m, kind):
    fp = np.sort(rng.uniform(500, 3000, m))
    fo = (fp[rng.integers(0, m, n)] * (1 + 0.01 * rng.standard_normal(n)) if rng.random() < 0.5
          else rng.uniform(450, 3300, n))
    k_o = np.where(rng.random(n) < 0.4, rng.integers(0, 2, n), np.nan)
    k_p = np.where(rng.random(m) < 0.7, rng.integers(0, 2, m), np.nan)
    so = np.where(rng.random(n) < 0.5, rng.normal(0, 20, n), np.nan) if kind == "squeal" else None
    sp = rng.normal(0, 20, m) if kind == "squeal" else None
    return _obs(fo, k_o, rng.uniform(2e-4, 0.02, n), kind, so), _pred(fp, k_p, kind, sp)


@pytest.mark.parametrize("kind", ["disc_mode", "squeal"])
def test_the_block_reduction_gives_the_dense_assignment(monkeypatch, kind):
    """The reduction of large groups (exact by an exchange argument) against the dense square problem."""
    rng = np.random.default_rng(14)
    for trial in range(40):
        obs, pred = _problem(rng, int(rng.integers(1, 150)), int(rng.integers(1, 40)), kind)
        cap = (0.15, 0.05, 0.4, 1.5)[trial % 4]
        monkeypatch.setattr(pairing, "_DENSE_LIMIT", 10**9)
        dense = pairing.pair(obs, pred, cap=cap)
        monkeypatch.setattr(pairing, "_DENSE_LIMIT", 0)
        monkeypatch.setattr(pairing, "_BLOCK_ENTRIES", 64)  # many small blocks
        reduced = pairing.pair(obs, pred, cap=cap)
        assert np.array_equal(dense.partner, reduced.partner), trial
        assert np.array_equal(dense.unpaired_predictions, reduced.unpaired_predictions), trial


def test_100000_rows_pair_in_bounded_memory_and_time():
    rng = np.random.default_rng(5)
    m, n = 80, 100_000
    fp = np.sort(rng.uniform(600, 20000, m))
    obs = _obs(fp[rng.integers(0, m, n)] * (1 + 0.003 * rng.standard_normal(n)), np.full(n, np.nan),
               np.full(n, 0.002))
    pred = _pred(fp, np.full(m, np.nan))
    tracemalloc.start()
    t0 = time.process_time()
    p = pairing.pair(obs, pred)
    seconds = time.process_time() - t0
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    # the dense square problem would need (n + m)^2 x 8 B = 80 GB; the blocks need at most 16
    # temporaries of _BLOCK_ENTRIES doubles and 16 per row (measured: peak 0.011 GB, 0.09 s CPU;
    # the time bound leaves a factor 100 for a loaded machine)
    assert peak < 16 * 8 * (pairing._BLOCK_ENTRIES + n), peak
    assert seconds < 10, seconds
    used = p.partner[p.paired]
    assert used.size == np.unique(used).size == m  # one-to-one: every mode has observations within 1 %
    # each mode took an observation of its own (the data are repeated tests of the m modes)
    assert np.all(np.abs(p.error[p.paired]) < 0.02)
    # the pairing of a sub-set of the rows is the dense one
    sub = rng.choice(n, 300, replace=False)
    small = dataclasses.replace(obs, **{f: getattr(obs, f)[sub] for f in (
        "frequency_hz", "rel_sigma", "uncertainty_given", "k", "l", "kind", "condition", "sigma_per_s", "line", "label")})
    assert np.array_equal(pairing.pair(small, pred).partner, _dense_partner(small, pred))


def _dense_partner(obs, pred, cap=pairing.DEFAULT_CAP):
    n = len(obs)
    w = 1.0 / np.maximum(obs.rel_sigma, pairing.UNCERTAINTY_FLOOR)
    cost = pairing._cost(obs, pred, np.arange(n), np.arange(len(pred)), "disc_mode", cap, w)
    partner = np.full(n, -1)
    for i, j in pairing._assign_dense(cost, cap * w):
        partner[i] = j
    return partner

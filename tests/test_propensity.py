"""Squeal propensity (squeal/studies/propensity): probabilities, Sobol' indices, resume, retries, executors, config."""

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from squeal.cli import main
from squeal.model.config import load_config
from squeal.errors import ConfigError, SquealError
from squeal.core.minimal import two_dof
from squeal.studies.propensity import (DaskExecutor, Distribution, LocalExecutor, PropensitySpec, SerialExecutor,
                               SystemEvaluator, read_stream, run_propensity)

# the 2-DOF mode-coupling model of docs/formulation.md, section 'The 2-DOF model' (squeal.core.minimal.two_dof defaults)
M, K11, K22, K12, K3 = 1.0, 1.0e6, 1.3e6, 2.0e5, 1.0e6
MU_C = ((K11 - K22) ** 2 + 4 * K12**2) / (4 * K12 * K3)  # closed-form flutter threshold, written out here
F_FLUTTER_HZ = math.sqrt((K11 + K22) / 2 / M) / (2 * math.pi)  # ~171 Hz: the coalescence frequency


def _spec(inputs, **kw):
    kw.setdefault("bands_hz", ((100.0, 300.0), (1000.0, 2000.0)))
    return PropensitySpec(tuple(inputs), **kw)


def _two_dof_evaluator():
    return SystemEvaluator(two_dof(M, K11, K22, K12, K3))


@pytest.mark.parametrize("sampling", ["random", "sobol"])
def test_two_dof_uniform_mu_probability_is_fraction_above_threshold(sampling):
    lo, hi = 0.7 * MU_C, 1.6 * MU_C
    spec = _spec([Distribution("mu", "uniform", lo, hi)], sampling=sampling, confidence=0.99)
    r = run_propensity(_two_dof_evaluator(), spec, 512, seed=3, executor=SerialExecutor())
    exact = (hi - MU_C) / (hi - lo)  # P(mu > mu_c) for mu uniform on [lo, hi]
    b = r.bands[0]
    assert F_FLUTTER_HZ > 100 and F_FLUTTER_HZ < 300  # the flutter mode lies in the first band
    assert b["samples"] == 512 and r.ok.all()
    # 99 % Clopper-Pearson interval of 512 samples: the exact answer must lie inside
    assert b["ci_low"] <= exact <= b["ci_high"], (b, exact)
    # each sample against its own closed-form verdict (unstable iff mu > mu_c; ties have measure 0)
    mu = r.design.values[:, 0]
    near = np.abs(mu - MU_C) < 1e-6 * MU_C  # within rounding of the threshold the verdict is not defined
    assert np.array_equal(r.hit[~near, 0], mu[~near] > MU_C)
    # no unstable mode can lie in 1-2 kHz: P = 0, with the one-sided binomial bound above it
    assert r.bands[1]["unstable"] == 0 and 0 < r.bands[1]["ci_high"] < 0.011


def test_truncated_normal_probability():
    # mu ~ N(mu_c, (0.2 mu_c)^2) truncated to [0.9, 2] mu_c: P = (Phi(5) - Phi(0)) / (Phi(5) - Phi(-0.5))
    d = Distribution("mu", "normal", MU_C, 0.2 * MU_C, 0.9 * MU_C, 2.0 * MU_C)
    r = run_propensity(_two_dof_evaluator(), _spec([d], sampling="random", confidence=0.99), 600, seed=11,
                       executor=SerialExecutor())
    exact = (stats.norm.cdf(5) - stats.norm.cdf(0)) / (stats.norm.cdf(5) - stats.norm.cdf(-0.5))
    assert np.all((r.design.values[:, 0] >= 0.9 * MU_C) & (r.design.values[:, 0] <= 2.0 * MU_C))
    assert r.bands[0]["ci_low"] <= exact <= r.bands[0]["ci_high"], (r.bands[0], exact)


def ishigami(values, a=7.0, b=0.1):
    """Ishigami function as the real part of one eigenvalue at 1e6 rad/s (noise index = Y / |lambda|)."""
    x1, x2, x3 = values["x1"], values["x2"], values["x3"]
    y = math.sin(x1) + a * math.sin(x2) ** 2 + b * x3**4 * math.sin(x1)
    return np.array([complex(y, 1.0e6)])


def test_sobol_indices_of_ishigami_and_of_an_indicator_model():
    inputs = [Distribution(n, "uniform", -math.pi, math.pi) for n in ("x1", "x2", "x3")]
    spec = _spec(inputs, sobol_indices=True, bands_hz=((1.0e5, 2.0e5),), report_band_hz=(0.0, 1.0e6))
    r = run_propensity(ishigami, spec, 1024 * 5, seed=0, executor=SerialExecutor())
    assert r.design.kind == "saltelli" and r.design.n_base == 1024 and r.design.n_rows == 5120
    s = r.sobol["max_noise_index"]["indices"]
    # analytic indices of Ishigami (a = 7, b = 0.1): V1 = 0.5 (1 + b pi^4 / 5)^2, V2 = a^2 / 8, V13 = ...
    a, b = 7.0, 0.1
    v1 = 0.5 * (1 + b * math.pi**4 / 5) ** 2
    v2 = a**2 / 8
    v13 = b**2 * math.pi**8 * (1 / 18 - 1 / 50)
    v = v1 + v2 + v13
    exact = {"x1": (v1 / v, (v1 + v13) / v), "x2": (v2 / v, v2 / v), "x3": (0.0, v13 / v)}
    for n, (s1, st) in exact.items():
        # Saltelli/Jansen estimators, 1024 scrambled Sobol' base rows: measured max error 0.008 (SALib's
        # bootstrap half-widths 0.03-0.08); 0.03 leaves room for another scramble, far below the gaps between inputs
        assert abs(s[n]["S1"] - s1) < 0.03, (n, s[n], s1)
        assert abs(s[n]["ST"] - st) < 0.03, (n, s[n], st)

    def indicator(values):  # mode at 1 kHz unstable iff x1 > 0.5, at 3 kHz iff x2 > 0.7; x3 plays no part
        w1, w2 = 2 * math.pi * 1e3, 2 * math.pi * 3e3
        return np.array([complex(1.0 if values["x1"] > 0.5 else -1.0, w1),
                         complex(1.0 if values["x2"] > 0.7 else -1.0, w2)])

    inputs = [Distribution(n, "uniform", 0.0, 1.0) for n in ("x1", "x2", "x3")]
    spec = _spec(inputs, sobol_indices=True, bands_hz=((900.0, 1100.0), (2900.0, 3100.0)), report_band_hz=(0, 1e4))
    r = run_propensity(indicator, spec, 512 * 5, seed=1, executor=SerialExecutor())
    # probabilities from the 2 x 512 base rows: 0.5 and 0.3 by construction; 95 % intervals
    assert r.bands[0]["samples"] == 1024
    assert r.bands[0]["ci_low"] <= 0.5 <= r.bands[0]["ci_high"]
    assert r.bands[1]["ci_low"] <= 0.3 <= r.bands[1]["ci_high"]
    s = r.sobol["900-1100 Hz"]["indices"]
    # the band-1 indicator is a function of x1 alone: S1 = ST = 1 for x1, 0 for the others (the
    # estimators then have no sampling error for the others; measured |error| <= 0.003 for x1/x2),
    # 0.05 tolerates the normalisation by the sample variance
    assert abs(s["x1"]["S1"] - 1) < 0.05 and abs(s["x1"]["ST"] - 1) < 0.05
    for n in ("x2", "x3"):
        assert abs(s[n]["S1"]) < 0.05 and abs(s[n]["ST"]) < 0.05
    s = r.sobol["2900-3100 Hz"]["indices"]
    assert abs(s["x2"]["ST"] - 1) < 0.05 and abs(s["x1"]["ST"]) < 0.05


class _Kill(BaseException):
    """Stands for the process being killed: not an Exception, so no retry catches it."""


class _Counting:
    def __init__(self, inner, kill_after=None):
        self.inner, self.kill_after, self.calls = inner, kill_after, 0

    def __call__(self, values):
        if self.kill_after is not None and self.calls >= self.kill_after:
            raise _Kill()
        self.calls += 1
        return self.inner(values)


def _same(a, b):
    assert np.array_equal(a.design.values, b.design.values)
    assert np.array_equal(a.hit, b.hit) and np.array_equal(a.ok, b.ok)
    assert np.array_equal(a.max_sigma, b.max_sigma, equal_nan=True)
    assert a.bands == b.bands and a.any_band == b.any_band and a.noise_index == b.noise_index


def test_resume_after_a_killed_run_gives_the_uninterrupted_result(tmp_path):
    spec = _spec([Distribution("mu", "uniform", 0.5 * MU_C, 1.5 * MU_C),
                  Distribution("omega", "normal", 10.0, 2.0)], sampling="halton")
    ref = run_propensity(_two_dof_evaluator(), spec, 40, seed=5, executor=SerialExecutor())
    out = tmp_path / "run.jsonl"
    first = _Counting(_two_dof_evaluator(), kill_after=17)
    with pytest.raises(_Kill):
        run_propensity(first, spec, 40, seed=5, executor=SerialExecutor(), out=out, chunk_size=3,
                       model_fingerprint="two_dof")
    header, done = read_stream(out)
    assert header["n_rows"] == 40 and len(done) == 15  # 5 chunks of 3 finished before the kill
    with open(out, "a") as fh:
        fh.write('{"index": 39, "status": "o')  # a line torn by the kill
    with pytest.raises(SquealError, match="exists"):  # no silent overwrite
        run_propensity(_two_dof_evaluator(), spec, 40, seed=5, out=out, executor=SerialExecutor())
    with pytest.raises(SquealError, match="another configuration"):  # another seed: refused
        run_propensity(_two_dof_evaluator(), spec, 40, seed=6, out=out, resume=True, executor=SerialExecutor(),
                       model_fingerprint="two_dof")
    second = _Counting(_two_dof_evaluator())
    res = run_propensity(second, spec, 40, seed=5, executor=SerialExecutor(), out=out, resume=True,
                         model_fingerprint="two_dof")
    assert second.calls == 25 and res.resumed == 15
    _same(res, ref)
    _, done = read_stream(out)
    assert sorted(done) == list(range(40))


def test_resume_after_sigkill_of_a_subprocess(tmp_path):
    out = tmp_path / "killed.jsonl"
    script = textwrap.dedent(f"""
        import time
        from squeal.core.minimal import two_dof
        from squeal.studies.propensity import Distribution, PropensitySpec, SerialExecutor, SystemEvaluator, run_propensity
        ev = SystemEvaluator(two_dof())
        def slow(values):
            time.sleep(0.01)
            return ev(values)
        spec = PropensitySpec((Distribution("mu", "uniform", 0.1, 0.5),), sampling="random", bands_hz=((100.0, 300.0),))
        run_propensity(slow, spec, 400, seed=2, executor=SerialExecutor(), out={str(out)!r}, chunk_size=1,
                       model_fingerprint="two_dof")
    """)
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    proc = subprocess.Popen([sys.executable, "-c", script], env=env)
    try:
        t0 = time.time()
        while time.time() - t0 < 30:
            if out.exists() and out.read_text().count("\n") > 20:
                break
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
    _, done = read_stream(out)
    assert 20 <= len(done) < 400
    spec = PropensitySpec((Distribution("mu", "uniform", 0.1, 0.5),), sampling="random", bands_hz=((100.0, 300.0),))
    res = run_propensity(SystemEvaluator(two_dof()), spec, 400, seed=2, executor=SerialExecutor(), out=out,
                         resume=True, model_fingerprint="two_dof")
    ref = run_propensity(SystemEvaluator(two_dof()), spec, 400, seed=2, executor=SerialExecutor())
    assert res.resumed == len(done)
    _same(res, ref)


class _Flaky:
    """Raises on the first call at mu < 0.2; always at 0.45 < mu < 0.46 (a broken sample)."""

    def __init__(self):
        self.seen, self.inner = set(), _two_dof_evaluator()

    def __call__(self, values):
        mu = values["mu"]
        if 0.45 < mu < 0.46:
            raise np.linalg.LinAlgError("eigenvalues did not converge")
        if mu < 0.2 and mu not in self.seen:
            self.seen.add(mu)
            raise RuntimeError("transient failure")
        return self.inner(values)


def test_failed_sample_is_retried_then_reported(tmp_path):
    spec = _spec([Distribution("mu", "uniform", 0.1, 0.5)], sampling="random", retries=2)
    out = tmp_path / "flaky.jsonl"
    r = run_propensity(_Flaky(), spec, 200, seed=4, executor=SerialExecutor(), out=out, model_fingerprint="two_dof")
    mu = r.design.values[:, 0]
    broken = (mu > 0.45) & (mu < 0.46)
    assert broken.sum() >= 1
    assert np.array_equal(~r.ok, broken)
    assert np.all(r.attempts[mu < 0.2] == 2) and np.all(r.attempts[~broken & (mu >= 0.2)] == 1)
    assert np.all(r.attempts[broken] == 3)  # 1 + 2 retries
    assert [f["index"] for f in r.failures] == list(np.flatnonzero(broken))
    assert all("LinAlgError" in f["error"] for f in r.failures)
    assert r.bands[0]["samples"] == 200 - broken.sum()  # failed samples are not counted as stable
    assert "failed sample" in r.summary()
    _, rec = read_stream(out)
    assert all(rec[i]["status"] == "failed" for i in np.flatnonzero(broken))
    # on resume the failed samples are tried again (here they now succeed) and nothing else
    again = _Counting(_two_dof_evaluator())
    r2 = run_propensity(again, spec, 200, seed=4, executor=SerialExecutor(), out=out, resume=True,
                        model_fingerprint="two_dof")
    assert again.calls == broken.sum() and r2.ok.all()


def test_local_pool_and_dask_give_the_serial_numbers():
    distributed = pytest.importorskip("distributed")
    spec = _spec([Distribution("mu", "uniform", 0.5 * MU_C, 1.5 * MU_C),
                  Distribution("omega", "uniform", 0.0, 50.0)], sampling="sobol", sobol_indices=True)
    ref = run_propensity(_two_dof_evaluator(), spec, 64 * 4, seed=8, executor=SerialExecutor())
    pool = run_propensity(_two_dof_evaluator(), spec, 64 * 4, seed=8, executor=LocalExecutor(2), chunk_size=16)
    _same(pool, ref)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        ex = DaskExecutor(client=client)
        assert ex.workers == 2
        dk = run_propensity(_two_dof_evaluator(), spec, 64 * 4, seed=8, executor=ex, chunk_size=16)
    _same(dk, ref)
    assert dk.sobol == ref.sobol


def test_dask_missing_is_one_line_with_the_install_hint(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(SquealError, match=r"pip install 'squeal\[dask\]'"):
        DaskExecutor("tcp://127.0.0.1:1")


@pytest.mark.parametrize("table, key", [
    ('[propensity.inputs.mu]\ndistribution = "unifrom"\nlow = 0.5\nhigh = 0.9\n', "did you mean 'uniform'"),
    ('[propensity.inputs.mu]\ndistribution = "uniform"\nlow = 0.9\nhigh = 0.5\n', r"\[propensity.inputs.mu\] uniform needs finite low < high"),
    ('[propensity.inputs.pad_modulus]\ndistribution = "normal"\nmean = 8e9\nstd = 1e9\nlow = 2e10\n', r"\[propensity.inputs.pad_modulus\] bounds"),
    ('[propensity.inputs.pad_modulus]\ndistribution = "lognormal"\nmedian = -1.0\nlog_std = 0.1\n', r"pad_modulus\] lognormal median must be > 0"),
    ('[propensity.inputs.mu]\ndistribution = "normal"\nmean = 0.7\nsigma = 0.1\n', "unknown key 'sigma'"),
    ('[propensity.inputs.mu]\ndistribution = "normal"\nmean = 0.7\n', r"\[propensity.inputs.mu\] normal needs 'std'"),
    ('[propensity.inputs.guide_pin]\ndistribution = "uniform"\nlow = 1e6\nhigh = 1e7\n', "did you mean 'guide_pin_z'"),
    ('[propensity]\nsampling = "lhs"\n', r"\[propensity\] sampling = 'lhs' is not one of"),
    ('[propensity]\nbands_hz = [[2000, 1000]]\n', r"\[propensity.bands_hz\[0\]\]"),
])
def test_config_errors_name_the_key(tmp_path, capsys, table, key, monkeypatch):
    path = tmp_path / "bad.toml"
    path.write_text(table)
    import squeal.model.build as model_build

    def no_build(*a, **k):  # refused before any model is built
        raise AssertionError("the configuration error should have come before the model build")

    monkeypatch.setattr(model_build, "build_model", no_build)
    assert main(["propensity", str(path), "--samples", "8", "--out", str(tmp_path / "o.jsonl")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("squeal: error: ") and "bad.toml" in err
    assert __import__("re").search(key, err), err
    with pytest.raises(ConfigError):
        from squeal.studies.propensity import spec_from_config

        spec_from_config(load_config(path))


def test_damping_ratio_input_equals_a_brake_assembled_at_that_ratio():
    import dataclasses

    from squeal.core.coupling import couple
    from squeal.core.eigen import spectrum
    from squeal.stationary import Damping
    from squeal.stationary.damping import damping_matrix
    from toy import toy_disc, toy_stationary

    st, disc = toy_stationary(), toy_disc()
    brake = couple(st, disc)  # kind 'none': the modal ratio is a parameter at 0
    ev = SystemEvaluator(brake.system, 0.6, 5.0)
    # (at the built spring values: the modal damping matrix is that of the built model's modes)
    lam = np.sort_complex(ev({"stationary_damping_ratio": 0.02}))
    # the second method: the stationary model given modal damping 0.02 and assembled again
    st2 = dataclasses.replace(st, damping=Damping("modal", 0.02))
    b2 = couple(st2, disc, damping=damping_matrix(st2))
    ref = np.sort_complex(spectrum(b2.system.at(b2.system.point(0.6, 5.0)), vectors=False).eigenvalues)
    undamped = np.sort_complex(ev({}))
    assert lam.shape == ref.shape
    # the same matrices summed in another order: rounding only (measured 2e-15 of the largest |lambda|)
    assert np.max(np.abs(lam - ref)) < 1e-11 * np.max(np.abs(ref))
    assert np.max(np.abs(undamped.real - ref.real)) > 1.0  # the damping input acts (sigma moves by > 1 1/s)
    with pytest.raises(SquealError, match="did you mean 'fluid'"):
        ev.check(["flud"])


def test_cli_end_to_end_on_an_imported_model_and_resume(tmp_path, capsys):
    from squeal.stationary.exporting import export_stationary
    from test_analyze import config_text
    from toy import toy_stationary

    export_stationary(toy_stationary(), tmp_path / "model")
    extra = ("\n[propensity]\nsampling = 'random'\nbands_hz = [[100.0, 2000.0], [2000.0, 20000.0]]\n"
             "[propensity.inputs.mu]\ndistribution = 'uniform'\nlow = 0.0\nhigh = 1.0\n"
             "[propensity.inputs.fluid]\ndistribution = 'lognormal'\nmedian = 1e7\nlog_std = 0.3\nlow = 5e6\n"
             "[propensity.inputs.stationary_damping_ratio]\ndistribution = 'uniform'\nlow = 0.0\nhigh = 0.01\n")
    cfg = tmp_path / "toy.toml"
    cfg.write_text(config_text(tmp_path / "model", extra=extra))
    out = tmp_path / "out" / "p.jsonl"
    args = ["propensity", str(cfg), "--samples", "48", "--workers", "1", "--out", str(out), "--quiet"]
    assert main(args + ["--plots", str(tmp_path / "png")]) == 0
    text = capsys.readouterr().out
    assert "P(at least one unstable mode)" in text and "48 evaluated, 0 failed" in text
    header, rec = read_stream(out)
    assert header["n_rows"] == 48 and sorted(rec) == list(range(48))
    assert all(r["inputs"]["fluid"] >= 5e6 for r in rec.values())
    summary = json.loads(out.with_suffix(".json").read_text())
    assert [b["samples"] for b in summary["bands"]] == [48, 48]
    for name in ("propensity_bands.png", "propensity_modes.png"):
        assert (tmp_path / "png" / name).read_bytes()[:4] == b"\x89PNG"
    assert main(args) == 2 and "--resume" in capsys.readouterr().err  # no silent overwrite
    assert main(args + ["--resume"]) == 0
    assert "48 from the resumed file" in capsys.readouterr().out
    assert json.loads(out.with_suffix(".json").read_text())["bands"] == summary["bands"]
    assert main(args + ["--resume", "--seed", "9"]) == 2  # other seed: refused, one line
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "refusing to resume" in err
    cfg.write_text(config_text(tmp_path / "model", extra=extra.replace("inputs.fluid]", "inputs.fluidd]")))
    assert main(args[:-2] + [str(tmp_path / "other.jsonl"), "--quiet"]) == 2  # the imported model's spring names
    assert "unknown input 'fluidd' (did you mean 'fluid'?)" in capsys.readouterr().err

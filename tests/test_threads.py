"""Issue 14: results independent of the BLAS thread count; the thread setting (--threads, SQUEAL_THREADS).

The cause found: the residual-inertia vectors of the Craig-Bampton reduction were sampled by a
seeded Gaussian block in the boundary coordinates, and the generalised spring coordinates have
a basis decided by rounding (eigenvectors of a spring block with a repeated eigenvalue, the
lateral piston seal: gap 2e-15; pivot DOFs among tied candidates). With 1 and 2 OpenBLAS threads
the default reference brake got other residual vectors (their Ritz frequencies 1.9 % apart) and
coupled eigenvalues 6.0e-4 relative apart (sigma by 0.67 % of the largest |sigma|, 9.0 kHz mode).
The sample is now drawn on the full model's DOFs (:func:`squeal.stationary.static_modes.boundary_sample`).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
import scipy.sparse as sps

from squeal import threads
from squeal.cli import main
from squeal.core.eigen import companion_attainable_accuracy
from squeal.errors import ParameterError

#: The issue's target: the same eigenvalues to 1e-9 relative with 1 or 2 BLAS threads. It is
#: meaningful only where the attainable accuracy eps * kappa (kappa from the left and right
#: vectors of the companion matrix) is well below it; the test checks that too.
THREAD_RTOL = 1e-9

_SCRIPT = textwrap.dedent("""
    import json, sys
    from squeal import threads
    setting = threads.configure()                     # SQUEAL_THREADS from the environment
    from threadpoolctl import threadpool_info
    from squeal.model.build import build_model, solve_point
    from squeal.model.config import load_config
    from squeal.core.eigen import spectrum
    cfg = load_config(None)
    cfg["stationary"]["mesh"] = "coarse"
    a = cfg["analysis"]
    band = tuple(a["band_hz"])
    model = build_model(cfg, projected=True)          # what `squeal fmu build` freezes
    out = {"threads": sorted({d["num_threads"] for d in threadpool_info()}), "setting": setting.describe(),
           "discrete": {k: model.info[k] for k in ("contact_nodes_active", "fixed_interface_modes", "residual_vectors",
                                                   "reduced_dofs", "projected_dofs")},
           "analyze": [], "fmu": None}
    for omega in a["disc_speeds"]:                    # `squeal analyze` with the full solver
        for mu in a["friction_coefficient"]:
            s = solve_point(model, model.point(mu, omega), band, use_projection=False).spectrum
            out["analyze"].append([[z.real, z.imag] for z in s.eigenvalues])
    ps = model.projected.system                       # the frozen FMU model at the FMU's start point
    p = ps.point(a["friction_coefficient"][0], a["disc_speeds"][0])
    s = spectrum(ps.at(p), vectors=False).band(*band)
    out["fmu"] = [[z.real, z.imag] for z in s.eigenvalues]
    json.dump(out, sys.stdout)
""")


def _run(n: int) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in threads.BLAS_ENV}
    env[threads.ENV] = str(n)
    r = subprocess.run([sys.executable, "-c", _SCRIPT], env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout)


def _rel_diff(a, b) -> np.ndarray:
    """|a_i - b_j| / |a_i| over the pairs of an assignment on |a_i - b_j| (robust to near-ties in the order)."""
    a = np.array([complex(*z) for z in a])
    b = np.array([complex(*z) for z in b])
    assert a.size == b.size and a.size > 0
    i, j = scipy.optimize.linear_sum_assignment(np.abs(a[:, None] - b[None, :]))
    return np.abs(a[i] - b[j]) / np.abs(a[i])


def _attainable(system) -> np.ndarray:
    """eps * kappa / |lambda| of every eigenvalue with frequency in 0.5-10 kHz, companion form as the solver uses."""
    lam, acc = companion_attainable_accuracy(system)
    f = lam.imag / (2 * np.pi)
    return acc[(f >= 500) & (f <= 10000)]


def test_eigenvalues_do_not_depend_on_the_blas_thread_count():
    """`squeal analyze` (full solve) and the frozen FMU model, coarse brake, 1 and 2 threads in two processes.

    Measured after the fix (max relative difference, in band): coarse 5.6e-12 (analyze) and 6.5e-13
    (FMU); default mesh 8.1e-11 both (before: 6.0e-4). The coarse brake showed no difference even
    before the fix (its rounding happened to pick the same spring eigenvectors with both counts);
    the invariance test below is the one that fails without it.
    """
    one, two = _run(1), _run(2)
    assert one["threads"] == [1] and two["threads"] == [2], (one["threads"], two["threads"])
    assert one["discrete"] == two["discrete"]  # contact set, mode counts, basis rank: the same decisions
    worst = 0.0
    for a, b in zip(one["analyze"], two["analyze"], strict=True):
        worst = max(worst, float(_rel_diff(a, b).max()))
    fmu = float(_rel_diff(one["fmu"], two["fmu"]).max())
    assert worst <= THREAD_RTOL and fmu <= THREAD_RTOL, f"analyze {worst:.3g}, FMU {fmu:.3g} (target {THREAD_RTOL:g})"


@pytest.fixture(scope="module")
def coarse_contact_model():
    import dataclasses

    from squeal.model.build import _stationary_from_config, build_model
    from squeal.model.config import load_config
    from squeal.stationary.contact import static_contact

    cfg = load_config(None)
    cfg["stationary"]["mesh"] = "coarse"
    full, wrapper = _stationary_from_config(cfg)
    c = static_contact(wrapper, cfg["contact"]["line_pressure_pa"], mu=cfg["analysis"]["friction_coefficient"][0],
                       omega=cfg["analysis"]["disc_speeds"][0])
    return dataclasses.replace(full, contacts=full.contacts.subset(c.in_contact)), cfg, build_model


def _reduced_eigenvalues(res) -> np.ndarray:
    m = res.model
    K = m.stiffness_matrix(None)
    K = K.toarray() if sps.issparse(K) else np.asarray(K)
    M = m.mass.toarray() if sps.issparse(m.mass) else np.asarray(m.mass)
    return scipy.linalg.eigh(K, M, eigvals_only=True)


def test_reduction_does_not_depend_on_the_basis_of_the_generalised_coordinates(coarse_contact_model, monkeypatch):
    """The freedom rounding decides: rotate the spring factors' eigenvectors within every repeated eigenvalue.

    G Q diag(w) Q^T G^T is the same spring for an orthogonal Q within a group of equal w, and it
    changes the generalised coordinates and the pivot DOFs exactly as another BLAS kernel or thread
    count may. Reduced frequencies below the 10 kHz band top, measured: 5.4e-11 relative apart
    (1.0e-3 with the residual vectors drawn in the boundary coordinates, as before the fix).
    """
    from squeal.stationary import reduction as R
    from squeal.stationary import spring_coordinates

    full, cfg, _ = coarse_contact_model
    base = R.craig_bampton(full, band_top_hz=cfg["analysis"]["band_hz"][1])
    orig = spring_coordinates.low_rank_factor
    rng = np.random.default_rng(7)
    rotated = []

    def rotate(matrix, *args, **kwargs):
        f = orig(matrix, *args, **kwargs)
        if f is None or f[1].size < 2:
            return f
        G, w = sps.csc_matrix(f[0]).toarray(), f[1]
        done = np.zeros(w.size, dtype=bool)
        for j in range(w.size):
            group = np.flatnonzero((np.abs(w - w[j]) <= 1e-12 * w.max()) & ~done)
            done[group] = True
            if group.size > 1:
                Q, _ = np.linalg.qr(rng.standard_normal((group.size, group.size)))
                G[:, group] = G[:, group] @ Q
                rotated.append(group.size)
        return sps.csc_matrix(G), w

    monkeypatch.setattr(spring_coordinates, "low_rank_factor", rotate)
    other = R.craig_bampton(full, band_top_hz=cfg["analysis"]["band_hz"][1])
    assert rotated, "no repeated spring eigenvalue: the test has nothing to rotate"
    # the coordinates did change (other g coordinates, other pivots), the reduced space must not
    Ka, Kb = np.asarray(base.model.K0.toarray()), np.asarray(other.model.K0.toarray())
    assert Ka.shape == Kb.shape and np.abs(Ka - Kb).max() > 1e-3 * np.abs(Ka).max()
    ea, eb = _reduced_eigenvalues(base), _reduced_eigenvalues(other)
    f = np.sqrt(np.clip(ea, 0, None)) / (2 * np.pi)
    inband = f <= cfg["analysis"]["band_hz"][1]
    rel = np.abs(ea - eb)[inband] / ea[inband]
    assert rel.max() <= THREAD_RTOL, f"reduced eigenvalues below 10 kHz differ by {rel.max():.3g}"


def test_the_target_is_above_the_attainable_accuracy(coarse_contact_model):
    """1e-9 is meaningful: eps * kappa of every in-band eigenvalue is below it (coarse, FMU start point).

    kappa = ||S_b|| ||w|| ||v|| / |w^H v| of the balanced companion matrix S_b, the first-order
    bound of the eigen solve's own rounding. Measured: up to 1.0e-10 (full), median ~1e-12; the
    thread-count differences (5.6e-12) lie below it. A model whose modes are more ill-conditioned
    than the target allows would need this bound as its tolerance instead.
    """
    _, cfg, build_model = coarse_contact_model
    model = build_model(cfg, projected=True)
    a = cfg["analysis"]
    for system in (model.brake.system, model.projected.system):
        att = _attainable(system.at(system.point(a["friction_coefficient"][0], a["disc_speeds"][0])))
        assert att.size and att.max() < THREAD_RTOL, f"eps*kappa up to {att.max():.3g}"


# ----------------------------------------------------------------------------------- the setting
def test_resolve_precedence_and_default():
    assert threads.resolve(3, {threads.ENV: "2"}) == threads.ThreadSetting(3, "--threads")
    assert threads.resolve(None, {threads.ENV: "2", "OPENBLAS_NUM_THREADS": "4"}) == threads.ThreadSetting(2, threads.ENV)
    assert threads.resolve(None, {"OPENBLAS_NUM_THREADS": "4"}) == threads.ThreadSetting(None, "OPENBLAS_NUM_THREADS")
    assert threads.resolve(None, {}) == threads.ThreadSetting(threads.DEFAULT_THREADS, "default")
    for bad in ("0", "-1", "abc", "1.5", "", True):
        with pytest.raises(ParameterError, match="--threads must be an integer >= 1"):
            threads.resolve(bad, {})
    with pytest.raises(ParameterError, match="SQUEAL_THREADS must be an integer >= 1 .* found 'x'"):
        threads.resolve(None, {threads.ENV: "x"})


@pytest.mark.parametrize("argv", [["--threads", "0", "disc"], ["disc", "--threads", "-1"], ["--threads", "abc", "disc"],
                                  ["fmu", "build", "--threads", "0", "-o", "x.fmu"]])
def test_cli_refuses_a_bad_thread_count(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("squeal: error: --threads must be an integer >= 1"), err
    assert not list(tmp_path.iterdir())


def test_cli_refuses_a_bad_squeal_threads_variable():
    env = {k: v for k, v in os.environ.items() if k not in threads.BLAS_ENV}
    env[threads.ENV] = "x"
    r = subprocess.run([sys.executable, "-m", "squeal.cli", "disc"], env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.strip().splitlines() == ["squeal: error: SQUEAL_THREADS must be an integer >= 1 (BLAS threads) but found 'x'"]


@pytest.mark.parametrize("argv, env, want", [(["--threads", "2", "disc"], {}, 2), (["disc", "--threads", "2"], {}, 2),
                                             (["disc"], {"SQUEAL_THREADS": "2"}, 2), (["disc"], {}, 1)])
def test_cli_applies_the_thread_count(argv, env, want, tmp_path):
    """In a fresh process: every BLAS pool (numpy's and scipy's OpenBLAS) runs *want* threads; default 1."""
    code = ("import sys; from squeal.cli import main; from threadpoolctl import threadpool_info; "
            f"rc = main({argv!r}); print('THREADS', sorted({{d['num_threads'] for d in threadpool_info()}})); sys.exit(rc)")
    e = {k: v for k, v in os.environ.items() if k not in threads.BLAS_ENV and k != threads.ENV}
    e.update(env)
    r = subprocess.run([sys.executable, "-c", code], env=e, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == f"THREADS [{want}]"


def test_worker_env_gives_one_thread_and_restores(monkeypatch):
    from squeal.studies.sweep import one_blas_thread_env

    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "7")
    monkeypatch.delenv("MKL_NUM_THREADS", raising=False)
    with one_blas_thread_env():
        assert all(os.environ[k] == "1" for k in threads.BLAS_ENV)
    assert os.environ["OPENBLAS_NUM_THREADS"] == "7" and "MKL_NUM_THREADS" not in os.environ


def test_bench_machine_reports_the_threads():
    from squeal.bench import machine

    import scipy.io  # noqa: F401 - registers a non-BLAS pool (scipy_mmio), which is not reported

    m = machine()
    assert m["blas_libraries"] and all(d["threads"] >= 1 for d in m["blas_libraries"])
    assert all(d["library"] != "scipy_mmio" for d in m["blas_libraries"])
    json.dumps(m["blas_libraries"])  # plain JSON for the bench output
    assert m["threads"]["in_use"] and "setting" in m["threads"]

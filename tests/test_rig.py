"""The virtual rig (squeal.bench.rig): its truth physics, its noise, its CSVs, and the gap bench's accounting.

The rig's Kirchhoff plate is checked against the library's exact Bessel plate (the
independence check in the other direction: the diagnosis uses the Bessel plate, the rig its own
Ritz), the asymmetric disc against the one-mode Rayleigh quotient of a point mass, and the
hub/thick-disc truths against the bounds Rayleigh's principle gives (a softer support or added
shear flexibility can only lower every frequency).
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from squeal import AnnularPlate, InnerEdge
from squeal.bench import Report
from squeal.measurements import read_measurements
from squeal.bench.rig import EFFECTS, AsymmetricDisc, Noise, PointMass, RitzPlate, Row, generate_case, observe, write_case
from squeal.bench.rig.cases import PAPER_DISC

ROOT = Path(__file__).resolve().parents[1]


def library_hz(edge, kmax=1, lmax=9):
    m = AnnularPlate(0.045, 0.133, 0.012, 1.2e11, 0.211, 7200.0, edge=InnerEdge(*edge)).modes(
        nodal_circles=range(kmax + 1), max_nodal_diameters=lmax)
    return {(int(k), int(l)): float(f) for k, l, f in zip(m.k, m.l, m.frequency_hz) if l >= 0}


@pytest.mark.parametrize("edge", [(math.inf, math.inf), (1e10, 1e7)], ids=["clamped", "elastic"])
def test_ritz_matches_library_plate(edge):
    rig = RitzPlate(**PAPER_DISC, k_w=edge[0], k_phi=edge[1]).modes(1, 9)
    lib = library_hz(edge)
    rel = [abs(f / lib[(int(k), int(n))] - 1) for k, n, f in zip(rig.k, rig.n, rig.frequency_hz)]
    assert len(rel) == 20
    # Both are exact to ~1e-12 (Bessel roots; Ritz of degree 40 converged, see test_disc.py);
    # measured worst ~1e-14. 1e-8 still catches any dropped term of the energy or edge spring.
    assert max(rel) < 1e-8, max(rel)


def test_asymmetric_disc_reduces_to_symmetric_and_splits():
    plate = RitzPlate(**PAPER_DISC)
    sym = plate.modes(0, 9)
    k0, n0, f0 = AsymmetricDisc(plate, (PointMass(0.0, 0.13, 0.4),)).modes(0, 9)
    # zero mass: the same frequencies, each n > 0 twice (a doublet); eigh of a diagonal pencil
    # reproduces them to round-off (1e-12 relative leaves margin for the square root).
    for n in range(10):
        want = sym.frequency_hz[sym.n == n][0]
        got = f0[n0 == n]
        assert got.size == (1 if n == 0 else 2)
        assert np.allclose(got, want, rtol=1e-12, atol=0)
    # a small mass m at (r_p, theta_p): the mode cos n(theta - theta_p) takes the mass, its twin
    # not: f_low / f_high = 1 / sqrt(1 + m W(r_p)^2) to first order in m (one-mode Rayleigh quotient).
    m, rp = 2e-4, 0.13
    k1, n1, f1 = AsymmetricDisc(plate, (PointMass(m, rp, 0.4),)).modes(0, 9)
    W = sym.radial([rp])[:, 0]
    for n in range(1, 10):
        lo, hi = np.sort(f1[n1 == n])
        predicted = 1 - 1 / math.sqrt(1 + m * W[sym.n == n][0] ** 2)
        split = 1 - lo / hi
        assert split > 1e-5  # every doublet splits (a 0.2 g mass: 0.01-0.03 %)
        # second-order coupling to the other modes is O(m^2 W^4 / gap): for (0,1), 1 % from (0,0),
        # about 0.5 % of the split at this mass (6 % at 2 g); 2 % leaves margin
        assert split == pytest.approx(predicted, rel=0.02), (n, split, predicted)
        assert hi == pytest.approx(sym.frequency_hz[sym.n == n][0], rel=1e-6)  # the twin is untouched


def test_asymmetric_disc_keeps_every_family_count_where_masses_mix_modes():
    """Two balancing masses (a drawn bench case) mix (0,0) and (0,1), 1 % apart: each family keeps its count.

    Labelled by the largest coefficient alone, two modes were (0,0) and one (0,1); the one-to-one
    labelling by family share keeps one (0,0), two (0,1), and the frequencies themselves (the
    eigenvalues) whatever the labels.
    """
    plate = RitzPlate(**PAPER_DISC)
    masses = (PointMass(0.00559, 0.1293, 3.126), PointMass(0.02501, 0.1282, 4.026))
    k, n, f = AsymmetricDisc(plate, masses).modes(0, 9)
    for l in range(10):
        assert np.sum(n == l) == (1 if l == 0 else 2), (l, f[n == l])
    # the (0,0) mode is the lowest of the three modes near 950 Hz, the (0,1) pair the two above it
    low = np.sort(f[n <= 1])
    assert f[n == 0][0] == low[0] and np.allclose(np.sort(f[n == 1]), low[1:])


def test_noise_statistics_and_reproducibility():
    rows = [Row("disc_mode", 1000.0 + i, 0, 1) for i in range(4000)]
    noise = Noise(scatter=(0.004, 0.004), missing=(0, 0), unlabelled=0.25)
    out, info = observe(rows, np.random.default_rng(3), noise)
    rel = np.array([r.frequency_hz / t.frequency_hz - 1 for r, t in zip(out, rows)])
    # 4000 samples: the sample sd is within 3 x 1.1 % of the stated 0.4 %; mean within 3 sd/sqrt(n)
    assert np.std(rel) == pytest.approx(0.004, rel=0.04)
    assert abs(np.mean(rel)) < 3 * 0.004 / math.sqrt(4000)
    assert all(r.uncertainty_hz == pytest.approx(0.004 * t.frequency_hz) for r, t in zip(out, rows))
    unlabelled = np.mean([r.nodal_diameters is None for r in out])
    assert unlabelled == pytest.approx(0.25, abs=0.03)  # binomial sd 0.7 %: 4 sd
    a = generate_case("disc_asymmetry", np.random.default_rng(11))
    b = generate_case("disc_asymmetry", np.random.default_rng(11))
    c = generate_case("disc_asymmetry", np.random.default_rng(12))
    assert a.measurements_csv == b.measurements_csv and a.truth == b.truth
    assert a.measurements_csv != c.measurements_csv


def test_written_case_reads_back(tmp_path):
    case = generate_case("hub_flexibility", np.random.default_rng(5))
    paths = write_case(case, tmp_path, "hub")
    ms = read_measurements(paths["measurements"])
    assert len(ms) == case.seed_info["rows"] and set(ms.kind) == {"disc_mode"}
    assert np.all(ms.uncertainty_hz > 0) and np.all(np.isfinite(ms.frequency_hz))
    assert "hub" not in case.measurements_csv.lower() and "flex" not in case.measurements_csv.lower()  # blind
    assert paths["model"].read_text() == case.model_config
    # exact measurement of the no-effect disc: the clamped thin plate, within CSV rounding (6 digits)
    exact = generate_case("none", np.random.default_rng(0), noise=Noise.exact(), kind="disc")
    ms = read_measurements(write_case(exact, tmp_path, "none")["measurements"])
    lib = library_hz((math.inf, math.inf), 0, 9)
    for f, n in zip(ms.frequency_hz, ms.nodal_diameters):
        assert f == pytest.approx(lib[(0, int(n))], rel=1e-5)


def test_hub_and_thick_disc_truths_lie_below_the_thin_clamped_plate():
    thin = library_hz((math.inf, math.inf), 0, 9)
    hub = generate_case("hub_flexibility", np.random.default_rng(2), noise=Noise.exact())
    ms = _parse(hub.measurements_csv)
    # Rayleigh: a softer support lowers every frequency; the low modes by the drawn 1-15 %
    assert all(f < thin[(0, n)] * (1 + 1e-9) for f, n in ms)
    assert 0.01 <= hub.truth["parameters"]["shift_0_1"] <= 0.15
    thick = generate_case("transverse_shear", np.random.default_rng(2), noise=Noise.exact())
    h = thick.truth["parameters"]["thickness"]
    assert f"thickness = {h!r}" in thick.model_config  # the base model knows the nominal thickness
    thin_h = RitzPlate(**{**PAPER_DISC, "thickness": h}).modes(0, 9)
    for f, n in _parse(thick.measurements_csv):
        # shear flexibility and rotary inertia only lower frequencies, more for more diameters
        assert f < thin_h.frequency_hz[thin_h.n == n][0]


def _parse(text):
    lines = [s for s in text.splitlines() if s and not s.startswith("#")]
    head = lines[0].split(",")
    out = []
    for s in lines[1:]:
        row = dict(zip(head, s.split(",")))
        if row["nodal_diameters"]:
            out.append((float(row["frequency_hz"]), int(row["nodal_diameters"])))
    return out


def test_every_effect_generates(tmp_path):
    seen = set()
    for i, effect in enumerate(EFFECTS):
        # 'none' as a disc test here: its assembly variant is the base brake, built by the bench
        case = generate_case(effect, np.random.default_rng(100 + i), kind="disc" if effect == "none" else None,
                             squeal_modes=1)
        assert case.truth["effect"] == effect
        ms = read_measurements(write_case(case, tmp_path, effect)["measurements"])
        # one mode per squeal test here: 2 friction tests, 4 speeds of the spinning disc
        assert len(ms) >= {"friction_velocity_slope": 2, "gyroscopic": 4}.get(effect, 5)
        seen.update(ms.kind.tolist())
        if effect == "friction_velocity_slope":
            assert set(ms.kind) == {"squeal"} and np.all(ms.sigma_per_s > -1.0)  # growing (noise 5 % + 0.2/s)
        if effect == "gyroscopic":
            assert set(ms.kind) == {"squeal"} and np.unique(ms.omega_rad_s).size == 4
        if effect in ("pad_stiffness", "damping"):
            assert set(ms.kind) == {"assembly_mode"} and np.all(np.isfinite(ms.sigma_per_s))
            assert 'mesh = "coarse"' in case.model_config
    assert {"disc_mode", "assembly_mode"} <= seen
    with pytest.raises(ValueError, match="hub_flexibility"):
        generate_case("hub_flexiblity", np.random.default_rng(0))


def test_friction_truth_time_domain_against_eigenvalues():
    # The time-domain growth rates (exact expm stepping + matrix pencil) against the eigenvalues
    # of the same modified Eq. 24, and without slope against the base model's. (Shares the coarse
    # brake build with test_every_effect_generates through the rig's cache.)
    from squeal.bench.rig.friction import squeal_rows

    for slope in (0.0, 0.35):
        rows, info = squeal_rows(slope, max_modes=3)
        if slope == 0.0:
            info0 = info
            for m in info["modes"]:  # no slope: the base model's unstable modes
                assert any(abs(m["hz"] / f - 1) < 1e-6 for f in info["base_unstable_hz"])
        for m in info["modes"]:
            # a record of one mode: the pencil recovers it to ~1e-8 (measured); 1e-5 of the frequency
            # and 1e-3 relative on sigma are far below the 0.2-0.5 % and 5 % scatter the rig adds
            assert m["hz"] == pytest.approx(m["eig_hz"], rel=1e-5)
            assert m["sigma"] == pytest.approx(m["eig_sigma"], rel=1e-3, abs=1e-2)
        assert all(r.sigma_per_s > 0 and r.kind == "squeal" for r in rows) and len(rows) == 3
    fast0 = max(m["sigma"] for m in info0["modes"])
    fast = max(m["sigma"] for m in info["modes"])
    assert fast < 0.7 * fast0  # a rising friction law (mu' > 0) damps the fastest squeal (566 -> 297 1/s)


def test_rig_does_not_import_the_diagnosis():
    code = ("import sys, numpy as np; from squeal.bench.rig import generate_case; "
            "generate_case('none', np.random.default_rng(0), kind='disc'); generate_case('disc_asymmetry', np.random.default_rng(0)); "
            "bad = [m for m in sys.modules if m.startswith('squeal.studies.gap')]; assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT, timeout=120)
    for p in (ROOT / "squeal" / "bench" / "rig").glob("*.py"):
        text = p.read_text()
        # nor the disc models the diagnosis fits (squeal.disc's package init loads them, the rig never uses them)
        assert not re.search(r"\bgap\b|mindlin|inplane|MindlinPlate|InPlaneDisc", text.split('"""', 2)[-1]), p.name


def _stand_in():
    """A minimal stand-in of squeal.studies.gap's API for the bench's accounting (test only): says 'none' for
    disc tests and 'disc_asymmetry' when two rows share a label, with fixed gaps."""

    class Effect:
        def __init__(self, name):
            self.name, self.parameters = name, {"size": (1.0, 0.1)}
            self.heldout_gap_before, self.heldout_gap_after, self.shrink = 0.02, 0.005, 0.75

    class Result:
        def __init__(self, diagnosis):
            self.diagnosis, self.effects, self.second = diagnosis, (Effect("disc_asymmetry"),), None

    class GapModel:
        @classmethod
        def from_config(cls, cfg):
            return cls()

    def diagnose(ms, base, folds=5, seed=0):
        labels = [l for l in ms.label if l]
        split = len({l.rstrip("ab") for l in labels if l.endswith("b")}) >= 7
        return Result("disc_asymmetry" if split else "none")

    return types.SimpleNamespace(GapModel=GapModel, diagnose=diagnose)


def test_bench_accounting_with_a_stand_in(tmp_path):
    from squeal.bench.gap import parameter_recovery, run_gap_bench

    import io
    out = io.StringIO()
    report = Report(out)
    s = run_gap_bench(report, effects=("disc_asymmetry", "in_plane_modes"), per_effect=2, none_cases=1,
                      workdir=tmp_path, api=_stand_in(), seed=4, richer=(("outside", None, 1),))
    text = out.getvalue()
    assert "confusion matrix" in text and len(s["cases"]) == 6  # the one 'none' case is a disc test
    n_ok = sum(r["diagnosis"] == r["truth"] for r in s["cases"] if r["truth"] not in ("none", "outside"))
    assert s["accuracy"] == pytest.approx(n_ok / 4)
    # the stand-in's shrink is 75 %: below the 80 % median target, above the 70 % per-case one where identified
    assert set(report.results["targets"]) and report.failed != []
    assert ("median held-out shrink >= 80 % (correctly identified effect cases)" in report.failed) == (n_ok > 0)
    assert len(list(tmp_path.glob("case*.csv"))) == 6
    r = parameter_recovery("pad_stiffness", {"pad_modulus_scale": 1.25}, {"pad_modulus_scale": (1.0, 0.1)})
    assert r["error"] == pytest.approx(0.2)
    r = parameter_recovery("hub_flexibility", {"k_phi": 1e7, "k_w": 1e11}, {"k_phi": (1e8, 1.0)})
    assert r["error"] == pytest.approx(1.0)
    # the two-spring truth: both springs, the worse of the two errors
    r = parameter_recovery("hub_flexibility", {"variant": "two_spring", "k_phi": 1e7, "k_w": 1e9},
                           {"rotational_stiffness": (1e7, 1.0), "translational_stiffness": (1e11, 1.0)})
    assert r["error"] == pytest.approx(2.0) and r["quantity"] == "k_phi+k_w"


# ----------------------------------------------------------------------------- spinning disc (gyroscopic truth)
def test_centrifugal_prestress_equilibrium_and_boundary_conditions():
    from squeal.bench.rig.rotating import CentrifugalPrestress

    spin = 800.0
    p = CentrifugalPrestress(0.045, 0.133, 1.2e11, 0.211, 7200.0, spin)
    q = 7200.0 * spin**2
    r = np.linspace(0.05, 0.128, 9)
    hr = 1e-6 * r  # central differences: truncation ~ (h/r)^2 ~ 1e-12 relative, round-off ~ 1e-16 / 1e-6
    drs = ((r + hr) * p.sigma_r(r + hr) - (r - hr) * p.sigma_r(r - hr)) / (2 * hr)
    resid = drs - p.sigma_theta(r) + q * r**2
    scale = q * 0.133**2  # the stress level rho Omega^2 b^2
    # radial equilibrium d(r sigma_r)/dr - sigma_theta + rho Omega^2 r^2 = 0; measured ~1e-10 of the
    # stress level (finite-difference round-off), 1e-7 still catches any wrong coefficient (>1e-2)
    assert np.max(np.abs(resid)) < 1e-7 * scale, np.max(np.abs(resid)) / scale
    # compatibility: the stresses follow from u by Hooke's law (plane stress), u' by finite differences
    E, nu = 1.2e11, 0.211
    du = (p.displacement(r + hr) - p.displacement(r - hr)) / (2 * hr)
    sr = E / (1 - nu**2) * (du + nu * p.displacement(r) / r)
    st = E / (1 - nu**2) * (p.displacement(r) / r + nu * du)
    assert np.allclose(sr, p.sigma_r(r), rtol=0, atol=1e-7 * scale)  # same round-off argument
    assert np.allclose(st, p.sigma_theta(r), rtol=0, atol=1e-7 * scale)
    # boundary conditions: hub fixed, rim free (exact up to round-off of the 2 x 2 solve)
    assert abs(p.displacement(0.045)) < 1e-12 * scale / E * 0.133
    assert abs(p.sigma_r(0.133)) < 1e-12 * scale
    # a spinning disc is in tension everywhere (hoop), and stresses scale with Omega^2
    assert np.all(p.sigma_theta(r) > 0)
    p2 = CentrifugalPrestress(0.045, 0.133, 1.2e11, 0.211, 7200.0, 2 * spin)
    assert np.allclose(p2.sigma_r(r), 4 * p.sigma_r(r), rtol=1e-12)  # linear in q: round-off only


def test_spinning_ritz_plate_southwell_form_and_rest_limit():
    from dataclasses import replace

    plate = RitzPlate(**PAPER_DISC)
    rest = plate.modes(1, 6)
    zero = replace(plate, spin_rad_s=0.0).modes(1, 6)
    assert np.array_equal(zero.omega, rest.omega)  # Omega = 0 is the plate at rest, exactly
    from squeal.bench.rig.rotating import CentrifugalPrestress, geometric_stiffness

    assert not np.any(geometric_stiffness(plate, 3, CentrifugalPrestress.of(plate, 0.0)))  # no prestress at rest
    for n in (0, 2, 5):
        K0, M0 = plate.matrices(n)
        K1, M1 = replace(plate, spin_rad_s=0.0).matrices(n)
        assert np.array_equal(K0, K1) and np.array_equal(M0, M1)
    w0 = rest.omega**2
    lam = []
    for spin in (5.0, 10.0):
        w = replace(plate, spin_rad_s=spin).modes(1, 6).omega ** 2
        lam.append((w - w0) / spin**2)
    lam = np.array(lam)
    # Southwell: omega^2(Omega) - omega^2(0) = lambda Omega^2 + O(Omega^4); at 5 and 10 rad/s the
    # O(Omega^2 lambda / omega^2) ~ 1e-6 correction and the round-off of the difference (1e-16 x
    # omega^2 / (lambda Omega^2) ~ 1e-7) keep the ratio of the two coefficients within 1e-3
    assert np.all(lam > 0)  # centrifugal tension stiffens every mode
    assert np.allclose(lam[1] / lam[0], 1.0, rtol=0, atol=1e-3), lam[1] / lam[0]
    # and the coefficient grows with the nodal diameters (hoop tension acts on w_theta / r)
    k0 = rest.k == 0
    assert np.all(np.diff(lam[0][k0][np.argsort(rest.n[k0])][1:]) > 0)


def test_gyroscopic_case_is_squeal_at_several_speeds():
    from squeal.bench.rig.rotating import spinning_system
    from squeal.bench.rig.friction import rig_brake

    plate = RitzPlate(**PAPER_DISC)
    brake = rig_brake().brake
    base = brake.system.at(brake.system.point(0.7, 900.0))
    spun = spinning_system(plate, 900.0, mu=0.7, pressure=1e6)
    dK = np.asarray(spun.K) - np.asarray(base.K)
    idx = np.arange(brake.n)[brake.disc_slice]
    off = dK.copy()
    off[idx, idx] = 0.0
    assert np.all(off == 0)  # only the disc modal stiffnesses change
    l = np.abs(brake.disc_l)
    ritz = {int(n): w for n, w in zip(*np.unique(l, return_index=True))}
    assert np.all(dK[idx, idx] > 0) and dK[idx[ritz[9]], idx[ritz[9]]] > dK[idx[ritz[1]], idx[ritz[1]]]
    case = generate_case("gyroscopic", np.random.default_rng(1), squeal_modes=2, noise=Noise.exact())
    ms = _rows(case.measurements_csv)
    speeds = sorted({float(r["omega_rad_s"]) for r in ms})
    assert len(speeds) == 4 and speeds[0] == 6.2 and 900 <= speeds[-1] <= 1500
    assert all(r["kind"] == "squeal" and float(r["sigma_per_s"]) > 0 for r in ms)
    assert case.truth["parameters"]["top_speed_rad_s"] == pytest.approx(speeds[-1], rel=1e-5)


def _rows(text):
    lines = [s for s in text.splitlines() if s and not s.startswith("#")]
    head = lines[0].split(",")
    return [dict(zip(head, s.split(","))) for s in lines[1:]]

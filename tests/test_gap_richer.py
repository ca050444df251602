"""The richer effect families of the gap diagnosis (issue 18) and its verdict.

The harmonic asymmetry against the rig's Rayleigh-Ritz disc with a harmonic density (no
perturbation theory there), the two-spring hub against the rig's Legendre-Ritz plate on two
springs (code independent of the diagnosis's Bessel plate and radial finite elements), and the
verdict's rule on constructed gaps.
"""

from __future__ import annotations

import importlib
import math

import numpy as np
import pytest

from squeal.bench.rig import HarmonicDisc, Noise, RitzPlate, generate_case, write_case
from squeal.bench.rig.cases import PAPER_DISC
from squeal.measurements import read_measurements
from squeal.studies.gap import GapModel, diagnose
from squeal.studies.gap.data import Observations
from squeal.studies.gap.effects import EFFECTS

_diag = importlib.import_module("squeal.studies.gap.diagnose")


@pytest.fixture(scope="module")
def paper_model():
    return GapModel.from_config(None)


# ---------------------------------------------------------------------- verdict
def test_verdict_explained_only_at_the_noise_level():
    v = _diag.verdict_of
    # the first case: 10.1 % -> 9.4 % with the noise at 0.3 %: most of the gap is left
    r = v("hub_flexibility", 0.101, 0.094, 0.003)
    assert r["verdict"] == "partly explained" and r["explained_fraction"] == pytest.approx(1 - 0.094 / 0.101)
    assert r["remaining_over_noise"] == pytest.approx(0.094 / 0.003)
    # its second: 0.52 % -> 0.44 % with noise 0.2 %: more than twice the noise remains
    assert v("disc_asymmetry", 0.0052, 0.0044, 0.002)["verdict"] == "partly explained"
    # at the noise level (at most twice it): explained, whatever the fraction
    assert v("disc_asymmetry", 0.0052, 0.0040, 0.002)["verdict"] == "explained"
    assert v("hub_flexibility", 0.06, 0.004, 0.0035)["verdict"] == "explained"
    # no effect: a gap above the noise is unexplained, none at all is no gap; nothing is explained
    r = v("none", 0.03, 0.01, 0.003, gap_exceeds_noise=True)
    assert r["verdict"] == "unexplained" and r["explained_fraction"] == 0.0 and r["remaining_gap"] == 0.03
    assert v("none", 0.003, 0.003, 0.003, gap_exceeds_noise=False)["verdict"] == "no gap"


def test_noise_level_is_the_rms_of_the_floored_uncertainties():
    obs = _obs([1000.0, 2000.0], [0, 0], [1, 1], rel=np.array([0.003, 0.0001]))
    floor = _diag.UNCERTAINTY_FLOOR
    assert _diag.noise_level(obs) == pytest.approx(math.sqrt((0.003**2 + max(0.0001, floor) ** 2) / 2))


# ---------------------------------------------------------------------- harmonic asymmetry
def _obs(f, k, l, rel=0.003):
    f = np.asarray(f, float)
    n = f.size
    nan = np.full(n, np.nan)
    rel = np.broadcast_to(np.asarray(rel, float), (n,)).copy()
    return Observations(f, rel, np.ones(n, bool), np.asarray(k, float), np.asarray(l, float), np.full(n, "disc_mode"),
                        np.zeros(n, int), nan.copy(), np.arange(2, n + 2), np.array([""] * n, dtype=object), ())


def test_harmonic_split_against_the_rigs_ritz_disc(paper_model):
    """A density harmonic of order 2l splits the l doublet by eps_2l / 2, eps_0 shifts all by -eps_0 / 2.

    The diagnosis's first-order family (mean shift c = -eps_0 / 2, split s_l = eps_2l / 2) against
    the rig's Rayleigh-Ritz solve of the same density (every coupling kept): they differ by the
    second order, so halving the amplitudes must divide the difference by about 4.
    """
    plate = RitzPlate(**PAPER_DISC)
    sym = plate.modes(0, 6)
    f0 = {int(n): float(f) for n, f in zip(sym.n, sym.frequency_hz)}
    fams = (1, 3, 5)
    labels = [(0, 0)] + [(0, l) for l in range(1, 7) for _ in range(2)]  # every doublet seen twice: all splittable
    obs = _obs([f0[l] for _, l in labels], [k for k, _ in labels], [l for _, l in labels])
    ctx = paper_model.context(obs)
    eff = EFFECTS["disc_asymmetry"]
    sel = ctx.disc_k == 0
    errors = []
    for scale in (1.0, 0.5):
        eps0 = 0.008 * scale
        eps = {l: (0.01 + 0.004 * l) * scale for l in fams}
        h = tuple((2 * l, e, 0.7 * l) for l, e in eps.items()) + ((0, eps0, 0.0),)
        k, n, f = HarmonicDisc(plate, h).modes(0, 6)
        x = eff.default_x(ctx)
        x[3] = -eps0 / 2  # mean_shift
        for l, e in eps.items():
            x[3 + l] = e / 2  # split_l<l>
        factor, _ = eff.disc_terms(ctx, x)
        worst = 0.0
        for l in range(7):
            ritz = np.sort(f[n == l]) / f0[l] - 1
            model = np.sort(factor[sel & (ctx.disc_n == l)]) - 1
            assert ritz.size == model.size == (1 if l == 0 else 2)
            worst = max(worst, float(np.max(np.abs(ritz - model))))
            if l in fams:  # the split itself: eps / 2 to first order
                assert ritz[1] - ritz[0] == pytest.approx(eps[l] / 2, rel=0.1)
        errors.append(worst)
    # measured: 4.2e-4 at full amplitude (splits 0.7-1.5 %), 1.07e-4 at half (ratio 3.96): second order;
    # the first-order error stays below a tenth of the smallest split
    assert errors[0] < 0.1 * 0.007 and 3.0 < errors[0] / errors[1] < 5.0, errors


# ---------------------------------------------------------------------- lumped masses
def _three_masses(paper_model, scale):
    """The rig's Ritz disc (Legendre basis, code of its own) with three masses, and the diagnosis's factors for them."""
    from squeal.bench.rig.ritz import AsymmetricDisc, PointMass
    from squeal.studies.gap.effects.disc_asymmetry import MASS2

    plate = RitzPlate(**PAPER_DISC)
    sym = plate.modes(0, 9)
    f0 = {int(n): float(f) for n, f in zip(sym.n, sym.frequency_hz)}
    labels = [(0, 0)] + [(0, l) for l in range(1, 10) for _ in range(2)]  # every doublet seen twice
    ctx = paper_model.context(_obs([f0[l] for _, l in labels], [k for k, _ in labels], [l for _, l in labels]))
    r = 0.128  # m, inside the rim
    masses = [(0.020 * scale, 0.0), (0.012 * scale, 0.7), (0.006 * scale, 2.1)]  # kg, rad: 0.9 % of the disc at scale 1
    k, n, f = AsymmetricDisc(plate, tuple(PointMass(m, r, t) for m, t in masses)).modes(0, 9)
    eff = EFFECTS["disc_asymmetry"]
    x = eff.default_x(ctx)
    total = sum(m for m, _ in masses)
    x[0], x[2] = total / plate.mass, r / plate.outer_radius
    x[MASS2], x[MASS2 + 1] = masses[1][0] / total, masses[1][1]
    x[MASS2 + 2], x[MASS2 + 3] = masses[2][0] / total, masses[2][1]
    factor, _ = eff.disc_terms(ctx, x)
    sel = ctx.disc_k == 0
    rig = {l: np.sort(f[n == l]) / f0[l] - 1 for l in range(10)}
    model = {l: np.sort(factor[sel & (ctx.disc_n == l)]) - 1 for l in range(10)}
    return ctx, eff, x, masses, rig, model


def test_lumped_masses_against_the_rigs_ritz_disc(paper_model):
    """Three balancing masses: the diagnosis's Rayleigh-Ritz on its Bessel plate modes against the rig's Legendre-Ritz disc.

    Both keep every coupling, so they differ by their bases' truncation only; the first-order
    formula ``Phi_l (T +- |Z_l|) / 2`` misses the near-degenerate (0,0)-(0,1) coupling and the second
    order of the high families by up to 1e-2 at these sizes (measured), far above the noise of a test.
    """
    _, _, _, _, rig, model = _three_masses(paper_model, 1.0)
    shift = max(float(np.max(np.abs(v))) for v in rig.values())
    worst = max(float(np.max(np.abs(rig[l] - model[l]))) for l in rig)
    for l in rig:
        assert rig[l].size == model[l].size == (1 if l == 0 else 2)
    # measured: worst 3.7e-4 (family 9) against shifts up to 2.3 %; allowed: 1/20 of the largest shift
    assert worst < 0.05 * shift, (worst, shift)


def test_lumped_masses_tend_to_the_first_order_formula(paper_model):
    """Small masses: every member at ``f (1 + Phi_l (T +- |Z_l|) / 2)^(-1/2)`` (degenerate perturbation theory),
    with Phi_l from the first-order amplitude table (computed apart from the Ritz basis)."""
    from squeal.studies.gap.effects import disc_asymmetry as da

    scale = 0.01
    ctx, eff, x, masses, _, model = _three_masses(paper_model, scale)
    total = x[0]
    phi = da._amplitude(ctx, float(x[2]))
    eta = [m / sum(mm for mm, _ in masses) * total for m, _ in masses]
    for l in range(10):
        row = np.flatnonzero((ctx.disc_k == 0) & (ctx.disc_n == l))[0]
        z = abs(sum(e * np.exp(2j * l * t) for e, (_, t) in zip(eta, masses)))
        lam = np.array([total - z, total + z]) / 2 * phi[row] if l else np.array([total * phi[row]])
        first = np.sort(1.0 / np.sqrt(1.0 + lam)) - 1
        shift = float(np.max(np.abs(first)))
        # the remainder is second order, relative ~ shift / (distance to the nearest family): (0,0) and
        # (0,1) lie 1 % apart, shift 2.3e-4 -> 0.02 (measured 0.013 at l = 0, 0.007 at l = 1; <= 1.8e-3 elsewhere)
        rel = float(np.max(np.abs(model[l] - first))) / shift
        assert rel < (0.1 if l <= 1 else 0.01), (l, rel)


def _rig_diagnosis(tmp_path, model, effect, variant, seed):
    """A rig case with 0.1 % scatter, every row and label kept, diagnosed with its own effect only."""
    case = generate_case(effect, np.random.default_rng(seed), variant=variant,
                         noise=Noise(scatter=(0.001, 0.001), missing=(0, 0), unlabelled=0.0))
    ms = read_measurements(write_case(case, tmp_path, effect)["measurements"])
    return case, diagnose(ms, model, effects=[effect])


def test_harmonic_asymmetry_is_found_and_reports_its_orders(tmp_path, paper_model):
    case, r = _rig_diagnosis(tmp_path, paper_model, "disc_asymmetry", "harmonic", 7)
    w = r.winner
    assert r.diagnosis == "disc_asymmetry", [(e.name, e.reason) for e in r.effects]
    # every family's split is 0.4-1.2 %, the noise 0.1 %: the splits are needed and named by their orders
    splits = {int(u[len("split_l"):]) for u in w.used if u.startswith("split_l")}
    assert len(splits) >= 5 and "harmonic orders" in w.note
    for l in splits:
        assert f"{2 * l}" in w.note
        truth = case.truth["parameters"]["splits"][str(l)]
        # one split from two rows of 0.1 % scatter: sd sqrt(2) x 0.1 %; 3 sd = 0.42 %, plus the
        # empirical-Bayes shrinkage towards 0 (measured worst 0.29 %, family 1)
        assert abs(w.parameters[f"split_l{l}"][0]) == pytest.approx(truth, abs=0.005)
    assert r.verdict["verdict"] in ("explained", "partly explained") and r.verdict["remaining_gap"] < w.heldout_gap_before


# ---------------------------------------------------------------------- two-spring hub
def test_two_spring_hub_recovers_both_springs(tmp_path, paper_model):
    case, r = _rig_diagnosis(tmp_path, paper_model, "hub_flexibility", "two_spring", 11)
    w = r.winner
    assert r.diagnosis == "hub_flexibility" and set(w.used) == {"rotational_stiffness", "translational_stiffness"}
    t = case.truth["parameters"]
    for name, key in (("rotational_stiffness", "k_phi"), ("translational_stiffness", "k_w")):
        i = w.names.index(name)
        err = abs(w.xs[i] - math.log10(t[key]))
        # within 3 standard errors (log10) of the fit plus the table's 1.3e-4 in log f, which moves
        # the springs by at most ~0.01 decades here (measured: k_phi 0.043 with se 0.028, k_w 0.0051 with se 0.0032)
        assert err <= 3 * w.x_stderrs[i] + 0.01, (name, err, w.x_stderrs[i])
    assert r.verdict["verdict"] == "explained" and w.shrink > 0.9

"""Sim-to-real gap diagnosis (squeal.studies.gap, ``squeal diagnose``).

The independent identification check is the virtual rig's blind bench (``squeal bench gap``);
these tests check the machinery: the assignment against brute force, the bookkeeping of
unmatched rows and labels, the fit on data made with the effect model itself (recovery within
the stated standard error), ``none`` on noise, the JSON and the command line.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math

import numpy as np
import pytest

from squeal.cli import main
from squeal.model.config import default_config, plate_from_config, validate
from squeal.disc import InnerEdge
from squeal.studies.gap import GapModel, diagnose, pair
from squeal.studies.gap.data import Observations, Predictions
from squeal.studies.gap.pairing import UNCERTAINTY_FLOOR
from squeal.measurements import read_measurements


def _obs(f, k=None, l=None, rel=0.005, kind="disc_mode"):
    f = np.asarray(f, float)
    n = f.size
    nan = np.full(n, np.nan)
    return Observations(f, np.full(n, rel), np.ones(n, bool), nan if k is None else np.asarray(k, float),
                        nan if l is None else np.asarray(l, float), np.full(n, kind), np.zeros(n, int), nan.copy(),
                        np.arange(2, n + 2), np.array([""] * n, dtype=object), ())


def _pred(f, k=None, l=None, partner=None, kind="disc_mode"):
    f = np.asarray(f, float)
    m = f.size
    nan = np.full(m, np.nan)
    return Predictions(f, np.full(m, kind, dtype=object), nan if k is None else np.asarray(k, float),
                       nan if l is None else np.asarray(l, float), np.zeros(m, int), nan.copy(),
                       np.full(m, -1) if partner is None else np.asarray(partner), np.full(m, "out_of_plane", dtype=object),
                       nan.copy(), np.full(m, "disc", dtype=object))


# ---------------------------------------------------------------------- pairing
def test_assignment_pairs_where_nearest_neighbour_fails():
    # both observations' nearest prediction is 104 Hz; greedy "closest pair first" takes 106-104 and
    # leaves 100 Hz with 112 Hz (12 %): the assignment pairs 100-104 and 106-112 (4 % + 5.7 %)
    obs = _obs([100.0, 106.0])
    pred = _pred([104.0, 112.0])
    nn = np.argmin(np.abs(pred.frequency_hz[None, :] / obs.frequency_hz[:, None] - 1), axis=1)
    assert nn.tolist() == [0, 0]  # nearest neighbour would give both observations the same mode
    p = pair(obs, pred, cap=0.15)
    assert p.partner.tolist() == [0, 1]
    # with a 10 % cap the greedy choice would leave 100 Hz unpaired; the assignment still pairs both
    assert pair(obs, pred, cap=0.10).partner.tolist() == [0, 1]


def _brute_force_cost(fo, fp, w, cap):
    """Minimum total cost over every partial matching (independent of the assignment code)."""
    n, m = fo.size, fp.size
    best = math.inf
    for k in range(0, min(n, m) + 1):
        for rows in itertools.combinations(range(n), k):
            for cols in itertools.permutations(range(m), k):
                c = 0.0
                ok = True
                for i, j in zip(rows, cols):
                    e = abs(fp[j] / fo[i] - 1)
                    if e > cap:
                        ok = False
                        break
                    c += e * w[i]
                if ok:
                    c += sum(cap * w[i] for i in range(n) if i not in rows)
                    best = min(best, c)
    return best


def test_assignment_is_optimal_against_brute_force():
    rng = np.random.default_rng(7)
    for _ in range(40):
        n, m = rng.integers(1, 5), rng.integers(1, 5)
        fo = np.sort(rng.uniform(900, 1100, n))
        fp = np.sort(rng.uniform(900, 1100, m))
        rel = rng.uniform(0.0005, 0.02, n)
        obs = dataclasses.replace(_obs(fo), rel_sigma=rel)
        p = pair(obs, _pred(fp), cap=0.08)
        w = 1 / np.maximum(rel, UNCERTAINTY_FLOOR)
        cost = sum(abs(p.error[i]) * w[i] if p.partner[i] >= 0 else 0.08 * w[i] for i in range(n))
        # equal up to rounding of the float sums (1e-9 relative)
        assert cost == pytest.approx(_brute_force_cost(fo, fp, w, 0.08), rel=1e-9)


def test_unmatched_on_both_sides_and_doublet_partners():
    # predictions: a doublet (0,2)+-2 at 500 Hz, (0,3) at 900 Hz, (0,4) at 1500 Hz
    pred = _pred([500.0, 500.0, 900.0, 900.0, 1500.0, 1500.0], k=[0] * 6, l=[2, 2, 3, 3, 4, 4],
                 partner=[1, 0, 3, 2, 5, 4])
    obs = _obs([502.0, 498.0, 905.0, 2000.0], k=[0, 0, 0, np.nan], l=[2, 2, 3, np.nan])
    p = pair(obs, pred, cap=0.15)
    assert sorted(p.partner[:2].tolist()) == [0, 1]  # an observed doublet takes both members
    assert p.partner[2] in (2, 3)
    assert p.partner[3] == -1 and p.error[3] == 0.15  # nothing near 2000 Hz: unpaired at the cap
    # the (0,3) partner of a single observed row is not "unmatched"; both (0,4) members are
    assert sorted(p.unpaired_predictions.tolist()) == [4, 5]


def test_labels_are_respected():
    pred = _pred([1000.0, 1040.0], k=[0, 0], l=[3, 4])
    obs = _obs([1005.0], k=[0], l=[4])  # nearest is the (0,3) mode but the label says (0,4)
    p = pair(obs, pred)
    assert p.partner.tolist() == [1]
    assert pair(_obs([1005.0], k=[1], l=[4]), pred).partner.tolist() == [-1]  # no (1,4) predicted


def test_squeal_rows_pair_with_unstable_modes_unless_a_rate_is_measured():
    pred = dataclasses.replace(_pred([1000.0, 1010.0], kind="squeal"), sigma=np.array([-3.0, 40.0]))
    obs = _obs([1001.0], kind="squeal")
    assert pair(obs, pred).partner.tolist() == [1]  # the nearer mode is stable: it explains no squeal
    measured = dataclasses.replace(obs, sigma_per_s=np.array([-2.5]))
    assert pair(measured, pred).partner.tolist() == [0]  # a measured rate is compared, not the sign


def test_tracking_keeps_growth_rates_through_a_crossing():
    from squeal.studies.gap.effects.evaluator import _track

    x = np.linspace(0.0, 1.0, 6)
    fa, fb = 1000.0 + 100.0 * x, 1050.0 + 0 * x  # mode a rises through mode b at x = 0.5 (between grid values)
    F = np.sort(np.column_stack([fa, fb]), axis=1)
    S = np.where(F == fa[:, None], 50.0, -5.0)  # a grows, b decays: sorted order swaps them at the crossing
    _track(F, S)
    assert np.all(S[:, 0] == S[0, 0]) and np.all(S[:, 1] == S[0, 1])
    assert np.allclose(F[:, 0], fa)


# ---------------------------------------------------------------------- fitting machinery
def _disc_csv(path, plate, rng, noise=0.002, max_hz=12000.0):
    """One row per (k, |l|), k <= 1, |l| <= 8, frequencies with relative Gaussian noise."""
    m = plate.modes(range(2), 8)
    lines = ["# synthetic disc modal test", "kind,frequency_hz,nodal_circles,nodal_diameters,uncertainty_hz,label"]
    seen = set()
    for k, l, f in zip(m.k, m.l, m.frequency_hz):
        if (k, abs(l)) in seen or f > max_hz:
            continue
        seen.add((k, abs(l)))
        lines.append(f"disc_mode,{f * (1 + noise * rng.standard_normal()):.3f},{k},{abs(l)},{noise * f:.4f},\"({k},{abs(l)})\"")
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def paper_model():
    return GapModel.from_config(None)


@pytest.fixture(scope="module")
def coarse_model():
    """The paper's disc on the coarse reference brake (5,910 DOFs), built once for the brake-level tests."""
    return GapModel.from_config(validate({"stationary": {"mesh": "coarse"}}))


def test_hub_flexibility_is_recovered(tmp_path, paper_model):
    plate = plate_from_config(default_config())
    k_phi = 4.0e5  # N/rad: frequencies 2-30 % below the clamped disc, the range of the paper's Table I
    csv = _disc_csv(tmp_path / "hub.csv", dataclasses.replace(plate, edge=InnerEdge(math.inf, k_phi)),
                    np.random.default_rng(11))
    r = diagnose(read_measurements(csv), paper_model)
    assert r.diagnosis == "hub_flexibility"
    w = r.winner
    value, se = w.parameters["rotational_stiffness"]
    assert abs(value - k_phi) <= 3 * se  # within three stated standard errors
    assert w.shrink > 0.7
    kind = next(g for g in r.where["before"] if g["grouping"] == "kind")
    top = kind["sensitivity"][0]
    # the residual of the paired rows lies along the hub signature; 0.9: the noise (0.2 %) is ~1/20 of it
    assert top["effect"] == "hub_flexibility" and top["share"] > 0.9


def test_a_weak_effect_is_found_where_the_omnibus_chi_square_sees_only_noise(tmp_path, paper_model):
    """A stiff hub (k_phi 1.2e8 N/rad: a signal of chi-square ~15 over 17 rows at 0.2 % noise):
    the base model's weighted chi-square (25.8) lies below its 99 % quantile for 17 rows (33.4),
    yet the targeted held-out test sees it (drop 14.4 > 9) - the omnibus check reports but does
    not veto. The fit must still find the truth within three standard errors."""
    plate = plate_from_config(default_config())
    k_phi = 1.2e8
    csv = _disc_csv(tmp_path / "weak.csv", dataclasses.replace(plate, edge=InnerEdge(math.inf, k_phi)),
                    np.random.default_rng(0))
    r = diagnose(read_measurements(csv), paper_model)
    assert r.noise["base_consistent_with_noise"]
    assert r.diagnosis == "hub_flexibility", [(e.name, e.reason) for e in r.effects]
    value, se = r.winner.parameters["rotational_stiffness"]
    assert abs(math.log10(value / k_phi)) <= 3 * r.winner.x_stderr


def test_noise_only_data_say_none(tmp_path, paper_model):
    plate = plate_from_config(default_config())
    csv = _disc_csv(tmp_path / "none.csv", plate, np.random.default_rng(5))
    r = diagnose(read_measurements(csv), paper_model)
    assert r.diagnosis == "none"
    assert r.second is None


def test_pad_stiffness_on_the_coarse_brake(tmp_path, coarse_model):
    """Assembly modal data from the projected coarse brake at a known pad modulus (the effect model itself)."""
    base = coarse_model
    from squeal.studies.gap.data import Condition

    factor = 0.7
    pad = base.brake().brake.system.nominal_values["pad_modulus"]
    f, _, _, _ = base.spectrum(Condition("assembly_mode"), {"pad_modulus": factor * pad})
    f = f[(f > 500) & (f < 3500)]
    rng = np.random.default_rng(2)
    lines = ["kind,frequency_hz,uncertainty_hz"] + [
        f"assembly_mode,{x * (1 + 0.002 * rng.standard_normal()):.3f},{0.002 * x:.4f}" for x in f]
    csv = tmp_path / "pad.csv"
    csv.write_text("\n".join(lines) + "\n")
    r = diagnose(read_measurements(csv), base)
    assert r.diagnosis == "pad_stiffness"
    value, se = r.winner.parameters["pad_modulus_factor"]
    # within three standard errors, plus the linear interpolation of the 49-point table (1e-3 of the factor)
    assert abs(value - factor) <= 3 * se + 1e-3
    assert r.winner.shrink > 0.7
    assert any(g["grouping"] == "component" for g in r.where["before"])


def test_a_pad_modulus_change_re_solves_the_static_contact(coarse_model):
    """At 0.6 times the pad modulus the static contact closes one more node: the diagnosis's brake at that
    modulus against a separate build there (its own stationary model, contact, reduction; solved unprojected).

    The base brake with the ``pad_modulus`` term alone keeps the base contact set and misses it by
    per cents; the contact brake shares with the truth only the build itself.
    """
    from squeal.core.eigen import spectrum
    from squeal.model.build import build_model
    from squeal.studies.gap.data import Condition

    E = 0.6 * coarse_model.brake().brake.system.nominal_values["pad_modulus"]
    truth = build_model(validate({"stationary": {"mesh": "coarse", "pad_modulus": E}}))
    assert truth.info["contact_nodes_active"] == coarse_model.brake().info["contact_nodes_active"] + 1
    point = truth.brake.system.point(0.0, 0.0)
    full = spectrum(truth.brake.system.at(point), point=point, vectors=False).frequency_hz
    f, _, _, _ = coarse_model.spectrum(Condition("assembly_mode"), {"pad_modulus": E})
    assert coarse_model.contact_state({"pad_modulus": E}) is not None
    # the set from the base brake with the term at E (what contact_state solves) is the rebuilt brake's
    from squeal.model.build import static_contact_set
    assert np.array_equal(static_contact_set(coarse_model.case, {"pad_modulus": E}),
                          static_contact_set(validate({"stationary": {"mesh": "coarse", "pad_modulus": E}})))
    base = coarse_model.system((), ("pad_modulus",))
    p0 = base.point(0.0, 0.0, {"pad_modulus": E})
    term_only = spectrum(base.at(p0), point=p0, vectors=False).frequency_hz

    def band(x):
        return np.sort(x[(x > 500) & (x < 10000)])

    full, f, term_only = band(full), band(f), band(term_only)
    assert f.size == full.size
    err = float(np.max(np.abs(f / full - 1)))
    n = min(term_only.size, full.size)
    miss = float(np.max(np.abs(term_only[:n] / full[:n] - 1)))
    # measured: 1.3e-4 (the projection away from its enrichment point, and the contact brake reduced
    # at the lattice modulus 0.56 x, 7 % away); the term alone 3.4e-2. Allowed: 1e-3, a tenth of a test's noise
    assert err < 1e-3, err
    assert miss > 10 * err, (miss, err)


def test_friction_slope_term_carries_the_clamping_force(coarse_model):
    """The unit-slope term's diagonal holds the static normal forces: per pad they add up to p A."""
    from squeal.core.friction_law import normal_forces, velocity_slope_term
    from squeal.stationary.brake_geometry import BrakeGeometry

    model = coarse_model.brake()
    brake = model.brake
    area = math.pi * BrakeGeometry().piston_radius ** 2
    N = normal_forces(brake, 1e6, area)
    term = velocity_slope_term(brake, N)
    j = N.size
    diag = np.diag(term)
    assert np.allclose(diag[j:2 * j], N) and np.count_nonzero(diag) == j
    pads = np.array(brake.stationary.contacts.pad, dtype=object)[brake.contact_mask]
    for name in set(pads):
        assert N[pads == name].sum() == pytest.approx(1e6 * area, rel=1e-12)  # rounding of the sum


# ---------------------------------------------------------------------- disc effects on brake rows
#: Effects tried on the squeal rows below: the three disc effects that re-couple the brake's disc,
#: and the pad modulus, a brake-level effect that also moves the squeal frequencies (kept to four
#: so that the two tests stay near 20 s; the full library is exercised by ``squeal bench gap``).
_SQUEAL_EFFECTS = ("hub_flexibility", "transverse_shear", "in_plane_modes", "pad_stiffness")
_SQUEAL_MU = (0.7,)  # one test condition: Omega = 6.2 rad/s, the paper's mu


def _squeal_csv(path, model, rng, noise=0.001):
    """Squeal rows: the unstable modes (sigma > 5 1/s, 0.5-10 kHz) of *model*'s full (unprojected) system."""
    from squeal.core.eigen import spectrum

    lines = ["# synthetic squeal tests", "kind,frequency_hz,omega_rad_s,friction_coefficient,uncertainty_hz,label"]
    for mu in _SQUEAL_MU:
        point = model.brake.system.point(mu, 6.2)
        s = spectrum(model.brake.system.at(point), point=point, vectors=False)
        # sigma > 5 1/s: modes near neutral stability would squeal in one truth and not in a perturbed one
        for f in np.sort(s.frequency_hz[(s.sigma > 5.0) & (s.frequency_hz > 500) & (s.frequency_hz < 10000)]):
            lines.append(f"squeal,{f * (1 + noise * rng.standard_normal()):.3f},6.2,{mu},{noise * f:.4f},{f:.0f} Hz")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_squeal_rows_from_an_elastic_hub_are_diagnosed_as_hub_flexibility(tmp_path, coarse_model):
    """Squeal rows of the coarse brake coupled with a soft-hub plate are diagnosed as hub_flexibility.

    The truth is a separate build: ``build_model`` from a ``[disc] inner_edge = "elastic"``
    configuration (its own stationary model, static contact and reduction; the disc through
    ``disc_from_config``; k_w = 1e13 N/m^2 instead of the effect's rigid translation), solved
    without the projection. It shares with the effect the plate's Bessel modes and
    :func:`squeal.core.coupling.couple`, not the effect's variant construction, projection, table,
    interpolation or mode tracking.
    """
    from squeal.model.build import build_model
    from squeal.studies.gap.data import Condition

    k_phi = 1.0e5  # N/rad: the plate's (0,0)/(0,1) modes about 20 % below clamped; brake squeal 1-3 % lower
    truth = build_model(validate({"stationary": {"mesh": "coarse"}, "disc": {
        "inner_edge": "elastic", "translational_stiffness": 1e13, "rotational_stiffness": k_phi}}))
    # the effect's re-coupled variant against the separate build, at the projection's enrichment point
    from squeal.core.eigen import spectrum

    point = truth.brake.system.point(0.7, 6.2)
    full = spectrum(truth.brake.system.at(point), point=point, vectors=False)
    f_var, s_var, _, _ = coarse_model.spectrum(Condition("squeal", 6.2, 0.7, 1e6), {"disc_rotational_stiffness": k_phi})
    band = (full.frequency_hz > 500) & (full.frequency_hz < 10000)
    f_full = np.sort(full.frequency_hz[band])
    f_v = np.sort(f_var[(f_var > 500) & (f_var < 10000)])
    assert f_v.size == f_full.size
    # 1e-4: rigid vs 1e13 N/m^2 edge translation (~1e-5) and the two static-contact solutions (same inputs)
    assert np.max(np.abs(f_v / f_full - 1)) < 1e-4

    csv = _squeal_csv(tmp_path / "hub_squeal.csv", truth, np.random.default_rng(4))
    r = diagnose(read_measurements(csv), coarse_model, effects=_SQUEAL_EFFECTS)
    assert r.diagnosis == "hub_flexibility", [(e.name, e.reason) for e in r.effects]
    value, se = r.winner.parameters["rotational_stiffness"]
    err = abs(math.log10(value / k_phi))
    # three standard errors (in log10, from the fit's Jacobian) plus 0.1 decade, half the 0.2-decade
    # step of the brake table where the edge matters, for its linear interpolation
    assert err <= 3 * r.winner.x_stderr + 0.1, (value, se, r.winner.x_stderr)
    assert r.winner.shrink > 0.5
    assert r.squeal["after"]["total"]["matched"] >= r.squeal["before"]["total"]["matched"]
    # speed is measured by `squeal bench gap`, not by a timed unit test


def test_base_model_squeal_rows_say_none(tmp_path, coarse_model):
    csv = _squeal_csv(tmp_path / "none_squeal.csv", coarse_model.brake(), np.random.default_rng(9))
    r = diagnose(read_measurements(csv), coarse_model, effects=_SQUEAL_EFFECTS)
    assert r.diagnosis == "none", [(e.name, e.reason) for e in r.effects]
    assert r.base_gap < 0.005  # noise only (0.1 %) and the projection at its enrichment point


# ---------------------------------------------------------------------- command line
def test_cli_json_and_plots(tmp_path, capsys):
    plate = plate_from_config(default_config())
    csv = _disc_csv(tmp_path / "hub.csv", dataclasses.replace(plate, edge=InnerEdge(math.inf, 1e6)),
                    np.random.default_rng(3))
    out = tmp_path / "out" / "d.json"
    assert main(["diagnose", str(csv), "--json", str(out), "--plots", str(tmp_path / "plots")]) == 0
    text = capsys.readouterr().out
    d = json.loads(out.read_text())
    # the verdict: its line in the report, its keys in the JSON (the data are the effect model's own:
    # what remains is noise, so the verdict is 'explained')
    line = next(s for s in text.splitlines() if s.startswith("verdict: "))
    assert d["diagnosis"] == "hub_flexibility" and d["verdict"] == "explained" and line.startswith("verdict: explained (")
    assert f"{100 * d['remaining_gap']:.2f} %" in line and f"{100 * d['explained_fraction']:.0f} %" in line
    assert d["remaining_gap"] <= 2 * d["remaining"]["noise_level"]
    assert d["explained_fraction"] == pytest.approx(1 - d["remaining_gap"] / d["heldout_gap_before"])
    assert {"verdict", "remaining_gap", "noise_level", "explained_fraction", "effects", "carried_by"} <= set(d["remaining"])
    assert d["remaining"]["effects"][0] == "hub_flexibility"
    assert isinstance(d["diagnosis"], str) and d["diagnosis"] in ("none", "hub_flexibility", "transverse_shear",
                                                                  "in_plane_modes", "disc_asymmetry")
    assert isinstance(d["effects"], list) and d["effects"]
    for e in d["effects"]:
        for key, typ in (("name", str), ("parameters", dict), ("heldout_gap_before", float),
                         ("heldout_gap_after", float), ("shrink", float)):
            assert isinstance(e[key], typ), key
        assert e["shrink"] == pytest.approx(1 - e["heldout_gap_after"] / e["heldout_gap_before"])
    assert isinstance(d["where"], dict) and {"before", "after"} <= set(d["where"])
    g = d["where"]["before"][0]
    assert {"grouping", "group", "rows", "rms_relative_error", "score"} <= set(g)
    assert {"observations", "predictions"} <= set(d["unmatched"]["before"])
    for name in ("residual_vs_nodal_diameter.png", "residual_vs_frequency.png"):
        assert (tmp_path / "plots" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("body, where", [
    ("kind,frequency_hz\ndisc_mode,abc\n", ":2: column 'frequency_hz'"),
    ("kind,frequency_hz\ndisc_mode,700\ndisk_mode,800\n", ":3: column 'kind'"),
    ("kind,frequency_hz,uncertainty_hz\ndisc_mode,700,nan\n", ":2: column 'uncertainty_hz'"),
    ("kind,frequency_hz\n", "no data rows"),
    ("kind,frequency_hz\ndisc_mode,9e6\ndisc_mode,1e7\ndisc_mode,2e7\n", "nothing to pair"),
])
def test_cli_bad_input(tmp_path, capsys, body, where):
    csv = tmp_path / "bad.csv"
    csv.write_text(body)
    out = tmp_path / "d.json"
    assert main(["diagnose", str(csv), "--json", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("squeal: error: ") and str(csv) in err and where in err
    assert not out.exists()  # nothing written from a refused file


def test_cli_refuses_a_thick_disc_base_for_disc_tests(tmp_path, capsys):
    plate = plate_from_config(default_config())
    csv = _disc_csv(tmp_path / "m.csv", plate, np.random.default_rng(1))
    cfg = tmp_path / "mindlin.toml"
    cfg.write_text('[disc]\nmodel = "mindlin"\n')
    assert main(["diagnose", str(csv), "--model", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert "[disc] model = 'mindlin'" in err and "use model = 'plate'" in err


def test_southwell_coefficients_against_the_rigs_spinning_ritz_plate():
    """The diagnosis's centrifugal stiffening (Lame prestress, first-order geometric stiffness of
    the Bessel shapes) against the rig's, written separately (its own prestress and Ritz plate,
    full eigen solve at a small spin): lambda = d(omega^2)/d(Omega^2) for l = 0..9."""
    import numpy as np

    from squeal.model.config import default_config, plate_from_config
    from squeal.studies.gap.effects.gyroscopic import southwell_coefficients, spin_prestress
    from squeal.bench.rig.ritz import RitzPlate
    from squeal.bench.rig.rotating import stiffening

    plate = plate_from_config(default_config())
    modes = plate.modes(nodal_circles=[0], max_nodal_diameters=9)
    lam = southwell_coefficients(plate, modes)
    keep = modes.l >= 0
    spin = 50.0  # rad/s: the full solve's second-order term is ~ lambda Omega^2 / omega^2 ~ 1e-6 here
    rig = stiffening(RitzPlate(), spin, modes.k[keep], modes.l[keep]) / spin**2
    # measured 1.1e-6 at 50 rad/s (4e-8 at 10 rad/s: the second-order term, scaling with Omega^2);
    # 1e-4 leaves room for it and for both quadratures, and still catches any wrong factor
    np.testing.assert_allclose(lam[keep], rig, rtol=1e-4)
    assert np.all(np.diff(lam[keep]) > 0)
    # the prestress itself: radial equilibrium d(r s_r)/dr - s_t + r^2 = 0, s_r(b) = 0
    r = np.linspace(plate.inner_radius, plate.outer_radius, 2001)
    sr, st = spin_prestress(plate, r)
    resid = np.gradient(r * sr, r) - st + r**2
    assert np.abs(resid[5:-5]).max() < 1e-6 * plate.outer_radius**2 and abs(sr[-1]) < 1e-15

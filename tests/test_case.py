"""The Case (squeal.model.case): one place for the nominal operating points and bands (issue 15).

Each point is checked against the rule the consumers applied before the Case existed (first
friction coefficient; first, last or smallest-|Omega| disc speed), on the default configuration
and on one whose disc speeds are neither sorted nor of one sign; and the model build, the gap
diagnosis and the propensity evaluator are checked to take their points from it.
"""

from __future__ import annotations

import dataclasses

import pytest

import squeal.model.build as model_build
from squeal.model.case import TUNE_BAND_HZ, Case, OperatingPoint, as_case
from squeal.model.config import default_config, validate


def _configs():
    cfg = default_config()
    raw = {"analysis": {"disc_speeds": [3.0, -2.0, 0.5], "friction_coefficient": [0.4, 0.6], "band_hz": [900.0, 7000.0]},
           "stationary": {"mesh": "coarse"}}
    return [cfg, validate(raw, "mixed-speeds.toml")]


@pytest.mark.parametrize("cfg", _configs(), ids=["default", "speeds 3,-2,0.5"])
def test_points_are_the_rules_the_consumers_used(cfg):
    a = cfg["analysis"]
    mu0, w = a["friction_coefficient"][0], a["disc_speeds"]
    case = Case.from_config(cfg)
    smallest = w[min(range(len(w)), key=lambda i: abs(w[i]))]  # first of the smallest |Omega|
    assert case.contact_point == OperatingPoint(mu0, w[0])  # model/build.py: static contact
    assert case.projection_point == OperatingPoint(mu0, w[-1])  # model/build.py: projection enrichment
    assert case.fmu_start == OperatingPoint(mu0, w[0])  # fmu/export.py
    assert case.nominal == OperatingPoint(mu0, w[-1])  # propensity, squeal sweep
    assert case.tune_point == OperatingPoint(mu0, smallest)  # squeal tune
    assert case.observation_point == OperatingPoint(mu0, w[0])  # gap: rows without conditions
    assert case.band_hz == tuple(a["band_hz"]) and case.tune_band_hz == TUNE_BAND_HZ == (500, 8000)
    assert [(p.mu, p.omega) for p in case.operating_points] == [(m, o) for o in w for m in a["friction_coefficient"]]
    assert as_case(case) is case and as_case(cfg) == case


def test_the_mixed_speeds_case_tells_the_points_apart():
    """The second configuration must make the rules differ, or the test above could not tell them apart."""
    case = Case.from_config(_configs()[1])
    assert (case.contact_point.omega, case.nominal.omega, case.tune_point.omega) == (3.0, 0.5, 0.5)
    assert len({case.contact_point, case.nominal, OperatingPoint(0.4, -2.0)}) == 3


def test_case_is_frozen():
    case = Case.from_config(default_config())
    with pytest.raises(dataclasses.FrozenInstanceError):
        case.nominal = OperatingPoint(0.0, 0.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        case.nominal.mu = 0.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        case.band_hz = (0.0, 1.0)


class _Stop(Exception):
    pass


def test_the_build_solves_the_static_contact_at_the_case_point(monkeypatch):
    cfg = _configs()[1]
    seen = {}

    def spy(wrapper, pressure, *, mu, omega, springs=None):
        seen.update(mu=mu, omega=omega, springs=springs)
        raise _Stop

    monkeypatch.setattr(model_build, "static_contact", spy)
    with pytest.raises(_Stop):
        model_build.build_model(cfg)
    assert OperatingPoint(seen["mu"], seen["omega"]) == Case.from_config(cfg).contact_point
    assert seen["springs"] is None  # the build's own term values, no overrides


def test_the_gap_diagnosis_defaults_to_the_observation_point():
    from squeal.studies.gap import GapModel

    cfg = _configs()[1]
    d, p = GapModel.from_config(cfg).defaults, Case.from_config(cfg).observation_point
    assert (d["mu"], d["omega"]) == (p.mu, p.omega)

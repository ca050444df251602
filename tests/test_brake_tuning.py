"""Stiffness tuning to target bands, on a synthetic response with a known answer."""

import numpy as np

from squeal.studies.brake_tuning import BandTarget, band_report, tune_springs


def test_tuning_finds_the_stiffnesses_that_place_modes_in_bands():
    # two unstable modes whose frequencies depend on two stiffnesses: f1 = 2000 + 500 log10(k1/1e6),
    # f2 = 5000 + 400 log10(k2/1e7); targets 2500 (k1 = 1e7) and 5200 (k2 = 10^7.5)
    def solve(springs):
        return np.array([2000 + 500 * np.log10(springs["a"] / 1e6), 5000 + 400 * np.log10(springs["b"] / 1e7)])

    targets = [BandTarget(2500, 2500), BandTarget(5150, 5250)]
    res = tune_springs(solve, {"a": 1e6, "b": 1e7}, targets, samples=128)
    assert all(b["hit"] for b in res.bands) and not all(b["hit"] for b in res.default_bands)
    assert res.cost < res.default_cost
    assert abs(np.log10(res.springs["a"]) - 7.0) < 0.25  # within the 100 Hz hit tolerance (0.2 decade)


def test_band_report_distances():
    rep = band_report([1000.0, 3600.0], [BandTarget(3500, 3800), BandTarget(4300, 4300)])
    assert rep[0]["hit"] and rep[0]["distance_hz"] == 0
    assert not rep[1]["hit"] and rep[1]["distance_hz"] == 700 and rep[1]["nearest_unstable_hz"] == 3600

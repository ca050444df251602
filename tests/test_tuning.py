"""Disc tuning (paper step 2): recovery of known parameters from synthetic measurements."""

import dataclasses

import numpy as np

from squeal import AnnularPlate, InnerEdge
from squeal.measurements import read_measurements
from squeal.studies.tuning import fit_disc

PAPER = AnnularPlate(0.045, 0.133, 0.012, 1.2e11, 0.211, 7200.0)


def test_fit_recovers_known_edge_and_thickness(tmp_path):
    truth = dataclasses.replace(PAPER, edge=InnerEdge(3e9, 2e5), thickness=0.0125)
    modes = truth.modes(range(2), 6)
    rows = ["kind,frequency_hz,nodal_circles,nodal_diameters,label"]
    for k, l, f in zip(modes.k, modes.l, modes.frequency_hz):
        if l >= 0:
            rows.append(f"disc_mode,{f:.6f},{k},{l},({k};{l})")
    path = tmp_path / "disc.csv"
    path.write_text("\n".join(rows) + "\n")
    fit = fit_disc(PAPER, read_measurements(path), starts=2)
    # Frequencies are written with 1e-6 Hz: the fit must reproduce them almost exactly, and
    # the parameters to well under 1 % (they are identifiable from 14 modes with k = 0, 1).
    assert fit.rms < 1e-6
    assert abs(fit.values["thickness"] / 0.0125 - 1) < 1e-3
    assert abs(np.log10(fit.values["translational_stiffness"] / 3e9)) < 0.01
    assert abs(np.log10(fit.values["rotational_stiffness"] / 2e5)) < 0.01
    assert len(fit.rows) == 14 and not fit.at_bound

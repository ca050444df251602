"""Every disc model's modes satisfy the disc-mode contract squeal.disc.protocol.DiscModes."""

import numpy as np
import pytest

from squeal.core.coupling import couple, disc_kinds
from squeal.disc import (MODE_KINDS, AnnularPlate, CombinedModes, DiscModes, InPlaneDisc, MindlinPlate, PlateModes,
                         TopHatDisc)
from squeal.disc.protocol import check_disc_modes
from squeal.errors import ParameterError
from squeal.model.config import disc_from_config, validate

from toy import toy_stationary

PAPER = dict(inner_radius=0.045, outer_radius=0.133, thickness=0.012, youngs_modulus=1.2e11, poissons_ratio=0.211,
             density=7200.0)


def _models() -> dict:
    plate = AnnularPlate(**PAPER).modes(range(2), 3)
    inplane = InPlaneDisc(**PAPER).modes(range(2), 3)
    solid = TopHatDisc().modes(3, 6, element_size=0.006)
    return {
        "plate": plate,
        "mindlin": MindlinPlate(**PAPER).modes(range(2), 3),
        "inplane": inplane,
        "axisymmetric": solid,
        "combined": CombinedModes((plate, inplane)),
        "config axisymmetric + in-plane": disc_from_config(validate(
            {"disc": {"model": "axisymmetric", "in_plane_modes": True, "max_nodal_diameters": 3, "element_size": 0.006}},
            "test")),
    }


@pytest.fixture(scope="module")
def models():
    return _models()


@pytest.mark.parametrize("name", ["plate", "mindlin", "inplane", "axisymmetric", "combined", "config axisymmetric + in-plane"])
def test_every_disc_model_satisfies_the_protocol(models, name):
    m = models[name]
    assert isinstance(m, DiscModes)
    n = len(m)
    assert n > 0
    for attr in ("kind", "k", "l", "omega", "frequency_hz", "damping_ratio"):
        assert np.shape(getattr(m, attr)) == (n,), attr
    assert set(np.asarray(m.kind).tolist()) <= set(MODE_KINDS)
    assert np.issubdtype(np.asarray(m.k).dtype, np.integer) and np.issubdtype(np.asarray(m.l).dtype, np.integer)
    keys = list(zip(np.asarray(m.kind).tolist(), np.asarray(m.k).tolist(), np.asarray(m.l).tolist()))
    assert len(set(keys)) == n  # (kind, k, l) unique: the coupling pairs +l and -l by it
    for t, k, l in keys:  # every l != 0 has its -l partner of the same kind and order
        assert l == 0 or (t, k, -l) in keys
    np.testing.assert_allclose(m.frequency_hz, m.omega / (2 * np.pi), rtol=1e-15)
    assert np.all(m.omega >= 0) and len(m.labels()) == n
    S, U = m.surface_displacements(np.array([0.1, 0.12]), np.array([0.0, 1.0]), np.array([1.0, -1.0]))
    assert S.shape == U.shape == (2, n)
    sub = m.select(np.asarray(m.kind) == m.kind[0])
    assert isinstance(sub, DiscModes) and set(np.asarray(sub.kind).tolist()) == {m.kind[0]}
    assert disc_kinds(m) == np.asarray(m.kind).tolist()


def test_solid_k_is_the_order_within_its_kind(models):
    """No offset on k: within each (kind, l) family k runs 0, 1, ... upwards in frequency."""
    m = models["axisymmetric"]
    assert {"out_of_plane", "in_plane_radial", "in_plane_tangential"} <= set(m.kind)
    for t in MODE_KINDS:
        for l in np.unique(m.l):
            sel = (m.kind == t) & (m.l == l)
            assert np.array_equal(np.sort(m.k[sel]), np.arange(sel.sum()))
            assert np.all(np.diff(m.omega[sel][np.argsort(m.k[sel])]) >= 0)
    assert len(set(zip(m.k, m.l))) < len(m)  # (k, l) alone repeats over kinds: the kind is its own field


def test_the_coupling_labels_disc_dofs_by_kind(models):
    m = models["config axisymmetric + in-plane"]
    st = toy_stationary()
    brake = couple(st, m, damping=np.zeros((st.n, st.n)))
    disc = [lab for lab in brake.system.labels if lab.startswith("disc:")]
    assert len(disc) == len(m)
    tags = {"out_of_plane": "", "in_plane_radial": "ir", "in_plane_tangential": "it"}
    for t in MODE_KINDS:
        k = m.k[m.kind == t]
        assert k.min() == 0 and f"disc:{tags[t]}({k.min()},0)" in disc


def test_an_object_without_the_protocol_is_refused():
    plate = AnnularPlate(**PAPER).modes(range(1), 2)

    class NoKind:
        k, l, omega, frequency_hz, damping_ratio = plate.k, plate.l, plate.omega, plate.frequency_hz, plate.damping_ratio
        surface_displacements, labels, select = plate.surface_displacements, plate.labels, plate.select

        def __len__(self):
            return len(plate)

    with pytest.raises(ParameterError, match="is not a disc-mode set .*no kind"):
        check_disc_modes(NoKind())
    with pytest.raises(ParameterError, match=r"CombinedModes: part 1 \(NoKind\)"):
        CombinedModes((plate, NoKind()))


def test_a_repeated_label_or_unknown_kind_is_refused():
    plate = AnnularPlate(**PAPER).modes(range(1), 2)
    with pytest.raises(ParameterError, match=r"\(kind, k, l\)"):
        CombinedModes((plate, plate))
    twice = PlateModes(plate.plate, np.zeros(2, int), np.zeros(2, int), plate.beta[:2], plate.coefficients[:2])
    with pytest.raises(ParameterError, match=r"same label \('out_of_plane', 0, 0\)"):
        check_disc_modes(twice)
    solid = TopHatDisc().modes(1, 2, element_size=0.008)
    with pytest.raises(ParameterError, match="in_plane_radial"):
        type(solid)(solid.disc, solid.mesh, solid.l, solid.k, np.full(len(solid), "in_plane_radia"), solid.omega,
                    solid.amplitudes)

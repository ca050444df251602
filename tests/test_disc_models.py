"""Disc model selection in the configuration ([disc] model, in_plane_modes) and its use in the coupling."""

import numpy as np
import pytest

from squeal.model.config import default_config, disc_from_config, plate_from_config, validate
from squeal.core.coupling import couple
from squeal.core.eigen import spectrum
from squeal.errors import ConfigError

from toy import toy_stationary


def cfg(**disc):
    raw = {"disc": {"inner_edge": "clamped", "max_nodal_diameters": 4, **disc}}
    return validate(raw, "test")


def test_default_is_the_kirchhoff_plate():
    c = default_config()
    modes = disc_from_config(c)
    ref = plate_from_config(c).modes(nodal_circles=[0], max_nodal_diameters=9)
    np.testing.assert_array_equal(modes.omega, ref.omega)


def test_mindlin_is_below_kirchhoff_with_the_same_labels():
    plate, mindlin = disc_from_config(cfg()), disc_from_config(cfg(model="mindlin"))
    assert list(zip(plate.k, plate.l)) == list(zip(mindlin.k, mindlin.l))
    # shear and rotary inertia only soften: every Mindlin frequency lies below Kirchhoff's
    assert np.all(mindlin.omega < plate.omega)


@pytest.mark.parametrize("model", ["plate", "mindlin"])
def test_in_plane_modes_join_and_couple(model):
    modes = disc_from_config(cfg(model=model, in_plane_modes=True))
    kinds = set(np.asarray(modes.kind))
    assert "out_of_plane" in kinds and kinds & {"in_plane_radial", "in_plane_tangential"}
    st = toy_stationary()
    brake = couple(st, modes, damping=np.zeros((st.n, st.n)))
    assert any(":i" in lab for lab in brake.system.labels)  # in-plane disc DOFs are labelled by kind
    s = spectrum(brake.system.at(brake.system.point(0.0, 6.2)))
    # frictionless and undamped: no growth (rounding level; the bound)
    assert np.all(s.sigma <= 1e-9 * np.abs(s.eigenvalues))
    assert len(s) == brake.n


def test_axisymmetric_annulus_selects_kinds():
    out = disc_from_config(cfg(model="axisymmetric", element_size=0.006))
    assert set(np.asarray(out.kind)) == {"out_of_plane"}
    both = disc_from_config(cfg(model="axisymmetric", element_size=0.006, in_plane_modes=True))
    assert len(both) > len(out)
    # a 12 mm ring is a thick plate: the solid's out-of-plane modes sit below Kirchhoff's, near Mindlin's
    plate, mindlin = disc_from_config(cfg()), disc_from_config(cfg(model="mindlin"))
    for kk, ll, w in zip(out.k, out.l, out.omega):
        i = np.flatnonzero((plate.k == kk) & (plate.l == ll))
        if i.size:
            assert w < plate.omega[i[0]] * 1.005
            # Mindlin within 2 % of the solid here (the solid's mesh at 6 mm and the plate theory)
            assert abs(w / mindlin.omega[i[0]] - 1) < 0.02, (kk, ll)


def test_unknown_model_is_refused_with_the_nearest_name():
    with pytest.raises(ConfigError, match="did you mean 'mindlin'"):
        cfg(model="mindlen")


def test_compare_discs_pairs_moves_and_flags_in_plane(tmp_path):
    """The coarse brake with the plate and with plate + in-plane modes: every plate mode is found
    again (adding orthogonal in-plane disc modes perturbs, it does not remove), and the modes
    that appear carry in-plane energy."""
    from squeal.cli import main
    from squeal.studies.discs import compare_discs

    c = validate({"stationary": {"mesh": "coarse"}, "analysis": {"disc_speeds": [6.2]},
                  "disc": {"max_nodal_diameters": 4}}, "test")
    r = compare_discs(c, variants=(("plate", {}), ("plate+inplane", {"in_plane_modes": True})))
    ref, var = r.variants
    assert len(ref.unstable) > 0
    assert var.in_plane_disc_modes > 0
    moved = [i for i, j in enumerate(var.paired_with) if j >= 0]
    assert len(moved) >= len(ref.unstable) - 1
    for i in moved:
        a, b = ref.unstable[var.paired_with[i]], var.unstable[i]
        assert var.mac[i] >= 0.5 and abs(b.frequency_hz / a.frequency_hz - 1) < 0.15
    for i, j in enumerate(var.paired_with):
        if j < 0:
            assert var.unstable[i].in_plane_share > 0.01
    assert all(u.in_plane_share == 0.0 for u in ref.unstable)
    cfg_path = tmp_path / "c.toml"
    cfg_path.write_text('[stationary]\nmesh = "coarse"\n[analysis]\ndisc_speeds = [6.2]\n[disc]\nmax_nodal_diameters = 3\n')
    assert main(["discs", str(cfg_path), "--out", str(tmp_path), "--quiet", "--variants", "plate,mindlin"]) == 0
    assert (tmp_path / "discs.png").stat().st_size > 0 and (tmp_path / "discs.json").exists()
    assert main(["discs", "--variants", "plate,mindlen"]) == 2  # refused before any build


def test_top_hat_geometry_keys_reach_the_solid():
    """hat_radius and the hat keys build a top hat (not the plain annulus): the hat lowers the
    (0,1) mode below the plain annulus of the same ring clamped at its inner radius."""
    ring = dict(model="axisymmetric", inner_radius=0.084, element_size=0.006, max_nodal_diameters=1)
    hat = disc_from_config(cfg(**ring, hat_height=0.02, hat_radius=0.0841, inner_edge="elastic"))
    plain = disc_from_config(cfg(**ring))
    f = lambda m: m.omega[(m.k == 0) & (m.l == 1)][0]
    assert f(hat) < f(plain)

"""The `squeal disc` command, the configuration schema and the measurement reader."""

import json

import numpy as np
import pytest

from squeal.cli import main
from squeal.model.config import default_config, load_config, plate_from_config
from squeal.errors import ConfigError, MeasurementError
from squeal.measurements import read_measurements


def test_default_prints_the_19_paper_modes(capsys, tmp_path):
    out_json = tmp_path / "disc.json"
    assert main(["disc", "--json", str(out_json)]) == 0
    text = capsys.readouterr().out
    assert "19 modes" in text and "clamped" in text
    data = json.loads(out_json.read_text())
    ks = [m["k"] for m in data["modes"]]
    ls = sorted(m["l"] for m in data["modes"])
    assert ks == [0] * 19 and ls == list(range(-9, 10))
    # a +-l pair shares one frequency (axisymmetric disc)
    f = {m["l"]: m["frequency_hz"] for m in data["modes"]}
    assert all(abs(f[l] - f[-l]) < 1e-9 * f[l] for l in range(1, 10))


@pytest.mark.parametrize(
    "text, needle",
    [
        ("[disc]\nthicknes = 0.01\n", "did you mean 'thickness'"),
        ("[disk]\n", "did you mean [disc]"),
        ("[disc]\npoissons_ratio = 0.6\n", "poissons_ratio"),
        ("[disc]\nthickness = -1.0\n", "thickness"),
        ("[disc]\nthickness = 'thin'\n", "thickness"),
        ("[disc]\nthickness = nan\n", "thickness"),
        ("[disc]\ninner_edge = 'clampd'\n", "did you mean 'clamped'"),
        ("[disc]\ninner_radius = 0.2\n", "inner_radius"),
        ("[disc\n", "not valid TOML"),
    ],
)
def test_bad_configuration_one_line_exit_2(tmp_path, capsys, text, needle):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    out_json = tmp_path / "out.json"
    assert main(["disc", str(cfg), "--json", str(out_json)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("squeal: error:")
    assert needle.replace("did you mean [disc]", "did you mean 'disc'") in err or needle in err
    assert not out_json.exists() and not list(tmp_path.glob(".out.json*"))


def test_unknown_subcommand_is_one_line():
    assert main(["disck"]) == 2


def test_config_elastic_edge(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[disc]\ninner_edge = 'elastic'\ntranslational_stiffness = 1e8\nrotational_stiffness = 2e5\n")
    plate = plate_from_config(load_config(cfg))
    assert plate.edge.translational_stiffness == 1e8 and plate.edge.rotational_stiffness == 2e5
    assert plate_from_config(default_config()).edge.is_clamped


def _write(tmp_path, text):
    p = tmp_path / "m.csv"
    p.write_text(text)
    return p


def test_measurements_read_with_comments_and_unknown_columns(tmp_path):
    p = _write(tmp_path, "# rig test\nkind,frequency_hz,nodal_circles,nodal_diameters,uncertainty_hz,label,operator\n"
                         "disc_mode,738,0,1,2,\"(0,1)a\",jo\nsqueal,3450,,,20,loud,\n")
    m = read_measurements(p)
    assert len(m) == 2 and list(m.kind) == ["disc_mode", "squeal"]
    assert m.frequency_hz[1] == 3450 and np.isnan(m.nodal_circles[1]) and m.line.tolist() == [3, 4]
    assert m.extra["operator"] == ["jo", ""] and m.label[0] == "(0,1)a"


@pytest.mark.parametrize(
    "text, needle",
    [
        ("frequency_hz\n100\n", "no 'kind' column"),
        ("kind,frequency_hz\ndisk_mode,100\n", ":2: column 'kind': unknown kind 'disk_mode' (did you mean 'disc_mode'?)"),
        ("kind,frequency_hz\ndisc_mode,abc\n", ":2: column 'frequency_hz': 'abc' is not a number"),
        ("kind,frequency_hz\ndisc_mode,nan\n", ":2: column 'frequency_hz': 'nan' is not finite"),
        ("kind,frequency_hz\ndisc_mode,-5\n", ":2: column 'frequency_hz': -5 is negative"),
        ("kind,frequency_hz,nodal_diameters\ndisc_mode,5,1.5\n", "not a whole number"),
        ("kind,frequency_hz\n", "no data rows"),
    ],
)
def test_bad_measurements_name_file_line_column(tmp_path, text, needle):
    p = _write(tmp_path, text)
    with pytest.raises(MeasurementError) as err:
        read_measurements(p)
    assert str(p) in str(err.value) and needle in str(err.value)


def test_fit_cli_refuses_unlabelled_rows(tmp_path, capsys):
    p = _write(tmp_path, "kind,frequency_hz\ndisc_mode,900\n")
    assert main(["disc", "--fit", str(p)]) == 2
    assert "nodal_circles" in capsys.readouterr().err


def test_config_error_is_value_error():
    assert issubclass(ConfigError, ValueError) and issubclass(MeasurementError, ValueError)

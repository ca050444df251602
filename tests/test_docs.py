"""The README's code blocks and the files under examples/ run, so that they cannot go stale.

Python blocks are executed as written; TOML blocks are loaded as configurations (validation
only: nothing is built); every ``squeal ...`` command line of a shell block is parsed by the
CLI's own parser (not run: most are minutes long), so a renamed subcommand or option fails here.
Every configuration under examples/ is loaded and evaluated on fast settings, every
measurement CSV is read.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text(encoding="utf-8")
EXAMPLES = ROOT / "examples"


def _blocks(lang: str) -> list[tuple[int, str]]:
    """(line number, text) of every fenced block of *lang* in the README."""
    out = []
    for m in re.finditer(r"^```" + lang + r"[^\n]*\n(.*?)^```", README, flags=re.M | re.S):
        out.append((README.count("\n", 0, m.start()) + 1, m.group(1)))
    return out


def test_the_readme_has_blocks_of_each_kind():
    # the extraction itself can fail: an empty list would make the tests below vacuous
    assert len(_blocks("python")) >= 2 and len(_blocks("toml")) >= 2 and len(_blocks("sh")) >= 4


@pytest.mark.parametrize("line, code", _blocks("python"), ids=lambda v: str(v) if isinstance(v, int) else "")
def test_readme_python_block_runs(line, code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(code, f"README.md:{line}", "exec"), {"__name__": f"readme_{line}"})


@pytest.mark.parametrize("line, text", _blocks("toml"), ids=lambda v: str(v) if isinstance(v, int) else "")
def test_readme_toml_block_is_a_valid_configuration(line, text, tmp_path):
    import tomllib

    from squeal.model.config import load_config, validate
    from squeal.model.fe_brake import KEYS, PARAMETER_KEYS, TERM_KEYS
    from squeal.model.fe_config import FE_SCHEMA

    path = tmp_path / f"readme_{line}.toml"
    path.write_text(text, encoding="utf-8")
    if "[fe_brake" not in text:
        load_config(path)  # refuses unknown keys and values out of range
        return
    # an FE brake's block names matrix files that are not here: its keys are checked, the rest validated
    raw = tomllib.loads(text)
    fe = raw.pop("fe_brake")
    assert set(fe) <= set(KEYS), set(fe) - set(KEYS)
    for p in fe.get("parameters", {}).values():
        assert set(p) <= set(PARAMETER_KEYS), set(p) - set(PARAMETER_KEYS)
    for t in fe.get("terms", []):
        assert set(t) <= set(TERM_KEYS) and "matrix" in t and "file" in t, t
    validate(raw, str(path), FE_SCHEMA)


def _squeal_commands() -> list[tuple[int, list[str]]]:
    """Every concrete ``squeal ...`` command of the shell blocks (synopses with [...] left out)."""
    out = []
    for line, text in _blocks("sh"):
        for k, row in enumerate(text.splitlines()):
            for part in row.split("&&"):
                words = shlex.split(part, comments=True)
                if not words:
                    continue
                exe = Path(words[0]).name
                if exe != "squeal" or any(w.startswith("[") for w in words):
                    continue
                out.append((line + 1 + k, words[1:]))
    return out


def test_readme_commands_are_found():
    assert len(_squeal_commands()) >= 5


@pytest.mark.parametrize("line, argv", _squeal_commands(), ids=lambda v: str(v) if isinstance(v, int) else "")
def test_readme_command_parses(line, argv):
    from squeal.cli import build_parser

    try:
        build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse refuses an unknown subcommand or option with exit 2
        pytest.fail(f"README.md:{line}: 'squeal {' '.join(argv)}' is refused by the CLI (exit {exc.code})")


def test_every_example_is_covered():
    # a new file under examples/ must get a test here
    covered = {"tuned-reference.toml", "tophat-table1.toml", "paper_table1_fe.csv", "gap/table1_fe.csv",
               "gap/table4_squeal.csv", "tu-berlin-m0.toml", *TU_BERLIN_FILES}
    files = {p.relative_to(EXAMPLES).as_posix() for p in EXAMPLES.rglob("*") if p.is_file()}
    assert files == covered, sorted(files ^ covered)


#: The TU Berlin M0 brake's files (examples/tu-berlin-m0/): its licence, README and eight matrices.
TU_BERLIN_FILES = {f"tu-berlin-m0/{name}" for name in (
    "LICENSE", "README.md", "BMLL00.mat", "BDLL00.mat", "BYLL00.mat", "BDIWLL00.mat", "BHLL00.mat", "BKLL00.mat",
    "BKQLL00.mat", "BWLL00.mat")}


def test_tu_berlin_example_loads_every_matrix():
    """examples/tu-berlin-m0.toml imports its eight matrices (tests/test_fe_brake.py checks the numbers)."""
    from squeal.model.fe_brake import load_fe_brake

    brake = load_fe_brake(EXAMPLES / "tu-berlin-m0.toml")
    used = {t.file.relative_to(EXAMPLES).as_posix() for t in brake.terms}
    assert used == {f for f in TU_BERLIN_FILES if f.endswith(".mat")}
    assert brake.n == 4669
    licence = (EXAMPLES / "tu-berlin-m0" / "LICENSE").read_text(encoding="utf-8")
    assert "Redistributions of source code must retain the above copyright" in licence


def test_tuned_reference_example_runs_on_the_coarse_mesh():
    """Its stiffnesses are applied (checked against the built model); coarse mesh for speed."""
    from squeal.model.build import build_model, solve_point
    from squeal.model.config import load_config

    cfg = load_config(EXAMPLES / "tuned-reference.toml")
    cfg["stationary"]["mesh"] = "coarse"
    model = build_model(cfg)
    values = model.brake.system.nominal_values
    for name, v in cfg["springs"].items():
        if name in values:
            assert values[name] == pytest.approx(v, rel=1e-12)
    r = solve_point(model, model.point(cfg["analysis"]["friction_coefficient"][0], cfg["analysis"]["disc_speeds"][0]),
                    tuple(cfg["analysis"]["band_hz"]))
    assert len(r.spectrum) > 0


def test_tophat_example_gives_its_disc_modes():
    from squeal.model.config import disc_from_config, load_config

    modes = disc_from_config(load_config(EXAMPLES / "tophat-table1.toml"))
    f = modes.frequency_hz
    assert len(f) > 0 and (f > 0).all()


@pytest.mark.parametrize("name", ["paper_table1_fe.csv", "gap/table1_fe.csv", "gap/table4_squeal.csv"])
def test_measurement_examples_read(name):
    from squeal.measurements import read_measurements

    rows = read_measurements(EXAMPLES / name)
    assert len(rows) > 0


def test_table1_example_is_diagnosed_against_the_paper_plate(tmp_path):
    """`squeal diagnose examples/gap/table1_fe.csv` as the README runs it (disc-only: seconds)."""
    from squeal.cli import main

    out = tmp_path / "d.json"
    assert main(["diagnose", str(EXAMPLES / "gap" / "table1_fe.csv"), "--json", str(out)]) == 0
    assert out.stat().st_size > 0

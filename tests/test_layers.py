"""The import direction of the layers (docs/architecture.md): every module imports only from its own layer or below.

Every import counts, at the top of a module and inside functions. ``fmu/`` and ``transient/``
depend on ``squeal``; inside ``squeal`` only the top layer (the bench and the CLI) may import
them. A module missing from the table fails the test: a new module must be given its layer.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("squeal", "fmu", "transient")

#: (layer, module prefixes), lowest first. A prefix covers the module and everything under it.
LAYERS = (
    ("base", ("squeal.errors", "squeal.checks", "squeal.io", "squeal.textfile", "squeal.progress", "squeal.threads",
              "squeal.paper", "squeal.distributions", "squeal.measurements", "squeal.plots", "squeal.expression",
              "squeal.affine", "squeal.mode_solve")),
    ("parts", ("squeal.disc", "squeal.stationary")),
    ("face", ("squeal",)),  # the package's own face: squeal/__init__.py (disc models and errors)
    ("core", ("squeal.core",)),
    ("model", ("squeal.model",)),
    ("studies", ("squeal.studies",  # mode shapes: the fields, their pictures, their ParaView files
                  "squeal.studies.mode_shapes", "squeal.studies.mode_pictures", "squeal.studies.mode_files")),
    ("outside", ("fmu", "transient")),  # the FMU and the time-domain verifier, on top of the library
    ("top", ("squeal.bench", "squeal.cli", "squeal.cli.modes", "squeal.__main__")),  # __main__: `python -m squeal` runs the CLI
)


def _modules() -> dict[str, Path]:
    mods = {}
    for pkg in PACKAGES:
        for p in (ROOT / pkg).rglob("*.py"):
            parts = p.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            mods[".".join(parts)] = p
    return mods


def _layer(module: str) -> int:
    best, rank = -1, None
    for i, (_, prefixes) in enumerate(LAYERS):
        for pre in prefixes:
            if (module == pre or module.startswith(pre + ".")) and len(pre) > best:
                best, rank = len(pre), i
    assert rank is not None, f"{module} has no layer in tests/test_layers.py (and docs/architecture.md)"
    return rank


def _imports(mods: dict[str, Path], module: str) -> set[str]:
    """Project modules imported by *module* (a package's own __init__ seen from inside it is no dependency)."""
    path = mods[module]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = module.split(".") + (["_"] if path.name == "__init__.py" else [])
            prefix = ".".join(base[: len(base) - node.level]) if node.level else ""
            mod = ".".join(x for x in (prefix, node.module or "") if x)
            names = [mod] + [f"{mod}.{a.name}" for a in node.names]
        else:
            continue
        for n in names:
            while n and n not in mods:
                n = n.rpartition(".")[0]
            if n and n != module and not (module.startswith(n + ".") and mods[n].name == "__init__.py"):
                out.add(n)
    return out


def test_every_import_goes_down_the_layers():
    mods = _modules()
    bad = []
    for m in sorted(mods):
        for t in sorted(_imports(mods, m)):
            if _layer(t) > _layer(m):
                bad.append(f"{m} ({LAYERS[_layer(m)][0]}) imports {t} ({LAYERS[_layer(t)][0]})")
    assert not bad, "\n".join(bad)


def test_squeal_below_the_top_never_imports_fmu_or_transient():
    mods = _modules()
    bad = [f"{m} imports {t}" for m in mods if m.split(".")[0] == "squeal" and LAYERS[_layer(m)][0] != "top"
           for t in _imports(mods, m) if t.split(".")[0] in ("fmu", "transient")]
    assert not bad, bad


def test_no_import_cycle():
    mods = _modules()
    graph = {m: _imports(mods, m) for m in mods}
    state, stack, cycles = {}, [], []

    def visit(v):  # depth-first; a grey node met again closes a cycle
        state[v] = 1
        stack.append(v)
        for w in sorted(graph[v]):
            if state.get(w) == 1:
                cycles.append(stack[stack.index(w):] + [w])
            elif w not in state:
                visit(w)
        stack.pop()
        state[v] = 2

    for v in sorted(graph):
        if v not in state:
            visit(v)
    assert not cycles, "\n".join(" -> ".join(c) for c in cycles)


def test_the_layer_test_sees_imports_inside_functions(tmp_path):
    """The check would fail on an upward import hidden in a function (the test can fail)."""
    src = "def f():\n    from squeal.studies import gap\n"
    mods = {"squeal.core.x": tmp_path / "x.py", "squeal.studies.gap": tmp_path / "gap.py", "squeal.studies": tmp_path / "s.py"}
    (tmp_path / "x.py").write_text(src)
    found = _imports(mods, "squeal.core.x")
    assert "squeal.studies.gap" in found
    assert _layer("squeal.studies.gap") > _layer("squeal.core.x")

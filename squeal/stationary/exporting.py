"""Export of a stationary model in the layout that :mod:`squeal.stationary.importing` reads, with its TOML writer.

:func:`export_stationary` writes the matrices as Matrix Market (``symmetric`` storage when a
matrix is exactly symmetric, 17 significant digits, so a round trip is exact), the CSV tables
and a ``stationary.toml``; every file goes to a temporary name first and is renamed when all are
written. A reduced model's ``expansion`` and ``full_*`` fields are not written.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

from .formats.matrix_market import matrix_market_bytes
from .formats.tables import csv_text
from .model import StationaryModel

__all__ = ["export_stationary"]


def _toml_str(s: str) -> str:
    out = []
    for ch in s:
        if ch in ('"', "\\"):
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_float(x: float) -> str:
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    r = repr(x)
    return r if any(c in r for c in ".en") else r + ".0"


def export_stationary(model: StationaryModel, directory) -> Path:
    """Write *model* as Matrix Market files, CSV tables and a ``stationary.toml`` in *directory*.

    Files: ``M.mtx``, ``K.mtx``, ``K_<spring>.mtx`` per spring, ``C.mtx`` for damping kind
    ``"matrix"``, ``nodes.csv`` (``node,r,theta,z``), ``dofs.csv`` (``index,node,direction`` and
    ``component`` when the model has components), ``contacts.csv``, ``stationary.toml``. Every file
    is written under a temporary name and renamed when all are complete; ``stationary.toml`` last.
    Returns the path of ``stationary.toml``, which :func:`load_stationary_file` reads back.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    files: dict[str, bytes] = {}
    files["M.mtx"] = matrix_market_bytes(model.mass)
    files["K.mtx"] = matrix_market_bytes(model.K0)
    spring_files = {}
    used = {"M", "K", "C"}
    for s in model.springs:
        stem = "K_" + re.sub(r"[^A-Za-z0-9_.-]", "_", s.name)
        base, k = stem, 2
        while stem in used:
            stem, k = f"{base}_{k}", k + 1
        used.add(stem)
        spring_files[s.name] = stem + ".mtx"
        files[stem + ".mtx"] = matrix_market_bytes(s.matrix)
    d = model.damping
    if d.kind == "matrix":
        files["C.mtx"] = matrix_market_bytes(d.matrix)
    nd = model.nodes
    files["nodes.csv"] = csv_text(["node", "r", "theta", "z"], ([int(i), repr(float(r)), repr(float(t)), repr(float(z))] for i, r, t, z in zip(nd.ids, nd.r, nd.theta, nd.z))).encode()
    header = ["index", "node", "direction"] + (["component"] if model.dof_component is not None else [])
    rows = []
    for i in range(model.n):
        row = [i, int(model.dof_node[i]), model.dof_direction[i]]
        if model.dof_component is not None:
            row.append(model.dof_component[i])
        rows.append(row)
    files["dofs.csv"] = csv_text(header, rows).encode()
    c = model.contacts
    files["contacts.csv"] = csv_text(["node", "side", "pad"], ([int(a), int(b), p] for a, b, p in zip(c.nodes, c.side, c.pad))).encode()
    n_q = sum(d == "q" for d in model.dof_direction)
    lines = [
        "# Stationary model written by squeal.stationary.exporting.export_stationary",
        *([f"# Already reduced ({n_q} generalised coordinates): analyse it with [reduction] enabled = false"] if n_q else []),
        "[stationary]",
        'format = "matrix_market"',
        f"name = {_toml_str(model.name)}",
        'mass = "M.mtx"',
        'stiffness = "K.mtx"',
        'nodes = "nodes.csv"',
        'dofs = "dofs.csv"',
        'contacts = "contacts.csv"',
        "",
        "[stationary.damping]",
        f"kind = {_toml_str(d.kind)}",
        f"ratio = {_toml_float(d.ratio)}",
        f"alpha = {_toml_float(d.alpha)}",
        f"beta = {_toml_float(d.beta)}",
    ]
    if d.kind == "matrix":
        lines.append('matrix = "C.mtx"')
    for s in model.springs:
        lines += [
            "",
            f"[stationary.springs.{_toml_str(s.name)}]",
            f"matrix = {_toml_str(spring_files[s.name])}",
            f"value = {_toml_float(s.value)}",
            f"unit = {_toml_str(s.unit)}",
            f"description = {_toml_str(s.description)}",
        ]
    files["stationary.toml"] = ("\n".join(lines) + "\n").encode()

    tag = f".tmp-{os.getpid()}-{id(files):x}-"
    written = []
    try:
        for fname, data in files.items():
            tmp = directory / (tag + fname)
            with open(tmp, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            written.append((tmp, directory / fname))
        for tmp, final in written:
            if final.name != "stationary.toml":
                os.replace(tmp, final)
        for tmp, final in written:
            if final.name == "stationary.toml":
                os.replace(tmp, final)
    finally:
        for tmp, _ in written:
            if tmp.exists():
                tmp.unlink()
    return directory / "stationary.toml"

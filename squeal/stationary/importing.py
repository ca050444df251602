"""Import of a stationary model (pads, calliper, ...) as matrices from an FE code: the ``[stationary]`` table.

The layout is the one of ``docs/stationary-import.md``. A ``[stationary]`` TOML table
points at the files, relative to the folder of the configuration file::

    [stationary]
    format = "matrix_market"     # or "abaqus"; default "matrix_market"
    name = "calliper+pads"       # optional, the model's name
    mass = "M.mtx"               # required
    stiffness = "K.mtx"          # required: K0, everything but the named springs
    damping = "C.mtx"            # optional: a viscous damping matrix (kind "matrix") ...
    nodes = "nodes.csv"          # required
    dofs = "dofs.csv"            # required for Matrix Market (see "abaqus" below)
    contacts = "contacts.csv"    # required
    symmetry_tolerance = 1e-8    # optional: max |A - A^T| <= tol * max |A|

    [stationary.damping]         # ... or a damping table instead of the file name:
    kind = "modal"               # "modal" | "rayleigh" | "structural" | "matrix" | "none"
    ratio = 0.001                # alpha, beta for rayleigh; matrix = "C.mtx" for kind "matrix"

    [stationary.springs.brake_fluid]   # any number of named spring terms, K = K0 + sum k_j K_j
    matrix = "K_brake_fluid.mtx" # unit-stiffness matrix, same DOFs and format as K
    value = 1.0e6                # k_j, >= 0
    unit = "N/m"                 # optional, "N/m" (default), "N m/rad", "Pa" or "1" (a factor)
    description = "piston"       # optional

Without ``damping`` the model gets :class:`~squeal.stationary.model.Damping` ``()`` (modal, 0.1 %).

Files
-----
``M.mtx``, ``K.mtx``, ``C.mtx``, spring matrices
    Matrix Market, real or integer, n x n, coordinate or array, ``general`` or ``symmetric``
    storage (read by :func:`~squeal.stationary.formats.matrix_market.read_matrix_market`, a checked
    parser of its own: every token, the size line and the entry count).
``nodes.csv``
    Header ``node,r,theta,z`` (m, rad, m, cylindrical about the disc axis) or ``node,x,y,z`` (m,
    converted to cylindrical), optionally a ``component`` column.
``dofs.csv``
    Header ``index,node,direction`` and optionally ``component``: matrix row ``index`` (0-based,
    each exactly once) is the displacement of ``node`` in ``direction``: ``r``, ``theta``, ``z``
    or ``x``, ``y``, ``z``; ``q`` with node -1 for a generalised (modal) coordinate. A node given
    in ``x``/``y`` must have all three of ``x``, ``y``, ``z``; the importer rotates every matrix
    to r, theta, z per node (``u_xyz = T u_rtz``, ``A_rtz = T^T A T``). DOF components come from
    this column, else from the nodes' ``component`` column, else are left unset.
``contacts.csv``
    Header ``node,side,pad``: side +1 (pad above the disc) or -1 (below), pad a name.

Abaqus (``format = "abaqus"``)
------------------------------
The text files of a ``*MATRIX OUTPUT`` step (:mod:`squeal.stationary.formats.abaqus`). In
``FORMAT=MATRIX INPUT`` (5 columns with node and DOF labels) the DOF map is built from the
(node, DOF) pairs of the mass and stiffness files, so ``dofs`` is not given; ``dof_axes =
"cylindrical"`` says that DOFs 1, 2, 3 are r, theta, z (a cylindrical ``*TRANSFORM``), the
default ``"xyz"`` the global x, y, z. 3-column ``FORMAT=COORDINATE`` files need ``dofs``
(index = equation number - 1). ``nodes.csv`` and ``contacts.csv`` are as above.

Refusals (:class:`~squeal.errors.ConfigError` for the table and missing files,
:class:`~squeal.errors.ParameterError` for content; both are ``ValueError``) name the file and
the line or matrix row: unknown keys (with the nearest valid key), missing files, non-finite
entries, sizes that do not match, non-symmetric M, K, C or spring matrices beyond tolerance, M
not positive definite (one sparse factorisation, :func:`~squeal.stationary.linsolve.positive_definite`),
contact nodes missing from the DOF map or lacking one of r, theta, z, DOF nodes missing from
the node table, text that is not UTF-8 (a BOM is accepted), a Matrix Market file cut off or with
a malformed token (file and line), an entry beyond :data:`~squeal.checks.ENTRY_RATIO_LIMIT`
(1/eps) x the median diagonal of its matrix, a spring value beyond
:data:`~squeal.checks.STIFFNESS_RATIO_LIMIT` (1/sqrt(eps)) x the model's stiffness scale.
:func:`check_contacts_on_disc` checks the contact nodes against the configured disc.

:func:`~squeal.stationary.exporting.export_stationary` writes a model in this layout.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import scipy.sparse as sps

from ..errors import ConfigError, ParameterError, nearest
from ..textfile import read_text
from .formats.abaqus import DOF_AXES, abaqus_dof_map, abaqus_matrix, read_abaqus_matrix
from .formats.matrix_checks import RowLabels, check_entries, symmetrized
from .formats.matrix_market import read_matrix_market
from .formats.tables import read_contact_table, read_dof_table, read_node_table
from .linsolve import positive_definite
from .model import Damping, StationaryModel, spring
from .rotation import CARTESIAN, CYLINDRICAL, cylindrical_rotation

__all__ = [
    "load_stationary",
    "load_stationary_file",
    "check_contacts_on_disc",
    "FORMATS",
    "KEYS",
]

#: Keys of the ``[stationary]`` table.
KEYS = ("format", "name", "mass", "stiffness", "damping", "nodes", "dofs", "contacts", "springs", "symmetry_tolerance", "dof_axes")
#: Values of ``format``.
FORMATS = ("matrix_market", "abaqus")
SPRING_KEYS = ("matrix", "value", "unit", "description")
#: Units of a spring term's value: a stiffness, or (as the reference brake exports them) a modulus
#: times a per-Pa term ("Pa") and a factor on a term ("1").
SPRING_UNITS = ("N/m", "N m/rad", "Pa", "1")
DAMPING_KEYS = ("kind", "ratio", "alpha", "beta", "matrix")


def _file(base: Path, key: str, value) -> Path:
    if not isinstance(value, str) or not value:
        raise ConfigError(f"[stationary] {key}: expected a file name (string) but found {value!r}")
    path = Path(value)
    if not path.is_absolute():
        path = base / path
    if not path.is_file():
        raise ConfigError(f"[stationary] {key} = '{value}': file {path} not found")
    return path


def _check_keys(where: str, table: Mapping, valid) -> None:
    for k in table:
        if k not in valid:
            raise ConfigError(f"{where}: unknown key '{k}'{nearest(k, valid)}; valid keys: {list(valid)}")


def load_stationary(config_table: Mapping, base_dir, *, solver="auto", where: str | None = None) -> StationaryModel:
    """Build a :class:`StationaryModel` from a ``[stationary]`` table (see the module docstring).

    Parameters
    ----------
    config_table : mapping
        The contents of the ``[stationary]`` table.
    base_dir : path
        Folder that relative file names refer to (the configuration file's folder).
    solver : str or callable
        Factorisation used for the positive-definiteness check of M (see
        :mod:`squeal.stationary.linsolve`).
    where : str, optional
        The configuration file, for messages about the table's values.
    """
    source = where  # the configuration file (the name 'where' is the DOF map's below)
    if not isinstance(config_table, Mapping):
        raise ConfigError(f"[stationary] must be a table but found {type(config_table).__name__}")
    cfg = dict(config_table)
    base = Path(base_dir)
    _check_keys("[stationary]", cfg, KEYS)
    fmt = cfg.get("format", "matrix_market")
    if fmt not in FORMATS:
        raise ConfigError(f"[stationary] format = '{fmt}' is not one of {FORMATS}{nearest(str(fmt), FORMATS)}")
    for key in ("mass", "stiffness", "nodes", "contacts"):
        if key not in cfg:
            raise ConfigError(f"[stationary]: missing key '{key}'")
    tol = cfg.get("symmetry_tolerance", 1e-8)
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (0 <= tol < 1):
        raise ConfigError(f"[stationary] symmetry_tolerance must be a number in [0, 1) but found {tol!r}")
    axes = cfg.get("dof_axes", "xyz")
    if axes not in DOF_AXES:
        raise ConfigError(f"[stationary] dof_axes = '{axes}' is not one of {DOF_AXES}{nearest(str(axes), DOF_AXES)}")
    if "dof_axes" in cfg and fmt != "abaqus":
        raise ConfigError("[stationary] dof_axes applies to format = 'abaqus' only (dofs.csv names the directions)")
    name = cfg.get("name", "stationary")
    if not isinstance(name, str):
        raise ConfigError(f"[stationary] name must be a string but found {name!r}")

    # spring and damping tables: validate before reading anything large
    springs_cfg = cfg.get("springs", {})
    if not isinstance(springs_cfg, Mapping):
        raise ConfigError("[stationary] springs must be a table of tables: [stationary.springs.NAME]")
    for sname, s in springs_cfg.items():
        where = f"[stationary.springs.{sname}]"
        if not str(sname).isidentifier():
            raise ConfigError(f"{where}: the spring name must be an identifier ([A-Za-z_][A-Za-z0-9_]*): it names a "
                              f"parameter of the model (a coefficient, an FMU input, a propensity input)")
        if not isinstance(s, Mapping):
            raise ConfigError(f"{where} must be a table with keys {SPRING_KEYS}")
        _check_keys(where, s, SPRING_KEYS)
        for key in ("matrix", "value"):
            if key not in s:
                raise ConfigError(f"{where}: missing key '{key}'")
        if isinstance(s["value"], bool) or not isinstance(s["value"], (int, float)):
            raise ConfigError(f"{where} value must be a number (stiffness) but found {s['value']!r}")
        for key in ("unit", "description"):
            if key in s and not isinstance(s[key], str):
                raise ConfigError(f"{where} {key} must be a string but found {s[key]!r}")
        if s.get("unit", "N/m") not in SPRING_UNITS:
            raise ConfigError(f"{where} unit = '{s['unit']}' is not one of {SPRING_UNITS}{nearest(s['unit'], SPRING_UNITS)}")
    damping_cfg = cfg.get("damping")
    if isinstance(damping_cfg, Mapping):
        _check_keys("[stationary.damping]", damping_cfg, DAMPING_KEYS)
    elif damping_cfg is not None and not isinstance(damping_cfg, str):
        raise ConfigError(f"[stationary] damping must be a matrix file name or a table but found {damping_cfg!r}")

    files = {key: _file(base, key, cfg[key]) for key in ("mass", "stiffness", "nodes", "contacts")}
    spring_files = {sname: _file(base, f"springs.{sname}.matrix", s["matrix"]) for sname, s in springs_cfg.items()}
    damping_file = None
    if isinstance(damping_cfg, str):
        damping_file = _file(base, "damping", damping_cfg)
    elif isinstance(damping_cfg, Mapping) and "matrix" in damping_cfg:
        damping_file = _file(base, "damping.matrix", damping_cfg["matrix"])

    nodes, node_component, _ = read_node_table(files["nodes"])
    contacts, contact_lines = read_contact_table(files["contacts"])

    # ---- DOF map and matrices
    dof_component = None

    def dof_table():
        if "dofs" not in cfg:
            raise ConfigError("[stationary]: missing key 'dofs' (the DOF map of the matrices)")
        path = _file(base, "dofs", cfg["dofs"])
        node, direction, comp, lines = read_dof_table(path)
        text = [f"node {nd}, '{d}'" if d != "q" else "generalised coordinate" for nd, d in zip(node, direction)]
        return node, direction, comp, lines, path.name, text

    if fmt == "matrix_market":
        dof_node, dof_dir, dof_component, dof_line, where, text = dof_table()
        n = dof_node.size
        label = RowLabels(text=text)
        read = lambda path: read_matrix_market(path, n, label)  # noqa: E731
    else:
        parsed = {path: read_abaqus_matrix(path) for path in (files["mass"], files["stiffness"])}
        if {p["kind"] for p in parsed.values()} == {"labels"}:
            if "dofs" in cfg:
                raise ConfigError(
                    "[stationary] dofs: not used with 5-column Abaqus files (FORMAT=MATRIX INPUT), whose node and DOF labels define the DOF map"
                )
            dof_node, abq_dof, dof_dir, lookup = abaqus_dof_map(list(parsed.items()), axes)
            text = [f"node {a}, DOF {b}" for a, b in zip(dof_node, abq_dof)]
            where = f"{files['mass'].name}/{files['stiffness'].name}"
            dof_line = None
        else:
            if "dofs" not in cfg:
                raise ConfigError(
                    "[stationary]: 3-column Abaqus files (FORMAT=COORDINATE) carry no node labels; give 'dofs' (index = equation number - 1)"
                )
            dof_node, dof_dir, dof_component, dof_line, where, text = dof_table()
            lookup = None
        n = dof_node.size
        label = RowLabels(text=text)
        read = lambda path: abaqus_matrix(path, parsed[path] if path in parsed else read_abaqus_matrix(path), n, label, lookup)  # noqa: E731

    # DOF nodes must be in the node table; contact nodes need r, theta, z (or x, y, z) DOFs
    known = set(nodes.ids.tolist())
    for i, nd in enumerate(dof_node.tolist()):
        if nd >= 0 and nd not in known:
            at = f"{where} line {dof_line[i]}" if dof_line is not None else where
            raise ParameterError(f"{at}: node {nd} is not in {files['nodes'].name}")
    have = {}
    for nd, d in zip(dof_node.tolist(), dof_dir):
        have.setdefault(nd, set()).add(d)
    for nd, lineno in zip(contacts.nodes.tolist(), contact_lines):
        if nd not in known:
            raise ParameterError(f"{files['contacts'].name} line {lineno}: contact node {nd} is not in {files['nodes'].name}")
        if nd not in have:
            raise ParameterError(f"{files['contacts'].name} line {lineno}: contact node {nd} has no DOFs in the DOF map ({where})")
        got = have[nd]
        need = CARTESIAN if ("x" in got or "y" in got) else CYLINDRICAL
        for d in need:
            if d not in got:
                raise ParameterError(f"{files['contacts'].name} line {lineno}: contact node {nd} has no '{d}' DOF in the DOF map ({where}); it needs all of {need}")
    T, directions = cylindrical_rotation(dof_node, dof_dir, nodes, where=where, lines=dof_line)
    rotate = any(d in ("x", "y") for d in dof_dir)

    def load(path: Path, what: str) -> sps.csr_matrix:
        A = read(path)
        if A.shape != (n, n):
            raise ParameterError(f"{path.name}: {what} is {A.shape[0]} x {A.shape[1]} but the model has {n} DOFs")
        A = symmetrized(path, A, float(tol), label)
        check_entries(path, A, label, what)
        if rotate:
            A = (T.T @ A @ T).tocsr()
            A = ((A + A.T) * 0.5).tocsr()
        A.eliminate_zeros()
        return A

    M = load(files["mass"], "M")
    K = load(files["stiffness"], "K")
    ok, row, detail = positive_definite(M, solver=solver)
    if not ok:
        at = f" at {label(row)}" if row is not None else ""
        raise ParameterError(f"{files['mass'].name}: the mass matrix is not positive definite{at}: {detail} (a DOF without mass, a constrained DOF or a wrong sign)")

    springs = []
    for sname, s in springs_cfg.items():
        Kj = load(spring_files[sname], f"spring '{sname}'")
        springs.append(spring(str(sname), float(s["value"]), Kj, s.get("unit", "N/m"), s.get("description", "")))

    if damping_cfg is None:
        damping = Damping()
    elif isinstance(damping_cfg, str):
        damping = Damping(kind="matrix", matrix=load(damping_file, "C"))
    else:
        kw = {k: v for k, v in damping_cfg.items() if k != "matrix"}
        for k in ("ratio", "alpha", "beta"):
            if k in kw and (isinstance(kw[k], bool) or not isinstance(kw[k], (int, float))):
                raise ConfigError(f"[stationary.damping] {k} must be a number but found {kw[k]!r}")
        if damping_file is not None:
            kw["matrix"] = load(damping_file, "C")
            kw.setdefault("kind", "matrix")
        damping = Damping(**kw)

    if dof_component is None and node_component is not None:
        dof_component = tuple("modal" if nd < 0 else node_component[nd] for nd in dof_node.tolist())
    model = StationaryModel(
        mass=M,
        stiffness=K,
        parameters=tuple(springs),
        damping=damping,
        nodes=nodes,
        dof_node=dof_node,
        dof_direction=directions,
        contacts=contacts,
        dof_component=tuple(dof_component) if dof_component is not None else None,
        name=name,
    )
    model.check_spring_values(f"{source}: [stationary.springs]" if source else "[stationary.springs]")
    return model


def check_contacts_on_disc(model: StationaryModel, inner_radius: float, outer_radius: float, thickness: float,
                           where: str = "contacts") -> None:
    """Refuse contact nodes that are not on the disc's friction surfaces.

    A contact node must lie on the annulus ``inner_radius <= r <= outer_radius`` (to 1e-9 of the
    outer radius: the disc's mode shapes exist there only) and within half a disc thickness of
    its surface ``z = side h / 2`` (a node farther off is on no friction surface, or is given the
    wrong side; FE meshes of pads pressed on a disc put their contact faces there to the mesh
    tolerance). *where* names the contacts file for the message.
    """
    r, _ = model.contact_coordinates()
    z = model.nodes.z[model.nodes.index(model.contacts.nodes)]
    slack = 1e-9 * outer_radius
    off = np.flatnonzero((r < inner_radius - slack) | (r > outer_radius + slack))
    if off.size:
        k = int(off[0])
        raise ParameterError(f"{where}: contact node {int(model.contacts.nodes[k])} at r = {r[k]:.6g} m is off the disc's friction ring "
                             f"[disc] inner_radius..outer_radius = {inner_radius:g}..{outer_radius:g} m")
    surface = model.contacts.side * 0.5 * thickness
    off = np.flatnonzero(np.abs(z - surface) > 0.5 * thickness)
    if off.size:
        k = int(off[0])
        raise ParameterError(
            f"{where}: contact node {int(model.contacts.nodes[k])} (side {int(model.contacts.side[k]):+d}) at z = {z[k]:.6g} m is "
            f"{abs(z[k] - surface[k]):.3g} m from its friction surface z = {surface[k]:g} m (side x [disc] thickness / 2); "
            f"allowed: within half the thickness, {0.5 * thickness:g} m")


def load_stationary_file(path, *, solver="auto") -> StationaryModel:
    """Read the ``[stationary]`` table of the TOML file *path* and :func:`load_stationary` it."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"configuration file {path} not found")
    try:
        doc = tomllib.loads(read_text(path, path.name, ConfigError, "configuration"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path.name}: not valid TOML ({exc})") from None
    if "stationary" not in doc:
        raise ConfigError(f"{path.name}: no [stationary] table{nearest('stationary', doc) if doc else ''}")
    return load_stationary(doc["stationary"], path.parent, solver=solver, where=str(path))

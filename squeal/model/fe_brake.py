"""Import of a complete finite-element brake: a parametric quadratic eigenproblem from matrix terms (``[fe_brake]``).

A brake exported from an FE code (disc, pads and calliper in one mesh, friction linearised into
the matrices, speed-dependent terms kept apart) is the quadratic eigenproblem

    P(lambda; p) x = (lambda^2 M(p) + lambda D(p) + K(p)) x = 0,     lambda in rad/s,

with each of M, D, K a sum of matrix terms times coefficient expressions in named parameters p
(:class:`~squeal.affine.AffineOperator`; D is the ``C`` of :class:`~squeal.core.parametric.ParametricSystem`).
A TOML file declares it (paths relative to the TOML file's folder; ``docs/fe-brake-import.md``
describes every key and how to export the matrices)::

    [fe_brake]
    name = "TU Berlin M0"            # optional
    description = "..."              # optional
    format = "mat"                   # optional default of the terms' format (see below)
    symmetry_tolerance = 1e-8        # optional: max |A -+ A^T| <= tol * max |A| for the pattern checks

    [fe_brake.constants]             # optional: named constants (numbers or expressions in earlier ones)
    Omega_ref = 1.0                  # rad/s; `pi` is built in
    f_ref = 1600.0                   # Hz

    [fe_brake.parameters.Omega]      # every parameter a coefficient names
    unit = "rad/s"                   # required; Omega (the disc speed) must be rad/s
    nominal = "4 * pi"               # required: a number or an expression in the constants
    range = ["2 * pi", "8 * pi"]     # optional [lower, upper] (inclusive); default unbounded
    description = "disc speed"       # optional

    [[fe_brake.terms]]
    matrix = "K"                     # M, D (or C: the same, the velocity matrix) or K
    file = "tu-berlin-m0/BWLL00.mat"
    format = "mat"                   # mat | matrix_market | abaqus; default: "mat" for *.mat, else matrix_market
    variable = "BWLL"                # .mat only: the variable (default: the only matrix in the file)
    coefficient = "(Omega / Omega_ref)**2 - 1"   # default "1"
    name = "KGeo"                    # optional, for messages and reports (default: variable or file stem)
    pattern = "symmetric"            # optional, checked: symmetric | skew-symmetric | general
    description = "geometric stiffness"          # optional

    [fe_brake.output]                # optional, for mode-shape output
    nodes = "nodes.csv"              # node,x,y,z or node,r,theta,z (docs/stationary-import.md)
    dofs = "dofs.csv"                # index,node,direction[,component]

The names ``mu`` (friction coefficient, unit 1, range within [0, inf)) and ``Omega`` (disc
speed, rad/s) are those of the operating point (:class:`~squeal.core.parametric.OperatingPoint`):
declared here they give the model's nominal value and range; the other declared parameters become
the :class:`~squeal.core.parametric.ParametricSystem`'s parameters. A model without a friction
coefficient simply does not use ``mu``.

Matrix files
------------
``mat``
    MATLAB ``.mat`` (v4, v6, v7; not v7.3/HDF5) read by :func:`scipy.io.loadmat`: a real 2-D
    sparse or dense array.
``matrix_market``
    Matrix Market (real, coordinate or array, general or symmetric storage), squeal's checked
    reader :func:`~squeal.stationary.formats.matrix_market.read_matrix_market`.
``abaqus``
    The text files of ``*MATRIX OUTPUT`` (:mod:`squeal.stationary.formats.abaqus`). 5-column
    files (``FORMAT=MATRIX INPUT``, node and DOF labels; translations 1-3 only) define the DOF
    order themselves (sorted by node, then DOF, over all terms' files), so every term must then be
    such a file and ``output.dofs`` is not given; 3-column files (``FORMAT=COORDINATE``) are
    indexed by equation number. A triangle is mirrored; a term declared ``pattern =
    "general"`` or ``"skew-symmetric"`` is read as the full matrix, as Abaqus writes an unsymmetric one.

The terms are kept as read: sparse (CSR) and unchanged (not symmetrised), so the nominal model is
exactly the one in the files.

Refusals (:class:`~squeal.errors.ConfigError` for the TOML, :class:`~squeal.errors.ParameterError`
for matrix content; both ``ValueError``) name the file, the term (``[[fe_brake.terms]] #k``, from
1) and the reason: unknown keys (with the nearest valid key), a missing file (with its path), a
``.mat`` file with several matrices and no ``variable`` (listing them), matrices of different
sizes, non-finite entries, a declared pattern the matrix does not have, a malformed coefficient or
one naming an undeclared parameter (with the nearest declared name), a coefficient that is not
finite at the nominal values or at an end of a parameter's range (each parameter moved alone),
a nominal value outside its range, and M at the nominal values not symmetric positive definite.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sps

from ..affine import AffineOperator, Parameter, find_parameter
from ..core.parametric import MU, OMEGA, RESERVED, OperatingPoint, ParametricSystem
from ..errors import ConfigError, ParameterError, nearest
from ..expression import FUNCTIONS, Expression, ExpressionError
from ..stationary.formats.tables import read_node_table
from ..stationary.linsolve import positive_definite
from ..stationary.model import Nodes
from ..textfile import read_text
from .fe_matrices import FORMATS, PATTERNS, SYMMETRY_TOLERANCE, DofTable, MatrixFile, deviations, matrix_pattern, \
    pattern_text, read_matrices

__all__ = ["FEBrake", "MatrixTerm", "load_fe_brake", "fe_brake_from_table", "KEYS", "PARAMETER_KEYS", "TERM_KEYS",
           "OUTPUT_KEYS", "MATRICES", "CONSTANTS"]

#: Keys of the ``[fe_brake]`` table.
KEYS = ("name", "description", "format", "symmetry_tolerance", "constants", "parameters", "terms", "output")
#: Keys of a ``[fe_brake.parameters.NAME]`` table.
PARAMETER_KEYS = ("unit", "nominal", "range", "description")
#: Keys of a ``[[fe_brake.terms]]`` entry.
TERM_KEYS = ("matrix", "file", "format", "variable", "coefficient", "name", "pattern", "description")
#: Keys of ``[fe_brake.output]``.
OUTPUT_KEYS = ("nodes", "dofs")
#: Values of a term's ``matrix`` and the operator they add to (D and C are the same: the velocity matrix).
MATRICES = {"M": "M", "D": "C", "C": "C", "K": "K"}
#: Constants every coefficient may use.
CONSTANTS = {"pi": math.pi}


@dataclass(frozen=True)
class MatrixTerm:
    """One imported term: which operator it adds to, its coefficient and where it came from.

    Attributes
    ----------
    matrix : str
        ``"M"``, ``"C"`` (the D of the TOML) or ``"K"``.
    name : str
        The term's name (TOML ``name``, else the ``.mat`` variable or the file stem).
    file : Path
        The matrix file.
    coefficient : Expression
        theta(p), constants substituted.
    pattern : str
        The matrix's pattern as found (:func:`matrix_pattern`): symmetric, skew-symmetric or general.
    nnz : int
        Stored entries of the matrix.
    description : str
    """

    matrix: str
    name: str
    file: Path
    coefficient: Expression
    pattern: str
    nnz: int
    description: str = ""


@dataclass(frozen=True, eq=False)
class FEBrake:
    """An imported finite-element brake: its parametric QEP and what was declared about it.

    Attributes
    ----------
    name : str
    source : Path
        The TOML file (or the folder the table's paths were relative to).
    system : ParametricSystem
        M, C (= D), K as affine operators of the sparse terms; its ``parameters`` are the declared
        ones other than ``mu`` and ``Omega``.
    parameters : tuple of Parameter
        Every declared parameter, ``mu`` and ``Omega`` included (nominal value, unit, range).
    constants : tuple of (str, float)
        The named constants (``pi`` included), as substituted into the coefficients.
    terms : tuple of MatrixTerm
        In file order.
    nodes : Nodes or None
        Node coordinates (``output.nodes``).
    dofs : DofTable or None
        The DOF table (``output.dofs``, or the node/DOF labels of 5-column Abaqus files).
    description : str
    """

    name: str
    source: Path
    system: ParametricSystem
    parameters: tuple[Parameter, ...]
    constants: tuple[tuple[str, float], ...]
    terms: tuple[MatrixTerm, ...]
    nodes: Nodes | None = None
    dofs: DofTable | None = None
    description: str = ""

    @property
    def n(self) -> int:
        """Number of DOFs."""
        return self.system.n

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    @property
    def nominal_values(self) -> dict[str, float]:
        """{name: nominal value} of every declared parameter (``mu`` and ``Omega`` included)."""
        return {p.name: p.value for p in self.parameters}

    def parameter(self, name: str) -> Parameter:
        return find_parameter(self.parameters, name, self.name, "declared")

    def point(self, values: Mapping[str, float] | None = None) -> OperatingPoint:
        """The operating point at the nominal values, with those of *values* replaced (range-checked).

        ``mu`` and ``Omega`` default to their nominal values when declared, else to 0.
        """
        full = self.nominal_values
        for name, v in (values or {}).items():
            full[name] = self.parameter(name).check(v)
        mu, omega = full.pop(MU.name, 0.0), full.pop(OMEGA.name, 0.0)
        return self.system.point(mu, omega, full)

    def matrices(self, values: Mapping[str, float] | None = None) -> tuple:
        """(M, D, K) as sparse matrices at :meth:`point` (*values*)."""
        return self.system.matrices(self.point(values))


# ---------------------------------------------------------------------------------------------- the TOML


def load_fe_brake(path, *, other_sections=("analysis", "reduction", "propensity")) -> FEBrake:
    """Read the TOML file *path* and import the brake its ``[fe_brake]`` table describes.

    Parameters
    ----------
    path : path
        The TOML file; matrix and table paths in it are relative to its folder.
    other_sections : iterable of str
        Further top-level tables the caller reads itself (e.g. ``analysis``); any other is refused.

    Returns
    -------
    FEBrake
    """
    p = Path(path)
    text = read_text(p, error=ConfigError, what="configuration")
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML: {exc}") from None
    valid = ("fe_brake", *other_sections)
    for section in raw:
        if section not in valid:
            raise ConfigError(f"{p}: unknown section [{section}]{nearest(section, valid)}; valid: {list(valid)}")
    if "fe_brake" not in raw:
        raise ConfigError(f"{p}: no [fe_brake] table")
    return fe_brake_from_table(raw["fe_brake"], p.resolve().parent, where=str(p), source=p)


def fe_brake_from_table(table: Mapping, base_dir, *, where: str = "[fe_brake]", source=None) -> FEBrake:
    """Import the brake of a parsed ``[fe_brake]`` *table* (see the module docstring).

    Parameters
    ----------
    table : mapping
        The ``[fe_brake]`` table.
    base_dir : path
        Folder that relative file names are relative to.
    where : str
        Names the table in messages (e.g. the TOML file's path).
    source : path, optional
        Recorded as :attr:`FEBrake.source` (default *base_dir*).
    """
    base = Path(base_dir)
    if not isinstance(table, Mapping):
        raise ConfigError(f"{where}: 'fe_brake' must be a table [fe_brake]")
    _check_keys(f"{where}: [fe_brake]", table, KEYS)
    name = _text(where, "name", table.get("name", "fe_brake"))
    description = _text(where, "description", table.get("description", ""))
    tol = table.get("symmetry_tolerance", SYMMETRY_TOLERANCE)
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not 0 <= tol < 1:
        raise ConfigError(f"{where}: [fe_brake] symmetry_tolerance must be a number in [0, 1) but found {tol!r}")
    default_format = table.get("format")
    if default_format is not None and default_format not in FORMATS:
        raise ConfigError(f"{where}: [fe_brake] format = {default_format!r} is not one of {list(FORMATS)}"
                          f"{nearest(str(default_format), FORMATS)}")
    constants = _constants(where, _table(where, table, "constants"))
    parameters = _parameters(where, _table(where, table, "parameters"), constants)
    specs = _term_specs(where, table.get("terms"), base, default_format, constants, parameters)
    output = _table(where, table, "output")
    _check_keys(f"{where}: [fe_brake.output]", output, OUTPUT_KEYS)
    files = {k: _file(base, f"{where}: [fe_brake.output] {k}", output[k]) for k in OUTPUT_KEYS if k in output}

    matrices, labels, dofs = read_matrices(
        [MatrixFile(s["path"], s["format"], _term(k, s), s["variable"], s["pattern"] in ("general", "skew-symmetric"))
         for k, s in enumerate(specs, start=1)], files.get("dofs"), where)
    terms = []
    for k, (spec, A) in enumerate(zip(specs, matrices), start=1):
        sym, skew = deviations(A)
        pattern = matrix_pattern(A, tol)
        declared = spec["pattern"]
        if (declared == "symmetric" and sym > tol) or (declared == "skew-symmetric" and skew > tol):
            raise ParameterError(f"{where}: {_term(k, spec)}: declared pattern = '{declared}' but the matrix is {pattern} "
                                 f"({pattern_text(A, tol)})")
        terms.append(MatrixTerm(spec["matrix"], spec["name"], spec["path"], spec["coefficient"], pattern, int(A.nnz),
                                spec["description"]))
    _check_coefficients(where, specs, parameters)

    ops = {key: AffineOperator(tuple(A for A, s in zip(matrices, specs) if s["matrix"] == key),
                               tuple(s["coefficient"] for s in specs if s["matrix"] == key)) for key in ("M", "C", "K")}
    system = ParametricSystem(tuple(labels), ops["M"], ops["C"], ops["K"],
                              tuple(p for p in parameters if p.name not in RESERVED))
    brake = FEBrake(name, Path(source) if source is not None else base, system, parameters,
                    tuple(constants.items()), tuple(terms), None, dofs, description)
    _check_mass(where, brake, specs, tol)
    if "nodes" in files:
        brake = _with_nodes(where, brake, files["nodes"])
    return brake


# ---------------------------------------------------------------------------------------------- keys and values


def _check_keys(where: str, table: Mapping, valid) -> None:
    for k in table:
        if k not in valid:
            raise ConfigError(f"{where}: unknown key '{k}'{nearest(k, valid)}; valid keys: {list(valid)}")


def _table(where: str, table: Mapping, key: str) -> Mapping:
    value = table.get(key, {})
    if not isinstance(value, Mapping):
        raise ConfigError(f"{where}: [fe_brake] {key} must be a table [fe_brake.{key}] but found {value!r}")
    return value


def _text(where: str, key: str, value) -> str:
    if not isinstance(value, str):
        raise ConfigError(f"{where}: {key} must be a string but found {value!r}")
    return value


def _file(base: Path, where: str, value) -> Path:
    if not isinstance(value, str) or not value:
        raise ConfigError(f"{where}: expected a file name (string) but found {value!r}")
    path = Path(value)
    if not path.is_absolute():
        path = base / path
    if not path.is_file():
        raise ConfigError(f"{where} = '{value}': file {path} not found")
    return path


def _value(where: str, value, constants: Mapping[str, float]) -> float:
    """A real number: a TOML number or an expression in the constants (``"4 * pi"``)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ConfigError(f"{where}: expected a number or an expression in the constants but found {value!r}")
    if isinstance(value, str):
        try:
            e = Expression(value, parameters=(), constants=constants)
        except ExpressionError as exc:
            raise ConfigError(f"{where}: {exc}") from None
        value = e.value
    if isinstance(value, complex) or not math.isfinite(value):
        raise ConfigError(f"{where}: expected a finite real number but found {value!r}")
    return float(value)


def _constants(where: str, table: Mapping) -> dict[str, float]:
    out = dict(CONSTANTS)
    for name, value in table.items():
        at = f"{where}: [fe_brake.constants] {name}"
        if name in CONSTANTS:
            raise ConfigError(f"{at}: '{name}' is built in ({CONSTANTS[name]!r}); remove it")
        if not name.isidentifier() or name in FUNCTIONS or name in RESERVED:
            raise ConfigError(f"{at}: a constant's name must be an identifier other than {sorted(FUNCTIONS)} and {list(RESERVED)}")
        out[name] = _value(at, value, out)
    return out


def _parameters(where: str, table: Mapping, constants: Mapping[str, float]) -> tuple[Parameter, ...]:
    out = []
    for name, spec in table.items():
        at = f"{where}: [fe_brake.parameters.{name}]"
        if not isinstance(spec, Mapping):
            raise ConfigError(f"{at}: must be a table with keys {list(PARAMETER_KEYS)}")
        _check_keys(at, spec, PARAMETER_KEYS)
        if not name.isidentifier() or name in FUNCTIONS:
            raise ConfigError(f"{at}: a parameter's name must be an identifier other than {sorted(FUNCTIONS)}")
        if name in constants:
            raise ConfigError(f"{at}: '{name}' is also a constant")
        for key in ("unit", "nominal"):
            if key not in spec:
                raise ConfigError(f"{at}: missing key '{key}'")
        unit = _text(f"{at} unit", "unit", spec["unit"])
        nominal = _value(f"{at} nominal", spec["nominal"], constants)
        lower, upper = -math.inf, math.inf
        if "range" in spec:
            rng = spec["range"]
            if not isinstance(rng, list) or len(rng) != 2:
                raise ConfigError(f"{at} range: expected [lower, upper] but found {rng!r}")
            lower, upper = (_value(f"{at} range", v, constants) for v in rng)
            if not lower <= upper:
                raise ConfigError(f"{at} range: lower {lower:g} > upper {upper:g}")
        if name == OMEGA.name and unit != OMEGA.unit:
            raise ConfigError(f"{at}: Omega is the disc speed in rad/s (the operating point's speed); unit must be 'rad/s' "
                              f"but found '{unit}'")
        if name == MU.name:
            if unit != MU.unit:
                raise ConfigError(f"{at}: mu is the friction coefficient; unit must be '1' but found '{unit}'")
            if "range" not in spec:
                lower = 0.0
            if lower < 0:
                raise ConfigError(f"{at} range: the friction coefficient mu must be >= 0 but the range starts at {lower:g}")
        if not lower <= nominal <= upper:
            raise ConfigError(f"{at}: nominal {nominal:g} {unit} is outside its range [{lower:g}, {upper:g}]")
        description = _text(f"{at} description", "description", spec.get("description", ""))
        out.append(Parameter(name, nominal, unit, description, lower, upper))
    return tuple(out)


def _term(k: int, spec: Mapping) -> str:
    """Names term *k* (from 1) in messages."""
    return f"[[fe_brake.terms]] #{k} ({spec['matrix_key']}, '{spec['file']}')"


def _term_specs(where: str, terms, base: Path, default_format, constants, parameters) -> list[dict]:
    if terms is None:
        raise ConfigError(f"{where}: [fe_brake] has no [[fe_brake.terms]] (the matrix terms of M, D, K)")
    if not isinstance(terms, list) or not all(isinstance(t, Mapping) for t in terms):
        raise ConfigError(f"{where}: [fe_brake] terms must be an array of tables [[fe_brake.terms]]")
    names = tuple(p.name for p in parameters)
    out = []
    for k, t in enumerate(terms, start=1):
        at = f"{where}: [[fe_brake.terms]] #{k}"
        _check_keys(at, t, TERM_KEYS)
        for key in ("matrix", "file"):
            if key not in t:
                raise ConfigError(f"{at}: missing key '{key}'")
        mkey = t["matrix"]
        if mkey not in MATRICES:
            raise ConfigError(f"{at}: matrix = {mkey!r} is not one of {list(MATRICES)}{nearest(str(mkey), MATRICES)}")
        if not isinstance(t["file"], str):
            raise ConfigError(f"{at}: file must be a file name (string) but found {t['file']!r}")
        spec = dict(matrix_key=mkey, matrix=MATRICES[mkey], file=t["file"])
        at = f"{where}: {_term(k, spec)}"
        spec["path"] = _file(base, f"{at} file", t["file"])
        fmt = t.get("format", default_format or ("mat" if spec["path"].suffix.lower() == ".mat" else "matrix_market"))
        if fmt not in FORMATS:
            raise ConfigError(f"{at}: format = {fmt!r} is not one of {list(FORMATS)}{nearest(str(fmt), FORMATS)}")
        spec["format"] = fmt
        variable = t.get("variable")
        if variable is not None and (fmt != "mat" or not isinstance(variable, str)):
            raise ConfigError(f"{at}: variable (a string) applies to format = 'mat' only; found {variable!r} with format '{fmt}'")
        spec["variable"] = variable
        pattern = t.get("pattern")
        if pattern is not None and pattern not in PATTERNS:
            raise ConfigError(f"{at}: pattern = {pattern!r} is not one of {list(PATTERNS)}{nearest(str(pattern), PATTERNS)}")
        spec["pattern"] = pattern
        coefficient = t.get("coefficient", "1")
        if isinstance(coefficient, bool) or not isinstance(coefficient, (str, int, float)):
            raise ConfigError(f"{at}: coefficient must be an expression (string) or a number but found {coefficient!r}")
        try:
            spec["coefficient"] = Expression(coefficient, parameters=names, constants=constants)
        except ExpressionError as exc:
            raise ConfigError(f"{at}: {exc}") from None
        spec["name"] = _text(f"{at} name", "name", t.get("name", variable or spec["path"].stem))
        spec["description"] = _text(f"{at} description", "description", t.get("description", ""))
        out.append(spec)
    if not any(s["matrix"] == "M" for s in out):
        raise ConfigError(f"{where}: no term with matrix = 'M' (the mass matrix is required)")
    return out


# ---------------------------------------------------------------------------------------------- checks


def _check_coefficients(where: str, specs: list[dict], parameters: tuple[Parameter, ...]) -> None:
    """Every coefficient finite at the nominal values and at each finite range end (one parameter moved at a time).

    This catches, e.g., ``Omega_ref / Omega`` with a range that includes Omega = 0; a coefficient
    of M must be real there as well.
    """
    nominal = {p.name: p.value for p in parameters}
    points = [("the nominal values", None, nominal)]
    for p in parameters:
        for end in (p.lower, p.upper):
            if math.isfinite(end) and end != p.value:
                points.append((f"{p.name} = {end:g} (its range end)", p.name, {**nominal, p.name: end}))
    for k, s in enumerate(specs, start=1):
        c = s["coefficient"]
        for at, moved, values in points:
            if moved is not None and moved not in c.parameters:
                continue
            try:
                v = c(values)
            except ExpressionError as exc:
                raise ConfigError(f"{where}: {_term(k, s)}: coefficient '{c}' cannot be evaluated at {at}: {exc}") from None
            if not np.isfinite(v) or (s["matrix"] == "M" and isinstance(v, complex) and v.imag != 0):
                raise ConfigError(f"{where}: {_term(k, s)}: coefficient '{c}' is {v} at {at}; "
                                  f"expected a finite {'real ' if s['matrix'] == 'M' else ''}number")


def _check_mass(where: str, brake: FEBrake, specs: list[dict], tol: float) -> None:
    """Refuse M at the nominal values unless it is symmetric (within *tol*) and positive definite.

    Positive definiteness is decided by one sparse factorisation
    (:func:`~squeal.stationary.linsolve.positive_definite`): a Cholesky factorisation (PARDISO) or
    an LDL^T by SuperLU in symmetric mode (a symmetric fill-reducing permutation P, no off-diagonal
    pivoting, which is checked). P M P^T = L D L^T is a congruence, so by Sylvester's law of inertia
    M is positive definite if and only if every pivot of D is positive; the check is exact up to
    the rounding of the factorisation (a matrix within eps * cond of singular may go either way).
    """
    M = brake.system.M.evaluate(brake.point().parameter_values(), brake.n)
    M = sps.csr_matrix(M)
    files = ", ".join(f"'{s['file']}'" for s in specs if s["matrix"] == "M")
    if np.iscomplexobj(M.data) and M.nnz and float(np.abs(M.data.imag).max()) > 0:
        raise ParameterError(f"{where}: M ({files}) is complex at the nominal values")
    M = sps.csr_matrix(M.real) if np.iscomplexobj(M.data) else M
    if matrix_pattern(M, tol) != "symmetric":
        raise ParameterError(f"{where}: M ({files}) is not symmetric at the nominal values ({pattern_text(M, tol)})")
    ok, row, detail = positive_definite(((M + M.T) * 0.5).tocsr())
    if not ok:
        label = f" at {brake.system.labels[row]} (row {row})" if row is not None else ""
        raise ParameterError(f"{where}: M ({files}) is not positive definite at the nominal values{label}: {detail} "
                             "(a DOF without mass, a constrained DOF left in, or a wrong sign or coefficient)")


def _with_nodes(where: str, brake: FEBrake, path: Path) -> FEBrake:
    """*brake* with the node table of *path*, whose nodes must include every DOF's node."""
    try:
        nodes, _, _ = read_node_table(path)
    except ParameterError as exc:
        raise ParameterError(f"{where}: [fe_brake.output] nodes: {exc}") from None
    if brake.dofs is None:
        raise ConfigError(f"{where}: [fe_brake.output] nodes needs a DOF table: give dofs (or 5-column Abaqus files)")
    known = set(nodes.ids.tolist())
    for i, nd in enumerate(brake.dofs.node.tolist()):
        if nd >= 0 and nd not in known:
            raise ParameterError(f"{where}: [fe_brake.output]: DOF {i} ({brake.system.labels[i]}) is at node {nd}, "
                                 f"which is not in {path.name}")
    return FEBrake(brake.name, brake.source, brake.system, brake.parameters, brake.constants, brake.terms, nodes,
                   brake.dofs, brake.description)

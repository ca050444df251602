"""The stationary model: pads, calliper, carrier, pins, piston as sparse M, K with named springs.

``K(p) = K0 + sum_j k_j K_j`` is an affine operator (:class:`~squeal.affine.AffineOperator`): every
interface spring is a term with the spring's name as its coefficient, so that a new stiffness
value changes K exactly without rebuilding anything (Eq. 11 with the spring terms of Table III
split out); the springs' values, units and meanings are :class:`~squeal.affine.Parameter`. The
same object holds a full finite-element model and its Craig-Bampton reduction (then some DOFs are
modal coordinates, direction ``"q"``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import scipy.sparse as sps

import scipy.sparse.linalg as spla

from ..affine import AffineOperator, Parameter
from ..checks import STIFFNESS_RATIO_LIMIT, nonnegative, square, stiffness_scale
from ..errors import ParameterError, nearest

__all__ = ["SpringTerm", "spring", "stiffness_terms", "Damping", "Nodes", "Contacts", "StationaryModel", "DIRECTIONS", "SPRING_UNITS"]

#: Units of spring-like parameters: stiffnesses, and factors on element moduli (a modulus in Pa, a factor 1).
SPRING_UNITS = ("N/m", "N m/rad", "Pa", "1")

#: DOF directions: cylindrical displacements about the disc axis, or a generalised coordinate.
DIRECTIONS = ("r", "theta", "z", "q")


def _csr(name: str, a, n: int | None = None) -> sps.csr_matrix:
    a = sps.csr_matrix(a, dtype=float)
    square(name, a, n)
    return a


def _check_symmetric(name: str, a: sps.csr_matrix, rtol: float = 1e-9) -> None:
    scale = abs(a).max() if a.nnz else 0.0
    diff = abs(a - a.T).max() if a.nnz else 0.0
    if diff > rtol * max(scale, 1e-300):
        raise ParameterError(f"{name} is not symmetric: max |A - A^T| = {diff:.3g} > {rtol:g} * max |A| = {rtol * scale:.3g}")


class SpringTerm(NamedTuple):
    """One named spring of a stationary model: its parameter and its term of the stiffness operator.

    A view (what :attr:`StationaryModel.springs` and :meth:`StationaryModel.spring` return, and
    what :func:`spring` makes for a constructor); the model keeps the operator and the parameters.
    """

    parameter: Parameter
    matrix: sps.csr_matrix

    @property
    def name(self) -> str:
        return self.parameter.name

    @property
    def value(self) -> float:
        return self.parameter.value

    @property
    def unit(self) -> str:
        return self.parameter.unit

    @property
    def description(self) -> str:
        return self.parameter.description


def spring(name: str, value: float, matrix, unit: str = "N/m", description: str = "") -> SpringTerm:
    """A named interface spring: its :class:`~squeal.affine.Parameter` and unit-stiffness matrix K_j.

    Parameters
    ----------
    name : str
        An identifier, e.g. ``"brake_fluid"``, ``"piston_backplate_z"``.
    value : float
        Stiffness in *unit* (N/m or N m/rad; Pa for a modulus, 1 for a factor), >= 0.
    matrix : sparse (n, n)
        K_j, the stiffness matrix of the spring at unit value (symmetric, positive semi-definite).
    unit : str
        One of :data:`SPRING_UNITS`.
    description : str
        What it connects.
    """
    value = nonnegative(f"spring '{name}'", value)
    if unit not in SPRING_UNITS:
        raise ParameterError(f"spring '{name}': unit '{unit}' is not one of {SPRING_UNITS}{nearest(unit, SPRING_UNITS)}")
    return SpringTerm(Parameter(name, value, unit, description, lower=0.0), _csr(f"spring '{name}' matrix", matrix))


def stiffness_terms(K0, springs=()) -> tuple[AffineOperator, tuple[Parameter, ...]]:
    """(``K0 + sum_j k_j K_j`` as an affine operator, the springs' parameters) from :class:`SpringTerm` s."""
    springs = tuple(springs)
    op = AffineOperator((_csr("stiffness", K0),) + tuple(m for _, m in springs), (1.0,) + tuple(p.name for p, _ in springs))
    return op, tuple(p for p, _ in springs)


@dataclass(frozen=True)
class Damping:
    """Damping of the stationary parts.

    kind : ``"modal"`` (ratio of every mode of the undamped model, formed as
    ``C = M Phi diag(2 xi omega) Phi^T M``), ``"rayleigh"`` (``C = alpha M + beta K``),
    ``"structural"`` (complex stiffness ``K (1 + i eta)`` with eta = 2 ratio) or ``"matrix"``
    (the given C). The paper uses 0.1 %.
    """

    kind: str = "modal"
    ratio: float = 0.001
    alpha: float = 0.0
    beta: float = 0.0
    matrix: sps.csr_matrix | None = None

    def __post_init__(self):
        kinds = ("modal", "rayleigh", "structural", "matrix", "none")
        if self.kind not in kinds:
            raise ParameterError(f"damping kind '{self.kind}' is not one of {kinds}{nearest(self.kind, kinds)}")
        object.__setattr__(self, "ratio", nonnegative("damping ratio", self.ratio))
        if self.kind == "matrix":
            if self.matrix is None:
                raise ParameterError("damping kind 'matrix' needs a matrix")
            object.__setattr__(self, "matrix", _csr("damping matrix", self.matrix))


@dataclass(frozen=True)
class Nodes:
    """Node table in cylindrical coordinates about the disc axis (m, rad, m)."""

    ids: np.ndarray
    r: np.ndarray
    theta: np.ndarray
    z: np.ndarray

    def __post_init__(self):
        ids = np.asarray(self.ids, dtype=int)
        object.__setattr__(self, "ids", ids)
        for name in ("r", "theta", "z"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != ids.shape:
                raise ParameterError(f"nodes.{name}: expected {ids.shape} but found {v.shape}")
            if not np.all(np.isfinite(v)):
                raise ParameterError(f"nodes.{name} has non-finite entries")
            object.__setattr__(self, name, v)
        if len(np.unique(ids)) != ids.size:
            raise ParameterError("nodes: node ids must be unique")

    def index(self, node_ids) -> np.ndarray:
        """Row positions of *node_ids* in this table."""
        order = np.argsort(self.ids)
        pos = np.searchsorted(self.ids, node_ids, sorter=order)
        pos = np.clip(pos, 0, self.ids.size - 1)
        found = self.ids[order[pos]] == np.asarray(node_ids)
        if not np.all(found):
            missing = np.asarray(node_ids)[~found]
            raise ParameterError(f"nodes: unknown node ids {missing[:5].tolist()}")
        return order[pos]


@dataclass(frozen=True)
class Contacts:
    """Contact nodes on the friction surfaces: side +1 (pad above the disc) or -1 (below), pad name."""

    nodes: np.ndarray
    side: np.ndarray
    pad: tuple[str, ...]

    def __post_init__(self):
        nodes = np.asarray(self.nodes, dtype=int)
        side = np.asarray(self.side, dtype=int)
        object.__setattr__(self, "nodes", nodes)
        object.__setattr__(self, "side", side)
        object.__setattr__(self, "pad", tuple(self.pad))
        if side.shape != nodes.shape or len(self.pad) != nodes.size:
            raise ParameterError(f"contacts: expected {nodes.size} sides and pads but found {side.size} and {len(self.pad)}")
        if not np.all(np.isin(side, (-1, 1))):
            raise ParameterError("contacts: side must be +1 or -1")
        if len(np.unique(nodes)) != nodes.size:
            raise ParameterError("contacts: a node is listed twice")

    def __len__(self) -> int:
        return self.nodes.size

    def subset(self, mask) -> "Contacts":
        """The contacts where *mask* is true (e.g. those in contact after the static analysis)."""
        idx = np.arange(len(self))[mask]
        return Contacts(self.nodes[idx], self.side[idx], tuple(self.pad[i] for i in idx))


@dataclass(frozen=True)
class StationaryModel:
    """Sparse real symmetric stationary model with labelled DOFs and separate spring terms.

    Parameters
    ----------
    mass : sparse (n, n)
        M (kg), symmetric positive definite.
    stiffness : AffineOperator or sparse (n, n)
        K(p) = K0 + sum_j k_j K_j (N/m): the constant term K0 (coefficient 1) and one term per
        named spring with the spring's name as its coefficient (:func:`stiffness_terms`); a sparse
        matrix is K0 alone.
    parameters : tuple of Parameter, or of SpringTerm
        The springs: nominal value, unit, description. Given as :class:`SpringTerm` s (made by
        :func:`spring`), the stiffness operator is built from the constant part of *stiffness*
        (K0) and their matrices (:func:`stiffness_terms`).
    damping : Damping
    nodes : Nodes
    dof_node : ndarray of int, (n,)
        Node id of each DOF, -1 for a generalised (modal) coordinate.
    dof_direction : tuple of str, (n,)
        ``"r"``, ``"theta"``, ``"z"`` or ``"q"``.
    contacts : Contacts
    dof_component : tuple of str, (n,)
        Component of each DOF (``"pad_inboard"``, ``"calliper"``, ...; ``"modal"`` for q).
    expansion : sparse or ndarray (n_full, n), optional
        For a reduced model: the Craig-Bampton basis back to the full DOFs, so that energy
        shares per component can be evaluated on the full mesh.
    full_dof_component : tuple of str, optional
        Component of each full DOF (with *expansion*).
    full_mass, full_stiffness : sparse, optional
        The full M and K0 (with *expansion*), for energy shares.
    full_springs : tuple of (str, sparse), optional
        Element terms among the springs (e.g. ``friction_layer_factor``, ``pad_modulus``: the
        high-rank terms a reduction projects) on the full DOFs at unit value (with *expansion*),
        so that their strain energy is split by component instead of counted as an interface.
    full_dof_node : ndarray of int, optional
        Node id of each full DOF (with *expansion*; -1 for a generalised coordinate), so that an
        expanded vector can be drawn on the nodes (mode shapes).
    full_dof_direction : tuple of str, optional
        Direction of each full DOF (with *expansion*).
    """

    mass: sps.csr_matrix
    stiffness: AffineOperator
    parameters: tuple[Parameter, ...]
    damping: Damping
    nodes: Nodes
    dof_node: np.ndarray
    dof_direction: tuple[str, ...]
    contacts: Contacts
    dof_component: tuple[str, ...] | None = None
    expansion: object | None = None
    full_dof_component: tuple[str, ...] | None = None
    full_mass: sps.csr_matrix | None = None
    full_stiffness: sps.csr_matrix | None = None
    full_springs: tuple = ()
    name: str = "stationary"
    full_dof_node: np.ndarray | None = None
    full_dof_direction: tuple[str, ...] | None = None
    _dof_lookup: dict = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        M = _csr("mass", self.mass)
        n = M.shape[0]
        _check_symmetric("mass", M)
        object.__setattr__(self, "mass", M)
        op = self.stiffness if isinstance(self.stiffness, AffineOperator) else AffineOperator.single(self.stiffness)
        params = tuple(self.parameters)
        if any(isinstance(p, SpringTerm) for p in params):
            if not all(isinstance(p, SpringTerm) for p in params):
                raise ParameterError("parameters: give either Parameters (with a stiffness operator) or SpringTerms")
            constant = [A for c, A in op if c.is_constant]
            if len(constant) != 1:
                raise ParameterError("the stationary stiffness needs exactly one constant term K0")
            op, params = stiffness_terms(constant[0], params)
        names = [p.name for p in params]
        if len(set(names)) != len(names):
            raise ParameterError(f"springs: duplicate names in {names}")
        op = op.map(lambda A: _csr("stiffness term", A, n))
        for c, A in op:
            if not (c.is_constant or c.text in names):
                raise ParameterError(f"stiffness term '{c}': a stationary stiffness term is K0 (coefficient 1) or a "
                                     f"spring's unit term (coefficient: its name, one of {names})")
            _check_symmetric("stiffness" if c.is_constant else f"spring '{c}' matrix", A)
        if [c.value for c in op.coefficients if c.is_constant] != [1.0]:
            raise ParameterError("the stationary stiffness needs exactly one constant term K0, with coefficient 1")
        for name in names:
            if sum(1 for c in op.coefficients if c.text == name) != 1:
                raise ParameterError(f"spring '{name}' needs exactly one stiffness term with coefficient '{name}'")
        object.__setattr__(self, "stiffness", op)
        object.__setattr__(self, "parameters", params)
        dof_node = np.asarray(self.dof_node, dtype=int)
        if dof_node.shape != (n,):
            raise ParameterError(f"dof_node: expected ({n},) but found {dof_node.shape}")
        object.__setattr__(self, "dof_node", dof_node)
        dirs = tuple(self.dof_direction)
        if len(dirs) != n:
            raise ParameterError(f"dof_direction: expected {n} entries but found {len(dirs)}")
        bad = sorted(set(dirs) - set(DIRECTIONS))
        if bad:
            raise ParameterError(f"dof_direction: unknown direction '{bad[0]}'{nearest(bad[0], DIRECTIONS)}")
        object.__setattr__(self, "dof_direction", dirs)
        if self.dof_component is not None:
            comp = tuple(self.dof_component)
            if len(comp) != n:
                raise ParameterError(f"dof_component: expected {n} entries but found {len(comp)}")
            object.__setattr__(self, "dof_component", comp)
        if self.damping.kind == "matrix":
            square("damping matrix", self.damping.matrix, n)
        if (self.full_dof_node is None) != (self.full_dof_direction is None):
            raise ParameterError("full_dof_node and full_dof_direction: give both or neither")
        if self.full_dof_node is not None:
            full_node, full_dirs = np.asarray(self.full_dof_node, dtype=int), tuple(self.full_dof_direction)
            if full_node.ndim != 1 or len(full_dirs) != full_node.size:
                raise ParameterError(f"full_dof_direction: expected {full_node.size} entries but found {len(full_dirs)}")
            if self.expansion is not None and self.expansion.shape[0] != full_node.size:
                raise ParameterError(f"full_dof_node: expected {self.expansion.shape[0]} entries (the expansion's rows) "
                                     f"but found {full_node.size}")
            object.__setattr__(self, "full_dof_node", full_node)
            object.__setattr__(self, "full_dof_direction", full_dirs)
        lookup = {(int(nd), d): i for i, (nd, d) in enumerate(zip(dof_node, dirs)) if nd >= 0}
        object.__setattr__(self, "_dof_lookup", lookup)
        if len(self.contacts) == 0:
            raise ParameterError("contacts: the contact set is empty")
        for nd in self.contacts.nodes:
            for d in ("r", "theta", "z"):
                if (int(nd), d) not in lookup:
                    raise ParameterError(f"contact node {int(nd)} has no '{d}' DOF in the DOF map")
        self.nodes.index(self.contacts.nodes)

    # ------------------------------------------------------------------ structure
    @property
    def n(self) -> int:
        """Number of DOFs."""
        return self.mass.shape[0]

    def dof(self, node: int, direction: str) -> int:
        """Row index of the DOF of *node* in *direction*."""
        try:
            return self._dof_lookup[(int(node), direction)]
        except KeyError:
            raise ParameterError(f"no DOF for node {node} in direction '{direction}'") from None

    def contact_dofs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Indices of the r, theta and z DOFs of the contact nodes (u_p, v_p, w_p), in contact order."""
        return tuple(np.array([self.dof(nd, d) for nd in self.contacts.nodes], dtype=int) for d in ("r", "theta", "z"))

    def contact_coordinates(self) -> tuple[np.ndarray, np.ndarray]:
        """(r_i, theta_i) of the contact nodes (m, rad)."""
        idx = self.nodes.index(self.contacts.nodes)
        return self.nodes.r[idx], self.nodes.theta[idx]

    @property
    def spring_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    @property
    def K0(self) -> sps.csr_matrix:
        """The constant part of K (everything except the named springs), N/m."""
        return next(A for c, A in self.stiffness if c.is_constant)

    def spring(self, name: str) -> SpringTerm:
        """The spring *name* (its parameter: value, unit, description; and its matrix K_j)."""
        for p in self.parameters:
            if p.name == name:
                return SpringTerm(p, self.stiffness.component(name))
        raise ParameterError(f"unknown stiffness '{name}'{nearest(name, self.spring_names)}; valid: {list(self.spring_names)}")

    def spring_matrix(self, name: str) -> sps.csr_matrix:
        """K_j: the unit-stiffness matrix of the spring *name*."""
        self.spring(name)
        return self.stiffness.component(name)

    @property
    def springs(self) -> tuple[SpringTerm, ...]:
        """(Parameter, K_j) of every named spring, in order."""
        return tuple(SpringTerm(p, self.stiffness.component(p.name)) for p in self.parameters)

    @property
    def spring_values(self) -> dict[str, float]:
        return {p.name: p.value for p in self.parameters}

    # ------------------------------------------------------------------ matrices
    def stiffness_matrix(self, values: Mapping[str, float] | None = None) -> sps.csr_matrix:
        """K = K0 + sum_j k_j K_j (N/m), with spring values from *values* or the model's own."""
        values = dict(values or {})
        for name in values:
            self.spring(name)
        w = {p.name: nonnegative(f"stiffness '{p.name}'", values.get(p.name, p.value)) for p in self.parameters}
        K = self.K0
        for p, A in self.springs:
            if w[p.name]:
                K = K + w[p.name] * A
        return K.tocsr()

    def check_spring_values(self, where: str = "stationary model", values: Mapping[str, float] | None = None) -> None:
        """Refuse a spring whose term ``k_j K_j`` exceeds :data:`~squeal.checks.STIFFNESS_RATIO_LIMIT`
        (1/sqrt(eps)) times the model's stiffness scale (the median positive diagonal of K0, N/m).

        Beyond it the spring is rigid to better than sqrt(eps) and only adds rounding error: the
        assembled problem loses its meaning (a spring of 1e300 N/m leaves no mode in the band).
        *where* names the file and key for the message.
        """
        scale = stiffness_scale(self.K0)
        if scale == 0.0:
            return
        values = dict(values or {})
        for s, A in self.springs:
            k = float(values.get(s.name, s.value))
            top = k * (float(abs(A).max()) if A.nnz else 0.0)
            if top > STIFFNESS_RATIO_LIMIT * scale:
                raise ParameterError(
                    f"{where}: spring '{s.name}' = {k:g} {s.unit} gives stiffness entries {top:.3g}, above {STIFFNESS_RATIO_LIMIT:.3g} "
                    f"(1/sqrt(eps)) x the model's stiffness scale {scale:.3g} N/m (median diagonal of K0): rigid to 1e-8 already, "
                    f"a stiffer spring only adds rounding error; use at most {STIFFNESS_RATIO_LIMIT * scale / (top / k):.3g} {s.unit}")

    def check_held(self, where: str = "stationary model") -> None:
        """Refuse a stiffness that leaves a motion free while the contact nodes rest on the disc.

        The coupling ties the contact z DOFs to the disc; every other motion must be held by K
        (K0 plus the springs at their values): K with the contact z DOFs removed must be positive
        definite. One sparse symmetric elimination; a pivot below its backward error
        ``(n + 1) eps max diag`` is zero to working precision (a rigid-body mode).
        """
        K = self.stiffness_matrix()
        keep = np.ones(self.n, dtype=bool)
        keep[self.contact_dofs()[2]] = False
        idx = np.flatnonzero(keep)
        if idx.size == 0:
            return
        A = sps.csc_matrix(K[idx][:, idx])
        d = A.diagonal()
        top = float(np.max(np.abs(d))) if d.size else 0.0
        tol = (idx.size + 1) * np.finfo(float).eps * top
        hint = ("a free-floating part (no spring to ground, no support in r or theta): hold it by a spring "
                "([stationary.springs.NAME] with a matrix to ground) or fix it in the FE model")

        def dof(i: int) -> str:
            j = int(idx[i])
            nd, dr = int(self.dof_node[j]), self.dof_direction[j]
            return f"DOF {j} (node {nd}, '{dr}')" if nd >= 0 else f"DOF {j} (a generalised coordinate)"

        low = np.flatnonzero(~(d > tol))
        if low.size:
            raise ParameterError(f"{where}: the stiffness is singular: {dof(low[0])} has diagonal stiffness {d[low[0]]:.3g} "
                                 f"(the disc holds only the contact nodes' z): {hint}")
        try:
            lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
        except RuntimeError:
            raise ParameterError(f"{where}: the stiffness is singular (an exactly zero pivot; the disc holds only the contact "
                                 f"nodes' z): {hint}") from None
        piv = lu.U.diagonal()
        step = np.flatnonzero(~(piv > tol))
        if step.size or not np.array_equal(lu.perm_r, lu.perm_c):
            at = f" at {dof(int(np.flatnonzero(lu.perm_c == step[0])[0]))}" if step.size else ""
            raise ParameterError(
                f"{where}: the stiffness is singular or not positive semi-definite{at} (elimination pivot "
                f"{piv[step[0]] if step.size else float('nan'):.3g} <= (n+1) eps max diag = {tol:.3g}; the disc holds only the "
                f"contact nodes' z): {hint}")

    def with_springs(self, **values: float) -> "StationaryModel":
        """A copy with new spring values (N/m or N m/rad), nothing re-assembled."""
        for name in values:
            self.spring(name)
        params = tuple(dataclasses.replace(p, value=values.get(p.name, p.value)) for p in self.parameters)
        return dataclasses.replace(self, parameters=params)

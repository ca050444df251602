"""Static sliding contact of the pads on a rigid disc (paper section 5, step 7).

The pads are pressed onto the two disc surfaces (rigid, flat: ``z = +h/2`` for side +1,
``z = -h/2`` for side -1) while the disc slides under them. For contact node i with
compression ``N_i >= 0`` the disc exerts on the pad node

- the normal force ``p_i = s_i N_i`` (z direction),
- the friction force ``f_i = d mu_i N_i`` in the theta direction, ``d = sign(Omega)``: the
  disc drags the pads along its surface velocity (sliding is assumed throughout, as in the
  paper; ``Omega = 0`` means no sliding and no friction traction).

The unilateral conditions are ``gap_i = s_i w_i + g0_i >= 0``, ``N_i >= 0``, ``N_i gap_i = 0``
(``g0`` the initial gaps, zero when the pads touch). They are solved by the primal-dual active
set method (a semismooth Newton method for the complementarity function
``min(N, c gap)``): for a trial active set A the normal displacements of A are prescribed
(``gap = 0``), the others carry no force; one sparse linear solve gives the displacements and,
from the equilibrium rows of the prescribed DOFs, the forces ``N_A``; nodes in tension leave A,
penetrating nodes enter it; this stops when A repeats (usually after a few iterations) with
all conditions met exactly. The friction coupling ``v``-rows ``+= -d mu s (w-row)`` makes the
reduced matrix non-symmetric but keeps its sparsity pattern.

For the reference brake (:func:`static_contact`) the load is the line pressure on the piston
bottom and, reversed, on the bore bottom of the housing; the brake-fluid and guide-pin-z springs
are set to zero for the static problem (:data:`STATIC_SPRINGS`: the pressure is prescribed, the
floating calliper slides on its pins), so each pad carries exactly ``p pi R_p^2``. Cost: a few
active-set iterations of one sparse LU each.

Friction-layer moduli from the pressure
---------------------------------------
The paper sets the friction-layer Young's moduli element by element from the contact
pressure. :func:`layer_factors` applies a law ``factor = law(pressure)`` (a callable on an
array of element pressures in Pa; default :func:`constant_law`, i.e. no dependence) to the
mean nodal pressure of each layer element's face on the disc, and
:func:`rebuild_with_layer_law` rebuilds the reference brake with those per-element factors
(the global ``friction_layer_factor`` term stays on top). :func:`power_law` is an example law.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as sla

from ..checks import finite, nonnegative, positive
from ..errors import ParameterError
from .model import StationaryModel

__all__ = [
    "ContactResult",
    "pad_preload",
    "solve_contact",
    "static_contact",
    "STATIC_SPRINGS",
    "constant_law",
    "power_law",
    "layer_element_pressure",
    "layer_factors",
    "rebuild_with_layer_law",
]

#: Spring values used for the static analysis of the reference brake: the line pressure is
#: prescribed (the fluid column carries it, its stiffness is a dynamic property) and the
#: floating calliper slides on its pins.
STATIC_SPRINGS = {"brake_fluid": 0.0, "guide_pin_z": 0.0}


def pad_preload(stationary, line_pressure: float, piston_area: float, contact_mask=None, *,
                error: type = ParameterError) -> np.ndarray:
    """Static compression per active contact node (N): ``p A`` shared equally by each pad's nodes.

    Bad input raises *error* (callers outside squeal raise their own kind, e.g. the transient
    module's ``TransientError``).
    """
    p = float(line_pressure)
    a = float(piston_area)
    if not (np.isfinite(p) and p > 0 and np.isfinite(a) and a > 0):
        raise error(f"line pressure and piston area must be finite and > 0 but found {p}, {a}")
    nc = len(stationary.contacts)
    mask = np.ones(nc, dtype=bool) if contact_mask is None else np.asarray(contact_mask, dtype=bool)
    pads = np.array(stationary.contacts.pad, dtype=object)[mask]
    out = np.empty(pads.size)
    for name in set(pads):
        sel = pads == name
        out[sel] = p * a / sel.sum()
    return out


@dataclass(frozen=True)
class ContactResult:
    """Solution of the static contact problem, per contact node in the order of ``model.contacts``.

    Attributes
    ----------
    displacement : (n,) static displacements of the model DOFs (m, cylindrical components).
    normal_force : (nc,) compression N_i >= 0 (N).
    z_force : (nc,) ``s_i N_i``, the z-force of the disc on the pad node (N).
    friction_force : (nc,) ``d mu_i N_i``, the theta-force of the disc on the pad node (N).
    gap : (nc,) ``s_i w_i + g0_i >= 0`` (m); zero where in contact.
    in_contact : (nc,) bool, the final active set; ``model.contacts.subset(in_contact)`` keeps the
        nodes for the dynamic coupling.
    areas : (nc,) nodal areas (m^2) or None; pressure : N_i / A_i (Pa) or None.
    pads : (nc,) pad names; iterations : active-set iterations.
    """

    displacement: np.ndarray
    normal_force: np.ndarray
    z_force: np.ndarray
    friction_force: np.ndarray
    gap: np.ndarray
    in_contact: np.ndarray
    areas: np.ndarray | None
    pressure: np.ndarray | None
    pads: tuple
    iterations: int

    @property
    def contact_area(self) -> float:
        """Sum of the nodal areas of the nodes in contact (m^2)."""
        if self.areas is None:
            raise ParameterError("contact area: no nodal areas were given to the solver")
        return float(self.areas[self.in_contact].sum())

    @property
    def nominal_area(self) -> float:
        """Sum of all contact nodal areas (m^2)."""
        if self.areas is None:
            raise ParameterError("nominal area: no nodal areas were given to the solver")
        return float(self.areas.sum())

    def _pad(self, pad: str) -> np.ndarray:
        sel = np.array([p == pad for p in self.pads])
        if not sel.any():
            raise ParameterError(f"unknown pad '{pad}'; pads: {sorted(set(self.pads))}")
        return sel

    def pad_force(self, pad: str) -> float:
        """Total normal force on one pad (N)."""
        return float(self.normal_force[self._pad(pad)].sum())

    def pad_contact_area(self, pad: str) -> float:
        """Contact area of one pad (m^2)."""
        sel = self._pad(pad) & self.in_contact
        if self.areas is None:
            raise ParameterError("contact area: no nodal areas were given to the solver")
        return float(self.areas[sel].sum())


def _per_node(name, value, nc) -> np.ndarray:
    v = np.asarray(value, dtype=float)
    if v.ndim == 0:
        v = np.full(nc, float(v))
    if v.shape != (nc,):
        raise ParameterError(f"{name}: expected a number or ({nc},) values but found shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ParameterError(f"{name} has non-finite entries")
    return v


def _factor(A: sps.csc_matrix):
    """LU of the (nearly symmetric) reduced stiffness: symmetric-mode SuperLU, general fallback."""
    try:
        lu = sla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
        return lu
    except RuntimeError:
        try:
            return sla.splu(A)
        except RuntimeError:
            raise ParameterError("static contact: the stiffness is singular for this contact set (a body is free: "
                                 "all its contact nodes lifted off, or the model has a mechanism)") from None


def solve_contact(
    model: StationaryModel,
    load,
    mu=0.0,
    omega: float = 1.0,
    *,
    springs: Mapping[str, float] | None = None,
    gap=None,
    areas=None,
    active=None,
    max_iter: int = 100,
    solver=None,
) -> ContactResult:
    """Unilateral sliding contact of the model's contact nodes on a rigid disc.

    Parameters
    ----------
    model : the stationary model; its contacts are the candidate nodes.
    load : (n,) external nodal forces (N) on the model DOFs.
    mu : friction coefficient (>= 0), one value or one per contact node.
    omega : the disc speed (rad/s); only its sign matters (0: no friction traction).
    springs : spring values for K (``model.stiffness_matrix(springs)``).
    gap : initial gaps g0 (m), default 0 (touching).
    areas : nodal areas (m^2) for pressures and contact areas.
    active : initial active set (default: all nodes in contact).
    solver : optional ``solver(A)`` for the (non-symmetric when mu > 0) reduced stiffness,
        returning an object with ``solve(b)`` or a function ``b -> x`` (e.g.
        :func:`scipy.sparse.linalg.factorized`); default symmetric-mode SuperLU.
    """
    f = np.asarray(load, dtype=float)
    n = model.n
    if f.shape != (n,):
        raise ParameterError(f"contact load: expected ({n},) but found {f.shape}")
    if not np.all(np.isfinite(f)):
        raise ParameterError("contact load has non-finite entries")
    nc = len(model.contacts)
    mu = _per_node("friction coefficient", mu, nc)
    if np.any(mu < 0):
        raise ParameterError("friction coefficient must be >= 0 (the direction comes from the sign of omega)")
    d = float(np.sign(finite("omega", omega)))
    g0 = np.zeros(nc) if gap is None else _per_node("gap", gap, nc)
    if areas is not None:
        areas = _per_node("areas", areas, nc)
        if np.any(areas <= 0):
            raise ParameterError("contact areas must be > 0")
    K = model.stiffness_matrix(springs).tocsr()
    _, iv, iw = model.contact_dofs()
    s = model.contacts.side.astype(float)
    A = np.ones(nc, dtype=bool) if active is None else np.asarray(active, dtype=bool).copy()
    if A.shape != (nc,):
        raise ParameterError(f"initial active set: expected ({nc},) but found {A.shape}")
    c_scale = float(np.mean(K.diagonal()[iw]))
    fric = d * mu * s  # the v-row gets -fric * (w-row)
    seen = set()
    u = np.zeros(n)
    for it in range(1, max_iter + 1):
        wA = iw[A]
        presc = np.zeros(n, dtype=bool)
        presc[wA] = True
        free = np.nonzero(~presc)[0]
        u_p = -s[A] * g0[A]  # prescribed w of the active nodes
        # friction: v-row_i  <-  v-row_i - fric_i * w-row_i  for active i
        T = sps.identity(n, format="csr")
        if np.any(fric[A] != 0):
            T = T - sps.csr_matrix((fric[A], (iv[A], wA)), shape=(n, n))
        KT = (T @ K).tocsr()
        fT = T @ f
        Kff = KT[free][:, free].tocsc()
        rhs = fT[free] - KT[free][:, wA] @ u_p
        if solver is None:
            solve = _factor(Kff).solve
        else:
            fac = solver(Kff)
            solve = fac.solve if hasattr(fac, "solve") else fac
        uf = solve(rhs)
        res = Kff @ uf - rhs
        if np.linalg.norm(res) > 1e-8 * max(np.linalg.norm(rhs), 1e-300):
            uf = uf - solve(res)  # one step of iterative refinement
        u = np.zeros(n)
        u[free] = uf
        u[wA] = u_p
        Ku = K @ u
        N = np.zeros(nc)
        N[A] = s[A] * (Ku[wA] - f[wA])
        g = s * u[iw] + g0
        newA = (N - c_scale * g) > 0
        if np.array_equal(newA, A):
            break
        key = newA.tobytes()
        if key in seen:
            raise ParameterError("static contact: the active set cycles; try a smaller load step or friction")
        seen.add(key)
        A = newA
    else:
        raise ParameterError(f"static contact: no convergence in {max_iter} active-set iterations")
    if not A.any():
        raise ParameterError("static contact: no node is in contact (the load pulls the pads off the disc)")
    g[A] = 0.0
    N[~A] = 0.0
    pressure = None if areas is None else N / areas
    return ContactResult(
        displacement=u, normal_force=N, z_force=s * N, friction_force=d * mu * N, gap=g, in_contact=A.copy(),
        areas=areas, pressure=pressure, pads=model.contacts.pad, iterations=it,
    )


def static_contact(brake, line_pressure: float, mu=0.0, omega: float = 1.0, *, springs: Mapping[str, float] | None = None,
                   max_iter: int = 100, solver=None) -> ContactResult:
    """Static contact of the reference brake (:class:`squeal.stationary.brake.ReferenceBrake`).

    The line pressure (Pa) acts on the piston bottom and the bore bottom (``p pi R_p^2`` each);
    the spring values are the model's with :data:`STATIC_SPRINGS` on top, then *springs*.
    The sum of the normal forces on each pad equals ``p pi R_p^2``.
    """
    positive("line pressure", line_pressure)
    values = dict(STATIC_SPRINGS)
    values.update(springs or {})
    model = brake.model
    idx = model.nodes.index(model.contacts.nodes)
    h2 = 0.5 * brake.mesh.geometry.disc_thickness
    g0 = model.contacts.side * model.nodes.z[idx] - h2
    areas = brake.mesh.contact_areas
    return solve_contact(model, brake.pressure_load(line_pressure), mu, omega, springs=values, gap=g0, areas=areas,
                         max_iter=max_iter, solver=solver)


# ------------------------------------------------------------------------- friction-layer law
LayerLaw = Callable[[np.ndarray], np.ndarray]


def constant_law(pressure: np.ndarray) -> np.ndarray:
    """The default law: factor 1 whatever the pressure."""
    return np.ones_like(np.asarray(pressure, dtype=float))


def power_law(reference_pressure: float, exponent: float, floor: float = 0.1) -> LayerLaw:
    """Example law ``factor = max(floor, (p / p_ref)^exponent)`` (stiffer where pressed harder)."""
    p_ref = positive("reference pressure", reference_pressure)
    e = finite("exponent", exponent)
    lo = nonnegative("floor", floor)

    def law(pressure):
        p = np.maximum(np.asarray(pressure, dtype=float), 0.0)
        return np.maximum(lo, (p / p_ref) ** e)

    return law


def layer_element_pressure(brake, result: ContactResult) -> np.ndarray:
    """Mean nodal contact pressure (Pa) on the disc face of each friction-layer element."""
    if result.pressure is None:
        raise ParameterError("layer pressures need a contact result with nodal areas")
    mesh = brake.mesh
    pos = np.searchsorted(mesh.contact_nodes, mesh.layer_faces)
    if not np.array_equal(np.asarray(brake.model.contacts.nodes), mesh.contact_nodes):
        raise ParameterError("the contact result does not belong to this brake")
    return result.pressure[pos].mean(axis=1)


def layer_factors(brake, result: ContactResult, law: LayerLaw = constant_law) -> np.ndarray:
    """Per-element friction-layer factors ``law(element pressure)``, in ``mesh.layer_elements`` order."""
    p = layer_element_pressure(brake, result)
    fac = np.asarray(law(p), dtype=float)
    if fac.shape != p.shape:
        raise ParameterError(f"layer law: expected {p.shape} factors but found {fac.shape}")
    if not np.all(np.isfinite(fac)) or np.any(fac < 0):
        raise ParameterError("layer law must give finite factors >= 0")
    return fac


def rebuild_with_layer_law(brake, result: ContactResult, law: LayerLaw = constant_law):
    """The reference brake rebuilt with friction-layer moduli from the contact pressure."""
    return brake.rebuild(layer_element_factors=layer_factors(brake, result, law))

"""What a complex mode looks like: the disc's surface field, the stationary parts' displacements, the phase frames.

For a mode (eigenvalue lambda = sigma + i omega, vector xi of the coupled system) the motion is
``Re(z e^{lambda t})`` with z the complex shape; over one period the picture is
``Re(z e^{i phi})``, phi = omega t from 0 to 2 pi (the growth e^{sigma t} left out).

* **Disc.** y = (Q xi)_disc are the disc's modal coordinates as seen from the ground
  (docs/formulation.md, 'The time-invariant transformation'): the normal displacement of the
  friction face z = +h/2 at the ground-fixed point (r, theta) is ``W(r, theta) = sum_m
  psi_m(r, theta) y_m`` (the disc's ``surface_displacements``), evaluated on a polar grid.
* **Stationary parts.** x = T Q xi on the (reduced) stationary DOFs, expanded to the full mesh
  through the Craig-Bampton basis the reduced model keeps (``expansion``), and drawn at the
  nodes of ``nodes`` (the reference brake's mesh or an imported model's ``nodes.csv``).
* **An imported FE brake** has no disc coordinates: its vector is already on the physical DOFs
  and is drawn at the nodes of ``[fe_brake.output] nodes`` when the brake has them.

**Travelling or standing.** With W(r, theta) = sum_l c_l(r) e^{i l theta}, the real field
``Re(W e^{i omega t})`` is a sum of waves ``c_l e^{i (l theta + omega t)}``, whose crests move at
d theta / d t = -omega / l. The disc turns in +theta for Omega >= 0 (docs/formulation.md,
'Conventions'; Omega = 0 counts as a slow forward spin, as the friction direction does), so for
the dominant family |l| = L the **forward** wave (travelling with the disc's rotation,
e^{i (L theta - omega t)} for Omega >= 0) has the amplitude of c_{-L}, the **backward** wave that
of c_{+L} (the other way round for Omega < 0). The ratio forward / backward is 1 for a standing
wave (cos L theta), 0 or inf for a pure travelling wave, e^{i l theta}.

**Nodal diameters.** Read off the real field at the phase of largest amplitude: around the
circle of largest r.m.s. amplitude, the number of sign changes is twice the number of nodal
diameters (:func:`count_nodal_diameters`).

Every result is a frozen dataclass; pictures are in :mod:`squeal.studies.mode_pictures`, the
ParaView files in :mod:`squeal.studies.mode_files`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError

__all__ = ["DiscField", "MeshField", "ModeShape", "WaveContent", "disc_field", "wave_content", "count_nodal_diameters",
           "node_field", "pad_outlines", "select_mode", "mode_list", "mode_shape", "phase_frames", "phases",
           "mesh_note"]

#: Amplitudes below this multiple of eps times the field's norm are rounding (an FFT's error is
#: O(eps log n) of the norm): a pure travelling wave then has the other wave exactly 0.
_ROUNDING = 64.0


@dataclass(frozen=True)
class WaveContent:
    """The angular content of a disc field.

    Attributes
    ----------
    l : ndarray of int
        Angular orders l of the FFT (-n/2 < l <= n/2).
    amplitude : ndarray
        Area-weighted amplitude sqrt(int |c_l(r)|^2 r dr) of each order (units of W times m).
    dominant : int
        The family L = |l| of largest amplitude (both signs together).
    forward, backward : float
        Amplitude of the wave travelling with the disc's rotation, and against it, in family L
        (for L = 0 both are the amplitude of l = 0: a standing field).
    """

    l: np.ndarray
    amplitude: np.ndarray
    dominant: int
    forward: float
    backward: float

    @property
    def ratio(self) -> float:
        """forward / backward (inf for a pure forward wave, nan for no field in the family)."""
        if self.backward == 0.0:
            return float("inf") if self.forward > 0 else float("nan")
        return self.forward / self.backward


@dataclass(frozen=True)
class DiscField:
    """The disc's normal surface displacement W(r, theta) of one mode on a polar grid (ground frame, t = 0).

    Attributes
    ----------
    r : ndarray (n_r,)
        Radii (m), inner to outer radius.
    theta : ndarray (n_theta,)
        Angles (rad), 0 to 2 pi without the end point.
    w : ndarray (n_r, n_theta), complex
        The complex normal displacement of the face z = +h/2 (the mode's scale, see :class:`ModeShape`).
    waves : WaveContent
    nodal_diameters : int
        Counted from the zero crossings of Re(w) (:func:`count_nodal_diameters`).
    direction : int
        +1 when the disc turns in +theta (Omega >= 0), -1 otherwise.
    """

    r: np.ndarray
    theta: np.ndarray
    w: np.ndarray
    waves: WaveContent
    nodal_diameters: int
    direction: int = 1

    def __post_init__(self):
        if np.shape(self.w) != (np.size(self.r), np.size(self.theta)):
            raise ParameterError(f"disc field: expected w of shape ({np.size(self.r)}, {np.size(self.theta)}) "
                                 f"but found {np.shape(self.w)}")


@dataclass(frozen=True)
class MeshField:
    """Displacements of the stationary (or FE) mesh at its nodes.

    Attributes
    ----------
    node : ndarray of int (n,)
        Node ids.
    xyz : ndarray (n, 3)
        Node positions (m), Cartesian about the disc axis.
    u : ndarray (n, 3), complex
        Complex displacement in x, y, z (the mode's scale).
    component : ndarray of str (n,) or None
        The component of each node (from the DOF table), when known.
    elements : ndarray of int (n_elements, 8) or None
        Hexahedra as rows of *node* (corner order of :data:`squeal.stationary.solid.HEX_CORNERS`,
        VTK's too), when the mesh is known (the reference brake); else the nodes alone.
    """

    node: np.ndarray
    xyz: np.ndarray
    u: np.ndarray
    component: np.ndarray | None = None
    elements: np.ndarray | None = None

    def __post_init__(self):
        n = np.size(self.node)
        if np.shape(self.xyz) != (n, 3) or np.shape(self.u) != (n, 3):
            raise ParameterError(f"mesh field: expected xyz and u of shape ({n}, 3) but found {np.shape(self.xyz)} and "
                                 f"{np.shape(self.u)}")
        if self.elements is not None:
            e = np.asarray(self.elements)
            if e.ndim != 2 or e.shape[1] != 8 or (e.size and not 0 <= e.min() <= e.max() < n):
                raise ParameterError(f"mesh field: elements must be (n_elements, 8) rows of the {n} nodes")

    def scaled(self, factor: complex) -> "MeshField":
        """The same mesh with u times *factor*."""
        return MeshField(self.node, self.xyz, self.u * factor, self.component, self.elements)

    @property
    def magnitude(self) -> np.ndarray:
        """|u| per node: sqrt(sum over x, y, z of |u_j|^2) (the envelope over the period)."""
        return np.sqrt(np.sum(np.abs(self.u) ** 2, axis=1))


@dataclass(frozen=True)
class ModeShape:
    """One complex mode, ready to draw.

    The shape is scaled by one complex factor so that the largest displacement (disc or
    stationary) is 1 and the disc's real field is largest at phase 0 (for an FE brake: the
    mesh's), so ``Re`` is the picture at the phase of largest amplitude. Units are then
    relative (the eigenvector's scale is arbitrary).

    Attributes
    ----------
    number : int
        1-based position of the mode in the spectrum (ascending frequency in the band).
    eigenvalue : complex
        lambda = sigma + i omega (1/s).
    mu, omega_disc : float
        The operating point (friction coefficient, disc speed in rad/s).
    disc : DiscField or None
    mesh : MeshField or None
    pads : tuple of (str, int, ndarray (k, 2))
        Each pad's name, side and outline (x, y in m) where its active contacts press.
    participation : ModeParticipation or None
    note : str
        Why a part is missing (e.g. a model without node coordinates), else ''.
    title : str
        The brake's name (for the pictures).
    """

    number: int
    eigenvalue: complex
    mu: float
    omega_disc: float
    disc: DiscField | None
    mesh: MeshField | None
    pads: tuple = ()
    participation: object = None
    note: str = ""
    title: str = ""

    def __post_init__(self):
        if self.disc is None and self.mesh is None:
            raise ParameterError(f"mode {self.number}: nothing to draw ({self.note or 'no disc field and no mesh'})")

    @property
    def frequency_hz(self) -> float:
        return float(abs(self.eigenvalue.imag) / (2 * np.pi))

    @property
    def sigma(self) -> float:
        return float(self.eigenvalue.real)

    @property
    def unstable(self) -> bool:
        return bool(self.sigma > 1e-9 * abs(self.eigenvalue))  # as Spectrum.unstable_mask


# ------------------------------------------------------------------ the disc

def wave_content(r: np.ndarray, w: np.ndarray, direction: int = 1) -> WaveContent:
    """The angular orders of *w* (n_r, n_theta) on an even theta grid, and its forward/backward waves (module docstring).

    ``direction`` is +1 when the disc turns in +theta (Omega >= 0), -1 otherwise.
    """
    r = np.asarray(r, dtype=float)
    w = np.asarray(w, dtype=complex)
    n_t = w.shape[1]
    c = np.fft.fft(w, axis=1) / n_t  # c[:, l mod n_t]
    weight = np.gradient(r) * r if r.size > 1 else np.ones(1)
    amp = np.sqrt(np.sum(np.abs(c) ** 2 * weight[:, None], axis=0))
    l = np.fft.fftfreq(n_t, 1.0 / n_t).astype(int)
    amp = np.where(amp > _ROUNDING * np.finfo(float).eps * np.sqrt(np.sum(amp**2)), amp, 0.0)
    fam = {}
    for li, a in zip(np.abs(l), amp):
        fam[int(li)] = fam.get(int(li), 0.0) + a**2
    big = max(fam, key=lambda k: (fam[k], -k))
    at = {int(li): a for li, a in zip(l, amp)}
    d = 1 if direction >= 0 else -1
    # l = 0 (no nodal diameter) travels neither way: both waves are its amplitude (ratio 1)
    forward, backward = (at.get(-d * big, 0.0), at.get(d * big, 0.0)) if big else (at.get(0, 0.0), at.get(0, 0.0))
    order = np.argsort(l)
    return WaveContent(l[order], amp[order], big, float(forward), float(backward))


def count_nodal_diameters(r: np.ndarray, w_real: np.ndarray) -> int:
    """Nodal diameters of a real field on an even polar grid: half the sign changes around the circle of largest r.m.s."""
    w_real = np.asarray(w_real, dtype=float)
    i = int(np.argmax(np.sqrt(np.mean(w_real**2, axis=1))))
    ring = w_real[i]
    tiny = _ROUNDING * np.finfo(float).eps * np.max(np.abs(ring), initial=0.0)
    s = np.sign(np.where(np.abs(ring) > tiny, ring, 0.0))
    s = s[s != 0]  # a node exactly on a grid point: its neighbours' signs decide
    if s.size == 0:
        return 0
    return int(np.count_nonzero(s != np.roll(s, 1)) // 2)


def _largest_phase(w: np.ndarray, weight: np.ndarray | None = None) -> float:
    """The phase phi maximising ||Re(w e^{i phi})||^2 = (||w||^2 + Re(e^{2 i phi} sum w^2)) / 2."""
    w = np.asarray(w)
    s = np.sum((w**2) if weight is None else weight * w**2)
    return float(-0.5 * np.angle(s)) if abs(s) > 0 else 0.0


def disc_field(disc, y, inner_radius: float, outer_radius: float, *, n_r: int = 25, n_theta: int = 180,
               direction: int = 1) -> DiscField:
    """The normal displacement of face z = +h/2, ``W = S(r, theta) y``, on a polar grid.

    Parameters
    ----------
    disc : DiscModes
        The disc model (:class:`~squeal.disc.protocol.DiscModes`).
    y : ndarray (n_modes,), complex
        Modal coordinates in the disc's complex basis (e^{i l phi}).
    inner_radius, outer_radius : float
        The annulus drawn (m): the friction ring.
    n_r, n_theta : int
        Grid points in r (inner to outer, inclusive) and theta (0 to 2 pi, exclusive); n_theta
        must exceed twice the largest |l| for the wave content to be exact.
    direction : int
        +1: the disc turns in +theta (Omega >= 0); -1 otherwise.
    """
    y = np.asarray(y, dtype=complex).ravel()
    if y.size != len(disc):
        raise ParameterError(f"disc field: expected {len(disc)} modal coordinates but found {y.size}")
    lmax = int(np.max(np.abs(disc.l), initial=0))
    if n_theta <= 2 * lmax:
        raise ParameterError(f"disc field: n_theta = {n_theta} must exceed 2 |l|max = {2 * lmax}")
    r = np.linspace(inner_radius, outer_radius, n_r)
    theta = 2 * np.pi * np.arange(n_theta) / n_theta
    R, TH = np.meshgrid(r, theta, indexing="ij")
    S, _ = disc.surface_displacements(R.ravel(), TH.ravel(), np.ones(R.size))
    w = (np.asarray(S, dtype=complex) @ y).reshape(R.shape)
    return _disc_result(r, theta, w, direction)


def _disc_result(r, theta, w, direction) -> DiscField:
    real = np.real(w * np.exp(1j * _largest_phase(w, (np.gradient(r) * r)[:, None] if r.size > 1 else None)))
    return DiscField(r, theta, w, wave_content(r, w, direction), count_nodal_diameters(r, real), 1 if direction >= 0 else -1)


# ------------------------------------------------------------------ the stationary parts

def node_field(nodes, dof_node, dof_direction, values, component=None) -> MeshField:
    """Per-node Cartesian displacements from DOF values.

    Parameters
    ----------
    nodes : Nodes
        Node table (r, theta, z in m, rad, m).
    dof_node, dof_direction : arrays (n_dofs,)
        The node and direction (``r``, ``theta``, ``z``, ``x``, ``y``; ``q`` ignored) of each DOF.
    values : ndarray (n_dofs,), complex
    component : sequence of str (n_dofs,), optional
        Each DOF's component (the node takes that of its first DOF).
    """
    dof_node = np.asarray(dof_node, dtype=int)
    dirs = np.asarray(dof_direction, dtype=object)
    values = np.asarray(values, dtype=complex)
    phys = dof_node >= 0
    ids, first = np.unique(dof_node[phys], return_index=True)
    rows = nodes.index(ids)
    r, th, z = nodes.r[rows], nodes.theta[rows], nodes.z[rows]
    xyz = np.column_stack([r * np.cos(th), r * np.sin(th), z])
    pos = np.searchsorted(ids, dof_node[phys])
    u_cyl = np.zeros((ids.size, 3), dtype=complex)  # r, theta, z
    u_xy = np.zeros((ids.size, 2), dtype=complex)  # DOFs given in x, y
    for k, name in enumerate(("r", "theta", "z")):
        sel = dirs[phys] == name
        u_cyl[pos[sel], k] = values[phys][sel]
    for k, name in enumerate(("x", "y")):
        sel = dirs[phys] == name
        u_xy[pos[sel], k] = values[phys][sel]
    c, s = np.cos(th), np.sin(th)
    u = np.column_stack([c * u_cyl[:, 0] - s * u_cyl[:, 1] + u_xy[:, 0], s * u_cyl[:, 0] + c * u_cyl[:, 1] + u_xy[:, 1],
                         u_cyl[:, 2]])
    comp = None if component is None else np.asarray(component, dtype=object)[phys][first]
    return MeshField(ids, xyz, u, comp)


def _stationary_field(brake, xc: np.ndarray, mesh=None) -> tuple[MeshField | None, str]:
    """The stationary displacement of a coupled brake's mode (complex-basis coordinates *xc*), expanded to the mesh.

    *mesh*: the reference brake's :class:`~squeal.stationary.brake_mesh.BrakeMesh`, whose node
    indices are the model's node ids: the field then covers every mesh node (the fixed ones at
    rest) with the hexahedra.
    """
    st = brake.stationary
    x = brake.T @ xc
    if st.expansion is not None:
        if st.full_dof_node is None:
            return None, f"{st.name}: the reduced model keeps no DOF table of its full mesh: the disc is drawn alone"
        full = st.expansion @ x.real + 1j * (st.expansion @ x.imag)
        field = node_field(st.nodes, st.full_dof_node, st.full_dof_direction, full, st.full_dof_component)
    elif np.all(st.dof_node < 0):
        return None, f"{st.name}: no DOF lies on a node (a reduced model without its expansion): the disc is drawn alone"
    else:
        field = node_field(st.nodes, st.dof_node, st.dof_direction, x, st.dof_component)
    return (_on_mesh(field, mesh) if mesh is not None else field), ""


def _on_mesh(field: MeshField, mesh) -> MeshField:
    """*field* on every node of the reference brake's *mesh*, with its hexahedra (unchanged if the nodes do not match)."""
    from ..stationary.brake_mesh import COMPONENTS

    n = mesh.n_nodes
    if field.node.min() < 0 or field.node.max() >= n or not np.allclose(mesh.xyz[field.node], field.xyz, atol=1e-12):
        return field
    u = np.zeros((n, 3), dtype=complex)
    u[field.node] = field.u
    component = np.asarray(COMPONENTS, dtype=object)[mesh.node_component]
    return MeshField(np.arange(n), mesh.xyz.copy(), u, component, np.asarray(mesh.elements))


def _reference_mesh(model):
    """The reference brake's mesh of the model's configuration (None for an imported stationary model)."""
    st = model.case.config.get("stationary", {}) if model.case is not None else {}
    if st.get("model", "import") == "import":
        return None
    return _brake_mesh(st["mesh"])


@functools.lru_cache(maxsize=2)
def _brake_mesh(density: str):
    """The reference brake's mesh of a density, built once (about 1 s for the default mesh)."""
    from ..stationary.brake_mesh import brake_mesh

    return brake_mesh(density)


def pad_outlines(brake) -> tuple:
    """(pad, side, outline (k, 2) of x, y in m) of every pad: the convex hull of its active contacts."""
    from scipy.spatial import ConvexHull, QhullError

    st = brake.stationary
    mask = np.asarray(brake.contact_mask, dtype=bool)
    r, th = (a[mask] for a in st.contact_coordinates())
    side = st.contacts.side[mask]
    pads = np.array([st.contacts.pad[i] for i in np.flatnonzero(mask)], dtype=object)
    out = []
    for name in dict.fromkeys(pads.tolist()):
        sel = pads == name
        P = np.column_stack([r[sel] * np.cos(th[sel]), r[sel] * np.sin(th[sel])])
        try:
            outline = P[ConvexHull(P).vertices] if len(P) >= 3 else P
        except QhullError:  # contacts on a line
            outline = P
        out.append((str(name), int(side[sel][0]), outline))
    return tuple(out)


def mesh_note(what: str) -> str:
    return f"{what} has no node coordinates: the stationary parts are not drawn"


# ------------------------------------------------------------------ the mode chosen

def mode_list(spectrum) -> str:
    """The modes as ``1: 512.3 Hz, 2: 885.7 Hz (unstable), ...`` (for a refusal)."""
    f, u = spectrum.frequency_hz, spectrum.unstable_mask()
    return ", ".join(f"{i + 1}: {f[i]:.1f} Hz" + (" (unstable)" if u[i] else "") for i in range(len(spectrum)))


def select_mode(spectrum, mode: int | None = None, frequency_hz: float | None = None, tolerance: float = 0.01) -> int:
    """0-based index of the chosen mode of *spectrum* (modes numbered 1.. in ascending frequency).

    *mode* by number, or *frequency_hz* (the nearest mode within *tolerance*, relative), or
    neither: the strongest unstable mode (largest noise index), else the lowest mode.

    Raises
    ------
    ParameterError
        A number out of range or a frequency with no mode near it, with the list of the modes.
    """
    n = len(spectrum)
    where = "" if spectrum.point is None else f" at mu = {spectrum.point.mu:g}, Omega = {spectrum.point.omega:g} rad/s"
    if n == 0:
        raise ParameterError(f"no mode in the band{where}")
    if mode is not None and frequency_hz is not None:
        raise ParameterError("give a mode number or a frequency, not both")
    if mode is not None:
        if not 1 <= int(mode) <= n:
            raise ParameterError(f"mode {mode} does not exist; the {n} modes{where}: {mode_list(spectrum)}")
        return int(mode) - 1
    if frequency_hz is not None:
        f = spectrum.frequency_hz
        i = int(np.argmin(np.abs(f - frequency_hz)))
        if not np.isfinite(frequency_hz) or abs(f[i] - frequency_hz) > tolerance * abs(frequency_hz):
            raise ParameterError(f"no mode within {100 * tolerance:g} % of {frequency_hz:g} Hz; the {n} modes{where}: "
                                 f"{mode_list(spectrum)}")
        return i
    u = spectrum.unstable()
    return int(u[0]) if u.size else 0


def _normalise(w: np.ndarray | None, u: np.ndarray | None) -> float:
    """The factor that makes the largest displacement 1: of |w| (a disc's normal field) and of the node vectors |u| (n, 3)."""
    sizes = ([float(np.max(np.abs(w), initial=0.0))] if w is not None else []) + \
        ([float(np.max(np.linalg.norm(u, axis=1), initial=0.0))] if u is not None else [])
    big = max(sizes, default=0.0)
    return 1.0 / big if big > 0 else 1.0


def mode_shape(model, result, index: int, *, n_r: int = 25, n_theta: int = 180) -> ModeShape:
    """The :class:`ModeShape` of mode *index* (0-based) of an :class:`~squeal.model.build.OperatingResult`.

    *model* is the :class:`~squeal.model.build.AnalysisModel` the result was solved on: the
    paper's moving-load model (disc field, stationary mesh and pad outlines) or an imported FE
    brake (its mesh when it has node coordinates and a DOF table).
    """
    s = result.spectrum
    if s.vectors is None:
        raise ParameterError("mode shapes need the eigenvectors: the spectrum was solved without them")
    if not 0 <= index < len(s):
        raise ParameterError(f"mode {index + 1} does not exist; the {len(s)} modes: {mode_list(s)}")
    lam, xi = complex(s.eigenvalues[index]), s.vectors[:, index]
    p = s.point
    part = result.participation[index] if result.participation else None
    if model.is_fe:
        fe = model.brake
        if fe.nodes is None or fe.dofs is None:
            raise ParameterError(f"mode {index + 1}: nothing to draw: {mesh_note(f'FE brake {fe.name!r}')} (give "
                                 "[fe_brake.output] nodes and dofs)")
        mesh = node_field(fe.nodes, fe.dofs.node, fe.dofs.direction, xi, fe.dofs.component)
        mesh = mesh.scaled(np.exp(1j * _largest_phase(mesh.u)))
        mesh = mesh.scaled(_normalise(None, mesh.u))
        return ModeShape(index + 1, lam, p.mu, p.omega, None, mesh, (), None, "", fe.name)
    brake = model.brake
    cfg = model.case.config["disc"] if model.case is not None else None
    a, b = (cfg["inner_radius"], cfg["outer_radius"]) if cfg else _contact_ring(brake)
    xc = brake.Q @ xi
    direction = 1 if p.omega >= 0 else -1
    disc = disc_field(brake.disc, xc[brake.disc_slice], a, b, n_r=n_r, n_theta=n_theta, direction=direction)
    mesh, note = _stationary_field(brake, xc, _reference_mesh(model))
    weight = (np.gradient(disc.r) * disc.r)[:, None]
    factor = np.exp(1j * _largest_phase(disc.w, weight))
    factor *= _normalise(disc.w * factor, None if mesh is None else mesh.u * factor)
    disc = DiscField(disc.r, disc.theta, disc.w * factor, wave_content(disc.r, disc.w * factor, direction),
                     disc.nodal_diameters, disc.direction)
    if mesh is not None:
        mesh = mesh.scaled(factor)
    return ModeShape(index + 1, lam, p.mu, p.omega, disc, mesh, pad_outlines(brake), part, note,
                     getattr(brake.stationary, "name", "brake"))


def _contact_ring(brake) -> tuple[float, float]:
    r, _ = brake.stationary.contact_coordinates()
    return float(np.min(r)), float(np.max(r))


# ------------------------------------------------------------------ phase frames

def phases(n_frames: int) -> np.ndarray:
    """phi_k = 2 pi k / n, k = 0 .. n-1: one period without its end point."""
    if int(n_frames) < 1:
        raise ParameterError(f"frames: expected at least 1 but found {n_frames}")
    return 2 * np.pi * np.arange(int(n_frames)) / int(n_frames)


def phase_frames(z: np.ndarray, n_frames: int) -> np.ndarray:
    """Frames Re(z e^{i phi_k}) (n_frames, *z.shape) over one period (:func:`phases`)."""
    z = np.asarray(z, dtype=complex)
    e = np.exp(1j * phases(n_frames))
    return np.real(e.reshape((-1,) + (1,) * z.ndim) * z[None])

"""Observations, predictions and the base model of the gap diagnosis.

:class:`GapModel` is the base model: the disc (a Kirchhoff :class:`~squeal.disc.AnnularPlate`,
by default the paper's thin plate with a clamped inner edge) and, built lazily on the first
assembly-mode or squeal row, the projected parametric brake of
:func:`squeal.model.build.build_model` (``projected=True``). A :class:`Context` binds the model to
one set of observations: which disc modes to predict, which brake conditions to solve, and the
caches that make every evaluation of an effect a re-evaluation (disc frequency tables per
parameter value, brake spectra per set of term changes), never a rebuild.

The disc effects act on the brake through *disc variants* (:meth:`GapModel.variant`): the
brake's reduced stationary model, its contact set and its damping matrix are kept, and only the
disc is swapped (a plate with an elastic inner edge, Mindlin modes, or the plate with the
annulus' in-plane modes) and coupled again (Eq. 24), then projected as the base brake is
(same cut-off and enrichment point); one variant per parameter value, cached.

Conditions: disc modal tests form one condition, assembly modal tests another (the applied brake
at Omega = 0, mu = 0: no sliding), and squeal rows one condition per distinct (Omega, mu, p)
(empty cells take the configuration's first disc speed, friction coefficient and line pressure).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ...errors import MeasurementError, ParameterError, nearest
from ...model.config import plate_from_config
from ...model.config import default_config
from ...model import build as model_build
from ...model.case import Case, as_case
from ...disc import CombinedModes, InnerEdge
from ...disc.mindlin import MindlinPlate
from ...disc.inplane import InPlaneDisc
from ...affine import AffineOperator, Parameter
from ...core.coupling import STATIONARY_DAMPING
from ...core.friction_law import normal_forces, velocity_slope_term
from ...stationary.brake_geometry import BrakeGeometry
from ...core.eigen import spectrum
from .discfreq import family_frequencies
from ...errors import ConfigError
from ...core.coupling import disc_kinds

__all__ = ["Condition", "Observations", "Predictions", "GapModel", "Context", "DEFAULT_REL_UNCERTAINTY", "DISC_CHANGES"]

#: Brake changes that swap the disc (see :meth:`GapModel.variant`): the rotational stiffness k_phi
#: of the plate's inner edge (N/rad, translation rigid), the shear flexibility factor s of the
#: Mindlin correction (frequencies f_K (f_M / f_K)^s on the Mindlin mode shapes), and the factor c
#: on the frequencies of the in-plane modes added to the plate.
DISC_CHANGES = ("disc_rotational_stiffness", "disc_shear_flexibility", "disc_in_plane_factor")

#: Relative frequency uncertainty assumed for a row without ``uncertainty_hz`` (typical modal-test scatter).
DEFAULT_REL_UNCERTAINTY = 0.005
#: Disc modes are predicted up to this multiple of the highest observed disc frequency (effects
#: such as a soft hub lower frequencies into the observed range).
_DISC_SPAN = 2.0
#: Brake modes are predicted up to this multiple of the highest observed frequency of the condition.
_BRAKE_SPAN = 1.3


@dataclass(frozen=True)
class Condition:
    """A test condition: kind, disc speed Omega (rad/s), friction coefficient mu, line pressure (Pa)."""

    kind: str
    omega: float = 0.0
    mu: float = 0.0
    pressure: float = float("nan")

    def describe(self) -> str:
        if self.kind == "disc_mode":
            return "disc modal test"
        if self.kind == "assembly_mode":
            return "assembly modal test (Omega = 0, mu = 0)"
        return f"squeal at Omega = {self.omega:g} rad/s, mu = {self.mu:g}"


@dataclass(frozen=True)
class Observations:
    """Measurement rows as arrays (NaN where not known).

    Attributes
    ----------
    frequency_hz, rel_sigma : ndarray
        Frequency (Hz) and relative one-sigma uncertainty (``uncertainty_hz / frequency_hz``, or
        :data:`DEFAULT_REL_UNCERTAINTY` where not given).
    uncertainty_given : ndarray of bool
    k, l : ndarray
        Nodal circles and |nodal diameters| (NaN: not identified).
    kind : ndarray of str
    condition : ndarray of int
        Index into *conditions*.
    sigma_per_s : ndarray
        Measured growth rate (1/s), NaN where not measured.
    line : ndarray of int
    label : ndarray of str
    conditions : tuple of Condition
    path : str
    """

    frequency_hz: np.ndarray
    rel_sigma: np.ndarray
    uncertainty_given: np.ndarray
    k: np.ndarray
    l: np.ndarray
    kind: np.ndarray
    condition: np.ndarray
    sigma_per_s: np.ndarray
    line: np.ndarray
    label: np.ndarray
    conditions: tuple
    path: str = ""

    def __post_init__(self):
        n = len(self.frequency_hz)
        for name in ("rel_sigma", "uncertainty_given", "k", "l", "kind", "condition", "sigma_per_s", "line", "label"):
            if len(getattr(self, name)) != n:
                raise ParameterError(f"{name}: expected ({n},) but found {np.shape(getattr(self, name))}")

    def __len__(self) -> int:
        return len(self.frequency_hz)

    @classmethod
    def from_measurements(cls, ms, *, omega: float = 0.01, mu: float = 0.7, pressure: float = 1e6) -> "Observations":
        """From a :class:`~squeal.measurements.MeasurementSet`; *omega*, *mu*, *pressure* fill empty squeal cells."""
        f = np.asarray(ms.frequency_hz, dtype=float)
        if np.any(f <= 0):
            i = int(np.argmax(f <= 0))
            raise MeasurementError(f"{ms.path}:{int(ms.line[i])}: column 'frequency_hz': a frequency must be > 0")
        u = np.asarray(ms.uncertainty_hz, dtype=float)
        given = np.isfinite(u) & (u > 0)
        rel = np.where(given, u / f, DEFAULT_REL_UNCERTAINTY)
        conds, index, cond_id = [], {}, np.zeros(len(f), dtype=int)
        for i, kind in enumerate(ms.kind):
            if kind == "disc_mode":
                c = Condition("disc_mode", math.nan, math.nan)
            elif kind == "assembly_mode":
                c = Condition("assembly_mode", 0.0, 0.0)
            else:
                om = ms.omega_rad_s[i]
                m = ms.friction_coefficient[i]
                p = ms.line_pressure_pa[i]
                c = Condition("squeal", float(omega if np.isnan(om) else om), float(mu if np.isnan(m) else m),
                              float(pressure if np.isnan(p) else p))
            key = (c.kind, c.omega, c.mu, c.pressure) if c.kind == "squeal" else (c.kind,)
            if key not in index:
                index[key] = len(conds)
                conds.append(c)
            cond_id[i] = index[key]
        return cls(f, rel, given, np.asarray(ms.nodal_circles, float), np.asarray(ms.nodal_diameters, float),
                   np.asarray(ms.kind).astype(str), cond_id, np.asarray(ms.sigma_per_s, float),
                   np.asarray(ms.line, int), np.asarray(ms.label, dtype=object), tuple(conds), str(ms.path))

    def select(self, idx) -> "Observations":
        idx = np.asarray(idx)
        return dataclasses.replace(self, **{n: getattr(self, n)[idx] for n in (
            "frequency_hz", "rel_sigma", "uncertainty_given", "k", "l", "kind", "condition", "sigma_per_s", "line", "label")})


@dataclass(frozen=True)
class Predictions:
    """Predicted modes of every condition.

    Attributes
    ----------
    frequency_hz : ndarray
    kind : ndarray of str
        The observation kind they answer (``disc_mode``, ``assembly_mode``, ``squeal``).
    k, l : ndarray
        Labels for the pairing (NaN: none; brake modes carry none).
    condition : ndarray of int
    sigma : ndarray
        Real part of the eigenvalue (1/s) for brake modes, NaN for disc modes.
    partner : ndarray of int
        Index of the doublet partner (-1: none).
    source : ndarray of str
        ``out_of_plane``, ``in_plane`` (disc) or ``brake``.
    family : ndarray
        Nodal-diameter family for the grouping (|l| of a disc mode, the dominant disc nodal
        diameter of a brake mode; NaN: none).
    component : ndarray of str
        Dominant component (``disc`` for the disc alone; the largest energy share for brake modes).
    """

    frequency_hz: np.ndarray
    kind: np.ndarray
    k: np.ndarray
    l: np.ndarray
    condition: np.ndarray
    sigma: np.ndarray
    partner: np.ndarray
    source: np.ndarray
    family: np.ndarray
    component: np.ndarray

    _FIELDS = ("frequency_hz", "kind", "k", "l", "condition", "sigma", "partner", "source", "family", "component")

    def __post_init__(self):
        n = len(self.frequency_hz)
        for name in self._FIELDS[1:]:
            if len(getattr(self, name)) != n:
                raise ParameterError(f"{name}: expected ({n},) but found {np.shape(getattr(self, name))}")

    def __len__(self) -> int:
        return len(self.frequency_hz)

    @property
    def eligible(self) -> np.ndarray:
        """Predictions that may pair: all (a squeal row without a measured growth rate takes only
        unstable modes, sigma > 0; one with a measured rate any mode, its rate compared in the
        residual: see :func:`squeal.studies.gap.pairing.pair`)."""
        return np.ones(len(self), dtype=bool)

    @staticmethod
    def concatenate(parts) -> "Predictions":
        parts = [p for p in parts if p is not None and len(p)]
        if not parts:
            return Predictions(*[np.zeros(0)] * 10)
        out, offset = {}, 0
        fixed = []
        for p in parts:
            part = p.partner.copy()
            part[part >= 0] += offset
            fixed.append(part)
            offset += len(p)
        for name in Predictions._FIELDS:
            out[name] = np.concatenate([fixed[i] if name == "partner" else getattr(p, name) for i, p in enumerate(parts)])
        return Predictions(**out)

    def with_frequencies(self, f: np.ndarray, sigma: np.ndarray | None = None) -> "Predictions":
        return dataclasses.replace(self, frequency_hz=np.asarray(f, float), sigma=self.sigma if sigma is None else sigma)


class GapModel:
    """The base model of a diagnosis: disc plate and (lazily) the projected brake.

    Reuse one instance across :func:`~squeal.studies.gap.diagnose` calls: the brake is built once, and
    disc tables and brake spectra are cached per set of observed modes and conditions.

    Parameters
    ----------
    cfg : dict or Case
        A validated configuration (:func:`squeal.model.config.load_config`) or its
        :class:`~squeal.model.case.Case` (rows without conditions are taken at its ``observation_point``).
    """

    def __init__(self, cfg: dict | Case):
        self.case = as_case(cfg)
        self.cfg = cfg = self.case.config
        self.plate = plate_from_config(cfg)
        self._brake = None
        self._contexts: dict = {}
        self._terms: dict = {}
        self._spectra: dict = {}
        self._variants: dict = {}
        self._fmax_hint = 0.0  # participation only below 1.5 x the highest brake observation seen

    @classmethod
    def from_config(cls, cfg: dict | None = None) -> "GapModel":
        """From a validated configuration; ``None``: the paper's model (thin plate, clamped inner edge, reference brake)."""
        return cls(default_config() if cfg is None else cfg)

    @property
    def defaults(self) -> dict:
        p = self.case.observation_point  # the conditions of a row that names none
        return {"omega": float(p.omega), "mu": float(p.mu),
                "pressure": float(self.cfg["contact"]["line_pressure_pa"])}

    def observations(self, ms) -> Observations:
        return Observations.from_measurements(ms, **self.defaults)

    # ------------------------------------------------------------------ brake
    @property
    def brake_built(self) -> bool:
        return self._brake is not None

    def brake(self):
        """The :class:`~squeal.model.build.AnalysisModel` with its projected system (built on first use)."""
        if self._brake is None:
            self._brake = model_build.build_model(self.case, projected=True)
        return self._brake

    def variant(self, disc: tuple = ()):
        """The brake with its disc changed by *disc* (sorted ``(name, value)`` items of :data:`DISC_CHANGES`).

        ``()`` is the base brake. Otherwise the base brake's reduced stationary model and contact set
        are coupled with the changed disc modes (:meth:`variant_disc`) and projected as the base
        brake is (:func:`squeal.model.build.build_model` with ``stationary_from`` and ``disc``). Cached per
        *disc* (each variant costs a coupling and a projection, no new reduction).
        """
        disc = tuple(disc)
        if not disc:
            return self.brake()
        if disc not in self._variants:
            self._variants[disc] = model_build.build_model(self.cfg, projected=True, stationary_from=self.brake(),
                                               disc=self.variant_disc(dict(disc)))
        return self._variants[disc]

    def variant_disc(self, changes: dict):
        """The disc modes of a variant: the configured plate's k and l (``nodal_circles``, ``max_nodal_diameters``) with

        * ``disc_rotational_stiffness`` k_phi: the plate's inner edge ``InnerEdge(inf, k_phi)``;
        * ``disc_shear_flexibility`` s > 0: the Mindlin modes of the same plate and edge
          (:class:`~squeal.disc.MindlinPlate`, shear factor pi^2/12) with frequencies
          ``omega_K^(1 - s) omega_M^s`` (the disc-level ``transverse_shear`` effect);
        * ``disc_in_plane_factor`` c: plus the in-plane modes of the annulus
          (:class:`~squeal.disc.InPlaneDisc`, clamped in-plane edge) with frequencies times c,
          stacked by :class:`~squeal.disc.CombinedModes`.
        """
        d = self.cfg["disc"]
        if d.get("model", "plate") != "plate" or d.get("in_plane_modes", False):
            raise ParameterError(f"the brake-level disc effects change a thin plate; the configured [disc] model = "
                                 f"'{d.get('model')}'" + (", in_plane_modes = true" if d.get("in_plane_modes") else "")
                                 + " (use model = 'plate', in_plane_modes = false)")
        unknown = set(changes) - set(DISC_CHANGES)
        if unknown:
            name = sorted(unknown)[0]
            raise ParameterError(f"unknown disc change '{name}'{nearest(name, DISC_CHANGES)}")
        ks, L = list(d["nodal_circles"]), int(d["max_nodal_diameters"])
        plate = self.plate
        if "disc_rotational_stiffness" in changes:
            plate = dataclasses.replace(plate, edge=InnerEdge(math.inf, float(changes["disc_rotational_stiffness"])))
        modes = plate.modes(nodal_circles=ks, max_nodal_diameters=L)
        s = float(changes.get("disc_shear_flexibility", 0.0))
        if s != 0.0:
            thick = MindlinPlate.from_plate(plate).modes(nodal_circles=ks, max_nodal_diameters=L)
            if not (np.array_equal(thick.k, modes.k) and np.array_equal(thick.l, modes.l)):
                raise ParameterError("transverse_shear: the Mindlin and Kirchhoff mode sets differ in their (k, l) labels")
            modes = dataclasses.replace(thick, omega=np.asarray(modes.omega) ** (1.0 - s) * np.asarray(thick.omega) ** s)
        if "disc_in_plane_factor" in changes:
            ip = InPlaneDisc.from_plate(plate).modes(nodal_circles=ks, max_nodal_diameters=L)
            modes = CombinedModes((modes, dataclasses.replace(ip, omega=float(changes["disc_in_plane_factor"]) * ip.omega)))
        return modes

    #: The brake-level changes as parameters of the projected system: change -> (parameter, its value when absent).
    BRAKE_PARAMETERS = {"pad_modulus": "pad_modulus", "stationary_damping": STATIONARY_DAMPING,
                        "friction_slope": "friction_slope", "gyroscopic": "gyroscopic"}

    def system(self, disc: tuple = (), names: tuple = ()):
        """The projected system of the :meth:`variant` brake with the terms of the brake-level changes *names*.

        ``friction_slope`` adds the C term ``mu' diag(N_j) p / p0`` (:func:`velocity_slope_term`;
        parameters ``friction_slope`` in s/m and ``line_pressure`` in Pa, p0 the configured line
        pressure the static forces N_j were computed at), ``gyroscopic`` the K term ``g Omega^2 D``
        with the Southwell coefficients D (parameter ``gyroscopic``, dimensionless); both 0 when
        absent. Pad modulus and stationary damping ratio are parameters of the system already.
        Built once per disc variant and set of changes.
        """
        key = (tuple(disc), tuple(sorted(set(names) & {"friction_slope", "gyroscopic"})))
        if key in self._terms:
            return self._terms[key]
        model = self.variant(disc)
        V = model.projected.basis
        brake = model.brake
        system = model.projected.system
        if "stationary_damping" in names and STATIONARY_DAMPING not in system.parameter_names:
            raise ParameterError("the damping effect needs modal stationary damping (found "
                                 f"'{brake.stationary.damping.kind}')")
        if "friction_slope" in key[1]:
            area = math.pi * BrakeGeometry().piston_radius ** 2
            p0 = float(self.cfg["contact"]["line_pressure_pa"])
            forces = normal_forces(brake, p0, area)
            system = system.add_terms(
                C=AffineOperator.single(velocity_slope_term(brake, forces, V), f"friction_slope * line_pressure / {p0!r}"),
                parameters=(Parameter("friction_slope", 0.0, "s/m", "slope of the friction coefficient with sliding speed"),
                            Parameter("line_pressure", 0.0, "Pa", "brake line pressure", lower=0.0)))
        if "gyroscopic" in key[1]:
            n = brake.n
            D = np.zeros((n, n))
            sy = brake.disc_slice
            # the same coefficient for +-l: the real form stays real
            D[sy, sy] = np.diag(southwell_coefficients(self.plate, brake.disc))
            system = system.add_terms(K=AffineOperator.single(V.T @ D @ V, "gyroscopic * Omega ** 2"),
                                      parameters=(Parameter("gyroscopic", 0.0, "1", "scale of the spin stiffening"),))
        self._terms[key] = system
        return system

    def spectrum(self, cond: Condition, changes: dict, participation: bool = False):
        """Brake modes at a condition with term changes, ascending in frequency (cached per model).

        Parameters
        ----------
        cond : Condition
            ``assembly_mode`` (Omega = 0, mu = 0) or ``squeal`` (its Omega, mu and line pressure).
        changes : dict
            ``pad_modulus`` (Pa), ``stationary_damping`` (ratio), ``friction_slope`` (s/m),
            ``gyroscopic`` (dimensionless scale), and the disc changes of :data:`DISC_CHANGES`
            (solved on the :meth:`variant` brake); absent keys keep the base model.
        participation : bool
            Also the dominant component and disc nodal diameter of every mode (needs vectors).

        Returns
        -------
        frequency_hz, sigma, family, component : ndarray
        """
        key = (cond, tuple(sorted(changes.items())), participation)
        if key in self._spectra:
            return self._spectra[key]

        disc = tuple(sorted((k, float(v)) for k, v in changes.items() if k in DISC_CHANGES))
        model = self.variant(disc)
        ps = model.projected
        values = {}
        for name, value in changes.items():
            if name in DISC_CHANGES:
                continue
            if name not in self.BRAKE_PARAMETERS:
                raise ParameterError(f"unknown brake change '{name}'")
            values[self.BRAKE_PARAMETERS[name]] = float(value)
            if name == "friction_slope":
                values["line_pressure"] = cond.pressure if cond.kind == "squeal" else 0.0
        system = self.system(disc, tuple(changes))
        point = system.point(cond.mu, cond.omega, values or None)
        if participation:
            s = spectrum(system.at(point), point=point)
            X = ps.basis @ s.vectors
            vectors = X / np.linalg.norm(X, axis=0)
        else:
            s = spectrum(system.at(point), point=point, vectors=False)
        order = np.argsort(s.frequency_hz, kind="stable")
        f = s.frequency_hz[order]
        sig = s.sigma[order]
        family = np.full(f.size, np.nan)
        comp = np.full(f.size, "", dtype=object)
        if participation and f.size:
            sel = order[f <= 1.5 * max(self._fmax_hint, 1.0)] if self._fmax_hint else order
            parts = model.partition.many(s.eigenvalues[sel], vectors[:, sel], dict(point.values))
            pos = {int(o): i for i, o in enumerate(order)}
            for o, p in zip(sel, parts):
                i = pos[int(o)]
                comp[i] = p.dominant
                if p.nodal_diameters:
                    family[i] = p.nodal_diameters[0][0]
        out = (f, sig, family, comp)
        self._spectra[key] = out
        return out

    def context(self, obs: Observations) -> "Context":
        """The (cached) :class:`Context` of a set of observations."""
        key = _context_key(obs)
        brake = obs.kind != "disc_mode"
        if brake.any():
            self._fmax_hint = max(self._fmax_hint, float(obs.frequency_hz[brake].max()))
        if key not in self._contexts:
            self._contexts[key] = Context(self, obs)
        return self._contexts[key]


def _context_key(obs: Observations):
    disc = obs.kind == "disc_mode"
    fmax = float(np.max(obs.frequency_hz[disc])) if disc.any() else 0.0
    labels = tuple(sorted({(int(k), int(l)) for k, l in zip(obs.k[disc], obs.l[disc]) if np.isfinite(k) and np.isfinite(l)}))
    brake = tuple((c, float(np.max(obs.frequency_hz[obs.condition == i]))) for i, c in enumerate(obs.conditions)
                  if c.kind != "disc_mode")
    return (round(fmax, 6), labels, brake)


class Context:
    """A :class:`GapModel` bound to the modes and conditions of one set of observations."""

    def __init__(self, model: GapModel, obs: Observations):
        self.model = model
        self.conditions = obs.conditions
        self._cache: dict = {}
        self._brake_cache: dict = {}
        disc = obs.kind == "disc_mode"
        self.has_disc = bool(disc.any())
        self.has_brake = bool((~disc).any())
        self.disc_condition = next((i for i, c in enumerate(obs.conditions) if c.kind == "disc_mode"), -1)
        self.brake_conditions = [i for i, c in enumerate(obs.conditions) if c.kind != "disc_mode"]
        self.brake_fmax = {i: float(np.max(obs.frequency_hz[obs.condition == i])) for i in self.brake_conditions}
        if self.has_disc:
            self._setup_disc(obs.frequency_hz[disc], obs.k[disc], obs.l[disc], obs.path)

    # ------------------------------------------------------------------ disc
    def _setup_disc(self, f_obs, k_obs, l_obs, path: str = ""):
        fmax = float(np.max(f_obs))
        d = self.model.cfg["disc"]
        if d.get("model", "plate") != "plate" or d.get("in_plane_modes", False):
            where = self.model.cfg.get("_path", "configuration")
            raise ConfigError(f"{where}: [disc] model = '{d.get('model')}'" + (", in_plane_modes = true" if d.get("in_plane_modes") else "")
                              + ": the diagnosis of disc modal tests takes the thin plate as its base and tries the "
                              "thick-disc and in-plane effects itself; use model = 'plate', in_plane_modes = false")
        plate = self.model.plate
        self.disc_fmax = float(fmax)
        top = _DISC_SPAN * fmax
        want = {(int(k), int(l)) for k, l in zip(k_obs, l_obs) if np.isfinite(k) and np.isfinite(l)}
        pairs = []
        near = False
        n = 0
        while n <= 60:
            f = family_frequencies(plate, n, 6)
            kept = [k for k in range(f.size) if f[k] <= top or (k, n) in want]
            pairs += [(k, n) for k in kept]
            near = near or bool(np.any(np.abs(f[:, None] / f_obs[None, :] - 1.0) < 0.5))
            if f[0] > top and not any(l >= n for _, l in want):
                break
            n += 1
        if not pairs or not near:
            raise MeasurementError(f"{path}: nothing to pair: no disc mode of the base model lies within 50 % of the "
                                   f"observed disc frequencies ({np.min(f_obs):.6g}-{fmax:.6g} Hz)")
        K = max(k for k, _ in pairs)
        L = max(n for _, n in pairs)
        modes = plate.modes(nodal_circles=range(K + 1), max_nodal_diameters=L)
        keep = np.array([(int(k), abs(int(l))) in set(pairs) for k, l in zip(modes.k, modes.l)])
        modes = modes.select(keep)
        self.disc_modes = modes
        self.disc_k = modes.k.astype(int)
        self.disc_n = np.abs(modes.l).astype(int)
        self.disc_sign = np.sign(modes.l).astype(int)
        self.disc_f0 = modes.frequency_hz.copy()
        m = len(modes)
        partner = np.full(m, -1, dtype=int)
        index = {(int(k), int(l)): i for i, (k, l) in enumerate(zip(modes.k, modes.l))}
        for i, (k, l) in enumerate(zip(modes.k, modes.l)):
            if l != 0:
                partner[i] = index[(int(k), -int(l))]
        self.disc_partner = partner
        # doublets an asymmetry may split: those observed as two rows, or all when some rows carry no label
        counts: dict = {}
        for k, l in zip(k_obs, l_obs):
            if np.isfinite(k) and np.isfinite(l):
                counts[(int(k), int(l))] = counts.get((int(k), int(l)), 0) + 1
        unlabelled = bool(np.any(~np.isfinite(l_obs)))
        self.splittable = np.array([unlabelled or counts.get((int(k), int(n)), 0) >= 2
                                    for k, n in zip(self.disc_k, self.disc_n)], dtype=bool)
        self._disc_base = Predictions(
            self.disc_f0.copy(), np.full(m, "disc_mode", dtype=object), self.disc_k.astype(float), self.disc_n.astype(float),
            np.full(m, self.disc_condition), np.full(m, np.nan), partner, np.full(m, "out_of_plane", dtype=object),
            self.disc_n.astype(float), np.full(m, "disc", dtype=object))

    def cached(self, key, build):
        """Memo of expensive per-context quantities (disc tables, in-plane modes, ...)."""
        if key not in self._cache:
            self._cache[key] = build()
        return self._cache[key]

    def disc_predictions(self, factor=None, extra=None) -> Predictions | None:
        """Disc predictions: base frequencies times *factor* (per mode), plus *extra* predictions."""
        if not self.has_disc:
            return None
        p = self._disc_base
        if factor is not None:
            p = p.with_frequencies(self.disc_f0 * factor)
        return Predictions.concatenate([p, extra]) if extra is not None else p

    # ------------------------------------------------------------------ brake
    def brake_predictions(self, changes: dict | None = None, *, participation: bool = False) -> Predictions | None:
        """Brake predictions at every brake condition with the term *changes* (see :meth:`solve_condition`)."""
        if not self.has_brake:
            return None
        return Predictions.concatenate([self.solve_condition(i, changes or {}, participation) for i in self.brake_conditions])

    def solve_condition(self, ci: int, changes: dict, participation: bool = False) -> Predictions:
        """Modes of condition *ci*: assembly (Omega = 0, mu = 0) or squeal (its Omega, mu), re-evaluated.

        *changes*: see :meth:`GapModel.spectrum`. Modes above 1.3 times the highest observation
        of the condition are left out.
        """
        key = (ci, tuple(sorted(changes.items())), participation)
        if key in self._brake_cache:
            return self._brake_cache[key]
        cond = self.conditions[ci]
        f, sig, family, comp = self.model.spectrum(cond, changes, participation)
        top = _BRAKE_SPAN * self.brake_fmax[ci]
        keep = (f > 1.0) & (f <= top)
        m = int(keep.sum())
        out = Predictions(f[keep], np.full(m, cond.kind, dtype=object), np.full(m, np.nan), np.full(m, np.nan),
                          np.full(m, ci), sig[keep], np.full(m, -1), np.full(m, "brake", dtype=object), family[keep],
                          comp[keep])
        self._brake_cache[key] = out
        return out



def spin_prestress(plate, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Radial and hoop membrane stress per unit rho Omega^2 (m^2) of the spinning annulus (plane stress).

    Lame's solution u = A r + B / r - (1 - nu^2) rho Omega^2 r^3 / (8 E) with u(a) = 0 (held at the
    hub) and sigma_r(b) = 0 (free rim).
    """
    a, b, nu = plate.inner_radius, plate.outer_radius, plate.poissons_ratio
    # unknowns x = E/(1-nu^2) A (1+nu), y = E/(1-nu^2) B (1-nu), per unit rho Omega^2
    lhs = np.array([[a / (1 + nu), 1 / (a * (1 - nu))], [1.0, -1 / b**2]])
    rhs = np.array([a**3 / 8, (3 + nu) * b**2 / 8])
    x, y = np.linalg.solve(lhs, rhs)
    sr = x - y / r**2 - (3 + nu) * r**2 / 8
    st = x + y / r**2 - (1 + 3 * nu) * r**2 / 8
    return sr, st


def southwell_coefficients(plate, disc) -> np.ndarray:
    """lambda_m = d(omega_m^2)/d(Omega^2) of the centrifugal stiffening of each disc mode (1).

    First-order (Rayleigh) geometric stiffness of the membrane prestress :func:`spin_prestress`
    on the Kirchhoff shapes of *plate*: ``lambda = 2 pi h int (s_r R'^2 + s_t l^2 R^2 / r^2) r dr``
    for mass-normalised modes (psi = R e^{il theta} / sqrt(rho h b^2)). Out-of-plane modes of other
    disc models take the plate's value of their (k, l); in-plane modes 0.
    """
    r, w = np.polynomial.legendre.leggauss(200)
    r = plate.inner_radius + 0.5 * (r + 1) * (plate.outer_radius - plate.inner_radius)
    w = 0.5 * (plate.outer_radius - plate.inner_radius) * w
    sr, st = spin_prestress(plate, r)
    kinds = disc_kinds(disc)
    ks = sorted({int(k) for k, t in zip(disc.k, kinds) if t == "out_of_plane"}) or [0]
    L = int(max(abs(int(l)) for l in disc.l)) if len(disc.l) else 0
    ref = plate.modes(nodal_circles=ks, max_nodal_diameters=L)
    R, dR = ref.radial(r), ref.radial(r, derivative=1)
    scale = 2 * math.pi / plate.outer_radius**2  # rho h (integral) / (rho h b^2) of the mass-normalised shapes
    lam_ref = scale * ((sr * dR**2 + st * (ref.l[:, None] ** 2) * R**2 / r**2) * r * w).sum(axis=1)
    table = {(int(k), int(l)): v for k, l, v in zip(ref.k, ref.l, lam_ref)}
    return np.array([table.get((int(k), int(l)), 0.0) if t == "out_of_plane" else 0.0
                     for k, l, t in zip(disc.k, disc.l, kinds)])

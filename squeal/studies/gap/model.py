"""The base model of the gap diagnosis and its binding to one set of observations.

:class:`GapModel` is the base model: the disc (a Kirchhoff :class:`~squeal.disc.AnnularPlate`,
by default the paper's thin plate with a clamped inner edge) and, built lazily on the first
assembly-mode or squeal row, the projected parametric brake of
:func:`squeal.model.build.build_model` (``projected=True``). A :class:`Context` binds the model to
one set of observations: which disc modes to predict, which brake conditions to solve, and the
caches that make every evaluation of an effect a re-evaluation (disc frequency tables per
parameter value, brake spectra per set of term changes), never a rebuild.

The brake changes are the effects' (:data:`squeal.studies.gap.effects.CHANGES`). A change that
swaps the disc acts through a *disc variant* (:meth:`GapModel.variant`): the brake's reduced
stationary model, its contact set and its damping matrix are kept, and only the disc is swapped
(as the effects vary the plate and its modes: an elastic inner edge, Mindlin modes, the annulus'
in-plane modes added) and coupled again (Eq. 24), then projected as the base brake is (same
cut-off and enrichment point); one variant per set of disc changes, cached. The other changes
set parameters of the projected system, with the terms their effects add
(:meth:`GapModel.system`).

A change that is also an input of the reference brake's build (the pad modulus:
:attr:`~squeal.studies.gap.effects.base.Effect.build_input`) moves the static contact set as well:
softer pads close contact nodes that stiffer ones leave open, and the modes of the brake with
another contact set differ from those of the base brake with the term alone by up to a few per
cent. :meth:`GapModel.contact_state` re-solves the static contact (the build's, no reduction) at
the value and, where the set differs from the base brake's, the prediction comes from a brake
built with that set (:meth:`GapModel.contact_brake`, one build per contact set, cached) with the
term at the value.

The observations, predictions and conditions are :mod:`squeal.studies.gap.data`'s.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np

from ...errors import ConfigError, MeasurementError, ParameterError, nearest
from ...model.config import default_config, plate_from_config
from ...model import build as model_build
from ...model.case import Case, as_case
from ...disc import CombinedModes
from ...core.eigen import spectrum
from .data import Condition, Observations, Predictions
from .discfreq import family_frequencies
from .effects import CHANGES, DISC_CHANGES, EFFECTS

__all__ = ["GapModel", "Context"]

#: Disc modes are predicted up to this multiple of the highest observed disc frequency (effects
#: such as a soft hub lower frequencies into the observed range).
_DISC_SPAN = 2.0
#: Brake modes are predicted up to this multiple of the highest observed frequency of the condition.
_BRAKE_SPAN = 1.3
#: The static contact under a build input is solved on a lattice of this many points per decade of
#: its value (from the base value) and, between two lattice neighbours whose sets differ, by
#: bisection (:meth:`GapModel._contact_breaks`; where two neighbours agree, the set is taken to hold
#: between them).
_CONTACT_LATTICE = 12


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
        self._contact_sets: dict = {}  # (input, value) -> contact set (bytes of the mask) or None
        self._contact_values: dict = {}  # contact set -> (input, value) of its first solve: its brake's build
        self._contact_brakes: dict = {}
        self._contact_steps: dict = {}  # (input, base value, lattice step) -> the sets over the step
        self._fmax_hint = 0.0  # participation only below 1.5 x the highest brake observation seen

    @classmethod
    def from_config(cls, cfg: dict | None = None) -> "GapModel":
        """From a validated configuration; ``None``: the paper's model (thin plate, clamped inner edge, reference brake)."""
        return cls(default_config() if cfg is None else cfg)

    def cached(self, key, build):
        """Memo of expensive per-model quantities shared by every context (e.g. disc tables per family)."""
        memo = self.__dict__.setdefault("_memo", {})
        if key not in memo:
            memo[key] = build()
        return memo[key]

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

    def variant(self, disc: tuple = (), contact=None):
        """The brake with its disc changed by *disc* (sorted ``(name, value)`` items of
        :data:`~squeal.studies.gap.effects.DISC_CHANGES`), on the contact set *contact*.

        ``()`` is the base brake (``contact``: a :meth:`contact_state`, ``None`` the base brake's
        set). Otherwise that brake's reduced stationary model and contact set are coupled with the
        changed disc modes (:meth:`variant_disc`) and projected as the base brake is
        (:func:`squeal.model.build.build_model` with ``stationary_from`` and ``disc``). Cached per
        *disc* and *contact* (each variant costs a coupling and a projection, no new reduction).
        """
        disc = tuple(disc)
        brake = self.brake() if contact is None else self.contact_brake(contact)
        if not disc:
            return brake
        key = disc if contact is None else (disc, contact)
        if key not in self._variants:
            case = self.case if contact is None else self._rebuilt_case(*self._contact_values[contact])
            self._variants[key] = model_build.build_model(case, projected=True, stationary_from=brake,
                                                          disc=self.variant_disc(dict(disc)))
        return self._variants[key]

    # ------------------------------------------------------------------ contact state
    def _rebuilt_case(self, name: str, value: float) -> Case:
        """The case with the build input *name* (a ``[stationary]`` key) at *value*."""
        cfg = copy.deepcopy(self.cfg)
        cfg["stationary"][name] = float(value)
        if name in cfg.get("springs", {}):
            cfg["springs"][name] = float(value)
        return dataclasses.replace(self.case, config=cfg)

    def _contact_set(self, name: str, value: float):
        """The static contact set (bytes of the in-contact mask) of the brake built with *name* at *value*; ``None``: no static contact."""
        key = (name, float(f"{value:.12g}"))
        if key not in self._contact_sets:
            reference = self.cached("reference_brake", lambda: model_build.reference_brake(self.case))
            mask = None if reference is None else model_build.static_contact_set(self.case, {name: float(value)},
                                                                                  reference=reference)
            state = None if mask is None else mask.tobytes()
            self._contact_sets[key] = state
            if state is not None:
                self._contact_values.setdefault(state, (name, float(value)))
        return self._contact_sets[key]

    def contact_state(self, changes: dict):
        """The static contact set of the brake under *changes*: ``None`` where it is the base brake's (or no build input changes).

        The changes of effects whose change is a build input
        (:attr:`~squeal.studies.gap.effects.base.Effect.build_input`; one at a time) are solved as
        the build solves them: the static contact of the reference brake with the input's term at
        the value (the stationary model is linear in it; no reduction), at the lattice points
        ``10^(j / 12)`` times the base value that bracket it and, where those two differ, at the
        points of a bisection between them (:meth:`_contact_breaks`). Models without a static contact (imported
        stationary models, FE brakes, ``[contact] static = false``) keep their set: ``None``.
        """
        inputs = [(e.change, float(changes[e.change])) for e in CHANGES.values() if e.build_input and e.change in changes]
        if not inputs:
            return None
        if len(inputs) > 1:
            raise ParameterError(f"one build input at a time, but the changes set {[n for n, _ in inputs]}")
        (name, value), = inputs
        if not (math.isfinite(value) and value > 0):
            raise ParameterError(f"{name} must be a positive number but found {value!r}")
        v0 = self.cfg.get("springs", {}).get(name, self.cfg.get("stationary", {}).get(name))
        base = None if v0 is None else self._contact_set(name, float(v0))
        if base is None:
            return None
        t = _CONTACT_LATTICE * math.log10(value / v0)
        a = math.floor(t + 1e-9)
        state = next(st for edge, st in self._contact_breaks(name, float(v0), a) if t < edge)
        return None if state == base else state

    def _contact_breaks(self, name: str, v0: float, a: int) -> tuple:
        """The contact sets over lattice step *a*: ((upper end, set), ...) in lattice units, ascending.

        Where the sets at the two lattice points differ, the changes between them are placed by
        bisection to 1/64 of the step (about 0.3 % of the value; both halves of every interval
        whose ends differ are searched, so two changes in one step are both found)."""
        key = (name, v0, a)
        memo = self._contact_steps
        if key not in memo:
            at = lambda u: self._contact_set(name, v0 * 10 ** (u / _CONTACT_LATTICE))  # noqa: E731
            pieces = [(float(a), float(a + 1), at(a), at(a + 1))]
            out = []
            while pieces:
                lo, hi, slo, shi = pieces.pop()
                if slo == shi:
                    out.append((hi, slo))
                elif hi - lo <= 1.0 / 64:
                    out += [(0.5 * (lo + hi), slo), (hi, shi)]
                else:
                    mid = 0.5 * (lo + hi)
                    smid = at(mid)
                    pieces += [(mid, hi, smid, shi), (lo, mid, slo, smid)]
            out.sort(key=lambda p: p[0])
            out[-1] = (math.inf, out[-1][1])  # the upper lattice point itself belongs to the step above; t < inf always
            memo[key] = tuple(out)
        return memo[key]

    def contact_brake(self, state):
        """The brake with the contact set *state* (a :meth:`contact_state`): built as the base brake is, with the
        build input at the first value where the set was solved (a prediction sets the input's term to its own
        value). One build per set, cached."""
        if state not in self._contact_brakes:
            self._contact_brakes[state] = model_build.build_model(self._rebuilt_case(*self._contact_values[state]),
                                                                  projected=True)
        return self._contact_brakes[state]

    def variant_disc(self, changes: dict):
        """The disc modes of a variant: the configured plate's k and l (``nodal_circles``, ``max_nodal_diameters``) changed by *changes*.

        *changes* holds brake changes of :data:`~squeal.studies.gap.effects.DISC_CHANGES`; each
        one's effect varies the plate (:meth:`~squeal.studies.gap.effects.base.Effect.vary_plate`),
        then the plate's out-of-plane modes (:meth:`~squeal.studies.gap.effects.base.Effect.vary_modes`),
        and may add modes (:meth:`~squeal.studies.gap.effects.base.Effect.extra_modes`, stacked by
        :class:`~squeal.disc.CombinedModes`), in the library's order.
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
        varied = [(e, float(changes[e.change])) for e in EFFECTS.values() if e.swaps_disc and e.change in changes]
        plate = self.plate
        for e, value in varied:
            plate = e.vary_plate(plate, value)
        modes = plate.modes(nodal_circles=ks, max_nodal_diameters=L)
        for e, value in varied:
            modes = e.vary_modes(modes, plate, value, ks, L)
        extra = [m for m in (e.extra_modes(plate, value, ks, L) for e, value in varied) if m is not None]
        return CombinedModes((modes, *extra)) if extra else modes

    def system(self, disc: tuple = (), names: tuple = (), contact=None):
        """The projected system of the :meth:`variant` brake with the terms of the brake-level changes *names*.

        Each change's effect adds its terms and parameters
        (:meth:`~squeal.studies.gap.effects.base.Effect.add_terms`, in the library's order; changes
        that swap the disc and unknown names add none). Built once per disc variant and set of
        changes.
        """
        effects = [e for e in EFFECTS.values() if not e.swaps_disc and e.change in set(names)]
        key = (tuple(disc), tuple(e.name for e in effects), contact)
        if key in self._terms:
            return self._terms[key]
        model = self.variant(disc, contact)
        system = model.projected.system
        for e in effects:
            system = e.add_terms(system, model, self)
        self._terms[key] = system
        return system

    def spectrum(self, cond: Condition, changes: dict, participation: bool = False):
        """Brake modes at a condition with term changes, ascending in frequency (cached per model).

        Parameters
        ----------
        cond : Condition
            ``assembly_mode`` (Omega = 0, mu = 0) or ``squeal`` (its Omega, mu and line pressure).
        changes : dict
            Brake changes of the effects (:data:`~squeal.studies.gap.effects.CHANGES`, each in its
            effect's unit, e.g. ``pad_modulus`` in Pa): those that swap the disc are solved on the
            :meth:`variant` brake, the others set parameters of the projected system
            (:meth:`~squeal.studies.gap.effects.base.Effect.point_values`); absent keys keep the
            base model.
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
        contact = self.contact_state(changes)
        model = self.variant(disc, contact)
        ps = model.projected
        values = {}
        for name, value in changes.items():
            if name in DISC_CHANGES:
                continue
            if name not in CHANGES:
                raise ParameterError(f"unknown brake change '{name}'")
            values.update(CHANGES[name].point_values(float(value), cond))
        system = self.system(disc, tuple(changes), contact)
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
        self.disc_labels = (k_obs, l_obs)  # nodal circles and diameters of the disc observations (NaN: not identified)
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


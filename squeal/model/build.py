"""The analysis job behind ``squeal analyze``: build, reduce, couple, solve, report.

Steps (paper section 5): stationary model (the reference brake, or an imported one), static
contact at the line pressure (nodes that lift off drop out), Craig-Bampton reduction, disc
modes, the moving-load assembly of Eq. 24, and the complex eigen solve at every operating
point (mu, Omega). Everything needed to re-evaluate at new inputs is kept in
:class:`AnalysisModel`.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sps

from .case import Case, as_case
from .config import disc_from_config
from ..core.coupling import CoupledBrake, couple
from ..core.eigen import Spectrum, solve_standard, spectrum
from ..errors import ConfigError, ParameterError, nearest
from ..core.participation import EnergyPartition, ModeParticipation
from ..core.subspace import ProjectedSystem, project_modes
from ..core.mode_basis import ParametricReduction, pair_errors
from ..core.parametric_reduction import reduce_parametric
from ..core.region import Region, RegionSolve, solve_region
from .fe_brake import FEBrake
from pathlib import Path
from ..stationary.importing import check_contacts_on_disc, load_stationary
from ..stationary.brake import build_reference_brake
from ..stationary.brake_geometry import BrakeGeometry
from ..stationary.model import Damping
from ..stationary.contact import static_contact
from ..stationary.reduction import craig_bampton

__all__ = ["AnalysisModel", "OperatingResult", "RegionSolver", "build_model", "reference_brake", "static_contact_set", "solve_point", "solve_fe_point", "fe_reduction",
           "fe_region"]


@dataclass(frozen=True)
class AnalysisModel:
    """The assembled, parametric brake with what produced it.

    Attributes
    ----------
    brake : CoupledBrake or FEBrake
        The paper's moving-load model (Eq. 24) or an imported finite-element brake.
    projected : ProjectedSystem, ParametricReduction or None
        The fast path (built when asked for): the subspace projection of Eq. 24, or the mode-wise
        parametric reduction of an FE brake over its ``[reduction] parameters``.
    partition : EnergyPartition or None
        Disc/stationary energy shares (None for an FE brake: it has no disc modes).
    info : dict
        Sizes and times of the build steps (s).
    case : Case or None
        The configuration and its nominal points the model was built from (None: assembled by hand).
    """

    brake: CoupledBrake | FEBrake
    projected: ProjectedSystem | ParametricReduction | None
    partition: EnergyPartition | None
    info: dict = field(default_factory=dict)
    case: Case | None = None

    @property
    def system(self):
        """The full :class:`~squeal.core.parametric.ParametricSystem` (Eq. 24, or the imported QEP)."""
        return self.brake.system

    @property
    def is_fe(self) -> bool:
        """An imported finite-element brake (:class:`~squeal.model.fe_brake.FEBrake`)."""
        return isinstance(self.brake, FEBrake)

    def point(self, mu: float, omega: float, springs=None):
        return self.brake.system.point(mu, omega, springs)


@dataclass(frozen=True)
class OperatingResult:
    """The modes in the band at one operating point, with their participation.

    For an FE brake: no participation (no disc modes), the backward error of every pair, and the
    exact solve's :class:`~squeal.core.region.RegionSolve` (its coverage and second-pass checks).
    """

    spectrum: Spectrum
    participation: tuple[ModeParticipation, ...]
    backward_errors: np.ndarray | None = None
    region: RegionSolve | None = None

    def to_dict(self) -> dict:
        s = self.spectrum
        p = s.point
        return {
            "friction_coefficient": p.mu,
            "omega_rad_s": p.omega,
            "parameters": dict(p.values),
            "modes": [
                {
                    "frequency_hz": float(s.frequency_hz[i]),
                    "sigma_per_s": float(s.sigma[i]),
                    "noise_index": float(s.noise_index[i]),
                    "unstable": bool(s.unstable_mask()[i]),
                    **(self.participation[i].to_dict() if self.participation else {}),
                    **({"backward_error": float(self.backward_errors[i])} if self.backward_errors is not None else {}),
                }
                for i in range(len(s))
            ],
        }


def _stationary_from_config(cfg: dict):
    """(model, reference-brake wrapper or None)."""
    st = cfg["stationary"]
    wrapper = None
    where = cfg.get("_path", "configuration")
    d = cfg["disc"]
    if st["model"] == "import":
        model = load_stationary(st["table"], cfg.get("_base_dir", "."), where=where)
        contacts = Path(str(st["table"].get("contacts", "contacts.csv")))
        contacts = contacts if contacts.is_absolute() else Path(cfg.get("_base_dir", ".")) / contacts
        check_contacts_on_disc(model, d["inner_radius"], d["outer_radius"], d["thickness"], where=str(contacts))
    else:
        g = BrakeGeometry()  # the reference brake's pads must lie on the configured disc (checked before the build)
        if not d["inner_radius"] <= g.pad_inner_radius < g.pad_outer_radius <= d["outer_radius"]:
            raise ConfigError(
                f"{where}: [disc] the reference brake's pads cover r = {g.pad_inner_radius:g}..{g.pad_outer_radius:g} m, which must lie "
                f"on the disc, inner_radius..outer_radius = {d['inner_radius']:g}..{d['outer_radius']:g} m (another brake: "
                "[stationary] model = 'import')")

        springs = dict(cfg.get("springs", {}))
        factor = springs.pop("friction_layer_factor", st["friction_layer_factor"])  # terms like the springs
        pad = springs.pop("pad_modulus", st["pad_modulus"])
        wrapper = build_reference_brake(
            st["mesh"], pad, factor, springs or None,
            Damping("modal", cfg["analysis"]["stationary_damping_ratio"]), pad_anisotropy=st["pad_anisotropy"],
        )
        model = wrapper.model
    ratio = cfg["analysis"]["stationary_damping_ratio"]
    if model.damping.kind == "modal" and model.damping.ratio != ratio:
        model = dataclasses.replace(model, damping=dataclasses.replace(model.damping, ratio=ratio))
    springs = cfg.get("springs", {})
    for name in springs:
        if name not in model.spring_names:
            raise ConfigError(f"{where}: [springs] unknown stiffness '{name}'{nearest(name, model.spring_names)}")
    if springs:
        model = model.with_springs(**springs)
    model.check_spring_values(f"{where}: [springs]" if springs else where)  # against the model's own stiffness scale
    return model, wrapper


#: Keys of AnalysisModel.info written by the disc, assembly and projection steps.
_ASSEMBLY_INFO = ("disc_modes", "coupled_dofs", "seconds_assembly", "projected_dofs", "seconds_projection", "seconds_total")


def build_model(cfg: dict | Case, *, projected: bool | None = None, progress=None, stationary_from: AnalysisModel | None = None,
                disc=None) -> AnalysisModel:
    """Build the :class:`AnalysisModel` described by a validated configuration.

    Parameters
    ----------
    cfg : dict or Case
        From :func:`squeal.model.config.load_config` (or :func:`~squeal.model.config.default_config`),
        or its :class:`~squeal.model.case.Case`: the static contact is solved at
        ``case.contact_point``, the projection basis enriched at ``case.projection_point``.
    projected : bool, optional
        Build the subspace fast path (default: when ``[analysis] solver = "projected"``).
    progress : callable, optional
        ``progress(step_name)`` before each step.
    stationary_from : AnalysisModel, optional
        Reuse this model's (reduced) stationary model and contact set instead of building them
        from ``[stationary]``, ``[contact]`` and ``[reduction]``: e.g. to couple another disc.
    disc : disc modes, optional
        Couple these modes (any object of the disc protocol) instead of the ``[disc]`` section's.
    """
    case = as_case(cfg)
    cfg = case.config
    if "fe_brake" in cfg:
        if stationary_from is not None or disc is not None:
            raise ConfigError(f"{cfg.get('_path', 'configuration')}: an imported FE brake has no stationary model or disc to swap")
        return _build_fe(case, projected, progress or (lambda name: None))
    if stationary_from is not None:
        info = {k: v for k, v in stationary_from.info.items() if k not in _ASSEMBLY_INFO}
        return _assemble(case, stationary_from.brake.stationary, stationary_from.brake.contact_mask, info, projected,
                         progress or (lambda name: None), time.perf_counter(), disc)
    info = {}
    say = progress or (lambda name: None)
    t0 = time.perf_counter()
    say("stationary model")
    full, wrapper = _stationary_from_config(cfg)
    info["stationary_dofs"] = full.n
    info["seconds_stationary"] = time.perf_counter() - t0
    mask = None
    if cfg["contact"]["static"] and wrapper is not None:
        say("static contact")
        t = time.perf_counter()

        contact = _static_contact(case, wrapper)
        mask = contact.in_contact
        info["contact_nodes_total"] = int(mask.size)
        info["contact_nodes_active"] = int(mask.sum())
        info["contact_area_m2"] = float(contact.contact_area)
        info["seconds_contact"] = time.perf_counter() - t
        # nodes that lifted off are ordinary DOFs from here on (interior of the reduction)
        full = dataclasses.replace(full, contacts=full.contacts.subset(mask))
        mask = None
    band_lo, band_hi = case.band_hz
    stationary = full
    if not cfg["reduction"]["enabled"]:  # the reduction refuses a part held by nothing; unreduced, check here
        full.check_held(f"{cfg.get('_path', 'configuration')}: [reduction] enabled = false")
    if cfg["reduction"]["enabled"]:
        say("Craig-Bampton reduction")

        t = time.perf_counter()
        cut = cfg["reduction"]["cutoff_hz"] or None
        try:
            red = craig_bampton(full, cutoff_hz=cut, band_top_hz=band_hi, residual_vectors=cfg["reduction"]["residual_vectors"])
        except ParameterError as exc:
            n_q = sum(d == "q" for d in full.dof_direction)
            why = (f"the stationary model is already reduced ({n_q} generalised coordinates, e.g. exported by squeal)" if n_q
                   else "to analyse the stationary model unreduced")
            raise ParameterError(f"{exc}; {cfg.get('_path', 'configuration')}: {why}: set [reduction] enabled = false") from None
        stationary = red.model
        info["reduced_dofs"] = stationary.n
        info["fixed_interface_modes"] = red.n_modes
        info["residual_vectors"] = red.n_residual
        info["seconds_reduction"] = time.perf_counter() - t
    return _assemble(case, stationary, mask, info, projected, say, t0, disc)


def _assemble(case, stationary, mask, info, projected, say, t0, disc=None) -> AnalysisModel:
    """Disc modes (from ``[disc]`` unless given), Eq. 24 and (optionally) the projection, on a built stationary model."""
    cfg = case.config
    band_hi = case.band_hz[1]
    if disc is None:
        say("disc modes")
        disc = disc_from_config(cfg)
    say("assembly of Eq. 24")
    t = time.perf_counter()

    brake = couple(stationary, disc, contact_mask=mask)  # damping ratios become parameters (core.coupling)
    info["coupled_dofs"] = brake.n
    info["disc_modes"] = len(disc)
    info["seconds_assembly"] = time.perf_counter() - t
    use_proj = cfg["analysis"]["solver"] == "projected" if projected is None else projected
    proj = None
    if use_proj:
        say("projection basis")
        t = time.perf_counter()
        cut = cfg["analysis"]["projection_cutoff_hz"] or 1.2 * band_hi
        ref = brake.system.point(case.projection_point.mu, case.projection_point.omega)
        proj = project_modes(brake.system, cutoff_hz=cut, enrich_at=ref)
        info["projected_dofs"] = proj.basis.shape[1]
        info["seconds_projection"] = time.perf_counter() - t
    info["seconds_total"] = time.perf_counter() - t0
    return AnalysisModel(brake, proj, EnergyPartition(brake), info, case)


def fe_region(case: Case) -> Region:
    """The region of an FE brake's eigen solves: ``[analysis] band_hz`` x ``sigma_range_per_s``."""
    a = case.config["analysis"]
    return Region(*case.band_hz, *a["sigma_range_per_s"])


def fe_reduction(case: Case, *, ranges=None, mu: float | None = None, omega: float | None = None, progress=None,
                 workers: int | None = None) -> ParametricReduction:
    """The parametric reduction of the Case's FE brake.

    Over *ranges* ({name: (lower, upper)}; default: the ``[reduction] parameters`` over their
    ``[reduction] ranges``, else their declared ranges), every other parameter at the nominal point (``case.nominal``, or *mu*,
    *omega*; the declared nominal values), with the ``[reduction]`` tolerances.
    """
    cfg = case.config
    brake, r = cfg["fe_brake"], cfg["reduction"]
    if ranges is None:
        ranges = {name: r["ranges"].get(name, (brake.parameter(name).lower, brake.parameter(name).upper))
                  for name in r["parameters"]}
    for name, (lo, hi) in ranges.items():
        if name in brake.parameter_names:
            for v in (lo, hi):
                brake.parameter(name).check(v)
    base = brake.system.point(case.nominal.mu if mu is None else mu, case.nominal.omega if omega is None else omega)
    workers = r["workers"] if workers is None else workers

    def run(mapper=None):
        return reduce_parametric(brake.system, fe_region(case), ranges, base=base,
                                 eigenvalue_rtol=r["eigenvalue_tolerance"], backward_tol=r["backward_error_tolerance"],
                                 max_snapshots=r["max_snapshots"], cluster_rtol=r["cluster_tolerance"],
                                 veer_rtol=r["veering_tolerance"],
                                 n_train=r["training_points"], per_step=workers, mapper=mapper, progress=progress)

    if workers <= 1:
        return run()
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from ..threads import worker_env

    # one pool for every step (spawned workers with one BLAS thread each); snapshot solves in parallel
    with worker_env(1), ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        return run(lambda fn, args: [f.result() for f in [pool.submit(fn, *a) for a in args]])


def _static_contact(case: Case, wrapper, values=None):
    """The static contact of the reference brake *wrapper* at the case's contact point and line pressure
    (*values*: term values on top of the model's, e.g. ``{"pad_modulus": 5e9}``)."""
    at = case.contact_point
    return static_contact(wrapper, case.config["contact"]["line_pressure_pa"], mu=at.mu, omega=at.omega, springs=values)


def reference_brake(cfg: dict | Case):
    """The configured reference brake (:class:`~squeal.stationary.brake.ReferenceBrake`) on which the build solves
    the static contact; ``None`` where it solves none (an imported stationary model or FE brake, or
    ``[contact] static = false``)."""
    case = as_case(cfg)
    cfg = case.config
    if "fe_brake" in cfg or not cfg["contact"]["static"] or cfg["stationary"]["model"] == "import":
        return None
    return _stationary_from_config(cfg)[1]


def static_contact_set(cfg: dict | Case, values=None, *, reference=None) -> np.ndarray | None:
    """The nodes in contact after the static contact the build solves (a boolean mask over the contact nodes).

    *values*: term values on top of the configured ones (``pad_modulus``, ``friction_layer_factor``,
    the springs): the stationary model is exactly linear in its terms, so this is the set of the
    brake built with those values. *reference*: the configured :func:`reference_brake`, to skip its
    assembly. ``None`` where the build solves none. Costs the contact solve, no reduction.
    """
    case = as_case(cfg)
    wrapper = reference_brake(case) if reference is None else reference
    if wrapper is None:
        return None
    return np.asarray(_static_contact(case, wrapper, values).in_contact, dtype=bool)


def _build_fe(case: Case, projected, say) -> AnalysisModel:
    cfg = case.config
    brake = cfg["fe_brake"]
    t0 = time.perf_counter()
    info = {"fe_dofs": brake.n, "fe_terms": len(brake.terms)}
    use = cfg["analysis"]["solver"] == "reduced" if projected is None else projected
    red = None
    if use:
        say(f"parametric reduction over {', '.join(cfg['reduction']['parameters'])}")
        red = fe_reduction(case, progress=say)
        info.update(reduced_modes=red.modes, reduced_basis=red.size, snapshots=len(red.snapshots),
                    reduction_converged=red.converged, seconds_reduction=red.seconds)
    info["seconds_total"] = time.perf_counter() - t0
    return AnalysisModel(brake, red, None, info, case)


@dataclass(frozen=True)
class RegionSolver:
    """The exact sparse region solve of a parametric system as a model with ``point()`` and ``solve()``
    (as a :class:`~squeal.core.parametric_reduction.ParametricReduction` has): e.g. for a sweep of the full FE brake."""

    system: object
    region: Region

    @property
    def parameter_names(self):
        return self.system.parameter_names

    @property
    def nominal_values(self):
        return self.system.nominal_values

    def point(self, mu: float, omega: float, values=None):
        return self.system.point(mu, omega, values)

    def fingerprint_arrays(self):
        """The arrays a result depends on (for a resume check): every term's matrix."""
        for key in ("M", "C", "K"):
            for _, A in getattr(self.system, key):
                A = sps.csr_matrix(A)
                yield A.data
                yield A.indices
                yield A.indptr

    def solve_region(self, point) -> RegionSolve:
        """The :class:`~squeal.core.region.RegionSolve` at *point* (refused unless its discs covered the region)."""
        M, D, K = self.system.matrices(point)
        r = solve_region(M, D, K, self.region)
        if not r.covered:
            raise ParameterError(f"the region solve at {point} did not cover the region {r.region}")
        return r

    def solve(self, point, solver=None, left: bool = False, vectors: bool = True) -> Spectrum:
        r = self.solve_region(point)
        return Spectrum(r.eigenvalues, r.vectors if vectors else None, None, point, self.system.labels)


def solve_fe_point(model: AnalysisModel, point, *, use_reduction: bool | None = None) -> OperatingResult:
    """All eigenvalues of an FE brake in its region at *point*: the exact sparse region solve (or the reduction)."""
    use = model.projected is not None if use_reduction is None else use_reduction
    if use:
        s = model.projected.solve(point)
        eta = pair_errors(model.system, point, s.eigenvalues, s.vectors).backward_errors
        return OperatingResult(s, (), eta)
    r = RegionSolver(model.system, fe_region(model.case)).solve_region(point)
    return OperatingResult(Spectrum(r.eigenvalues, r.vectors, None, point, model.system.labels), (), r.backward_errors, r)


def solve_point(model: AnalysisModel, point, band_hz=(0.0, np.inf), *, solver=solve_standard,
                use_projection: bool | None = None) -> OperatingResult:
    """Spectrum in *band_hz* at *point* with the participation of every mode."""
    if model.is_fe:
        r = solve_fe_point(model, point, use_reduction=use_projection)
        keep = np.flatnonzero((r.spectrum.frequency_hz >= band_hz[0]) & (r.spectrum.frequency_hz <= band_hz[1]))
        return OperatingResult(r.spectrum.select(keep), (), r.backward_errors[keep], r.region)
    use = model.projected is not None if use_projection is None else use_projection
    if use:
        s = model.projected.solve(point, solver)
    else:
        s = spectrum(model.brake.system.at(point), solver, point=point)
    s = s.band(*band_hz)
    springs = dict(point.values)
    parts = tuple(model.partition.many(s.eigenvalues, s.vectors, springs)) if len(s) else ()
    return OperatingResult(s, parts)

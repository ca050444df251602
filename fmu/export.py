"""``squeal fmu build``: the FMU of a configuration (build the projected model, then the FMU)."""

from __future__ import annotations

import time

from squeal.model import build as model_build
from squeal.model.case import Case, as_case
from squeal.errors import ParameterError

from .build import _model_identifier, build_fmu

__all__ = ["build_from_config"]


def build_from_config(cfg: dict | Case, path, *, n_outputs: int = 20, model_name: str = "SquealBrake", progress=None,
                      model=None, fmi_version: int = 2):
    """``squeal fmu build``: model_build.build_model(cfg, projected=True), then :func:`fmu.build.build_fmu` of its projected system.

    For an imported FE brake the FMU is that of its parametric reduction (``[reduction]
    parameters`` are the inputs, over their ``[reduction] ranges`` or declared ranges); a reduction that did not reach its
    tolerances is refused.

    Every named parameter of the projected system becomes an input (the springs) or a fixed
    parameter (the damping ratios; exact, as every term of the operators is frozen),
    the band limits are the Case's ``band_hz`` (``[analysis] band_hz``), the start values of mu and
    Omega its ``fmu_start`` (the first ``friction_coefficient`` and the first ``disc_speeds``;
    :class:`squeal.model.case.Case`). *cfg* is a configuration or its Case. Returns (path, info).
    """
    case = as_case(cfg)
    say = progress or (lambda step: None)
    # refuse bad arguments before the (long) model build
    if isinstance(n_outputs, bool) or not isinstance(n_outputs, int) or not 1 <= n_outputs <= 10000:
        raise ParameterError(f"n_outputs must be an integer in [1, 10000] but found {n_outputs!r}")
    if not str(path).endswith(".fmu"):
        raise ParameterError(f"the FMU path must end in .fmu but found '{path}'")
    if fmi_version not in (2, 3):
        raise ParameterError(f"fmi_version must be 2 or 3 but found {fmi_version!r}")
    _model_identifier(model_name)
    t0 = time.perf_counter()
    if model is None:
        model = model_build.build_model(case, projected=True, progress=say)
    if model.projected is None:
        raise ParameterError("build_from_config: the model has no projected system")
    start = case.fmu_start
    say("FMU")
    t1 = time.perf_counter()
    if model.is_fe:  # the parametric reduction: inputs are its varied parameters
        red = model.projected
        if not red.converged:
            last = red.steps[-1]
            raise ParameterError(
                f"the reduction of {model.brake.name} did not reach its tolerances in {len(red.snapshots)} snapshots "
                f"(estimated eigenvalue error {last.max_eigenvalue_error:.2e}, backward error {last.max_backward_error:.2e}): "
                "an FMU of it could return wrong eigenvalues; raise [reduction] max_snapshots or loosen the tolerances")
        omega = start.omega if "Omega" in red.varied and red.ranges[red.varied.index("Omega")][1] <= start.omega <= \
            red.ranges[red.varied.index("Omega")][2] else None
        out = build_fmu(red, path, n_outputs=n_outputs, band_hz=case.band_hz,
                        mu=start.mu if "mu" in red.varied else None, omega=omega,
                        model_name=model_name, fmi_version=fmi_version)
    else:
        out = build_fmu(model.projected.system, path, n_outputs=n_outputs, band_hz=case.band_hz,
                        mu=start.mu, omega=start.omega,
                        model_name=model_name, fmi_version=fmi_version)
    info = {**model.info, "seconds_fmu": time.perf_counter() - t1, "seconds_fmu_total": time.perf_counter() - t0}
    return out, info

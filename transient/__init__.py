"""transient: time-domain verification of the moving-load squeal analysis (docs/formulation.md, ladder rungs 5-6).

* :func:`simulate` / :func:`simulate_system`: integrate Eq. 24 (the first-order pencil of the
  eigen solve) from a given state with ``solve_ivp`` (or exact ``expm`` stepping);
* :class:`DiscFrameModel`: the original disc-frame equations, without the transformation of
  Eq. 19 (moving contact points, time-varying coupling), same physical outputs;
* :func:`estimate_mode`, :func:`matrix_pencil`, :func:`envelope_fit`: growth rate and frequency
  from the records alone, with an uncertainty;
* :class:`ContactModel`, :func:`limit_cycle`: contact that cannot pull, saturation into a limit cycle;
* :func:`verify`, :func:`plot_verification`: predicted unstable modes against both simulations;
* :func:`verify_system`: the same for any (large, sparse) second-order system, e.g. an imported FE
  brake, integrated untransformed by implicit Pade stepping with sparse LUs (:class:`PadeStepper`);
* :func:`band_filter` / :class:`SpectralFilter`: integration restricted to the invariant subspace
  of the band (the reduced reference brake's unstable friction-layer modes above 16 kHz removed);
* :func:`benchmark_expm`: solve_ivp against exact matrix-exponential stepping.

Every integration is bounded (:class:`Limits`); bad input raises a
:class:`~squeal.errors.SquealError` (a ValueError).
"""

from .contact import ContactModel, LimitCycle, limit_cycle, preload_from_pressure
from .discframe import DiscFrame, DiscFrameModel
from .errors import IntegrationLimitError, NoUnstableModeError, TransientError
from .filtering import FilterLog, SpectralFilter, band_filter
from .estimate import EnvelopeFit, ModeEstimate, Poles, envelope_fit, estimate_mode, matrix_pencil
from .integrate import Limits, Response
from .rational import PadeStepper
from .linear import (LinearModel, benchmark_expm, brake_observation, dof_state, mode_state, random_state,
                     simulate, simulate_system)
from .verify import ModeCheck, VerificationResult, plot_verification, span_for, verify, verify_system

__all__ = [
    "ContactModel", "LimitCycle", "limit_cycle", "preload_from_pressure",
    "DiscFrame", "DiscFrameModel",
    "IntegrationLimitError", "NoUnstableModeError", "TransientError",
    "FilterLog", "SpectralFilter", "band_filter",
    "EnvelopeFit", "ModeEstimate", "Poles", "envelope_fit", "estimate_mode", "matrix_pencil",
    "Limits", "Response",
    "LinearModel", "benchmark_expm", "brake_observation", "dof_state", "mode_state", "random_state", "simulate",
    "simulate_system",
    "ModeCheck", "VerificationResult", "plot_verification", "span_for", "verify", "verify_system",
    "PadeStepper",
]

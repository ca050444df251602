"""Squeal propensity under parameter scatter (``squeal propensity``).

Monte Carlo over uncertain inputs (friction coefficient, friction-material modulus, interface
stiffnesses, damping ratios, disc speed) of the parametric brake model: each sample is a
re-evaluation of the projected system (a weighted sum of stored matrices and one eigenvalue
solve), never a re-assembly. Out: the probability of at least one unstable mode per frequency
band with a confidence interval, noise-index distributions, the band-by-band comparison with
Table IV, and Sobol' indices (SALib) per input; on all local cores or a Dask cluster, streamed to
a JSON-lines file so that an interrupted run resumes.

* :mod:`.spec`: distributions, the ``[propensity]`` configuration, the design;
* :mod:`.run`: evaluators, executors, streaming and resume, :func:`run_propensity`;
* :mod:`.results`: :class:`PropensityResult`, intervals, Sobol' indices; :mod:`.plots`.
"""

from .results import PropensityResult, binomial_interval
from .run import DaskExecutor, LocalExecutor, SerialExecutor, SystemEvaluator, brake_evaluator, read_stream, run_propensity
from .spec import DISTRIBUTIONS, Distribution, PropensitySpec, check_inputs, design, spec_from_config

__all__ = ["PropensityResult", "PropensitySpec", "Distribution", "DISTRIBUTIONS", "SystemEvaluator", "brake_evaluator",
           "LocalExecutor", "SerialExecutor", "DaskExecutor", "run_propensity", "read_stream", "design",
           "spec_from_config", "check_inputs", "binomial_interval"]

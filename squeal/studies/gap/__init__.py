"""Sim-to-real gap diagnosis (issue 8): where the model disagrees with test data, which unmodelled
effect causes it, and how far the gap shrinks when that effect is added.

``diagnose(measurements, GapModel.from_config(cfg))`` pairs observations with predictions
(:mod:`~squeal.studies.gap.pairing`), groups the residuals (:mod:`~squeal.studies.gap.where`), fits every
candidate effect of :mod:`~squeal.studies.gap.effects` (one module per effect) with cross-validation
and an information criterion (:mod:`~squeal.studies.gap.diagnose`) and says which one beats noise,
or ``none``.
"""

from .diagnose import DiagnosisResult, EffectResult, Evaluation, diagnose, evaluate
from .effects import EFFECTS, Effect, Evaluator, Parameter
from .data import Condition, Observations, Predictions
from .model import Context, GapModel
from .pairing import DEFAULT_CAP, Pairing, gap, pair

__all__ = [
    "DEFAULT_CAP", "EFFECTS", "Condition", "Context", "DiagnosisResult", "Effect", "EffectResult", "Evaluation", "Evaluator",
    "GapModel", "Observations", "Pairing", "Parameter", "Predictions", "diagnose", "evaluate", "gap", "pair",
]

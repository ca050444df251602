"""squeal: disc-brake squeal by the moving-load complex eigenvalue method."""

from .disc import AnnularPlate, InnerEdge, PlateModes
from .errors import ConfigError, MeasurementError, ParameterError, SquealError

__version__ = "0.1.0"

__all__ = ["AnnularPlate", "InnerEdge", "PlateModes", "SquealError", "ParameterError", "ConfigError", "MeasurementError"]

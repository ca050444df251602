"""Disc models: anything that gives mass-normalised modes with surface displacements at points."""

from .axisymmetric import AxisymmetricModes, HubSupport, TopHatDisc
from .combined import CombinedModes
from .inplane import InPlaneDisc, InPlaneEdge, InPlaneModes
from .mindlin import MindlinModes, MindlinPlate
from .plate import AnnularPlate, InnerEdge, PlateModes
from .protocol import MODE_KINDS, DiscModes

__all__ = ["AnnularPlate", "InnerEdge", "PlateModes", "MindlinPlate", "MindlinModes", "InPlaneDisc", "InPlaneEdge", "InPlaneModes",
           "TopHatDisc", "HubSupport", "AxisymmetricModes", "CombinedModes",
           "DiscModes", "MODE_KINDS"]

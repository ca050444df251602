"""Disc models: anything that gives mass-normalised modes with surface displacements at points."""

from .plate import AnnularPlate, InnerEdge, PlateModes

__all__ = ["AnnularPlate", "InnerEdge", "PlateModes"]

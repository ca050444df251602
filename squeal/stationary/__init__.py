"""Stationary components: the finite-element model of pads, calliper, carrier, pins and piston."""

from .model import DIRECTIONS, Contacts, Damping, Nodes, SpringTerm, StationaryModel, spring, stiffness_terms

__all__ = ["DIRECTIONS", "Contacts", "Damping", "Nodes", "SpringTerm", "StationaryModel", "spring", "stiffness_terms"]

"""The virtual rig: blind measurement sets from physics the diagnosis does not share code with.

:func:`generate_case` draws an effect's size, computes the true test data and adds measurement
noise; :func:`write_case` writes the CSV (and the base model's TOML). The rig never imports
:mod:`squeal.studies.gap` (the diagnosis), nor the disc models the diagnosis fits
(:mod:`squeal.disc.mindlin`, :mod:`squeal.disc.inplane`).
"""

from .cases import EFFECTS, VARIANTS, RigCase, generate_case, write_case
from .measure import Noise, Row, observe, to_csv
from .ritz import AsymmetricDisc, HarmonicDisc, PointMass, RitzModes, RitzPlate
from .rotating import CentrifugalPrestress

__all__ = ["EFFECTS", "VARIANTS", "RigCase", "generate_case", "write_case", "Noise", "Row", "observe", "to_csv",
           "AsymmetricDisc", "HarmonicDisc", "PointMass", "RitzModes", "RitzPlate", "CentrifugalPrestress"]

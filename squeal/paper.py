"""Data of the paper shipped with the package: Table IV, the experimental squeal bands.

Cao, Ouyang, Friswell & Mottershead, Int. J. Numer. Meth. Engng 61 (2004) 1546-1563; the
file is ``squeal/data/paper_table4_squeal.csv``.
"""

from __future__ import annotations

import csv
from importlib import resources

__all__ = ["table4_bands"]


def table4_bands() -> list[dict]:
    """Table IV of the paper (experimental squeal bands, kHz, and levels, dB), shipped with the package."""
    text = resources.files("squeal").joinpath("data/paper_table4_squeal.csv").read_text(encoding="utf-8")
    rows = [r for r in csv.DictReader(line for line in text.splitlines() if not line.startswith("#"))]
    return [{"low_hz": 1e3 * float(r["band_low_khz"]), "high_hz": 1e3 * float(r["band_high_khz"]),
             "level_db": float(r["highest_noise_level_db"])} for r in rows]

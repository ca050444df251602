"""``squeal analyze`` against the paper: the predicted unstable frequencies band by band against Table IV."""

from __future__ import annotations

import numpy as np

from ..paper import table4_bands

__all__ = ["compare_table4"]


def compare_table4(unstable_hz, shift_hz: float = 200.0, tolerance_hz: float = 100.0) -> list[dict]:
    """Band by band: the nearest predicted unstable frequency to each Table IV band shifted by *shift_hz*.

    A band counts as hit when an unstable frequency lies within the shifted band widened by
    *tolerance_hz* on both sides (the paper reads its figures to about 0.1 kHz).
    """
    f = np.asarray(sorted(unstable_hz), dtype=float)
    out = []
    for b in table4_bands():
        lo, hi = b["low_hz"] + shift_hz, b["high_hz"] + shift_hz
        if f.size:
            dist = np.where(f < lo, lo - f, np.where(f > hi, f - hi, 0.0))
            i = int(np.argmin(dist))
            nearest_f, d = float(f[i]), float(dist[i])
        else:
            nearest_f, d = float("nan"), float("inf")
        out.append({**b, "target_low_hz": lo, "target_high_hz": hi, "nearest_unstable_hz": nearest_f,
                    "distance_hz": d, "hit": d <= tolerance_hz})
    return out

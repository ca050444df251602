"""Several disc-mode sets seen as one: e.g. the plate's out-of-plane modes with the in-plane modes.

The coupling (:func:`squeal.core.coupling.couple`) needs only the mode protocol
(:class:`~squeal.disc.protocol.DiscModes`: ``kind``, ``k``, ``l``, ``omega`` in rad/s,
``damping_ratio`` and ``surface_displacements``), and so do the parts. Modes of different
models are orthogonal by construction when their kinds differ (out-of-plane and in-plane motion
of a symmetric disc do not couple in the mass), so they can be stacked. Labels stay unique
because the coupling keys each mode by (kind, k, l).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from .protocol import DiscModes

__all__ = ["CombinedModes"]


@dataclass(frozen=True)
class CombinedModes:
    """The modes of *parts* (:class:`~squeal.disc.protocol.DiscModes`) in order, as one set (itself one).

    Parameters
    ----------
    parts : tuple
        Modes objects (:class:`~squeal.disc.PlateModes`, ``MindlinModes``, ``InPlaneModes``,
        ``AxisymmetricModes``); (kind, k, l) must be unique over all of them.
    """

    parts: tuple

    def __post_init__(self):
        parts = tuple(self.parts)
        if not parts:
            raise ParameterError("CombinedModes: expected at least one modes object but found none")
        for i, p in enumerate(parts):
            if not isinstance(p, DiscModes):
                raise ParameterError(f"CombinedModes: part {i} ({type(p).__name__}) is not a disc-mode set (DiscModes)")
        object.__setattr__(self, "parts", parts)
        keys = list(zip(self.kind, self.k.tolist(), self.l.tolist()))
        if len(set(keys)) != len(keys):
            dup = next(key for key in keys if keys.count(key) > 1)
            raise ParameterError(f"CombinedModes: mode {dup} (kind, k, l) appears twice")

    def __len__(self) -> int:
        return sum(len(p.k) for p in self.parts)

    def _cat(self, name) -> np.ndarray:
        return np.concatenate([np.broadcast_to(np.asarray(getattr(p, name)), (len(p.k),)) for p in self.parts])

    @property
    def k(self) -> np.ndarray:
        return self._cat("k").astype(int)

    @property
    def l(self) -> np.ndarray:
        return self._cat("l").astype(int)

    @property
    def omega(self) -> np.ndarray:
        """Natural frequencies (rad/s)."""
        return self._cat("omega").astype(float)

    @property
    def frequency_hz(self) -> np.ndarray:
        """Natural frequencies in Hz (display only)."""
        return self.omega / (2.0 * math.pi)

    @property
    def damping_ratio(self) -> np.ndarray:
        return self._cat("damping_ratio").astype(float)

    @property
    def kind(self) -> np.ndarray:
        """'out_of_plane', 'in_plane_radial' or 'in_plane_tangential' per mode."""
        return np.concatenate([np.asarray(p.kind, dtype=object) for p in self.parts])

    def labels(self) -> list[str]:
        """'(k,l)' for out-of-plane modes, 'kind(k,l)' otherwise."""
        return [f"({k},{l})" if t == "out_of_plane" else f"{t}({k},{l})" for t, k, l in zip(self.kind, self.k, self.l)]

    def surface_displacements(self, r, theta, side) -> tuple[np.ndarray, np.ndarray]:
        """Normal and tangential surface displacements, shape (n_points, n_modes), parts side by side."""
        out = [p.surface_displacements(r, theta, side) for p in self.parts]
        return (np.hstack([np.asarray(o[0], dtype=complex) for o in out]),
                np.hstack([np.asarray(o[1], dtype=complex) for o in out]))

    def select(self, mask) -> "CombinedModes":
        """The subset where *mask* (boolean or index array over all modes) holds."""
        keep = np.zeros(len(self), dtype=bool)
        keep[np.arange(len(self))[mask]] = True
        parts, start = [], 0
        for p in self.parts:
            n = len(p.k)
            sub = keep[start:start + n]
            if sub.any():
                parts.append(p.select(sub))
            start += n
        return CombinedModes(tuple(parts))

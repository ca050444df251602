"""The disc-mode contract: what every disc model returns and all the coupling reads of it.

A disc model (:class:`~squeal.disc.PlateModes`, :class:`~squeal.disc.MindlinModes`,
:class:`~squeal.disc.InPlaneModes`, :class:`~squeal.disc.AxisymmetricModes`,
:class:`~squeal.disc.CombinedModes`) gives mass-normalised complex modes ``e^{i l phi}`` of the
disc at rest, each labelled by (kind, k, l), unique within the set. The Eq. 24 coupling
(:func:`squeal.core.coupling.couple`), the transient verifier and the studies read a disc only
through :class:`DiscModes`; a new disc model satisfies it and nothing downstream changes.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from ..errors import ParameterError, nearest

__all__ = ["DiscModes", "MODE_KINDS", "check_disc_modes"]

#: The kinds of disc mode, by the displacement component that dominates the mode's kinetic
#: energy: u_z (out of plane), u_r (in-plane radial), u_theta (in-plane tangential).
MODE_KINDS = ("out_of_plane", "in_plane_radial", "in_plane_tangential")


@runtime_checkable
class DiscModes(Protocol):
    """A set of disc modes, the disc input of the coupling (Eq. 18-20).

    Attributes
    ----------
    kind : ndarray of str, shape (n_modes,)
        ``'out_of_plane'``, ``'in_plane_radial'`` or ``'in_plane_tangential'`` (:data:`MODE_KINDS`).
    k : ndarray of int, shape (n_modes,)
        Order of the mode within its kind: the number of nodal circles of a plate mode (k = 0
        the lowest of its |l| family, rigid-body shapes included); for the in-plane plate model
        the ascending index within its in-plane |l| family, for the axisymmetric solid within
        its (kind, |l|) family. No offset: the kind is its own field.
    l : ndarray of int, shape (n_modes,)
        Signed nodal diameters: the mode shape goes as e^{i l phi}; every l != 0 has its
        partner -l of the same (kind, k) and frequency.
    omega : ndarray of float, shape (n_modes,)
        Natural frequencies omega (rad/s), >= 0.
    frequency_hz : ndarray of float, shape (n_modes,)
        omega / 2 pi (Hz), for display only.
    damping_ratio : ndarray of float, shape (n_modes,)
        Modal damping ratio xi of each mode (dimensionless).

    Methods
    -------
    surface_displacements(r, theta, side) -> (normal, tangential)
        Complex displacement of each mode at friction-face points (r in m, theta in rad in the
        disc frame, side +1 for z = +h/2 and -1 for z = -h/2), each of shape (n_points,
        n_modes) in m/sqrt(kg): ``normal`` is u_z (the matrix S of Eq. 18), ``tangential``
        u_theta.
    labels() -> list of str
        Display labels, one per mode (e.g. ``'(0,-3)'``).
    select(mask) -> DiscModes
        The modes where *mask* (boolean or index array) holds, of the same type.
    __len__() -> int
        n_modes.
    """

    @property
    def kind(self) -> np.ndarray: ...

    @property
    def k(self) -> np.ndarray: ...

    @property
    def l(self) -> np.ndarray: ...

    @property
    def omega(self) -> np.ndarray: ...

    @property
    def frequency_hz(self) -> np.ndarray: ...

    @property
    def damping_ratio(self) -> np.ndarray: ...

    def surface_displacements(self, r, theta, side) -> tuple[np.ndarray, np.ndarray]: ...

    def labels(self) -> list[str]: ...

    def select(self, mask) -> "DiscModes": ...

    def __len__(self) -> int: ...


def check_disc_modes(disc) -> list[str]:
    """Check *disc* against :class:`DiscModes` and return the kind of each mode as a list.

    Raises
    ------
    ParameterError
        When an attribute of the protocol is missing, a kind is not one of :data:`MODE_KINDS`,
        or (kind, k, l) is not unique.
    """
    if not isinstance(disc, DiscModes):
        missing = [name for name in ("kind", "k", "l", "omega", "frequency_hz", "damping_ratio", "surface_displacements",
                                     "labels", "select", "__len__") if not hasattr(disc, name)]
        raise ParameterError(f"disc: {type(disc).__name__} is not a disc-mode set (squeal.disc.protocol.DiscModes): "
                             f"it has no {', '.join(missing)}")
    kinds = [str(x) for x in disc.kind]
    n = len(disc.k)
    if len(kinds) != n or len(disc.l) != n:
        raise ParameterError(f"disc: kind, k and l must have one entry per mode but found {len(kinds)}, {n}, {len(disc.l)}")
    for x in kinds:
        if x not in MODE_KINDS:
            raise ParameterError(f"disc mode kind '{x}'{nearest(x, MODE_KINDS)}; valid: {list(MODE_KINDS)}")
    seen: dict = {}
    for i, key in enumerate(zip(kinds, (int(x) for x in disc.k), (int(x) for x in disc.l))):
        if key in seen:
            raise ParameterError(f"disc modes {seen[key]} and {i} have the same label {key}: (kind, k, l) must be unique")
        seen[key] = i
    return kinds

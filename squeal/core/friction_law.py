"""A velocity-dependent friction law, linearised: mu(v) = mu0 + mu' (v - v0).

At contact node j the pad is pulled along theta by f_j = d mu(v_j) N_j, with N_j the static
normal force of the node and v_j = d Omega r_j - (pad velocity along theta) the sliding speed
(d = sign Omega). A small pad velocity q'_j (theta) changes the force by
``delta f_j = d mu' N_j delta v_j = -mu' N_j q'_j`` (d^2 = 1), which moved to the left-hand side of
``M x'' + C x' + K x = f`` is a damping term ``+mu' N_j`` on the pad's theta DOF of node j: a
friction coefficient falling with speed (mu' < 0) is negative damping (the classical
Stribeck-slope mechanism). The disc's own tangential surface velocity in the sliding speed is
left out (it is a factor h/2 |l|/r smaller for the bending modes that squeal).

The coupled coordinates of :mod:`squeal.core.coupling` carry the pad's theta DOFs at the active
contacts directly (``xi = [u_p, v_p, y, x_o]``), so the term is diagonal in xi.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..stationary.contact import pad_preload

__all__ = ["normal_forces", "velocity_slope_term"]


def normal_forces(brake, line_pressure: float, piston_area: float) -> np.ndarray:
    """Static normal force per active contact node (N): ``p A`` shared equally by each pad's nodes.

    :func:`squeal.stationary.contact.pad_preload`, the static forces the transient module's
    contact model (:func:`transient.contact.preload_from_pressure`) uses too.
    """
    return pad_preload(brake.stationary, line_pressure, piston_area, brake.contact_mask)


def velocity_slope_term(brake, forces: np.ndarray, basis: np.ndarray | None = None) -> np.ndarray:
    """dC/dmu' (N s/m per s/m = N): the unit-slope damping matrix ``diag(N_j)`` on the pad theta DOFs.

    The term of the friction slope mu' (s/m) in C: a term of an affine operator with coefficient mu'.

    Parameters
    ----------
    brake : CoupledBrake
    forces : ndarray (j,)
        Normal force of each active contact (N), e.g. :func:`normal_forces`.
    basis : ndarray, optional
        Projection basis (``ProjectedSystem.basis``): the term is returned as ``V^T C V``.
    """
    j = int(np.sum(brake.contact_mask))
    forces = np.asarray(forces, dtype=float)
    if forces.shape != (j,) or not np.all(np.isfinite(forces)):
        raise ParameterError(f"forces: expected ({j},) finite values but found shape {forces.shape}")
    C = np.zeros((brake.n, brake.n))
    idx = j + np.arange(j)  # the v (theta) block of xi
    C[idx, idx] = forces
    if basis is not None:
        C = basis.conj().T @ C @ basis
        if np.iscomplexobj(C) and np.abs(C.imag).max() <= 1e-12 * max(np.abs(C).max(), 1e-300):
            C = np.ascontiguousarray(C.real)
    return C

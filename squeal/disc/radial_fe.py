"""Conforming radial finite elements of the annular Kirchhoff plate, one nodal-diameter family at a time.

The Bessel solver in :mod:`squeal.disc.plate` computes the exact natural frequencies as roots of
the frequency determinant. Roots of a transcendental function are easy to miss (two close roots
between two samples) or to duplicate; this module supplies what makes the search safe: a
conforming (C1, cubic Hermite) Rayleigh-Ritz discretisation of the same radial problem. Its
eigenvalues are upper bounds of the exact ones, converge as h^4, and come with the right count,
so each Bessel root is sought in a bracket of its own just below its finite-element estimate.

For ``w = W(r) cos(n theta)`` the energies per unit angle factor are (Leissa, *Vibration of
Plates*, ch. 2)::

    U = D/2 int [ (W'' + W'/r - n^2 W/r^2)^2
                  - 2(1-nu) ( W'' (W'/r - n^2 W/r^2) - n^2 (W'/r - W/r^2)^2 ) ] r dr
        + k_w a W(a)^2 / 2 + k_phi a W'(a)^2 / 2
    T = rho h omega^2 / 2 int W^2 r dr
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

__all__ = ["radial_fe_eigenvalues"]

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(6)


def _hermite(xi: np.ndarray, h: float):
    """Cubic Hermite shape functions on [0, 1] and their r-derivatives for element length h.

    Returns arrays of shape (3, 4, len(xi)): value, first and second derivative, for the
    DOFs (W_1, W'_1, W_2, W'_2).
    """
    n = np.empty((3, 4, xi.size))
    n[0] = [1 - 3 * xi**2 + 2 * xi**3, h * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3, h * (-(xi**2) + xi**3)]
    n[1] = [(-6 * xi + 6 * xi**2) / h, 1 - 4 * xi + 3 * xi**2, (6 * xi - 6 * xi**2) / h, -2 * xi + 3 * xi**2]
    n[2] = [(-6 + 12 * xi) / h**2, (-4 + 6 * xi) / h, (6 - 12 * xi) / h**2, (-2 + 6 * xi) / h]
    return n


def radial_fe_eigenvalues(
    n: int,
    a: float,
    b: float,
    flexural_rigidity: float,
    mass_per_area: float,
    poissons_ratio: float,
    translational_stiffness: float,
    rotational_stiffness: float,
    elements: int,
    count: int | None = None,
) -> np.ndarray:
    """Eigenvalues omega^2 (rad^2/s^2, ascending) of the radial plate problem of order *n*.

    Parameters
    ----------
    n : int
        Number of nodal diameters, ``|l|``.
    a, b : float
        Inner and outer radius (m); the outer edge is free.
    flexural_rigidity : float
        D = E h^3 / (12 (1 - nu^2)) (N m).
    mass_per_area : float
        rho h (kg/m^2).
    poissons_ratio : float
        nu.
    translational_stiffness, rotational_stiffness : float
        Inner-edge springs per metre of edge, k_w (N/m^2) and k_phi (N/rad); ``inf`` clamps.
    elements : int
        Number of equal cubic Hermite elements.
    count : int, optional
        Return only the lowest *count* eigenvalues (faster).
    """
    nu = poissons_ratio
    h = (b - a) / elements
    xi = 0.5 * (_GAUSS_X + 1.0)
    N0, N1, N2 = _hermite(xi, h)  # (4, q): the same on every element of the uniform mesh
    r = a + h * (np.arange(elements)[:, None] + xi[None, :])  # (e, q)
    w = 0.5 * _GAUSS_W * h * r
    kap_r = np.broadcast_to(N2, (elements,) + N2.shape)  # (e, 4, q)
    kap_t = N1[None] / r[:, None] - n**2 * N0[None] / r[:, None] ** 2
    twist = N1[None] / r[:, None] - N0[None] / r[:, None] ** 2
    bend = kap_r + kap_t
    wq = w[:, None, :]
    ke = flexural_rigidity * (
        np.einsum("eiq,ejq->eij", bend * wq, bend)
        - (1 - nu) * (np.einsum("eiq,ejq->eij", kap_r * wq, kap_t) + np.einsum("eiq,ejq->eij", kap_t * wq, kap_r))
        + 2 * (1 - nu) * n**2 * np.einsum("eiq,ejq->eij", twist * wq, twist)
    )
    me = mass_per_area * np.einsum("iq,ejq->eij", N0, N0[None] * wq)
    ndof = 2 * (elements + 1)
    K = np.zeros((ndof, ndof))
    M = np.zeros((ndof, ndof))
    for i in range(4):
        for j in range(4):
            rows = 2 * np.arange(elements) + i
            cols = 2 * np.arange(elements) + j
            np.add.at(K, (rows, cols), ke[:, i, j])
            np.add.at(M, (rows, cols), me[:, i, j])
    keep = np.ones(ndof, dtype=bool)
    for dof, k in ((0, translational_stiffness), (1, rotational_stiffness)):
        if np.isinf(k):
            keep[dof] = False
        else:
            K[dof, dof] += k * a
    K = K[np.ix_(keep, keep)]
    M = M[np.ix_(keep, keep)]
    # Shift-inverted: theta = 1 / (lambda + s) from eigh(M, K + s M). Stiff edge springs make
    # the largest lambda huge, and a direct eigh(K, M) then loses the small ones to rounding
    # (absolute error ~ eps lambda_max); here the error is ~ eps (lambda + s)^2 / s, i.e.
    # relative eps for the modes near s. s is the plate's own scale D / (rho h b^4).
    shift = flexural_rigidity / (mass_per_area * b**4)
    theta = scipy.linalg.eigh(M, K + shift * M, eigvals_only=True)
    lam = np.sort(1.0 / theta[::-1] - shift)
    return lam if count is None else lam[:count]

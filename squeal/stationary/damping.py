"""The damping matrix C of a stationary model from its :class:`~squeal.stationary.model.Damping` spec.

============  =====================================================================  ================
kind          C                                                                      returned as
============  =====================================================================  ================
modal         ``M Phi diag(2 xi omega) Phi^T M`` over *all* modes of the model,      dense ndarray
              ``K Phi = M Phi omega^2``, ``Phi^T M Phi = I`` (dense ``eigh``)
rayleigh      ``alpha M + beta K``                                                   sparse CSR
matrix        the given matrix                                                       sparse CSR
none          zero                                                                   sparse CSR
structural    no viscous C: returns ``None``; the loss enters as the complex         ``None``
              stiffness ``(1 + i eta) K`` with ``eta = 2 ratio``, see
              :func:`complex_stiffness_factor`
============  =====================================================================  ================

Modal damping gives every mode of the undamped model exactly the ratio xi: ``Phi^T C Phi =
diag(2 xi omega)`` decouples the equations into ``q'' + 2 xi omega q' + omega^2 q = 0``, whose
roots have ``-Re(lambda) / |lambda| = xi``. It needs every mode, so it is meant for the small
(Craig-Bampton reduced) model: a model above :data:`MODAL_DENSE_LIMIT` DOFs is refused. K (and so
C for modal and Rayleigh damping) is evaluated at the model's spring values, or at *values*:
recompute C when a spring changes. Modes with omega^2 <= 0 (rigid-body modes) get no damping.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import scipy.linalg
import scipy.sparse as sps

from ..errors import ParameterError
from .model import Damping, StationaryModel

__all__ = ["damping_matrix", "complex_stiffness_factor", "MODAL_DENSE_LIMIT"]

#: Largest model for which modal damping (a dense eigen solve of all modes) is formed.
MODAL_DENSE_LIMIT = 6000


def damping_matrix(model: StationaryModel, values: Mapping[str, float] | None = None):
    """C (N s/m) for ``model.damping``; ``None`` for structural damping (see the module docstring).

    Parameters
    ----------
    model : StationaryModel
    values : mapping, optional
        Spring values to use instead of the model's own (as in
        :meth:`StationaryModel.stiffness_matrix`).
    """
    d = model.damping
    n = model.n
    if d.kind == "none":
        return sps.csr_matrix((n, n))
    if d.kind == "structural":
        return None
    if d.kind == "matrix":
        return sps.csr_matrix(d.matrix)
    K = model.stiffness_matrix(values)
    if d.kind == "rayleigh":
        return (d.alpha * model.mass + d.beta * K).tocsr()
    # modal
    if n > MODAL_DENSE_LIMIT:
        raise ParameterError(
            f"modal damping over all modes needs a dense eigen solve, but the model has {n} > {MODAL_DENSE_LIMIT} DOFs: "
            "reduce it first (craig_bampton) or use Rayleigh damping"
        )
    M = model.mass.toarray()
    lam, phi = scipy.linalg.eigh(K.toarray(), M)
    omega = np.sqrt(np.clip(lam, 0.0, None))
    MP = M @ phi
    C = (MP * (2.0 * d.ratio * omega)) @ MP.T
    return 0.5 * (C + C.T)


def complex_stiffness_factor(damping) -> complex:
    """``1 + i eta`` with ``eta = 2 ratio`` for structural damping, 1 otherwise.

    The structural (hysteretic) model multiplies K by this factor instead of adding a viscous
    C; *damping* is a :class:`Damping` or a model.
    """
    if isinstance(damping, StationaryModel):
        damping = damping.damping
    if not isinstance(damping, Damping):
        raise ParameterError(f"complex_stiffness_factor: expected a Damping or a StationaryModel, not {type(damping).__name__}")
    if damping.kind == "structural":
        return complex(1.0, 2.0 * damping.ratio)
    return complex(1.0, 0.0)

"""The block rotation of a node's x, y, z DOFs to r, theta, z (cylindrical about the disc axis)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sps

from ..errors import ParameterError
from .model import Nodes

__all__ = ["cylindrical_rotation", "CYLINDRICAL", "CARTESIAN"]

#: The directions of a node in cylindrical and in Cartesian coordinates.
CYLINDRICAL = ("r", "theta", "z")
CARTESIAN = ("x", "y", "z")


def cylindrical_rotation(dof_node, dof_direction, nodes: Nodes, where: str = "dofs", lines=None) -> tuple[sps.csr_matrix, tuple[str, ...]]:
    """Block rotation from r, theta, z to the given x, y, z DOFs.

    Returns ``T`` (n, n) with ``u_given = T u_rtz`` and the new directions (``x -> r``,
    ``y -> theta``, ``z`` stays), so that a matrix transforms as ``A_rtz = T^T A T``. DOFs already
    in r, theta, z, and generalised coordinates, are left alone (identity). A node with an ``x``
    or ``y`` DOF must have all three of ``x``, ``y``, ``z`` and must not sit on the axis.
    """
    dof_node = np.asarray(dof_node, dtype=int)
    dirs = list(dof_direction)
    n = dof_node.size
    per_node: dict[int, dict[str, int]] = {}
    for i, (nd, d) in enumerate(zip(dof_node.tolist(), dirs)):
        if d != "q":
            per_node.setdefault(nd, {})[d] = i
    rows, cols, vals = [np.arange(n)], [np.arange(n)], [np.ones(n)]
    cart = [nd for nd, m in per_node.items() if "x" in m or "y" in m]
    keep = np.ones(n, dtype=bool)
    def at(nd):
        if lines is None:
            return where
        return f"{where} line {min(int(lines[i]) for i in per_node[nd].values())}"

    if cart:
        for nd in cart:
            m = per_node[nd]
            if "r" in m or "theta" in m:
                raise ParameterError(f"{at(nd)}: node {nd} mixes x/y and r/theta directions")
            missing = [d for d in CARTESIAN if d not in m]
            if missing:
                raise ParameterError(f"{at(nd)}: node {nd} is given in x, y, z but has no '{missing[0]}' DOF: all three are needed to rotate it to r, theta, z")
        idx = nodes.index(np.array(cart))
        theta = nodes.theta[idx]
        r = nodes.r[idx]
        rmax = float(np.max(nodes.r)) if nodes.r.size else 0.0
        on_axis = np.flatnonzero(r <= 1e-12 * max(rmax, 1e-300))
        if on_axis.size:
            raise ParameterError(f"{at(cart[on_axis[0]])}: node {cart[on_axis[0]]} lies on the disc axis (r = 0), where r and theta are undefined")
        ix = np.array([per_node[nd]["x"] for nd in cart])
        iy = np.array([per_node[nd]["y"] for nd in cart])
        c, s = np.cos(theta), np.sin(theta)
        keep[ix] = False
        keep[iy] = False
        rows = [np.flatnonzero(keep), ix, ix, iy, iy]
        cols = [np.flatnonzero(keep), ix, iy, ix, iy]
        vals = [np.ones(int(keep.sum())), c, -s, s, c]
        for i in ix:
            dirs[i] = "r"
        for i in iy:
            dirs[i] = "theta"
    T = sps.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
    return T, tuple(dirs)

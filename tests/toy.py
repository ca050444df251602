"""A small synthetic brake for the coupling tests: two pads of lumped nodes, mirror-symmetric in theta."""

import numpy as np
import scipy.sparse as sps

from squeal import AnnularPlate, InnerEdge
from squeal.stationary import Contacts, Damping, Nodes, StationaryModel, spring


def toy_stationary(kz=2e7, kt=5e6, kr=5e6, link=3e7, back=4e7, mass=0.02, back_mass=0.3):
    """16 contact nodes (2 pads x 2 radii x 4 angles), a back-plate DOF per pad (z), springs.

    Every contact node has r, theta, z DOFs on springs to ground; the z DOFs of each pad are
    tied by a `back` spring to their pad's back-plate DOF; neighbours in theta are linked in
    z and theta (`link`). The node pattern and all springs are symmetric under theta -> -theta.
    """
    radii = [0.09, 0.12]
    angles = [-0.3, -0.1, 0.1, 0.3]
    ids, r, th, z, side, pad = [], [], [], [], [], []
    nid = 1
    for s, name in ((1, "pad_outboard"), (-1, "pad_inboard")):
        for rr in radii:
            for a in angles:
                ids.append(nid); r.append(rr); th.append(a); z.append(s * 0.006); side.append(s); pad.append(name)
                nid += 1
    nc = len(ids)
    back_ids = [100, 101]
    n = 3 * nc + 2
    dof_node = [i for i in ids for _ in range(3)] + back_ids
    dof_dir = ("r", "theta", "z") * nc + ("z", "z")
    K = sps.lil_matrix((n, n))
    M = sps.lil_matrix((n, n))
    for c in range(nc):
        for d, k in enumerate((kr, kt, kz)):
            K[3 * c + d, 3 * c + d] += k
            M[3 * c + d, 3 * c + d] += mass
    for p in range(2):
        b = 3 * nc + p
        M[b, b] += back_mass
        for c in range(8 * p, 8 * p + 8):
            i = 3 * c + 2
            K[i, i] += back; K[b, b] += back; K[i, b] -= back; K[b, i] -= back
        for ring in range(2):
            base = 8 * p + 4 * ring
            for q in range(3):
                for d in (1, 2):
                    i, j = 3 * (base + q) + d, 3 * (base + q + 1) + d
                    K[i, i] += link; K[j, j] += link; K[i, j] -= link; K[j, i] -= link
    # a named spring: back plates to ground in z (the "brake fluid")
    Ks = sps.lil_matrix((n, n))
    Ks[3 * nc, 3 * nc] = 1.0
    Ks[3 * nc + 1, 3 * nc + 1] = 1.0
    nodes = Nodes(ids + back_ids, r + [0.105, 0.105], th + [0.0, 0.0], z + [0.02, -0.02])
    return StationaryModel(
        M.tocsr(), K.tocsr(), (spring("fluid", 1e7, Ks.tocsr()),), Damping("none", 0.0), nodes,
        np.array(dof_node), dof_dir, Contacts(ids, side, pad),
        dof_component=tuple(("pad_outboard" if (i < 3 * 8) else "pad_inboard") for i in range(3 * nc)) + ("backplate_outboard", "backplate_inboard"),
    )


def toy_disc(L=4):
    plate = AnnularPlate(0.045, 0.133, 0.012, 1.2e11, 0.211, 7200.0, InnerEdge.clamped())
    return plate.modes(range(1), L)

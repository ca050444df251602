"""What takes part in a mode: energy shares per component and the dominant disc nodal diameters.

For a mode with eigenvalue lambda and displacement vector xi of the coupled system, the
stationary displacement is x = T xi (expanded to the full mesh through the Craig-Bampton basis
when the model is reduced) and the disc's are the modal coordinates y. Per component c:

    kinetic_c = |lambda|^2 Re(x_c^H (M x)_c),    strain_c = Re(x_c^H (K0 x)_c)

(the DOF-wise split of x^H M x and x^H K0 x, which adds up exactly to the totals even where
components share nodes); the named springs' energy sum_j k_j x^H K_j x is reported as
``interfaces``; for the disc,
kinetic = |lambda|^2 sum |y_m|^2 and strain = sum omega_m^2 |y_m|^2 (mass-normalised modes).
Shares are fractions of the totals (kinetic and strain separately).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sps

__all__ = ["ModeParticipation", "EnergyPartition"]


@dataclass(frozen=True)
class ModeParticipation:
    """Energy shares of one mode.

    Attributes
    ----------
    kinetic, strain : dict of str -> float
        Fractions of the total kinetic and strain energy per component (``disc`` included).
    dominant : str
        The component with the largest total (kinetic + strain) share.
    nodal_diameters : tuple of (int, float)
        Disc nodal-diameter families |l| with their share of the disc energy, largest first.
    totals : (float, float)
        Total kinetic and strain energy for the unit-norm eigenvector (J per unit^2).
    """

    kinetic: dict
    strain: dict
    dominant: str
    nodal_diameters: tuple
    totals: tuple = (float("nan"), float("nan"))

    def to_dict(self) -> dict:
        return {
            "kinetic_share": self.kinetic,
            "strain_share": self.strain,
            "dominant_component": self.dominant,
            "nodal_diameters": [{"l": l, "share": s} for l, s in self.nodal_diameters],
        }


class EnergyPartition:
    """Component blocks of the stationary model, built once per coupled brake."""

    def __init__(self, brake):
        st = brake.stationary
        self.brake = brake
        if st.expansion is not None and st.full_dof_component is not None and st.full_mass is not None:
            comp = np.asarray(st.full_dof_component)
            M, K = sps.csr_matrix(st.full_mass), sps.csr_matrix(st.full_stiffness)
            self.expansion = st.expansion
        else:
            comp = np.asarray(st.dof_component if st.dof_component is not None else ["stationary"] * st.n)
            M, K = st.mass, st.stiffness
            self.expansion = None
        self.M, self.K = M, K
        self.blocks = {c: np.flatnonzero(comp == c) for c in dict.fromkeys(comp.tolist())}
        self.springs = [(s.name, s.matrix) for s in st.springs]

    def __call__(self, lam: complex, xi_system: np.ndarray, spring_values: dict) -> ModeParticipation:
        b = self.brake
        xi = b.Q @ xi_system
        x = b.T @ xi
        y = xi[b.disc_slice]
        w2 = abs(lam) ** 2
        kin, stn = {}, {}
        xf = x if self.expansion is None else self.expansion @ x
        Mx, Kx = self.M @ xf, self.K @ xf
        for c, idx in self.blocks.items():
            kin[c] = w2 * float(np.real(np.vdot(xf[idx], Mx[idx])))
            stn[c] = float(np.real(np.vdot(xf[idx], Kx[idx])))
        stn["interfaces"] = sum(spring_values.get(n, 0.0) * float(np.real(np.vdot(x, Km @ x))) for n, Km in self.springs)
        kin["interfaces"] = 0.0
        ay = np.abs(y) ** 2
        kin["disc"] = w2 * float(ay.sum())
        stn["disc"] = float((b.disc_omega**2 * ay).sum())
        tk, ts = sum(kin.values()), sum(stn.values())
        totals = (tk, ts)
        kin = {c: v / tk if tk > 0 else 0.0 for c, v in kin.items()}
        stn = {c: v / ts if ts > 0 else 0.0 for c, v in stn.items()}
        total = {c: kin[c] + stn[c] for c in kin}
        dominant = max(total, key=total.get)
        disc_e = ay * (b.disc_omega**2 + w2)
        fams = {}
        for l, e in zip(np.abs(b.disc_l), disc_e):
            fams[int(l)] = fams.get(int(l), 0.0) + float(e)
        te = sum(fams.values())
        nd = tuple(sorted(((l, e / te) for l, e in fams.items()), key=lambda t: -t[1])[:3]) if te > 0 else ()
        return ModeParticipation(kin, stn, dominant, nd, totals)

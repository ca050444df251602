"""What takes part in a mode: energy shares per component and the dominant disc nodal diameters.

For a mode with eigenvalue lambda and displacement vector xi of the coupled system, the
stationary displacement is x = T xi (expanded to the full mesh through the Craig-Bampton basis
when the model is reduced) and the disc's are the modal coordinates y. Per component c:

    kinetic_c = |lambda|^2 Re(x_c^H (M x)_c),    strain_c = Re(x_c^H (K0 x)_c)

(the DOF-wise split of x^H M x and x^H K0 x, which adds up exactly to the totals even where
components share nodes); the named springs' energy sum_j k_j x^H K_j x is reported as
``interfaces``, except for element terms (the friction layer, the friction material: a
reduced model's ``full_springs``), whose energy is split by component like K0's; for the disc,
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
            M, K = st.mass, st.K0
            self.expansion = None
        self.M, self.K = M, K
        self.blocks = {c: np.flatnonzero(comp == c) for c in dict.fromkeys(comp.tolist())}
        # element terms split by component (full matrices at unit value, on the expanded vectors)
        self.element_terms = [(n, sps.csr_matrix(A)) for n, A in st.full_springs] if self.expansion is not None else []
        elements = {n for n, _ in self.element_terms}
        self.springs = [(s.name, s.matrix) for s in st.springs if s.name not in elements]

    def __call__(self, lam: complex, xi_system: np.ndarray, spring_values: dict) -> ModeParticipation:
        """Participation of one mode (eigenvalue *lam*, system-coordinate vector *xi_system*)."""
        return self.many(np.array([lam]), np.asarray(xi_system)[:, None], spring_values)[0]

    def many(self, lams: np.ndarray, XI: np.ndarray, spring_values: dict) -> list[ModeParticipation]:
        """Participation of the modes in the columns of *XI* (one pass of matrix products)."""
        b = self.brake
        Xc = b.Q @ XI
        X = b.T @ Xc
        Y = Xc[b.disc_slice]
        w2 = np.abs(np.asarray(lams)) ** 2
        if self.expansion is None:
            XF = X
        else:  # real expansion times complex vectors, without casting the expansion to complex
            XF = self.expansion @ X.real + 1j * (self.expansion @ X.imag)
        MX, KX = self.M @ XF, self.K @ XF
        for name, A in self.element_terms:
            KX = KX + spring_values.get(name, 0.0) * (A @ XF)
        kin, stn = {}, {}
        for c, idx in self.blocks.items():
            kin[c] = w2 * np.real(np.sum(XF[idx].conj() * MX[idx], axis=0))
            stn[c] = np.real(np.sum(XF[idx].conj() * KX[idx], axis=0))
        stn["interfaces"] = sum(
            (spring_values.get(n, 0.0) * np.real(np.sum(X.conj() * (Km @ X), axis=0)) for n, Km in self.springs),
            np.zeros(X.shape[1]),
        )
        kin["interfaces"] = np.zeros(X.shape[1])
        AY = np.abs(Y) ** 2
        kin["disc"] = w2 * AY.sum(axis=0)
        stn["disc"] = (b.disc_omega[:, None] ** 2 * AY).sum(axis=0)
        ll = np.abs(b.disc_l)
        families = np.unique(ll)
        out = []
        for m in range(X.shape[1]):
            km = {c: float(v[m]) for c, v in kin.items()}
            sm = {c: float(v[m]) for c, v in stn.items()}
            tk, ts = sum(km.values()), sum(sm.values())
            km = {c: v / tk if tk > 0 else 0.0 for c, v in km.items()}
            sm = {c: v / ts if ts > 0 else 0.0 for c, v in sm.items()}
            total = {c: km[c] + sm[c] for c in km}
            dominant = max(total, key=total.get)
            disc_e = AY[:, m] * (b.disc_omega**2 + w2[m])
            fam = [(int(l), float(disc_e[ll == l].sum())) for l in families]
            te = sum(e for _, e in fam)
            nd = tuple(sorted(((l, e / te) for l, e in fam), key=lambda t: -t[1])[:3]) if te > 0 else ()
            out.append(ModeParticipation(km, sm, dominant, nd, (tk, ts)))
        return out

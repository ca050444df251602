"""Squeal on the virtual rig with a velocity-dependent friction law, measured in the time domain.

The truth of ``friction_velocity_slope``: the friction coefficient depends on the sliding speed,
``mu(v) = mu0 + mu' (v - v0)``. At contact node j the pad is pulled along theta by
``f_j = d mu(v_j) N_j`` with ``v_j = d Omega r_j - q'_j`` (q_j the pad's theta displacement,
d = sign Omega), so a small pad velocity changes the force by ``-mu' N_j q'_j``: a damping
``mu' N_j`` on the pad's theta DOF of that node (N_j: the static normal force, line pressure
times piston area shared by the pad's nodes). The rig writes that damping on the stationary
DOFs (pad theta DOFs of the active contacts, as the transient module's disc-frame model numbers
them) and maps it into the coupled coordinates of Eq. 24 through the coupling's own transform,
``C_xi = (T Q)^H C_st (T Q)``. Its own eigen solve of that system picks the unstable modes (a
rig hears every mode that grows, also ones the base model has stable); each is integrated from
its shape with the transient module's exact ``expm`` stepping (:func:`transient.linear.simulate_system`,
in the invariant subspace below 12 kHz) and its frequency and growth rate are read from the
record (:func:`transient.estimate.estimate_mode`): a squeal row per mode that grows. Nothing of
this goes through the diagnosis's linearised friction term (:mod:`squeal.core.friction_law`) or its
projected solver. (Started from the base model's mode shapes instead, the records of a
strongly changed system mix many modes and the estimates drift by up to 10 % at mu' = 0.35 s/m.)

(The disc-frame equations, :class:`transient.DiscFrameModel`, would be the more independent
time-domain truth, but one adaptive integration of the coarse brake takes minutes; the exact
propagator of Eq. 24 takes well under a second per mode.)
"""

from __future__ import annotations

import functools
import math

import numpy as np
import scipy.sparse as sps

from .measure import Row
from ...model import build as model_build
from ...model.config import validate
from transient import DiscFrameModel
from ...stationary.brake import build_reference_brake
from ...stationary.damping import damping_matrix
from ...core.eigen import solve_standard, spectrum
from ...core.system import SecondOrderSystem
from transient.estimate import estimate_mode
from transient.filtering import band_filter
from transient.linear import LinearModel, mode_state, simulate_system
from transient.verify import span_for

__all__ = ["squeal_rows", "slope_system", "rig_brake"]

_BAND_HZ = (500.0, 10000.0)


@functools.lru_cache(maxsize=3)
def rig_brake(pad_modulus: float = 8.0e9, damping_ratio: float = 0.001, pressure: float = 1.0e6):
    """The coarse reference brake rebuilt with these inputs (an :class:`~squeal.model.build.AnalysisModel`).

    With the defaults it is exactly the brake the rig's base configuration describes (static
    contact at the configuration's first mu and speed).
    """
    cfg = validate({"stationary": {"mesh": "coarse", "pad_modulus": float(pad_modulus)},
                    "analysis": {"stationary_damping_ratio": float(damping_ratio)},
                    "contact": {"line_pressure_pa": float(pressure)}}, "virtual rig")
    return model_build.build_model(cfg, projected=False)


@functools.cache
def _base_brake(pressure: float):
    """The base coarse brake, N_j and the pad theta DOFs of the active contacts."""
    brake = rig_brake(pressure=pressure).brake
    area = build_reference_brake("coarse").piston_area
    pads = np.array(brake.stationary.contacts.pad, dtype=object)
    mask = np.ones(pads.size, bool) if brake.contact_mask is None else np.asarray(brake.contact_mask, bool)
    pads = pads[mask]
    forces = np.array([pressure * area / np.sum(pads == p) for p in pads])
    C = damping_matrix(brake.stationary)
    iv = np.asarray(DiscFrameModel.from_brake(brake, brake.system.point(0.0, 0.0), damping=C, check=False).iv)
    if iv.size != forces.size:
        raise ValueError(f"expected {forces.size} active contacts but the disc-frame model has {iv.size}")
    return brake, forces, iv


@functools.cache
def _base(omega: float, mu: float, pressure: float):
    brake, forces, iv = _base_brake(pressure)
    point = brake.system.point(mu, omega)
    spec = spectrum(brake.system.at(point), solve_standard, point=point).band(*_BAND_HZ)
    return brake, point, spec, forces, iv


def slope_system(slope: float, *, omega: float = 6.2, mu: float = 0.7, pressure: float = 1.0e6):
    """(Eq. 24 at the point with the friction-slope damping added, the base spectrum in the band)."""
    brake, point, spec, forces, iv = _base(float(omega), float(mu), float(pressure))
    sys0 = brake.system.at(point)
    TQ = brake.T @ brake.Q
    Cst = sps.csr_matrix((slope * forces, (iv, iv)), shape=(brake.stationary.n, brake.stationary.n))
    Cxi = TQ.conj().T @ (Cst @ TQ)
    if np.iscomplexobj(Cxi):
        if np.abs(Cxi.imag).max() > 1e-9 * max(np.abs(Cxi).max(), 1e-300):
            raise ValueError("the friction-slope damping is not real in the system coordinates")
        Cxi = Cxi.real
    system = SecondOrderSystem(sys0.M, np.asarray(sys0.C) + Cxi, sys0.K, sys0.labels)
    return system, spec


def squeal_rows(slope: float, *, omega: float = 6.2, mu: float = 0.7, pressure: float = 1.0e6,
                max_modes: int = 12) -> tuple[list[Row], dict]:
    """Squeal rows (frequency, growth rate) of the rig brake with friction slope *slope* (s/m).

    The unstable modes in the band of the rig's own system (Eq. 24 with the slope damping; its
    eigen solve only picks the modes and their starting shapes), the fastest-growing *max_modes*
    of them; each is integrated from its shape and its frequency and growth rate are read from
    the record (the record's dominant pole); a row is kept when the measured growth is positive.
    """
    system, base = slope_system(slope, omega=omega, mu=mu, pressure=pressure)
    spec = spectrum(system, solve_standard).band(*_BAND_HZ)
    model = LinearModel(system)
    # the reduced brake's strongly unstable modes far above the band (local friction-layer modes)
    # would overtake any in-band record: integrate in the invariant subspace below 1.2 x band top
    flt = band_filter(np.asarray(model.S), 2 * math.pi * 1.2 * _BAND_HZ[1])
    sigma_top = max(float(np.max(spec.sigma)), float(flt.sigma_kept))  # every kept mode, in the band or above it
    cand = [i for i in np.argsort(-spec.sigma) if spec.sigma[i] > 0][:max_modes]
    rows, seen = [], []
    for i in cand:
        lam = complex(spec.eigenvalues[i])
        t_end, dt = span_for(lam, growth=2.0, min_cycles=40, max_cycles=300)
        # faster modes, started at ~1e-10 by rounding, must stay below ~1e-6 of the record (e^10)
        if sigma_top > lam.real:
            t_end = max(min(t_end, 10.0 / (sigma_top - lam.real)), 10 * 2 * math.pi / lam.imag)
        z0 = mode_state(lam, spec.vectors[:, i])
        r = simulate_system(system, z0, t_end, dt=dt, method="expm", model=model, spectral_filter=flt)
        est = estimate_mode(r.t, r.displacement)
        f = est.frequency_hz
        seen.append({"eig_hz": lam.imag / (2 * math.pi), "eig_sigma": lam.real, "hz": f, "sigma": est.sigma,
                     "sigma_err": est.sigma_err, "seconds": r.wall_time, "span_s": float(r.t[-1])})
        if est.sigma > 0 and abs(f / (lam.imag / (2 * math.pi)) - 1) < 0.02:
            rows.append(Row("squeal", float(f), omega_rad_s=float(omega), friction_coefficient=float(mu),
                            line_pressure_pa=float(pressure), sigma_per_s=float(est.sigma)))
    return rows, {"modes": seen, "base_unstable_hz": [float(x) for x in base.frequency_hz[base.sigma > 0]]}

"""Truth generators of the virtual rig: blind measurement sets whose effect and size are withheld.

Each generator draws the size of its effect from the random generator it is given, computes
the "true" test data with physics written apart from the diagnosis (the rig's own Legendre-Ritz
plate, the axisymmetric 3-D solid of :mod:`squeal.disc.axisymmetric`, a rebuilt reference
brake), adds measurement noise (:mod:`squeal.bench.rig.measure`) and returns a :class:`RigCase`: the
CSV text, the model configuration the diagnosis should take as its base (TOML), and the truth.

Effects (``EFFECTS``):

``none``
    Disc modal test: the paper's disc as a Kirchhoff plate, clamped inner edge, from
    :class:`~squeal.bench.rig.ritz.RitzPlate`. Assembly modal test (``kind="assembly"``): the coarse
    reference brake as the base model builds it (pad modulus 8 GPa, damping ratio 0.001).
``hub_flexibility``
    Variant ``two_spring``: the rig's Ritz plate on both inner-edge springs, k_w (translational,
    N/m^2) and k_phi (rotational, N/rad) drawn log-uniformly in [3e8, 3e10] and [2e5, 2e7],
    redrawn until the (0,0)-(0,2) modes move by 5-35 % (a hub soft in translation as well as in
    rotation). Variant ``solid`` (the default):
    The disc bolted to a flexible hub: the axisymmetric solid of the paper's annulus with its
    inner face on distributed radial and axial springs (:class:`~squeal.disc.axisymmetric.HubSupport`).
    To compare fairly with a thin-plate base, the *hub effect* is isolated from the solid's own
    shear/3-D effect: ``f = f_ritz(k, n) * f_solid,hub(k, n) / f_solid,clamped(k, n)``. Sizes
    are drawn (log-uniform springs, redrawn until the (0,1) mode moves by 1-15 %). Comparable
    plate parameters: ``k_w = axial``, ``k_phi = radial h^2 / 12`` (springs spread over the face).
``transverse_shear``
    Thick disc: the axisymmetric solid of the plain annulus (clamped inner face) with a thickness
    drawn in 12-25 mm; the base model configuration states the same thickness. Out-of-plane modes.
``in_plane_modes``
    Ritz out-of-plane modes plus 3-6 in-plane modes (radial and tangential families) of the solid
    annulus in the observed band, as a modal test sees them; some carry a nodal-diameter label.
``disc_asymmetry``
    Variant ``masses`` (the default): 1-3 balancing masses (total 8-40 g, 1-6 per mille of the
    disc mass) near the outer edge: :class:`~squeal.bench.rig.ritz.AsymmetricDisc`; every doublet
    splits. Variant ``harmonic``: a circumferential density variation with one harmonic of order
    2l per family l = 1..9, its amplitude drawn for a split of 0.4-1.2 % (``eps_2l = 2 x split``,
    first order) and its phase at random, and a mean harmonic eps_0 in +-1 %
    (:class:`~squeal.bench.rig.ritz.HarmonicDisc`, a Rayleigh-Ritz solve: no perturbation theory);
    every doublet splits differently (what thickness variation, vanes or a balancing pattern do).
``mixed``
    Two effects at once: the two-spring hub and the harmonic asymmetry on one Ritz plate (the
    harmonic disc built on the plate with both springs). Truth ``effects``: both names.
``outside``
    Outside every family of the diagnosis: the clamped Ritz plate with every nodal-diameter
    family shifted by its own amount (both members of a doublet alike), drawn normally with a
    1.5 % standard deviation (what local geometry a plate does not have, such as drilled vents or
    a hat, does family by family). No effect of the library represents it: the diagnosis must not
    call it explained.
``pad_stiffness``
    Assembly modal test (Omega = 0, mu = 0) of a reference brake rebuilt with a friction-material
    modulus drawn log-uniformly in 0.6-0.87 or 1.15-1.5 times 8 GPa (through the build, not the
    parametric ``pad_modulus`` term), coarse mesh; modes with a disc or pad kinetic share >= 25 %,
    labelled with their dominant nodal diameter where it holds >= 70 % of the disc energy.
``damping``
    The same assembly test with the stationary damping ratio drawn log-uniformly in 0.003-0.02
    (base 0.001); the decay rates sigma_per_s carry the effect.
``friction_velocity_slope``
    Squeal rows (frequency and growth rate, at Omega = 6.2 rad/s and mu = 0.7 and 0.5) of the coarse
    brake with ``mu(v) = mu0 + mu' (v - v0)``, mu' drawn in [0.05, 0.4] or [-0.12, -0.04] s/m (half
    the cases each; a steeper falling law makes the pads' tangential DOFs diverge), growth rates measured
    from time series of the transient module (:mod:`squeal.bench.rig.friction`). The no-effect variant
    (``kind="squeal"``) is the same with mu' = 0.
``gyroscopic``
    Squeal rows (frequency and growth rate, mu = 0.7) at four disc speeds, 6.2 rad/s and 1/3, 2/3
    and 1 times a top speed drawn uniformly in 900-1500 rad/s, of the coarse brake whose disc
    modal stiffnesses carry the rotating-frame centrifugal stiffening of the spinning Ritz plate
    (:mod:`squeal.bench.rig.rotating`: Lame prestress of the annulus, its geometric stiffness; the
    Southwell coefficients lambda_0n of the paper's disc run from 1.4 (n = 0) to 19 (n = 9)).
    The effect grows with Omega^2: at 600 rad/s the disc modes above 3 kHz move by under 0.3 %,
    inside the 0.2-0.5 % scatter, hence the higher speeds (the (0,4)-(0,6) modes move by 0.7-1.7 %
    at 1500 rad/s). The top of the range is set by the disc's strength, not by the diagnosis: the
    peak prestress (radial, at the hub) is 58 MPa at 900 rad/s and 161 MPa at 1500 rad/s, while
    2000 rad/s would need 286 MPa, above the 150-300 MPa tensile strength of grey cast iron. Even
    so the effect is small: over the reported rows of a 1207 rad/s case the noise-free RMS
    frequency shift is 0.35 % (max 1.3 %). The 10 fastest-growing unstable modes in 500-10000 Hz
    per speed are reported.
"""

from __future__ import annotations

import functools
import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ...errors import ParameterError, nearest
from ...io import atomic_write
from .measure import Noise, Row, observe, to_csv
from .ritz import AsymmetricDisc, HarmonicDisc, PointMass, RitzPlate
from ...disc.axisymmetric import HubSupport, TopHatDisc
from ...model.build import solve_point
from .friction import rig_brake
from .friction import squeal_rows
from .rotating import spinning_squeal_rows
from .rotating import stiffening

__all__ = ["EFFECTS", "VARIANTS", "RigCase", "generate_case", "write_case", "PAPER_DISC", "BASE_PAD_MODULUS", "BASE_DAMPING_RATIO"]

EFFECTS = ("none", "hub_flexibility", "transverse_shear", "in_plane_modes", "disc_asymmetry", "pad_stiffness", "damping",
           "friction_velocity_slope", "gyroscopic", "mixed", "outside")

#: Variants of a truth (the first is the default).
VARIANTS = {"hub_flexibility": ("solid", "two_spring"), "disc_asymmetry": ("masses", "harmonic")}

#: The paper's disc (section 6): a, b, h (m), E (Pa), nu, rho (kg/m^3).
PAPER_DISC = dict(inner_radius=0.045, outer_radius=0.133, thickness=0.012, youngs_modulus=1.2e11,
                  poissons_ratio=0.211, density=7200.0)
BASE_PAD_MODULUS = 8.0e9  # Pa, the base model's friction-material modulus (config default)
BASE_DAMPING_RATIO = 0.001  # the paper's stationary damping ratio
_N_MAX = 9  # nodal diameters observed in a disc modal test (Table I: (0,0)..(0,9))
_BAND_HZ = (500.0, 10000.0)  # band of the assembly modal test (the analysis band)
_PRESSURE = 1.0e6  # Pa, line pressure of the assembly test (config default)


@dataclass(frozen=True)
class RigCase:
    """One blind case of the virtual rig.

    Attributes
    ----------
    measurements_csv : str
        The measurement-set CSV text (format of docs/measurements.md); says nothing of the effect.
    model_config : str or None
        TOML of the base model the diagnosis should use (nominal geometry, mesh), or None for
        the paper's model.
    truth : dict
        ``{"effect": name, "parameters": {...}}``: withheld from the diagnosis.
    seed_info : dict
        What the noise did (scatter, rows dropped) and the number of rows.
    """

    measurements_csv: str
    model_config: str | None
    truth: dict
    seed_info: dict = field(default_factory=dict)

    def __post_init__(self):
        if not isinstance(self.truth, dict) or "effect" not in self.truth or "parameters" not in self.truth:
            raise ParameterError("RigCase.truth must be a dict with 'effect' and 'parameters'")
        if self.truth["effect"] not in EFFECTS:
            raise ParameterError(f"RigCase.truth['effect'] = '{self.truth['effect']}' is not one of {EFFECTS}")

    @property
    def effect(self) -> str:
        return self.truth["effect"]


# ----------------------------------------------------------------------------- configs
def _disc_config(thickness: float = PAPER_DISC["thickness"]) -> str:
    return (
        "# base model of a virtual-rig disc modal test: the nominal disc as a thin plate, clamped\n"
        "[disc]\n"
        f"thickness = {thickness!r}\n"
        'inner_edge = "clamped"\n'
        "nodal_circles = [0]\n"
        f"max_nodal_diameters = {_N_MAX}\n"
    )


def _brake_config() -> str:
    return (
        "# base model of a virtual-rig assembly modal test: the coarse reference brake\n"
        "[stationary]\n"
        'mesh = "coarse"\n'
        f"pad_modulus = {BASE_PAD_MODULUS!r}\n"
        "[analysis]\n"
        f"stationary_damping_ratio = {BASE_DAMPING_RATIO!r}\n"
        'solver = "projected"\n'
    )


# ----------------------------------------------------------------------------- disc truths
@functools.cache
def _ritz(thickness: float = PAPER_DISC["thickness"]) -> dict:
    """(k, n) -> Hz of the clamped Ritz plate, k = 0, n = 0..N."""
    m = RitzPlate(**{**PAPER_DISC, "thickness": thickness}).modes(0, _N_MAX)
    return {(int(k), int(n)): float(f) for k, n, f in zip(m.k, m.n, m.frequency_hz)}


def _solid_modes(thickness: float, support=None, per_family: int = 4):
    d = TopHatDisc.annulus(PAPER_DISC["inner_radius"], PAPER_DISC["outer_radius"], thickness,
                           PAPER_DISC["youngs_modulus"], PAPER_DISC["poissons_ratio"], PAPER_DISC["density"],
                           support=HubSupport.clamped() if support is None else support)
    return d.modes(max_nodal_diameters=_N_MAX, modes_per_family=per_family)


@functools.cache
def _solid_clamped(thickness: float):
    return _solid_modes(thickness)


def _out_of_plane(m) -> dict:
    """(k, n) -> Hz of the out-of-plane modes (l >= 0) of an axisymmetric-solid result, k = 0 only."""
    sel = (m.l >= 0) & (m.kind == "out_of_plane") & (m.k == 0)
    return {(0, int(l)): float(f) for l, f in zip(m.l[sel], m.frequency_hz[sel])}


def _disc_rows(freqs: dict, rng, *, split: dict | None = None) -> list[Row]:
    """Rows of a disc modal test. *freqs*: (k, n) -> Hz; *split*: (k, n) -> (f_a, f_b) of split doublets.

    A symmetric doublet (n > 0) is reported as two rows (two peaks at the same true frequency,
    independent scatter) or, in half the cases, as one; a split doublet always as two.
    """
    rows = []
    for (k, n), f in sorted(freqs.items(), key=lambda t: t[1]):
        pair = split.get((k, n)) if split else None
        if pair is not None:
            fs = list(pair)
        elif n > 0 and rng.uniform() < 0.5:
            fs = [f, f]
        else:
            fs = [f]
        for j, fj in enumerate(fs):
            tag = "ab"[j] if len(fs) == 2 else ""
            rows.append(Row("disc_mode", fj, k, n, label=f"({k};{n}){tag}"))
    return rows


def _none_disc(rng, size):
    return _ritz(), None, {}


def _hub(rng, size):
    h = PAPER_DISC["thickness"]
    clamped = _out_of_plane(_solid_clamped(h))
    for _ in range(50):
        if size is None:
            kr = 10 ** rng.uniform(math.log10(1.5e11), math.log10(5e12))
            ka = 10 ** rng.uniform(math.log10(1e10), math.log10(1e12))
        else:  # size in [0, 1]: 0 clamped-like (stiff), 1 the softest hub of the range
            kr = 10 ** (math.log10(5e12) - size * (math.log10(5e12) - math.log10(1.5e11)))
            ka = 10 ** (math.log10(1e12) - size * 2.0)
        hub = _out_of_plane(_solid_modes(h, HubSupport(axial=ka, radial=kr, tangential=math.inf), per_family=2))
        shift = 1 - hub[(0, 1)] / clamped[(0, 1)]
        if size is not None or 0.01 <= shift <= 0.15:
            break
    base = _ritz()
    freqs = {key: base[key] * hub[key] / clamped[key] for key in base}
    params = {"radial_stiffness": kr, "axial_stiffness": ka, "k_w": ka, "k_phi": kr * h**2 / 12.0,
              "shift_0_1": float(shift)}
    return freqs, None, params


def _shear(rng, size):
    h = float(rng.uniform(0.012, 0.025)) if size is None else 0.012 + 0.013 * float(size)
    return _out_of_plane(_solid_clamped(h)), None, {"thickness": h, "shear_factor_s": 1.0}, h


def _in_plane(rng, size):
    m = _solid_clamped(PAPER_DISC["thickness"])
    base = _ritz()
    top = 1.02 * max(base.values())
    sel = np.flatnonzero((m.l >= 0) & (m.kind != "out_of_plane") & (m.frequency_hz < top) & (m.frequency_hz > 500))
    count = int(rng.integers(3, 7)) if size is None else max(1, int(round(3 + 3 * size)))
    pick = np.sort(rng.choice(sel, size=min(count, sel.size), replace=False))
    extra = []
    for i in pick:
        n = int(m.l[i])
        fs = [m.frequency_hz[i]] * (2 if n > 0 and rng.uniform() < 0.3 else 1)
        for f in fs:
            labelled = rng.uniform() < 0.5
            extra.append(Row("disc_mode", float(f), int(m.k[i]) if labelled else None, n if labelled else None,
                             label=f"({int(m.k[i])};{n})" if labelled else ""))
    params = {"count": len(pick), "modes": [f"{m.kind[i]} n={int(m.l[i])} {m.frequency_hz[i]:.0f} Hz" for i in pick]}
    return base, extra, params


def _asymmetry(rng, size):
    plate = RitzPlate(**PAPER_DISC)
    count = int(rng.integers(1, 4))
    total = float(rng.uniform(0.008, 0.040)) if size is None else 0.040 * float(size)
    share = rng.dirichlet(np.ones(count)) if count > 1 else np.ones(1)
    masses = tuple(PointMass(float(total * s), float(rng.uniform(0.120, 0.133)), float(rng.uniform(0, 2 * math.pi)))
                   for s in share)
    freqs, split = _split_rows(*AsymmetricDisc(plate, masses).modes(0, _N_MAX))
    rel = [abs(b - a) / (0.5 * (a + b)) for a, b in split.values()]
    params = {"added_mass_kg": total, "mass_ratio": total / plate.mass, "masses": len(masses),
              "positions": [[m.mass, m.radius, m.angle] for m in masses],
              "mean_relative_split": float(np.mean(rel)) if rel else 0.0}
    if len(masses) == 1:  # the same mass moved to r = b, by the (0,5) mode's amplitude ratio
        W = plate.modes(0, 5).radial([masses[0].radius, plate.outer_radius])[-1]
        params["outer_equivalent_mass_ratio"] = total * (W[0] / W[1]) ** 2 / plate.mass
    return freqs, split, params


def _two_spring_plate(rng, size):
    """The Ritz plate on two drawn inner-edge springs, and the springs."""
    clamped = _ritz()
    for _ in range(100):
        if size is None:
            kw = 10 ** rng.uniform(math.log10(3e8), math.log10(3e10))
            kp = 10 ** rng.uniform(math.log10(2e5), math.log10(2e7))
        else:  # 0: the stiffest hub of the range, 1 the softest
            kw, kp = 10 ** (math.log10(3e10) - 2 * size), 10 ** (math.log10(2e7) - 2 * size)
        plate = RitzPlate(**PAPER_DISC, k_w=kw, k_phi=kp)
        m = plate.modes(0, _N_MAX)
        f = {(int(k), int(n)): float(v) for k, n, v in zip(m.k, m.n, m.frequency_hz)}
        shifts = [1 - f[(0, n)] / clamped[(0, n)] for n in range(3)]
        if size is not None or (0.05 <= min(shifts) and max(shifts) <= 0.35):
            break
    return plate, f, {"k_w": kw, "k_phi": kp, "shift_0_0": shifts[0], "shift_0_1": shifts[1], "shift_0_2": shifts[2]}


def _hub_two_spring(rng, size):
    _, freqs, params = _two_spring_plate(rng, size)
    return freqs, None, params


def _harmonics(rng, size):
    """Harmonics (order, eps, phase): order 2l per family l = 1..N for a split of 0.4-1.2 %, and eps_0 in +-1 %."""
    out = []
    for l in range(1, _N_MAX + 1):
        split = float(rng.uniform(0.004, 0.012)) if size is None else 0.004 + 0.008 * float(size)
        out.append((2 * l, 2.0 * split, float(rng.uniform(0, 2 * math.pi))))
    out.append((0, float(rng.uniform(-0.01, 0.01)), 0.0))
    return tuple(out)


def _split_rows(k, n, f):
    """(k, n) -> mean Hz, and (k, n) -> (f_low, f_high) of the split doublets, from an asymmetric disc's modes."""
    freqs, split = {}, {}
    for key in sorted(set(zip(k.tolist(), n.tolist()))):
        fk = np.sort(f[(k == key[0]) & (n == key[1])])
        freqs[key] = float(fk.mean())
        if key[1] > 0 and fk.size == 2:
            split[key] = (float(fk[0]), float(fk[1]))
    return freqs, split


def _harmonic_asymmetry(rng, size, plate=None):
    plate = RitzPlate(**PAPER_DISC) if plate is None else plate
    h = _harmonics(rng, size)
    freqs, split = _split_rows(*HarmonicDisc(plate, h).modes(0, _N_MAX))
    rel = {key: (b - a) / (0.5 * (a + b)) for key, (a, b) in split.items()}
    params = {"harmonics": [list(t) for t in h], "eps_0": h[-1][1],
              "splits": {str(key[1]): float(v) for key, v in rel.items()}, "mean_relative_split": float(np.mean(list(rel.values())))}
    return freqs, split, params


def _mixed(rng, size):
    plate, _, hub = _two_spring_plate(rng, size)
    freqs, split, asym = _harmonic_asymmetry(rng, size, plate)
    return freqs, split, {"effects": ["hub_flexibility", "disc_asymmetry"], **hub, **asym}


def _outside(rng, size):
    base = _ritz()
    sd = 0.015 if size is None else 0.03 * float(size)
    shift = {n: float(sd * rng.standard_normal()) for n in range(_N_MAX + 1)}
    freqs = {key: f * (1.0 + shift[key[1]]) for key, f in base.items()}
    return freqs, None, {"family_shifts": {str(n): v for n, v in shift.items()}, "standard_deviation": sd}


# ----------------------------------------------------------------------------- brake truths
@functools.cache
def _assembly_truth(pad_modulus: float, damping_ratio: float) -> tuple:
    """(frequency_hz, sigma_per_s, dominant l or -1) of the identified modes of the rebuilt coarse brake."""
    model = rig_brake(float(pad_modulus), float(damping_ratio), _PRESSURE)
    res = solve_point(model, model.point(0.0, 0.0), _BAND_HZ, use_projection=False)
    out = []
    for i in range(len(res.spectrum)):
        p = res.participation[i]
        seen = p.kinetic.get("disc", 0.0) + sum(v for c, v in p.kinetic.items() if c.startswith("pad"))
        if seen < 0.25:
            continue
        l = p.nodal_diameters[0][0] if p.nodal_diameters and p.nodal_diameters[0][1] >= 0.7 else -1
        out.append((float(res.spectrum.frequency_hz[i]), float(res.spectrum.sigma[i]), int(l)))
    return tuple(out)


def _assembly_rows(pad_modulus: float, damping_ratio: float) -> list[Row]:
    rows = []
    for j, (f, sigma, l) in enumerate(_assembly_truth(pad_modulus, damping_ratio)):
        rows.append(Row("assembly_mode", f, 0 if l >= 0 else None, l if l >= 0 else None, omega_rad_s=0.0,
                        friction_coefficient=0.0, line_pressure_pa=_PRESSURE, sigma_per_s=sigma, label=f"A{j + 1:02d}"))
    return rows


def _pad(rng, size):
    if size is None:
        lo, hi = (0.6, 0.87) if rng.uniform() < 0.5 else (1.15, 1.5)
        ratio = 10 ** rng.uniform(math.log10(lo), math.log10(hi))
    else:  # size in [-1, 1]: -1 the softest, +1 the stiffest
        ratio = 1.5 ** float(size) if size >= 0 else 0.6 ** float(-size)
    E = BASE_PAD_MODULUS * ratio
    return _assembly_rows(E, BASE_DAMPING_RATIO), {"pad_modulus": E, "pad_modulus_scale": ratio}


_SQUEAL_CONDITIONS = ((6.2, 0.7), (6.2, 0.5))  # (Omega rad/s, mu) of the squeal tests


def _squeal_rows(slope: float, modes: int) -> list[Row]:
    rows = []
    for omega, mu in _SQUEAL_CONDITIONS:
        rows += squeal_rows(slope, omega=omega, mu=mu, pressure=_PRESSURE, max_modes=modes)[0]
    return [replace(r, label=f"S{j + 1:02d}") for j, r in enumerate(rows)]


def _friction(rng, size, modes):
    if size is None:
        # a falling law steeper than about -0.15 s/m makes the pads' tangential DOFs diverge
        # (real eigenvalues ~ +4e5 1/s at -0.2 s/m: stick-slip, not squeal) on this model
        slope = float(rng.uniform(0.05, 0.4)) if rng.uniform() < 0.5 else -float(rng.uniform(0.04, 0.12))
    else:  # size in [-1, 1]: -1 -> -0.12 s/m, +1 -> +0.4 s/m
        slope = 0.4 * float(size) if size >= 0 else 0.12 * float(size)
    return _squeal_rows(slope, modes), {"friction_slope": slope}


_SPIN_MU = 0.7  # friction coefficient of the spinning-disc squeal tests
_SPIN_LOW = 6.2  # rad/s, the reference (paper's) speed of the spinning-disc squeal tests


def _gyroscopic(rng, size, modes):
    top = float(rng.uniform(900.0, 1500.0)) if size is None else 900.0 + 600.0 * float(size)
    speeds = (_SPIN_LOW, top / 3.0, 2.0 * top / 3.0, top)
    plate = RitzPlate(**PAPER_DISC)
    rows = spinning_squeal_rows(plate, speeds, mu=_SPIN_MU, pressure=_PRESSURE, max_modes=modes)
    n = np.arange(1, _N_MAX + 1)
    lam = np.array([(_family_lambda(plate, int(k), top)) for k in n])
    g = float(np.sum(lam * n**2) / np.sum(n**4))  # least-squares lambda_0n ~ g n^2 over n = 1..9
    return ([replace(r, label=f"S{j + 1:02d}") for j, r in enumerate(rows)],
            {"top_speed_rad_s": top, "speeds_rad_s": [float(w) for w in speeds], "southwell_equivalent_g": g})


def _family_lambda(plate, n: int, spin: float) -> float:
    """Southwell coefficient (omega^2(Omega) - omega^2(0)) / Omega^2 of the (0, n) mode at *spin*."""
    return float(stiffening(plate, spin, [0], [n])[0] / spin**2)


def _damping(rng, size):
    ratio = 10 ** rng.uniform(math.log10(0.003), math.log10(0.02)) if size is None else 0.001 + 0.019 * float(size)
    return _assembly_rows(BASE_PAD_MODULUS, ratio), {"stationary_damping_ratio": ratio}


# ----------------------------------------------------------------------------- the generator
def generate_case(effect: str, rng: np.random.Generator, *, size: float | None = None, noise: Noise | None = None,
                  kind: str | None = None, squeal_modes: int = 12, variant: str | None = None) -> RigCase:
    """One blind case of *effect* with its size drawn from *rng* (or set by *size*).

    Parameters
    ----------
    effect : str
        One of :data:`EFFECTS`.
    rng : numpy.random.Generator
        All randomness (effect size, noise) comes from it.
    size : float, optional
        Fixes the effect size instead of drawing it: in [0, 1] (0: absent or the weakest of the
        range, see each generator); for ``pad_stiffness`` and ``friction_velocity_slope`` in [-1, 1]
        (the sign: softer/stiffer pads, falling/rising friction law).
    noise : Noise, optional
        Measurement noise (default :class:`~squeal.bench.rig.measure.Noise`()).
    kind : {"disc", "assembly", "squeal"}, optional
        For ``none`` only: a disc or an assembly modal test or squeal tests (default: drawn, 1/3 each).
    squeal_modes : int
        Squeal tests: the most unstable modes integrated (and reported) per test condition, the
        fastest-growing first; fewer is quicker (e.g. for tests).
    variant : str, optional
        The variant of a truth with several (:data:`VARIANTS`; default: the first).
    """
    if effect not in EFFECTS:
        raise ParameterError(f"effect '{effect}' is not one of {list(EFFECTS)}{nearest(effect, EFFECTS)}")
    kinds = ("disc", "assembly", "squeal")
    if kind is not None and kind not in kinds:
        raise ParameterError(f"kind must be one of {list(kinds)} but found '{kind}'{nearest(kind, kinds)}")
    if size is not None:
        lo = -1.0 if effect in ("pad_stiffness", "friction_velocity_slope") else 0.0
        if not (math.isfinite(size) and lo <= size <= 1.0):
            raise ParameterError(f"size must lie in [{lo:g}, 1] for effect '{effect}' but found {size}")
    choices = VARIANTS.get(effect, (None,))
    if variant is not None and variant not in choices:
        raise ParameterError(f"variant must be one of {list(c for c in choices if c)} for effect '{effect}' but found "
                             f"'{variant}'{nearest(variant, [c for c in choices if c])}")
    variant = variant or choices[0]
    noise = Noise() if noise is None else noise
    config = _disc_config()
    if effect == "none":
        kind = kind or kinds[int(rng.integers(3))]
        if kind == "squeal":
            rows, params, config = _squeal_rows(0.0, squeal_modes), {"test": "squeal"}, _brake_config()
        elif kind == "assembly":
            rows, params, config = _assembly_rows(BASE_PAD_MODULUS, BASE_DAMPING_RATIO), {"test": "assembly"}, _brake_config()
        else:
            freqs, split, params = _none_disc(rng, size)
            rows, params = _disc_rows(freqs, rng), {"test": "disc"}
    elif effect in ("pad_stiffness", "damping", "friction_velocity_slope", "gyroscopic"):
        if effect == "gyroscopic":
            rows, params = _gyroscopic(rng, size, min(squeal_modes, 10))
        elif effect == "friction_velocity_slope":
            rows, params = _friction(rng, size, squeal_modes)
        else:
            rows, params = (_pad if effect == "pad_stiffness" else _damping)(rng, size)
        config = _brake_config()
    elif effect == "transverse_shear":
        freqs, _, params, h = _shear(rng, size)
        rows, config = _disc_rows(freqs, rng), _disc_config(h)
    elif effect == "in_plane_modes":
        freqs, extra, params = _in_plane(rng, size)
        rows = sorted(_disc_rows(freqs, rng) + extra, key=lambda r: r.frequency_hz)
    elif effect == "hub_flexibility":
        freqs, _, params = (_hub_two_spring if variant == "two_spring" else _hub)(rng, size)
        rows = _disc_rows(freqs, rng)
    elif effect == "outside":
        freqs, _, params = _outside(rng, size)
        rows = _disc_rows(freqs, rng)
    else:  # disc_asymmetry, mixed
        freqs, split, params = (_mixed if effect == "mixed" else
                                _harmonic_asymmetry if variant == "harmonic" else _asymmetry)(rng, size)
        rows = _disc_rows(freqs, rng, split=split)
    if variant is not None:
        params = {"variant": variant, **params}
    if not rows:
        raise ParameterError(f"the {effect} case drawn has no observation (no mode to report)")
    measured, info = observe(rows, rng, noise)
    test = {"assembly_mode": "assembly modal test (Omega = 0, mu = 0)", "squeal": "squeal tests",
            "disc_mode": "disc modal test"}[rows[0].kind]
    comments = [f"virtual rig: {test}; {len(measured)} rows; frequency scatter {100 * info['scatter']:.2f} % "
                "(one sigma, stated per row as uncertainty_hz)"]
    info["rows"] = len(measured)
    truth = {"effect": effect, "parameters": params}
    if effect == "mixed":
        truth["effects"] = list(params["effects"])
    return RigCase(to_csv(measured, comments), config, truth, info)


def write_case(case: RigCase, directory: str | Path, name: str = "case") -> dict:
    """Write ``NAME.csv`` (and ``NAME.toml`` with the base model) into *directory*, atomically.

    The truth is not written (it stays with the caller). Returns the paths written.
    """
    d = Path(directory)
    out = {}

    def text_writer(text):
        return lambda tmp: Path(tmp).write_text(text, encoding="utf-8")

    out["measurements"] = atomic_write(d / f"{name}.csv", text_writer(case.measurements_csv))
    if case.model_config is not None:
        tomllib.loads(case.model_config)  # refuse to write a broken configuration
        out["model"] = atomic_write(d / f"{name}.toml", text_writer(case.model_config))
    return out

"""The same brake with different disc models: which unstable modes move, appear or vanish.

One stationary model (built, contact-checked and reduced once) is coupled with each disc model
of :data:`DEFAULT_VARIANTS` (the ``[disc]`` section with ``model`` / ``in_plane_modes``
overridden) and solved at every operating point of ``[analysis]``. Unstable modes of each variant
are paired with those of the first (the reference) by an assignment on the stationary part of
the eigenvectors (modal assurance criterion, the stationary model being common to all
variants) and frequency; unpaired reference modes *vanish*, unpaired variant modes *appear*.
For each unstable mode the share of kinetic energy in in-plane disc modes says whether in-plane
modes take part.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from ..core.coupling import disc_kinds
from ..errors import ParameterError
from ..errors import nearest
from ..model.build import solve_point
from ..model import build as model_build
from ..model.config import SCHEMA
from ..plots import _plt, _save

__all__ = ["DEFAULT_VARIANTS", "variants_named", "UnstableMode", "VariantResult", "DiscComparison", "compare_discs", "plot_comparison"]

#: A top-hat disc fitted to the FE column of Table I (squeal.disc.fit.fit_top_hat, 3 mm elements; its RMS
#: error: README, "Higher-fidelity discs")
#: with the ring's inner radius held at 84 mm, inside the reference brake's pads (r >= 85 mm).
TOPHAT_TABLE1 = {
    "model": "axisymmetric", "in_plane_modes": True, "inner_radius": 0.084, "outer_radius": 0.133, "thickness": 0.0135,
    "hat_height": 0.01979, "hat_wall_thickness": 0.015, "hat_radius": 0.08408, "flange_inner_radius": 0.0325,
    "flange_thickness": 0.01524, "bolt_circle_radius": 0.03566, "youngs_modulus": 1.1106e11, "inner_edge": "elastic",
    "hub_axial_stiffness": 8.738e10, "hub_radial_stiffness": 8.738e10, "hub_tangential_stiffness": 8.738e10,
    "element_size": 0.003,
}

#: (name, [disc] overrides): the Kirchhoff plate of the paper first (the reference).
DEFAULT_VARIANTS = (
    ("plate", {"model": "plate", "in_plane_modes": False}),
    ("plate+inplane", {"model": "plate", "in_plane_modes": True}),
    ("mindlin", {"model": "mindlin", "in_plane_modes": False}),
    ("axisymmetric", {"model": "axisymmetric", "in_plane_modes": False}),
    ("axisymmetric+inplane", {"model": "axisymmetric", "in_plane_modes": True}),
    ("tophat-table1", TOPHAT_TABLE1),
)

#: Pairing: MAC of the stationary parts at least this, and frequencies within this fraction.
MIN_MAC = 0.5
MAX_RELATIVE_SHIFT = 0.15


def variants_named(names: str):
    """The :data:`DEFAULT_VARIANTS` named in a comma-separated list, in that order."""
    known = dict(DEFAULT_VARIANTS)
    out = []
    for name in (n.strip() for n in names.split(",") if n.strip()):
        if name not in known:
            raise ParameterError(f"unknown disc variant '{name}'{nearest(name, known)}; valid: {list(known)}")
        out.append((name, known[name]))
    if not out:
        raise ParameterError(f"no disc variant named in '{names}'; valid: {list(known)}")
    return tuple(out)


@dataclass(frozen=True)
class UnstableMode:
    """One unstable mode of one variant at one operating point."""

    mu: float
    omega_rad_s: float
    frequency_hz: float
    sigma_per_s: float
    noise_index: float
    in_plane_share: float  #: share of the kinetic energy in in-plane disc modes
    disc_share: float  #: share of the kinetic energy in the disc
    nodal_diameter: int  #: |l| of the disc mode family with the largest kinetic energy

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass(frozen=True)
class VariantResult:
    """The unstable modes of one disc variant and, for all but the reference, their pairing."""

    name: str
    disc_modes: int
    in_plane_disc_modes: int
    unstable: tuple
    paired_with: tuple  #: per unstable mode: index into the reference's unstable modes, or -1 (appeared)
    mac: tuple  #: MAC with the paired reference mode (nan when unpaired)
    vanished: tuple  #: reference modes with no partner here

    def to_dict(self) -> dict:
        return {"name": self.name, "disc_modes": self.disc_modes, "in_plane_disc_modes": self.in_plane_disc_modes,
                "unstable": [dict(u.to_dict(), paired_with=int(p), mac=None if math.isnan(m) else float(m))
                             for u, p, m in zip(self.unstable, self.paired_with, self.mac)],
                "vanished": [int(v) for v in self.vanished]}


@dataclass(frozen=True)
class DiscComparison:
    """The result of :func:`compare_discs`; ``variants[0]`` is the reference."""

    variants: tuple
    band_hz: tuple

    def summary(self) -> list[str]:
        """Readable lines: per variant, each reference mode's fate and the new modes."""
        ref = self.variants[0]
        lines = [f"reference '{ref.name}': {len(ref.unstable)} unstable modes in {self.band_hz[0]:g}-{self.band_hz[1]:g} Hz"]
        for v in self.variants[1:]:
            moved = [(i, j) for i, j in enumerate(v.paired_with) if j >= 0]
            lines.append(f"'{v.name}' ({v.disc_modes} disc modes, {v.in_plane_disc_modes} in-plane): "
                         f"{len(moved)} moved, {sum(1 for j in v.paired_with if j < 0)} appeared, "
                         f"{len(v.vanished)} vanished")
            for i, j in moved:
                a, b = ref.unstable[j], v.unstable[i]
                lines.append(f"    {a.frequency_hz:8.1f} -> {b.frequency_hz:8.1f} Hz (Omega {a.omega_rad_s:g}), sigma "
                             f"{a.sigma_per_s:.3g} -> {b.sigma_per_s:.3g} 1/s, MAC {v.mac[i]:.2f}, in-plane {b.in_plane_share:.1%}")
            for i, j in enumerate(v.paired_with):
                if j < 0:
                    b = v.unstable[i]
                    lines.append(f"    appeared {b.frequency_hz:8.1f} Hz (Omega {b.omega_rad_s:g}), sigma {b.sigma_per_s:.3g} 1/s, "
                                 f"in-plane {b.in_plane_share:.1%}, l = {b.nodal_diameter}")
            for j in v.vanished:
                a = ref.unstable[j]
                lines.append(f"    vanished {a.frequency_hz:8.1f} Hz (Omega {a.omega_rad_s:g})")
        return lines

    def to_dict(self) -> dict:
        return {"band_hz": list(self.band_hz), "variants": [v.to_dict() for v in self.variants]}


def _unstable_modes(model, cfg) -> tuple[list, list]:
    """(UnstableMode list, stationary parts of their eigenvectors) over the operating points."""
    brake = model.brake
    kinds = np.asarray(disc_kinds(brake.disc))
    in_plane = kinds != "out_of_plane"
    Mst = brake.stationary.mass
    a = cfg["analysis"]
    modes, shapes = [], []
    for omega in a["disc_speeds"]:
        for mu in a["friction_coefficient"]:
            r = solve_point(model, model.point(mu, omega), tuple(a["band_hz"]), use_projection=False)
            s = r.spectrum
            for i in s.unstable():
                xi = brake.Q @ s.vectors[:, i]
                x = brake.T @ xi
                y = xi[brake.disc_slice]
                e_disc = np.abs(y) ** 2  # mass-normalised disc coordinates
                e_st = float(np.real(np.vdot(x, Mst @ x)))
                total = e_disc.sum() + e_st
                fam = np.abs(brake.disc_l)
                by_l = {int(l): float(e_disc[fam == l].sum()) for l in np.unique(fam)}
                modes.append(UnstableMode(float(mu), float(omega), float(s.frequency_hz[i]), float(s.sigma[i]),
                                          float(s.noise_index[i]), float(e_disc[in_plane].sum() / total),
                                          float(e_disc.sum() / total), max(by_l, key=by_l.get)))
                shapes.append(x)
    return modes, shapes


def _pair(ref_modes, ref_shapes, modes, shapes):
    """Assignment of *modes* to *ref_modes* at equal operating points (MAC and frequency)."""
    n, m = len(modes), len(ref_modes)
    paired, macs = np.full(n, -1), np.full(n, np.nan)
    if n and m:
        mac = np.zeros((n, m))
        for i, (u, x) in enumerate(zip(modes, shapes)):
            for j, (v, z) in enumerate(zip(ref_modes, ref_shapes)):
                if (u.mu, u.omega_rad_s) != (v.mu, v.omega_rad_s):
                    continue
                if abs(u.frequency_hz / v.frequency_hz - 1) > MAX_RELATIVE_SHIFT:
                    continue
                mac[i, j] = abs(np.vdot(x, z)) ** 2 / (np.vdot(x, x).real * np.vdot(z, z).real)
        rows, cols = scipy.optimize.linear_sum_assignment(-mac)
        for i, j in zip(rows, cols):
            if mac[i, j] >= MIN_MAC:
                paired[i], macs[i] = j, mac[i, j]
    vanished = tuple(sorted(set(range(m)) - set(paired[paired >= 0].tolist())))
    return tuple(int(p) for p in paired), tuple(float(x) for x in macs), vanished


def compare_discs(cfg: dict, variants=DEFAULT_VARIANTS, *, progress=None, model=None) -> DiscComparison:
    """Analyse the brake of *cfg* with each disc variant; see the module docstring.

    Parameters
    ----------
    cfg : dict
        A validated configuration; its ``[disc]`` section is the base every variant overrides.
    variants : sequence of (name, overrides)
        ``overrides`` are ``[disc]`` keys; the first variant is the reference.
    progress : callable, optional
        ``progress(message)`` before each step.
    model : AnalysisModel, optional
        A model built from *cfg* whose stationary part is reused (default: built here).
    """
    if not variants:
        raise ParameterError("compare_discs: expected at least one variant")
    for name, over in variants:
        for key in over:
            if key not in SCHEMA["disc"]:
                raise ParameterError(f"variant '{name}': unknown [disc] key '{key}'{nearest(key, SCHEMA['disc'])}")
    say = progress or (lambda message: None)
    if model is None:
        say("stationary model (built once)")
        model = model_build.build_model(cfg, projected=False, progress=say)
    results = []
    ref_modes = ref_shapes = None
    for name, over in variants:
        say(f"disc variant '{name}'")
        c = copy.deepcopy(cfg)
        c["disc"].update(over)
        m = model_build.build_model(c, projected=False, stationary_from=model)
        modes, shapes = _unstable_modes(m, c)
        kinds = np.asarray(disc_kinds(m.brake.disc))
        if ref_modes is None:
            ref_modes, ref_shapes = modes, shapes
            paired, macs, vanished = tuple(range(len(modes))), (1.0,) * len(modes), ()
        else:
            paired, macs, vanished = _pair(ref_modes, ref_shapes, modes, shapes)
        results.append(VariantResult(name, len(kinds), int(np.sum(kinds != "out_of_plane")), tuple(modes), paired, macs,
                                     vanished))
    return DiscComparison(tuple(results), tuple(cfg["analysis"]["band_hz"]))


def plot_comparison(result: DiscComparison, path) -> None:
    """Noise index against frequency of the unstable modes of every variant (PNG), moves drawn as arrows."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9, 5.5))
    markers = "os^vDP*X"
    ref = result.variants[0]
    for k, v in enumerate(result.variants):
        f = [u.frequency_hz / 1e3 for u in v.unstable]
        a = [u.noise_index for u in v.unstable]
        ax.scatter(f, a, marker=markers[k % len(markers)], s=60 if k else 40, label=f"{v.name} ({len(v.unstable)} unstable)",
                   facecolors="none" if k else f"C{k}", edgecolors=f"C{k}", linewidths=1.2, zorder=3)
        if k:
            for u, j in zip(v.unstable, v.paired_with):
                if j >= 0:
                    r = ref.unstable[j]
                    ax.annotate("", (u.frequency_hz / 1e3, u.noise_index), (r.frequency_hz / 1e3, r.noise_index),
                                arrowprops=dict(arrowstyle="->", color=f"C{k}", lw=0.8, alpha=0.7))
    ax.set_xlabel("frequency (kHz)")
    ax.set_ylabel("noise index sigma / |lambda|")
    ax.set_yscale("log")
    ax.set_title("Unstable modes of the reference brake with each disc model (arrows: moved from the plate)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    _save(fig, path)
    plt.close(fig)

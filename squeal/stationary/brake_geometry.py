"""The dimensions of the reference brake and its two plan grids.

This module holds :class:`BrakeGeometry` (the dimensions, the z levels derived from them and
their consistency checks) and the 2-D plan meshes in the x-y plane that
:func:`squeal.stationary.brake_mesh.brake_mesh` extrudes along z: the O-gridded plan of the
calliper, piston, carrier and pins, and the (r, theta) tensor grid of the pads and back plates.
Frame, sides and the rest of the model: :mod:`squeal.stationary.brake` (cylindrical
(r, theta, z) about the disc axis, pads centred on theta = 0, the outboard pad above the disc).
Everything is in SI units; below, lengths in mm and angles in degrees for readability.

Geometry (defaults of :class:`BrakeGeometry`)
---------------------------------------------
=====================  ================================================================
pads (each)            friction material r 85..130, theta -30..30, 10 mm thick, of which
                       the 1 mm next to the disc is the *friction layer*
back plates (each)     steel, r 85..130, theta -36..36 (the ears beyond +-30 engage the
                       carrier abutments), 5 mm: z 16..21 (outboard), -21..-16 (inboard)
piston                 steel cup, centred at r = 107.5, theta = 0; outer radius 21, inner 15,
                       z -52..-21 (rim on the inboard back plate), bottom 6 mm thick
calliper               housing r 72..149, theta -22..22, z -60..-23 with a bore of radius
                       21 for the piston (bore bottom at z = -52); bridge over the disc rim
                       r 137..149, z -23..29; two fingers theta +-(16..22), r 85..137,
                       z 21..29 on the outboard back plate; two lugs r 100..124,
                       theta +-(22..50), z -60..-52 carrying the guide pins
guide pins             steel, radius 6, axis at r = 112, theta = +-43, z -60..-23; bonded to
                       the lugs (shared nodes) over z -60..-52, sliding in blind bores of the
                       carrier over z -46..-23
carrier bracket        two arms theta +-(36..50): base r 72..149, z -36..-16 with a boss
                       around the pin bore down to z = -46, a bridge over the disc rim
                       r 137..149, z -16..16, and the outboard abutment r 85..149, z 16..29.
                       The faces theta = +-36 are the abutments of both back plates. The
                       feet (base bottom z = -36, r <= 100) are bolted to the knuckle: their
                       nodes are fixed and their DOFs eliminated.
=====================  ================================================================

Two plan grids are extruded along z. The calliper, piston, carrier and pins share one (O-grids
around the piston and the pins), so the bore walls, the piston bottom and the pin surfaces join
coincident nodes of the two solids. The pads with their back plates have their own structured
(r, theta) grid with ``pad_divisions = (n_r, n_theta)`` elements across the friction face (the
ears beyond +-30 deg at the same angular spacing): the contact-face density is a parameter of its
own, independent of the element size elsewhere. Their faces towards the piston rim, the fingers
and the abutments therefore do not match the other solids' nodes; the averaged interface springs
(:mod:`squeal.stationary.interface`) do not need matching nodes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError

__all__ = ["BrakeGeometry"]


@dataclass(frozen=True)
class BrakeGeometry:
    """Dimensions of the reference brake (m, degrees). See the module docstring for the layout."""

    disc_inner_radius: float = 0.045
    disc_outer_radius: float = 0.133
    disc_thickness: float = 0.012
    pad_inner_radius: float = 0.085
    pad_outer_radius: float = 0.130
    pad_half_angle: float = 30.0
    friction_thickness: float = 0.010
    layer_thickness: float = 0.001
    backplate_half_angle: float = 36.0
    backplate_thickness: float = 0.005
    piston_radius: float = 0.021
    piston_inner_radius: float = 0.015
    piston_length: float = 0.031
    piston_bottom_thickness: float = 0.006
    piston_window_half_angle: float = 16.0
    housing_inner_radius: float = 0.072
    housing_half_angle: float = 22.0
    housing_gap: float = 0.002
    housing_bottom_thickness: float = 0.008
    bridge_inner_radius: float = 0.137
    bridge_outer_radius: float = 0.149
    finger_thickness: float = 0.008
    pin_radius_position: float = 0.112
    pin_angle: float = 43.0
    pin_radius: float = 0.006
    pin_window_radial_half_width: float = 0.012
    carrier_outer_angle: float = 50.0
    carrier_base_bottom: float = -0.036
    carrier_boss_bottom: float = -0.046
    carrier_foot_outer_radius: float = 0.100
    seal_band: tuple[float, float] = (-0.036, -0.023)

    # ---- derived levels
    @property
    def z_surface(self) -> float:
        return 0.5 * self.disc_thickness

    @property
    def piston_centre_radius(self) -> float:
        return 0.5 * (self.pad_inner_radius + self.pad_outer_radius)

    def levels(self) -> dict:
        zs = self.z_surface
        bp_top = zs + self.friction_thickness + self.backplate_thickness
        rim = -bp_top
        piston_bottom = rim - self.piston_length
        housing_top = rim - self.housing_gap
        housing_bottom = piston_bottom - self.housing_bottom_thickness
        return {
            "zs": zs,
            "layer": zs + self.layer_thickness,
            "pad_top": zs + self.friction_thickness,
            "bp_top": bp_top,
            "finger_top": bp_top + self.finger_thickness,
            "rim": rim,
            "piston_bottom": piston_bottom,
            "cup_bottom": piston_bottom + self.piston_bottom_thickness,
            "housing_top": housing_top,
            "housing_bottom": housing_bottom,
            "lug_top": piston_bottom,
            "pin_top": housing_top,
            "carrier_base_bottom": self.carrier_base_bottom,
            "carrier_boss_bottom": self.carrier_boss_bottom,
        }

    def check(self) -> None:
        L = self.levels()
        if self.disc_outer_radius >= self.bridge_inner_radius:
            raise ParameterError("geometry: the calliper and carrier bridges must clear the disc rim")
        if not (self.disc_inner_radius < self.pad_inner_radius < self.pad_outer_radius <= self.disc_outer_radius):
            raise ParameterError("geometry: the pads must lie on the disc's friction ring")
        if not (self.piston_inner_radius < self.piston_radius < 0.5 * (self.pad_outer_radius - self.pad_inner_radius)):
            raise ParameterError("geometry: the piston must fit radially on the pad")
        if not (self.piston_window_half_angle < self.housing_half_angle < self.pad_half_angle < self.backplate_half_angle
                < self.carrier_outer_angle):
            raise ParameterError("geometry: angles must increase: piston window < housing < pad < back plate < carrier")
        rc = self.piston_centre_radius
        if self.piston_radius >= rc * math.sin(math.radians(self.piston_window_half_angle)) * 0.98:
            raise ParameterError("geometry: the piston does not fit in its angular window")
        pw = self.pin_window_radial_half_width
        if not self.pad_inner_radius < self.pin_radius_position - pw < self.pin_radius_position + pw < self.pad_outer_radius:
            raise ParameterError("geometry: the pin window must lie within the pad's radial range")
        if not (self.backplate_half_angle < self.pin_angle < self.carrier_outer_angle):
            raise ParameterError("geometry: the pins must lie in the carrier arms")
        if not L["housing_bottom"] < L["lug_top"] < self.carrier_boss_bottom:
            raise ParameterError("geometry: the lugs must lie below the carrier bosses")
        if not (self.carrier_boss_bottom < self.carrier_base_bottom < L["pin_top"] < L["rim"]):
            raise ParameterError("geometry: carrier boss < base bottom < pin top < piston rim must hold")


# =============================================================================== 2-D plan mesh
@dataclass
class _Plan:
    xy: np.ndarray  # (n2d, 2)
    quads: np.ndarray  # (nc, 4) CCW
    rc: np.ndarray  # zone centre radius (m)
    tc: np.ndarray  # zone centre angle (deg)
    incl: np.ndarray  # inclusion id or -1
    region: np.ndarray  # 0 inside the first circle, 1 between circles 1 and 2, ...


def _divisions(breaks: np.ndarray, length: np.ndarray, size: float) -> np.ndarray:
    """Node coordinates subdividing each interval of *breaks* into ceil(length / size) parts."""
    out = [breaks[:1]]
    for i in range(len(breaks) - 1):
        n = max(1, int(math.ceil(length[i] / size - 1e-6)))
        out.append(np.linspace(breaks[i], breaks[i + 1], n + 1)[1:])
    return np.concatenate(out)


def _uniq(values) -> np.ndarray:
    v = np.unique(np.round(np.asarray(values, dtype=float), 12))
    return v


def _plan(g: BrakeGeometry, size: float) -> tuple[_Plan, dict]:
    rp = g.piston_centre_radius
    pw = g.pin_window_radial_half_width
    rb = _uniq([g.housing_inner_radius, g.pad_inner_radius, g.pin_radius_position - pw, g.pin_radius_position + pw,
                g.pad_outer_radius, g.bridge_inner_radius, g.bridge_outer_radius])
    angles = [g.carrier_outer_angle, g.backplate_half_angle, g.pad_half_angle, g.housing_half_angle,
              g.piston_window_half_angle]
    tb = _uniq([s * a for a in angles for s in (-1, 1)])
    r_nodes = _divisions(rb, np.diff(rb), size)
    t_nodes = _divisions(tb, np.radians(np.diff(tb)) * 0.5 * (g.pad_inner_radius + g.pad_outer_radius), size)
    nr, nt = r_nodes.size, t_nodes.size
    R, T = np.meshgrid(r_nodes, np.radians(t_nodes), indexing="ij")  # (nr, nt)
    xy_t = np.stack([R * np.cos(T), R * np.sin(T)], axis=-1)  # (nr, nt, 2)
    tid = np.arange(nr * nt).reshape(nr, nt)  # tensor node ids: ir * nt + it
    xy = [xy_t.reshape(-1, 2)]
    n_next = nr * nt

    def idx(arr, v):
        i = int(np.argmin(np.abs(arr - v)))
        if abs(arr[i] - v) > 1e-9:
            raise ParameterError(f"mesh: break {v} not on the grid")
        return i

    # inclusions: (r range, theta range, centre, radii of the circles)
    incls = [
        ((g.pad_inner_radius, g.pad_outer_radius), (-g.piston_window_half_angle, g.piston_window_half_angle),
         (rp, 0.0), (g.piston_inner_radius, g.piston_radius)),
        ((g.pin_radius_position - pw, g.pin_radius_position + pw), (g.backplate_half_angle, g.carrier_outer_angle),
         (g.pin_radius_position, g.pin_angle), (g.pin_radius,)),
        ((g.pin_radius_position - pw, g.pin_radius_position + pw), (-g.carrier_outer_angle, -g.backplate_half_angle),
         (g.pin_radius_position, -g.pin_angle), (g.pin_radius,)),
    ]
    covered = np.zeros((nr - 1, nt - 1), dtype=bool)
    quads, rc, tc, inc, reg = [], [], [], [], []
    for k, ((r0, r1), (t0, t1), (cr, ct), radii) in enumerate(incls):
        i0, i1, j0, j1 = idx(r_nodes, r0), idx(r_nodes, r1), idx(t_nodes, t0), idx(t_nodes, t1)
        covered[i0:i1, j0:j1] = True
        c = np.array([cr * math.cos(math.radians(ct)), cr * math.sin(math.radians(ct))])
        # perimeter, counter-clockwise in (r, theta)
        per = ([(i, j0) for i in range(i0, i1)] + [(i1, j) for j in range(j0, j1)]
               + [(i, j1) for i in range(i1, i0, -1)] + [(i0, j) for j in range(j1, j0, -1)])
        per_ids = np.array([tid[i, j] for i, j in per])
        P = xy_t[tuple(np.array(per).T)]  # (np, 2)
        d = P - c
        dist = np.linalg.norm(d, axis=1)
        if np.any(dist <= radii[-1] * 1.02):
            raise ParameterError("mesh: a circle does not fit in its window")
        s = 0.7 * radii[0] / dist.max()
        # core: the window's tensor nodes scaled towards c
        core_xy = c + s * (xy_t[i0:i1 + 1, j0:j1 + 1] - c)  # (ni+1, nj+1, 2)
        ni, nj = i1 - i0, j1 - j0
        core_ids = n_next + np.arange((ni + 1) * (nj + 1)).reshape(ni + 1, nj + 1)
        n_next += core_ids.size
        xy.append(core_xy.reshape(-1, 2))
        for a in range(ni):
            for b in range(nj):
                quads.append([core_ids[a, b], core_ids[a + 1, b], core_ids[a + 1, b + 1], core_ids[a, b + 1]])
                rc.append(0.5 * (r0 + r1)); tc.append(0.5 * (t0 + t1)); inc.append(k); reg.append(0)
        core_per = np.array([core_ids[i - i0, j - j0] for i, j in per])
        # contours along the rays: core boundary, circles, perimeter
        u = d / dist[:, None]
        contours = [c + s * d] + [c + rho * u for rho in radii] + [P]
        ring = [core_per]
        ring_region = []
        for q in range(len(contours) - 1):
            A, B = contours[q], contours[q + 1]
            gap = np.linalg.norm(B - A, axis=1).mean()
            m = max(1, int(math.ceil(gap / size - 1e-6)))
            for l in range(1, m + 1):
                if l == m and q == len(contours) - 2:
                    ring.append(per_ids)
                else:
                    pts = A + (B - A) * (l / m)
                    ids = n_next + np.arange(len(pts))
                    n_next += len(pts)
                    xy.append(pts)
                    ring.append(ids)
                ring_region.append(q)
        npr = len(per_ids)
        for l in range(len(ring) - 1):
            a, b = ring[l], ring[l + 1]
            for p in range(npr):
                p1 = (p + 1) % npr
                quads.append([a[p], a[p1], b[p1], b[p]])
                rc.append(0.5 * (r0 + r1)); tc.append(0.5 * (t0 + t1)); inc.append(k); reg.append(ring_region[l])
    for i in range(nr - 1):
        for j in range(nt - 1):
            if not covered[i, j]:
                quads.append([tid[i, j], tid[i + 1, j], tid[i + 1, j + 1], tid[i, j + 1]])
                rc.append(0.5 * (r_nodes[i] + r_nodes[i + 1])); tc.append(0.5 * (t_nodes[j] + t_nodes[j + 1]))
                inc.append(-1); reg.append(-1)
    xy = np.concatenate(xy)
    quads = np.array(quads, dtype=np.int64)
    # counter-clockwise orientation in the x-y plane
    p = xy[quads]
    area2 = ((p[:, 2, 0] - p[:, 0, 0]) * (p[:, 3, 1] - p[:, 1, 1]) - (p[:, 3, 0] - p[:, 1, 0]) * (p[:, 2, 1] - p[:, 0, 1]))
    flip = area2 < 0
    quads[flip] = quads[flip][:, ::-1]
    plan = _Plan(xy, quads, np.array(rc), np.array(tc), np.array(inc), np.array(reg))
    return plan, {"r_nodes": r_nodes, "t_nodes": t_nodes}


def _pad_plan(g: BrakeGeometry, divisions: tuple[int, int]):
    """The (r, theta) tensor grid of the pads and back plates: ``n_r`` x ``n_theta`` elements on the
    friction face (r pad_inner..pad_outer, theta -pad_half..pad_half) plus the back-plate ears
    at the same angular spacing. Returns (xy (n2d, 2), quads (nq, 4), rc, tc (deg), r_nodes,
    t_nodes (deg)); node ``ir * nt + it`` sits at (r_nodes[ir], t_nodes[it])."""
    n_r, n_t = divisions
    r_nodes = np.linspace(g.pad_inner_radius, g.pad_outer_radius, n_r + 1)
    dt = 2.0 * g.pad_half_angle / n_t
    n_e = max(1, math.ceil((g.backplate_half_angle - g.pad_half_angle) / dt - 1e-6))
    ear = np.linspace(g.pad_half_angle, g.backplate_half_angle, n_e + 1)
    t_nodes = np.concatenate([-ear[::-1], np.linspace(-g.pad_half_angle, g.pad_half_angle, n_t + 1)[1:-1], ear])
    nr, nt = r_nodes.size, t_nodes.size
    R, T = np.meshgrid(r_nodes, np.radians(t_nodes), indexing="ij")
    xy = np.column_stack([(R * np.cos(T)).ravel(), (R * np.sin(T)).ravel()])
    tid = np.arange(nr * nt).reshape(nr, nt)
    quads = np.stack([tid[:-1, :-1], tid[1:, :-1], tid[1:, 1:], tid[:-1, 1:]], axis=-1).reshape(-1, 4)  # CCW
    rc = np.repeat(0.5 * (r_nodes[:-1] + r_nodes[1:]), nt - 1)
    tc = np.tile(0.5 * (t_nodes[:-1] + t_nodes[1:]), nr - 1)
    return xy, quads, rc, tc, r_nodes, t_nodes

"""``squeal modes``: what a complex mode looks like (disc field, deformed mesh, GIF, ParaView files).

:func:`add_parser` declares the arguments; :func:`run` does the work and the report;
:func:`write_mode_outputs` writes one mode's files (``squeal analyze --modes`` uses it too).
"""

from __future__ import annotations

from . import common
from .common import load_case, progress_lines


def add_parser(sub) -> None:
    p = sub.add_parser("modes", help="mode shapes: disc field and deformed mesh (PNG), animation (GIF), ParaView files (VTU)",
                       parents=[common.config("TOML configuration (default: reference brake, paper's disc and conditions)"),
                                common.out("folder for the pictures and the VTU series (default squeal-out)"),
                                common.quiet()])
    which = p.add_mutually_exclusive_group()
    which.add_argument("--mode", type=int, metavar="N", help="mode number (1 = lowest in the band; default: the strongest "
                       "unstable mode, else mode 1)")
    which.add_argument("--frequency", type=float, metavar="HZ", help="the mode nearest this frequency (within 1 %%)")
    p.add_argument("--mu", type=float, help="friction coefficient (default: the case's nominal, first of [analysis] "
                   "friction_coefficient)")
    p.add_argument("--omega", type=float, metavar="RAD_S", help="disc speed in rad/s (default: the nominal, last of "
                   "[analysis] disc_speeds)")
    p.add_argument("--frames", type=int, default=24, metavar="N", help="phase steps over one period in the GIF and "
                   "the VTU series (default 24)")
    p.set_defaults(func=run)


def check_frames(frames: int) -> None:
    from ..errors import ParameterError

    if not 2 <= frames <= 360:
        raise ParameterError(f"--frames {frames}: expected 2 to 360 phase steps")


def check_drawable(case) -> None:
    """Refuse, before any work, an imported FE brake without node coordinates and a DOF table (nothing to draw)."""
    from ..errors import ConfigError
    from ..studies.mode_shapes import mesh_note

    fe = case.config.get("fe_brake")
    if fe is not None and (fe.nodes is None or fe.dofs is None):
        raise ConfigError(f"{case.config.get('_path', 'configuration')}: {mesh_note(f'FE brake {fe.name!r}')} and it has "
                          "no disc modes, so there is no mode shape to draw: give [fe_brake.output] nodes and dofs")


def write_mode_outputs(shape, outdir, frames: int) -> list:
    """The files of one mode in *outdir*: ``mode<N>_<f>Hz_disc.png``, ``_mesh.png``, ``.gif`` and ``_vtu/``."""
    from pathlib import Path

    from ..studies.mode_files import write_vtu_series
    from ..studies.mode_pictures import animate_mode, plot_disc_field, plot_mesh_field

    outdir = Path(outdir)
    stem = f"mode{shape.number:02d}_{shape.frequency_hz:.0f}Hz"
    paths = []
    if shape.disc is not None:
        paths.append(plot_disc_field(shape, outdir / f"{stem}_disc.png"))
    if shape.mesh is not None:
        paths.append(plot_mesh_field(shape, outdir / f"{stem}_mesh.png"))
    paths.append(animate_mode(shape, outdir / f"{stem}.gif", frames=frames))
    vtu = write_vtu_series(shape, outdir / f"{stem}_vtu", frames=frames, stem=stem)
    paths += [str(p) for p in vtu if p.suffix == ".pvd"]
    return paths


def describe(shape) -> str:
    """One line on the mode: frequency, growth, nodal diameters (participation and zero crossings), wave character."""
    from ..studies.mode_pictures import wave_text

    part = shape.participation
    nd = ""
    if part is not None and part.nodal_diameters:
        nd = "; participation: " + ", ".join(f"l = {l} ({s:.2f})" for l, s in part.nodal_diameters[:2]) + \
             f", dominant {part.dominant}"
    wave = wave_text(shape)
    return (f"mode {shape.number}: {shape.frequency_hz:.1f} Hz, sigma {shape.sigma:.4g} 1/s"
            f" ({'unstable' if shape.unstable else 'stable'})" + (f"; disc: {wave}" if wave else "") + nd)


def run(args) -> int:
    from pathlib import Path

    from ..io import OutputSet, check_output
    from ..model.build import build_model, solve_point
    from ..studies.mode_shapes import mode_shape, select_mode

    import math

    from ..errors import ParameterError

    check_frames(args.frames)
    for name, value in (("--mu", args.mu), ("--omega", args.omega)):
        if value is not None and not math.isfinite(value):
            raise ParameterError(f"{name} {value}: expected a finite number")
    case = load_case(args)
    check_drawable(case)
    outdir = check_output(Path(args.out), "--out", folder=True)
    say = progress_lines(args.quiet)
    model = build_model(case, progress=say)
    mu = case.nominal.mu if args.mu is None else args.mu
    omega = case.nominal.omega if args.omega is None else args.omega
    point = model.point(mu, omega)
    say(f"eigen solve mu = {mu:g}, Omega = {omega:g} rad/s")
    result = solve_point(model, point, case.band_hz)
    index = select_mode(result.spectrum, args.mode, args.frequency)
    say(f"mode shape {index + 1}")
    shape = mode_shape(model, result, index)
    print(describe(shape))
    if shape.note:
        print(f"note: {shape.note}")
    with OutputSet():
        paths = write_mode_outputs(shape, outdir, args.frames)
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0

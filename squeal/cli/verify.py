"""``squeal verify``: time integration (Eq. 24 and the disc-frame equations) of the predicted unstable modes.

On an imported FE brake: integration of its sparse quadratic eigenproblem's equations of motion
(:func:`transient.verify.verify_system`) from each of the top unstable modes of the exact region solve.

:func:`add_parser` declares the arguments; :func:`run` does the work and the report.
"""

from __future__ import annotations

from . import common
from .common import load_case, progress_lines


def add_parser(sub) -> None:
    p = sub.add_parser("verify", help="time integration (Eq. 24 and the disc-frame equations) of the predicted unstable modes",
                       parents=[common.config(), common.out(), common.quiet(None)])
    p.add_argument("--top", type=int, default=3, help="unstable modes to verify, by noise index (default 3)")
    p.add_argument("--threshold", type=float, default=0.0, help="noise-index threshold (default 0)")
    p.add_argument("--disc-cycles", type=float, default=10.0,
                   help="periods of each disc-frame record (default 10; its explicit steps follow the model's top mode)")
    p.set_defaults(func=run)


def run(args) -> int:
    from pathlib import Path

    from transient import plot_verification, verify
    from transient.verify import check_arguments, verify_system

    from ..model.build import build_model, solve_fe_point
    from ..io import OutputSet, check_output, write_json

    case = load_case(args)
    check_arguments(args.top, args.threshold, args.disc_cycles,
                    names=("--top", "--threshold", "--disc-cycles"))
    out = Path(args.out)
    for p in case.operating_points:
        for ext in ("png", "json"):
            check_output(out / f"verify_mu{p.mu:g}_omega{p.omega:g}.{ext}", "--out")
    say = progress_lines(args.quiet)
    model = build_model(case, projected=False, progress=say)
    with OutputSet() as outputs:  # every point's figure and JSON, committed together at the end
        for p in case.operating_points:
            point = model.point(p.mu, p.omega)
            if model.is_fe:  # the sparse QEP itself, from the modes of the exact region solve
                say(f"region solve at mu = {p.mu:g}, Omega = {p.omega:g} rad/s")
                exact = solve_fe_point(model, point).spectrum
                say(f"time integration of the top {args.top} unstable modes (sparse Pade stepping of the {model.system.n}-DOF QEP)")
                res = verify_system(model.system.at(point), exact.eigenvalues, exact.vectors, point=point, top=args.top,
                                    noise_index_threshold=args.threshold, stable="least_damped")
            else:
                say(f"time integration of the top {args.top} unstable modes at mu = {p.mu:g}, Omega = {p.omega:g} rad/s")
                res = verify(model.brake, point, top=args.top, noise_index_threshold=args.threshold,
                             band_hz=case.band_hz, stable="least_damped", disc_frame_cycles=args.disc_cycles)
            print(res.table())
            for note in res.notes:
                print(f"  note: {note}")
            stem = f"verify_mu{p.mu:g}_omega{p.omega:g}"
            plot_verification(res, out / f"{stem}.png")
            write_json(out / f"{stem}.json", res.to_dict())
    print(f"wrote {', '.join(str(p) for p in outputs.paths)}")
    return 0

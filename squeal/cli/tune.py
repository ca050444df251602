"""``squeal tune``: the Table III stiffnesses tuned so that unstable modes fall in the Table IV bands + 200 Hz.

:func:`add_parser` declares the arguments; :func:`run` does the work and the report.
"""

from __future__ import annotations

import math

from . import common
from .common import load_case, progress_lines


def add_parser(sub) -> None:
    p = sub.add_parser("tune", help="tune the Table III stiffnesses so unstable modes fall in the Table IV bands + 200 Hz",
                       parents=[common.config(), common.out(), common.quiet(None)])
    p.add_argument("--samples", type=int, default=256, help="quasi-random candidates (default 256)")
    p.add_argument("--shift", type=float, default=200.0, help="Hz added to the experimental bands (default 200)")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=run)


def run(args) -> int:
    from pathlib import Path

    from ..model.build import build_model
    from ..paper import table4_bands
    from ..studies.brake_tuning import MAX_SAMPLES, TABLE3_SPRINGS, BandTarget, tune_springs
    from ..core.eigen import spectrum
    from ..errors import ParameterError
    from ..io import OutputSet, atomic_write, check_output, write_json
    from ..progress import Progress

    case = load_case(args, fe="tune")
    if not 1 <= args.samples <= MAX_SAMPLES:
        raise ParameterError(f"--samples must be in [1, {MAX_SAMPLES}] but found {args.samples}")
    if not math.isfinite(args.shift):
        raise ParameterError(f"--shift must be a finite number of Hz but found {args.shift}")
    out = Path(args.out)
    for name in ("tuned.json", "tuned_springs.toml"):
        check_output(out / name, "--out")
    say = progress_lines(args.quiet)
    model = build_model(case, projected=True, progress=say)
    values = model.brake.system.nominal_values
    defaults = {n: values[n] for n in TABLE3_SPRINGS if n in values and values[n] > 0}
    mu, omega = case.tune_point.mu, case.tune_point.omega
    lo, hi = case.tune_band_hz
    targets = [BandTarget(b["low_hz"] + args.shift, b["high_hz"] + args.shift, f"{b['level_db']:g} dB") for b in table4_bands()]

    def fast(springs):
        s = model.projected.solve(model.point(mu, omega, springs)).band(lo, hi)
        return s.frequency_hz[s.unstable_mask()]

    def full(springs):
        s = spectrum(model.brake.system.at(model.point(mu, omega, springs))).band(lo, hi)
        return s.frequency_hz[s.unstable_mask()]

    say(f"tuning {len(defaults)} stiffnesses over {args.samples} samples (mu = {mu:g}, Omega = {omega:g} rad/s)")
    bar = Progress(args.samples, "tune")
    res = tune_springs(fast, defaults, targets, samples=args.samples, seed=args.seed, verify=full, progress=bar)
    bar.close()
    print(f"targets: Table IV bands + {args.shift:g} Hz; cost {res.default_cost:.2f} at the defaults -> {res.cost:.2f} "
          f"after {res.evaluations} evaluations (full solve at the end points)")
    print(f"{'band_hz':>13} {'default: nearest':>17} {'tuned: nearest':>15}  result")
    for b0, b1 in zip(res.default_bands, res.bands):
        lo, hi = b1["band"]
        n0 = "-" if b0["nearest_unstable_hz"] is None else f"{b0['nearest_unstable_hz']:.0f}"
        n1 = "-" if b1["nearest_unstable_hz"] is None else f"{b1['nearest_unstable_hz']:.0f}"
        print(f"{lo:>6.0f}-{hi:<6.0f} {n0:>17} {n1:>15}  {'hit' if b1['hit'] else 'miss by %.0f Hz' % b1['distance_hz']}")
    print("tuned stiffnesses:")
    for n, v in res.springs.items():
        print(f"  {n:<26} {v:.4g}  (default {defaults[n]:.4g})")
    text = "[springs]\n" + "".join(f"{n} = {v:.6g}\n" for n, v in res.springs.items())
    with OutputSet():
        write_json(out / "tuned.json", {"springs": res.springs, "defaults": defaults, "bands": res.bands,
                                        "default_bands": res.default_bands, "unstable_hz": res.unstable_hz,
                                        "mu": mu, "omega_rad_s": omega, "cost": res.cost, "default_cost": res.default_cost})
        atomic_write(out / "tuned_springs.toml", lambda tmp: Path(tmp).write_text(text))
    print(f"wrote {out / 'tuned.json'} and {out / 'tuned_springs.toml'} (a [springs] table for a configuration)")
    return 0

"""``squeal propensity``: squeal probability per band under parameter scatter (Monte Carlo, Sobol' indices).

:func:`add_parser` declares the arguments; :func:`run` does the work and the report.
"""

from __future__ import annotations

from ..errors import SquealError
from . import common
from .common import load_case, progress_lines


def add_parser(sub) -> None:
    p = sub.add_parser("propensity", help="squeal probability per band under parameter scatter (Monte Carlo, Sobol' indices)",
                       parents=[common.config("TOML configuration with a [propensity] section (default: built-in example)")])
    p.add_argument("--samples", type=int, required=True, metavar="N", help="evaluations (the Saltelli design may use fewer)")
    p.add_argument("--seed", type=int, help="seed of the design (default [propensity] seed)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler (tcp://host:8786) instead of local cores")
    p.add_argument("--workers", type=int, help="local processes (default all cores; 1: in this process)")
    p.add_argument("--out", default="squeal-out/propensity.jsonl", metavar="FILE",
                   help="samples streamed as JSON lines (default squeal-out/propensity.jsonl); summary FILE.json")
    p.add_argument("--resume", action="store_true", help="continue FILE: skip the finished samples (same configuration and seed)")
    p.add_argument("--plots", metavar="DIR", help="write PNG figures to DIR")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=run)


def run(args) -> int:
    import hashlib
    import json
    from pathlib import Path

    from ..model.build import build_model
    from ..io import OutputSet, check_output
    from ..progress import Progress
    from ..studies.propensity import (DaskExecutor, LocalExecutor, SerialExecutor, brake_evaluator, design, read_stream,
                             run_propensity, spec_from_config)

    case = load_case(args)
    cfg = case.config
    fe = "fe_brake" in cfg
    spec = _fe_spec(cfg) if fe else spec_from_config(cfg)  # everything is checked before the (long) model build
    seed = cfg["propensity"]["seed"] if args.seed is None else args.seed
    if seed < 0:
        raise SquealError(f"--seed must be >= 0 but found {seed}")
    des = design(spec, args.samples, seed)
    model_cfg = {k: v for k, v in cfg.items() if not k.startswith("_") and k not in ("propensity", "fe_brake")}
    if fe:  # the imported brake by its files and declarations
        b = cfg["fe_brake"]
        model_cfg["fe_brake"] = [str(b.source), [(t.matrix, str(t.file), t.coefficient.text, t.nnz) for t in b.terms],
                                 [(q.name, q.value, q.lower, q.upper) for q in b.parameters]]
    fingerprint = hashlib.sha256(json.dumps(model_cfg, sort_keys=True, default=str).encode()).hexdigest()[:16]
    out = Path(args.out)
    check_output(out, "--out")
    check_output(out.with_suffix(".json"), "--out")
    if args.plots:
        check_output(args.plots, "--plots", folder=True)
    if out.exists() and not args.resume:
        raise SquealError(f"{out} exists; continue it with --resume or remove it")
    if args.resume and out.exists():
        read_stream(out, spec.fingerprint(args.samples, seed, fingerprint))
    if args.scheduler:
        executor = DaskExecutor(args.scheduler)
    elif args.workers is not None and args.workers < 1:
        raise SquealError(f"--workers must be >= 1 but found {args.workers}")
    else:
        executor = SerialExecutor() if args.workers == 1 else LocalExecutor(args.workers)
    say = progress_lines(args.quiet)
    try:
        if fe:
            evaluator = _fe_evaluator(case, spec, say)
        else:
            model = build_model(case, projected=True, progress=say)
            say("damping terms")
            evaluator = brake_evaluator(model, case)
        say(f"{des.n_rows} samples of {len(spec.inputs)} inputs ({des.kind}) on {executor.name}")
        bar = Progress(des.n_rows, "propensity")
        res = run_propensity(evaluator, spec, args.samples, seed=seed, executor=executor, out=out, resume=args.resume,
                             progress=bar, model_fingerprint=fingerprint)
        bar.close()
    finally:
        executor.close()
    print(f"mu {evaluator.mu:g} and Omega {evaluator.omega:g} rad/s unless sampled; modes in "
          f"{spec.report_band_hz[0]:g}-{spec.report_band_hz[1]:g} Hz")
    print(res.summary())
    summary = out.with_suffix(".json")
    written = [str(out), str(summary)]
    with OutputSet():
        res.write_json(summary)
        if args.plots and res.complete:
            written += [str(p) for p in res.plot(args.plots)]
    print(f"wrote {', '.join(written)}")
    if not res.complete:
        f = res.failures[0]
        raise SquealError(f"{len(res.failures)} of {res.design.n_rows} samples failed (first: sample {f['index']}, "
                          f"{f['error']}); no probabilities reported; {out} holds the finished samples: fix the "
                          f"cause and continue with --resume")
    return 0


def _fe_spec(cfg):
    """The propensity spec of an FE brake: inputs among its declared parameters (ranges finite, the
    distributions inside them), bands ``[propensity] bands_hz`` (default: the analysis band)."""
    from ..errors import ConfigError
    from ..studies.propensity import spec_from_config

    brake, where = cfg["fe_brake"], cfg.get("_path", "configuration")
    if not cfg["propensity"]["inputs"]:
        raise ConfigError(f"{where}: [propensity.inputs] is required for an FE brake (e.g. [propensity.inputs.friction_scale] "
                          f"distribution = 'uniform', low = 0.9, high = 1.1); declared parameters: {list(brake.parameter_names)}")
    if not cfg["propensity"]["bands_hz"]:
        cfg["propensity"]["bands_hz"] = [list(cfg["analysis"]["band_hz"])]
    valid = ("mu", "omega") + tuple(n for n in brake.parameter_names if n not in ("mu", "Omega"))
    spec = spec_from_config(cfg, valid_names=valid)
    for d in spec.inputs:
        name = {"omega": "Omega"}.get(d.name, d.name)
        if name not in brake.parameter_names:
            raise ConfigError(f"{where}: [propensity.inputs.{d.name}] is not a declared parameter of the FE brake "
                              f"(declare [fe_brake.parameters.{name}] with its range)")
        q = brake.parameter(name)
        if not (q.lower <= d.low and d.high <= q.upper):
            raise ConfigError(f"{where}: [propensity.inputs.{d.name}] reaches [{d.low:g}, {d.high:g}], outside the declared "
                              f"range [{q.lower:g}, {q.upper:g}] of '{name}': give low and high within it")
    return spec


def _fe_evaluator(case, spec, say):
    """A SystemEvaluator of the FE brake's parametric reduction over the sampled inputs' supports; the exact
    region solve of every sample where the reduction does not reach its tolerances."""
    from ..model.build import RegionSolver, fe_reduction, fe_region
    from ..studies.propensity import SystemEvaluator

    ranges = {{"omega": "Omega"}.get(d.name, d.name): (d.low, d.high) for d in spec.inputs}
    say(f"parametric reduction over {', '.join(ranges)}")
    red = fe_reduction(case, ranges=ranges, progress=say)
    if red.converged:
        return SystemEvaluator(red, red.base.mu, red.base.omega)
    say(f"the reduction did not reach its tolerances in {len(red.snapshots)} snapshots (eigenvalue error estimate "
        f"{red.steps[-1].max_eigenvalue_error:.2e}, backward error {red.steps[-1].max_backward_error:.2e}): "
        "every sample is solved exactly (sparse region solve; seconds per sample)")
    return SystemEvaluator(RegionSolver(case.config["fe_brake"].system, fe_region(case)), red.base.mu, red.base.omega)

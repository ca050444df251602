"""Parametric reduction of a large quadratic eigenproblem over a box of parameters: one small basis per mode.

For a model ``P(lambda; p) = lambda^2 M(p) + lambda D(p) + K(p)`` with affine terms (e.g. an
imported FE brake, :mod:`squeal.model.fe_brake`) and the eigenvalues of interest in a region of
the complex plane (:class:`~squeal.core.region.Region`), the eigenvectors of each mode move
smoothly with the parameters p over their declared ranges. The paper's POD (Graebner et al. 2016)
projects the whole model onto one basis of eigenvector snapshots; its size is the number of modes
times the dimension of each mode's path, and the dense solve of the projected problem grows with
its cube (a global basis of the TU Berlin M0 that reaches 1e-8 in the eigenvalues has ~220
columns: about 0.5 s per evaluation on one core). Here each mode gets its own basis instead:

Snapshots
    At a snapshot point p_s the exact sparse solve (:func:`~squeal.core.region.solve_region`, or
    any ``snapshot(M, D, K, region) -> (eigenvalues, vectors)``) gives every eigenpair in the
    region widened by a margin (so that modes entering the region between snapshots are seen).
    Each eigenpair is assigned to a mode by its shape (one-to-one, the largest total modal
    assurance criterion with the modes' latest vectors, :func:`scipy.optimize.linear_sum_assignment`);
    one whose best MAC is below ``min_mac`` starts a new mode.
Blocks
    A mode's basis V_b (real, orthonormal) spans the real and imaginary parts of its snapshot
    eigenvectors; modes whose eigenvalues come closer than ``cluster_rtol`` share one block, and so
    do veering modes (below). Every
    term is projected once, ``V_b^T A_i V_b``, so an evaluation at a new p is, per block, a
    weighted sum of small matrices and one dense eigen solve of size 2 m_b (all blocks of one
    size in one batched :func:`numpy.linalg.eig`); of the block's Ritz values those nearest its
    modes' eigenvalues at the nearest snapshot are its modes' eigenvalues, and ``x = V_b y`` the
    lifted eigenvector.
Greedy choice of the snapshots by an error estimate
    Starting from the ends and the middle of the box (its centre and corners in several
    dimensions), the reduced model is evaluated at every training point, and each lifted pair
    gets its backward error ``eta = ||P(lambda) x||_inf / ||(|lambda|^2 |M| + |lambda| |D| + |K|) |x| ||_inf``
    (sparse products) and a first-order bound of its eigenvalue error
    ``|d lambda| <~ eta * |w|^T (|lambda|^2 |M| + |lambda| |D| + |K|) |x| / |w^T P'(lambda) x|``
    with ``w = V_b z`` the lifted left vector (``P_b(lambda)^T z = 0``). The next snapshot is the
    training point of the largest error relative to the tolerances, until every estimate is within
    them (``eigenvalue_rtol`` relative to the largest |lambda| in the region, ``backward_tol``) or
    ``max_snapshots`` is reached (:attr:`ParametricReduction.converged` False). Once only a few
    modes are above the tolerances (``refine_modes``, after ``min_full`` region solves), a step
    refines just those: each one's exact pair at its worst training point by inverse iteration
    with one sparse LU of P at the reduction's eigenvalue (:func:`refine`; the reduction's pair is
    already close, so three steps reach rounding), added to its basis as a partial snapshot; a
    refinement step that does not halve the worst estimate is followed by a region solve.

Modes that come and go
    A mode not found at the region-solve snapshot nearest a point (it lay outside the widened
    region there) is taken as outside the region at that point and not solved
    (:func:`squeal.mode_solve.present`); without this rule a mode that left the window keeps a
    poor basis there and its Ritz value can fall inside the region. In one parameter the
    midpoints between neighbouring snapshots are training points too (the grid's points get used
    up as snapshots). Two modes on one eigenvalue (to 1e-9) count as a failure of the estimate:
    one eigenvalue is then lost.

Veering modes
    Where two modes come close (a disc's doublet split by friction, a pair coupling into flutter),
    their shapes rotate into each other as the parameters move: each one's own basis keeps
    missing a part of the other, and its estimate stops converging while its shape assignment
    swaps between snapshots. A mode whose estimate has not halved over three region-solve steps
    joins, from then on, one block with the modes within ``veer_rtol`` of it at a common snapshot
    (where modes do not stall, as over M0's disc speed, the blocks stay as they were; the
    reduction over M0's friction factor, which needs the joins, is measured by
    ``squeal bench fe-brake``). In a block of several modes, where
    two of them end on one Ritz value the block's Ritz values are assigned one-to-one to its
    modes (:func:`squeal.mode_solve.ritz_pairs`).

What the estimate cannot see: a mode that is outside the widened region at every snapshot but
inside the region somewhere between them. The margin is checked against the largest motion of a
mode between neighbouring snapshots (:attr:`ParametricReduction.margin_ok`). The accuracy at points
that were not snapshots, against the exact solve, is measured by ``squeal bench fe-brake``.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Mapping

import numpy as np
import scipy.optimize
import scipy.sparse as sps

from ..errors import ParameterError, nearest
from .mode_basis import ModeBlock, PairErrors, ParametricReduction, ReductionStep, _abs_qep, _point, pair_errors
from .parametric import OperatingPoint, ParametricSystem, RESERVED
from .region import Region, solve_region

__all__ = ["ModeBlock", "ParametricReduction", "ReductionStep", "reduce_parametric", "region_snapshot",
           "PairErrors", "pair_errors", "refine"]


def region_snapshot(M, D, K, region: Region):
    """The default snapshot solver: :func:`solve_region` (one covering pass) -> (eigenvalues, vectors)."""
    r = solve_region(M, D, K, region, second_pass=False)
    if not r.covered:
        raise ParameterError(f"snapshot solve did not cover the region {region}")
    return r.eigenvalues, r.vectors

def _training(ranges, n_train: int) -> list[dict]:
    """Chebyshev-Lobatto points per parameter; their tensor grid (at most 2 parameters), else a Halton set."""
    d = len(ranges)
    if d <= 2:
        per = n_train if d == 1 else max(3, int(round(np.sqrt(n_train))))
        t = 0.5 - 0.5 * np.cos(np.pi * np.arange(per) / (per - 1))
        grid = itertools.product(*([t] * d))
    else:
        from scipy.stats import qmc

        grid = qmc.Halton(d, seed=0).random(n_train)
    return [{name: lo + (hi - lo) * float(u) for (name, lo, hi), u in zip(ranges, g)} for g in grid]


def _initial(ranges) -> list[dict]:
    d = len(ranges)
    mid = {name: 0.5 * (lo + hi) for name, lo, hi in ranges}
    if d == 1:
        (name, lo, hi), = ranges
        return [{name: lo}, mid, {name: hi}]
    corners = [{name: (lo, hi)[b] for (name, lo, hi), b in zip(ranges, bits)} for bits in itertools.product((0, 1), repeat=d)]
    return [mid] + corners


def _widen(region: Region, margin: float) -> Region:
    df = margin * (region.f_hi_hz - region.f_lo_hz)
    ds = margin * (region.sigma_hi - region.sigma_lo)
    return Region(max(0.0, region.f_lo_hz - df), region.f_hi_hz + df, region.sigma_lo - ds, region.sigma_hi + ds)


def _orth(cols: list[np.ndarray], rtol: float) -> np.ndarray:
    W = np.hstack([np.column_stack([c.real, c.imag]) for c in cols])
    W = W / np.linalg.norm(W, axis=0)
    U, s, _ = np.linalg.svd(W, full_matrices=False)
    return U[:, s > rtol * s[0]]


def reduce_parametric(system: ParametricSystem, region: Region, ranges: Mapping[str, tuple[float, float]], *,
                      base: OperatingPoint | None = None, snapshot: Callable = region_snapshot,
                      eigenvalue_rtol: float = 1e-9, backward_tol: float = 1e-10, margin: float = 0.05,
                      n_train: int = 33, max_snapshots: int = 16, min_mac: float = 0.5, cluster_rtol: float = 0.0,
                      veer_rtol: float = 0.01, basis_rtol: float = 1e-12, mapper=None, per_step: int = 1,
                      min_full: int = 5, refine_modes: int = 8, progress=None) -> ParametricReduction:
    """Build the mode-wise reduced model of *system* over *ranges* (module docstring).

    Parameters
    ----------
    system : ParametricSystem
        Real sparse (or dense) terms.
    region : Region
        Frequency band and growth-rate window of the eigenvalues kept.
    ranges : mapping name -> (lower, upper)
        The parameters varied (``"mu"``, ``"Omega"`` or named parameters of *system*), lower < upper.
    base : OperatingPoint, optional
        Values of the other parameters (default: mu = 0, Omega = 0 and the nominal values).
    snapshot : callable
        ``snapshot(M, D, K, region) -> (eigenvalues, vectors)``: every eigenpair in *region* (the
        widened one); default :func:`region_snapshot`.
    eigenvalue_rtol : float
        Tolerance of the estimated eigenvalue errors, relative to the largest |lambda| in the region.
    backward_tol : float
        Tolerance of the lifted pairs' backward errors.
    margin : float
        The region is widened by this fraction of its width and height for the snapshots.
    n_train : int
        Training points per parameter (one parameter), about their total otherwise.
    max_snapshots : int
        Region solves at most (and at most 4 x as many partial snapshots of refined modes).
    min_mac : float
        Smallest modal assurance criterion |x_a^H x_b|^2 / (|x_a|^2 |x_b|^2) between a snapshot
        eigenvector and the latest one of the mode it is assigned to.
    cluster_rtol : float
        Modes closer than this relative distance at some snapshot share a block (0: never).
    veer_rtol : float
        A mode whose estimate does not halve over three region-solve steps (after *min_full*
        of them) shares a block from then on with the modes within this relative
        distance of it at a common snapshot (0: never): veering modes, whose shapes rotate into
        each other as the parameters move, converge in one basis and not in two.
    basis_rtol : float
        Singular values of a block's snapshot matrix below this fraction of the largest are dropped.
    mapper : callable, optional
        ``mapper(fn, argument_tuples) -> list`` runs the snapshot solves of one step (default: one
        after the other); e.g. a process pool, with *per_step* > 1.
    per_step : int
        Snapshots added per greedy step: the worst training points, no two neighbours.
    min_full, refine_modes : int
        After *min_full* region solves, a step where at most *refine_modes* modes are above the
        tolerances refines just those: each mode's exact pair at its worst training point by
        inverse iteration from the reduction's pair (:func:`refine`; one sparse LU), instead of a
        region solve of every mode.
    progress : callable, optional
        ``progress(message)`` per step.

    Returns
    -------
    ParametricReduction
    """
    t0 = time.perf_counter()
    say = progress or (lambda text: None)
    valid = set(RESERVED) | set(system.parameter_names)
    rng = []
    for name, (lo, hi) in ranges.items():
        if name not in valid:
            raise ParameterError(f"reduction range: unknown parameter '{name}'{nearest(name, valid)}; valid: {sorted(valid)}")
        lo, hi = float(lo), float(hi)
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ParameterError(f"reduction range of '{name}' must be finite with lower < upper but found [{lo}, {hi}]")
        rng.append((name, lo, hi))
    if not rng:
        raise ParameterError("reduction: give at least one parameter range")
    if per_step < 1:
        raise ParameterError(f"reduction: per_step must be >= 1 but found {per_step}")
    rng = tuple(rng)
    base = base or system.point(0.0, 0.0)
    b = base.parameter_values()
    for name, lo, hi in rng:  # the base holds every parameter; a varied one is put in its range
        b[name] = min(max(b[name], lo), hi)
    base = system.point(b.pop("mu"), b.pop("Omega"), b)
    wide = _widen(region, margin)
    training = _training(rng, n_train)
    run = mapper or (lambda fn, args: [fn(*a) for a in args])
    modes: list[dict] = []  # each: {"vectors": [x per snapshot], "eigs": {snapshot index: lam}}
    snapshots: list[dict] = []
    steps = []
    red = None
    joins: list[tuple[int, int]] = []  # modes that rotate into each other share a block
    batch = _initial(rng)
    lam_max = 0.0
    full: list[dict] = []  # the snapshots with a region solve (the others refine some modes only)
    is_full: list[bool] = []  # per snapshot
    refined_from = None  # the worst score before the latest refinement step (None: the latest step was a region solve)
    history: list[dict] = []  # per region-solve step: {mode: its worst score} of the modes above the tolerances
    while True:
        t = time.perf_counter()
        points = [_point(system, base, rng, v) for v in batch]
        solved = run(snapshot, [(*system.matrices(p), wide) for p in points]) if batch else []
        for values, p, (lam, X) in zip(batch, points, solved):
            full.append(dict(values))
            is_full.append(True)
            say(f"snapshot {len(snapshots) + 1} at " + ", ".join(f"{k} = {v:.6g}" for k, v in values.items())
                + f": {lam.size} eigenvalues")
            _assign(modes, lam, X, len(snapshots), min_mac, _predicted(red, p) if red is not None else {}, red, joins)
            snapshots.append(dict(values))
            inside = lam[region.contains(lam)]
            lam_max = max(lam_max, float(np.abs(inside).max(initial=0.0)))
            red = _assemble(system, region, rng, base, modes, snapshots, cluster_rtol, basis_rtol, joins, is_full)
        t_snap = time.perf_counter() - t
        t = time.perf_counter()
        scores, failing, e_max, b_max = [], {}, 0.0, 0.0
        for tv in training + _midpoints(full, rng):
            if any(all(abs(tv[k] - s[k]) <= 1e-12 * (hi - lo) for k, lo, hi in rng) for s in full):
                continue
            ks, err = _mode_errors(red, _point(system, base, rng, tv))
            e = err.eigenvalue_errors / (lam_max or 1.0)
            b = err.backward_errors
            e = np.where(_duplicates(err.eigenvalues), np.inf, e)  # two modes on one eigenvalue: one of them is lost
            e_max, b_max = max(e_max, float(np.max(e, initial=0.0))), max(b_max, float(np.max(b, initial=0.0)))
            score = np.maximum(e / eigenvalue_rtol, b / backward_tol)
            scores.append((float(np.max(score, initial=0.0)), tv))
            for k, sc in zip(ks, score):
                if sc > 1.0 and sc > failing.get(k, (0.0, None))[0]:
                    failing[k] = (float(sc), tv)
        t_est = time.perf_counter() - t
        steps.append(ReductionStep(tuple(dict(v) for v in batch), len(modes), e_max, b_max, t_snap, t_est))
        say(f"estimate over {len(scores)} training points: eigenvalue error {e_max:.2e} (relative), "
            f"backward error {b_max:.2e}; {len(modes)} modes, {red.size} basis columns"
            + (f"; {len(failing)} modes above the tolerances" if failing else ""))
        worst = [sv for sv in sorted(scores, key=lambda x: -x[0]) if sv[0] > 1.0]
        converged = not worst
        if batch and veer_rtol > 0 and len(full) >= min_full:  # stagnating modes join their close neighbours
            stuck = [k for k, (sc, _) in failing.items() if all(k in h for h in history[-2:]) and len(history) >= 2
                     and sc > 0.5 * history[-2][k]]
            new = _veering(modes, stuck, veer_rtol, joins)
            if new:
                joins.extend(new)
                red = _assemble(system, region, rng, base, modes, snapshots, cluster_rtol, basis_rtol, joins, is_full)
                say(f"{len(new)} veering pair(s) of modes joined into one basis")
        if batch:
            history.append({k: sc for k, (sc, _) in failing.items()})
        if converged or len(full) >= max_snapshots or len(snapshots) - len(full) >= 4 * max_snapshots:
            break
        # refinement stalls (e.g. two modes on one eigenvalue, which a refined pair does not separate): a region solve
        stalled = refined_from is not None and worst[0][0] > 0.5 * refined_from
        if len(full) >= min_full and len(failing) <= refine_modes and not stalled:
            refined_from = worst[0][0]
            # few modes left: their exact pairs at their worst points by inverse iteration (one sparse LU each)
            t = time.perf_counter()
            by_point = {}
            for k, (_, tv) in failing.items():
                by_point.setdefault(tuple(sorted(tv.items())), []).append(k)
            for key, ks in by_point.items():
                tv = dict(key)
                p = _point(system, base, rng, tv)
                pred = _predicted(red, p, eigenvalues=True)
                s_index = len(snapshots)
                snapshots.append(tv)
                is_full.append(False)
                for k in ks:
                    lam_k, x_k = refine(system, p, *pred[k])
                    modes[k]["vectors"].append(x_k)
                    modes[k]["eigs"][s_index] = lam_k
                say(f"refined {len(ks)} mode(s) at " + ", ".join(f"{n} = {v:.6g}" for n, v in tv.items()))
            red = _assemble(system, region, rng, base, modes, snapshots, cluster_rtol, basis_rtol, joins, is_full)
            batch = []
            continue
        refined_from = None
        batch = _spread([tv for _, tv in worst], rng, min(per_step, max_snapshots - len(full)), n_train)
    margin_ok = _margin_ok(modes, snapshots, rng, region, wide)
    return ParametricReduction(system, region, rng, base, red.blocks, tuple(snapshots), tuple(steps), converged,
                               margin_ok, time.perf_counter() - t0, tuple(is_full))


def _veering(modes, stuck, rtol: float, joins) -> list[tuple[int, int]]:
    """Pairs (k, j) of a mode k in *stuck* and a mode j within *rtol* (relative) of it at a common snapshot, not yet joined."""
    groups = {k: g for g in _clusters(modes, 0, 0.0, joins) for k in g}
    out = []
    for k in stuck:
        for j, m in enumerate(modes):
            if j == k or j in groups[k] or any(j in (a, b) and k in (a, b) for a, b in out):
                continue
            common = set(m["eigs"]) & set(modes[k]["eigs"])
            if any(abs(m["eigs"][s] - modes[k]["eigs"][s]) <= rtol * abs(modes[k]["eigs"][s]) for s in common):
                out.append((k, j))
    return out


def _duplicates(lam: np.ndarray, rtol: float = 1e-9) -> np.ndarray:
    """Mask of the eigenvalues that another one of *lam* equals to *rtol* (two modes converged to one eigenvalue)."""
    out = np.zeros(lam.size, bool)
    for i in range(lam.size):
        d = np.abs(lam - lam[i]) <= rtol * np.abs(lam[i])
        d[i] = False
        out[i] = d.any()
    return out


def _midpoints(full: list[dict], rng) -> list[dict]:
    """One varied parameter: the midpoints between neighbouring snapshots with a region solve (the training
    grid's points are used up as snapshots; these keep every interval checked). Several: none."""
    if len(rng) != 1:
        return []
    name = rng[0][0]
    v = sorted({s[name] for s in full})
    return [{name: 0.5 * (a + b)} for a, b in zip(v, v[1:])]


def _spread(candidates: list[dict], rng, count: int, n_train: int) -> list[dict]:
    """The first *count* of *candidates* (worst first) that are not neighbours of one taken already."""
    out = []
    for c in candidates:
        u = np.array([(c[k] - lo) / (hi - lo) for k, lo, hi in rng])
        if all(np.linalg.norm(u - np.array([(o[k] - lo) / (hi - lo) for k, lo, hi in rng])) > 2.0 / n_train for o in out):
            out.append(c)
        if len(out) == count:
            break
    return out


def _predicted(red: ParametricReduction, point: OperatingPoint, eigenvalues: bool = False) -> dict:
    """{mode number: lifted eigenvector} of the current reduction at *point* (the shapes new snapshots are
    matched to); with *eigenvalues*, {mode number: (eigenvalue, lifted eigenvector)}."""
    lam, Xr, _ = red.solve_modes(point)
    out = {}
    for i, (b, c) in enumerate(red._pack["owner"]):
        if not np.isfinite(lam[i]):  # absent at this point
            continue
        blk = red.blocks[b]
        x = blk.basis @ Xr[i, : blk.size]
        out[blk.modes[c]] = (lam[i], x) if eigenvalues else x
    return out


def _mode_errors(red: ParametricReduction, point: OperatingPoint):
    """(mode numbers, PairErrors) of the modes in the region at *point*: lifted pairs against the full model."""
    lam, Xr, Yr = red.solve_modes(point)
    keep = np.flatnonzero(red.region.contains(lam))
    owner = red._pack["owner"]
    X = np.column_stack([red.blocks[owner[i][0]].basis @ Xr[i, : red.blocks[owner[i][0]].size] for i in keep]) \
        if keep.size else np.zeros((red.n, 0), complex)
    Y = np.column_stack([red.blocks[owner[i][0]].basis @ Yr[i, : red.blocks[owner[i][0]].size] for i in keep]) \
        if keep.size else np.zeros((red.n, 0), complex)
    modes = [red.blocks[owner[i][0]].modes[owner[i][1]] for i in keep]
    return modes, pair_errors(red.system, point, lam[keep], X, Y)


def refine(system: ParametricSystem, point: OperatingPoint, lam: complex, x: np.ndarray, *, steps: int = 3):
    """An eigenpair of the full *system* at *point* near (lam, x): inverse iteration with one sparse LU of
    P(lam) (``x <- P(lam)^-1 P'(lam) x``), the eigenvalue the root of ``x^H P(mu) x = 0`` nearest lam.

    From a pair of the reduction (backward error eta) one step gains the factor |lam - lambda| /
    |lambda' - lambda| of the nearest other eigenvalue lambda'; *steps* = 3 reaches rounding."""
    from .region import splu_factor

    M, D, K = _abs_qep(system, point)
    solve = splu_factor(sps.csc_matrix(lam * lam * M + lam * D + K, dtype=complex))
    x = x / np.linalg.norm(x)
    mu = lam
    for _ in range(steps):
        x = solve((2 * mu * M + D) @ x)
        x = x / np.linalg.norm(x)
        a, b, c = np.vdot(x, M @ x), np.vdot(x, D @ x), np.vdot(x, K @ x)
        r = np.roots([a, b, c])
        mu = r[np.argmin(np.abs(r - lam))]
    return complex(mu), x


def _assign(modes, lam, X, s_index, min_mac, predicted, red, joins):
    """Append each snapshot pair to its mode.

    First by shape: one-to-one, the largest total MAC with the mode's eigenvector predicted by the
    current reduction at this point (else its latest snapshot vector), at least *min_mac*. A pair
    left over that lies in the span of a block (captured fraction ``|V_b^T x|^2 / |x|^2`` at least
    *min_mac*) goes to a mode of that block without a pair at this snapshot; one that lies in the
    span of two blocks together (a pair of modes rotating into each other) joins them (*joins*,
    one block from then on) and goes to a free mode of either. The rest start new modes.
    """
    rows = cols = ()
    G = None
    if modes:
        last = np.column_stack([predicted.get(k, m["vectors"][-1]) for k, m in enumerate(modes)])
        G = np.abs(X.conj().T @ last) ** 2 / np.outer(np.sum(np.abs(X) ** 2, axis=0), np.sum(np.abs(last) ** 2, axis=0))
        rows, cols = scipy.optimize.linear_sum_assignment(-G)
    taken, used = set(), set()
    for r, c in zip(rows, cols):
        if G[r, c] >= min_mac:
            modes[c]["vectors"].append(X[:, r])
            modes[c]["eigs"][s_index] = lam[r]
            taken.add(r)
            used.add(c)
    left = [r for r in range(lam.size) if r not in taken]
    if red is not None and left:
        blocks = red.blocks
        for r in left:
            x = X[:, r]
            cap = np.array([(np.linalg.norm(b.basis.T @ x.real) ** 2 + np.linalg.norm(b.basis.T @ x.imag) ** 2)
                            / np.linalg.norm(x) ** 2 for b in blocks])
            order = np.argsort(-cap)
            first = order[0]
            group = None
            if cap[first] >= min_mac:
                group = list(blocks[first].modes)
            elif len(order) > 1 and cap[first] + cap[order[1]] >= min_mac:
                group = list(blocks[first].modes) + list(blocks[order[1]].modes)
                joins.append((blocks[first].modes[0], blocks[order[1]].modes[0]))
            free = [k for k in (group or []) if k not in used]
            if free:
                k = min(free, key=lambda k: abs(lam[r] - _latest_eigenvalue(modes[k])))
                modes[k]["vectors"].append(x)
                modes[k]["eigs"][s_index] = lam[r]
                used.add(k)
                taken.add(r)
            elif group:
                modes.append({"vectors": [x], "eigs": {s_index: lam[r]}})
                joins.append((group[0], len(modes) - 1))
                taken.add(r)
    for r in range(lam.size):
        if r not in taken:
            modes.append({"vectors": [X[:, r]], "eigs": {s_index: lam[r]}})


def _latest_eigenvalue(mode: dict) -> complex:
    """The mode's eigenvalue at its latest snapshot (a guess of where it is now)."""
    return list(mode["eigs"].values())[-1]


def _assemble(system, region, rng, base, modes, snapshots, cluster_rtol, basis_rtol, joins=(), full=()) -> ParametricReduction:
    groups = _clusters(modes, len(snapshots), cluster_rtol, joins)
    blocks = []
    for members in groups:
        V = _orth([v for k in members for v in modes[k]["vectors"]], basis_rtol)
        anchors = np.full((len(snapshots), len(members)), np.nan, complex)
        starts = np.zeros((len(snapshots), len(members), V.shape[1]), complex)
        for c, k in enumerate(members):
            for (s, value), x in zip(modes[k]["eigs"].items(), modes[k]["vectors"]):
                anchors[s, c] = value
                starts[s, c] = V.T @ x
        blocks.append(ModeBlock(V, system.project(V, labels=tuple(f"basis {i}" for i in range(V.shape[1]))), anchors,
                                starts, tuple(members)))
    return ParametricReduction(system, region, rng, base, tuple(blocks), tuple(snapshots), full=tuple(full))


def _clusters(modes, n_snap, rtol, joins=()) -> list[list[int]]:
    """Modes whose eigenvalues come within *rtol* (relative) at a common snapshot, and the pairs *joins*, joined (union-find)."""
    parent = list(range(len(modes)))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    if rtol > 0:
        for s in range(n_snap):
            present = [(k, m["eigs"][s]) for k, m in enumerate(modes) if s in m["eigs"]]
            for (i, a), (j, b) in itertools.combinations(present, 2):
                if abs(a - b) <= rtol * max(abs(a), abs(b)):
                    parent[find(i)] = find(j)
    for i, j in joins:
        parent[find(i)] = find(j)
    groups = {}
    for k in range(len(modes)):
        groups.setdefault(find(k), []).append(k)
    return list(groups.values())


def _margin_ok(modes, snapshots, rng, region: Region, wide: Region) -> bool:
    """The largest motion of a mode between snapshots neighbouring in the first varied parameter is within the margin."""
    df = wide.omega_hi - region.omega_hi
    ds = region.sigma_lo - wide.sigma_lo
    name = rng[0][0]
    for m in modes:
        eigs = [m["eigs"][i] for i in sorted(m["eigs"], key=lambda i: snapshots[i][name])]
        for a, b in zip(eigs, eigs[1:]):
            if abs((a - b).imag) > df or abs((a - b).real) > ds:
                return False
    return True

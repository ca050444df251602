"""Pairing observations with predictions by an assignment, and the gap measure of issue 8.

For each kind of test and each test condition (the same disc speed and friction coefficient)
the observations i and predictions j are paired by one optimal assignment
(:func:`scipy.optimize.linear_sum_assignment`) on the cost::

    cost_ij = |f_j - f_i| / f_i / max(u_i / f_i, 1e-3)

(the relative frequency difference in units of the observation's relative uncertainty u_i/f_i),
plus, for an assembly or squeal row with a measured growth/decay rate, the rate difference in
its standard deviations ``|sigma_j - sigma_i| / (0.1 |sigma_i| + 0.5 1/s)``, capped at 3 (two
close modes are told apart by their damping, but a rate alone never forbids a pairing),
forbidden where both sides carry a mode label (k or |l|) and the labels disagree, or where
|e_ij| = |f_j - f_i| / f_i exceeds the pairing cap c (default 0.15). Every observation may
instead stay unpaired at the cost of an error of c, ``c / max(u_i/f_i, 1e-3)``, and every
prediction at no cost: the assignment is made square with those "unpaired" slots, so an
observation is left unpaired exactly when every pairing would cost it more than the cap, and
one observation never takes the only good partner of another by nearest-neighbour greed.
A kind and condition with many rows is solved by an exact reduction instead of the dense square
problem (:func:`_assign_sparse`: same optimum, memory of one block of rows, not (n + m)^2).

The gap of a set of observations: ``e_i = (f_pred - f_obs) / f_obs`` for a paired observation,
``e_i = c`` for an unpaired one, and ``gap = sqrt(mean e_i^2)``.

Doublets: a predicted mode with |l| > 0 is two predictions (+l and -l, equal frequencies unless
an asymmetry effect splits them). An observed doublet (two rows with the same label) pairs with
both; a single observed row takes one of them and the partner is not reported as unmatched.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import min_weight_full_bipartite_matching

__all__ = ["DEFAULT_CAP", "UNCERTAINTY_FLOOR", "Pairing", "pair", "gap"]

#: Pairing cap c: larger relative errors are no pairing, and an unpaired observation counts as c.
DEFAULT_CAP = 0.15
#: Floor of the relative uncertainty u_i/f_i in the cost and the weighted residuals.
UNCERTAINTY_FLOOR = 1e-3
_FORBIDDEN = 1e9
#: A kind and condition with at most this many observations + predictions is solved as one dense
#: square assignment; a larger one by the exact reduction of :func:`_assign_sparse` (same optimum,
#: memory of one block of rows, time about linear in the rows).
_DENSE_LIMIT = 400
_BLOCK_ENTRIES = 1 << 20
#: Growth/decay-rate uncertainty (10 % plus 0.5 1/s) and the cap of its share of the cost (standard deviations).
SIGMA_REL, SIGMA_ABS, SIGMA_COST_CAP = 0.1, 0.5, 3.0


@dataclass(frozen=True)
class Pairing:
    """Result of :func:`pair`.

    Attributes
    ----------
    partner : ndarray of int, shape (n_obs,)
        Index of the paired prediction, -1 for an unpaired observation.
    error : ndarray, shape (n_obs,)
        e_i = (f_pred - f_obs)/f_obs where paired, ``cap`` where unpaired.
    unpaired_predictions : ndarray of int
        Predictions paired with nothing (doublet partners of paired predictions excluded).
    cap : float
    """

    partner: np.ndarray
    error: np.ndarray
    unpaired_predictions: np.ndarray
    cap: float

    def __post_init__(self):
        if np.shape(self.partner) != np.shape(self.error):
            raise ValueError(f"error: expected {np.shape(self.partner)} but found {np.shape(self.error)}")

    @property
    def paired(self) -> np.ndarray:
        return self.partner >= 0


def _labels_disagree(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n_a, n_b) True where both labels are known and differ."""
    A, B = a[:, None], b[None, :]
    return np.isfinite(A) & np.isfinite(B) & (A != B)


def _cost(obs, pred, rows, cols, kind, cap, w) -> np.ndarray:
    """(rows.size, cols.size) pairing costs of one kind and condition (module docstring); forbidden: _FORBIDDEN."""
    e = pred.frequency_hz[cols][None, :] / obs.frequency_hz[rows][:, None] - 1.0
    cost = np.abs(e) * w[rows][:, None]
    so = getattr(obs, "sigma_per_s", None)
    if so is not None and kind != "disc_mode":
        s_o, s_p = so[rows][:, None], pred.sigma[cols][None, :]
        ds = np.abs(s_p - s_o) / (SIGMA_REL * np.abs(s_o) + SIGMA_ABS)
        cost = cost + np.where(np.isfinite(ds), np.minimum(ds, SIGMA_COST_CAP), 0.0)
    bad = (np.abs(e) > cap) | _labels_disagree(obs.k[rows], pred.k[cols]) | _labels_disagree(obs.l[rows], pred.l[cols])
    if kind == "squeal":  # without a measured rate only an unstable mode explains a squeal
        measured = np.isfinite(so[rows]) if so is not None else np.zeros(rows.size, bool)
        bad |= ~measured[:, None] & ~(np.nan_to_num(pred.sigma[cols], nan=-1.0) > 0)[None, :]
    cost[bad] = _FORBIDDEN
    return cost


def _assign_dense(cost: np.ndarray, unpaired: np.ndarray) -> list:
    """Optimal pairs (i, j) of the square problem [pairs | observation unpaired], [prediction unpaired | 0]."""
    nr, nc = cost.shape
    big = np.full((nr + nc, nc + nr), _FORBIDDEN)
    big[:nr, :nc] = cost
    big[np.arange(nr), nc + np.arange(nr)] = unpaired
    big[nr:, :nc][np.arange(nc), np.arange(nc)] = 0.0
    big[nr:, nc:] = 0.0
    ri, ci = scipy.optimize.linear_sum_assignment(big)
    return [(a, b) for a, b in zip(ri, ci) if a < nr and b < nc and big[a, b] < _FORBIDDEN]


def _assign_sparse(cost_of, fo: np.ndarray, fp: np.ndarray, unpaired: np.ndarray, cap: float) -> list:
    """The optimum of :func:`_assign_dense` in memory and time independent of the number of observations.

    In savings form the problem is a maximum-weight matching: pairing observation i with
    prediction j saves ``s_ij = unpaired_i - cost_ij`` (only ``s_ij > 0`` can be in an optimum;
    forbidden pairs save nothing). Reduction (exact): a prediction j can lose a candidate row only
    to a prediction whose frequency lies within ``[f_j (1-c)/(1+c), f_j (1+c)/(1-c)]`` (both must
    be within the cap of that row); with T_j such predictions (j included), some optimum pairs j,
    if at all, with one of its T_j best-saving rows: were it paired with a worse row, one of
    those T_j rows would be unpaired (only T_j - 1 other predictions can hold them) and taking
    it instead saves at least as much. So each prediction keeps its T_j best rows, found in
    blocks of rows sorted by frequency (memory of one block), and the matching on those edges is
    solved by :func:`scipy.sparse.csgraph.min_weight_full_bipartite_matching` (every prediction
    also has a private "unpaired" node; weights shifted by a constant, which a full matching of
    the predictions does not feel).
    """
    nr, nc = fo.size, fp.size
    slack = 1e-9  # widens every window a little: a larger T_j or window only costs time
    co = np.argsort(fp, kind="stable")
    fps = fp[co]
    T = np.full(nc, nc)
    if cap < 1.0:
        lo = np.searchsorted(fps, fps * (1 - cap) / (1 + cap) * (1 - slack), "left")
        hi = np.searchsorted(fps, fps * (1 + cap) / (1 - cap) * (1 + slack), "right")
        T[co] = hi - lo
    ro = np.argsort(fo, kind="stable")
    block = max(1, min(4096, _BLOCK_ENTRIES // nc))
    kr, kc, ks = [], [], []
    for start in range(0, nr, block):
        r = ro[start:start + block]
        a = int(np.searchsorted(fps, fo[r[0]] * (1 - cap) * (1 - slack), "left"))
        b = int(np.searchsorted(fps, fo[r[-1]] * (1 + cap) * (1 + slack), "right"))
        if b <= a:
            continue
        c = co[a:b]
        s = unpaired[r][:, None] - cost_of(r, c)
        k = int(T[c].max())
        if r.size > k:  # the k best rows of each column in this block
            top = np.argpartition(-s, k - 1, axis=0)[:k]
            st = np.take_along_axis(s, top, axis=0)
            ii, jj = np.nonzero(st > 0)
            kr.append(r[top[ii, jj]]), kc.append(c[jj]), ks.append(st[ii, jj])
        else:
            ii, jj = np.nonzero(s > 0)
            kr.append(r[ii]), kc.append(c[jj]), ks.append(s[ii, jj])
    if not kr:
        return []
    kr, kc, ks = np.concatenate(kr), np.concatenate(kc), np.concatenate(ks)
    if not ks.size:
        return []
    order = np.lexsort((-ks, kc))  # by column, best saving first
    kr, kc, ks = kr[order], kc[order], ks[order]
    first = np.searchsorted(kc, kc, "left")
    keep = np.arange(kc.size) - first < T[kc]
    kr, kc, ks = kr[keep], kc[keep], ks[keep]
    rows_used, r_inv = np.unique(kr, return_inverse=True)
    nu = rows_used.size
    shift = 1.0 + float(ks.max())  # all weights >= 1: none is mistaken for a missing edge
    G = csr_matrix((np.concatenate([shift - ks, np.full(nc, shift)]),
                    (np.concatenate([kc, np.arange(nc)]), np.concatenate([r_inv, nu + np.arange(nc)]))),
                   shape=(nc, nu + nc))
    pi, ci = min_weight_full_bipartite_matching(G)
    return [(int(rows_used[q]), int(j)) for j, q in zip(pi, ci) if q < nu]


def pair(obs, pred, *, cap: float = DEFAULT_CAP, eligible=None) -> Pairing:
    """Pair observations with predictions per kind and condition (see the module docstring).

    Parameters
    ----------
    obs : Observations
        Needs ``frequency_hz``, ``rel_sigma``, ``k``, ``l``, ``kind``, ``condition``.
    pred : Predictions
        Needs ``frequency_hz``, ``k``, ``l``, ``kind``, ``condition``, ``partner``.
    cap : float
        The pairing cap c (relative).
    eligible : ndarray of bool, optional
        Predictions that may pair (default all). A squeal row without a measured growth rate
        pairs only with unstable modes (sigma > 0); one with a measured rate with any mode of its
        condition, the rate difference entering the cost and the residual (a growth rate
        measured on a barely stable mode is a disagreement in the rate, not a missing mode).
    """
    n, m = len(obs.frequency_hz), len(pred.frequency_hz)
    partner = np.full(n, -1, dtype=int)
    ok = np.ones(m, dtype=bool) if eligible is None else np.asarray(eligible, dtype=bool)
    fo, fp = obs.frequency_hz, pred.frequency_hz
    w = 1.0 / np.maximum(obs.rel_sigma, UNCERTAINTY_FLOOR)
    kinds, kind_id = np.unique(np.asarray(obs.kind), return_inverse=True)
    cond = np.asarray(obs.condition, dtype=int)
    key = kind_id.ravel() * (int(cond.max(initial=0)) + 1) + cond
    order = np.argsort(key, kind="stable")  # rows of a group in file order
    starts = np.flatnonzero(np.r_[True, key[order][1:] != key[order][:-1]]) if n else np.array([], int)
    for rows in np.split(order, starts[1:]) if n else []:
        kind = kinds[kind_id.ravel()[rows[0]]]
        cond_ = int(cond[rows[0]])
        cols = np.flatnonzero(ok & (pred.kind == kind) & (pred.condition == cond_))
        if cols.size == 0:
            continue
        unpaired = cap * w[rows]

        def cost_of(r, c, rows=rows, cols=cols, kind=kind):
            return _cost(obs, pred, rows[r], cols[c], kind, cap, w)

        if rows.size + cols.size <= _DENSE_LIMIT:
            pairs = _assign_dense(cost_of(np.arange(rows.size), np.arange(cols.size)), unpaired)
        else:
            pairs = _assign_sparse(cost_of, fo[rows], fp[cols], unpaired, cap)
        for i, j in pairs:
            partner[rows[i]] = cols[j]
    err = np.full(n, float(cap))
    p = partner >= 0
    err[p] = fp[partner[p]] / fo[p] - 1.0
    used = np.zeros(m, dtype=bool)
    used[partner[p]] = True
    free = ~used
    sib = np.asarray(pred.partner)
    has_sib = sib >= 0
    free[has_sib] &= ~used[sib[has_sib]]
    return Pairing(partner, err, np.flatnonzero(free & ok), float(cap))


def gap(errors) -> float:
    """RMS of the relative errors (unpaired observations enter as the cap)."""
    e = np.asarray(errors, dtype=float)
    return float(np.sqrt(np.mean(e**2))) if e.size else float("nan")

"""Where the gap lies: residuals grouped by kind, nodal-diameter family, frequency band and component.

Each group g of rows gets its RMS and mean relative error and a **localisation score**::

    score_g = (sum_{i in g} e_i^2 / sum_i e_i^2) / (n_g / n)

the group's share of the total squared residual divided by its share of the rows. A score of 1
is a residual spread evenly; a score well above 1 localises the gap in that group (the
residual-energy form of error localisation in model updating: the rows where the model is
wrong carry more than their share). Sensitivity-based localisation - which effect's
signature the residual of a group follows - is each group's ``sensitivity`` (see
:func:`where_groups`) and, over all rows, the ``sensitivity_share`` of each
:class:`~squeal.studies.gap.diagnose.EffectResult`.

Groups: ``kind`` (disc_mode, assembly_mode, squeal, and ``growth_rate`` for the growth-rate
residuals of squeal rows), ``nodal_diameters`` (the observed |l| where identified, else that of
the paired prediction: the disc mode's |l| or the brake mode's dominant disc nodal diameter;
``unknown`` where neither), ``frequency_band`` (octaves 250 x 2^j Hz) and ``component`` (``disc``
for disc modal tests, the dominant component of the paired brake mode otherwise, ``unpaired``
when the row found no partner).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["where_groups", "unmatched", "squeal_scores"]


def _band(f: float) -> str:
    j = int(math.floor(math.log2(max(f, 1.0) / 250.0)))
    lo = 250.0 * 2.0**j
    return f"{lo:g}-{2 * lo:g} Hz"


def where_groups(obs, ev, signatures: dict | None = None) -> list[dict]:
    """The groups with their residuals and localisation scores (list of dicts, sorted by score within each grouping).

    *signatures*: effect name -> (d, valid), the change of every row's relative error that the
    effect makes from absent to its full-data fit (``valid``: rows paired both times). With it,
    each group also gets ``sensitivity``: the effects whose signature the group's residual
    follows, by the share ``(e.d)^2 / (e.e d.d)`` of the group's squared residual along d, with
    ``step = -(e.d)/(d.d)``: the fraction of the fitted change that would cancel the group's
    residual (1: the fitted effect removes it exactly; the sensitivity-based localisation of model
    updating, with the effect's secant as its sensitivity vector).
    """
    e = ev.e
    p = ev.pairing
    pred = ev.predictions
    n = len(obs)
    total = float(np.sum(e**2))
    fam = np.array([obs.l[i] if np.isfinite(obs.l[i]) else (pred.family[p.partner[i]] if p.partner[i] >= 0 else np.nan)
                    for i in range(n)])
    comp = np.array([("disc" if obs.kind[i] == "disc_mode" else
                      (str(pred.component[p.partner[i]]) or "unknown")) if p.partner[i] >= 0 else "unpaired"
                     for i in range(n)], dtype=object)
    keys = {
        "kind": obs.kind.astype(object),
        "nodal_diameters": np.array([str(int(v)) if np.isfinite(v) else "unknown" for v in fam], dtype=object),
        "frequency_band": np.array([_band(f) for f in obs.frequency_hz], dtype=object),
        "component": comp,
    }
    out = []
    for grouping, labels in keys.items():
        rows = []
        for g in dict.fromkeys(labels.tolist()):
            sel = labels == g
            ng = int(sel.sum())
            sq = float(np.sum(e[sel] ** 2))
            score = (sq / total) / (ng / n) if total > 0 else 0.0
            row = {"grouping": grouping, "group": g, "rows": ng, "rms_relative_error": math.sqrt(sq / ng),
                   "mean_relative_error": float(np.mean(e[sel])), "unpaired": int(np.sum(~p.paired[sel])),
                   "share_of_squared_residual": sq / total if total > 0 else 0.0, "score": score,
                   "lines": [int(x) for x in obs.line[sel]]}
            if signatures:
                sens = []
                for name, (d, valid) in signatures.items():
                    m = sel & valid
                    ee, dd, ed = float(e[m] @ e[m]), float(d[m] @ d[m]), float(e[m] @ d[m])
                    if ee > 0 and dd > 0:
                        sens.append({"effect": name, "share": ed**2 / (ee * dd), "step": -ed / dd, "rows": int(m.sum())})
                row["sensitivity"] = sorted(sens, key=lambda t: -t["share"])[:3]
            rows.append(row)
        rows.sort(key=lambda r: -r["score"])
        out += rows
    es = ev.e_sigma
    s = np.isfinite(es)
    if s.any():
        out.append({"grouping": "kind", "group": "growth_rate", "rows": int(s.sum()),
                    "rms_relative_error": float(np.sqrt(np.mean(es[s] ** 2))), "mean_relative_error": float(np.mean(es[s])),
                    "unpaired": 0, "share_of_squared_residual": None, "score": None,
                    "lines": [int(x) for x in obs.line[s]]})
    return out


def unmatched(obs, ev) -> dict:
    """Observations left unpaired, and predictions unpaired within the observed range +-10 % of their kind and condition.

    For squeal conditions only unstable predicted modes count (the false alarms of :func:`squeal_scores`).
    """
    p = ev.pairing
    pred = ev.predictions
    o = [{"line": int(obs.line[i]), "label": str(obs.label[i]), "kind": str(obs.kind[i]),
          "frequency_hz": float(obs.frequency_hz[i]), "condition": obs.conditions[obs.condition[i]].describe()}
         for i in np.flatnonzero(~p.paired)]
    out_p = []
    for j in p.unpaired_predictions:
        if pred.kind[j] == "squeal" and not pred.sigma[j] > 0:
            continue  # a stable mode that did not squeal is no disagreement
        sel = (obs.kind == pred.kind[j]) & (obs.condition == pred.condition[j])
        if not sel.any():
            continue
        lo, hi = 0.9 * obs.frequency_hz[sel].min(), 1.1 * obs.frequency_hz[sel].max()
        if lo <= pred.frequency_hz[j] <= hi:
            out_p.append({"kind": str(pred.kind[j]), "frequency_hz": float(pred.frequency_hz[j]),
                          "k": None if not np.isfinite(pred.k[j]) else int(pred.k[j]),
                          "nodal_diameters": None if not np.isfinite(pred.family[j]) else int(pred.family[j]),
                          "source": str(pred.source[j]), "component": str(pred.component[j]),
                          "sigma_per_s": None if not np.isfinite(pred.sigma[j]) else float(pred.sigma[j]),
                          "condition": obs.conditions[int(pred.condition[j])].describe()})
    return {"observations": o, "predictions": out_p}


def squeal_scores(obs, ev) -> dict:
    """Squeal rows scored on both sides: matches and false alarms, per condition and in total.

    An observed squeal is matched when its paired mode is unstable and lies within max(3 u, 2 % f);
    a false alarm is a predicted unstable mode in [0.9 min f_obs, 1.1 max f_obs] of the condition
    that pairs with no observed squeal.
    """
    p = ev.pairing
    pred = ev.predictions
    per = []
    tot = {"observed": 0, "matched": 0, "false_alarms": 0, "predicted_unstable": 0}
    for ci, c in enumerate(obs.conditions):
        if c.kind != "squeal":
            continue
        rows = np.flatnonzero((obs.kind == "squeal") & (obs.condition == ci))
        f = obs.frequency_hz[rows]
        u = obs.rel_sigma[rows] * f
        matched = 0
        for i, fi, ui in zip(rows, f, u):
            j = p.partner[i]
            if j >= 0 and pred.sigma[j] > 0 and abs(pred.frequency_hz[j] - fi) <= max(3 * ui, 0.02 * fi):
                matched += 1
        lo, hi = 0.9 * f.min(), 1.1 * f.max()
        unst = np.flatnonzero((pred.kind == "squeal") & (pred.condition == ci) & (np.nan_to_num(pred.sigma, nan=-1) > 0))
        used = set(p.partner[rows][p.partner[rows] >= 0].tolist())
        band = [j for j in unst if lo <= pred.frequency_hz[j] <= hi]
        fa = [j for j in band if j not in used]
        d = {"condition": c.describe(), "omega_rad_s": c.omega, "friction_coefficient": c.mu, "observed": int(rows.size),
             "matched": matched, "false_alarms": len(fa), "predicted_unstable_in_band": len(band),
             "false_alarm_hz": [float(pred.frequency_hz[j]) for j in fa]}
        per.append(d)
        tot["observed"] += int(rows.size)
        tot["matched"] += matched
        tot["false_alarms"] += len(fa)
        tot["predicted_unstable"] += len(band)
    return {"total": tot, "conditions": per}

"""The diagnosis as JSON (the object of issue 8) and as a short printed report."""

from __future__ import annotations

import numpy as np

from .pairing import UNCERTAINTY_FLOOR

__all__ = ["result_json", "text_report", "residual_rows"]


def residual_rows(obs, ev) -> list[dict]:
    """One record per observation: its pairing and residuals."""
    p, pred = ev.pairing, ev.predictions
    out = []
    for i in range(len(obs)):
        j = int(p.partner[i])
        out.append({
            "line": int(obs.line[i]), "label": str(obs.label[i]), "kind": str(obs.kind[i]),
            "frequency_hz": float(obs.frequency_hz[i]),
            "nodal_circles": None if not np.isfinite(obs.k[i]) else int(obs.k[i]),
            "nodal_diameters": None if not np.isfinite(obs.l[i]) else int(obs.l[i]),
            "predicted_hz": float(pred.frequency_hz[j]) if j >= 0 else None,
            "predicted_nodal_diameters": (None if j < 0 or not np.isfinite(pred.family[j]) else int(pred.family[j])),
            "predicted_source": str(pred.source[j]) if j >= 0 else None,
            "relative_error": float(ev.e[i]), "paired": j >= 0,
            "growth_rate_error": None if not np.isfinite(ev.e_sigma[i]) else float(ev.e_sigma[i]),
        })
    return out


def result_json(r) -> dict:
    w = r.winner
    return {
        "diagnosis": r.diagnosis,
        "verdict": r.verdict.get("verdict"),
        "remaining_gap": r.verdict.get("remaining_gap"),
        "explained_fraction": r.verdict.get("explained_fraction"),
        "remaining": r.verdict,
        "unexplained": bool(r.diagnosis == "none" and r.noise.get("gap_exceeds_noise")),
        "gap_before": r.base_gap,
        "gap_after": r.after_gap,
        "heldout_gap_before": w.heldout_gap_before if w else r.base_gap,
        "heldout_gap_after": w.heldout_gap_after if w else r.base_gap,
        "shrink": w.shrink if w else 0.0,
        "effects": [e.to_json() for e in r.effects],
        "second": None if r.second is None else {**r.second.to_json(), "on_top_of": r.diagnosis,
                                                 "heldout_gap_after_both": r.after_both_gap},
        "where": r.where,
        "unmatched": r.unmatched,
        "squeal": r.squeal,
        "noise": r.noise,
        "residuals": {"before": residual_rows(r.observations, r.before), "after": residual_rows(r.observations, r.after)},
        "info": r.info,
    }


def text_report(r) -> str:
    """A short report: the verdict, the ranking, where the gap lies, what is unmatched."""
    lines = []
    n = len(r.observations)
    kinds = ", ".join(f"{int(np.sum(r.observations.kind == k))} {k}" for k in dict.fromkeys(r.observations.kind.tolist()))
    lines.append(f"{n} observations ({kinds}); gap of the base model {100 * r.base_gap:.2f} % "
                 f"(RMS relative uncertainty {100 * r.noise['rms_relative_uncertainty']:.2f} %)")
    w = r.winner
    if w:
        lines.append(f"diagnosis: {r.diagnosis}  ({w.describe()}); held-out gap "
                     f"{100 * w.heldout_gap_before:.2f} % -> {100 * w.heldout_gap_after:.2f} % (shrink {100 * w.shrink:.0f} %)")
        if w.note:
            lines.append(f"  {w.name}: {w.note}")
    elif r.noise.get("gap_exceeds_noise"):
        lines.append("diagnosis: none - the gap exceeds the noise, but no candidate effect reduces it on held-out rows "
                     "(an effect outside the library, or several at once)")
    else:
        lines.append("diagnosis: none (no candidate beats noise)")
    if r.second is not None:
        s = r.second
        lines.append(f"second effect on top: {s.name} ({s.describe(stderr=False)}): held-out gap after both "
                     f"{100 * s.heldout_gap_after:.2f} %{'' if s.significant else ' (not significant)'}")
    v = r.verdict
    if v:
        stated = r.noise.get("rms_relative_uncertainty")
        floor = (f" (the stated uncertainties, each at least {100 * UNCERTAINTY_FLOOR:.1f} %)"
                 if stated is not None and v["noise_level"] > stated * (1 + 1e-12) else "")
        line = f"verdict: {v['verdict']}"
        if v["verdict"] in ("explained", "partly explained"):
            line += (f" ({100 * v['explained_fraction']:.0f} % of the held-out gap by {' + '.join(v['effects'])}); "
                     f"remaining held-out gap {100 * v['remaining_gap']:.2f} % = {v['remaining_over_noise']:.1f} x the noise "
                     f"{100 * v['noise_level']:.2f} %{floor}")
        else:
            line += (f" (gap {100 * v['remaining_gap']:.2f} % = {v['remaining_over_noise']:.1f} x the noise "
                     f"{100 * v['noise_level']:.2f} %{floor})")
        lines.append(line)
        if v["verdict"] == "partly explained" and v.get("carried_by"):
            lines.append("  the remaining gap lies in: " + "; ".join(
                f"{g['grouping']} = {g['group']} ({g['rows']} rows, {100 * g['share_of_squared_residual']:.0f} % of it)"
                for g in v["carried_by"][:4]))
    lines.append(f"{'effect':<24} {'held-out before':>15} {'after':>8} {'shrink':>7} {'dAICc':>8}  parameter")
    for e in r.effects:
        lines.append(f"{e.name:<24} {100 * e.heldout_gap_before:>14.2f}% {100 * e.heldout_gap_after:>7.2f}% "
                     f"{100 * e.shrink:>6.0f}% {e.criterion:>8.1f}  {e.describe()}"
                     f"{'  *' if e.significant else ''}")
    top = [g for g in r.where["before"] if g["score"] is not None and g["rows"] >= 2 and g["score"] > 1.5]
    if top:
        lines.append("where the gap lies (localisation score = share of squared residual / share of rows):")
        for g in sorted(top, key=lambda g: -g["score"])[:6]:
            sens = g.get("sensitivity") or []
            follows = f"; follows {sens[0]['effect']} ({100 * sens[0]['share']:.0f} %)" if sens and sens[0]["share"] > 0.5 else ""
            lines.append(f"  {g['grouping']} = {g['group']}: {g['rows']} rows, RMS {100 * g['rms_relative_error']:.2f} %, "
                         f"score {g['score']:.2f}{follows}")
    uo, up = r.unmatched["before"]["observations"], r.unmatched["before"]["predictions"]
    lines.append(f"unmatched (base model): {len(uo)} observations, {len(up)} predictions in the observed range")
    for u in uo[:5]:
        lines.append(f"  line {u['line']}: {u['kind']} {u['frequency_hz']:.1f} Hz {u['label']}")
    sq = r.squeal["before"]["total"]
    if sq["observed"]:
        sa = r.squeal["after"]["total"]
        lines.append(f"squeal: {sq['matched']}/{sq['observed']} matched, {sq['false_alarms']} false alarms "
                     f"(after: {sa['matched']}/{sa['observed']}, {sa['false_alarms']})")
    for note in r.info.get("notes", []):
        lines.append(f"note: {note}")
    return "\n".join(lines)

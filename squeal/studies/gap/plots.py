"""Residual plots of a diagnosis: against nodal diameter and against frequency, before and after."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...plots import _plt, _save

__all__ = ["plot_residuals"]


def plot_residuals(result, folder) -> list[Path]:
    """Write ``residual_vs_nodal_diameter.png`` and ``residual_vs_frequency.png`` into *folder*; returns the paths."""
    plt = _plt()
    obs = result.observations
    folder = Path(folder)
    after_name = result.diagnosis if result.diagnosis != "none" else "base (no effect)"
    out = []
    for stem, xlabel in (("residual_vs_nodal_diameter", "nodal diameters |l|"), ("residual_vs_frequency", "frequency (Hz)")):
        fig, ax = plt.subplots(figsize=(7, 4))
        for ev, name, marker, color in ((result.before, "base model", "o", "tab:red"),
                                        (result.after, f"with {after_name}", "s", "tab:blue")):
            p, pred = ev.pairing, ev.predictions
            if stem == "residual_vs_frequency":
                x = obs.frequency_hz
            else:
                x = np.array([obs.l[i] if np.isfinite(obs.l[i]) else
                              (pred.family[p.partner[i]] if p.partner[i] >= 0 else np.nan) for i in range(len(obs))])
            y = 100 * ev.e
            paired = p.paired & np.isfinite(x)
            ax.scatter(x[paired], y[paired], marker=marker, facecolors="none", edgecolors=color, label=name)
            um = ~p.paired & np.isfinite(x)
            if um.any():
                ax.scatter(x[um], y[um], marker="x", color=color, label=f"{name}: unpaired (at the cap)")
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("relative error (predicted - observed) / observed (%)")
        ax.set_title(f"Gap {100 * result.base_gap:.2f} % -> {100 * result.after_gap:.2f} % ({after_name})")
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = folder / f"{stem}.png"
        _save(fig, path)
        plt.close(fig)
        out.append(path)
    return out

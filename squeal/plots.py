"""PNG figures: noise index against unstable frequency (the paper's figures 5 and 6), sweeps.

matplotlib is imported inside each function (with the non-interactive Agg back end), so the
library imports without it; every figure is written atomically.
"""

from __future__ import annotations

import numpy as np

from .io import atomic_write

__all__ = ["plot_noise_index", "plot_sweep"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path, dpi: int = 130) -> None:
    def write(tmp):
        fig.savefig(tmp, dpi=dpi, format="png", bbox_inches="tight")

    atomic_write(path, write)


def plot_noise_index(results, path, bands=None, shift_hz: float = 200.0, title: str = "") -> None:
    """Noise index against frequency of the unstable modes, one panel per operating point.

    Parameters
    ----------
    results : list of OperatingResult
    bands : list of dict, optional
        Experimental bands (``low_hz``, ``high_hz``, ``level_db``), drawn shifted by *shift_hz*.
    """
    plt = _plt()
    n = len(results)
    fig, axes = plt.subplots(n, 1, figsize=(9, 2.6 * n + 0.6), sharex=True, squeeze=False)
    fmax = max([float(r.spectrum.frequency_hz.max()) for r in results if len(r.spectrum)] + [1000.0])
    for ax, r in zip(axes[:, 0], results):
        s = r.spectrum
        u = s.unstable()
        for b in bands or []:
            ax.axvspan((b["low_hz"] + shift_hz - 30) / 1e3, (b["high_hz"] + shift_hz + 30) / 1e3, color="tab:orange", alpha=0.18, lw=0)
        if u.size:
            f = s.frequency_hz[u] / 1e3
            a = s.noise_index[u]
            ax.vlines(f, 0, a, color="tab:red", lw=2)
            ax.plot(f, a, "o", color="tab:red", ms=5)
            for i in np.argsort(-a)[:4]:
                dom = f"\n{r.participation[u[i]].dominant}" if r.participation else ""
                ax.annotate(f"{1e3 * f[i]:.0f} Hz{dom}", (f[i], a[i]), textcoords="offset points", xytext=(4, 2), fontsize=7)
            ax.set_ylim(0, 1.25 * a.max())
        else:
            ax.text(0.5, 0.5, "no unstable mode", transform=ax.transAxes, ha="center", color="0.4")
        p = s.point
        ax.set_title(f"mu = {p.mu:g}, Omega = {p.omega:g} rad/s: {u.size} unstable", fontsize=9, loc="left")
        ax.set_ylabel("noise index")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlim(0, 1.05 * fmax / 1e3)
    axes[-1, 0].set_xlabel("frequency (kHz)" + (f"   shaded: experimental squeal bands + {shift_hz:g} Hz" if bands else ""))
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def plot_sweep(sweep, path, unit: str = "", band_hz=None) -> None:
    """Frequency and growth rate of every tracked mode against the swept parameter.

    Tracks that become unstable are drawn in colour, the others in grey, so coalescence (two
    frequencies meeting as their sigma split) stands out.
    """
    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    x = sweep.values
    f = sweep.frequency_hz / 1e3
    sg = sweep.sigma
    unstable = np.nanmax(sg, axis=1) > 1e-9 * np.nanmax(np.abs(sweep.eigenvalues), axis=1)
    cmap = plt.get_cmap("tab10")
    c = 0
    for t in range(f.shape[0]):
        if unstable[t]:
            kw = dict(color=cmap(c % 10), lw=1.8)
            c += 1
        else:
            kw = dict(color="0.7", lw=0.8)
        a1.plot(x, f[t], **kw)
        a2.plot(x, sg[t], **kw)
    a2.axhline(0, color="k", lw=0.6)
    a1.set_ylabel("frequency (kHz)")
    a2.set_ylabel("sigma (1/s)")
    a2.set_xlabel(f"{sweep.parameter}{' (' + unit + ')' if unit else ''}")
    if band_hz:
        a1.set_ylim(band_hz[0] / 1e3, band_hz[1] / 1e3)
    a1.set_title(f"{f.shape[0]} tracked modes, {int(unstable.sum())} become unstable (coloured)", fontsize=9, loc="left")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)

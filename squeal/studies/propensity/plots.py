"""PNG figures of a propensity run (matplotlib imported inside, Agg back end, atomic writes)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...plots import _plt, _save

__all__ = ["plot_result"]


def plot_result(result, folder: Path) -> list[Path]:
    """``propensity_bands.png``, ``propensity_modes.png`` and (Saltelli) ``propensity_sobol.png`` in *folder*."""
    plt = _plt()
    folder = Path(folder)
    spec = result.spec
    written = []
    # probabilities per band with their intervals
    fig, ax = plt.subplots(figsize=(7, 3.6))
    rows = list(result.bands) + [dict(result.any_band, label="any (report band)"),
                                 dict(result.outside_bands, label="outside the bands")]
    x = np.arange(len(rows))
    p = np.array([r["probability"] for r in rows])
    err = np.array([[r["probability"] - r["ci_low"], r["ci_high"] - r["probability"]] for r in rows]).T
    ax.bar(x, p, color=["C0"] * len(result.bands) + ["C7", "C7"])
    ax.errorbar(x, p, yerr=np.nan_to_num(err), fmt="none", ecolor="k", capsize=3)
    ax.set_xticks(x, [r["label"] for r in rows], rotation=25, ha="right")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("P(at least one unstable mode)")
    ax.set_title(f"Squeal propensity, {int(result.ok.sum())} samples, {100 * spec.confidence:g} % intervals"
                 + (f" (Table IV + {spec.shift_hz:g} Hz)" if spec.table4 else ""), fontsize=9)
    _save(fig, folder / "propensity_bands.png")
    plt.close(fig)
    written.append(folder / "propensity_bands.png")
    # unstable modes of all samples, and the distribution of the largest noise index
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8))
    u = np.vstack([m for m in result.unstable if m.size] or [np.zeros((0, 3))])
    for lo, hi in spec.bands_hz:
        a1.axvspan(lo, hi, color="C1", alpha=0.15, lw=0)
    a1.scatter(u[:, 0], u[:, 2], s=4, alpha=0.3)
    a1.set_xlabel("frequency (Hz)")
    a1.set_ylabel("noise index of unstable modes")
    a1.set_xlim(*spec.report_band_hz)
    a = result.max_noise_index[np.isfinite(result.max_noise_index)]
    if a.size:
        a2.hist(a, bins=min(50, max(5, a.size // 20)), color="C0")
    a2.axvline(0.0, color="k", lw=0.8)
    a2.set_xlabel("largest noise index in the report band")
    a2.set_ylabel("samples")
    _save(fig, folder / "propensity_modes.png")
    plt.close(fig)
    written.append(folder / "propensity_modes.png")
    if result.sobol:
        outs = [(k, v) for k, v in result.sobol.items() if "indices" in v]
        if outs:
            fig, axes = plt.subplots(1, len(outs), figsize=(3.2 * len(outs) + 1, 3.6), squeeze=False)
            names = list(spec.names)
            x = np.arange(len(names))
            for ax, (k, v) in zip(axes[0], outs):
                s1 = [v["indices"][n]["S1"] for n in names]
                st = [v["indices"][n]["ST"] for n in names]
                ax.bar(x - 0.2, s1, 0.4, yerr=[v["indices"][n]["S1_conf"] for n in names], label="S1", capsize=2)
                ax.bar(x + 0.2, st, 0.4, yerr=[v["indices"][n]["ST_conf"] for n in names], label="ST", capsize=2)
                ax.set_xticks(x, names, rotation=40, ha="right", fontsize=7)
                ax.set_title(k, fontsize=8)
                ax.set_ylim(-0.1, 1.1)
            axes[0][0].legend(fontsize=7)
            axes[0][0].set_ylabel("Sobol' index")
            _save(fig, folder / "propensity_sobol.png")
            plt.close(fig)
            written.append(folder / "propensity_sobol.png")
    return written

"""Growth rate and frequency from sampled time series, without the eigen solver.

:func:`matrix_pencil` (Hua & Sarkar 1990) fits ``y_c(t_n) = sum_m a_{mc} z_m^n`` to uniformly
sampled channels: the stacked Hankel matrices of the channels share the shift structure, their
leading right singular vectors V give the poles as the eigenvalues of ``pinv(V[:-1]) V[1:]``
and ``s_m = log(z_m) / dt``. Channels are first compressed to their leading principal
components (the signal of a few modes spans a few of them).

:func:`estimate_mode` takes the dominant pole (largest share of the signal energy; ``omega > 0``)
and its uncertainty from the spread of the same estimate over three overlapping sub-windows
and two other pencil parameters / model orders: a data-only estimate of how well the record
determines the pole.

:func:`envelope_fit` is a second, independent estimator: the peaks of the strongest channel
(optionally band-passed), a straight-line fit of their log amplitude (sigma) and of their times
(omega), with the regression standard errors.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.signal

from .errors import TransientError

__all__ = ["Poles", "ModeEstimate", "EnvelopeFit", "matrix_pencil", "estimate_mode", "envelope_fit",
           "principal_directions"]


@dataclass(frozen=True)
class Poles:
    """Poles ``s = sigma + i omega`` (1/s, rad/s) of a sampled record, by decreasing energy share."""

    s: np.ndarray
    energy: np.ndarray
    residual: float
    order: int
    dt: float
    n_samples: int

    def dominant(self) -> int:
        """Index of the most energetic pole with omega > 0 (of a real signal's conjugate pair)."""
        idx = np.flatnonzero(self.s.imag > 0)
        if idx.size == 0:
            raise TransientError("no oscillating pole (omega > 0) in the record")
        return int(idx[np.argmax(self.energy[idx])])


@dataclass(frozen=True)
class ModeEstimate:
    """The dominant mode of a record with its data-based uncertainty.

    sigma, omega : growth rate (1/s), angular frequency (rad/s).
    sigma_err, omega_err : largest deviation of the sub-window / pencil variants (1/s, rad/s).
    energy_share : share of the record's fitted energy in the dominant pair.
    residual : relative rms misfit of the pole model to the (compressed) record.
    poles : all poles of the full-record fit.
    """

    sigma: float
    omega: float
    sigma_err: float
    omega_err: float
    energy_share: float
    residual: float
    poles: Poles

    @property
    def eigenvalue(self) -> complex:
        return complex(self.sigma, self.omega)

    @property
    def frequency_hz(self) -> float:
        return self.omega / (2 * np.pi)


@dataclass(frozen=True)
class EnvelopeFit:
    """Log-amplitude and phase line fits of one channel's analytic signal."""

    t: np.ndarray  # peak times (s)
    log_amplitude: np.ndarray  # log |peak| (log m)
    sigma: float
    sigma_err: float
    omega: float
    omega_err: float
    intercept: float
    channel: int
    fit_mask: np.ndarray


def _uniform(t, Y):
    t = np.asarray(t, dtype=float)
    Y = np.asarray(Y)
    if Y.ndim == 1:
        Y = Y[:, None]
    if t.ndim != 1 or Y.ndim != 2 or Y.shape[0] != t.size:
        raise TransientError(f"expected t (nt,) and Y (nt, nc) but found {t.shape} and {Y.shape}")
    if t.size < 16:
        raise TransientError(f"at least 16 samples are needed but found {t.size}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(Y))):
        raise TransientError("the record has non-finite samples")
    d = np.diff(t)
    dt = float(d.mean())
    if dt <= 0 or np.max(np.abs(d - dt)) > 1e-6 * dt:
        raise TransientError("the samples must be uniform in time")
    if not np.any(Y):
        raise TransientError("the record is identically zero")
    return t, Y, dt


def principal_directions(Y: np.ndarray, channels: int = 6, tol: float = 1e-7) -> np.ndarray:
    """The leading principal directions (nc, r) of the channels of a record Y (nt, nc)."""
    _, sv, Vh = np.linalg.svd(np.asarray(Y if np.ndim(Y) == 2 else np.asarray(Y)[:, None]), full_matrices=False)
    r = int(max(1, min(channels, np.sum(sv > tol * sv[0]))))
    return Vh[:r].conj().T


def matrix_pencil(t, Y, *, order: int | None = None, tol: float = 1e-7, pencil: int | None = None,
                  max_order: int = 40, channels: int = 6, max_rows: int = 600, directions=None) -> Poles:
    """All poles of the record ``Y`` (nt,) or (nt, nc) sampled at uniform times *t*.

    Parameters
    ----------
    order : model order (number of poles, counting conjugates); default: singular values of the
        Hankel matrix above ``tol`` times the largest, at most *max_order*.
    pencil : pencil parameter L (columns - 1); default ``min(nt // 3, max(3 max_order, 60))``.
    channels : principal components of the channels kept.
    max_rows : Hankel rows kept (strided over the record).
    directions : (nc, r) channel combinations to use (default: the record's principal directions).
    """
    t, Y, dt = _uniform(t, Y)
    Yc = Y @ (principal_directions(Y, channels, tol) if directions is None else directions)
    N = Yc.shape[0]
    L = pencil or min(N // 3, max(3 * max_order, 60))
    if not 2 <= L <= N - 2:
        raise TransientError(f"pencil parameter {L} out of range for {N} samples")
    # rows of the Hankel matrices are time-shifted snapshots; a strided subset of them (over the
    # whole record) keeps the shift structure and the rank, and bounds the SVD's cost
    stride = max(1, int(np.ceil((N - L) * Yc.shape[1] / max_rows)))
    H = np.vstack([scipy.linalg.hankel(Yc[: N - L, c], Yc[N - L - 1:, c])[::stride] for c in range(Yc.shape[1])])
    _, sv, Vh = np.linalg.svd(H, full_matrices=False)
    M = order or int(np.sum(sv > tol * sv[0]))
    M = int(max(1, min(M, max_order, L - 1)))
    V = Vh[:M].conj().T
    z = scipy.linalg.eigvals(np.linalg.lstsq(V[:-1], V[1:], rcond=None)[0])
    z = z[np.abs(z) > 0]
    s = np.log(z.astype(complex)) / dt
    # amplitudes on the (relative-time) Vandermonde basis, energies over the record
    n = np.arange(N)
    logZ = np.outer(n, np.log(z.astype(complex)))
    shift = np.max(logZ.real, axis=0)  # scale each column to max modulus 1 (no overflow)
    Z = np.exp(logZ - shift)
    A = np.linalg.lstsq(Z, Yc.astype(complex), rcond=None)[0]
    fit = Z @ A
    residual = float(np.linalg.norm(fit - Yc) / np.linalg.norm(Yc))
    energy = np.sum(np.abs(Z) ** 2, axis=0) * np.sum(np.abs(A) ** 2, axis=1)
    energy = energy / energy.sum()
    order_idx = np.argsort(-energy)
    return Poles(s[order_idx], energy[order_idx], residual, M, dt, N)


def _nearest(poles: Poles, s0: complex) -> complex:
    idx = np.flatnonzero(poles.s.imag > 0)
    if idx.size == 0:
        return complex(np.nan, np.nan)
    return complex(poles.s[idx[np.argmin(np.abs(poles.s[idx] - s0))]])


def estimate_mode(t, Y, *, tol: float = 1e-7, max_order: int = 40, channels: int = 6) -> ModeEstimate:
    """The dominant mode of the record (see the module docstring), from the data alone."""
    t, Y, _ = _uniform(t, Y)
    D = principal_directions(Y, channels, tol)  # shared by all variants (one SVD of the record)
    kw = dict(tol=tol, max_order=max_order, directions=D)
    full = matrix_pencil(t, Y, **kw)
    k = full.dominant()
    s0 = complex(full.s[k])
    pair = np.abs(full.s - np.conj(s0)) <= 1e-9 * abs(s0)
    share = float(full.energy[k] + full.energy[pair & (np.arange(full.s.size) != k)].sum())
    N = t.size
    variants = []
    for a, b in ((0.0, 0.6), (0.2, 0.8), (0.4, 1.0)):
        i0, i1 = int(a * N), int(b * N)
        if i1 - i0 >= 32:
            variants.append(_nearest(matrix_pencil(t[i0:i1], Y[i0:i1], **kw), s0))
    L = min(N // 3, max(3 * max_order, 60))
    variants.append(_nearest(matrix_pencil(t, Y, pencil=max(L // 2, 8), **kw), s0))
    variants.append(_nearest(matrix_pencil(t, Y, order=min(full.order + 2, max_order), **kw), s0))
    v = np.array(variants)
    v = v[np.isfinite(v)]
    sig_err = float(np.max(np.abs(v.real - s0.real))) if v.size else float("inf")
    om_err = float(np.max(np.abs(v.imag - s0.imag))) if v.size else float("inf")
    return ModeEstimate(s0.real, s0.imag, sig_err, om_err, share, full.residual, full)


def envelope_fit(t, Y, *, channel: int | None = None, band: tuple[float, float] | None = None,
                 trim: float = 0.0) -> EnvelopeFit:
    """Log-envelope of one channel (default: the largest rms) from its peaks, with line fits.

    The extrema of |y| (parabolic interpolation between samples) of ``a e^{sigma t} cos(omega t + p)``
    lie exactly half a period apart and on ``log a' + sigma t``: straight lines in t give sigma
    and, from the spacing, omega, each with its regression standard error. *band* (rad/s)
    band-passes the channel first (zero-phase Butterworth) for records of several modes; *trim*
    drops that share of the peaks at each end from the fit.
    """
    t, Y, dt = _uniform(t, Y)
    c = int(np.argmax(np.sqrt(np.mean(Y**2, axis=0)))) if channel is None else int(channel)
    y = np.asarray(Y[:, c], dtype=float)
    if band is not None:
        nyq = np.pi / dt
        lo, hi = band
        if not 0 < lo < hi < nyq:
            raise TransientError(f"band must satisfy 0 < low < high < Nyquist {nyq:.6g} rad/s but found {band}")
        sos = scipy.signal.butter(4, [lo / nyq, hi / nyq], btype="bandpass", output="sos")
        y = scipy.signal.sosfiltfilt(sos, y)
    a = np.abs(y)
    k = np.flatnonzero((a[1:-1] >= a[:-2]) & (a[1:-1] > a[2:])) + 1
    if k.size < 6:
        raise TransientError(f"only {k.size} peaks in the record: sample a longer span")
    ym, y0, yp = y[k - 1], y[k], y[k + 1]
    curv = ym - 2 * y0 + yp
    with np.errstate(divide="ignore", invalid="ignore"):
        delta = np.where(curv != 0, 0.5 * (ym - yp) / curv, 0.0)
    delta = np.clip(delta, -0.5, 0.5)
    peak = np.abs(y0 - 0.25 * (ym - yp) * delta)
    tp = t[k] + delta * dt
    keep = peak > 0
    tp, peak = tp[keep], peak[keep]
    m = tp.size
    mask = np.zeros(m, dtype=bool)
    mask[int(trim * m): m - int(trim * m)] = True

    def line(x, v):
        X = np.vstack([x, np.ones_like(x)]).T
        coef = np.linalg.lstsq(X, v, rcond=None)[0]
        s2 = float(np.sum((X @ coef - v) ** 2)) / max(x.size - 2, 1)
        return coef, np.sqrt(np.diag(s2 * np.linalg.inv(X.T @ X)))

    (sig, icpt), (sig_e, _) = line(tp[mask], np.log(peak[mask]))
    (half, _), (half_e, _) = line(np.arange(m, dtype=float)[mask], tp[mask])
    om = np.pi / half
    om_e = om * half_e / half
    return EnvelopeFit(tp, np.log(peak), float(sig), float(sig_e), float(om), float(om_e), float(icpt), c, mask)

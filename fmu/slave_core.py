"""The computation inside the squeal FMU: numpy and scipy only (squeal is never imported).

Copied into the FMU's ``resources/`` as ``<module>_core.py`` next to the slave script
(``fmu/slave.py`` for FMI 2.0, ``fmu/slave3.py`` for FMI 3.0), both under a module name unique
to the frozen model (see :func:`fmu.build.build_fmu`). It reads two files next to it:

* ``interface.json``: the variables (names, causality, start values, units, checks) and which
  model parameter each input or parameter sets (``parameters``: model name -> variable key);
* ``terms.npz``: every term of M, C and K as its own matrix ``M0``, ``M1``, ... with its
  coefficient as text ``<X>_coefficient`` (e.g. ``mu * direction(Omega) * brake_fluid``), parsed by
  the copy of :mod:`squeal.expression` shipped next to this file (``expression_module``).

At an operating point :class:`BrakeModel` forms ``M, C, K`` as the weighted sums of the terms
(in the order and the arithmetic of :meth:`squeal.affine.AffineOperator.evaluate`), solves the companion-matrix
eigenproblem of :func:`squeal.core.eigen.solve_standard` and keeps one of each conjugate pair
(omega > 0), as :func:`squeal.core.eigen.spectrum` does; so the outputs are the library's.

The FMU of a mode-wise parametric reduction (``spec["kind"] == "reduction"``) is
:class:`ReducedBrakeModel` (:func:`make_model` picks the class): it reads ``reduction.npz`` and
evaluates with the shipped copy of :mod:`squeal.mode_solve`.

Errors never raise (see the slave scripts: an exception would reach pythonfmu's C++ layer): a
refused value is logged and not taken, and until that variable gets a valid value every output
is NaN and the next step is refused; a failed solve likewise until an input changes. The Integer
outputs ``status`` (one of :data:`STATUS`) and ``refused_input`` (the valueReference of the
refused variable, -1 for none) tell a host why without logging.

Conditioning. A point whose in-band eigenvalues are decided by rounding is refused (status
``ILL_CONDITIONED``), see :func:`rounding_estimate`: the first-order relative error of the
in-band eigenvalues from rounding M, C and K once, ``eps/2 (rho_M + ... + rho_K (|lambda|_max /
|lambda|_ref)^2)``, must not exceed :data:`ROUNDING_TOL` = :data:`UNSTABLE_TOL`, the resolution
at which the outputs classify a mode as unstable (sigma > 1e-9 |lambda|): beyond it n_unstable,
the ranking and dominant_frequency are decided by rounding, not by the model.
"""

import importlib
import json
import math
import os
import warnings

import numpy as np
import scipy.linalg

#: Unstable: sigma > UNSTABLE_TOL |lambda| (squeal.core.eigen.Spectrum.unstable_mask).
UNSTABLE_TOL = 1e-9
#: Kept: omega > KEEP_TOL |lambda| (squeal.core.eigen.spectrum).
KEEP_TOL = 1e-12
MODE_FIELDS = ("sigma", "frequency", "noise_index")
INTEGER_OUTPUTS = ("n_unstable", "n_modes", "status", "refused_input")

#: The values of the Integer output ``status`` (documented in fmu/README.md).
STATUS = {
    0: "OK",
    1: "OUT_OF_RANGE",  # an input or parameter outside its [min, max] (or band_low > band_high)
    2: "NOT_FINITE",  # NaN or +-inf (or not a number at all)
    3: "EIGEN_SOLVE_FAILED",  # singular mass matrix, overflow, non-finite eigenvalues
    4: "ILL_CONDITIONED",  # rounding decides the in-band eigenvalues (a stiffness above its max, or the point)
    5: "BAD_STEP",  # fmi2DoStep / fmi3DoStep with a step size <= 0 or not finite, or a time that runs backwards
    6: "FIXED_PARAMETER",  # a fixed parameter changed after initialisation
    7: "NOT_SETTABLE",  # a valueReference that is no settable Real (Float64) variable
    8: "INTERNAL_ERROR",  # an unexpected exception inside the slave (caught, logged)
}
OK, OUT_OF_RANGE, NOT_FINITE, EIGEN_SOLVE_FAILED, ILL_CONDITIONED, BAD_STEP, FIXED_PARAMETER, NOT_SETTABLE, \
    INTERNAL_ERROR = range(9)
EPS = float(np.finfo(float).eps)
#: The largest accepted rounding estimate of the in-band eigenvalues, relative to |lambda|: the
#: resolution of the outputs' stability decision (sigma > UNSTABLE_TOL |lambda|).
ROUNDING_TOL = UNSTABLE_TOL


class Terms:
    """The frozen terms of one matrix (M, C or K), in the stored order; *parse* turns a text into a coefficient."""

    def __init__(self, data, name, parse):
        count = int(data[f"{name}_count"])
        self.matrices = [data[f"{name}{i}"] for i in range(count)]
        self.coefficients = [parse(str(t)) for t in data[f"{name}_coefficient"]]
        self.norms = [float(np.linalg.norm(A)) for A in self.matrices]  # Frobenius, for rounding_estimate

    def weights(self, values):
        """theta_t(values) of every term, in the stored order (*values*: model parameter name -> value)."""
        return [c(values) for c in self.coefficients]

    def total(self, n, values, weights=None):
        """sum of w_t A_t (see :meth:`weights`), zero weights skipped."""
        out = None
        if weights is None:
            weights = self.weights(values)
        for A, w in zip(self.matrices, weights):
            if w == 0.0:
                continue
            out = w * A if out is None else out + w * A
        if out is None:
            dtype = np.result_type(*self.matrices) if self.matrices else float
            out = np.zeros((n, n), dtype=dtype)
        return out


def load_terms(here, spec):
    """{"M": Terms, "C": Terms, "K": Terms} of ``terms.npz`` in *here*, coefficients parsed by the shipped expression module."""
    parse = importlib.import_module(spec["expression_module"]).Expression
    with np.load(os.path.join(here, "terms.npz")) as data:
        return {name: Terms(data, name, parse) for name in ("M", "C", "K")}


def solve(M, C, K):
    """(eigenvalues with omega > 0 ascending in omega, the largest |lambda| of all 2n).

    The same companion matrix and the same LAPACK call (dgeev without eigenvectors) as
    ``squeal.core.eigen.spectrum(system, vectors=False)``, so the outputs equal the library's
    eigenvalues-only solve bit for bit (the outputs need no eigenvectors).
    """
    n = M.shape[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)  # a singular M is reported below
        lu = scipy.linalg.lu_factor(M, check_finite=False)
    if np.any(np.diagonal(lu[0]) == 0):
        raise FloatingPointError("the mass matrix is singular")
    X = scipy.linalg.lu_solve(lu, np.hstack([K, C]), check_finite=False)
    if not np.all(np.isfinite(X)):
        raise FloatingPointError("M^-1 [K, C] is not finite (singular mass matrix or overflow)")
    A = np.zeros((2 * n, 2 * n), dtype=X.dtype)
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -X[:, :n]
    A[n:, n:] = -X[:, n:]
    lam = scipy.linalg.eigvals(A, check_finite=False, overwrite_a=True)
    if not np.all(np.isfinite(lam)):
        raise FloatingPointError("the eigenvalues are not finite")
    lam_max = float(np.abs(lam).max()) if lam.size else 0.0
    keep = lam.imag > KEEP_TOL * np.maximum(np.abs(lam), 1e-300)
    lam = lam[keep]
    return lam[np.argsort(lam.imag, kind="stable")], lam_max


def in_band(lam, band):
    f = lam.imag / (2 * np.pi)
    return (f >= band[0]) & (f <= band[1])


def reference_magnitude(lam, band):
    """|lambda|_ref: the smallest in-band |lambda| (the least accurate in relative terms); without
    in-band modes 2 pi band_low, or the smallest kept |lambda|; 0 if there is none."""
    inband = in_band(lam, band)
    if inband.any():
        return float(np.abs(lam[inband]).min())
    if band[0] > 0:
        return 2 * np.pi * band[0]
    return float(np.abs(lam).min()) if lam.size else 0.0


def rounding_estimate(abs_sums, norms, lam_max, lam_ref):
    """First-order relative error of an eigenvalue |lambda| = lam_ref from rounding M, C and K once.

    *abs_sums* = {X: sum_t |w_t| ||X_t||_F}, *norms* = {X: ||X||_F} of the assembled matrices.
    Rounding the assembled X perturbs it by about eps sum_t |w_t| |X_t| (every term's entries are
    rounded where they are added, so cancellation counts: rho_X = sum |w_t| ||X_t|| / ||X|| >= 1).
    For a lightly damped mode, d(lambda^2) / lambda^2 = x^T dK x / (lambda^2 x^T M x), and in the
    M-metric ||K||_M = |lambda|_max^2 (the stiffest mode), so

        |d lambda| / |lambda| ~ eps/2 (rho_M + s_C |lambda|_max^2 / |lambda| + rho_K (|lambda|_max / |lambda|)^2)

    with s_C = sum |w_t| ||C_t|| / ||K|| (C in the M-metric of K). This is what LAPACK's backward
    stable solve cannot recover: eigenvalues far below |lambda|_max lose (|lambda|_max/|lambda|)^2
    of their relative accuracy already in the assembly.
    """
    if lam_ref <= 0.0:
        return 0.0
    rho = {}
    for x in ("M", "K"):
        rho[x] = abs_sums[x] / norms[x] if norms[x] > 0 else (0.0 if abs_sums[x] == 0 else math.inf)
    if norms["K"] > 0:
        damping = abs_sums["C"] / norms["K"] * lam_max**2 / lam_ref
    else:
        damping = abs_sums["C"] / norms["C"] * lam_max / lam_ref if norms["C"] > 0 else 0.0
    return 0.5 * EPS * (rho["M"] + damping + rho["K"] * (lam_max / lam_ref) ** 2)


def assemble(terms, n, values):
    """(M, C, K, {X: sum_t |w_t| ||X_t||_F}, {X: [|w_t| ||X_t||_F per term]}) of the *terms* (``Terms`` per name)."""
    mats, sums, parts = [], {}, {}
    for x in ("M", "C", "K"):
        T = terms[x]
        w = T.weights(values)
        mats.append(T.total(n, values, weights=w))
        parts[x] = [abs(wi) * nrm for wi, nrm in zip(w, T.norms)]
        sums[x] = math.fsum(parts[x])
    return (*mats, sums, parts)


def conditioning(M, C, K, sums, lam, lam_max, band):
    """:func:`rounding_estimate` of the assembled point (*sums* from :func:`assemble`, *lam* from :func:`solve`)."""
    norms = {"M": float(np.linalg.norm(M)), "C": float(np.linalg.norm(C)), "K": float(np.linalg.norm(K))}
    return rounding_estimate(sums, norms, lam_max, reference_magnitude(lam, band))


def summarize(lam, band, n_outputs):
    """The output values from the kept eigenvalues (see the variable descriptions)."""
    inband = in_band(lam, band)
    lam = lam[inband]
    f = lam.imag / (2 * np.pi)
    sigma = lam.real
    mag = np.abs(lam)
    alpha = np.divide(sigma, mag, out=np.zeros(lam.shape), where=mag > 0)
    order = np.lexsort((f, -alpha))  # noise index descending, then frequency ascending
    unstable = sigma > UNSTABLE_TOL * mag
    out = {"n_modes": int(lam.size), "n_unstable": int(unstable.sum())}
    out["max_noise_index"] = float(alpha.max()) if lam.size else 0.0
    out["max_sigma"] = float(sigma.max()) if lam.size else 0.0
    if unstable.any():
        iu = np.flatnonzero(unstable)
        out["dominant_frequency"] = float(f[iu[np.lexsort((f[iu], -alpha[iu]))[0]]])
    else:
        out["dominant_frequency"] = 0.0
    modes = np.zeros((n_outputs, 3))
    k = min(n_outputs, lam.size)
    modes[:k, 0] = sigma[order[:k]]
    modes[:k, 1] = f[order[:k]]
    modes[:k, 2] = alpha[order[:k]]
    out["modes"] = modes
    return out


def read_spec(here):
    with open(os.path.join(here, "interface.json"), encoding="utf-8") as fh:
        return json.load(fh)


class BrakeModel:
    """Inputs, parameters and outputs of one FMU instance; *log(message)* reports an error."""

    def __init__(self, here, spec, log):
        self.log = log
        self.terms = self.load(here, spec)
        self.n = int(spec["n"])
        self.n_outputs = int(spec["n_outputs"])
        self.values = {}
        self.checks = {}
        self.parameters = dict(spec["parameters"])  # model parameter name -> variable key
        self.value_refs = {}  # key -> valueReference, set by the slave after registering the variables
        for v in spec["variables"]:
            if v["causality"] in ("input", "parameter"):
                key = v["role"][1]
                self.values[key] = float(v["start"])
                high_code = ILL_CONDITIONED if v.get("max_reason") == "conditioning" else OUT_OF_RANGE
                self.checks[key] = (v["check"][0], v["check"][1], v["causality"] == "parameter", v["name"], high_code)
        self.in_init = False
        self.initialized = False
        self.dirty = True
        self.out = None
        self.good_out = None  # the outputs of the last successful solve (restored after a refused step)
        self.solves = 0
        self.refused = {}  # key -> (status, message), while a refused value holds the outputs at NaN
        self.failed = None  # (status, message, valueReference) of a failed solve at the current inputs
        self.step_refused = None  # (status, message) of a refused fmi2DoStep arguments
        self.t_end = None  # end of the last accepted step (or the start time)
        self.steps = 0

    def load(self, here, spec):
        return load_terms(here, spec)

    # -- inputs and parameters ---------------------------------------------------------------
    def refuse(self, key, message, status=OUT_OF_RANGE):
        """Log *message* and hold the outputs at NaN until *key* gets a valid value."""
        self.log(message)
        self.refused[key] = (status, message)
        self.set_nan()

    def set(self, key, value):
        lo, hi, fixed, name, high_code = self.checks[key]
        try:
            x = float(value)
        except (TypeError, ValueError):
            return self.refuse(key, f"{name} must be a number but found {value!r}: refused", NOT_FINITE)
        keep = f"refused; {name} keeps {self.values[key]!r} and the outputs are NaN until a valid value is set"
        if not math.isfinite(x):
            return self.refuse(key, f"{name} must be finite but found {x}: {keep}", NOT_FINITE)
        if (lo is not None and x < lo) or (hi is not None and x > hi):
            rng = f"[{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}]"
            why = ""
            code = OUT_OF_RANGE
            if hi is not None and x > hi and high_code == ILL_CONDITIONED:
                code = ILL_CONDITIONED
                why = (f" (above {hi} the in-band eigenvalues are decided by rounding: eps/2 (|lambda|_max / "
                       f"|lambda|_min)^2 > {ROUNDING_TOL:g}, see fmu/README.md)")
            return self.refuse(key, f"{name} must lie in {rng}{why} but found {x}: {keep}", code)
        if fixed and self.initialized and x != self.values[key]:
            return self.refuse(key, f"{name} is a fixed parameter and cannot change after initialisation "
                                    f"(found {x}): {keep}; reset the FMU to change it", FIXED_PARAMETER)
        if key in ("band_low", "band_high") and "band" in self.refused:
            del self.refused["band"]
            self.dirty = True
        if key in self.refused:
            del self.refused[key]
            self.dirty = True
        if x != self.values[key]:
            self.values[key] = x
            self.dirty = True

    def get(self, key):
        return self.values[key]

    # -- status ------------------------------------------------------------------------------
    def _refusal(self):
        """(status, valueReference) of the first reason the outputs are NaN, (0, -1) if none."""
        for key, (status, _) in self.refused.items():
            ref = "band_low" if key == "band" else key
            return status, self.value_refs.get(ref, int(key[2:]) if key.startswith("vr") else -1)
        if self.failed:
            return self.failed[0], self.failed[2]
        if self.step_refused:
            return self.step_refused[0], -1
        return OK, -1

    def internal_error(self, message):
        """An exception caught by the slave: outputs NaN, status INTERNAL_ERROR until an input changes."""
        self.failed = (INTERNAL_ERROR, message, -1)
        self.dirty = False
        self.set_nan()

    # -- outputs -----------------------------------------------------------------------------
    def set_nan(self):
        nan = float("nan")
        # Integers cannot be NaN: -1 (no count) so that a refusal never reads as "no squeal"
        self.out = {"n_modes": -1, "n_unstable": -1, "max_noise_index": nan, "max_sigma": nan,
                    "dominant_frequency": nan, "modes": np.full((self.n_outputs, 3), nan)}

    def _ensure(self):
        if self.in_init and self.dirty and not self.refused:
            self.compute()

    def output(self, key):
        self._ensure()
        if key in ("status", "refused_input"):
            return self._refusal()[0 if key == "status" else 1]
        if self.out is None:
            return 0 if key in INTEGER_OUTPUTS else 0.0
        return self.out[key]

    def mode(self, i, field):
        self._ensure()
        return 0.0 if self.out is None else float(self.out["modes"][i, MODE_FIELDS.index(field)])

    def column(self, field):
        self._ensure()
        if self.out is None:
            return [0.0] * self.n_outputs
        return [float(x) for x in self.out["modes"][:, MODE_FIELDS.index(field)]]

    # -- the computation ---------------------------------------------------------------------
    def assemble(self):
        """:func:`assemble` at the current values."""
        return assemble(self.terms, self.n, {name: self.values[key] for name, key in self.parameters.items()})

    def _dominant_input(self, parts):
        """(valueReference, name) of the input whose K terms weigh most (-1, 'the frozen terms' if none).

        A term counts for the first input parameter of its coefficient other than mu and Omega
        (a stiffness, a factor), else for Omega, else mu; a fixed parameter (a damping ratio) is
        no input, so a term weighted by a ratio alone counts for the frozen terms.
        """
        by = {}
        for part, c in zip(parts["K"], self.terms["K"].coefficients):
            names = sorted(c.parameters)
            own = [x for x in names if x not in ("mu", "Omega") and not self.checks[self.parameters[x]][2]]
            name = own[0] if own else ("Omega" if "Omega" in names else ("mu" if "mu" in names else None))
            key = self.parameters.get(name) if name is not None else None
            by[key] = by.get(key, 0.0) + part
        key = max(by, key=by.get)
        if key is None:
            return -1, "the frozen terms"
        return self.value_refs.get(key, -1), f"{key} = {self.values[key]!r}"

    def where(self):
        """The current point, for messages."""
        return f"mu = {self.values['mu']}, omega = {self.values['omega']} rad/s"

    def eigenvalues(self, band):
        """The kept eigenvalues at the current inputs, ascending in omega; None (with :attr:`failed` set) to refuse the point."""
        M, C, K, sums, parts = self.assemble()
        lam, lam_max = solve(M, C, K)
        estimate = conditioning(M, C, K, sums, lam, lam_max, band)
        if not estimate <= ROUNDING_TOL:
            vr, what = self._dominant_input(parts)
            self.failed = (ILL_CONDITIONED,
                           f"ill-conditioned at {self.where()}: the rounding error of the "
                           f"in-band eigenvalues is estimated at {estimate:.3g} |lambda| (|lambda|_max = "
                           f"{lam_max:.4g} 1/s), above the {ROUNDING_TOL:g} |lambda| at which the outputs "
                           f"decide stability; the stiffest terms come from {what}; the outputs are NaN until "
                           "an input changes", vr)
            return None
        return lam

    def compute(self):
        """Solve at the current inputs; True on success. Never raises."""
        self.dirty = False
        v = self.values
        lo, hi = v["band_low"], v["band_high"]
        if not lo <= hi:
            self.refuse("band", f"band_low ({lo} Hz) must not exceed band_high ({hi} Hz): the outputs are NaN")
            return False
        if self.refused:
            self.set_nan()
            return False
        self.solves += 1
        try:
            with np.errstate(all="ignore"):
                lam = self.eigenvalues((lo, hi))
            if lam is None:
                self.log(self.failed[1])
                self.set_nan()
                return False
            self.out = summarize(lam, (lo, hi), self.n_outputs)
            self.good_out = self.out
            self.failed = None
            return True
        except Exception as exc:  # noqa: BLE001 - an exception must not reach pythonfmu
            self.failed = (EIGEN_SOLVE_FAILED,
                           f"eigen solve failed at {self.where()}: {type(exc).__name__}: {exc}; "
                           "the outputs are NaN until an input changes", -1)
            self.log(self.failed[1])
            self.set_nan()
            return False

    def setup_experiment(self, start_time):
        t = float(start_time)
        self.t_end = t if math.isfinite(t) else None

    def enter_initialization_mode(self):
        self.in_init = True

    def exit_initialization_mode(self):
        if self.dirty or self.out is None:
            self.compute()
        self.in_init = False
        self.initialized = True

    def check_step(self, current_time, step_size):
        """The reason to refuse fmi2DoStep(current_time, step_size), or None.

        A host that sums its steps rounds once per step (at most eps |t| each), so its current
        time may lie up to (steps + 1) eps |t| before our end of the last step; earlier is a
        step back in time. (A stateless model could answer a step forward in time of any size.)
        """
        t, h = float(current_time), float(step_size)
        if not math.isfinite(h) or h <= 0.0:
            return f"step refused: the step size must be finite and > 0 but found {h} (at t = {t})"
        if not math.isfinite(t):
            return f"step refused: the current time must be finite but found {t}"
        if self.t_end is not None:
            tol = (self.steps + 1) * EPS * max(abs(self.t_end), abs(t))
            if t < self.t_end - tol:
                return (f"step refused: time runs backwards (current time {t!r} before the end of the last "
                        f"step {self.t_end!r}); reset the FMU to start again")
        return None

    def step(self, current_time=None, step_size=None):
        """Recompute if an input changed; False when the step must be refused (with the reason logged)."""
        if step_size is not None:
            reason = self.check_step(current_time, step_size)
            if reason:
                self.step_refused = (BAD_STEP, reason)
                self.log(reason)
                self.set_nan()
                return False
            if self.step_refused:
                self.step_refused = None
                if not self.dirty and not self.refused and not self.failed:
                    self.out = self.good_out
        ok = self._step()
        if ok and step_size is not None:
            self.t_end = float(current_time) + float(step_size)
            self.steps += 1
        return ok

    def _step(self):
        if self.dirty:
            return self.compute()
        if self.refused:
            self.log("step refused: refused input(s): " + "; ".join(m for _, m in self.refused.values()))
            return False
        if self.failed:
            self.log(self.failed[1])
            return False
        return self.out is not None


class ReducedBrakeModel(BrakeModel):
    """The FMU of a mode-wise parametric reduction (``spec["kind"] == "reduction"``, ``reduction.npz``).

    The inputs are the reduction's varied parameters; the others keep the values they had when
    the reduction was built (``base_names``, ``base_values``). At a point every term's weight is
    its coefficient (parsed from its text) at those values, and the modes' eigenvalues come from
    the library's kernel :func:`squeal.mode_solve.solve_modes`, shipped as ``spec["mode_solve_module"]``;
    the outputs are those of the eigenvalues in the reduction's region (``region``: sigma_lo,
    sigma_hi, omega_lo, omega_hi), as ``ParametricReduction.solve`` returns them, in the band.
    A mode absent at the point (not found at the nearest region-solve snapshot: :func:`squeal.mode_solve.present`) is
    not solved; a present mode whose eigenvalue is not finite fails the point (EIGEN_SOLVE_FAILED); no rounding
    estimate is made (the blocks are small and the reduction's accuracy is that of its build).
    """

    def load(self, here, spec):
        self.kernel = importlib.import_module(spec["mode_solve_module"])
        parse = importlib.import_module(spec["expression_module"]).Expression
        with np.load(os.path.join(here, "reduction.npz")) as data:
            self.pack = {key: data[key] for key in ("M", "C", "K", "pad", "anchors", "starts", "full", "block")}
            self.coefficients = {key: [parse(str(t)) for t in data[f"{key}_coefficient"]] for key in ("M", "C", "K")}
            self.varied = [str(x) for x in data["names"]]
            self.lower, self.upper = data["lower"], data["upper"]
            self.snapshot_coordinates = self.kernel.unit_coordinates(data["snapshots"], self.lower, self.upper)
            self.region = tuple(float(x) for x in data["region"])
            self.base = {str(k): float(x) for k, x in zip(data["base_names"], data["base_values"])}
        return None

    def where(self):
        return ", ".join(f"{name} = {self.values[key]}" for name, key in self.parameters.items())

    def eigenvalues(self, band):
        values = {**self.base, **{name: self.values[key] for name, key in self.parameters.items()}}
        weights = {key: [c(values) for c in cs] for key, cs in self.coefficients.items()}
        x = self.kernel.unit_coordinates([values[name] for name in self.varied], self.lower, self.upper)
        lam, _, _, here = self.kernel.solve_modes(self.pack, weights,
                                                  self.kernel.snapshot_order(self.snapshot_coordinates, x))
        lam = lam[here]  # the modes absent at this point (outside the region, kernel.present) are not solved
        if not np.all(np.isfinite(lam)):
            raise FloatingPointError(f"{int(np.sum(~np.isfinite(lam)))} of the {lam.size} modes have no finite eigenvalue")
        lam = lam[self.kernel.in_region(lam, *self.region)]
        return lam[np.argsort(lam.imag, kind="stable")]


def make_model(here, spec, log):
    """The model of the FMU: :class:`ReducedBrakeModel` for a reduction, else :class:`BrakeModel`."""
    return (ReducedBrakeModel if spec.get("kind") == "reduction" else BrakeModel)(here, spec, log)

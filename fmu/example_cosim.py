"""Example co-simulation: a braking stop with the squeal FMU, driven by a disc-temperature model.

The master (this script, with fmpy) advances three things with one communication step h:

* the disc speed decelerates from 1500 rpm to rest: Omega(t) = Omega0 (1 - t / t_stop);
* the disc temperature T follows the friction power: C_th dT/dt = eta mu F_n r Omega - h_c (T - T_amb);
* the friction coefficient depends on the temperature (friction material rising to its fade
  peak near 180 C): mu(T) = mu0 + dmu exp(-((T - T_peak) / T_width)^2);

and sets mu and omega on the FMU before each doStep, then reads ``n_unstable`` and
``dominant_frequency``. The FMU could as well sit in any FMI 2.0 master next to a thermal FMU;
here the thermal model is a few lines of Python.

Usage::

    python fmu/example_cosim.py [BRAKE.fmu] [-o squeal-cosim.png]

Without an FMU it builds a demonstration FMU of the small synthetic brake of the tests
(``tests/toy.py``: 2 pads of 8 contact nodes on an annular disc, 43 DOFs, stationary damping 0.2 %).
"""

from __future__ import annotations

import argparse
import math
import sys
import dataclasses
import tempfile
from pathlib import Path

import numpy as np

from fmu.build import build_fmu
from squeal.core.coupling import couple
from squeal.stationary import Damping

HERE = Path(__file__).resolve().parent


def demo_fmu(path: Path) -> Path:
    """The FMU of the synthetic brake of tests/toy.py (back-plate spring 1e7 N/m, modal damping 0.2 %)."""
    sys.path.insert(0, str(HERE.parent / "tests"))
    from toy import toy_disc, toy_stationary  # the test suite's synthetic brake, not an installed module

    st = dataclasses.replace(toy_stationary(back=1e7), damping=Damping("modal", 0.002))
    disc = toy_disc()
    brake = couple(st, disc)  # modal damping: the ratio is a parameter of the system and so of the FMU
    return build_fmu(brake.system, path, n_outputs=10, band_hz=(500.0, 12000.0), mu=0.35, omega=157.0,
                     model_name="ToyBrake")


def mu_of_temperature(T: float, mu0=0.35, dmu=0.35, T_peak=180.0, T_width=70.0) -> float:
    return mu0 + dmu * math.exp(-(((T - T_peak) / T_width) ** 2))


def cosimulate(fmu_path: Path, t_stop=8.0, h=0.05, omega0=1500 * 2 * math.pi / 60):
    """Run the stop; returns a dict of time series."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu_path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu_path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="brake")
    fmu.instantiate()
    # thermal model of the disc: heat capacity, convection, share of the friction power into the disc
    C_th, h_c, T_amb, eta, F_n, r = 600.0, 5.0, 40.0, 0.9, 4.0e3, 0.11  # J/K, W/K, C, -, N, m
    T = T_amb
    out = {k: [] for k in ("time", "omega", "rpm", "T", "mu", "n_unstable", "dominant_frequency", "max_noise_index")}
    t = 0.0
    omega = omega0
    mu = mu_of_temperature(T)
    fmu.setupExperiment(startTime=0.0, stopTime=t_stop)
    fmu.enterInitializationMode()
    fmu.setReal([vr["mu"], vr["omega"]], [mu, omega])
    fmu.exitInitializationMode()
    try:
        while t < t_stop - 1e-12:
            # record the state at t (outputs valid for the inputs set before the last step)
            n_u = fmu.getInteger([vr["n_unstable"]])[0]
            f_dom, alpha = fmu.getReal([vr["dominant_frequency"], vr["max_noise_index"]])
            for k, x in (("time", t), ("omega", omega), ("rpm", omega * 60 / (2 * math.pi)), ("T", T), ("mu", mu),
                         ("n_unstable", n_u), ("dominant_frequency", f_dom), ("max_noise_index", alpha)):
                out[k].append(x)
            # the master's models: speed and temperature at t + h, then mu(T)
            power = eta * mu * F_n * r * omega
            T += h * (power - h_c * (T - T_amb)) / C_th
            t += h
            omega = max(omega0 * (1.0 - t / t_stop), 0.0)
            mu = mu_of_temperature(T)
            fmu.setReal([vr["mu"], vr["omega"]], [mu, omega])
            fmu.doStep(t - h, h)
        fmu.terminate()
    finally:
        fmu.freeInstance()
    return {k: np.asarray(v) for k, v in out.items()}


def plot(res: dict, png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True, constrained_layout=True)
    t = res["time"]
    ax[0].plot(t, res["rpm"], color="tab:blue", label="disc speed")
    ax[0].set_ylabel("disc speed (rpm)", color="tab:blue")
    a2 = ax[0].twinx()
    a2.plot(t, res["mu"], color="tab:red", label="mu(T)")
    a2.set_ylabel("friction coefficient mu", color="tab:red")
    a3 = ax[0].twinx()
    a3.spines["right"].set_position(("axes", 1.12))
    a3.plot(t, res["T"], color="tab:gray", ls="--")
    a3.set_ylabel("disc temperature (C)", color="tab:gray")
    ax[0].set_title("Inputs: decelerating disc, temperature-driven friction")
    ax[1].step(t, res["n_unstable"], where="post", color="k")
    ax[1].set_ylabel("n_unstable")
    ax[1].set_yticks(range(int(res["n_unstable"].max()) + 2))
    ax[1].set_title("Number of unstable modes in the band")
    f = np.where(res["n_unstable"] > 0, res["dominant_frequency"], np.nan)
    ax[2].plot(t, f / 1e3, "o", ms=3, color="tab:purple")
    ax[2].set_ylabel("dominant frequency (kHz)")
    ax[2].set_xlabel("time (s)")
    ax[2].set_title("Frequency of the most unstable mode (largest noise index); gaps: no unstable mode")
    fig.savefig(png, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("fmu", nargs="?", help="FMU built by squeal fmu build (default: a demonstration FMU)")
    p.add_argument("-o", "--out", default="squeal-cosim.png", help="PNG to write (default squeal-cosim.png)")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(args.fmu) if args.fmu else demo_fmu(Path(tmp) / "ToyBrake.fmu")
        res = cosimulate(path)
    plot(res, Path(args.out))
    changes = int(np.count_nonzero(np.diff(res["n_unstable"])))
    print(f"{len(res['time'])} steps, n_unstable in [{res['n_unstable'].min()}, {res['n_unstable'].max()}] "
          f"({changes} changes), mu in [{res['mu'].min():.3f}, {res['mu'].max():.3f}], "
          f"T in [{res['T'].min():.0f}, {res['T'].max():.0f}] C; wrote {args.out}")
    return 0


if __name__ == "__main__":
    if str(HERE.parent) not in sys.path:
        sys.path.insert(0, str(HERE.parent))
    sys.exit(main())

"""Wire amsim_plant.fmu and amsim_controller.fmu in fmpy and plot the contact force.

    cargo xtask fmu                       # writes target/fmu/*.fmu
    bash scripts/python-env.sh            # .venv with fmpy, matplotlib (pinned)
    .venv/bin/python examples/fmpy_closed_loop.py [--fmus target/fmu] [--controller cngftsm]
                                                  [--stop 50] [--out fmpy_closed_loop.png] [--plot-from 10]

The master is Gauss-Seidel (plant outputs -> controller inputs, read the controller, controller
outputs -> plant inputs, then step both), which reproduces `amsim simulate` bit for bit. Ports
are connected by name: every plant output that is a controller input, and back.
"""

import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402


def open_fmu(path, name):
    md = read_model_description(path)
    slave = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(path),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    slave.instantiate()
    variables = {v.name: v for v in md.modelVariables}
    return md, slave, variables


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmus", default="target/fmu")
    ap.add_argument("--controller", default="cngftsm", choices=["cngftsm", "gftsm", "cnsm", "cpid", "ibc"])
    ap.add_argument("--stop", type=float, default=50.0)
    ap.add_argument("--out", default="fmpy_closed_loop.png")
    ap.add_argument("--plot-from", type=float, default=10.0, help="start of the plot, s (force mode starts at 10 s)")
    a = ap.parse_args()

    pmd, plant, pv = open_fmu(os.path.join(a.fmus, "amsim_plant.fmu"), "plant")
    cmd, ctl, cv = open_fmu(os.path.join(a.fmus, "amsim_controller.fmu"), "controller")
    ctl.setString([cv["controller"].valueReference], [a.controller])

    # Connections by name.
    p2c = [n for n, v in pv.items() if v.causality == "output" and cv.get(n) is not None and cv[n].causality == "input"]
    c2p = [n for n, v in cv.items() if v.causality == "output" and pv.get(n) is not None and pv[n].causality == "input"]
    p_out = [pv[n].valueReference for n in p2c]
    c_in = [cv[n].valueReference for n in p2c]
    c_out = [cv[n].valueReference for n in c2p]
    p_in = [pv[n].valueReference for n in c2p]

    h = float(cmd.defaultExperiment.stepSize)
    for s in (plant, ctl):
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()

    t, force, force_d = [], [], []
    f_vr, fd_vr = pv["F"].valueReference, cv["F_d"].valueReference
    n = round(a.stop / h)
    for k in range(n + 1):
        ctl.setReal(c_in, plant.getReal(p_out))
        plant.setReal(p_in, ctl.getReal(c_out))
        if k % 10 == 0 and k * h >= a.plot_from:
            t.append(k * h)
            force.append(plant.getReal([f_vr])[0])
            force_d.append(ctl.getReal([fd_vr])[0])
        if k < n:
            plant.doStep(k * h, h)
            ctl.doStep(k * h, h)
    for s in (plant, ctl):
        s.terminate()
        s.freeInstance()

    plt.figure(figsize=(8, 4))
    plt.plot(t, force_d, "k--", label="F_d")
    plt.plot(t, force, label=f"F = m g tan(theta), {a.controller.upper()}")
    plt.xlabel("t [s]")
    plt.ylabel("contact force [N]")
    plt.legend()
    plt.grid(True)
    plt.tight_layout()
    plt.savefig(a.out, dpi=120)
    print(f"wrote {a.out}: F({t[-1]:g} s) = {force[-1]:.4f} N, F_d = {force_d[-1]:g} N")


if __name__ == "__main__":
    main()

"""Replay a recorded run's measurements through amsim_controller.fmu alone ("test the controller
on logged data") and compare its commands with the recording.

    cargo run --release -- simulate --controller cngftsm --out runs      # writes runs/cngftsm.csv
    cargo xtask fmu                                                      # target/fmu/*.fmu
    .venv/bin/python examples/replay_controller.py --csv runs/cngftsm.csv \\
        [--fmu target/fmu/amsim_controller.fmu] [--controller cngftsm] [--order set-read-step]

The CSV's measured columns (x ... r, and F_meas when present) are fed sample by sample. The
controller has direct feedthrough: its command at t_k is computed from the measurement of t_k
when its outputs are read. So the order that reproduces `amsim simulate` bit for bit is, for
every row k:

    set the inputs of row k  ->  read U1..U4 (the command of sample k)  ->  fmi2DoStep(t_k, h)

The generic "set -> step -> read" order (`--order set-step-read`) reads after the step, at
t_{k+1}, before row k+1 has been set: it gets the command of sample k+1 computed from the
measurement of t_k, and the step then commits that sample. Every command is one sample late
and sees a measurement one sample old: compared row by row with the CSV it is off by the
command's change over one sample plus the effect of the delay (docs/fmu.md prints the sizes).

Prints how many rows match bit for bit and the largest |dU| per channel; exits 1 with
--check if the replay is not bit-identical.
"""

import argparse
import csv
import struct
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

STATE = ["x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r"]
U = ["U1", "U2", "U3", "U4"]


def bits(x):
    return struct.pack("<d", x)


def read_csv(path):
    with open(path, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        rows = [list(map(float, row)) for row in r]
    missing = [c for c in ["t"] + STATE + U if c not in header]
    if missing:
        sys.exit(f"{path}: no column {', '.join(missing)} (not an amsim CSV, MODEL.md section 9)")
    return header, rows


def replay(fmu_path, controller, header, rows, order):
    md = read_model_description(fmu_path)
    v = {x.name: x.valueReference for x in md.modelVariables}
    ctl = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(fmu_path),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="replay",
    )
    ctl.instantiate()
    ctl.setString([v["controller"]], [controller])
    idx = {c: i for i, c in enumerate(header)}
    inputs = STATE + (["F_meas"] if "F_meas" in idx else [])
    in_vr = [v[n] for n in inputs]
    in_col = [idx[n] for n in inputs]
    u_vr = [v[n] for n in U]
    t0 = rows[0][idx["t"]]
    h = rows[1][idx["t"]] - t0 if len(rows) > 1 else float(md.defaultExperiment.stepSize)
    ctl.setupExperiment(startTime=t0)
    ctl.enterInitializationMode()
    ctl.exitInitializationMode()
    out = []
    for k, row in enumerate(rows):
        t = t0 + k * h
        ctl.setReal(in_vr, [row[i] for i in in_col])
        if order == "set-read-step":
            out.append(ctl.getReal(u_vr))
            ctl.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        else:
            ctl.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            out.append(ctl.getReal(u_vr))
    ctl.terminate()
    ctl.freeInstance()
    return out


def compare(header, rows, out):
    idx = {c: i for i, c in enumerate(header)}
    same = 0
    worst = {n: (0.0, 0.0) for n in U}
    for row, u in zip(rows, out):
        want = [row[idx[n]] for n in U]
        if all(bits(a) == bits(b) for a, b in zip(u, want)):
            same += 1
        for n, a, b in zip(U, u, want):
            d = abs(a - b)
            if d > worst[n][0]:
                worst[n] = (d, row[idx["t"]])
    return same, worst


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--csv", required=True, help="a CSV of `amsim simulate` (MODEL.md section 9)")
    ap.add_argument("--fmu", default="target/fmu/amsim_controller.fmu")
    ap.add_argument("--controller", default="cngftsm", choices=["cngftsm", "gftsm", "cnsm", "cpid", "ibc"])
    ap.add_argument("--order", default="set-read-step", choices=["set-read-step", "set-step-read", "both"])
    ap.add_argument("--check", action="store_true", help="exit 1 unless set-read-step is bit-identical")
    a = ap.parse_args()
    header, rows = read_csv(a.csv)
    orders = ["set-read-step", "set-step-read"] if a.order == "both" else [a.order]
    identical = None
    for order in orders:
        same, worst = compare(header, rows, replay(a.fmu, a.controller, header, rows, order))
        print(f"{order}: {same} of {len(rows)} rows bit-identical to the CSV's U1..U4")
        print("  max |dU|: " + ", ".join(f"{n} {d:.6g} (t = {t:g} s)" for n, (d, t) in worst.items()))
        if order == "set-read-step":
            identical = same == len(rows)
    if a.check:
        if identical:
            print("1 passed, 0 failed")
        else:
            print("0 passed, 1 failed")
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

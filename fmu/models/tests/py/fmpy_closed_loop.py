"""Closed loop of amsim_plant.fmu and amsim_controller.fmu driven by fmpy's FMU2Slave.

Pure wiring, Gauss-Seidel, 1 ms steps: at each t_k = k*h
  plant outputs -> controller inputs, read controller outputs, controller U -> plant inputs,
  then step both. Every row is compared bit for bit (struct-packed doubles) with the in-process
  reference CSV of the same controller. Exit status 0 only if every run matches.

usage: fmpy_closed_loop.py CONTROLLER_FMU PLANT_FMU REFERENCE_DIR KIND [KIND ...]
"""

import csv
import ctypes
import struct
import sys
import time

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

STATE = ["x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r"]
U = ["U1", "U2", "U3", "U4"]


def load(path):
    md = read_model_description(path)
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    return md, extract(path), vrs


def slave(md, unzipdir, name):
    s = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    s.instantiate()
    return s


def arr(ctype, n):
    return (ctype * n)()


def run(ctl_fmu, plant_fmu, kind, columns):
    cmd, cdir, cvr = ctl_fmu
    pmd, pdir, pvr = plant_fmu
    ctl = slave(cmd, cdir, "controller_" + kind)
    plant = slave(pmd, pdir, "plant_" + kind)
    ctl.setString([cvr["controller"]], [kind])
    h = float(cmd.defaultExperiment.stepSize)
    stop = float(cmd.defaultExperiment.stopTime)
    n = round(stop / h)
    for s in (ctl, plant):
        s.setupExperiment(startTime=0.0, stopTime=stop)
        s.enterInitializationMode()
        s.exitInitializationMode()

    # Which FMU provides each column of the CSV (by name; t is k*h).
    plant_cols = [c for c in columns if c in pvr and c not in U]
    ctl_cols = [c for c in columns if c in cvr and c not in STATE and c not in plant_cols]
    V = ctypes.c_uint
    D = ctypes.c_double
    p_out_vr = arr(V, len(plant_cols))
    p_out_vr[:] = [pvr[c] for c in plant_cols]
    p_out = arr(D, len(plant_cols))
    state_idx = [plant_cols.index(c) for c in STATE]
    c_in_vr = arr(V, 12)
    c_in_vr[:] = [cvr[c] for c in STATE]
    c_in = arr(D, 12)
    c_out_vr = arr(V, len(ctl_cols))
    c_out_vr[:] = [cvr[c] for c in ctl_cols]
    c_out = arr(D, len(ctl_cols))
    u_idx = [ctl_cols.index(c) for c in U]
    p_in_vr = arr(V, 4)
    p_in_vr[:] = [pvr[c] for c in U]
    p_in = arr(D, 4)
    fx_vr = arr(V, 1)
    fx_vr[0] = pvr["Fx_thrust"]
    fx = arr(D, 1)
    fx_col = plant_cols.index("Fx_thrust")

    rows = []
    pc, cc = plant.component, ctl.component
    for k in range(n + 1):
        t = k * h
        assert plant.fmi2GetReal(pc, p_out_vr, len(plant_cols), p_out) == 0
        for i, j in enumerate(state_idx):
            c_in[i] = p_out[j]
        assert ctl.fmi2SetReal(cc, c_in_vr, 12, c_in) == 0
        assert ctl.fmi2GetReal(cc, c_out_vr, len(ctl_cols), c_out) == 0
        for i, j in enumerate(u_idx):
            p_in[i] = c_out[j]
        assert plant.fmi2SetReal(pc, p_in_vr, 4, p_in) == 0
        # Fx_thrust depends on U1 directly: read after the input is set.
        assert plant.fmi2GetReal(pc, fx_vr, 1, fx) == 0
        values = {}
        for i, c in enumerate(plant_cols):
            values[c] = p_out[i]
        values["Fx_thrust"] = fx[0]
        for i, c in enumerate(ctl_cols):
            values[c] = c_out[i]
        values["t"] = t
        rows.append(values)
        if k < n:
            assert plant.fmi2DoStep(pc, t, h, 1) == 0, f"plant doStep at t={t}"
            assert ctl.fmi2DoStep(cc, t, h, 1) == 0, f"controller doStep at t={t}"
    del fx_col
    for s in (ctl, plant):
        s.terminate()
        s.freeInstance()
    return rows


def bits(x):
    return struct.pack("<d", x)


def compare(rows, ref_path, columns):
    with open(ref_path, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        ref = [list(map(float, line)) for line in r]
    if len(ref) != len(rows):
        return f"{len(rows)} rows from the FMUs, {len(ref)} in {ref_path}"
    shared = [c for c in header if c in rows[0]]
    missing = [c for c in header if c not in rows[0]]
    if missing:
        return f"columns not produced by the FMUs: {missing}"
    idx = {c: header.index(c) for c in shared}
    for k, (got, want) in enumerate(zip(rows, ref)):
        for c in shared:
            if bits(got[c]) != bits(want[idx[c]]):
                return f"row {k} (t = {got['t']}), column {c}: FMU {got[c]!r} != in-process {want[idx[c]]!r}"
    return None


def main(argv):
    ctl_path, plant_path, ref_dir, *kinds = argv
    ctl_fmu, plant_fmu = load(ctl_path), load(plant_path)
    with open(f"{ref_dir}/{kinds[0]}.csv") as f:
        columns = f.readline().strip().split(",")
    failures = 0
    for kind in kinds:
        t0 = time.time()
        rows = run(ctl_fmu, plant_fmu, kind, columns)
        err = compare(rows, f"{ref_dir}/{kind}.csv", columns)
        dt = time.time() - t0
        if err:
            failures += 1
            print(f"{kind}: MISMATCH: {err}")
        else:
            print(f"{kind}: {len(rows)} rows x {len(columns)} columns bit-identical ({dt:.1f} s)")
    print(f"{len(kinds) - failures} passed, {failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

"""The two FMUs connected in libcosim (libcosimpy 0.0.6, fixed-step algorithm, 1 ms) for the
full paper scenario.

libcosim's fixed-step master is Jacobi: after every step it reads all outputs, then transfers
them to the inputs for the next step. The controller is therefore read at t_k before the plant
state of t_k reaches it: sample k sees the measurement of t_{k-1} (one sample of delay). The
run is compared bit for bit with the in-process loop that has exactly that delay
(DELAYED_CSV), and its difference from the zero-delay run (ZERO_DELAY_CSV) is reported.

The pair is either wired here by name (`fmus`), or loaded from the system files that
`cargo xtask fmu` writes: the SSP archive (`ssp`, `CosimExecution.from_ssp_file`: its
connections, its default experiment's 1 ms fixed-step annotation and its parameter sets) or
the OSP system structure (`osp`, `CosimExecution.from_osp_config_file`).

usage: libcosim_closed_loop.py fmus CONTROLLER_FMU PLANT_FMU DELAYED_CSV ZERO_DELAY_CSV KIND
       libcosim_closed_loop.py ssp|osp SYSTEM_FILE DELAYED_CSV ZERO_DELAY_CSV KIND
"""

import csv
import struct
import sys
import time

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

STATE = ["x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r"]
U = ["U1", "U2", "U3", "U4"]


def read_csv(path):
    with open(path, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        return header, [list(map(float, row)) for row in r]


def bits(x):
    return struct.pack("<d", x)


def main(argv):
    log_output_level(CosimLogLevel.WARNING)
    mode = argv[0]
    if mode == "fmus":
        ctl_path, plant_path, delayed_csv, zero_csv, kind = argv[1:]
    else:
        system_path, delayed_csv, zero_csv, kind = argv[1:]
    header, delayed = read_csv(delayed_csv)
    _, zero = read_csv(zero_csv)
    h_ns = 1_000_000
    h = 0.001
    n = len(delayed) - 1

    if mode == "fmus":
        ex = CosimExecution.from_step_size(step_size=h_ns)
        plant = ex.add_local_slave(CosimLocalSlave(fmu_path=plant_path, instance_name="plant"))
        ctl = ex.add_local_slave(CosimLocalSlave(fmu_path=ctl_path, instance_name="controller"))
    elif mode == "ssp":
        # No step size given: the SSP's default-experiment annotation must supply 1 ms.
        ex = CosimExecution.from_ssp_file(ssp_path=system_path)
    elif mode == "osp":
        ex = CosimExecution.from_osp_config_file(osp_path=system_path)
    else:
        sys.exit(f"unknown mode {mode!r}")
    if mode != "fmus":
        plant = ex.slave_index_from_instance_name("plant")
        ctl = ex.slave_index_from_instance_name("controller")
        assert plant is not None and ctl is not None, "the system has no plant/controller"
    pvr = {v.name.decode(): v.reference for v in ex.slave_variables(plant)}
    cvr = {v.name.decode(): v.reference for v in ex.slave_variables(ctl)}
    if mode == "fmus":
        assert ex.string_initial_value(ctl, cvr["controller"], kind)
        # The measured state and the board sensor's reading (F_meas: 0 without a wall; the
        # controller uses it with options.force_feedback = measured).
        for name in STATE + ["F_meas"]:
            assert ex.connect_real_variables(plant, pvr[name], ctl, cvr[name]) == 0, name
        for name in U:
            assert ex.connect_real_variables(ctl, cvr[name], plant, pvr[name]) == 0, name
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)

    # Fx_thrust is computed from the plant's current input U1, which a Jacobi master has not yet
    # updated when it reads the outputs after a step: it is not comparable row by row.
    plant_cols = [c for c in header if c in pvr and c not in U and c != "Fx_thrust"]
    ctl_cols = [c for c in header if c in cvr and c not in STATE]
    idx = {c: header.index(c) for c in header}
    p_vrs = [pvr[c] for c in plant_cols]
    c_vrs = [cvr[c] for c in ctl_cols]

    t0 = time.time()
    identical = True
    first_diff = None
    max_diff = {"y": 0.0, "z": 0.0, "F": 0.0, "U1": 0.0}
    where = {c: 0 for c in max_diff}
    stable = {c: 0.0 for c in max_diff}  # t >= 20 s
    for k in range(1, n + 1):
        assert ex.step(), f"libcosim step {k} failed"
        values = dict(zip(plant_cols, obs.last_real_values(plant, p_vrs)))
        values.update(zip(ctl_cols, obs.last_real_values(ctl, c_vrs)))
        want = delayed[k]
        for c, v in values.items():
            if identical and bits(v) != bits(want[idx[c]]):
                identical = False
                first_diff = f"row {k}, column {c}: libcosim {v!r}, one-sample-delay loop {want[idx[c]]!r}"
        for c in max_diff:
            d = abs(values[c] - zero[k][idx[c]])
            if d > max_diff[c]:
                max_diff[c], where[c] = d, k
            if k * h >= 20.0:
                stable[c] = max(stable[c], d)
    dt = time.time() - t0
    status = ex.status()
    assert abs(status.current_time * 1e-9 - n * h) < 1e-9 * n, status.current_time

    print(f"{kind} ({mode}): libcosim ran {n} steps ({n * h:.0f} s) in {dt:.1f} s")
    print(
        "difference from the zero-delay in-process run: "
        + ", ".join(f"max|d{c}| = {v:.6g} (t = {where[c] * h:g} s)" for c, v in max_diff.items())
    )
    print(
        "  in the stable stage (t >= 20 s): "
        + ", ".join(f"max|d{c}| = {v:.6g}" for c, v in stable.items())
    )
    if identical:
        print(f"{kind}: bit-identical to the in-process loop with one sample of measurement delay")
        print("1 passed, 0 failed")
        return 0
    print(f"{kind}: MISMATCH with the one-sample-delay loop: {first_diff}")
    print("0 passed, 1 failed")
    return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

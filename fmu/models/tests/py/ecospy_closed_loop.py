"""The two FMUs connected in Ecos (ecospy 0.7.2, its fixed-step algorithm at 1 ms), either both
in this process (`local`) or each in its own `proxyfmu` process (`proxy`: the
`proxyfmu://localhost?file=` URI of the Ecos README), compared bit for bit with the in-process
loop that follows Ecos's documented order of calls (EXPECTED_CSV, written by the Rust test).

Ecos's order (src/ecos/simulation.cpp, src/ecos/algorithm/fixed_step_algorithm.cpp of
v0.7.2): each step, every instance applies its pending sets, steps, and reads its outputs;
then every connection transfers those values; then every instance applies the transferred
sets and reads its outputs again. Reads and writes are buffered (fmilibcpp/buffered_slave).
For the controller, whose commands depend directly on its inputs, this gives at each sample
k >= 1:
  - the command the plant integrates over [t_k, t_k+1) is read right after the controller's
    step, from the measurement of t_{k-1} (still set): sample k computed one sample late;
  - the transferred measurement of t_k then arrives, the outputs are read again and the
    controller commits that recomputation (the sample last read) at its next step.
So the controller's own trajectory (its logged outputs) sees the current measurement, while
the plant is driven by the command computed from the previous one. The values read after
step k (and after initialization, k = 0) are row k of EXPECTED_CSV; Fx_thrust (computed from
the plant's current input) is left out.

usage: ecospy_closed_loop.py local|proxy CONTROLLER_FMU PLANT_FMU EXPECTED_CSV ZERO_DELAY_CSV KIND STEPS
"""

import csv
import os
import struct
import sys
import time

from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure

STATE = ["x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r"]
U = ["U1", "U2", "U3", "U4"]


def read_csv(path):
    with open(path, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        return header, [list(map(float, row)) for row in r]


def bits(x):
    return struct.pack("<d", x)


def proxy_children():
    """The proxyfmu processes this process started (pids)."""
    me = os.getpid()
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/stat") as f:
                stat = f.read()
        except OSError:
            continue
        comm = stat[stat.index("(") + 1 : stat.rindex(")")]
        ppid = int(stat[stat.rindex(")") + 2 :].split()[1])
        if ppid == me and comm.startswith("proxyfmu"):
            found.append(int(pid))
    return found


def main(argv):
    mode, ctl_path, plant_path, expected_csv, zero_csv, kind, steps = argv
    EcosLib.set_log_level("warn")
    header, expected = read_csv(expected_csv)
    _, zero = read_csv(zero_csv)
    n = int(steps)
    assert n <= len(expected) - 1, "more steps than expected rows"
    h = 0.001
    prefix = {"local": "", "proxy": "proxyfmu://localhost?file="}[mode]

    with EcosSimulationStructure() as ss:
        ss.add_model("plant", prefix + os.path.abspath(plant_path))
        ss.add_model("controller", prefix + os.path.abspath(ctl_path))
        for name in STATE + ["F_meas"]:
            ss.make_real_connection(f"plant::{name}", f"controller::{name}")
        for name in U:
            ss.make_real_connection(f"controller::{name}", f"plant::{name}")
        ss.add_parameter_set("law", {"controller::controller": kind})
        with EcosSimulation(structure=ss, step_size=h) as sim:
            sim.init(parameter_set="law")
            assert sim.get_string("controller::controller") == kind, "parameter set not applied"
            children = proxy_children()
            if mode == "proxy":
                assert len(children) == 2, f"expected one proxyfmu process per FMU, found {children}"
                print(f"{kind} ({mode}): one proxyfmu process per FMU: pids {children}")
            else:
                assert not children, children

            def owner(c):
                # The commands are the controller's outputs (the plant's inputs of the same
                # names); every other column is the plant's if it has it.
                if c in U:
                    return "controller"
                try:
                    sim.get_real(f"plant::{c}")
                    return "plant"
                except Exception:
                    return "controller"

            cols = [(c, f"{owner(c)}::{c}", header.index(c)) for c in header
                    if c not in ("t", "Fx_thrust")]
            # Every column must exist in one of the FMUs (get_real raises otherwise).
            values = {c: sim.get_real(ident) for c, ident, _ in cols}

            identical = True
            first_diff = None
            max_diff = {"y": 0.0, "z": 0.0, "F": 0.0, "U1": 0.0}
            where = {c: 0 for c in max_diff}
            t0 = time.time()
            for k in range(0, n + 1):
                if k > 0:
                    sim.step()
                    values = {c: sim.get_real(ident) for c, ident, _ in cols}
                want = expected[k]
                for c, _, i in cols:
                    if identical and bits(values[c]) != bits(want[i]):
                        identical = False
                        first_diff = f"row {k}, column {c}: ecos {values[c]!r}, expected {want[i]!r}"
                for c in max_diff:
                    d = abs(values[c] - zero[k][header.index(c)])
                    if d > max_diff[c]:
                        max_diff[c], where[c] = d, k
            dt = time.time() - t0
            t_end = sim.get_time()
            sim.terminate()
    assert abs(t_end - n * h) < 1e-9 * max(n, 1), t_end

    print(f"{kind} ({mode}): ecos ran {n} steps ({n * h:g} s) in {dt:.1f} s")
    print(
        "difference from the zero-delay in-process run: "
        + ", ".join(f"max|d{c}| = {v:.6g} (t = {where[c] * h:g} s)" for c, v in max_diff.items())
    )
    if identical:
        print(f"{kind} ({mode}): bit-identical to the in-process loop in Ecos's order")
        print("1 passed, 0 failed")
        return 0
    print(f"{kind} ({mode}): MISMATCH with the in-process loop in Ecos's order: {first_diff}")
    print("0 passed, 1 failed")
    return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

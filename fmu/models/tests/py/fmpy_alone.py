"""Each FMU alone in fmpy's own master (`fmpy.simulate_fmu`, fmpy 0.3.32) with its defaults.

Without `output_interval` fmpy takes the default experiment's 1 ms and doubles it until the run
has at most 1000 steps (0.064 s on 50 s, 0.002 s on 1.2345 s); with a stop time that is not a
multiple of it, its last step is shorter (both FMUs declare
canHandleVariableCommunicationStepSize). Every case must complete, and at every communication
point on the 1 ms grid the outputs must equal a 1 ms run's bit for bit: the plant's whole
periods are the same RK4 periods under the same held input, and the controller (inputs held
constant here) samples on its own grid whatever the step. At the off-grid stop time the
controller's outputs are those of its last sample, and the plant's state is integrated to that
time (between its two neighbouring samples).

usage: fmpy_alone.py CONTROLLER_FMU PLANT_FMU
"""

import math
import struct
import sys

from fmpy import simulate_fmu

STATE = ["x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r"]
U = ["U1", "U2", "U3", "U4"]
H = 1e-3


def bits(x):
    return struct.pack("<d", float(x))


def on_grid(t):
    k = round(t / H)
    return k if abs(t - k * H) <= 1e-6 * H else None


def check(name, fmu, start, names, cases):
    ref = simulate_fmu(fmu, stop_time=50.0, output_interval=H, start_values=start, output=names)
    assert len(ref) == 50001, f"{name}: the 1 ms reference has {len(ref)} rows"
    ok = True
    for label, kwargs in cases:
        res = simulate_fmu(fmu, start_values=start, output=names, **kwargs)
        stop = kwargs["stop_time"]
        last = float(res[-1]["time"])
        steps = [float(b["time"]) - float(a["time"]) for a, b in zip(res[:-1], res[1:])]
        compared = 0
        for row in res:
            k = on_grid(float(row["time"]))
            if k is None:
                continue
            for n in names:
                if bits(row[n]) != bits(ref[k][n]):
                    print(f"{name} {label}: t = {float(row['time'])!r}, {n}: {row[n]!r} vs 1 ms {ref[k][n]!r}")
                    ok = False
                    break
            compared += 1
        finite = all(math.isfinite(float(res[-1][n])) for n in names)
        if not (math.isclose(last, stop, rel_tol=0, abs_tol=1e-12) and finite):
            print(f"{name} {label}: ended at t = {last!r} (stop {stop}), finite {finite}")
            ok = False
        print(
            f"{name} {label}: {len(res) - 1} steps (first {steps[0]:.6g} s, last {steps[-1]:.6g} s), "
            f"ended at t = {last!r}, {compared} grid points equal to the 1 ms run"
        )
        if on_grid(stop) is None:
            k = int(stop / H)
            if name == "controller":
                same = all(bits(res[-1][n]) == bits(ref[k][n]) for n in names)
                print(f"  at the off-grid stop the outputs are sample {k}'s: {same}")
                ok = ok and same
            else:
                between = all(
                    min(ref[k][n], ref[k + 1][n]) - 1e-9 <= float(res[-1][n]) <= max(ref[k][n], ref[k + 1][n]) + 1e-9
                    for n in ["x", "y", "z", "vz"]
                )
                print(f"  at the off-grid stop the state lies between samples {k} and {k + 1}: {between}")
                ok = ok and between
    return ok


def main(argv):
    ctl, plant = argv
    cases = [
        ("default step", {"stop_time": 50.0}),
        ("0.1 s step", {"stop_time": 50.0, "output_interval": 0.1}),
        ("stop 1.2345 s", {"stop_time": 1.2345}),
    ]
    results = [
        # The plant under a constant command near hover (a slow climb and roll).
        check("plant", plant, {"U1": 17.7, "U2": 1e-4}, STATE + ["F"], cases),
        # The controller with its measured state held at the paper's references.
        check("controller", ctl, {"y": 1.0, "z": 1.0}, U + ["phi_d", "theta_d"], cases),
    ]
    passed = sum(results)
    print(f"{passed} passed, {len(results) - passed} failed")
    return 0 if passed == len(results) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

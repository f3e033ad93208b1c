"""The SSP that `cargo xtask fmu` writes, run by fmpy's own SSP master
(`fmpy.ssp.simulate.simulate_ssp`, fmpy 0.3.32).

fmpy's runner starts every connector at 0.0 and, at each step from t_n, goes through the
components in the SSD's order (controller, then plant): it sets the component's inputs from
its connectors, calls fmi2DoStep(t_n, h), reads its outputs (now those at t_{n+1}); only after
all components have stepped does it copy outputs to inputs along the connections. So the
controller's sample 0 and 1 see a zero measurement, sample k >= 2 sees the state of t_{k-1}
(one sample of delay, as libcosim), and the plant integrates its first period with U = 0 and
period k >= 1 with sample k's command. EXPECTED_CSV is that loop run in process; every row
of fmpy's result (time t_n, values at t_{n+1}) must equal it bit for bit. fmpy ignores the
SSD's default experiment and parameter sets (it takes stop_time, step_size = stop_time / 100
and start values), so the script passes 1 ms; it then runs a 2 ms interval (settles) and
fmpy's default interval (0.1 s on 10 s: the measurement held for 100 samples makes the loop
diverge, which the controller reports as fmi2Discard).

usage: fmpy_ssp.py SSP EXPECTED_CSV STOP_TIME
"""

import csv
import math
import struct
import sys

from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd

STATE = ["x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r"]
U = ["U1", "U2", "U3", "U4"]


def bits(x):
    return struct.pack("<d", x)


def main(argv):
    ssp, expected_csv, stop = argv[0], argv[1], float(argv[2])
    ssd = read_ssd(ssp)  # validates against the SSP 1.0 schema
    names = [c.name for c in ssd.system.elements]
    assert names == ["controller", "plant"], names
    with open(expected_csv, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        want = [list(map(float, row)) for row in r]
    idx = {c: i for i, c in enumerate(header)}
    result = simulate_ssp(ssp, stop_time=stop, step_size=1e-3)
    passed = failed = 0
    n = min(len(result), len(want))
    mismatch = None
    for k in range(n):
        row = result[k]
        for c in STATE:
            if bits(float(row["plant." + c])) != bits(want[k][idx[c]]):
                mismatch = mismatch or f"row {k}, plant.{c}: fmpy {float(row['plant.' + c])!r}, expected {want[k][idx[c]]!r}"
        for c in U:
            if bits(float(row["controller." + c])) != bits(want[k][idx[c]]):
                mismatch = mismatch or f"row {k}, controller.{c}: fmpy {float(row['controller.' + c])!r}, expected {want[k][idx[c]]!r}"
    if n < int(round(stop / 1e-3)) or mismatch:
        print(f"MISMATCH after {n} rows: {mismatch}")
        failed += 1
    else:
        print(f"fmpy simulate_ssp at 1 ms: {n} rows bit-identical to its documented transfer order")
        passed += 1
    # A 2 ms transfer interval: the controller samples at 1 ms with its measurement held for
    # two samples; the loop still settles on the references (y_d = z_d = 1 m).
    coarse = simulate_ssp(ssp, stop_time=stop, step_size=2e-3)
    y, z = float(coarse[-1]["plant.y"]), float(coarse[-1]["plant.z"])
    if len(coarse) >= int(stop / 2e-3) - 1 and abs(y - 1.0) < 0.01 and abs(z - 1.0) < 0.01:
        print(f"fmpy simulate_ssp at 2 ms: {len(coarse)} steps, y = {y:.4f} m, z = {z:.4f} m at {stop:g} s")
        passed += 1
    else:
        print(f"fmpy at 2 ms: {len(coarse)} rows, y = {y}, z = {z}")
        failed += 1
    # fmpy's default interval (stop time / 100 = 0.1 s here) holds the measurement for 100
    # samples: the paper's gains do not tolerate that and the controller diverges. The FMU
    # returns fmi2Discard naming the divergence (fmpy's SSP runner raises it).
    messages = []
    try:
        simulate_ssp(ssp, stop_time=stop)
        print("fmpy defaults: the loop did not diverge")
        failed += 1
    except Exception as e:  # fmpy.fmi1.FMICallException
        text = str(e)
        if "discard" in text:
            print(f"fmpy simulate_ssp with its defaults (0.1 s): {text}")
            passed += 1
        else:
            print(f"fmpy defaults failed otherwise: {text}")
            failed += 1
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

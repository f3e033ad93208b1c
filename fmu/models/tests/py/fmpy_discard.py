"""A diverging plant in fmpy's own master (`fmpy.simulate_fmu`), with its default settings.

fmpy's co-simulation loop treats fmi2Discard from fmi2DoStep as FMI 2.0 §4.2.3 says: it asks
fmi2GetBooleanStatus(fmi2Terminated) and, if true, records the outputs at
fmi2GetRealStatus(fmi2LastSuccessfulTime) and stops. This script runs the plant with a tiny
roll inertia and a constant roll torque (roll runs away within a second), checks that the run
ends early instead of raising, and prints the time it stopped at and the final state.

usage: fmpy_discard.py PLANT_FMU
"""

import math
import sys

from fmpy import simulate_fmu

STATE = ["x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r"]


def main():
    plant = sys.argv[1]
    messages = []

    def logger(_env, _name, status, _category, message):
        messages.append((status, message.decode("utf-8", "replace")))

    result = simulate_fmu(
        plant,
        stop_time=1.0,
        start_values={"plant.ix": 1e-6, "U1": 17.64, "U2": 0.1},
        output=STATE,
        logger=logger,
    )
    last = result[-1]
    t = float(last["time"])
    if not 0.0 < t < 1.0:
        sys.exit(f"the run did not stop early: last time {t}")
    if not all(math.isfinite(float(last[n])) for n in STATE):
        sys.exit(f"non-finite outputs at the end: {last}")
    discards = [m for s, m in messages if s == 2]
    if not any("the plant diverged" in m and "asks to terminate" in m for m in discards):
        sys.exit(f"no discard message explaining why: {messages}")
    print(f"stopped at t = {t!r} after {len(result)} rows")
    print("state " + " ".join(f"{n}={float(last[n])!r}" for n in STATE))
    print("discard message: " + discards[0])


if __name__ == "__main__":
    main()

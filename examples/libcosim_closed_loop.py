"""Connect amsim_plant.fmu and amsim_controller.fmu in libcosim (libcosimpy) and print the
contact force.

    cargo xtask fmu && bash scripts/python-env.sh
    .venv/bin/python examples/libcosim_closed_loop.py [--fmus target/fmu] [--controller cngftsm]

libcosim's fixed-step algorithm is Jacobi: all slaves step, then every connection is
transferred. The controller therefore sees the plant state one sample (1 ms) late; the run is
bit-identical to the in-process loop with one sample of measurement delay (see docs/fmu.md),
not to `amsim simulate`.
"""

import argparse
import os

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

STATE = ["x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmus", default="target/fmu")
    ap.add_argument("--controller", default="cngftsm")
    ap.add_argument("--stop", type=float, default=50.0)
    a = ap.parse_args()
    log_output_level(CosimLogLevel.WARNING)

    ex = CosimExecution.from_step_size(step_size=1_000_000)  # 1 ms in ns
    plant = ex.add_local_slave(CosimLocalSlave(fmu_path=os.path.join(a.fmus, "amsim_plant.fmu"), instance_name="plant"))
    ctl = ex.add_local_slave(
        CosimLocalSlave(fmu_path=os.path.join(a.fmus, "amsim_controller.fmu"), instance_name="controller")
    )
    pv = {v.name.decode(): v.reference for v in ex.slave_variables(plant)}
    cv = {v.name.decode(): v.reference for v in ex.slave_variables(ctl)}
    ex.string_initial_value(ctl, cv["controller"], a.controller)
    # The measured state and the board sensor's reading (F_meas: 0 without a wall; the
    # controller uses it with options.force_feedback = measured).
    for n in STATE + ["F_meas"]:
        assert ex.connect_real_variables(plant, pv[n], ctl, cv[n]) == 0
    for n in ["U1", "U2", "U3", "U4"]:
        assert ex.connect_real_variables(ctl, cv[n], plant, pv[n]) == 0
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)

    for second in range(1, int(a.stop) + 1):
        ex.simulate_until(target_time=second * 1_000_000_000)
        if second % 5 == 0:
            f = obs.last_real_values(plant, [pv["F"]])[0]
            fd = obs.last_real_values(ctl, [cv["F_d"]])[0]
            y, z = obs.last_real_values(plant, [pv["y"], pv["z"]])
            print(f"t = {second:2d} s  F = {f:8.4f} N  F_d = {fd:.3f} N  y = {y:.4f} m  z = {z:.4f} m")


if __name__ == "__main__":
    main()

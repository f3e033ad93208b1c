"""A small PD controller for amsim's quadrotor, exported with pythonfmu (a third-party FMI 2.0
exporter) by tests/fmu_import.rs to check that `amsim simulate --controller-fmu` flies an FMU
that amsim did not build.

Position PD -> desired accelerations -> thrust and desired angles; attitude PD -> torques.
The outputs are computed when read (getters), from the inputs as set: direct feedthrough, as
amsim's master expects (measure -> set -> read -> step)."""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

STATE = ["x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r"]
REFS = ["x_d", "y_d", "z_d", "psi_d"]
M, G, IX, IY, IZ, L = 1.8, 9.8, 0.1535, 0.1535, 0.307, 0.25


class PdController(Fmi2Slave):
    author = "amsim tests"
    description = "PD position and attitude law"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name in STATE + REFS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        self.kp_pos = 4.0
        self.kd_pos = 4.0
        self.kp_att = 100.0
        self.kd_att = 20.0
        for name in ["kp_pos", "kd_pos", "kp_att", "kd_att"]:
            self.register_variable(
                Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable)
            )
        for i in range(4):
            self.register_variable(
                Real("U%d" % (i + 1), causality=Fmi2Causality.output,
                     getter=(lambda i=i: self.command()[i]))
            )

    def command(self):
        ax = self.kp_pos * (self.x_d - self.x) - self.kd_pos * self.vx
        ay = self.kp_pos * (self.y_d - self.y) - self.kd_pos * self.vy
        az = self.kp_pos * (self.z_d - self.z) - self.kd_pos * self.vz
        theta_d = max(-0.8, min(0.8, ax / G))
        phi_d = max(-0.8, min(0.8, -ay / G))
        u1 = M * (G + az) / (math.cos(self.phi) * math.cos(self.theta))
        u2 = IX / L * (self.kp_att * (phi_d - self.phi) - self.kd_att * self.p)
        u3 = IY / L * (self.kp_att * (theta_d - self.theta) - self.kd_att * self.q)
        u4 = IZ / L * (self.kp_att * (self.psi_d - self.psi) - self.kd_att * self.r)
        return [u1, u2, u3, u4]

    def do_step(self, current_time, step_size):
        return True

"""FMU slave of the joint encoders (model.py). The encoder's datasheet figures
(SYSTEM_PARAMETERS) come from the scenario's [system] table; their start values
describe no encoder (16 bits, no bias, no jitter), so that the FMU steps standalone."""
from proxops.units.common.fmu_slave import Param, UnitSlave
from proxops.units.encoders.model import N_JOINTS, EncoderParams, JointEncoders

SYSTEM_PARAMETERS = ("counts_per_rev", "bias_sigma_rad", "noise_sigma_rad")


class EncodersSlave(UnitSlave):
    slot = "encoders"
    parameters = [
        Param("counts_per_rev", 2 ** 16, type="Integer", min=2, description="counts per joint revolution"),
        Param("bias_rad", [0.0] * N_JOINTS, unit="rad", description="constant bias per joint (set explicitly)"),
        Param("bias_sigma_rad", 0.0, unit="rad", min=0.0,
              description="1-sigma random constant bias per joint, drawn once and added to bias_rad"),
        Param("noise_sigma_rad", 0.0, unit="rad", min=0.0,
              description="1-sigma read-head jitter, white per reading, added before quantisation"),
        Param("rate_filter_tau_s", 0.0, unit="s", min=0.0,
              description="time constant of a first-order low-pass on the differenced rate (0: none)"),
        Param("seed", 0, type="Integer", description="seed of the random bias and jitter"),
        Param("motor_side", False, type="Boolean",
              description="false: on the joint output, reads q; true: on the motor shaft, reads q_motor "
                          "(counts, jitter and bias per motor revolution)"),
        Param("gear_ratio", 1.0, unit="1", min=1e-9, description="motor turns per joint turn (motor side)"),
    ]

    def setup(self, p):
        self.model = JointEncoders(EncoderParams(counts_per_rev=p.counts_per_rev, bias_rad=tuple(p.bias_rad),
                                                 bias_sigma_rad=p.bias_sigma_rad, noise_sigma_rad=p.noise_sigma_rad,
                                                 rate_filter_tau_s=p.rate_filter_tau_s,
                                                 seed=p.seed, motor_side=bool(p.motor_side),
                                                 gear_ratio=p.gear_ratio))

    def _angle(self, u):
        return u["q_motor"] if self.model.p.motor_side else u["q"]

    def initial(self, t, u):
        return self.model.initial(self._angle(u))

    def step(self, t, dt, u):
        return self.model.step(t, dt, self._angle(u))

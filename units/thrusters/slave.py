"""FMU slave of the thruster assembly: ports from the thrusters contract, the model
in model.py. The spacecraft's thrust, specific impulse and bus come from the
scenario's [system] table (README.md, Parameters); their start values describe no
spacecraft (a 1 N, 1 s thruster on a 1 m cube), so that the FMU steps standalone."""

from proxops.units.common.fmu_slave import Param, Port, UnitSlave
from proxops.units.thrusters.model import PWPFParams, ThrusterAssembly, ThrusterParams

# the spacecraft data: every scenario (and error-budget run) sets these from its [system] table
SYSTEM_PARAMETERS = ("thrust_N", "Isp_s", "bus_size")


def params_from_parameters(p) -> ThrusterParams:
    """The model's parameters from the FMU's (an object with one attribute per parameter)."""
    return ThrusterParams(
        bus_size_m=tuple(p.bus_size), r_com_C=tuple(p.r_com_C), thrust_N=p.thrust_N, isp_s=p.Isp_s,
        open_delay_s=p.valve_open_delay_s, close_delay_s=p.valve_close_delay_s, tick_s=p.tick_s,
        thrust_error_sigma=p.thrust_error_sigma, misalignment_sigma_rad=p.misalignment_sigma_rad,
        failed_thruster=p.failed_thruster, failure_known=p.failure_known, seed=p.seed,
        pwpf=PWPFParams(gain=p.pwpf_gain, time_constant_s=p.pwpf_time_constant_s, u_on=p.pwpf_u_on,
                        u_off=p.pwpf_u_off, min_on_time_s=p.min_on_time_s))


class ThrustersSlave(UnitSlave):
    slot = "thrusters"
    parameters = [
        Param("thrust_N", 1.0, unit="N", min=1e-9,
              description="nominal thrust of one thruster (system.thrusters.thrust_N)"),
        Param("Isp_s", 1.0, unit="s", min=1e-3, description="specific impulse (system.thrusters.Isp_s)"),
        Param("bus_size", [1.0, 1.0, 1.0], unit="m", min=1e-6,
              description="bus box edge lengths along x, y, z of C, thrusters at its corners "
                          "(system.chaser.bus_dim_m)"),
        Param("r_com_C", [0.0, 0.0, 0.0], unit="m",
              description="nominal bus centre of mass in C; torques are taken about it"),
        Param("valve_open_delay_s", 0.010, unit="s", min=0.0, description="valve opening delay"),
        Param("valve_close_delay_s", 0.010, unit="s", min=0.0, description="valve closing delay"),
        Param("min_on_time_s", 0.020, unit="s", min=0.0, description="minimum valve-open command"),
        Param("pwpf_gain", 10.0, unit="1", min=1e-9, description="PWPF prefilter gain Km"),
        Param("pwpf_time_constant_s", 0.2, unit="s", min=1e-9, description="PWPF prefilter time constant Tm"),
        Param("pwpf_u_on", 0.25, unit="1", min=0.0, description="PWPF Schmitt trigger on level"),
        Param("pwpf_u_off", 0.15, unit="1", min=0.0, description="PWPF Schmitt trigger off level"),
        Param("tick_s", 0.001, unit="s", min=1e-6, description="internal clock of modulator and valves"),
        Param("thrust_error_sigma", 0.02, unit="1", min=0.0,
              description="1-sigma relative thrust magnitude error, drawn per thruster from the seed"),
        Param("misalignment_sigma_rad", 0.0044, unit="rad", min=0.0,
              description="1-sigma thrust direction error per axis, drawn per thruster from the seed"),
        Param("failed_thruster", 0, type="Integer", min=0, max=24,
              description="index 1..24 of a thruster stuck closed (0: none); see README for the numbering"),
        Param("failure_known", False, description="the allocation knows the failed thruster and avoids it"),
        Param("seed", 0, type="Integer", description="seed of the thrust magnitude/direction errors"),
    ]
    extra_outputs = [
        Port("thrust_level", causality="output", type="Real", size=24, unit="N",
             description="allocated (pre-modulation) thrust level of each thruster"),
    ]

    def setup(self, p):
        self.params = params_from_parameters(p)
        self.model = ThrusterAssembly(self.params)  # checks the parameters now

    def initial(self, t, u):
        self.model = ThrusterAssembly(self.params, t0_s=t)
        self.model.command(u["F_cmd_C"], u["tau_cmd_C"])
        return {**self.model.idle_outputs(), "saturated": self.model.saturated,
                "thrust_level": self.model.levels_N}

    def step(self, t, dt, u):
        out = self.model.step(t, dt, u["F_cmd_C"], u["tau_cmd_C"])
        return {**out, "thrust_level": self.model.levels_N}

"""FMU slave of the reaction-wheel assembly (model.py). The spacecraft's wheel torque,
momentum and inertia come from the scenario's [system.wheels] table (README.md,
Parameters); their start values describe no spacecraft (a 1 N m, 1 N m s wheel of
1 kg m2), so that the FMU steps standalone.
tau_rw_C is the torque ON THE BUS; h_rw_C the wheels' momentum relative to the bus."""
import numpy as np

from proxops.units.common.fmu_slave import Param, UnitSlave
from proxops.units.reaction_wheels.model import ReactionWheelAssembly, WheelParams

_D = WheelParams(torque_max_Nm=1.0, momentum_max_Nms=1.0, inertia_kgm2=1.0)
# the spacecraft data: every scenario (and error-budget run) sets these from its [system] table
SYSTEM_PARAMETERS = ("torque_max_Nm", "momentum_max_Nms", "wheel_inertia_kgm2")


def params_from_parameters(p) -> WheelParams:
    """The model's parameters from the FMU's (an object with one attribute per parameter)."""
    return WheelParams(
        torque_max_Nm=p.torque_max_Nm, momentum_max_Nms=p.momentum_max_Nms, inertia_kgm2=p.wheel_inertia_kgm2,
        motor_time_constant_s=p.motor_time_constant_s, coulomb_friction_Nm=p.coulomb_friction_Nm,
        viscous_friction_Nms=p.viscous_friction_Nms, elevation_rad=p.pyramid_elevation_rad,
        tick_s=p.tick_s, wheel_speed0_rad_s=tuple(p.wheel_speed0))


class ReactionWheelsSlave(UnitSlave):
    slot = "reaction_wheels"
    parameters = [
        Param("torque_max_Nm", _D.torque_max_Nm, unit="N.m", min=1e-9,
              description="motor torque limit of one wheel (system.wheels.torque_max_Nm)"),
        Param("momentum_max_Nms", _D.momentum_max_Nms, unit="N.m.s", min=1e-9,
              description="momentum capacity of one wheel, speed limit = this / inertia "
                          "(system.wheels.momentum_max_Nms)"),
        Param("wheel_inertia_kgm2", _D.inertia_kgm2, unit="kg.m2", min=1e-9,
              description="wheel spin-axis inertia (system.wheels.wheel_inertia_kgm2)"),
        Param("motor_time_constant_s", _D.motor_time_constant_s, unit="s", min=1e-9,
              description="first-order motor torque lag"),
        Param("coulomb_friction_Nm", _D.coulomb_friction_Nm, unit="N.m", min=0.0, description="Coulomb friction torque"),
        Param("viscous_friction_Nms", 1.0e-6, unit="N.m.s", min=0.0,
              description="viscous friction coefficient (N m per rad/s)"),
        Param("pyramid_elevation_rad", float(np.arcsin(1.0 / np.sqrt(3.0))), unit="rad",
              description="elevation of each wheel axis above the C x-y plane (azimuths 45/135/225/315 deg)"),
        Param("wheel_speed0", [0.0, 0.0, 0.0, 0.0], unit="rad/s", description="initial wheel speeds"),
        Param("tick_s", 0.001, unit="s", min=1e-6, description="internal integration step"),
    ]

    def setup(self, p):
        self.params = params_from_parameters(p)
        ReactionWheelAssembly(self.params)  # checks the parameters now

    def initial(self, t, u):
        self.model = ReactionWheelAssembly(self.params, t0_s=t)
        return self.model.idle_outputs()

    def step(self, t, dt, u):
        return self.model.step(t, dt, u["tau_rw_cmd_C"])

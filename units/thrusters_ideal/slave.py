"""Ideal thrusters: the bus receives exactly the commanded force and torque.

The command set before ``doStep(t, dt)`` is held over the step, so the mean
force and torque over the step equal it (``F_C = F_cmd_C``, ``tau_C =
tau_cmd_C``); nothing saturates and no individual thruster is modelled
(``thruster_on`` is omitted, the contract allows it).

Propellant: a thruster of specific impulse Isp delivering thrust T consumes
T / (Isp g0). An ideal allocation has to produce the force with thrust at
least |F| and a torque tau with couples of arm ``torque_arm_m``, i.e. thrust
|tau| / arm, so the unit charges (|F| + |tau| / arm) / (Isp g0) kg/s: the
propellant a perfect, fuel-minimal RCS would use (real allocations use more).
"""

import numpy as np

from proxops.units.common.fmu_slave import Param, UnitSlave

G0_M_S2 = 9.80665   # standard gravity, defines Isp in seconds
# the spacecraft data: every scenario (and error-budget run) sets these from its [system] table
SYSTEM_PARAMETERS = ("Isp_s", "torque_arm_m")


class ThrustersIdealSlave(UnitSlave):
    slot = "thrusters"
    omit_ports = ("thruster_on",)
    parameters = [
        # the spacecraft's, from the scenario's [system]; the start values describe none
        Param("Isp_s", 1.0, unit="s", min=1e-3,
              description="specific impulse of the thrusters (system.thrusters.Isp_s)"),
        Param("torque_arm_m", 1.0, unit="m", min=1e-6,
              description="moment arm of the thruster couples (system.thrusters.torque_arm_m)"),
        Param("m_prop_used_0", 0.0, unit="kg", min=0.0,
              description="propellant already used at the start"),
    ]

    def setup(self, p):
        self.m_prop_used = p.m_prop_used_0

    def initial(self, t, u):
        return self.deliver(u)

    def step(self, t, dt, u):
        self.m_prop_used += self.mass_flow_kg_s(u["F_cmd_C"], u["tau_cmd_C"]) * dt
        return self.deliver(u)

    def mass_flow_kg_s(self, F_cmd_C, tau_cmd_C) -> float:
        thrust_N = float(np.linalg.norm(F_cmd_C)) + float(np.linalg.norm(tau_cmd_C)) / self.p.torque_arm_m
        return thrust_N / (self.p.Isp_s * G0_M_S2)

    def deliver(self, u):
        return {"F_C": u["F_cmd_C"], "tau_C": u["tau_cmd_C"],
                "m_prop_used": self.m_prop_used, "saturated": False}

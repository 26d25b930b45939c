"""FMU slave of the seven joint drives (model.py); same parameters for every joint.
The motor's hardware (SYSTEM_PARAMETERS) comes from the scenario's [system] table."""
from proxops.units.common.fmu_slave import Param, Port, UnitSlave
from proxops.units.joint_motors.model import JointMotorDrives, MotorParams

SYSTEM_PARAMETERS = ("resistance_ohm", "inductance_H", "torque_constant_Nm_A", "back_emf_V_s_rad", "gear_ratio",
                     "bus_voltage_V", "torque_max_Nm", "kp_V_A", "ki_V_As")


class JointMotorsSlave(UnitSlave):
    slot = "joint_motors"
    parameters = [
        # the motor's hardware and its current-loop gains (SYSTEM_PARAMETERS): the
        # scenario's [system]; the start values describe no motor (1 ohm, 1 mH,
        # 1 N m/A, no back-EMF, direct drive, 100 V, 100 N m) and a loop for that
        # winding (ki/kp = R/L cancels its pole: a first-order loop of L/kp = 10 ms),
        # so that the FMU steps standalone
        Param("resistance_ohm", 1.0, unit="Ohm", min=1e-9, description="winding resistance"),
        Param("inductance_H", 1.0e-3, unit="H", min=1e-12, description="winding inductance"),
        Param("torque_constant_Nm_A", 1.0, unit="N.m/A", min=1e-12, description="motor torque constant kt"),
        Param("back_emf_V_s_rad", 0.0, unit="V.s/rad", min=0.0, description="back-EMF constant ke"),
        Param("gear_ratio", 1.0, unit="1", min=1e-9, description="motor turns per joint turn"),
        Param("bus_voltage_V", 100.0, unit="V", min=1e-9, description="drive supply voltage (PID output limit)"),
        Param("torque_max_Nm", 100.0, unit="N.m", min=1e-9, description="joint torque limit"),
        Param("loop_rate_Hz", 1000.0, unit="Hz", min=1e-3, description="rate of the digital current loop"),
        Param("kp_V_A", 0.1, unit="V/A", min=0.0, description="proportional gain on the current error"),
        Param("ki_V_As", 100.0, unit="V/A.s", min=0.0, description="integral gain"),
        Param("kd_V_s_A", 0.0, unit="V.s/A", min=0.0, description="derivative gain"),
        Param("compute_delay_ticks", 1, type="Integer", min=0, max=1,
              description="loop periods between sampling the current and applying the voltage"),
        Param("emf_feedforward", True, type="Boolean",
              description="add the back-EMF ke N qd to the PID voltage (rate from the qd input)"),
        Param("position_loop", False, type="Boolean",
              description="close a PID on q_motor/qd input against q_ref/qd_ref around the current loop, "
                          "tau_q_cmd its feed-forward (README.md)"),
        Param("kp_pos_Nm_rad", 0.0, unit="N.m/rad", min=0.0, description="position loop: proportional gain"),
        Param("kd_pos_Nm_s_rad", 0.0, unit="N.m.s/rad", min=0.0, description="position loop: rate gain"),
        Param("ki_pos_Nm_rad_s", 0.0, unit="N.m/rad.s", min=0.0, description="position loop: integral gain"),
    ]
    extra_outputs = [
        Port("motor_current", causality="output", type="Real", size=7, unit="A",
             description="winding current at the end of the step"),
    ]

    def setup(self, p):
        self.params = MotorParams(
            resistance_ohm=p.resistance_ohm, inductance_H=p.inductance_H,
            torque_constant_Nm_A=p.torque_constant_Nm_A, back_emf_V_s_rad=p.back_emf_V_s_rad,
            gear_ratio=p.gear_ratio, bus_voltage_V=p.bus_voltage_V, torque_max_Nm=p.torque_max_Nm,
            loop_rate_Hz=p.loop_rate_Hz, kp_V_A=p.kp_V_A, ki_V_As=p.ki_V_As, kd_V_s_A=p.kd_V_s_A,
            compute_delay_ticks=p.compute_delay_ticks,
            emf_feedforward=bool(p.emf_feedforward), position_loop=bool(p.position_loop),
            kp_pos_Nm_rad=p.kp_pos_Nm_rad, kd_pos_Nm_s_rad=p.kd_pos_Nm_s_rad,
            ki_pos_Nm_rad_s=p.ki_pos_Nm_rad_s)
        JointMotorDrives(self.params)  # checks the parameters now

    def initial(self, t, u):
        self.model = JointMotorDrives(self.params, t0_s=t)
        return {**self.model.idle_outputs(), "motor_current": self.model.current_A}

    def step(self, t, dt, u):
        out = self.model.step(t, dt, u["tau_q_cmd"], u["qd"], u["q_motor"], u["q_ref"], u["qd_ref"],
                              u["ref_valid"])
        return {**out, "motor_current": self.model.current_A}

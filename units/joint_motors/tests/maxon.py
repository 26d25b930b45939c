"""The motor the unit's model tests drive: the maxon EC 45 flat 70 W, 36 V winding
of README.md ("Parameters and their source": catalogue lines 10-13 and 5-6)
behind a 100:1 gear, with the paper's 10 N m limit (§2.2) on a 28 V bus. The unit
holds no motor and no gains; these gains were tuned on this winding."""
import numpy as np

from proxops.units.joint_motors.model import MotorParams

EC45_FLAT = dict(resistance_ohm=1.56, inductance_H=0.601e-3, torque_constant_Nm_A=0.057,
                 back_emf_V_s_rad=60.0 / (2.0 * np.pi * 167.0),   # speed constant 167 rpm/V
                 gear_ratio=100.0, bus_voltage_V=28.0, torque_max_Nm=10.0,
                 kp_V_A=0.18, ki_V_As=676.0)   # the gains README.md tuned on this winding


def motor(**changes) -> MotorParams:
    return MotorParams(**{**EC45_FLAT, **changes})

"""A control law written as a partner would write one: pythonfmu3 (FMI 3.0), Float64
array ports, its own names, degrees and kilonewtons, and no proxops code.

It speaks the control slot's contract (units/control/contract.toml) through a
mapping file: the chaser's estimates and the guidance's references in, actuator
commands out; it reads none of the optional target and grasp estimates, the
end-effector references or the phase (the master drops those connections).

The law, in the frames the contract uses:
* base position: PD on the guidance position/velocity reference with its
  acceleration as feedforward, F = m (a_ref + Kp e_r + Kd e_v), in O rotated into C;
* base attitude, on the wheels: PD on the attitude error of q_O_C against its
  reference and on the rate error, tau = I (Kp 2 vec(q_ref^-1 q) ... );
* joints, before the capture: PD around the guidance joint trajectory with its
  acceleration as feedforward, scaled by a constant diagonal joint inertia
  (computed torque with a diagonal model):
  tau_q = M_jj (qdd_ref + Kp (q_ref - q) + Kd (qd_ref - qd));
* joints, after the capture (from ``T_HOLD_S``, the mission's switch to post-
  capture: grasp at 20 s plus 0.5 s of capture): computed torque with the
  stack's constant joint-space inertia and the paper's phase-B gains (Table 9,
  SC2, joint 1's for every joint),
  tau_q = M_B (qdd_ref + Kp_B (q_ref - q) + Kd_B (qd_ref - qd)). The full
  7 x 7 matrix, not its diagonal: with the target on the gripper the joints are
  strongly coupled (a diagonal model leaves the stack's slow modes almost
  undamped, and with Table 9's rate gains drives its internal twisting mode
  unstable). One gain pair for all joints keeps the stiffness M_B Kp_B and the
  damping M_B Kd_B symmetric, a passive PD whatever the model's error (without
  the bus coupling a full model would cancel); with Table 9's per-joint gains
  the stack diverged a few seconds into phase B;
* joint torques clipped to the drives' 10 N m.
M_jj are the diagonal of the free-floating arm's joint-space inertia at the SC2
start pose (the chaser's base coupling included), M_B the free-floating stack's
(chaser, arm and target held in the gripper) at the SC2 capture pose, both
computed once with pinocchio from this project's SC2 bodies; a partner would
take them from its own model. The law is switched by time, not by the
guidance's phase: the slot's phase port is an Integer, and the CasADi twin of
this law (casadi_ctl.py) can take Float64 ports only.
"""
import numpy as np
from pythonfmu3 import Dimension, Fmi3Causality, Fmi3Slave, Fmi3Variability, Float64
from pythonfmu3.unit import Unit

DEG = np.pi / 180.0
MASS_KG = 392.0                                    # SC2 chaser with its arm
INERTIA_KGM2 = np.array([200.0, 220.0, 160.0])     # bus principal moments (as the slot's check)
JOINT_INERTIA_KGM2 = np.array([2.2188, 4.1638, 1.6058, 4.8563, 0.1849, 0.1971, 0.0025])
BASE_WN = 1.0        # rad/s, position loop
ATT_WN = 1.0         # rad/s, attitude loop
JOINT_WN = 8.0       # rad/s, joint loops (Kd dt = 0.16 at 100 Hz)
JOINT_KD = None      # N.m.s/rad for every joint instead of 2 wn M_jj (tests: a stiff variant)
JOINT_TAU_MAX = 10.0  # N.m: the drives' limit (the scenario's motor requirement)
T_HOLD_S = 20.5      # s: post-capture from here (t_grasp 20 s + 0.5 s capture)
# the free-floating stack's joint-space inertia at the capture pose (kg m2)
STACK_INERTIA_KGM2 = np.array([
    [49.0291, 0.000636333, 17.3986, 0.00123165, 46.7612, 0.000723633, 26.9911],
    [0.000636333, 77.3562, 5.10938e-05, 66.0009, -0.000542167, 35.4831, -0.000511443],
    [17.3986, 5.10938e-05, 64.3898, -0.000580782, 32.3539, -0.000532945, -9.89456],
    [0.00123165, 66.0009, -0.000580782, 121.13, -0.000165281, 94.9468, -2.92297e-06],
    [46.7612, -0.000542167, 32.3539, -0.000165281, 60.0469, -0.000160363, 38.1598],
    [0.000723633, 35.4831, -0.000532945, 94.9468, -0.000160363, 87.5245, -1.64487e-05],
    [26.9911, -0.000511443, -9.89456, -2.92297e-06, 38.1598, -1.64487e-05, 50.6254]])
KP_JOINT_B = 0.46    # 1/s2, Table 9's phase-B joint 1 gains for every joint
KD_JOINT_B = 12.69   # 1/s

INPUTS = [  # (name, length, unit)
    ("chaser_pos", 3, "m"), ("chaser_vel", 3, "m/s"), ("chaser_att", 4, "1"), ("chaser_rate", 3, "deg/s"),
    ("joint_pos", 7, "deg"), ("joint_rate", 7, "deg/s"),
    ("base_pos_ref", 3, "m"), ("base_vel_ref", 3, "m/s"), ("base_acc_ref", 3, "m/s2"),
    ("base_att_ref", 4, "1"), ("base_rate_ref", 3, "deg/s"),
    ("joint_pos_ref", 7, "deg"), ("joint_rate_ref", 7, "deg/s"), ("joint_acc_ref", 7, "deg/s2"),
]
OUTPUTS = [
    ("force_cmd", 3, "kN"), ("thr_torque_cmd", 3, "N.m"), ("rw_torque_cmd", 3, "N.m"),
    ("joint_torque_cmd", 7, "N.m"),
]


def _rotate_inv(q, v):
    """v (in O) expressed in the body frame of the scalar-first quaternion q (body -> O)."""
    w, x, y, z = q
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    return r.T @ v


def _conj_mul(q0, q):
    """Scalar-first quaternion conj(q0) * q: the rotation from q0 to q."""
    w0, v0 = q0[0], -np.asarray(q0[1:])
    w, v = q[0], np.asarray(q[1:])
    return np.concatenate([[w0 * w - v0 @ v], w0 * v + w * v0 + np.cross(v0, v)])


class foreign_ctl3(Fmi3Slave):
    author = "a partner"
    description = "PD base + diagonal computed-torque joints, FMI 3.0 arrays, own names, deg and kN"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.register_units([Unit("m", m=1), Unit("m/s", m=1, s=-1), Unit("m/s2", m=1, s=-2),
                             Unit("1"), Unit("deg", rad=1, factor=DEG),
                             Unit("deg/s", rad=1, s=-1, factor=DEG),
                             Unit("deg/s2", rad=1, s=-2, factor=DEG),
                             Unit("kN", kg=1, m=1, s=-2, factor=1000.0),
                             Unit("N.m", kg=1, m=2, s=-2)])
        self.time = 0.0
        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous))
        for name, n, unit in INPUTS:
            start = np.array([1.0, 0, 0, 0]) if n == 4 else np.zeros(n)
            setattr(self, name, start.copy())
            self.register_variable(Float64(name, causality=Fmi3Causality.input, start=start,
                                           variability=Fmi3Variability.continuous,
                                           dimensions=[Dimension(start=str(n))], unit=unit))
        for name, n, unit in OUTPUTS:
            setattr(self, name, np.zeros(n))
            self.register_variable(Float64(name, causality=Fmi3Causality.output,
                                           variability=Fmi3Variability.continuous,
                                           dimensions=[Dimension(start=str(n))], unit=unit))

    def exit_initialization_mode(self):
        self._law(self.time)   # commands from t = 0 on

    def do_step(self, current_time, step_size):
        self._law(current_time + step_size)   # the commands valid at the step's end
        return True

    def _law(self, t):
        # base position, in O, then into C (kN out)
        e_r = np.asarray(self.base_pos_ref) - self.chaser_pos
        e_v = np.asarray(self.base_vel_ref) - self.chaser_vel
        accel_O = np.asarray(self.base_acc_ref) + BASE_WN ** 2 * e_r + 2.0 * BASE_WN * e_v
        self.force_cmd = _rotate_inv(self.chaser_att, MASS_KG * accel_O) / 1000.0
        # base attitude on the wheels: error rotation from the estimate to the reference, in C
        dq = _conj_mul(self.chaser_att, self.base_att_ref)
        if dq[0] < 0:
            dq = -dq
        e_w = (np.asarray(self.base_rate_ref) - self.chaser_rate) * DEG
        self.rw_torque_cmd = INERTIA_KGM2 * (ATT_WN ** 2 * 2.0 * dq[1:] + 2.0 * ATT_WN * e_w)
        self.thr_torque_cmd = np.zeros(3)
        # joints: computed torque around the guidance trajectory, diagonal model
        # before the capture, the stack's full one after
        e_q = (np.asarray(self.joint_pos_ref) - self.joint_pos) * DEG
        e_qd = (np.asarray(self.joint_rate_ref) - self.joint_rate) * DEG
        qdd_ref = np.asarray(self.joint_acc_ref) * DEG
        if t >= T_HOLD_S:
            tau = STACK_INERTIA_KGM2 @ (qdd_ref + KP_JOINT_B * e_q + KD_JOINT_B * e_qd)
        else:
            kd = 2.0 * JOINT_WN * JOINT_INERTIA_KGM2 if JOINT_KD is None else np.full(7, JOINT_KD)
            tau = JOINT_INERTIA_KGM2 * (qdd_ref + JOINT_WN ** 2 * e_q) + kd * e_qd
        self.joint_torque_cmd = np.clip(tau, -JOINT_TAU_MAX, JOINT_TAU_MAX)

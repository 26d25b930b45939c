"""A guidance written as a partner would write one: pythonfmu3 (FMI 3.0), Float64
array ports, its own names, degrees, and no proxops code.

It speaks the guidance slot's contract (units/guidance/contract.toml) through a
mapping file: the navigation estimates in; bus, end-effector and joint
references, the mission stage and the gripper command out. It reads none of
the slot's optional inputs (the grasping point's velocity and rate: it predicts
the handle's motion from the target's own estimate instead).

What it does, more simply than the project's guidance:
* the bus is held where it was at the start and, after capture, where it was at
  the switch (zero rate and acceleration);
* the end-effector reference moves from its start pose to a pre-grasp pose
  ``STANDOFF_M`` in front of the handle (t_start -> t_point, a 5th-order blend
  s(t) re-aimed at the handle's current estimate every step), then along the
  handle's approach axis onto it (t_point -> t_grasp), and follows the handle
  through the capture; its velocity is the blend's derivative plus the handle's
  motion from the target's rate estimate;
* joint references by damped least-squares closed-loop inverse kinematics on
  its own joints (geometric Jacobian of its own arm model, the bus estimate as
  the base), joint accelerations by differencing its joint rates;
* stage 0 before t_grasp, 1 during the capture, 2 after; the gripper closes at
  t_grasp; after capture the joints are brought to a hold: the joint-rate
  references of the switch decay over ``HOLD_BLEND_S``,
  qd(s) = qd_sw exp(-s/T), q(s) = q_sw + T qd_sw (1 - exp(-s/T)), so the law
  is not asked to stop the captured stack in one step.

The arm model is the partner's copy of the SC2 arm (the same numbers as this
project's, written down here): SRS joints z-y-z-y-z-y-z, segment offsets along
each body's z, the arm base 0.65 m ahead of the bus centre with its z along x_C.
"""
import numpy as np
from pythonfmu3 import (Boolean, Dimension, Fmi3Causality, Fmi3Slave, Fmi3Variability, Float64,
                        Int32)
from pythonfmu3.unit import Unit

DEG = np.pi / 180.0
AXES = "zyzyzyz"
# z offset of each joint's frame in the previous body (J1 in the arm base), then E
OFFSETS_M = np.array([0.0, 0.19, 0.0, 0.8, 0.8, 0.0, 0.21, 0.16])
R_BASE_BUS_M = np.array([0.65, 0.0, 0.0])
Q_BUS_BASE = np.array([np.sqrt(0.5), 0.0, np.sqrt(0.5), 0.0])   # z of the arm base along x of the bus
STANDOFF_M = 0.1      # pre-grasp distance in front of the handle, along its approach axis
CLIK_GAIN = 4.0       # 1/s, pose error feedback of the inverse kinematics
CLIK_DAMPING = 0.02   # damped least squares
RATE_MAX = 0.5        # rad/s per joint reference
HOLD_BLEND_S = 2.0    # s, decay time of the joint-rate references after the switch

INPUTS = [  # (name, length, unit)
    ("bus_pos", 3, "m"), ("bus_vel", 3, "m/s"), ("bus_att", 4, "1"), ("bus_rate", 3, "deg/s"),
    ("tgt_pos", 3, "m"), ("tgt_vel", 3, "m/s"), ("tgt_att", 4, "1"), ("tgt_rate", 3, "deg/s"),
    ("handle_pos", 3, "m"), ("handle_att", 4, "1"),
    ("arm_angles", 7, "deg"), ("arm_rates", 7, "deg/s"),
]
OUTPUTS = [
    ("hold_pos", 3, "m"), ("hold_vel", 3, "m/s"), ("hold_acc", 3, "m/s2"), ("hold_att", 4, "1"),
    ("hold_rate", 3, "deg/s"), ("hold_angacc", 3, "deg/s2"),
    ("tool_pos", 3, "m"), ("tool_vel", 3, "m/s"), ("tool_att", 4, "1"), ("tool_rate", 3, "deg/s"),
    ("arm_angles_cmd", 7, "deg"), ("arm_rates_cmd", 7, "deg/s"), ("arm_accs_cmd", 7, "deg/s2"),
]
TIMES = [("go_time", 0.0, "arm starts"), ("point_time", 12.0, "at the pre-grasp pose"),
         ("grasp_time", 20.0, "on the handle; gripper closes"), ("capture_time", 0.5, "capture length")]


# --- quaternions, scalar first, q_A_B maps B to A -----------------------------
def qmul(a, b):
    w0, v0, w1, v1 = a[0], a[1:], b[0], b[1:]
    return np.concatenate([[w0 * w1 - v0 @ v1], w0 * v1 + w1 * v0 + np.cross(v0, v1)])


def qconj(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


def rot(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def qaxis(axis, angle):
    s = np.sin(0.5 * angle)
    return np.array([np.cos(0.5 * angle), 0.0, s if axis == "y" else 0.0, s if axis == "z" else 0.0])


def rotvec(q):
    """Rotation vector of the unit quaternion q (the shorter way round)."""
    q = q if q[0] >= 0 else -q
    s = np.linalg.norm(q[1:])
    return np.zeros(3) if s < 1e-15 else 2.0 * np.arctan2(s, q[0]) * q[1:] / s


def qexp(v):
    angle = np.linalg.norm(v)
    if angle < 1e-15:
        return np.array([1.0, 0.0, 0.0, 0.0])
    return np.concatenate([[np.cos(0.5 * angle)], np.sin(0.5 * angle) * v / angle])


def blend(t, t0, t1):
    """5th-order 0 -> 1 blend and its rate, zero rate and acceleration at both ends."""
    if t <= t0:
        return 0.0, 0.0
    if t >= t1:
        return 1.0, 0.0
    x, T = (t - t0) / (t1 - t0), t1 - t0
    return 10 * x ** 3 - 15 * x ** 4 + 6 * x ** 5, (30 * x ** 2 - 60 * x ** 3 + 30 * x ** 4) / T


# --- the partner's arm model -------------------------------------------------
def arm_frames(r_C_O, q_O_C, q):
    """Joint positions and axes, then the end-effector pose, all in O."""
    R = rot(q_O_C)
    r, qa = r_C_O + R @ R_BASE_BUS_M, qmul(q_O_C, Q_BUS_BASE)
    points, axes = [], []
    for k in range(7):
        if k:
            r = r + rot(qa) @ np.array([0.0, 0.0, OFFSETS_M[k]])
        qa = qmul(qa, qaxis(AXES[k], q[k]))
        points.append(r)
        axes.append(rot(qa)[:, 1 if AXES[k] == "y" else 2])
    r_E = r + rot(qa) @ np.array([0.0, 0.0, OFFSETS_M[7]])
    return points, axes, r_E, qa


def jacobian(points, axes, r_E):
    """Geometric Jacobian (linear over angular velocity of E, in O) for the joints."""
    return np.vstack([np.column_stack([np.cross(a, r_E - p) for a, p in zip(axes, points)]),
                      np.column_stack(axes)])


class foreign_guidance3(Fmi3Slave):
    author = "a partner"
    description = "blend-to-handle end-effector path, DLS inverse kinematics, bus hold; FMI 3.0, own names, deg"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.register_units([Unit("m", m=1), Unit("m/s", m=1, s=-1), Unit("m/s2", m=1, s=-2),
                             Unit("1"), Unit("s", s=1), Unit("deg", rad=1, factor=DEG),
                             Unit("deg/s", rad=1, s=-1, factor=DEG),
                             Unit("deg/s2", rad=1, s=-2, factor=DEG)])
        self.time = 0.0
        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous))
        for name, start, what in TIMES:
            setattr(self, name, start)
            self.register_variable(Float64(name, causality=Fmi3Causality.parameter, start=start,
                                           variability=Fmi3Variability.fixed, unit="s",
                                           description=what))
        for name, n, unit in INPUTS:
            start = np.array([1.0, 0, 0, 0]) if n == 4 else np.zeros(n)
            setattr(self, name, start.copy())
            self.register_variable(Float64(name, causality=Fmi3Causality.input, start=start,
                                           variability=Fmi3Variability.continuous,
                                           dimensions=[Dimension(start=str(n))], unit=unit))
        for name, n, unit in OUTPUTS:
            setattr(self, name, np.array([1.0, 0, 0, 0]) if n == 4 else np.zeros(n))
            self.register_variable(Float64(name, causality=Fmi3Causality.output,
                                           variability=Fmi3Variability.continuous,
                                           dimensions=[Dimension(start=str(n))], unit=unit))
        self.stage, self.close_gripper = 0, False
        self.register_variable(Int32("stage", causality=Fmi3Causality.output,
                                     variability=Fmi3Variability.discrete))
        self.register_variable(Boolean("close_gripper", causality=Fmi3Causality.output,
                                       variability=Fmi3Variability.discrete))
        self._started = False

    # --- FMI callbacks ------------------------------------------------------
    def exit_initialization_mode(self):
        self._start()
        self._publish(self.time)

    def do_step(self, current_time, step_size):
        if not self._started:
            self._start()
        if not self._started:
            return False        # still no estimates to start from
        t_next = current_time + step_size
        self._advance(t_next, step_size)
        self._publish(t_next)
        return True

    # --- the guidance -------------------------------------------------------
    def _start(self):
        """Hold the bus and the arm where the estimates put them (once there are any:
        a master may initialise the inputs in rounds, a zero quaternion first)."""
        if np.linalg.norm(self.bus_att) < 0.5:
            return
        self._started = True
        self._bus = (np.array(self.bus_pos, float), np.array(self.bus_att, float) / np.linalg.norm(self.bus_att))
        self._q = np.array(self.arm_angles, float) * DEG
        self._qd = np.zeros(7)
        self._qdd = np.zeros(7)
        _, _, r_E, q_E = arm_frames(*self._bus, self._q)
        self._ee0 = (r_E, q_E)
        self._ee = (r_E, q_E, np.zeros(3), np.zeros(3))
        self._held = False

    def _handle(self, t):
        """Handle pose now and its velocity from the target's motion (in O)."""
        r_G, q_G = np.array(self.handle_pos, float), np.array(self.handle_att, float)
        q_G = q_G / np.linalg.norm(q_G)
        q_T = np.array(self.tgt_att, float) / np.linalg.norm(self.tgt_att)
        w_T = rot(q_T) @ (np.array(self.tgt_rate, float) * DEG)
        v_G = np.array(self.tgt_vel, float) + np.cross(w_T, r_G - np.array(self.tgt_pos, float))
        return r_G, q_G, v_G, w_T

    def _ee_reference(self, t):
        """End-effector pose and twist reference at t (in O)."""
        r_G, q_G, v_G, w_G = self._handle(t)
        z_G = rot(q_G)[:, 2]
        s_a, ds_a = blend(t, self.go_time, self.point_time)
        s_b, ds_b = blend(t, self.point_time, self.grasp_time)
        d = STANDOFF_M * (1.0 - s_b)
        goal = r_G - d * z_G
        goal_v = v_G - d * np.cross(w_G, z_G) + STANDOFF_M * ds_b * z_G
        r0, q0 = self._ee0
        r = r0 + s_a * (goal - r0)
        v = ds_a * (goal - r0) + s_a * goal_v
        dq = rotvec(qmul(qconj(q0), q_G))          # in the start frame
        q = qmul(q0, qexp(s_a * dq))
        w = rot(q0) @ (ds_a * dq) + s_a * w_G
        return r, q, v, w

    def _advance(self, t, dt):
        stage = 0 if t < self.grasp_time else (1 if t < self.grasp_time + self.capture_time else 2)
        if stage == 2:
            if not self._held:      # the switch: hold the bus, bring the joints to a hold
                self._held = True
                self._bus = (np.array(self.bus_pos, float),
                             np.array(self.bus_att, float) / np.linalg.norm(self.bus_att))
                self._t_sw, self._q_sw, self._qd_sw = t, self._q.copy(), self._qd.copy()
            decay = np.exp(-(t - self._t_sw) / HOLD_BLEND_S)
            self._q = self._q_sw + HOLD_BLEND_S * self._qd_sw * (1.0 - decay)
            self._qd = self._qd_sw * decay
            self._qdd = -self._qd_sw * decay / HOLD_BLEND_S
            _, _, r_E, q_E = arm_frames(np.array(self.bus_pos, float), np.array(self.bus_att, float), self._q)
            self._ee = (r_E, q_E, np.zeros(3), np.zeros(3))
        elif t > self.go_time:
            r, q, v, w = self._ee_reference(t)
            # inverse kinematics on the reference joints, the bus where it is estimated
            points, axes, r_E, q_E = arm_frames(np.array(self.bus_pos, float),
                                                np.array(self.bus_att, float), self._q)
            err = np.concatenate([r - r_E, rotvec(qmul(q, qconj(q_E)))])
            J = jacobian(points, axes, r_E)
            twist = np.concatenate([v, w]) + CLIK_GAIN * err
            qd = J.T @ np.linalg.solve(J @ J.T + CLIK_DAMPING ** 2 * np.eye(6), twist)
            qd = np.clip(qd, -RATE_MAX, RATE_MAX)
            self._qdd = (qd - self._qd) / dt
            self._qd = qd
            self._q = self._q + dt * qd
            self._ee = (r, q, v, w)
        self.stage = stage
        self.close_gripper = t >= self.grasp_time

    def _publish(self, t):
        if not self._started:
            return
        r_C, q_C = self._bus
        self.hold_pos, self.hold_att = r_C.copy(), q_C.copy()
        self.hold_vel, self.hold_acc = np.zeros(3), np.zeros(3)
        self.hold_rate, self.hold_angacc = np.zeros(3), np.zeros(3)
        r, q, v, w = self._ee
        self.tool_pos, self.tool_att, self.tool_vel = r.copy(), q.copy(), v.copy()
        self.tool_rate = rot(q).T @ w / DEG            # in the reference frame E_d
        self.arm_angles_cmd = self._q / DEG
        self.arm_rates_cmd = self._qd / DEG
        self.arm_accs_cmd = self._qdd / DEG

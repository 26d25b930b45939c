"""The guidance of the capture (paper §3.6, §4): references for the control law.

Plain Python, independent of FMI (:mod:`.slave` wraps it). Every step it

* re-plans the end-effector trajectory (5th-order polynomial to the pre-grasp
  pose predicted from the latest target and grasp-point estimates, then the
  approach along z_G; :mod:`.planner`);
* turns it into joint references q_d, q̇_d, q̈_d by closed-loop inverse
  kinematics on the estimated bus pose (:class:`.planner.Clik`);
* holds the bus at its pose at time zero (phase A) and at the switch to phase
  B (§3.6), with zero rate and acceleration;
* runs the time-driven phase logic and the gripper command (:mod:`.phases`);
* in phase B holds the joints where they are at the switch (with the hand-over
  blend of ``phase_b_blend_s``) and reports the end-effector pose those joints
  give on the current bus as its reference.

The law (the control slot) only tracks these references; which law is plugged
in does not change them.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from proxops.units.common.arm_model import Arm
from proxops.units.common.gnc import BaseReference, BaseState, Estimates, Phase
from proxops.units.common.nominal import NominalModel, kinematic_chaser

from .phases import PhaseSchedule
from .planner import Clik, EndEffectorGuidance, JointLimits, Timeline
from .trajectory import PoseState

DEG = np.pi / 180.0

# Joint ranges of the null-space term: the arm's data (the scenario's
# [system.arm] q_min_rad / q_max_rad, which also keep the elbow J4 and the wrist
# pitch J6 on one side of their stretched, singular position). The start values
# are neutral: every joint's whole turn, no side chosen.
Q_MIN_RAD = np.full(7, -np.pi)
Q_MAX_RAD = np.full(7, np.pi)


@dataclass(frozen=True)
class GuidanceConfig:
    """Every tunable of the guidance (the FMU parameters map onto these): the
    nominal arm (its kinematics only) and the timeline and CLIK settings."""

    arm: Arm
    # timeline placeholders (a 3 s manoeuvre, no spacecraft's): every scenario
    # sets its own from [system.timeline]
    t_start_s: float = 0.0
    t_point_s: float = 2.0
    t_grasp_s: float = 3.0
    capture_duration_s: float = 0.5
    d_pregrasp_m: float = 0.1
    clik_gain_1_s: float = 2.0
    clik_null_gain: float = 2.0
    clik_substeps: int = 4
    clik_sigma_min: float = 0.05
    clik_damping_max: float = 0.05
    qd_ref_max_rad_s: float = 0.5
    q_min_rad: np.ndarray = field(default_factory=lambda: Q_MIN_RAD.copy())
    q_max_rad: np.ndarray = field(default_factory=lambda: Q_MAX_RAD.copy())
    phase_b_blend_s: float = 2.0


@dataclass(frozen=True)
class References:
    """What the guidance gives the law (port names of the guidance contract)."""

    r_C_O_ref: np.ndarray
    v_C_O_ref: np.ndarray
    a_C_O_ref: np.ndarray
    q_O_C_ref: np.ndarray
    w_CO_C_ref: np.ndarray
    dw_CO_C_ref: np.ndarray
    r_E_O_ref: np.ndarray
    v_E_O_ref: np.ndarray
    q_O_E_ref: np.ndarray
    w_EO_E_ref: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    qdd_ref: np.ndarray
    phase: int
    grip: bool

    def as_ports(self) -> dict:
        return dict(self.__dict__)


class Guidance:
    def __init__(self, config: GuidanceConfig):
        self.config = config
        self.model = NominalModel(kinematic_chaser(config.arm))
        self.schedule = PhaseSchedule(config.t_grasp_s, config.capture_duration_s)
        self.planner = EndEffectorGuidance(
            Timeline(config.t_start_s, config.t_point_s, config.t_grasp_s), config.d_pregrasp_m)
        self.clik = Clik(self.model, config.clik_gain_1_s, config.clik_null_gain,
                         JointLimits(np.asarray(config.q_min_rad, float), np.asarray(config.q_max_rad, float)),
                         config.clik_substeps, config.clik_sigma_min, config.clik_damping_max,
                         config.qd_ref_max_rad_s)
        self.reset()

    def reset(self) -> None:
        """Forget the references (they are taken again from the next estimates)."""
        self.post_capture = False
        self.base_ref: BaseReference | None = None
        self.q_d = self.qd_d = self.qdd_d = None
        self.ee_ref: PoseState | None = None

    # -- public ---------------------------------------------------------------
    @staticmethod
    def idle() -> dict:
        """Outputs before the first usable estimates: no reference yet. The
        attitudes are zero quaternions (not attitudes), so a law can tell
        "no reference" from a reference; phase A, gripper open."""
        z3, z4, z7 = np.zeros(3), np.zeros(4), np.zeros(7)
        return References(z3, z3, z3, z4, z3, z3, z3, z3, z4, z3, z7, z7, z7,
                          int(Phase.APPROACH), False).as_ports()

    def initial(self, t_s: float, est: Estimates) -> References:
        """Time-zero references: where the system is, at rest."""
        x = est.base
        self.base_ref = BaseReference.hold(x.r_C_O, x.q_O_C)
        r_E, q_E = self.model.end_effector(self.model.configuration(x.r_C_O, x.q_O_C, est.q_rad))
        z = np.zeros(3)
        self.ee_ref = PoseState(r_E, z, z, q_E, z, z)
        self.planner.start(self.ee_ref)
        self.q_d, self.qd_d, self.qdd_d = est.q_rad.copy(), np.zeros(7), np.zeros(7)
        return self._references(t_s)

    def step(self, t_s: float, dt_s: float, est: Estimates) -> References:
        """References valid at t_s + dt_s, from estimates valid at t_s."""
        if self.base_ref is None:
            self.initial(t_s, est)
        t_next = t_s + dt_s
        if self.schedule.phase(t_next) is Phase.POST_CAPTURE:
            if not self.post_capture:
                self._enter_post_capture(est)
            self._held_joint_reference(t_next)
            # the stack's position is free: the end-effector reference is where
            # the held joint angles put it on the current bus
            x = est.base
            r_E, q_E = self.model.end_effector(self.model.configuration(x.r_C_O, x.q_O_C, self.q_d))
            z = np.zeros(3)
            self.ee_ref = PoseState(r_E, z, z, q_E, z, z)
            return self._references(t_next)
        self.ee_ref = self.planner.update(t_s, t_next, est.target)
        j = self.clik.step(self.q_d, self.ee_ref, self._base_tuple(est.base), dt_s)
        self.q_d, self.qd_d, self.qdd_d = j.q_rad, j.qd_rad_s, j.qdd_rad_s2
        return self._references(t_next)

    # -- phase B ----------------------------------------------------------------
    def _enter_post_capture(self, est: Estimates) -> None:
        """Freeze the references: bus attitude and position, joints at the end of capture."""
        x = est.base
        self.post_capture = True
        self.base_ref = BaseReference.hold(x.r_C_O, x.q_O_C)
        self._t_switch = None
        self._q_switch, self._qd_switch = est.q_rad.copy(), est.qd_rad_s.copy()
        self.q_d, self.qd_d, self.qdd_d = est.q_rad.copy(), np.zeros(7), np.zeros(7)

    def _held_joint_reference(self, t_s: float) -> None:
        """Joints held where they are at the switch. With ``phase_b_blend_s`` = τ > 0
        the reference first keeps the joint rates of the switch and lets them
        decay, q̇_d = q̇_sw e^(−s/τ), so the law takes over the post-capture motion
        smoothly instead of stopping it in one step (which with Table 9's rate
        gains asks the stack's inertia for tens of N m at once); q_d ends
        constant at q_sw + τ q̇_sw."""
        if self._t_switch is None:
            self._t_switch = t_s
        tau = self.config.phase_b_blend_s
        if tau <= 0.0:
            return
        s = t_s - self._t_switch
        decay = np.exp(-s / tau)
        self.q_d = self._q_switch + self._qd_switch * tau * (1.0 - decay)
        self.qd_d = self._qd_switch * decay
        self.qdd_d = -self._qd_switch * decay / tau

    # -- helpers ------------------------------------------------------------------
    def _references(self, t_s: float) -> References:
        ref, ee = self.base_ref, self.ee_ref
        return References(
            r_C_O_ref=ref.r_O.copy(), v_C_O_ref=ref.v_O.copy(), a_C_O_ref=ref.a_O.copy(),
            q_O_C_ref=ref.q_O_Cd.copy(), w_CO_C_ref=ref.w_Cd.copy(), dw_CO_C_ref=ref.dw_Cd.copy(),
            r_E_O_ref=ee.r_O.copy(), v_E_O_ref=ee.v_O.copy(), q_O_E_ref=ee.q_O_X.copy(),
            w_EO_E_ref=ee.w_X.copy(), q_ref=self.q_d.copy(), qd_ref=self.qd_d.copy(),
            qdd_ref=self.qdd_d.copy(), phase=int(self.schedule.phase(t_s)),
            grip=self.schedule.grip(t_s))

    @staticmethod
    def _base_tuple(x: BaseState):
        return (x.r_C_O, x.q_O_C, x.v_C_O, x.w_CO_C)

"""The combined computed-torque law (paper §3.3, Eq. 1): estimates and guidance
references in, actuator commands out.

Plain Python, independent of FMI: :mod:`.slave` wraps it. The references
(bus pose and motion, joint q_d, q̇_d, q̈_d, the phase) come from the guidance
slot (``units/guidance``); this unit keeps no trajectory of its own. One
instance keeps its pinocchio models and data for the whole run (the stacked
model is built once, at the switch to phase B).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from proxops.units.common import quaternion as quat
from proxops.units.common.arm_model import ChaserBody, TargetBody
from proxops.units.common.gnc import (BaseReference, Estimates, InvalidEstimate, Phase,
                                      check_inputs)
from proxops.units.common.nominal import ANG, JNT, LIN, NominalModel

from . import law
from .law import ComputedTorqueLaw, Gains
from .split import SplitConfig, TorqueSplit

__all__ = ["ControllerConfig", "Controller", "Commands", "Estimates", "InvalidEstimate",
           "Reference", "REFERENCE_PORTS"]


@dataclass(frozen=True)
class ControllerConfig:
    """Every tunable of the law (the FMU parameters map onto these): the nominal
    chaser and target its model is built from, the gains, the wheels' limit."""

    chaser: ChaserBody
    target: TargetBody
    gains_A: Gains
    gains_B: Gains
    rw_torque_limit_Nm: float
    thrusters_in_phase_b: bool = False
    split: SplitConfig = SplitConfig()


# reference inputs the combined law reads (the EE references are not used: the
# law works in joint space on q_d)
REFERENCE_PORTS = ("r_C_O_ref", "v_C_O_ref", "a_C_O_ref", "q_O_C_ref", "w_CO_C_ref", "dw_CO_C_ref",
                   "q_ref", "qd_ref", "qdd_ref")


@dataclass(frozen=True)
class Reference:
    """Guidance references (control inputs): bus trajectory, joint references, phase."""

    base: BaseReference
    q_d: np.ndarray
    qd_d: np.ndarray
    qdd_d: np.ndarray
    phase: int

    @classmethod
    def from_ports(cls, u: dict, who: str = "control") -> "Reference":
        """From a port-name → value mapping; a non-finite value, an attitude
        reference that is not a quaternion (the guidance gives zeros before its
        first estimates) or an unknown phase raises :class:`InvalidEstimate`."""
        check_inputs(u, REFERENCE_PORTS, ("q_O_C_ref",), who)
        phase = int(u["phase"])
        if phase not in tuple(Phase):
            raise InvalidEstimate(f"{who}: input 'phase' = {phase} is not a phase "
                                  f"({', '.join(f'{int(p)} {p.name}' for p in Phase)})")
        a = {k: np.asarray(u[k], dtype=float) for k in REFERENCE_PORTS}
        # the reference attitude is used as given (the guidance's is unit to
        # round-off; normalising again would only add round-off)
        base = BaseReference(a["r_C_O_ref"], a["v_C_O_ref"], a["a_C_O_ref"], a["q_O_C_ref"],
                             a["w_CO_C_ref"], a["dw_CO_C_ref"])
        return cls(base, a["q_ref"], a["qd_ref"], a["qdd_ref"], phase)


@dataclass(frozen=True)
class Commands:
    F_cmd_C: np.ndarray
    tau_cmd_C: np.ndarray
    tau_rw_cmd_C: np.ndarray
    tau_q_cmd: np.ndarray
    M_cmd_C: np.ndarray  # total commanded base torque about the bus CoM

    def as_ports(self) -> dict:
        return dict(self.__dict__)


class Controller:
    def __init__(self, config: ControllerConfig):
        self.config = config
        self.model_A = NominalModel(config.chaser)
        self.law_A = ComputedTorqueLaw(self.model_A)
        self.split = TorqueSplit(config.rw_torque_limit_Nm, config.split)
        self.reset()

    def reset(self) -> None:
        """Forget the post-capture model (built again at the next switch) and the
        split's thruster/dump flags."""
        self.law_B = None
        self.split.reset()

    # -- public ---------------------------------------------------------------
    def discrete_stability_warnings(self, dt_s: float) -> list[str]:
        """Rate gains too high for the sample time: with the one-step delay of a
        co-simulation loop a rate loop needs Kd·dt < 1 (poorly damped beyond ~0.75)."""
        out = []
        for phase, g in (("A", self.config.gains_A), ("B", self.config.gains_B)):
            for name in ("kd_att", "kd_pos", "kd_joint"):
                worst = float(np.max(getattr(g, name)))
                if worst * dt_s > 0.75:
                    out.append(f"{name}_{phase} up to {worst:g} 1/s with a {dt_s:g} s step "
                               f"(Kd*dt = {worst * dt_s:.2f} > 0.75): the loop may oscillate "
                               f"or diverge; run the controller (and its estimates) faster")
        return out

    @staticmethod
    def idle() -> dict:
        """Outputs before the first usable estimates and references: nothing commanded."""
        z3 = np.zeros(3)
        return Commands(F_cmd_C=z3, tau_cmd_C=z3, tau_rw_cmd_C=z3, tau_q_cmd=np.zeros(7),
                        M_cmd_C=z3).as_ports()

    def initial(self, t_s: float, est: Estimates, ref: Reference, h_rw_C=None) -> Commands:
        """Time-zero commands (with references where the system is, only the
        compensation terms Ĉ are commanded)."""
        return self.step(t_s, 0.0, est, ref, h_rw_C)

    def step(self, t_s: float, dt_s: float, est: Estimates, ref: Reference,
             h_rw_C=None) -> Commands:
        """Commands valid from t_s + dt_s, from estimates valid at t_s and the
        guidance references valid at t_s + dt_s; ``h_rw_C`` (N m s, the wheels'
        momentum) drives the split's momentum management."""
        if ref.phase == Phase.POST_CAPTURE:
            if self.law_B is None:
                self._enter_post_capture(est)
            return self._post_capture_law(est, ref, h_rw_C)
        return self._approach_law(est, ref, h_rw_C)

    # -- phase A and capture --------------------------------------------------
    def _approach_law(self, est: Estimates, ref: Reference, h_rw_C=None) -> Commands:
        g = self.config.gains_A
        x = est.base
        a_w = law.attitude_virtual_input(x, ref.base, g)
        a_v = law.position_virtual_input(x, ref.base, g)
        a_q = law.joint_virtual_input(est.q_rad, est.qd_rad_s, ref.q_d, ref.qd_d, ref.qdd_d, g)
        gen = self.law_A.generalised_forces(x, est.q_rad, est.qd_rad_s, a_v, a_w, a_q)
        return self._commands(gen, True, h_rw_C)

    # -- phase B ----------------------------------------------------------------
    def _enter_post_capture(self, est: Estimates) -> None:
        """Build the stacked model with the target where the estimates put it."""
        x = est.base
        r_E, q_E = self.model_A.end_effector(self.model_A.configuration(x.r_C_O, x.q_O_C, est.q_rad))
        q_E_O = quat.conj(q_E)
        r_T_E = quat.rotate(q_E_O, est.target.r_T_O - r_E)
        q_E_T = quat.mul(q_E_O, est.target.q_O_T)
        stacked = NominalModel(self.config.chaser, self.config.target, r_T_E, q_E_T)
        self.law_B = ComputedTorqueLaw(stacked)

    def _post_capture_law(self, est: Estimates, ref: Reference, h_rw_C=None) -> Commands:
        g = self.config.gains_B
        a_w = law.attitude_virtual_input(est.base, ref.base, g)
        a_q = law.joint_virtual_input(est.q_rad, est.qd_rad_s, ref.q_d, ref.qd_d, ref.qdd_d, g)
        # wheels only (the usual case): the joint torques are computed for the bus
        # moment the wheels can give, not for the one the attitude loop asks for
        limit = None if self.config.thrusters_in_phase_b else self.config.rw_torque_limit_Nm
        gen = self.law_B.generalised_forces_no_force_rows(est.base, est.q_rad, est.qd_rad_s,
                                                          a_w, a_q, base_moment_limit_Nm=limit)
        return self._commands(gen, self.config.thrusters_in_phase_b, h_rw_C)

    # -- helpers ------------------------------------------------------------------
    def _commands(self, gen: np.ndarray, thrusters: bool, h_rw_C=None) -> Commands:
        cfg = self.config
        F_C = gen[LIN].copy()
        M_C = law.torque_about_com(gen[ANG], F_C, cfg.chaser.r_Ccom_C)
        tau_rw, tau_thr = self.split.split(M_C, thrusters, h_rw_C)
        return Commands(F_cmd_C=F_C, tau_cmd_C=tau_thr, tau_rw_cmd_C=tau_rw,
                        tau_q_cmd=gen[JNT].copy(), M_cmd_C=M_C)

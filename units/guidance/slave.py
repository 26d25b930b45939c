"""FMU slave of the guidance (thin: the model is :mod:`.model`).

The nominal arm kinematics (``arm_lengths_m``, ``r_A0_C``, ``q_C_A0``, as
:mod:`proxops.units.common.nominal` declares them) come from the scenario's
``[system.arm]``; their start values are placeholders (a unit left with them
warns once naming them), a bad value stops set-up with one line naming it. The timeline and CLIK settings default to the
values below (the timeline is the slot contract's, set by every scenario).
"""
from __future__ import annotations

import dataclasses

from proxops.units.common.fmu_slave import Param, UnitSlave
from proxops.units.common.gnc import Estimates, InvalidEstimate
from proxops.units.common.nominal import arm_from_parameters, arm_parameters, placeholders_left

from .model import Guidance, GuidanceConfig

# the arm's data every scenario gives the guidance ([system.arm]): its kinematics
# and its joint ranges
SYSTEM_PARAMETERS = ("arm_lengths_m", "r_A0_C", "q_C_A0", "q_min_rad", "q_max_rad")

# every GuidanceConfig field but the arm is a parameter of the same name
_SETTINGS = tuple(f.name for f in dataclasses.fields(GuidanceConfig) if f.name != "arm")


def _defaults() -> dict:
    d = {f.name: (f.default if f.default is not dataclasses.MISSING else f.default_factory())
         for f in dataclasses.fields(GuidanceConfig) if f.name != "arm"}
    return {k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in d.items()}


def _parameters() -> list[Param]:
    d = _defaults()
    return arm_parameters() + [
        Param("t_start_s", d["t_start_s"], unit="s", description="the arm starts moving"),
        Param("t_point_s", d["t_point_s"], unit="s",
              description="end-effector at the pre-grasp pose; from here the arm camera points at G"),
        Param("t_grasp_s", d["t_grasp_s"], unit="s", description="end-effector on the grasping point; gripper closes"),
        Param("capture_duration_s", d["capture_duration_s"], unit="s", min=0.0,
              description="capture phase (gripper closed, still tracking G) before phase B"),
        Param("phase_b_duration_s", 1.0, unit="s", min=0.0,   # placeholder: the scenario's timeline
              description="length of the post-capture stabilisation window (metrics); the references keep holding after it"),
        Param("d_pregrasp_m", d["d_pregrasp_m"], unit="m", min=0.0,
              description="pre-grasp stand-off of E from G along z_G"),
        Param("clik_gain_1_s", d["clik_gain_1_s"], unit="1/s", description="CLIK pose-error feedback gain"),
        Param("clik_null_gain", d["clik_null_gain"], unit="1/s", min=0.0,
              description="gain of the null-space joint-limit avoidance term"),
        Param("clik_substeps", d["clik_substeps"], type="Integer", min=1,
              description="CLIK integration sub-steps per guidance step"),
        Param("clik_sigma_min", d["clik_sigma_min"], unit="1", min=0.0,
              description="smallest singular value of the arm Jacobian below which J# is damped (0 = plain pseudo-inverse)"),
        Param("clik_damping_max", d["clik_damping_max"], unit="1", min=0.0,
              description="damping of J# at a singularity"),
        Param("qd_ref_max_rad_s", d["qd_ref_max_rad_s"], unit="rad/s",
              description="largest reference joint rate (the CLIK rates are scaled down, direction kept)"),
        Param("q_min_rad", d["q_min_rad"], unit="rad",
              description="lower joint range for the null-space term (the arm's, [system.arm]; start: -pi)"),
        Param("q_max_rad", d["q_max_rad"], unit="rad",
              description="upper joint range for the null-space term (the arm's, [system.arm]; start: pi)"),
        Param("phase_b_blend_s", d["phase_b_blend_s"], unit="s", min=0.0,
              description="post-capture joint hand-over: the switch-time joint rates decay with this time "
                          "constant before the joints are held (0 = hold at once, the paper's step)"),
    ]


def config_from_parameters(p) -> GuidanceConfig:
    """The guidance's configuration from its parameter values (an object with
    one attribute per parameter); a bad value raises ValueError naming it."""
    return GuidanceConfig(arm=arm_from_parameters(p), **{name: getattr(p, name) for name in _SETTINGS})


class GuidanceSlave(UnitSlave):
    slot = "guidance"
    parameters = _parameters()
    # pinocchio models are rebuilt, not copied: FMU state get/set is not offered
    can_get_set_state = False

    def setup(self, p):
        self.guidance = self.model_from_parameters(
            lambda q: Guidance(config_from_parameters(q)), p, placeholders_left)

    def initial(self, t, u):
        # During initialisation a master may set the inputs in several rounds,
        # before the navigation's own outputs exist (zero quaternions): answer
        # "no reference yet" and take the references from the first usable
        # estimates (here on a later round, else at the first step).
        try:
            if not u["tc_valid"]:
                raise InvalidEstimate("no target-relative estimate yet")
            est = Estimates.from_ports(u, who="guidance")
        except InvalidEstimate:
            self.guidance.reset()
            return self.guidance.idle()
        return self.guidance.initial(t, est).as_ports()

    def step(self, t, dt, u):
        if not u["tc_valid"]:
            # the references start from the first target-relative estimate: one
            # taken from the GNSS-based estimate would be metres off
            self.guidance.reset()
            return self.guidance.idle()
        return self.guidance.step(t, dt, Estimates.from_ports(u, who="guidance")).as_ports()

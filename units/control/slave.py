"""FMU slave of the combined computed-torque law (thin: the model is :mod:`.controller`).

Every value comes from the scenario: the nominal chaser, arm and target the law's
pinocchio model is built from (parameters named as in
:mod:`proxops.units.common.nominal`, filled from ``[system]``), the wheels'
torque limit, and the Table 6/9 gains (the law's tuning). The start values
describe no spacecraft (placeholders, zero gains): a unit left with them warns
once naming them; a bad value stops set-up with one line naming it.
The references it tracks come from the guidance slot (units/guidance).
"""
from __future__ import annotations

from proxops.units.common.fmu_slave import Param, UnitSlave
from proxops.units.common.nominal import (arm_parameters, body_parameters, chaser_from_parameters,
                                          placeholders_left, target_from_parameters)

from .controller import Controller, ControllerConfig, Estimates, InvalidEstimate, Reference
from .law import Gains
from .split import SplitConfig

# the SplitConfig fields (units/control/split.py) as FMU parameters; defaults 0:
# the plain clip, no momentum management
_SPLIT_PARAMS = (
    ("thr_torque_on_Nm", "N.m",
     "excess over the wheel limit above which an axis's thrusters engage (dead band)"),
    ("thr_torque_off_Nm", "N.m",
     "excess at or below which an engaged axis's thrusters release (<= thr_torque_on_Nm)"),
    ("rw_dump_on_Nms", "N.m.s",
     "wheel momentum per axis that starts a momentum dump (0: no momentum management)"),
    ("rw_dump_off_Nms", "N.m.s", "wheel momentum per axis that ends the dump"),
    ("rw_dump_torque_Nm", "N.m",
     "wheel torque that unloads the wheels during a dump (the thrusters take the opposite)"),
)

_GAIN_FIELDS = ("kp_att", "kp_pos", "kp_joint", "kd_att", "kd_pos", "kd_joint")
_GAIN_UNITS = {"kp": "1/s2", "kd": "1/s"}
_GAIN_SIZES = {"att": 3, "pos": 3, "joint": 7}
# Optional inputs of the control slot this law does not read, so the FMU does not
# declare them: the target's rates and the grasp-point estimates (the post-capture
# model needs only the target's pose) and the end-effector references (the law
# works in joint space on q_d). The shared Estimates bundle wants a full set: these
# placeholders fill it, and nothing in the law looks at them.
_UNREAD_ESTIMATES = {"v_T_O_est": (0.0,) * 3, "w_TO_T_est": (0.0,) * 3, "r_G_O_est": (0.0,) * 3,
                     "v_G_O_est": (0.0,) * 3, "q_O_G_est": (1.0, 0.0, 0.0, 0.0),
                     "w_GO_G_est": (0.0,) * 3}
_UNREAD_REFERENCES = ("r_E_O_ref", "v_E_O_ref", "q_O_E_ref", "w_EO_E_ref")


def _parameters() -> list[Param]:
    params = arm_parameters() + body_parameters() + [
        Param("rw_torque_limit_Nm", 0.0, unit="N.m", min=0.0,
              description="per-axis torque the wheels take before the thrusters get the rest "
                          "(system.wheels.torque_max_Nm)"),
        Param("thrusters_in_phase_b", False, type="Boolean",
              description="allow thruster torque post-capture (paper: wheels only)"),
    ]
    params += [Param(name, 0.0, unit=unit, min=0.0, description=text)
               for name, unit, text in _SPLIT_PARAMS]
    for phase, table in (("A", "Table 6"), ("B", "Table 9")):
        for f in _GAIN_FIELDS:
            params.append(Param(f"{f}_{phase}", [0.0] * _GAIN_SIZES[f.split("_")[1]],
                                unit=_GAIN_UNITS[f[:2]], min=0.0,
                                description=f"phase {phase} gain {f} ({table})"))
    return params


def config_from_parameters(p) -> ControllerConfig:
    """The law's configuration from its parameter values (an object with one
    attribute per parameter); a bad value raises ValueError naming it."""
    gains = {phase: Gains(*(getattr(p, f"{f}_{phase}") for f in _GAIN_FIELDS)) for phase in "AB"}
    return ControllerConfig(
        chaser=chaser_from_parameters(p), target=target_from_parameters(p),
        gains_A=gains["A"], gains_B=gains["B"],
        rw_torque_limit_Nm=float(p.rw_torque_limit_Nm), thrusters_in_phase_b=bool(p.thrusters_in_phase_b),
        split=SplitConfig(**{name: float(getattr(p, name)) for name, _u, _t in _SPLIT_PARAMS}))


def _estimates(u) -> Estimates:
    return Estimates.from_ports({**u, **_UNREAD_ESTIMATES})


class ControlSlave(UnitSlave):
    slot = "control"
    omit_ports = tuple(_UNREAD_ESTIMATES) + _UNREAD_REFERENCES
    parameters = _parameters()
    # FMU state: the split's flags and the post-capture model (pinocchio models
    # deep-copy and pickle)

    def setup(self, p):
        self.controller = self.model_from_parameters(
            lambda q: Controller(config_from_parameters(q)), p, placeholders_left)
        self._warned_dt = False

    def initial(self, t, u):
        # During initialisation a master may set the inputs in several rounds,
        # before the navigation's and the guidance's outputs exist (zero
        # quaternions): answer "nothing commanded" until both are usable.
        try:
            if not u["tc_valid"]:
                raise InvalidEstimate("no target-relative estimate yet")
            est = _estimates(u)
            ref = Reference.from_ports(u)
        except InvalidEstimate:
            self.controller.reset()
            return self.controller.idle()
        return self.controller.initial(t, est, ref, u["h_rw_C"]).as_ports()

    def step(self, t, dt, u):
        if not u["tc_valid"]:
            # no target-relative estimate yet: acting on the GNSS-based one (metres
            # off) would ask the thrusters for tens of N
            self.controller.reset()
            return self.controller.idle()
        if not self._warned_dt:
            self._warned_dt = True
            for msg in self.controller.discrete_stability_warnings(dt):
                self.warn(msg)
        return self.controller.step(t, dt, _estimates(u), Reference.from_ports(u),
                                    u["h_rw_C"]).as_ports()

"""Spacecraft data for unit tests, read from the scenario files (their one source).

A test that needs SC1 or SC2 takes it from ``scenarios/*.toml`` through the
master's composition (test code may; unit code never imports the master): an
instance's parameter values as the scenario sets them, or bodies and start
built from the ``[system]`` table.
"""
from __future__ import annotations

import types
from functools import lru_cache
from pathlib import Path

import numpy as np

from proxops.master.compose import composed_with_data

SCENARIOS = Path(__file__).resolve().parents[3] / "scenarios"
FILES = {"sc1": "sc1_geo.toml", "sc2": "sc2_leo.toml"}
SC1, SC2 = "sc1", "sc2"


@lru_cache(maxsize=None)
def _composed(name: str) -> dict:
    """'sc1', 'sc2', or any scenario name the master finds (e.g. 'sc2-leo-ideal')."""
    if name in FILES:
        return composed_with_data(SCENARIOS / FILES[name])
    from proxops.master.runner import find_scenario
    return composed_with_data(find_scenario(name))


def system(name: str) -> dict:
    """The expanded ``[system]`` table of scenario ``name`` ('sc1', 'sc2')."""
    return _composed(name)["system"]


def instance_values(name: str, instance: str) -> dict:
    """{parameter: value} the scenario gives ``instance`` (parameters and tuning)."""
    inst = _composed(name)["instance"][instance]
    return {**inst.get("parameters", {}), **inst.get("tuning", {})}


def instance_parameters(name: str, instance: str, names=None) -> dict:
    """The parameters (FMU variable names, plain values) the scenario gives
    ``instance``; only ``names`` if given, each of which it must set."""
    from proxops.units.common.scenario_data import instance_parameters as of_instance
    params = of_instance(_composed(name), instance)
    if names is None:
        return params
    missing = sorted(set(names) - set(params))
    if missing:
        raise KeyError(f"{name}: instance {instance} does not set {', '.join(missing)}")
    return {n: params[n] for n in names}


def slave_parameters(slave_cls, name: str, instance: str, **changes) -> types.SimpleNamespace:
    """A slave's parameter values as the scenario sets them on ``instance``, over
    the slave's start values (vectors as numpy arrays, as ``UnitSlave`` holds them)."""
    values = {p.name: p.default for p in slave_cls.parameters}
    given = {**instance_values(name, instance), **changes}
    unknown = sorted(set(given) - set(values))
    if unknown:
        raise KeyError(f"{slave_cls.__name__} has no parameter {', '.join(unknown)}")
    values.update(given)
    return types.SimpleNamespace(**{k: np.array(v, dtype=float) if isinstance(v, (list, tuple)) else v
                                    for k, v in values.items()})


def loop_case(name: str, **changes):
    """The rigid closed loop's plant (units/control/rigid_loop.py) for a scenario:
    the law's nominal bodies as the plant, and the scenario's start."""
    from proxops.units.control.rigid_loop import LoopCase

    cfg = controller_config(name, **changes)
    s = system(name)
    start = {k: np.array(v, dtype=float) for k, v in s["approach"].items()}
    return LoopCase(cfg.chaser, cfg.target, start["r_C_O0"], start["q_O_C0"],
                    np.array(s["arm"]["q0"], dtype=float), start["r_T_O0"], start["q_O_T0"],
                    np.array(s["target"]["w_TO_T0"], dtype=float))


def start_estimates(case, w_TO_T=(0.0, 0.0, 0.0)) -> dict:
    """Estimates (the navigation's port names) equal to a :func:`loop_case`'s start:
    bus, target and grasp point where they start, at rest but for the target's
    rate ``w_TO_T``, the joints at q0 and still."""
    from proxops.units.common.arm_model import grasp_point_O

    r_G, q_G = grasp_point_O(case.target, case.r_T_O0, case.q_O_T0)
    z = [0.0, 0.0, 0.0]
    return dict(r_C_O_est=case.r_C_O0.tolist(), v_C_O_est=z, q_O_C_est=case.q_O_C0.tolist(),
                w_CO_C_est=z, r_T_O_est=case.r_T_O0.tolist(), v_T_O_est=z,
                q_O_T_est=case.q_O_T0.tolist(), w_TO_T_est=list(w_TO_T), r_G_O_est=r_G.tolist(),
                v_G_O_est=z, q_O_G_est=q_G.tolist(), w_GO_G_est=z,
                q_est=case.q0_rad.tolist(), qd_est=[0.0] * 7)


def controller_config(name: str, **changes):
    """The combined law's configuration as the scenario sets it (units/control/slave.py)."""
    from proxops.units.control.slave import ControlSlave, config_from_parameters
    return config_from_parameters(slave_parameters(ControlSlave, name, "control", **changes))


def guidance_config(name: str, **changes):
    """The guidance's configuration as the scenario sets it (units/guidance/slave.py)."""
    from proxops.units.guidance.slave import GuidanceSlave, config_from_parameters
    return config_from_parameters(slave_parameters(GuidanceSlave, name, "guidance", **changes))


def thruster_params(name: str, **changes):
    """The thruster model's parameters as the scenario sets them on its thrusters
    instance (units/thrusters/slave.py); ``changes`` by FMU parameter name."""
    from proxops.units.thrusters.slave import ThrustersSlave, params_from_parameters
    return params_from_parameters(slave_parameters(ThrustersSlave, name, "thrusters", **changes))


def wheel_params(name: str, **changes):
    """The reaction-wheel model's parameters as the scenario sets them on its wheels
    instance (units/reaction_wheels/slave.py); ``changes`` by FMU parameter name."""
    from proxops.units.reaction_wheels.slave import ReactionWheelsSlave, params_from_parameters
    return params_from_parameters(slave_parameters(ReactionWheelsSlave, name, "wheels", **changes))


def joint_inertias(name: str, stacked: bool) -> np.ndarray:
    """Base-eliminated diagonal joint inertias (kg m²), H_qq − H_qb H_bb⁻¹ H_bq, of
    the scenario's nominal model at its start pose (with the target attached at
    the ideal grasp pose for ``stacked``): the decoupled law's constant inertias."""
    from proxops.units.common.arm_model import grasp_pose_in_E
    from proxops.units.common.nominal import NominalModel

    cfg, case = controller_config(name), loop_case(name)
    model = (NominalModel(cfg.chaser, cfg.target, *grasp_pose_in_E(cfg.target)) if stacked
             else NominalModel(cfg.chaser))
    H = model.mass_matrix(model.configuration(case.r_C_O0, case.q_O_C0, case.q0_rad))
    reduced = H[6:, 6:] - H[6:, :6] @ np.linalg.solve(H[:6, :6], H[:6, 6:])
    return np.diag(reduced).copy()


def decoupled_parameters(name: str) -> dict:
    """The decoupled law's parameters for a scenario: the system's values the
    scenario gives the control instance (what ``--replace`` gives it), the
    combined law's phase-A gains and phase-B bus gains, its phase-B joint gains
    (the tuning procedure's), and the constant joint inertias of
    :func:`joint_inertias`.

    SC1 exception (found on the SC1 scenario with the C plant): the stack's
    diagonal (≈ 6500 kg m² on joints 1 and 7) drives the internal twisting mode
    of those two joints — collinear in the planar start pose — and phase B
    diverges within a second; 10 × the arm's own diagonal is stable."""
    from proxops.units.control_decoupled import law

    ctl = instance_values(name, "control")
    names = {row[0] for row in law.PARAMETERS}
    # what a replacement gets: the system's values, never the combined law's tuning
    system_values = _composed(name)["instance"]["control"]["parameters"]
    out = {k: v for k, v in system_values.items() if k in names}
    out.update({g: ctl[f"{g}_A"] for g in ("kp_pos", "kd_pos", "kp_att", "kd_att")})
    out.update({g: ctl[g] for g in ("kp_joint_A", "kd_joint_A", "kp_att_B", "kd_att_B")})
    # phase-B joint gains by the tuning procedure (docs/campaigns.md): Table 9 where
    # the law keeps it stable (SC1, on its 10 x inertia model), else the first stable
    # pair of its list, stiffened for the drives' integral (SC2: (0.1, 0.3) -> (2, 0.3))
    out.update({g: ctl[g] for g in ("kp_joint_B", "kd_joint_B")} if name == "sc1" else
               {"kp_joint_B": [2.0] * 7, "kd_joint_B": [0.3] * 7})
    free = joint_inertias(name, stacked=False)
    out["joint_inertia"] = free.round(4).tolist()
    out["joint_inertia_B"] = ((10.0 * free).round(4) if name == "sc1"
                              else joint_inertias(name, stacked=True).round(2)).tolist()
    return out

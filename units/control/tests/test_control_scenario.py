"""Closed loop through the master: the C plant, ideal actuators, ideal
navigation and the guidance around each control-law FMU (SC2: phase A,
capture, phase B).

This is the benchmark configuration (GNC fed with the true state, paper §6.2)
with the plant's default disturbances and internal dynamics (slosh, flexible
panels). The scenarios/ files are the reference set-up; this wiring is kept
here so the laws' acceptance figures are tested next to the law, behind the
same guidance.
"""
import csv

import numpy as np
import pytest

from proxops.master.runner import run_scenario
from proxops.units.build import build_unit

TRUTH = ["r_C_O", "v_C_O", "q_O_C", "w_CO_C", "r_T_O", "v_T_O", "q_O_T", "w_TO_T",
         "r_G_O", "v_G_O", "q_O_G", "w_GO_G", "q", "qd"]
T_GRASP, T_B = 20.0, 20.5
REFS = ["r_C_O_ref", "v_C_O_ref", "a_C_O_ref", "q_O_C_ref", "w_CO_C_ref", "dw_CO_C_ref",
        "r_E_O_ref", "v_E_O_ref", "q_O_E_ref", "w_EO_E_ref", "q_ref", "qd_ref", "qdd_ref", "phase"]


def _toml_table(values: dict) -> str:
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)
    return "{ " + ", ".join(f'"{k}" = {value(v)}' for k, v in values.items()) + " }"


# the scenarios' environment switches: this test keeps the plant's defaults; and,
# as the benchmark scenarios (base/ideal.toml), ideal joints: with the harmonic
# drives on, this 50 Hz law with Table 9's phase-B rate gains loses phase B
# (joint error 0.56 rad at the end), while the nominal runs close the loop at 100 Hz
_ENVIRONMENT = ("slosh_enabled", "flex_enabled", "gravity", "gravity_gradient", "j2", "third_body",
                "epoch_jd", "srp", "drag", "drive_model")


def _scenario(controller: str, preset: str = "sc2", stop_time_s: float = T_B + 60.0) -> str:
    """The spacecraft, guidance and law values of the scenario file of ``preset``."""
    from proxops.units.common.tests.scenario_data import decoupled_parameters, instance_values
    plant = {k: v for k, v in instance_values(preset, "plant").items() if k not in _ENVIRONMENT}
    ctl = (decoupled_parameters(preset) if controller == "control_decoupled"
           else instance_values(preset, "control"))
    parameters = {"plant": plant, "gd": instance_values(preset, "guidance"), "ctl": ctl}
    conns = [f"plant.{n} -> nav.{n}" for n in TRUTH]
    conns += [f"nav.{n}_est -> gd.{n}_est" for n in TRUTH]
    conns += [f"nav.{n}_est -> ctl.{n}_est" for n in TRUTH]
    conns += [f"gd.{n} -> ctl.{n}" for n in REFS]
    conns += ["ctl.F_cmd_C -> thr.F_cmd_C", "ctl.tau_cmd_C -> thr.tau_cmd_C",
              "thr.F_C -> plant.F_C", "thr.tau_C -> plant.tau_C",
              "ctl.tau_rw_cmd_C -> rw.tau_rw_cmd_C", "rw.tau_rw_C -> plant.tau_rw_C",
              "rw.h_rw_C -> plant.h_rw_C", "ctl.tau_q_cmd -> jm.tau_q_cmd", "plant.qd -> jm.qd",
              "jm.tau_q -> plant.tau_q", "gd.grip -> plant.grip"]
    lines = ["connections = ["] + [f'    "{c}",' for c in conns] + ["]", ""]
    lines += ["[scenario]", f'name = "{preset}-{controller}"', f"stop_time = {stop_time_s}",
              'ordering = "gauss-seidel"', 'order = ["plant", "nav", "gd", "ctl", "thr", "rw", "jm"]',
              "seed = 1", "", "[record]", 'formats = ["csv"]', "interval = 0.1", ""]
    for name, unit, step in (("plant", "plant", 0.01), ("nav", "navigation_ideal", 0.02),
                             ("gd", "guidance", 0.02), ("ctl", controller, 0.02), ("thr", "thrusters_ideal", 0.01),
                             ("rw", "reaction_wheels_ideal", 0.01), ("jm", "joint_motors_ideal", 0.01)):
        lines += [f"[instance.{name}]", f'unit = "{unit}"', f"step = {step}"]
        if unit == "plant":
            lines.append('fmi_version = "2.0"')
        if name in parameters:
            lines.append(f"parameters = {_toml_table(parameters[name])}")
        lines.append("")
    return "\n".join(lines)


def _load(path):
    with open(path) as fh:
        reader = csv.reader(fh)
        header = next(reader)
        rows = [[1.0 if x == "True" else 0.0 if x == "False" else float(x) for x in r] for r in reader]
    return header, np.array(rows)


def _vec(header, data, name, n):
    return data[:, [header.index(f"{name}[{i}]") for i in range(1, n + 1)]]


def _run(tmp_path, controller, **options):
    for unit in ("plant", "navigation_ideal", "guidance", controller, "thrusters_ideal",
                 "reaction_wheels_ideal", "joint_motors_ideal"):
        build_unit(unit)
    scenario = tmp_path / f"{controller}.toml"
    scenario.write_text(_scenario(controller, **options))
    summary, result = run_scenario(scenario, out_dir=tmp_path / "out")
    assert summary["completed"], summary["error"]
    hp, P = _load(tmp_path / "out" / "plant.csv")
    hc, C = _load(tmp_path / "out" / "ctl.csv")
    hg, G = _load(tmp_path / "out" / "gd.csv")
    t = P[:, 0]
    held = np.clip(np.searchsorted(C[:, 0], t + 1e-9) - 1, 0, len(C) - 1)  # ZOH of the commands
    held_g = np.clip(np.searchsorted(G[:, 0], t + 1e-9) - 1, 0, len(G) - 1)
    grasp_err = np.linalg.norm(_vec(hp, P, "r_E_O", 3) - _vec(hp, P, "r_G_O", 3), axis=1)
    joint_err = np.abs(_vec(hp, P, "q", 7) - _vec(hg, G, "q_ref", 7)[held_g]).max(axis=1)
    captured = P[:, hp.index("captured")]
    tau_q = np.abs(_vec(hc, C, "tau_q_cmd", 7)).max(axis=1)[held]
    return t, grasp_err, joint_err, captured, tau_q


@pytest.mark.slow
def test_sc2_combined_controller_through_the_master(tmp_path):
    t, grasp_err, joint_err, captured, tau_q = _run(tmp_path, "control")
    i_grasp = np.searchsorted(t, T_GRASP - 1e-6)
    assert grasp_err[0] == pytest.approx(0.3, abs=0.01)
    assert grasp_err[i_grasp] < 0.01             # EE on G within 1 cm at t_grasp
    assert captured[-1] == 1.0 and captured[i_grasp - 5] == 0.0
    assert joint_err[-1] < 1e-3                  # joint error < 1e-3 rad within 60 s
    assert tau_q[t > T_B].max() < 10.0           # within the 10 N m motors (§2.2)


@pytest.mark.slow
def test_sc2_decoupled_controller_through_the_master(tmp_path):
    t, grasp_err, joint_err, captured, _ = _run(tmp_path, "control_decoupled")
    i_grasp = np.searchsorted(t, T_GRASP - 1e-6)
    assert grasp_err[i_grasp] < 0.03             # looser: no coupling or base compensation
    assert captured[-1] == 1.0
    assert joint_err[t > T_B].max() < 0.05 and joint_err[-1] < 5e-3


@pytest.mark.slow
def test_sc1_combined_controller_through_the_master(tmp_path):
    t_grasp, t_b = 75.0, 75.5
    t, grasp_err, joint_err, captured, tau_q = _run(tmp_path, "control", preset="sc1",
                                                    stop_time_s=t_b + 60.0)
    i_grasp = np.searchsorted(t, t_grasp - 1e-6)
    assert grasp_err[0] == pytest.approx(0.54, abs=0.01)   # §2.3: 0.54 m in 75 s
    assert grasp_err[i_grasp] < 0.01                       # requirement: grasp error < 1 cm
    assert captured[-1] == 1.0
    assert joint_err[-1] < 1e-3 and tau_q.max() < 10.0


@pytest.mark.slow
def test_sc1_decoupled_controller_through_the_master(tmp_path):
    t_grasp, t_b = 75.0, 75.5
    t, grasp_err, joint_err, captured, _ = _run(tmp_path, "control_decoupled", preset="sc1",
                                                stop_time_s=t_b + 20.0)
    assert grasp_err[np.searchsorted(t, t_grasp - 1e-6)] < 0.03
    assert captured[-1] == 1.0 and joint_err[-1] < 1e-3

"""Capture: momentum conserved across the event, the target then moves with
link 7, refusals outside the envelope; the stacked tree matches pinocchio's
model with the target attached to link 7."""
import numpy as np
import pinocchio as pin
import pytest

from proxops.units.common import arm_model as am
from proxops.units.common import quaternion as quat
from proxops.units.plant.cmodel import c_to_pin_v_perm, pin_to_c_q
from proxops.units.plant.tests.scenario_plant import chaser_body, plant_parameters, scenario_plant, target_body

FREE = dict(gravity=False, gravity_gradient=False)


def _grasp_ready(lib, w_TO_T0=(0.0, 0.035, 0.0), v_T_O0=(0.0, 0.0, 0.0), **extra):
    """A plant whose target is placed so that G coincides with E at t = 0."""
    probe = scenario_plant(lib, **FREE, **extra)
    probe.initialize()
    r_E_O, q_O_E = probe.get("r_E_O"), probe.get("q_O_E")
    q_O_T = quat.mul(q_O_E, quat.conj(probe.get("q_T_G")))
    r_T_O = r_E_O - quat.rotate(q_O_T, probe.get("r_G_T"))
    plant = scenario_plant(lib, **FREE, **extra, r_T_O0=r_T_O, q_O_T0=q_O_T, w_TO_T0=list(w_TO_T0),
                       v_T_O0=list(v_T_O0))
    plant.initialize()
    return plant


def test_capture_conserves_momentum_and_locks_the_target(lib):
    plant = _grasp_ready(lib)
    plant.step(0.01)
    assert plant.get("capture_status") == 0
    p0, L0, E0 = plant.get("p_tot_I"), plant.get("L_tot_I"), plant.get("E_tot")
    v_rel0 = np.linalg.norm(plant.get("v_E_O") - plant.get("v_G_O"))
    assert v_rel0 > 0.01  # the tumble gives a real velocity jump to absorb
    plant.set("grip", True)
    plant.step(0.01)
    assert plant.get("captured") == 1 and plant.get("capture_status") == 1
    p1, L1, E1 = plant.get("p_tot_I"), plant.get("L_tot_I"), plant.get("E_tot")
    scale_p = np.linalg.norm(p0) + 1e-3 * 372  # p may be ~0: compare to 1 mm/s of the chaser
    assert np.linalg.norm(p1 - p0) < 1e-9 * scale_p
    assert np.linalg.norm(L1 - L0) < 1e-9 * np.linalg.norm(L0)
    assert E1 < E0  # a plastic impact loses kinetic energy
    # rigidly held afterwards: G stays on E, relative attitude constant
    def offset_E():  # G relative to E, in E: constant for a rigid grip
        return quat.rotate(quat.conj(plant.get("q_O_E")), plant.get("r_G_O") - plant.get("r_E_O"))

    d0 = offset_E()
    q_E_G0 = quat.mul(quat.conj(plant.get("q_O_E")), plant.get("q_O_G"))
    for _ in range(100):
        plant.step(0.01)
    assert np.linalg.norm(offset_E() - d0) < 1e-9
    q_E_G = quat.mul(quat.conj(plant.get("q_O_E")), plant.get("q_O_G"))
    assert quat.angle_between(q_E_G, q_E_G0) < 1e-9
    w_EO_O = quat.rotate(plant.get("q_O_E"), plant.get("w_EO_E"))
    v_rigid = plant.get("v_E_O") + np.cross(w_EO_O, plant.get("r_G_O") - plant.get("r_E_O"))
    assert np.linalg.norm(plant.get("v_G_O") - v_rigid) < 1e-9
    # and the capture sticks even if the gripper command drops
    plant.set("grip", False)
    plant.step(0.01)
    assert plant.get("captured") == 1


def test_capture_refused_when_too_far(lib):
    plant = scenario_plant(lib, **FREE)  # default start: E is 0.3 m short of G
    plant.initialize()
    plant.set("grip", True)
    plant.step(0.01)
    assert plant.get("captured") == 0 and plant.get("capture_status") == 2
    plant.set("grip", False)
    plant.step(0.01)
    assert plant.get("capture_status") == 0


def test_capture_refused_when_closing_too_fast(lib):
    plant = _grasp_ready(lib, w_TO_T0=(0.0, 0.0, 0.0), v_T_O0=(-0.2, 0.0, 0.0))
    plant.set("grip", True)
    plant.step(0.001)
    assert plant.get("captured") == 0 and plant.get("capture_status") == 3


def test_stacked_tree_matches_pinocchio_with_target_on_link_7(lib):
    plant = _grasp_ready(lib, slosh_enabled=False, flex_enabled=False)
    plant.set("grip", True)
    plant.step(0.01)
    assert plant.get("captured") == 1
    nq, nv, _ = plant.dims()
    assert nv == 13  # one tree: bus + 7 joints, the target carried by link 7
    q_O_E, q_O_T = plant.get("q_O_E"), plant.get("q_O_T")
    r_T_E = quat.rotate(quat.conj(q_O_E), plant.get("r_T_O") - plant.get("r_E_O"))
    q_E_T = quat.mul(quat.conj(q_O_E), q_O_T)
    model = am.build_model(chaser_body(plant_parameters()), target_body(), r_T_E, q_E_T)
    model.gravity.linear[:] = 0.0
    data = model.createData()
    rng = np.random.default_rng(11)
    P = c_to_pin_v_perm(13)
    for _ in range(20):
        q_pin = pin.randomConfiguration(model, -np.pi * np.ones(model.nq), np.pi * np.ones(model.nq))
        q_pin[:3] = rng.normal(size=3)
        q_pin[3:7] = pin.Quaternion(*rng.normal(size=4)).normalized().coeffs()
        v_pin = rng.normal(size=13)
        q_c = pin_to_c_q(q_pin)
        v_c = np.zeros(13)
        v_c[P] = v_pin
        H_pin = pin.crba(model, data, q_pin)
        H_pin = np.triu(H_pin) + np.triu(H_pin, 1).T
        H_c = plant.crba(q_c)[np.ix_(P, P)]
        assert np.max(np.abs(H_c - H_pin)) < 1e-9 * np.max(np.abs(H_pin))
        b_c = plant.rnea(q_c, v_c)[P]
        b_pin = pin.nle(model, data, q_pin, v_pin)
        assert np.max(np.abs(b_c - b_pin)) < 1e-9 * np.max(np.abs(b_pin))

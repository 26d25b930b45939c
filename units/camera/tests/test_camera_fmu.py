"""The camera FMU: fits its slot contract, passes fmpy validate, measures the
target through the FMI interface like the plain model does."""
import os

import numpy as np
import pytest

from proxops.units.build import build_unit
from proxops.units.camera import testing
from proxops.units.camera.tests import scenario_configs as cameras
from proxops.units.camera.model import CameraModel
from proxops.units.common import quaternion as quat
from proxops.units.common.tests.fmu_helpers import Driven
from proxops.units.common.tests.twin_checks import check_fmu_fits_slot


@pytest.fixture(scope="module")
def fmu():
    return build_unit("camera")


def _driven(fmu, name: str, camera: str) -> Driven:
    """The FMU instantiated with the scenario's parameters of ``camera``."""
    d = Driven(fmu, instance_name=name)
    for key, value in cameras.fmu_parameters(camera).items():
        d.set(key, [value] if isinstance(value, str) else value)  # a String is one value
    return d


@pytest.fixture
def unit(fmu):
    d = _driven(fmu, "cs", "sc2_body")
    yield d
    d.close()


def test_fits_the_camera_slot_and_validates(fmu):
    check_fmu_fits_slot(fmu, "camera")


def _truth_inputs(model, k):
    q_O_T = quat.from_axis_angle([0, 1, 0], np.deg2rad(2.5 * 0.2 * k))  # 2.5 deg/s tumble, 5 Hz
    p = testing.poses_for(model, np.array([-1.85, 0.3, 0.0]), np.zeros(3), q_O_T=quat.IDENTITY)
    # chaser held in O, target turning: build the poses in O directly
    return type(p)(p.r_B_O, p.q_O_B, np.zeros(3), q_O_T)


def test_measures_the_tumbling_target_through_fmi(unit, tmp_path):
    unit.set("save_frames", [True])
    unit.set("frame_dir", [str(tmp_path)])   # the master's side channel (a String parameter)
    reference = CameraModel(cameras.sc2_body())
    p0 = _truth_inputs(reference, 0)
    unit.initialise(r_B_O=p0.r_B_O.tolist(), q_O_B=p0.q_O_B.tolist(), r_T_O=p0.r_T_O.tolist(),
                    q_O_T=p0.q_O_T.tolist())
    assert unit.get("valid") == [True] and unit.get("t_image") == [0.0]
    t, dt = 0.0, 0.2
    for k in range(1, 4):
        p = _truth_inputs(reference, k)
        for name in ("r_B_O", "q_O_B", "r_T_O", "q_O_T"):
            unit.set(name, getattr(p, name).tolist())
        unit.step(t, dt)
        r_true, q_true = reference.true_feature_pose(p)
        assert unit.get("valid") == [True]
        assert unit.get("t_image")[0] == pytest.approx(t)
        assert unit.get("n_markers")[0] >= 1 and 0.0 < unit.get("reproj_err")[0] < 2.0
        assert np.linalg.norm(np.array(unit.get("r_F_S", 3)) - r_true) < 0.01
        assert quat.angle_between(unit.get("q_S_F", 4), q_true) < np.deg2rad(1.0)
        t += dt
    files = sorted(f for f in os.listdir(tmp_path) if not f.startswith("."))
    frames = [f for f in files if f.endswith(".jpg")]
    assert frames[:2] == ["cs_0000000000000.jpg", "cs_0000200000000.jpg"] and len(frames) == 3
    # each frame with what the pipeline found in it
    assert [f for f in files if f not in frames] == [f[:-4] + ".annotations.json" for f in frames]


def test_bad_quaternion_input_is_named(unit):
    unit.initialise(q_O_T=[0.0, 0.0, 0.0, 0.0])
    assert any(s == 3 and "q_O_T" in m for s, m in unit.messages)


def test_fmu_state_rolls_back(unit):
    """get/set FMU state: stepping again from a snapshot gives the same bits
    (the matching prior and the latency queue are part of the state)."""
    reference = CameraModel(cameras.sc2_body())
    unit.set("latency", [0.3])
    p = _truth_inputs(reference, 0)
    unit.initialise(r_B_O=p.r_B_O.tolist(), q_O_B=p.q_O_B.tolist(), r_T_O=p.r_T_O.tolist(),
                    q_O_T=p.q_O_T.tolist())
    unit.step(0.0, 0.2)
    state = unit.slave.getFMUstate()
    runs = []
    for _ in range(2):
        unit.slave.setFMUstate(state)
        outs = []
        for k, t in enumerate((0.2, 0.4)):
            p = _truth_inputs(reference, k + 1)
            unit.set("q_O_T", p.q_O_T.tolist())
            unit.step(t, 0.2)
            outs.append(unit.get("r_F_S", 3) + unit.get("t_image") + unit.get("q_S_F", 4))
        runs.append(outs)
    unit.slave.freeFMUstate(state)
    assert runs[0] == runs[1]
    # published at the first communication point >= t_image + 0.3 s: t = 0.4 and 0.6
    assert runs[0][0][3] == 0.0 and runs[0][1][3] == 0.2


def test_body_and_arm_instances_side_by_side(fmu):
    """The FMU is used twice in one process (CS on C, AS on E): two instances
    with their own parameters measure their own feature frames."""
    body_ref, arm_ref = CameraModel(cameras.sc2_body()), CameraModel(cameras.sc2_arm())
    body, arm = _driven(fmu, "cs", "sc2_body"), _driven(fmu, "as", "sc2_arm")
    try:
        g = arm_ref.cfg.r_G_T
        p_arm = testing.poses_for(arm_ref, g + np.array([-0.4, 0.02, 0.05]), g + np.array([0.0, 0.0, 0.05]))
        p_body = _truth_inputs(body_ref, 1)
        for unit, p in ((body, p_body), (arm, p_arm)):
            unit.initialise(r_B_O=p.r_B_O.tolist(), q_O_B=p.q_O_B.tolist(), r_T_O=p.r_T_O.tolist(),
                            q_O_T=p.q_O_T.tolist())
        for unit, ref, p in ((body, body_ref, p_body), (arm, arm_ref, p_arm)):
            unit.step(0.0, 0.2)
            r_true, _ = ref.true_feature_pose(p)
            assert unit.get("valid") == [True]
            assert np.linalg.norm(np.array(unit.get("r_F_S", 3)) - r_true) < 0.01
        # the two feature frames are different points: the outputs differ accordingly
        assert np.linalg.norm(np.array(body.get("r_F_S", 3)) - np.array(arm.get("r_F_S", 3))) > 0.5
    finally:
        body.close()
        arm.close()


def test_bad_mounting_parameter_is_named(unit):
    unit.set("q_B_S", [0.0, 0.0, 0.0, 0.0])
    unit.initialise()
    assert any(s == 3 and "q_B_S" in m for s, m in unit.messages), unit.messages


def test_bad_marker_layout_is_one_line_naming_the_parameter(unit):
    n_T = cameras.fmu_parameters("sc2_body")["marker_n_T"]
    unit.set("marker_n_T", [0.0, 0.0, 0.0] + list(n_T[3:]))  # row 1 on no face
    unit.initialise()
    errors = [m for s, m in unit.messages if s == 3]
    assert len(errors) == 1 and "marker_n_T" in errors[0] and "row 1" in errors[0] and "\n" not in errors[0]


def test_non_finite_position_input_is_named(unit):
    unit.initialise(r_T_O=[float("nan"), 0.0, 0.0])
    assert any(s == 3 and "r_T_O" in m for s, m in unit.messages), unit.messages


def test_scenario_parameters_reach_the_fmu(fmu):
    """Every spacecraft parameter a scenario sets reaches the model under its
    slave name: the SC1 body camera set through FMI measures what the plain
    model built from the same parameters measures."""
    from proxops.units.camera.geometry import Poses
    reference = CameraModel(cameras.sc1_body())
    d = _driven(fmu, "sc1_cs", "sc1_body")
    try:
        p = Poses(np.array([-5.1, 0.0, 0.0]), quat.IDENTITY.copy(), np.zeros(3), quat.IDENTITY.copy())
        d.initialise(r_B_O=p.r_B_O.tolist())
        expected = reference.step(0.0, p, 0.0)
        assert d.get("valid") == [True] and d.get("n_markers") == [10]
        assert d.get("r_F_S", 3) == pytest.approx(expected["r_F_S"].tolist(), abs=1e-9)
    finally:
        d.close()


def test_reinitialised_camera_leaves_no_frame_in_flight(unit, tmp_path):
    """A master iterates the initial exchange: every set in initialisation mode
    re-runs setup + initial, and with a latency beyond the step each of them
    starts its frame in a worker. The old frame is waited for and dropped
    (it wrote the same file as the new one: a run lost its camera at t = 0.2 s),
    so stepping on is clean and each frame's file is there once."""
    reference = CameraModel(cameras.sc2_body())
    unit.set("latency", [0.25])
    unit.set("save_frames", [True])
    unit.set("frame_dir", [str(tmp_path)])
    unit.slave.setupExperiment(startTime=0.0)
    unit.slave.enterInitializationMode()
    p = _truth_inputs(reference, 0)
    for _ in range(4):  # set, get: what the master's initial iteration does
        unit.set("r_T_O", p.r_T_O.tolist())
        unit.set("q_O_T", p.q_O_T.tolist())
        unit.set("r_B_O", p.r_B_O.tolist())
        unit.set("q_O_B", p.q_O_B.tolist())
        unit.get("valid")
    unit.slave.exitInitializationMode()
    for k, t in enumerate((0.0, 0.2, 0.4, 0.6)):
        unit.step(t, 0.2)
    assert unit.get("valid")[0]  # the frame of 0.2 s, published at 0.6 s
    errors = [m for status, m in unit.messages if status >= 3]
    assert errors == []
    names = sorted(f.name for f in tmp_path.iterdir())
    assert [n for n in names if n.startswith(".")] == []  # no dot-file left behind
    assert sum(n.endswith(".jpg") for n in names) == 3  # 0, 0.2 and 0.4 s (0.6 s is taken next step)

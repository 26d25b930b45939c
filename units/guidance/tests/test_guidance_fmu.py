"""The guidance FMU: slot fit, references equal to the Python guidance's,
timeline, errors named by input or parameter, and the slot's conformance check."""
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from proxops.units.common.contract import find_contract
from proxops.units.common.gnc import Estimates
from proxops.units.common.tests.fmu_helpers import Driven, driven_instance, fmu_fixtures
from proxops.units.common.tests.scenario_data import guidance_config, loop_case, start_estimates
from proxops.units.common.tests.twin_checks import assert_conforms, check_fmu_fits_slot, check_test_slave
from proxops.units.guidance.model import Guidance

SC2 = loop_case("sc2")   # scenarios/sc2_leo.toml

OUTPUTS = [(p.name, p.size) for p in find_contract("guidance").outputs]


fmu, unit = fmu_fixtures("guidance", "sc2", "guidance")


def test_fits_the_guidance_slot_and_validates(fmu):
    check_fmu_fits_slot(fmu, "guidance")


def test_passes_the_slot_conformance_check(fmu):
    assert_conforms(fmu, "guidance")


@pytest.mark.parametrize("preset,dt", [("sc2", 0.02), ("sc1", 0.05)])
def test_fmu_references_are_the_python_guidances(fmu, preset, dt):
    sc = loop_case(preset)
    unit = driven_instance(fmu, preset, "guidance")
    try:
        inputs = start_estimates(sc, w_TO_T=sc.w_TO_T0.tolist())
        unit.initialise(**inputs)
        gd = Guidance(guidance_config(preset))
        est = Estimates.from_ports(inputs)
        refs = gd.initial(0.0, est).as_ports()
        for k in range(5):
            unit.step(dt * k, dt)
            refs = gd.step(dt * k, dt, est).as_ports()
        for name, n in OUTPUTS:
            expected = np.atleast_1d(refs[name]).tolist()
            assert unit.get(name, n) == expected, name     # bit for bit
        assert np.max(np.abs(refs["qd_ref"])) > 1e-6      # the arm is sent towards the target
        assert not any(status >= 3 for status, _ in unit.messages)
    finally:
        unit.close()


def test_phases_and_gripper_follow_the_timeline(unit):
    for name, value in (("t_point_s", 0.2), ("t_grasp_s", 0.4), ("capture_duration_s", 0.2)):
        unit.set(name, value)
    unit.initialise(**start_estimates(SC2))
    seen = []
    for k in range(8):
        unit.step(0.1 * k, 0.1)
        seen.append((round(0.1 * (k + 1), 6), unit.get("phase")[0], unit.get("grip")[0]))
    assert seen[:3] == [(0.1, 0, False), (0.2, 0, False), (0.3, 0, False)]
    assert seen[3][1:] == (1, True) and seen[4][1:] == (1, True)
    assert all(s[1:] == (2, True) for s in seen[5:])


def test_post_capture_holds_the_bus_where_it_is_at_the_switch(unit):
    for name, value in (("t_point_s", 0.2), ("t_grasp_s", 0.4), ("capture_duration_s", 0.2)):
        unit.set(name, value)
    inputs = start_estimates(SC2)
    unit.initialise(**inputs)
    for k in range(5):
        unit.step(0.1 * k, 0.1)
    moved = [-2.45, 0.01, 0.0]                 # the bus estimate at the switch
    unit.set("r_C_O_est", moved)
    unit.step(0.5, 0.1)                        # -> 0.6 s: phase B
    assert unit.get("phase") == [2]
    assert unit.get("r_C_O_ref", 3) == moved
    unit.set("r_C_O_est", [-2.40, 0.0, 0.0])   # later estimates do not move the hold
    unit.step(0.6, 0.1)
    assert unit.get("r_C_O_ref", 3) == moved


def test_inconsistent_timeline_is_reported(unit):
    unit.set("t_point_s", 30.0)
    unit.initialise(**start_estimates(SC2))
    assert any(status == 3 and "t_point" in msg for status, msg in unit.messages)


@pytest.mark.parametrize("name,value", [("arm_lengths_m", [0.19, 0.0, 0.8, 0.21, 0.16]),
                                        ("q_C_A0", [1.0, 0.0, 1.0, 0.0])])
def test_a_bad_arm_parameter_is_one_line_naming_it(unit, name, value):
    unit.set(name, value)
    unit.initialise(**start_estimates(SC2))
    errors = [msg for status, msg in unit.messages if status == 3]
    assert len(errors) == 1 and f"parameter {name}" in errors[0] and "Traceback" not in errors[0]


def test_placeholder_arm_runs_and_warns_once_naming_it(fmu):
    bare = Driven(fmu)   # the start values: a placeholder arm
    try:
        bare.initialise(**start_estimates(SC2))
        assert not any(status >= 3 for status, _ in bare.messages)
        warnings = [msg for status, msg in bare.messages if status == 1]
        assert len(warnings) == 1 and "arm_lengths_m" in warnings[0]
    finally:
        bare.close()


def test_initialisation_before_the_estimates_exist_gives_no_reference(unit):
    inputs = start_estimates(SC2)
    unit.initialise(**dict(inputs, q_O_C_est=[0.0] * 4, q_O_T_est=[0.0] * 4, q_O_G_est=[0.0] * 4))
    assert not any(status >= 3 for status, _ in unit.messages)
    assert unit.get("q_O_C_ref", 4) == [0.0] * 4 and unit.get("grip") == [False]
    for name, value in inputs.items():   # the real estimates arrive before the first step
        unit.set(name, value)
    unit.step(0.0, 0.02)
    assert unit.get("r_C_O_ref", 3) == SC2.r_C_O0.tolist()
    np.testing.assert_allclose(unit.get("q_O_C_ref", 4), SC2.q_O_C0, atol=1e-15)


def test_non_finite_estimate_is_an_error_naming_the_input(unit):
    unit.initialise(**start_estimates(SC2))
    unit.set("r_G_O_est", [float("nan"), 0.0, 0.0])
    with pytest.raises(FMICallException):  # Discard, not Fatal: the instance survives
        unit.step(0.0, 0.02)
    assert any(status == 3 and "r_G_O_est" in msg for status, msg in unit.messages)


def test_behaviour_checks_catch_a_wayward_guidance(tmp_path):
    report = check_test_slave(tmp_path, "wayward_guidance", "guidance",
                              "proxops.units.guidance.tests.wayward_slave:WaywardGuidanceSlave")
    failed = [f.message for f in report.failures]
    assert not report.passed
    assert any("holds_the_rest_pose" in m and "joints" in m for m in failed), failed
    assert any("reaches_the_grasp_point" in m and "gripper" in m for m in failed), failed


def test_no_reference_until_the_target_relative_fix_then_from_that_estimate(unit):
    """Before the navigation's first target-relative fix (tc_valid false) the
    guidance gives "no reference" (zero attitude quaternions); the bus hold is
    taken from the first valid estimate, not from the ones before it."""
    inputs = start_estimates(SC2)
    unit.initialise(**inputs, tc_valid=False)
    assert unit.get("q_O_C_ref", 4) == [0.0] * 4
    unit.set("r_C_O_est", [-4.0, 1.0, 2.0])          # the GNSS-based estimate, metres off
    unit.step(0.0, 0.1)
    assert unit.get("q_O_C_ref", 4) == [0.0] * 4
    unit.set("r_C_O_est", inputs["r_C_O_est"])
    unit.set("tc_valid", True)
    unit.step(0.1, 0.1)
    assert unit.get("r_C_O_ref", 3) == inputs["r_C_O_est"]
    assert unit.get("q_O_C_ref", 4) != [0.0] * 4
    assert not any(status >= 3 for status, _ in unit.messages)

"""The combined law's FMU: slot fit, commands equal to the Python law's for the
guidance's references, errors named by input or parameter."""
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from proxops.units.common.gnc import Estimates
from proxops.units.common.tests.fmu_helpers import Driven, driven_instance, fmu_fixtures
from proxops.units.common.tests.scenario_data import (controller_config, guidance_config, loop_case,
                                                      start_estimates)
from proxops.units.common.tests.twin_checks import check_fmu_fits_slot
from proxops.units.control.controller import Controller, Reference
from proxops.units.guidance.model import Guidance

SC2 = loop_case("sc2")   # scenarios/sc2_leo.toml

COMMANDS = (("F_cmd_C", 3), ("tau_cmd_C", 3), ("tau_rw_cmd_C", 3), ("tau_q_cmd", 7), ("M_cmd_C", 3))


fmu, unit = fmu_fixtures("control", "sc2", "control")


def _declared(unit, values: dict) -> dict:
    """The inputs the FMU has: it leaves out the optional ones the law does not read."""
    return {k: v for k, v in values.items() if k in unit.vr or f"{k}[1]" in unit.vr}


def _set_refs(unit, refs: dict):
    for name, value in _declared(unit, refs).items():
        if name != "grip":
            unit.set(name, np.atleast_1d(value).tolist())


def test_fits_the_control_slot_and_validates(fmu):
    check_fmu_fits_slot(fmu, "control")


def test_declares_only_the_optional_inputs_the_law_reads(fmu):
    from fmpy import read_model_description
    from proxops.units.common.contract import find_contract
    names = {v.name.split("[")[0] for v in read_model_description(str(fmu)).modelVariables
             if v.causality == "input"}
    optional = {p.name for p in find_contract("control").inputs if p.optional}
    # the post-capture model places the target from its pose estimate; the law
    # feeds the bus and joint accelerations and rates forward; it switches at
    # capture, waits for the target-relative fix and manages the wheels' momentum
    assert optional & names == {"r_T_O_est", "q_O_T_est", "v_C_O_ref", "a_C_O_ref", "w_CO_C_ref",
                                "dw_CO_C_ref", "qdd_ref", "phase", "tc_valid", "h_rw_C"}
    assert {p.name for p in find_contract("control").inputs if p.required} <= names


def test_on_the_rest_references_nothing_is_commanded(unit):
    inputs = start_estimates(SC2)
    refs = Guidance(guidance_config("sc2", t_start_s=10.0)).initial(
        0.0, Estimates.from_ports(inputs)).as_ports()
    unit.initialise(**_declared(unit, inputs))
    _set_refs(unit, refs)
    for k in range(8):
        unit.step(0.1 * k, 0.1)
        for port, n in COMMANDS:
            assert np.max(np.abs(unit.get(port, n))) < 1e-12, port
    assert not any(status >= 3 for status, _ in unit.messages)


@pytest.mark.parametrize("preset,dt", [("sc2", 0.02), ("sc1", 0.05)])
def test_fmu_commands_are_the_python_laws_for_the_guidance_references(fmu, preset, dt):
    sc = loop_case(preset)
    unit = driven_instance(fmu, preset, "control")
    try:
        inputs = start_estimates(sc, w_TO_T=sc.w_TO_T0.tolist())
        est = Estimates.from_ports(inputs)
        gd = Guidance(guidance_config(preset))
        refs = gd.initial(0.0, est).as_ports()
        unit.initialise(**_declared(unit, inputs))
        _set_refs(unit, refs)
        ctl = Controller(controller_config(preset))
        ctl.initial(0.0, est, Reference.from_ports(refs))
        for k in range(5):
            refs = gd.step(dt * k, dt, est).as_ports()
            _set_refs(unit, refs)
            unit.step(dt * k, dt)
            cmd = ctl.step(dt * k, dt, est, Reference.from_ports(refs))
        for port, n in COMMANDS:
            np.testing.assert_array_equal(unit.get(port, n), getattr(cmd, port), err_msg=port)
        assert np.max(np.abs(cmd.tau_q_cmd)) > 1e-5  # the arm is moving towards the target
        assert not any(status >= 3 for status, _ in unit.messages)
    finally:
        unit.close()


def test_post_capture_phase_commands_no_force(unit):
    inputs = start_estimates(SC2, w_TO_T=SC2.w_TO_T0.tolist())
    gd = Guidance(guidance_config("sc2"))
    refs = gd.initial(0.0, Estimates.from_ports(inputs)).as_ports()
    refs["r_C_O_ref"] = refs["r_C_O_ref"] + [0.01, 0.0, 0.0]   # the bus 1 cm off its reference
    unit.initialise(**_declared(unit, inputs))
    _set_refs(unit, dict(refs, phase=0))
    unit.step(0.0, 0.02)
    assert np.max(np.abs(unit.get("F_cmd_C", 3))) > 0.0   # phase A: the bus is held by force
    _set_refs(unit, dict(refs, phase=2))
    unit.step(0.02, 0.02)
    assert unit.get("F_cmd_C", 3) == [0.0, 0.0, 0.0] and unit.get("tau_cmd_C", 3) == [0.0] * 3


@pytest.mark.parametrize("name,value", [("m_C_kg", 0.0), ("I_C_C", [200.0, 200.0, -140.0, 0.0, 0.0, 0.0]),
                                        ("q_C_A0", [0.0] * 4), ("arm_lengths_m", [0.2, 0.0, 0.8, 0.2, 0.2]),
                                        ("m_T_kg", 0.0), ("q_T_G", [2.0, 0.0, 0.0, 0.0])])
def test_a_missing_or_bad_spacecraft_parameter_is_one_line_naming_it(unit, name, value):
    unit.set(name, value)
    unit.initialise(**_declared(unit, start_estimates(SC2)))
    errors = [msg for status, msg in unit.messages if status == 3]
    assert len(errors) == 1 and f"parameter {name}" in errors[0] and "Traceback" not in errors[0]


def test_placeholder_start_values_run_and_warn_once_naming_them(fmu):
    bare = Driven(fmu)   # the start values: placeholders, no spacecraft
    try:
        bare.initialise(**_declared(bare, start_estimates(SC2)))
        assert not any(status >= 3 for status, _ in bare.messages)
        warnings = [msg for status, msg in bare.messages if status == 1]
        assert len(warnings) == 1 and "m_C_kg" in warnings[0] and "I_T" in warnings[0]
    finally:
        bare.close()


def test_scenario_values_leave_no_placeholder(unit):
    unit.initialise(**_declared(unit, start_estimates(SC2)))
    assert not any(status >= 1 for status, _ in unit.messages)


def test_a_release_threshold_above_the_engage_threshold_is_reported_by_name(unit):
    unit.set("thr_torque_on_Nm", 0.01)
    unit.set("thr_torque_off_Nm", 0.02)
    unit.initialise(**_declared(unit, start_estimates(SC2)))
    assert any(status == 3 and "thr_torque_off_Nm" in msg for status, msg in unit.messages)


@pytest.mark.parametrize("name,value,named", [("qd_est", [float("nan")] + [0.0] * 6, "qd_est"),
                                              ("phase", 7, "'phase'")])
def test_a_bad_input_is_an_error_naming_it(unit, name, value, named):
    """A non-finite estimate, an unknown phase."""
    inputs = start_estimates(SC2)
    unit.initialise(**_declared(unit, inputs))
    _set_refs(unit, Guidance(guidance_config("sc2")).initial(
        0.0, Estimates.from_ports(inputs)).as_ports())
    unit.set(name, value)
    with pytest.raises(FMICallException):  # Discard, not Fatal: the instance survives
        unit.step(0.0, 0.02)
    assert any(status == 3 and named in msg for status, msg in unit.messages)


def test_initialisation_before_the_references_exist_is_not_an_error(unit):
    """A master may exchange inputs in rounds: the guidance gives zero
    quaternions until it has estimates; the law commands nothing meanwhile."""
    inputs = start_estimates(SC2)
    unit.initialise(**_declared(unit, {**inputs, **{k: v.tolist() if hasattr(v, "tolist") else v
                                                    for k, v in Guidance.idle().items() if k != "grip"}}))
    assert not any(status >= 3 for status, _ in unit.messages)
    assert unit.get("tau_q_cmd", 7) == [0.0] * 7 and unit.get("F_cmd_C", 3) == [0.0] * 3


def test_a_reference_that_never_arrives_is_an_error_at_the_first_step(unit):
    unit.initialise(**_declared(unit, {**start_estimates(SC2), **{k: v.tolist() if hasattr(v, "tolist") else v
                                                          for k, v in Guidance.idle().items() if k != "grip"}}))
    with pytest.raises(FMICallException):
        unit.step(0.0, 0.02)
    assert any(status == 3 and "q_O_C_ref" in msg for status, msg in unit.messages)


def test_fmu_state_round_trip_keeps_the_split_state_and_the_stacked_model(unit):
    """getFMUstate/serialize/setFMUstate: the split's hysteresis flags, and the
    post-capture model built after the snapshot, are restored, so a replay
    gives the same commands bit for bit."""
    unit.set("thr_torque_on_Nm", 0.01)
    inputs = start_estimates(SC2, w_TO_T=SC2.w_TO_T0.tolist())
    inputs["w_CO_C_est"] = [0.0, 0.01, -0.005]     # the bus turning: the law asks for torque
    refs = Guidance(guidance_config("sc2")).initial(0.0, Estimates.from_ports(inputs)).as_ports()
    unit.initialise(**_declared(unit, inputs))
    _set_refs(unit, dict(refs, phase=0))
    for k in range(5):
        unit.step(0.02 * k, 0.02)
    slave = unit.slave
    blob = slave.serializeFMUstate(slave.getFMUstate())

    def replay():
        out = []
        for k, phase in ((5, 0), (6, 0), (7, 2), (8, 2)):
            unit.set("phase", phase)
            unit.step(0.02 * k, 0.02)
            out.append([unit.get(port, n) for port, n in COMMANDS])
        return out

    first = replay()
    assert any(max(abs(x) for x in step[1]) > 0.0 for step in first[:2])   # thruster torque in A
    slave.setFMUstate(slave.deSerializeFMUstate(blob))
    assert replay() == first
    assert not any(status >= 3 for status, _ in unit.messages)


def test_nothing_is_commanded_until_the_target_relative_fix(unit):
    """tc_valid false: idle commands (no error, even on idle references); true:
    the law acts."""
    inputs = start_estimates(SC2)
    refs = Guidance(guidance_config("sc2")).initial(0.0, Estimates.from_ports(inputs)).as_ports()
    refs["r_C_O_ref"] = refs["r_C_O_ref"] + [0.5, 0.0, 0.0]   # the bus 0.5 m off its reference
    unit.initialise(**_declared(unit, inputs), tc_valid=False)
    _set_refs(unit, {k: v for k, v in Guidance.idle().items()})
    unit.step(0.0, 0.02)
    _set_refs(unit, refs)
    unit.step(0.02, 0.02)
    for port, n in COMMANDS:
        assert unit.get(port, n) == [0.0] * n, port
    unit.set("tc_valid", True)
    unit.step(0.04, 0.02)
    assert np.max(np.abs(unit.get("F_cmd_C", 3))) > 0.0
    assert not any(status >= 3 for status, _ in unit.messages)

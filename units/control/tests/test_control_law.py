import numpy as np
import pinocchio as pin
import pytest

from proxops.units.common import arm_model, quaternion as quat
from proxops.units.common.gnc import BaseReference, BaseState
from proxops.units.common.nominal import ANG, JNT, LIN, NominalModel
from proxops.units.common.tests.scenario_data import controller_config, loop_case
from proxops.units.control import law
from proxops.units.control.law import ComputedTorqueLaw

SC2 = loop_case("sc2")                  # the nominal bodies and start of scenarios/sc2_leo.toml
G_A = controller_config("sc2").gains_A  # its Table 6 gains


def _random_base(rng) -> BaseState:
    return BaseState(rng.normal(size=3), 0.01 * rng.normal(size=3),
                     quat.normalize(rng.normal(size=4)), 0.01 * rng.normal(size=3))


def test_at_rest_on_the_set_point_nothing_is_commanded():
    rng = np.random.default_rng(21)
    x = BaseState(rng.normal(size=3), np.zeros(3), quat.normalize(rng.normal(size=4)), np.zeros(3))
    ref = BaseReference.hold(x.r_C_O, x.q_O_C)
    q = SC2.q0_rad
    a_w = law.attitude_virtual_input(x, ref, G_A)
    a_v = law.position_virtual_input(x, ref, G_A)
    a_q = law.joint_virtual_input(q, np.zeros(7), q, np.zeros(7), np.zeros(7), G_A)
    gen = ComputedTorqueLaw(NominalModel(SC2.chaser)).generalised_forces(x, q, np.zeros(7), a_v, a_w, a_q)
    np.testing.assert_allclose(gen, 0.0, atol=1e-12)


def test_with_zero_tracking_error_only_the_compensation_terms_are_commanded():
    """Moving exactly along the reference: the command is Ĉ + Ĥ·(feed-forward)."""
    rng = np.random.default_rng(22)
    model = NominalModel(SC2.chaser)
    x = _random_base(rng)
    q, qd, qdd = SC2.q0_rad, 0.1 * rng.normal(size=7), 0.05 * rng.normal(size=7)
    w_d = x.w_CO_C  # reference attitude = actual, so C_d = C
    ref = BaseReference(x.r_C_O, x.v_C_O, np.zeros(3), x.q_O_C, w_d, np.zeros(3))
    a_w = law.attitude_virtual_input(x, ref, G_A)
    a_v = law.position_virtual_input(x, ref, G_A)
    a_q = law.joint_virtual_input(q, qd, q, qd, qdd, G_A)
    np.testing.assert_allclose(a_w, 0.0, atol=1e-15)
    np.testing.assert_allclose(a_q, qdd, atol=1e-15)
    # a_v is the body-frame derivative of a constant inertial velocity: -ω × v_C
    v_C = quat.rotate(quat.conj(x.q_O_C), x.v_C_O)
    np.testing.assert_allclose(a_v, -np.cross(x.w_CO_C, v_C), atol=1e-15)
    gen = ComputedTorqueLaw(model).generalised_forces(x, q, qd, a_v, a_w, a_q)
    q_pin = model.configuration(x.r_C_O, x.q_O_C, q)
    v_pin = model.velocity(x.v_C_O, x.w_CO_C, qd, x.q_O_C)
    expected = model.bias(q_pin, v_pin) + model.mass_matrix(q_pin) @ np.concatenate((a_v, a_w, qdd))
    np.testing.assert_allclose(gen, expected, atol=1e-12)


def test_pd_terms_push_towards_the_reference():
    x = BaseState(np.zeros(3), np.zeros(3), quat.IDENTITY, np.zeros(3))
    small = quat.from_axis_angle([0.0, 0.0, 1.0], 0.01)
    ref = BaseReference.hold([0.1, 0.0, 0.0], small)
    a_w = law.attitude_virtual_input(x, ref, G_A)
    a_v = law.position_virtual_input(x, ref, G_A)
    assert a_w[2] == pytest.approx(G_A.kp_att[2] * 0.01, rel=1e-4)  # 2 η0 η ≈ angle
    assert a_v[0] == pytest.approx(G_A.kp_pos[0] * 0.1)
    moving = BaseState(np.zeros(3), np.zeros(3), quat.IDENTITY, np.array([0.0, 0.0, 0.02]))
    a_w = law.attitude_virtual_input(moving, BaseReference.hold(np.zeros(3), quat.IDENTITY), G_A)
    assert a_w[2] == pytest.approx(-G_A.kd_att[2] * 0.02)


def test_computed_torque_produces_the_commanded_accelerations_on_its_own_model():
    rng = np.random.default_rng(23)
    model = NominalModel(SC2.chaser)
    x = _random_base(rng)
    q, qd = SC2.q0_rad + 0.1 * rng.normal(size=7), 0.1 * rng.normal(size=7)
    a_v, a_w, a_q = rng.normal(size=3), rng.normal(size=3), rng.normal(size=7)
    gen = ComputedTorqueLaw(model).generalised_forces(x, q, qd, a_v, a_w, a_q)
    q_pin = model.configuration(x.r_C_O, x.q_O_C, q)
    v_pin = model.velocity(x.v_C_O, x.w_CO_C, qd, x.q_O_C)
    acc = pin.aba(model.model, model.data, q_pin, v_pin, gen)
    np.testing.assert_allclose(acc, np.concatenate((a_v, a_w, a_q)), atol=1e-9)


def _stack_case(seed):
    """SC2 stack at a random bus state: (model, x, q, qd, rng)."""
    rng = np.random.default_rng(seed)
    r_T_E, q_E_T = arm_model.grasp_pose_in_E(SC2.target)
    stack = NominalModel(SC2.chaser, SC2.target, r_T_E, q_E_T)
    return stack, _random_base(rng), SC2.q0_rad, 0.05 * rng.normal(size=7), rng


def _stack_accelerations(stack, x, q, qd, gen):
    q_pin = stack.configuration(x.r_C_O, x.q_O_C, q)
    v_pin = stack.velocity(x.v_C_O, x.w_CO_C, qd, x.q_O_C)
    return pin.aba(stack.model, stack.data, q_pin, v_pin, gen)


def test_post_capture_law_has_no_force_and_still_delivers_attitude_and_joint_accelerations():
    stack, x, q, qd, rng = _stack_case(24)
    a_w, a_q = rng.normal(size=3), rng.normal(size=7)
    gen = ComputedTorqueLaw(stack).generalised_forces_no_force_rows(x, q, qd, a_w, a_q)
    np.testing.assert_array_equal(gen[LIN], 0.0)
    acc = _stack_accelerations(stack, x, q, qd, gen)
    np.testing.assert_allclose(acc[ANG], a_w, atol=1e-9)
    np.testing.assert_allclose(acc[JNT], a_q, atol=1e-9)


def test_moment_about_the_com():
    np.testing.assert_allclose(law.torque_about_com([0, 0, 1.0], [1.0, 0, 0], [0, 0.5, 0]),
                               [0.0, 0.0, 1.5])


def test_gains_are_validated():
    with pytest.raises(ValueError, match="kp_joint"):
        law.Gains([0.1] * 3, [0.1] * 3, [0.1] * 6, [0.1] * 3, [0.1] * 3, [0.1] * 7)


def test_base_hold_keeps_its_position_when_the_estimate_buffer_changes():
    """The held base position is a copy, not a view on the estimate it came from."""
    import numpy as np
    estimate = np.array([-2.5, 0.0, 0.0])
    ref = BaseReference.hold(estimate, [1.0, 0.0, 0.0, 0.0])
    estimate[:] = [-2.4, 0.1, 0.2]  # the next step writes new values into the same buffer
    assert np.array_equal(ref.r_O, [-2.5, 0.0, 0.0])


def test_post_capture_law_limits_the_bus_moment_and_keeps_the_joint_accelerations():
    # a stack far too heavy for the wheels: the bus moment is clipped to the limit
    # and the joint torques are those that, with the clipped moment, still give a_q
    stack, x, q, qd, rng = _stack_case(25)
    a_w, a_q = 10.0 * rng.normal(size=3), rng.normal(size=7)
    ctl = ComputedTorqueLaw(stack)
    free = ctl.generalised_forces_no_force_rows(x, q, qd, a_w, a_q)
    assert np.max(np.abs(free[ANG])) > 1.0          # the case the limit is for
    gen = ctl.generalised_forces_no_force_rows(x, q, qd, a_w, a_q, base_moment_limit_Nm=0.05)
    np.testing.assert_array_equal(gen[LIN], 0.0)
    assert np.max(np.abs(gen[ANG])) <= 0.05 + 1e-15
    np.testing.assert_allclose(_stack_accelerations(stack, x, q, qd, gen)[JNT], a_q, atol=1e-9)
    # below the limit nothing changes
    small = ctl.generalised_forces_no_force_rows(x, q, qd, 1e-6 * a_w, 0.0 * a_q, base_moment_limit_Nm=1e3)
    np.testing.assert_array_equal(small, ctl.generalised_forces_no_force_rows(x, q, qd, 1e-6 * a_w, 0.0 * a_q))

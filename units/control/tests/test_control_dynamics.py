"""Ĥ and Ĉ of the controller's nominal model.

Against the C plant's own CRBA/RNEA (its debug entry points, same SC2 parameters),
and against physics computed independently of either implementation: kinetic
energy and linear momentum summed body by body from the plain forward kinematics
of arm_model (finite differences of positions and attitudes), and the power
identity vᵀĈ = ½ vᵀ Ḣ v that any correct Coriolis term satisfies. RNEA/ABA
consistency checks the assembly (symmetrisation, zero gravity).
"""
import numpy as np
import pinocchio as pin
import pytest

from proxops.units.common import arm_model, quaternion as quat
from proxops.units.common.nominal import ANG, JNT, LIN, NominalModel
from proxops.units.common.tests.scenario_data import loop_case

# the nominal bodies and starts of scenarios/sc1_geo.toml and sc2_leo.toml
SC1, SC2 = loop_case("sc1"), loop_case("sc2")


def _bodies_O(chaser, r_C_O, q_O_C, q_rad):
    """[(mass, r_com_O, q_O_body, inertia_body)] for bus + 7 links, plain FK."""
    arm = chaser.arm
    out = [(chaser.mass_kg, r_C_O + quat.rotate(q_O_C, chaser.r_Ccom_C), q_O_C, chaser.inertia_C)]
    for k, (r_k_C, q_C_k) in enumerate(arm_model.joint_frames_C(arm, q_rad)[:7]):
        q_O_k = quat.mul(q_O_C, q_C_k)
        r_com = r_C_O + quat.rotate(q_O_C, r_k_C) + quat.rotate(q_O_k, arm.link_com_m(k))
        out.append((arm.link_masses_kg[k], r_com, q_O_k, arm.link_inertia(k)))
    return out


def _energy_and_momentum(chaser, q_pin, v_pin, h=1e-6):
    """Kinetic energy and linear momentum (in O) by central differences of plain FK."""
    m = NominalModel(chaser).model

    def state(sign):
        x = pin.integrate(m, q_pin, sign * h * v_pin)
        q_O_C = np.r_[x[6], x[3:6]]
        return _bodies_O(chaser, x[:3], q_O_C, x[7:])

    minus, plus = state(-1.0), state(+1.0)
    energy, momentum = 0.0, np.zeros(3)
    for (mass, r0, q0, inertia), (_, r1, q1, _) in zip(minus, plus):
        v = (r1 - r0) / (2 * h)
        w_body = quat.to_rotvec(quat.mul(quat.conj(q0), q1)) / (2 * h)
        energy += 0.5 * mass * v @ v + 0.5 * w_body @ inertia @ w_body
        momentum += mass * v
    return energy, momentum


def _random_state(rng, model):
    q_pin = arm_model.pin_configuration(rng.normal(size=3), quat.normalize(rng.normal(size=4)),
                                        rng.uniform(-2.0, 2.0, size=7))
    v_pin = np.concatenate((0.2 * rng.normal(size=6), 0.5 * rng.normal(size=7)))
    return q_pin, v_pin


@pytest.mark.parametrize("scenario", [SC1, SC2], ids=["sc1", "sc2"])
def test_mass_matrix_gives_the_kinetic_energy_and_momentum_of_the_bodies(scenario):
    nm = NominalModel(scenario.chaser)
    rng = np.random.default_rng(11)
    for _ in range(3):
        q_pin, v_pin = _random_state(rng, nm.model)
        H = nm.mass_matrix(q_pin)
        np.testing.assert_array_equal(H, H.T)
        energy, p_O = _energy_and_momentum(scenario.chaser, q_pin, v_pin)
        assert 0.5 * v_pin @ H @ v_pin == pytest.approx(energy, rel=1e-7)
        # the force rows of Ĥ v are the linear momentum, in C
        R_O_C = pin.Quaternion(q_pin[3:7]).toRotationMatrix()
        np.testing.assert_allclose(R_O_C @ (H @ v_pin)[LIN], p_O, rtol=1e-6, atol=1e-6)


def test_bias_satisfies_the_power_identity_and_has_no_gravity():
    nm = NominalModel(SC2.chaser)
    rng = np.random.default_rng(12)
    h = 1e-6
    for _ in range(3):
        q_pin, v_pin = _random_state(rng, nm.model)
        c = nm.bias(q_pin, v_pin)
        H_plus = nm.mass_matrix(pin.integrate(nm.model, q_pin, h * v_pin))
        H_minus = nm.mass_matrix(pin.integrate(nm.model, q_pin, -h * v_pin))
        H_dot = (H_plus - H_minus) / (2 * h)
        assert v_pin @ c == pytest.approx(0.5 * v_pin @ H_dot @ v_pin, rel=1e-6, abs=1e-9)
        np.testing.assert_allclose(nm.bias(q_pin, np.zeros(13)), 0.0, atol=1e-12)


def test_mass_matrix_and_bias_reproduce_inverse_and_forward_dynamics():
    nm = NominalModel(SC2.chaser)
    rng = np.random.default_rng(13)
    q_pin, v_pin = _random_state(rng, nm.model)
    a = rng.normal(size=13)
    tau = nm.mass_matrix(q_pin) @ a + nm.bias(q_pin, v_pin)
    np.testing.assert_allclose(tau, pin.rnea(nm.model, nm.data, q_pin, v_pin, a), atol=1e-9)
    np.testing.assert_allclose(pin.aba(nm.model, nm.data, q_pin, v_pin, tau), a, atol=1e-9)


def test_stacked_model_adds_the_target_mass():
    r_T_E, q_E_T = arm_model.grasp_pose_in_E(SC2.target)
    free = NominalModel(SC2.chaser)
    stack = NominalModel(SC2.chaser, SC2.target, r_T_E, q_E_T)
    q_pin = arm_model.pin_configuration(SC2.r_C_O0, SC2.q_O_C0, SC2.q0_rad)
    m_free = free.mass_matrix(q_pin)[0, 0]
    m_stack = stack.mass_matrix(q_pin)[0, 0]
    assert m_stack - m_free == pytest.approx(SC2.target.mass_kg, rel=1e-12)
    assert not free.stacked and stack.stacked
    # the joints now carry the target: joint 1's effective inertia grows
    assert stack.mass_matrix(q_pin)[JNT, JNT][0, 0] > free.mass_matrix(q_pin)[JNT, JNT][0, 0]
    assert np.all(np.isfinite(stack.mass_matrix(q_pin)[ANG, ANG]))


@pytest.fixture(scope="module")
def c_plant():
    from proxops.units.common.tests.scenario_data import SC2 as SC2_SCENARIO, instance_parameters
    from proxops.units.plant.cmodel import DebugPlant, load_library
    from proxops.units.plant.variables import SYSTEM_PARAMETERS
    sc2 = instance_parameters(SC2_SCENARIO, "plant", SYSTEM_PARAMETERS)  # the SC2 scenario's plant
    plant = DebugPlant(load_library(), **sc2, slosh_enabled=False, gravity=False)  # rigid Table 4 bus
    plant.initialize()
    return plant


def test_mass_matrix_and_bias_match_the_c_plants_own_dynamics(c_plant):
    """The plant's debug entry points (its C CRBA/RNEA, same SC2 parameters).

    The plant orders velocities [w, v, qd] (paper order), ours [v, w, qd]; its
    first 13 velocities are chaser + arm (the free target is a separate root).
    """
    from proxops.units.plant.cmodel import c_to_pin_v_perm, pin_to_c_q
    nm = NominalModel(SC2.chaser)
    P = c_to_pin_v_perm(13)
    nq, nv, _ = c_plant.dims()
    rng = np.random.default_rng(14)
    for _ in range(10):
        q_pin, v_pin = _random_state(rng, nm.model)
        q_c = c_plant.state()[:nq].copy()
        q_c[:14] = pin_to_c_q(q_pin)
        v_c = np.zeros(nv)
        v_c[P] = v_pin
        H_c = c_plant.crba(q_c)[:13, :13][np.ix_(P, P)]
        b_c = c_plant.rnea(q_c, v_c)[:13][P]
        np.testing.assert_allclose(nm.mass_matrix(q_pin), H_c, rtol=1e-9, atol=1e-9 * np.abs(H_c).max())
        np.testing.assert_allclose(nm.bias(q_pin, v_pin), b_c, rtol=1e-9, atol=1e-9 * np.abs(b_c).max())

"""The plant's C multibody algorithms against pinocchio on the same chaser + arm.

The plant tree also holds the free target (its own root, block-diagonal), so the
chaser + arm block is the first 13 velocities: bus [w, v] then joints 1..7.
"""
import numpy as np
import pinocchio as pin
import pytest

from proxops.units.common import arm_model as am

from proxops.units.plant.cmodel import c_to_pin_v_perm, pin_to_c_q
from proxops.units.plant.tests.scenario_plant import chaser_body, plant_parameters, scenario_plant, target_body

N_CONFIGS = 100
RTOL = 1e-9


def _rel(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


@pytest.fixture(scope="module")
def setup(lib):
    # slosh off: the bus is then the rigid Table 4 body that arm_model builds
    plant = scenario_plant(lib, slosh_enabled=False, gravity=False)
    plant.initialize()
    model = am.build_model(chaser_body(plant_parameters()))
    model.gravity.linear[:] = 0.0
    return plant, model, model.createData()


def _random_state(rng, model, plant):
    q_pin = pin.randomConfiguration(model, -np.pi * np.ones(model.nq), np.pi * np.ones(model.nq))
    q_pin[:3] = rng.normal(scale=3.0, size=3)
    q_pin[3:7] = pin.Quaternion(*rng.normal(size=4)).normalized().coeffs()
    v_pin = rng.normal(size=model.nv)
    nq, nv, _ = plant.dims()
    x = plant.state()
    q_c = x[:nq].copy()
    q_c[:14] = pin_to_c_q(q_pin)
    v_c = np.zeros(nv)
    v_c[c_to_pin_v_perm(13)] = v_pin
    return q_pin, v_pin, q_c, v_c


def test_mass_matrix_and_bias_match_pinocchio(setup):
    plant, model, data = setup
    rng = np.random.default_rng(2024)
    P = c_to_pin_v_perm(13)
    worst_H = worst_b = 0.0
    for _ in range(N_CONFIGS):
        q_pin, v_pin, q_c, v_c = _random_state(rng, model, plant)
        H_pin = pin.crba(model, data, q_pin)
        H_pin = np.triu(H_pin) + np.triu(H_pin, 1).T
        H_c = plant.crba(q_c)[:13, :13][np.ix_(P, P)]
        b_pin = pin.nle(model, data, q_pin, v_pin)
        b_c = plant.rnea(q_c, v_c)[:13][P]
        worst_H = max(worst_H, _rel(H_c, H_pin))
        worst_b = max(worst_b, _rel(b_c, b_pin))
    assert worst_H < RTOL, worst_H
    assert worst_b < RTOL, worst_b


def test_forward_dynamics_matches_pinocchio_aba(setup):
    plant, model, data = setup
    rng = np.random.default_rng(7)
    P = c_to_pin_v_perm(13)
    nv = plant.dims()[1]
    for _ in range(N_CONFIGS):
        q_pin, v_pin, q_c, v_c = _random_state(rng, model, plant)
        tau_pin = rng.normal(scale=5.0, size=13)
        tau_c = np.zeros(nv)
        tau_c[P] = tau_pin
        a_c = plant.aba(q_c, v_c, tau_c)[:13][P]
        a_pin = pin.aba(model, data, q_pin, v_pin, tau_pin)
        assert _rel(a_c, a_pin) < RTOL


def test_aba_consistent_with_crba_and_rnea_on_full_tree(lib):
    """Whole plant tree (slosh masses, flexible panels, free target): H a + b = tau."""
    plant = scenario_plant(lib, gravity=False)
    plant.initialize()
    nq, nv, nb = plant.dims()
    assert nb == 1 + 7 + 1 + 1 + 2  # bus, links, slosh mass, target, two panels
    rng = np.random.default_rng(3)
    x = plant.state()
    q = x[:nq] + 0.0
    q[7:14] = rng.uniform(-2, 2, 7)
    v = rng.normal(size=nv)
    tau = rng.normal(size=nv)
    a = plant.aba(q, v, tau)
    H = plant.crba(q)
    b = plant.rnea(q, v)
    np.testing.assert_allclose(H @ a + b, tau, rtol=0, atol=1e-9 * np.max(np.abs(tau)) * 100)
    assert np.all(np.linalg.eigvalsh(H) > 0)


def test_perturbed_parameters_reach_the_model(lib):
    """Change every chaser/arm parameter (masses, lengths, radius, CoM offset, full
    inertia with products, mount pose) in both descriptions: still 1e-9."""
    from proxops.units.common import quaternion as quat

    rng = np.random.default_rng(99)
    A = rng.normal(size=(3, 3)) * 10.0
    inertia = np.diag([230.0, 180.0, 150.0]) + 0.5 * (A + A.T)
    params = {**plant_parameters(), "m_C": 401.0, "r_Ccom_C": [0.03, -0.02, 0.05],
              "I_C_C": [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]],
              "l_arm": [0.25, 0.7, 0.9, 0.18, 0.2], "m_link": rng.uniform(0.5, 8.0, 7).tolist(), "r_link": 0.06,
              "r_A0_C": [0.65, 0.1, -0.2],
              "q_C_A0": quat.mul(am.Q_Z_TO_X, quat.from_axis_angle([1, 1, 0], 0.3)).tolist()}
    plant = scenario_plant(lib, **params, slosh_enabled=False, gravity=False)
    plant.initialize()
    model = am.build_model(chaser_body(params))
    model.gravity.linear[:] = 0.0
    data = model.createData()
    P = c_to_pin_v_perm(13)
    for _ in range(20):
        q_pin, v_pin, q_c, v_c = _random_state(rng, model, plant)
        H_pin = pin.crba(model, data, q_pin)
        H_pin = np.triu(H_pin) + np.triu(H_pin, 1).T
        assert _rel(plant.crba(q_c)[:13, :13][np.ix_(P, P)], H_pin) < RTOL
        assert _rel(plant.rnea(q_c, v_c)[:13][P], pin.nle(model, data, q_pin, v_pin)) < RTOL


def test_pose_outputs_match_the_shared_kinematics(lib):
    """r_E_O, q_O_E, r_G_O, q_O_G of the plant = arm_model FK from its own base and
    joint outputs, for random initial configurations."""
    from proxops.units.common import quaternion as quat

    rng = np.random.default_rng(5)
    chaser, target = chaser_body(plant_parameters()), target_body()
    for _ in range(10):
        q0 = rng.uniform(-2.5, 2.5, 7)
        q_O_C0, q_O_T0 = quat.normalize(rng.normal(size=4)), quat.normalize(rng.normal(size=4))
        plant = scenario_plant(lib, q0=q0, q_O_C0=q_O_C0, q_O_T0=q_O_T0, r_C_O0=rng.normal(size=3),
                           r_T_O0=rng.normal(size=3) + [3, 0, 0], qd0=rng.normal(scale=0.2, size=7),
                           v_C_O0=rng.normal(scale=0.05, size=3), w_CO_C0=rng.normal(scale=0.02, size=3))
        plant.initialize()
        plant.step(0.05)
        r_E, q_E = am.end_effector_O(chaser.arm, plant.get("r_C_O"), plant.get("q_O_C"), plant.get("q"))
        np.testing.assert_allclose(plant.get("r_E_O"), r_E, atol=1e-12)
        assert quat.angle_between(plant.get("q_O_E"), q_E) < 1e-7
        # twist of E relative to O from pinocchio with world = O
        model = am.build_model(chaser)
        data = model.createData()
        x = am.pin_configuration(plant.get("r_C_O"), plant.get("q_O_C"), plant.get("q"))
        v = am.pin_velocity(plant.get("v_C_O"), plant.get("w_CO_C"), plant.get("qd"), plant.get("q_O_C"))
        pin.forwardKinematics(model, data, x, v)
        pin.updateFramePlacements(model, data)
        ee = model.getFrameId("E")
        tw_world = pin.getFrameVelocity(model, data, ee, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        tw_local = pin.getFrameVelocity(model, data, ee, pin.ReferenceFrame.LOCAL)
        np.testing.assert_allclose(plant.get("v_E_O"), tw_world.linear, atol=1e-10)
        np.testing.assert_allclose(plant.get("w_EO_E"), tw_local.angular, atol=1e-10)
        r_G, q_G = am.grasp_point_O(target, plant.get("r_T_O"), plant.get("q_O_T"))
        np.testing.assert_allclose(plant.get("r_G_O"), r_G, atol=1e-12)
        assert quat.angle_between(plant.get("q_O_G"), q_G) < 1e-7


def test_target_com_offset_reaches_the_target_body(lib):
    """r_Tcom_T moves the target bus's CoM away from T (where the grapple, panels and
    markers stay): the target's free-joint block of H gets the coupling m [c]x of a
    body whose CoM is c from its frame origin (rigid panels on ±y cancel out)."""
    from proxops.units.common import quaternion as quat

    c = np.array([0.04, -0.03, 0.02])
    params = dict(slosh_enabled=False, gravity=False, flex_enabled=False)
    offset, centred = scenario_plant(lib, **params, r_Tcom_T=c.tolist()), scenario_plant(lib, **params)
    for plant in (offset, centred):
        plant.initialize()
    nq, nv, _ = offset.dims()
    assert nv == 13 + 6  # bus + joints, then the target's free joint [w, v]; rigid panels
    H = offset.crba(offset.state()[:nq])[13:19, 13:19]
    H0 = centred.crba(centred.state()[:nq])[13:19, 13:19]
    m_bus = float(offset.get("m_T")) - 2.0 * float(offset.get("m_panel"))
    coupling = m_bus * quat.skew(c)
    np.testing.assert_allclose(np.abs(H[:3, 3:]), np.abs(coupling), atol=1e-9 * m_bus)
    np.testing.assert_allclose(H0[:3, 3:], 0.0, atol=1e-9)
    np.testing.assert_allclose(H[3:, 3:], H0[3:, 3:], rtol=1e-12)   # same mass


def test_slosh_pendulum_matches_pinocchio_spherical_joint(lib):
    """The chaser + arm + slosh pendulum (the SC2 scenario's tank: ball joint at
    r_tank1_C, bob m at L d0 with 1e-4 m L^2 inertia) against pinocchio with a
    JointModelSpherical there; the pinocchio bus is Table 4's minus the bob at
    its rest point, as the plant's mass budget says. H, bias and ABA to 1e-9."""
    from proxops.units.plant import variables

    plant = scenario_plant(lib, gravity=False)
    plant.initialize()
    R = {v.name: np.array(v.start) for v in variables.VARIABLES if v.causality == "parameter"}
    R.update({k: np.atleast_1d(np.asarray(v, float)) for k, v in plant_parameters().items()})
    m_s, f_s = R["m_slosh"][0], R["f_slosh"][0]
    L = 9.80665 / (2 * np.pi * f_s) ** 2
    d0 = R["d_slosh0_C"][:3] / np.linalg.norm(R["d_slosh0_C"][:3])
    hinge = R["r_tank1_C"]
    rest = hinge + L * d0
    chaser = chaser_body(plant_parameters())
    total = am.rigid_bus_inertia(chaser)
    # bus = total minus the point mass at rest (parallel-axis bookkeeping about C)
    m_b = total.mass - m_s
    c_b = (total.mass * total.lever - m_s * rest) / m_b
    def about_origin(m, c, Ic):
        return Ic + m * (c @ c * np.eye(3) - np.outer(c, c))
    I_O = about_origin(total.mass, total.lever, total.inertia) - about_origin(m_s, rest, np.zeros((3, 3)))
    bus = pin.Inertia(m_b, c_b, I_O - m_b * (c_b @ c_b * np.eye(3) - np.outer(c_b, c_b)))
    model = am.build_model(chaser)
    model.inertias[1] = bus
    jid = model.addJoint(1, pin.JointModelSpherical(), pin.SE3(np.eye(3), hinge), "slosh1")
    model.appendBodyToJoint(jid, pin.Inertia(m_s, L * d0, 1e-4 * m_s * L * L * np.eye(3)), pin.SE3.Identity())
    model.gravity.linear[:] = 0.0
    data = model.createData()
    nq, nv, _ = plant.dims()
    rng = np.random.default_rng(11)
    P = np.concatenate((c_to_pin_v_perm(13), [13, 14, 15]))
    worst = 0.0
    for _ in range(30):
        q_pin = pin.randomConfiguration(model, -np.pi * np.ones(model.nq), np.pi * np.ones(model.nq))
        q_pin[:3] = rng.normal(scale=3.0, size=3)
        q_pin[3:7] = pin.Quaternion(*rng.normal(size=4)).normalized().coeffs()
        q_pin[14:18] = pin.Quaternion(*rng.normal(size=4)).normalized().coeffs()
        v_pin = rng.normal(size=model.nv)
        q_c = plant.state()[:nq].copy()
        q_c[:14] = pin_to_c_q(q_pin[:14])
        q_c[14:18] = np.concatenate((q_pin[17:18], q_pin[14:17]))   # x y z w -> w x y z
        v_c = np.zeros(nv)
        v_c[P] = v_pin
        tau_pin = rng.normal(scale=5.0, size=model.nv)
        tau_c = np.zeros(nv)
        tau_c[P] = tau_pin
        H_pin = pin.crba(model, data, q_pin)
        H_pin = np.triu(H_pin) + np.triu(H_pin, 1).T
        worst = max(worst, _rel(plant.crba(q_c)[:16, :16][np.ix_(P, P)], H_pin),
                    _rel(plant.rnea(q_c, v_c)[:16][P], pin.nle(model, data, q_pin, v_pin)),
                    _rel(plant.aba(q_c, v_c, tau_c)[:16][P], pin.aba(model, data, q_pin, v_pin, tau_pin)))
    assert worst < RTOL, worst

"""The SC1 chaser's solar wings with mass and a flexible mode (m_array > 0):
each wing a box hinged about x_C at its root on the bus's +-y_C face with a
torsional spring/damper at the cantilevered f_array, taken out of the Table 4
totals m_C, I_C_C (so the chaser's rigid-body mass properties are unchanged).
Oracles: the same chaser with massless wings (rigid-body response), and the
modal solution of the linearised free chaser (scipy eigh on the plant's CRBA)."""
import numpy as np
import pytest
from scipy.linalg import eigh

from proxops.units.common.tests.scenario_data import SC1
from proxops.units.plant.tests.scenario_plant import scenario_plant, zero_crossing_frequency

FREE = dict(gravity=False, gravity_gradient=False, slosh_enabled=False, w_TO_T0=[0.0, 0.0, 0.0])
WINGS = dict(m_array=58.0, f_array=0.5, zeta_array=0.0)


def _sc1(lib, **extra):
    plant = scenario_plant(lib, SC1, **{**FREE, **extra})
    plant.initialize()
    return plant


def test_rigid_wings_leave_the_chaser_as_table_4(lib):
    """Wings frozen (flex off): the chaser spins up under a torque exactly as
    with massless wings, its totals being the same Table 4 body."""
    w = {}
    for m in (0.0, 58.0):
        plant = _sc1(lib, m_array=m, flex_enabled=False)
        plant.set("tau_C", [20.0, -5.0, 10.0])
        plant.step(2.0)
        w[m] = plant.get("w_CI_C")
    assert np.linalg.norm(w[0.0]) > 1e-4
    np.testing.assert_allclose(w[58.0], w[0.0], rtol=1e-9, atol=0)


def test_flexible_wings_ring_at_the_modes_of_the_free_chaser(lib):
    """A torque step about x_C (roll) bends the wings antisymmetrically (equal
    hinge angles about x_C, the tips moving opposite ways): the
    hinge angles follow the modal solution of the linearised free chaser
    (bus, arm, wings; hinge springs k = I_hinge (2 pi f_array)^2), whose wing
    mode sits above the cantilevered f_array because the bus rolls with it."""
    plant = _sc1(lib, **WINGS)
    nq = plant.dims()[0]
    nv = 6 + 7 + 2                                           # bus, arm, wings; then the target and its panels
    H = plant.crba(plant.state()[:nq])[:nv, :nv]
    d = 0.5 * 11.0
    I_hinge = 58.0 * (11.0 ** 2 + 0.01 ** 2) / 12.0 + 58.0 * d * d
    K = np.zeros((nv, nv))
    K[nv - 2, nv - 2] = K[nv - 1, nv - 1] = I_hinge * (2 * np.pi * 0.5) ** 2
    w2, phi = eigh(K, H)
    flex = w2 > 1e-9 * w2.max()
    tau = 20.0
    F = np.zeros(nv)
    F[0] = tau                                               # body-frame torque about x_C on the bus
    amp = phi[nv - 2:, flex] * (phi[:, flex].T @ F) / w2[flex]
    plant.set("tau_C", [tau, 0.0, 0.0])
    t, theta = [], []
    for k in range(1, 801):
        plant.step(0.01)
        t.append(0.01 * k)
        theta.append(plant.get("theta_array"))
    t, theta = np.array(t), np.array(theta)
    oracle = (1.0 - np.cos(np.outer(t, np.sqrt(w2[flex])))) @ amp.T
    assert np.abs(oracle).max() > 1e-4
    # both hinges lag the roll alike (tips moving opposite ways along z_C: the antisymmetric bend)
    np.testing.assert_allclose(theta[:, 0], theta[:, 1], rtol=0, atol=1e-6 * np.abs(theta).max())
    np.testing.assert_allclose(theta, oracle, rtol=0, atol=1e-2 * np.abs(oracle).max())
    f_modes = np.sqrt(w2[flex]) / (2 * np.pi)
    assert f_modes.max() > 0.5


def test_too_heavy_wings_are_one_line(lib):
    plant = scenario_plant(lib, SC1, m_array=1000.0)
    with pytest.raises(RuntimeError, match=r"^m_C \(1900 kg\) must exceed the slosh masses and the two wings"):
        plant.initialize()


@pytest.mark.parametrize("family", ["symmetric", "antisymmetric"])
def test_wing_modes_of_the_free_chaser_in_closed_form(lib, family):
    """The two wing modes against a hand-derived two-degree-of-freedom model,
    independent of the plant's CRBA. A wing is a box of mass m, inertia I_cm
    about its CoM for bending about x_C, CoM d = 5.5 m out from its root at
    y_r = bus_y/2; I_h = I_cm + m d^2 the hinge inertia, k = I_h (2 pi f_array)^2.
    With the arm made light (1e-4 kg links) and the slosh frozen the chaser is
    bus + wings, its CoM at C and its Table 4 totals M, I_xx:
    * symmetric (tips the same way along z_C, the bus heaves z):
      T = 1/2 M z'^2 + m d 2 z' theta' + I_h theta'^2 -> w^2 = k / (I_h - 2 m^2 d^2 / M);
    * antisymmetric (the bus rolls phi about x_C, both hinges bend alike):
      coupling c = m d (y_r + d) + I_cm, w^2 = k / (I_h - 2 c^2 / I_xx).
    Rung by the pulses of `proxops bench plant-modes`, undamped."""
    light = dict(m_link=[1e-4] * 7)
    plant = _sc1(lib, **WINGS, **light)
    m, (ax, ay, az) = 58.0, plant.get("array_dim_C")
    y_r, d = 0.5 * plant.get("bus_dim_C")[1], 0.5 * ay
    I_cm = m * (ay * ay + az * az) / 12.0
    I_h = I_cm + m * d * d
    M, I_xx = plant.get("m_C") + 7e-4, plant.get("I_C_C")[0]
    if family == "symmetric":
        force, torque, denominator = [0.0, 0.0, 20.0], [0.0, 0.0, 0.0], I_h - 2 * m * m * d * d / M
    else:
        c = m * d * (y_r + d) + I_cm
        force, torque, denominator = [0.0, 0.0, 0.0], [50.0, 0.0, 0.0], I_h - 2 * c * c / I_xx
    expected = 0.5 * np.sqrt(I_h / denominator)
    plant.set("F_C", force)
    plant.set("tau_C", torque)
    plant.step(0.5)
    plant.set("F_C", [0.0, 0.0, 0.0])
    plant.set("tau_C", [0.0, 0.0, 0.0])
    dt, theta = 0.01, []
    for _ in range(4000):
        plant.step(dt)
        theta.append(plant.get("theta_array"))
    theta = np.array(theta)
    # the two hinges: equal and opposite angles (symmetric), or equal (antisymmetric)
    sign = -1.0 if family == "symmetric" else 1.0
    np.testing.assert_allclose(theta[:, 1], sign * theta[:, 0], rtol=0, atol=1e-6 * np.abs(theta).max())
    assert expected > 0.5
    t = dt * np.arange(1, len(theta) + 1)
    assert zero_crossing_frequency(t, theta[:, 0]) == pytest.approx(expected, rel=1e-4)   # measured 2e-10, 2e-8

"""Slosh as the paper's 3-D pendulum (slosh_model = 1, the default): a point
mass m on a rod of length L = g0 / (2 pi f_slosh)^2 from a ball joint at the
tank centre.

Oracle: a pendulum on a free body pushed by a constant force F. With the hinge
at the body's CoM and the force through it, nothing turns the body, and the
small swing obeys (Lagrange, linearised about the trailing rest position)
    omega^2 = F / (M_b L) = (a / L) (M_b + m) / M_b,   a = F / (M_b + m),
with M_b everything but the pendulum mass: sqrt(a/L) for a light pendulum, raised
by the bus's recoil for a heavy one. The bob's 1e-4 m L^2 inertia changes omega by
5e-5."""
import numpy as np
import pytest

from proxops.units.common.tests.scenario_data import SC1, SC2
from proxops.units.plant import slosh
from proxops.units.plant.tests.scenario_plant import plant_parameters, scenario_plant

G0 = 9.80665
M_BUS = 372.0
LIGHT_ARM = [1e-4] * 7


def cart_pendulum(lib, m_s, F, f_1g=1.0, tilt=0.05, zeta=0.0, duration=120.0, dt=0.05):
    L = G0 / (2 * np.pi * f_1g) ** 2
    M_tot = M_BUS + sum(LIGHT_ARM)
    d0 = np.array([-np.cos(tilt), np.sin(tilt), 0.0])  # trailing the thrust, tilted by `tilt`
    hinge = -m_s * L * d0 / M_tot   # total CoM at C (r_Ccom_C = 0): the rigid bus's CoM is the hinge
    plant = scenario_plant(lib, gravity=False, gravity_gradient=False, flex_enabled=False, w_TO_T0=[0, 0, 0],
                       m_link=LIGHT_ARM, n_tanks=1, m_slosh=[m_s, 0.0], f_slosh=[f_1g, f_1g],
                       zeta_slosh=[zeta, zeta], r_tank1_C=hinge, d_slosh0_C=list(d0) + [-1.0, 0.0, 0.0],
                       r_Cnom_C=hinge, h_int=0.005, r_T_O0=[50.0, 0.0, 0.0])
    plant.initialize()
    plant.set("F_C", [F, 0.0, 0.0])
    y, f_now = [], []
    for _ in range(int(duration / dt)):
        plant.step(dt)
        y.append(plant.get("u_slosh_C")[1])
        f_now.append(plant.get("f_slosh_now")[0])
    return np.array(y), np.array(f_now), L, M_tot, plant


def measured_frequency(y, dt=0.05):
    crossings = np.where(np.diff(np.sign(y - y.mean())) != 0)[0]
    assert len(crossings) > 6
    return 0.5 / np.mean(np.diff(crossings * dt))


@pytest.mark.parametrize("F", [5.0, 20.0])
def test_light_pendulum_swings_at_sqrt_a_over_L(lib, F):
    y, f_now, L, M_tot, plant = cart_pendulum(lib, 1.0, F)
    a = F / M_tot
    expected = np.sqrt(a / L) / (2 * np.pi)
    assert measured_frequency(y) == pytest.approx(expected, rel=0.01)
    # the frequency the plant reports follows the acceleration at the hinge
    assert np.median(f_now) == pytest.approx(expected, rel=0.01)
    assert np.max(np.abs(plant.get("w_CI_C"))) < 1e-5  # nothing turns the bus


def test_heavy_pendulum_with_the_bus_recoil(lib):
    """The SC2 tank's first-mode mass (73 kg, its scenario's): 11 % above sqrt(a/L), as the oracle says."""
    m_s = plant_parameters(SC2)["m_slosh"][0]
    F = 20.0
    y, _, L, M_tot, _ = cart_pendulum(lib, m_s, F)
    expected = np.sqrt(F / ((M_tot - m_s) * L)) / (2 * np.pi)
    assert expected / (np.sqrt(F / M_tot / L) / (2 * np.pi)) > 1.1
    assert measured_frequency(y) == pytest.approx(expected, rel=0.01)


def test_frequency_vanishes_in_free_drift(lib):
    """Thrust for 2 s sets the (tilted) pendulum swinging, then the thrust stops:
    no restoring force is left (only the bus's recoil from the bob's own
    centripetal pull, 1e-5 m/s2 here), the reported frequency drops to ~0 and the
    rod keeps turning the same way round the hinge instead of swinging back."""
    _, _, L, _, plant = cart_pendulum(lib, 1.0, 20.0, tilt=0.3, duration=2.0)
    plant.set("F_C", [0.0, 0.0, 0.0])
    d0 = np.array([-np.cos(0.3), np.sin(0.3), 0.0])
    angles, f_now = [], []
    for _ in range(400):
        plant.step(0.1)
        rod = L * d0 + plant.get("u_slosh_C")[:3]
        angles.append(np.arctan2(rod[1], -rod[0]))
        f_now.append(plant.get("f_slosh_now")[0])
    rate = np.diff(np.unwrap(angles))
    thrusting = np.sqrt(20.0 / (M_BUS + sum(LIGHT_ARM)) / L) / (2 * np.pi)
    assert np.all(np.array(f_now) < 0.02 * thrusting)
    assert np.all(rate < 0) or np.all(rate > 0)          # one way round, no oscillation
    assert abs(np.unwrap(angles)[-1] - angles[0]) > 0.5   # and it does move


def test_damping_ratio_at_the_felt_acceleration(lib):
    """zeta_slosh is the damping ratio at the pendulum's current frequency: the
    swing amplitude decays by exp(-2 pi zeta) per period."""
    zeta = 0.05
    y, *_ = cart_pendulum(lib, 1.0, 20.0, zeta=zeta, duration=150.0)
    y = y - y[-200:].mean()
    crossings = np.where(np.diff(np.sign(y)) != 0)[0]
    peaks = np.array([np.max(np.abs(y[a:b])) for a, b in zip(crossings[:-1], crossings[1:])])
    per_period = (peaks[-2] / peaks[1]) ** (2.0 / (len(peaks) - 3))
    assert per_period == pytest.approx(np.exp(-2 * np.pi * zeta), rel=0.05)


def test_equivalent_pendulum_of_a_half_full_tank():
    """The cylinder formulas' limits: deep liquid gives omega^2 -> g xi1 / R and
    m1 / mF -> 2 R / (xi1 (xi1^2 - 1) h); SC2's half-full 254 kg hydrazine tank."""
    deep = slosh.cylinder_pendulum(0.4, 40.0, 1000.0)
    assert G0 / deep["L_slosh"] == pytest.approx(G0 * 1.8412 / 0.4, rel=1e-9)
    assert deep["m_slosh"] / 1000.0 == pytest.approx(2 * 0.4 / (1.8412 * (1.8412**2 - 1) * 40.0), rel=1e-9)
    t = slosh.spherical_tank_pendulum(254.0, 0.5, slosh.RHO_N2H4)   # SC2's tank (§2.4)
    assert t["R_tank"] == pytest.approx((3 * 254.0 / 1004.0 / (4 * np.pi)) ** (1 / 3))
    assert 0.4 < t["m_slosh"] / 127.0 < 0.7 and t["L_slosh"] < t["R_tank"]


@pytest.mark.parametrize("scenario, tanks", [
    (SC2, [(254.0, 0.5, slosh.RHO_N2H4)]),                                 # §2.4: 127 kg left, half the capacity
    (SC1, [(200.0, 0.5, slosh.RHO_NTO), (200.0, 0.5, slosh.RHO_MMH)]),     # §2.3: two tanks sized for 200 kg
])
def test_the_scenarios_tanks_are_these_pendulums(scenario, tanks):
    """Each scenario's [system.tanks] masses and 1-g frequencies are slosh.py's
    pendulums of the tanks its comment states (capacity, fill, propellant), and
    the tanks sit off the CoM, so slosh exerts torque on the bus."""
    p = plant_parameters(scenario)
    expected = slosh.tank_entries(tanks)
    n = len(tanks)
    assert p["n_tanks"] == n
    assert list(p["m_slosh"][:n]) == pytest.approx(expected["m_slosh_kg"], rel=1e-12)
    assert list(p["f_slosh"][:n]) == pytest.approx(expected["f_slosh_Hz"], rel=1e-12)
    assert np.linalg.norm(p["r_tank1_C"]) > 0.1


def test_the_tool_prints_a_scenarios_tank_lines(capsys):
    assert slosh.main(["--tank", "254", "0.5", str(slosh.RHO_N2H4)]) == 0
    expected = slosh.tank_entries([(254.0, 0.5, slosh.RHO_N2H4)])
    assert capsys.readouterr().out.splitlines() == [
        f"m_slosh_kg = [{expected['m_slosh_kg'][0]!r}]", f"f_slosh_Hz = [{expected['f_slosh_Hz'][0]!r}]"]
    assert slosh.main(["--tank", "254", "1.5", "1004"]) == 2
    assert capsys.readouterr().err == "error: fill fraction must be in (0, 1], got 1.5\n"

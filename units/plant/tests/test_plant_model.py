"""Defaults and scenario plants, contract, integrator order, wheels, error handling,
state across capture."""
import re
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from proxops.units.common import quaternion as quat
from proxops.units.plant import variables
from proxops.units.common.tests.scenario_data import SC1
from proxops.units.plant.cmodel import DebugPlant
from proxops.units.plant.tests.scenario_plant import scenario_plant

UNIT_DIR = Path(variables.__file__).parent


def test_the_neutral_defaults_initialise_without_a_scenario(lib):
    """No spacecraft compiled in: the defaults are a bus, a unit arm and a target
    without panels or tanks (README), and they make a valid plant on their own."""
    plant = DebugPlant(lib)
    plant.initialize()
    assert plant.dims()[2] == 1 + 7 + 1  # bus, seven links, target: no slosh, no panels
    assert plant.get("n_tanks") == 0 and plant.get("m_panel") == 0.0


def test_the_sc1_scenario_plant_runs_with_two_tanks_and_a_held_target(lib):
    plant = scenario_plant(lib, SC1)
    plant.initialize()
    assert plant.dims()[2] == 1 + 7 + 2 + 1 + 2
    q_ref = plant.get("q_O_T")
    for _ in range(20):
        plant.step(0.5)
    assert quat.angle_between(plant.get("q_O_T"), q_ref) < np.radians(1.0)
    assert np.linalg.norm(plant.get("r_C_O") - [-5.1, 0, 0]) < 1e-3
    r_G, r_E = plant.get("r_G_O"), plant.get("r_E_O")
    assert np.linalg.norm(r_G - r_E) == pytest.approx(0.54, abs=2e-3)


def test_a_tumbling_target_with_a_com_offset_spins_about_its_com(lib):
    """SC2's 2.5 deg/s tumble with the CoM 5 cm off T: T circles the CoM, the CoM
    stays put (v_T_O0 is the CoM's velocity), and with no offset T itself stays put."""
    c_T = np.array([0.05, 0.0, 0.03])

    def trajectory(offset):
        plant = scenario_plant(lib, r_Tcom_T=list(offset), slosh_enabled=False, flex_enabled=False)
        plant.initialize()
        # the panels sit symmetrically about T: the whole target's CoM is the bus's, scaled
        m_bus = float(plant.get("m_T")) - 2.0 * float(plant.get("m_panel"))
        com_T = offset * m_bus / float(plant.get("m_T"))
        rows = []
        for _ in range(40):
            plant.step(0.5)
            r_T, q_O_T = np.asarray(plant.get("r_T_O")), np.asarray(plant.get("q_O_T"))
            rows.append((r_T, r_T + quat.rotate(q_O_T, com_T)))
        return rows

    moved = trajectory(c_T)
    origin_path = np.array([r for r, _ in moved])
    com_path = np.array([com for _, com in moved])
    assert np.ptp(origin_path, axis=0).max() > 0.02          # T swings around the CoM
    assert np.ptp(com_path, axis=0).max() < 2e-4              # the CoM does not (CW drift only)
    still = np.array([r for r, _ in trajectory(np.zeros(3))])
    assert np.ptp(still, axis=0).max() < 2e-4


def test_contract_is_generated_from_the_variable_table():
    assert (UNIT_DIR / "contract.toml").read_text() == variables.contract_toml()


def test_contract_carries_every_plant_port_of_signals_md():
    signals = (UNIT_DIR.parents[1] / "docs" / "signals.md").read_text()
    section = signals.split("## plant")[1].split("\n## ")[0]
    documented = set(re.findall(r"`([A-Za-z_]+)`", section))
    contract = set(re.findall(r'^name = "(\w+)"', (UNIT_DIR / "contract.toml").read_text(), re.M))
    assert documented <= contract, documented - contract
    assert contract <= documented, contract - documented


def _driven(lib, integrator, h_int, duration=1.0):
    # the spring-mass slosh keeps a 0.2 Hz mode ringing, so the truncation error
    # stays above round-off (a pendulum without thrust has no restoring force)
    plant = scenario_plant(lib, integrator=integrator, h_int=h_int, gravity=False, slosh_model=0,
                       m_slosh=[38.0, 0.0], f_slosh=[0.2, 0.2], r_tank1_C=[0.0, 0.0, 0.0])
    plant.initialize()
    plant.set("tau_q", [0.2, -0.3, 0.1, 0.4, -0.1, 0.05, 0.02])
    for _ in range(int(round(duration / 0.01))):
        plant.step(0.01)
    return plant.state()


def test_bogacki_shampine_is_third_order_and_rk4_fourth(lib):
    ref = _driven(lib, 0, 2.5e-4)
    err = {(i, h): np.max(np.abs(_driven(lib, i, h) - ref)) for i in (0, 1) for h in (2e-3, 1e-3)}
    assert 5.0 < err[(1, 2e-3)] / err[(1, 1e-3)] < 11.0    # ~2^3
    assert 10.0 < err[(0, 2e-3)] / err[(0, 1e-3)] < 22.0   # ~2^4
    assert err[(0, 1e-3)] < err[(1, 1e-3)]


def test_wheel_momentum_is_carried_by_the_bus(lib):
    """A wheel spinning at constant momentum makes the bus precess; total angular
    momentum (bus + arm + target + wheel) stays constant."""
    common = dict(gravity=False, gravity_gradient=False, w_CO_C0=[0.01, 0.0, 0.0])
    with_wheel = scenario_plant(lib, **common, h_int=5e-4)
    with_wheel.set("h_rw_C", [0.0, 0.0, 3.0])
    with_wheel.initialize()
    without = scenario_plant(lib, **common)
    without.initialize()
    L0 = with_wheel.get("L_tot_I")
    for _ in range(500):
        with_wheel.step(0.01)
        without.step(0.01)
    assert np.linalg.norm(with_wheel.get("L_tot_I") - L0) < 1e-9 * np.linalg.norm(L0)
    # gyroscopic torque -w x h = 0.03 N.m about y_C for 5 s on I_yy ~ 200 kg m^2 (+ arm)
    dw_y = with_wheel.get("w_CI_C")[1] - without.get("w_CI_C")[1]
    assert 0.03 * 5.0 / 240.0 < dw_y < 0.03 * 5.0 / 200.0


@pytest.mark.parametrize("h", [0.0, -0.01, float("nan")])
def test_bad_step_size_is_an_error(lib, h):
    plant = scenario_plant(lib)
    plant.initialize()
    with pytest.raises(RuntimeError, match="step size must be > 0"):
        plant.step(h)


def test_non_finite_input_is_an_error(lib):
    plant = scenario_plant(lib)
    plant.initialize()
    plant.set("tau_q[3]", float("inf"))
    with pytest.raises(RuntimeError, match="not finite"):
        plant.step(0.01)


def test_fmu_state_rolls_back_across_a_capture(lib, fmus):
    probe = DebugPlant(lib, gravity=False)   # the FMU's own defaults, as below
    probe.initialize()
    q_O_T = quat.mul(probe.get("q_O_E"), quat.conj(probe.get("q_T_G")))
    r_T_O = probe.get("r_E_O") - quat.rotate(q_O_T, probe.get("r_G_T"))
    md = read_model_description(str(fmus[2]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmus[2])),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="cap")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.setBoolean([vr["gravity"]], [False])
    fmu.setReal([vr[f"r_T_O0[{k}]"] for k in (1, 2, 3)] + [vr[f"q_O_T0[{k}]"] for k in (1, 2, 3, 4)],
                list(r_T_O) + list(q_O_T))
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 0.01)
    before = fmu.getFMUState()
    outs = [vr[n] for n in ("r_T_O[1]", "w_TI_T[2]", "qd[4]", "E_tot")]
    saved = fmu.getReal(outs)
    fmu.setBoolean([vr["grip"]], [True])
    for k in range(1, 30):
        fmu.doStep(0.01 * k, 0.01)
    assert fmu.getBoolean([vr["captured"]]) == [1]
    captured = fmu.getReal(outs)
    fmu.setFMUState(before)
    assert fmu.getBoolean([vr["captured"]]) == [0]
    assert fmu.getReal(outs) == saved
    fmu.setBoolean([vr["grip"]], [True])  # inputs are part of the state: set them again
    for k in range(1, 30):
        fmu.doStep(0.01 * k, 0.01)
    assert fmu.getReal(outs) == captured
    fmu.freeFMUState(before)
    fmu.terminate()
    fmu.freeInstance()


def test_readme_parameter_table_is_current():
    text = (UNIT_DIR / "README.md").read_text()
    table = text.split("<!-- parameters:begin -->\n")[1].split("<!-- parameters:end -->")[0]
    assert table == variables.parameter_table_md()


def test_instances_are_reentrant_across_threads(lib):
    """No global state: instances stepped concurrently (ctypes releases the GIL)
    give bit-identical results to the same runs done one after the other."""
    import threading

    def run(plant, torque, out, key):
        plant.initialize()
        plant.set("tau_q[2]", torque)
        for _ in range(100):
            plant.step(0.01)
        out[key] = plant.state()

    sequential, parallel = {}, {}
    for k, torque in enumerate((0.1, -0.2, 0.3)):
        run(scenario_plant(lib), torque, sequential, k)
    threads = [threading.Thread(target=run, args=(scenario_plant(lib), torque, parallel, k))
               for k, torque in enumerate((0.1, -0.2, 0.3))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k in range(3):
        np.testing.assert_array_equal(parallel[k], sequential[k])
    assert not np.array_equal(sequential[0], sequential[1])

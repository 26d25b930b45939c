"""The plant's parameter rules (src/params.c, one table row per parameter): a
bad value is refused at initialisation with one line naming the FMU variable
-- its 1-based element for a vector, also when the rule covers only part of it
(l_arm's l1, l2) or one tank's element -- and the bound it broke."""
import pytest

from proxops.units.plant.tests.scenario_plant import scenario_plant

SLOSH2 = dict(slosh_enabled=True, slosh_model=1, n_tanks=2, m_slosh=[10.0, 10.0], f_slosh=[1.0, 1.0],
              zeta_slosh=[0.05, 0.05])


@pytest.mark.parametrize("overrides, line", [
    ({"l_arm": [0.2, 0.0, 1.0, 0.2, 0.2]}, "parameter l_arm[2] must be > 0 (got 0)"),
    ({"l_arm": [0.2, 1.0, 1.0, -0.1, 0.2]}, "parameter l_arm[4] must be >= 0 (got -0.1)"),
    ({**SLOSH2, "m_slosh": [10.0, 0.0]}, "parameter m_slosh[2] must be > 0 (got 0)"),
    ({**SLOSH2, "zeta_slosh": [-0.5, 0.05]}, "parameter zeta_slosh[1] must be >= 0 (got -0.5)"),
    ({"panel_dim": [0.5, -1.0, 0.1]}, "parameter panel_dim[2] must be >= 0 (got -1)"),
    ({"q_O_T0": [0.0, 0.0, 0.0, 0.0]}, "parameter q_O_T0 must be a non-zero quaternion"),
    ({"slosh_model": 3}, "parameter slosh_model must be 0 (spring-mass) or 1 (pendulum), got 3"),
    ({"integrator": 2}, "parameter integrator must be 0 (RK4) or 1 (Bogacki-Shampine), got 2"),
    ({"drive_model": 1, "c_gear": [3.2] * 6 + [-1.0]}, "parameter c_gear[7] must be >= 0 (got -1)"),
])
def test_a_bad_parameter_is_one_line_naming_its_element(lib, overrides, line):
    plant = scenario_plant(lib, **overrides)
    with pytest.raises(RuntimeError) as info:
        plant.initialize()
    assert str(info.value) == line


def test_the_drive_rules_apply_only_to_harmonic_drives(lib):
    """drive_model 0 (ideal joints) ignores the drive parameters, as before the table."""
    scenario_plant(lib, drive_model=0, c_gear=[-1.0] * 7).initialize()


@pytest.mark.parametrize("name", ["gear_ratio", "J_motor", "k_gear", "v_stribeck"])
def test_harmonic_drives_refuse_drive_data_left_at_the_neutral_default(lib, name):
    """The plant compiles in no drive: its drive data default to 0 (variables.py),
    so a scenario that asks for drive_model 1 without one of the values that must
    be positive gets one line naming its first element, whatever the others hold."""
    from proxops.units.plant.variables import VARIABLES

    default = next(v for v in VARIABLES if v.name == name).start
    assert default == (0.0,) * 7
    plant = scenario_plant(lib, drive_model=1, **{name: list(default)})
    with pytest.raises(RuntimeError) as info:
        plant.initialize()
    assert str(info.value) == f"parameter {name}[1] is not given (0, its default): drive_model 1 needs each " \
                              "joint's drive data"


def test_a_drive_datum_left_out_on_one_joint_names_that_joint(lib):
    plant = scenario_plant(lib, drive_model=1, J_motor=[2.14e-5] * 4 + [0.0] + [2.14e-5] * 2)
    with pytest.raises(RuntimeError) as info:
        plant.initialize()
    assert str(info.value).startswith("parameter J_motor[5] is not given")


def test_the_neutral_plant_initialises_with_ideal_joints_only(lib):
    """Every default at once (no scenario): ideal joints run; drive_model 1 is
    refused on the first drive datum, gear_ratio."""
    from proxops.units.plant.cmodel import DebugPlant

    DebugPlant(lib).initialize()
    with pytest.raises(RuntimeError, match=r"^parameter gear_ratio\[1\] is not given"):
        DebugPlant(lib, drive_model=1).initialize()

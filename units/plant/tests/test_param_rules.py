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

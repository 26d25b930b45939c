"""The navigation's parameters for a test: the spacecraft data (SYSTEM_PARAMETERS)
as the scenario file gives the nav instance, every other parameter at its default."""
from proxops.units.common.tests.scenario_data import SC2, instance_parameters
from proxops.units.navigation.model import SYSTEM_PARAMETERS, default_parameters


def nav_parameters(scenario: str = SC2, **overrides):
    data = instance_parameters(scenario, "nav", SYSTEM_PARAMETERS)
    return default_parameters(**{**data, **overrides})

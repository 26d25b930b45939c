"""Both controller FMUs pass the project's conformance checker against the
control slot (static, dynamic, behaviour), and the behaviour check catches a
controller that commands something at rest."""
import pytest

from proxops.units import build
from proxops.units.common.tests.twin_checks import assert_conforms, check_test_slave, failures


@pytest.mark.slow  # the slot's closed-loop behaviour checks: up to ~30 s per law
@pytest.mark.parametrize("unit", ["control", "control_decoupled"])
def test_controller_conforms_to_the_control_slot(unit):
    assert_conforms(build.build_unit(unit), "control")


@pytest.mark.slow  # ~40 s
def test_behaviour_check_catches_a_controller_that_moves_at_rest(tmp_path):
    report = check_test_slave(tmp_path, "restless_control", "control",
                              "proxops.units.control.tests.restless_slave:RestlessControlSlave")
    failed = failures(report)
    assert not report.passed
    assert any("tau_q_cmd" in f and "0.01" in f for f in failed), failed

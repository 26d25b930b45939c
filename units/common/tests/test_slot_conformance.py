"""The ideal twins pass the project's conformance checker against their slots,
and the slot behaviour checks catch a unit that breaks the slot's physics."""
import pytest

from proxops.units import build
from proxops.units.common.tests.twin_checks import assert_conforms, check_test_slave, failures

TWINS = ["thrusters", "reaction_wheels", "joint_motors", "imu", "star_tracker", "gnss", "encoders"]


@pytest.mark.parametrize("slot", TWINS)
def test_ideal_twin_conforms_to_its_slot(slot):
    assert_conforms(build.build_unit(f"{slot}_ideal"), slot)


def test_wheel_momentum_check_catches_a_wrong_sign(tmp_path):
    report = check_test_slave(tmp_path, "wrong_wheels", "reaction_wheels",
                              "proxops.units.common.tests.wrong_wheels_slave:WrongSignWheelsSlave")
    failed = failures(report)
    assert not report.passed
    assert any("wheel_momentum_reaction" in f and "h_rw_C" in f for f in failed), failed

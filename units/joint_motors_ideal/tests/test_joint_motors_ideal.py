import pytest

from proxops.units.build import build_unit
from proxops.units.common.tests.fmu_helpers import assert_passes_through
from proxops.units.common.tests.twin_checks import check_fmu_fits_slot


@pytest.fixture(scope="module")
def fmu():
    return build_unit("joint_motors_ideal")


def test_fits_the_joint_motors_slot(fmu):
    check_fmu_fits_slot(fmu, "joint_motors")


def test_commanded_torque_is_delivered_exactly_and_qd_is_ignored(fmu):
    assert_passes_through(fmu, {"tau_q_cmd": "tau_q"}, {"tau_q_cmd": 7, "qd": 7}, seed=3)

import pytest

from proxops.units.build import build_unit
from proxops.units.common.tests.fmu_helpers import assert_passes_through
from proxops.units.common.tests.twin_checks import check_fmu_fits_slot

MAPPING = {"w_CI_C": "w_meas_C", "f_imu_C": "f_meas_C"}
SIZES = {"w_CI_C": 3, "f_imu_C": 3}


@pytest.fixture(scope="module")
def fmu():
    return build_unit("imu_ideal")


def test_fits_the_imu_slot(fmu):
    check_fmu_fits_slot(fmu, "imu")


def test_truth_passes_through_exactly_from_time_zero(fmu):
    assert_passes_through(fmu, MAPPING, SIZES, seed=1)   # bit for bit

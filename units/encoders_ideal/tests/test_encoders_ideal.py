import pytest

from proxops.units.build import build_unit
from proxops.units.common.tests.fmu_helpers import assert_passes_through
from proxops.units.common.tests.twin_checks import check_fmu_fits_slot

MAPPING = {"q": "q_meas", "qd": "qd_meas"}
SIZES = {"q": 7, "qd": 7}


@pytest.fixture(scope="module")
def fmu():
    return build_unit("encoders_ideal")


def test_fits_the_encoders_slot(fmu):
    check_fmu_fits_slot(fmu, "encoders")


def test_truth_passes_through_exactly_from_time_zero(fmu):
    assert_passes_through(fmu, MAPPING, SIZES, seed=2)

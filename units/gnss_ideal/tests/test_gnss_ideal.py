import pytest

from proxops.units.build import build_unit
from proxops.units.common.tests.fmu_helpers import Driven, assert_passes_through
from proxops.units.common.tests.twin_checks import check_fmu_fits_slot

MAPPING = {"r_C_I": "r_C_I_meas", "v_C_I": "v_C_I_meas"}
SIZES = {"r_C_I": 3, "v_C_I": 3}


@pytest.fixture(scope="module")
def fmu():
    return build_unit("gnss_ideal")


def test_fits_the_gnss_slot(fmu):
    check_fmu_fits_slot(fmu, "gnss")


def test_truth_passes_through_exactly_from_time_zero(fmu):
    assert_passes_through(fmu, MAPPING, SIZES, dt=1.0, seed=4)


def test_fix_is_always_valid_and_tagged_with_the_time_of_its_truth(fmu):
    d = Driven(fmu)
    try:
        t0 = 3.5
        d.initialise(start_time=t0)
        assert d.get("gnss_valid") == [True] and d.get("gnss_time") == [t0]
        for k in range(3):
            t = t0 + k
            d.step(t, 1.0)
            # the truth set before doStep(t, dt) is from t; never the 0 of an untagged fix
            assert d.get("gnss_valid") == [True] and d.get("gnss_time") == [t]
    finally:
        d.close()

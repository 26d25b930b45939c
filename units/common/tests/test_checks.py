"""finite_vector: the per-step input check of the sensor and actuator models."""
import numpy as np
import pytest

from proxops.units.common.checks import finite_vector


def test_a_finite_vector_of_the_size_comes_back_as_floats():
    v = finite_vector([1, 2.5, -3], 3)
    assert v.dtype == np.float64 and v.tolist() == [1.0, 2.5, -3.0]
    assert finite_vector(np.array([1e308, -1e308, 0.0]), 3) is not None   # huge but finite


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_a_non_finite_element_anywhere_is_refused(bad):
    for i in range(4):
        v = np.zeros(4)
        v[i] = bad
        assert finite_vector(v, 4) is None
        assert np.isfinite(np.delete(v, i)).all()   # the oracle agrees: only i is bad


@pytest.mark.parametrize("value", [[1.0, 2.0], [[1.0, 2.0, 3.0]], 1.0, np.zeros((3, 1))])
def test_another_shape_is_refused(value):
    assert finite_vector(value, 3) is None


@pytest.mark.parametrize("value, fails", [(0.0, False), (2.5, False), (-1e-300, True), (float("nan"), True)])
def test_check_signs_names_the_first_bad_parameter(value, fails):
    from types import SimpleNamespace

    from proxops.units.common.checks import check_signs
    p = SimpleNamespace(a=value, b=value, c=1.0)
    if not fails:
        check_signs("unit", p, non_negative=("a", "b"), positive=("c",))
        return
    with pytest.raises(ValueError, match=r"^unit parameter a must be >= 0, got "):
        check_signs("unit", p, non_negative=("a", "b"), positive=("c",))
    with pytest.raises(ValueError, match=r"^unit parameter c must be > 0, got 0.0$"):
        check_signs("unit", SimpleNamespace(a=1.0, c=0.0), non_negative=("a",), positive=("c",))

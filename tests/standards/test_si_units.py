"""The one SI-unit table (proxops.contract.si): parsing, BaseUnit attributes, round trip."""
import math

import pytest

from proxops.contract import si
from proxops.units.common.contract import contract_paths, load_contract


@pytest.mark.parametrize("unit, exps, factor, offset", [
    ("N.m.s", {"kg": 1, "m": 2, "s": -1}, 1.0, 0.0),
    ("m/s2", {"m": 1, "s": -2}, 1.0, 0.0),
    ("rad/s", {"rad": 1, "s": -1}, 1.0, 0.0),
    ("deg/s", {"rad": 1, "s": -1}, math.pi / 180, 0.0),
    ("km/s", {"m": 1, "s": -1}, 1000.0, 0.0),
    ("1/s", {"s": -1}, 1.0, 0.0),
    ("mm", {"m": 1}, 1e-3, 0.0),
    ("d", {"s": 1}, 86400.0, 0.0),
    ("degC", {"K": 1}, 1.0, 273.15),
    ("V.s/rad", {"kg": 1, "m": 2, "s": -2, "A": -1, "rad": -1}, 1.0, 0.0),
    ("1", {}, 1.0, 0.0),
])
def test_parse(unit, exps, factor, offset):
    dim = si.parse(unit)
    assert dim.exponents == tuple(exps.get(b, 0) for b in si.BASE)
    assert dim.factor == pytest.approx(factor) and dim.offset == offset


@pytest.mark.parametrize("bad", ["furlong", "m//s", "m/s/s", "m/", "N..m", "kg.m-", None, 3])
def test_not_a_unit(bad):
    assert si.parse(bad) is None


def test_base_unit_attributes_follow_the_schema_order():
    assert list(si.base_unit_attributes("rad/s")) == ["s", "rad"]
    assert si.base_unit_attributes("d") == {"s": "1", "factor": "86400"}
    assert si.base_unit_attributes("deg") == {"rad": "1", "factor": repr(math.pi / 180)}
    with pytest.raises(ValueError, match="furlong"):
        si.base_unit_attributes("furlong")


def test_every_contract_unit_round_trips_through_its_base_unit():
    units = {p.unit for path in contract_paths().values() for p in load_contract(path).ports if p.unit}
    assert {"m", "rad/s", "N.m"} <= units
    for unit in units:
        assert si.from_base_unit(si.base_unit_attributes(unit)) == si.parse(unit), unit

"""The one generic ideal unit (units/common/ideal.py): every unit that uses it
reproduces its inputs bit for bit as its slot contract's [behaviour] rules say,
has exactly its slot's ports, and a contract without complete rules is refused."""
import numpy as np
import pytest
from fmpy import read_model_description

from proxops.contract import parse_contract
from proxops.units.build import build_unit
from proxops.units.common.contract import ContractError, discover_units, find_contract
from proxops.units.common.ideal import ideal_rules, ideal_slave
from proxops.units.common.tests.fmu_helpers import Driven

GENERIC = sorted(m.name for m in discover_units().values()
                 if (m.slave or "").startswith("proxops.units.common.ideal:"))


def test_the_five_pass_through_twins_use_the_generic_slave():
    assert GENERIC == ["encoders_ideal", "gnss_ideal", "imu_ideal", "joint_motors_ideal",
                       "star_tracker_ideal"]


@pytest.mark.parametrize("unit", GENERIC)
def test_outputs_follow_the_contract_rules_bit_for_bit(unit):
    slot = discover_units()[unit].slot
    contract = find_contract(slot)
    copies, flags, tags = ideal_rules(contract)
    fmu = build_unit(unit)
    md = read_model_description(str(fmu))
    assert md.coSimulation.modelIdentifier == f"proxops_{unit}"
    fmu_ports = {v.name for v in md.modelVariables}
    assert fmu_ports == {s for p in contract.ports for s in p.scalar_names}
    sizes = {p.name: p.size for p in contract.ports}
    rest = [p for p in contract.outputs if p.name not in {o for o, _ in copies} | set(flags) | set(tags)]
    rng = np.random.default_rng(3)
    d = Driven(fmu)
    try:
        def drive():
            sent = {}
            for p in contract.inputs:
                if p.type == "Boolean":   # a validity flag such as joint_motors' ref_valid
                    sent[p.name] = rng.integers(0, 2, size=p.size).astype(bool).tolist()
                elif p.type == "Integer":
                    sent[p.name] = rng.integers(-1000, 1000, size=p.size).tolist()
                else:
                    sent[p.name] = (rng.normal(size=p.size) * 10.0 ** rng.integers(-6, 7)).tolist()
            return sent

        def check(sent, t_sample):
            for out, inp in copies:
                assert d.get(out, sizes[out]) == sent[inp], (out, inp)   # bit for bit
            for flag in flags:
                assert d.get(flag) == [True]
            for tag in tags:
                assert d.get(tag) == [t_sample]
            for p in rest:   # no rule: the start value, unchanged
                assert d.get(p.name, p.size) == list(p.start_values)

        t = 7.5
        sent = drive()
        d.initialise(start_time=t, **sent)
        check(sent, t)
        for _ in range(5):
            sent = drive()
            for name, v in sent.items():
                d.set(name, v)
            d.step(t, 0.05)
            check(sent, t)
            t += 0.05
    finally:
        d.close()


def test_same_class_each_time_and_named_by_slot():
    assert ideal_slave("imu") is ideal_slave("imu")
    assert ideal_slave("imu").slot == "imu"
    from proxops.units.common import ideal
    assert ideal.star_tracker is ideal_slave("star_tracker")
    with pytest.raises(AttributeError):
        ideal.no_such_slot


def _contract(**behaviour):
    return parse_contract({
        "slot": "toy", "default_step_s": 0.1, "behaviour": behaviour,
        "port": [{"name": "x", "causality": "input", "size": 2, "unit": "m"},
                 {"name": "x_meas", "causality": "output", "size": 2, "unit": "m"},
                 {"name": "ok", "causality": "output", "type": "Boolean"},
                 {"name": "t_tag", "causality": "output", "unit": "s"}]}, "toy.toml")


def test_rules_read_from_a_contract():
    copies, flags, tags = ideal_rules(_contract(pairs={"x_meas": "x"}, valid={"x_meas": "ok"},
                                                time_tags=["t_tag"]))
    assert copies == (("x_meas", "x"),) and flags == ("ok",) and tags == ("t_tag",)


@pytest.mark.parametrize("behaviour, expect", [
    ({"pairs": {"x_meas": "x"}, "valid": {"x_meas": "ok"}}, "required output(s) t_tag"),
    ({"pairs": {"x": "x_meas"}}, "must map an output to an input"),
    ({"pairs": {"x_meas": "x"}, "valid": {"x_meas": "t_tag"}, "time_tags": ["ok"]},
     "must be a scalar Boolean output"),
])
def test_incomplete_or_wrong_rules_are_refused_naming_the_contract(behaviour, expect):
    with pytest.raises(ContractError) as err:
        ideal_rules(_contract(**behaviour))
    assert expect in str(err.value) and "toy.toml" in str(err.value)

"""UnitSlave's get/set through the flat value arrays (a slice or a gather/scatter
per value-reference list, worked out once per list) must behave like pythonfmu's
per-scalar path, exercised here on the thruster slave in-process."""
import numpy as np
import pytest
from pythonfmu import Fmi2Slave

from proxops.units.thrusters.slave import ThrustersSlave


def _refs(slave, causality, kind):
    return [v.value_reference for v in slave.vars.values()
            if v.causality.name == causality and type(v).__name__ == kind]


def test_many_values_round_trip_like_the_per_scalar_path():
    slave = ThrustersSlave(instance_name="thr")
    params = _refs(slave, "parameter", "Real")
    assert len(params) >= 12
    values = [0.25 + 0.5 * i for i in range(len(params))]
    slave.set_real(params, values)
    assert slave.get_real(params) == values                       # gather path
    assert [slave.get_real([vr])[0] for vr in params] == values   # per-scalar path
    assert np.array_equal(slave._values["bus_size"], values[2:5])


def test_wrong_type_and_output_writes_are_refused():
    slave = ThrustersSlave(instance_name="thr")
    outputs = _refs(slave, "output", "Real")
    integer = _refs(slave, "parameter", "Integer")[0]
    with pytest.raises(TypeError):
        slave.get_real(outputs + [integer])
    before = slave.get_real(outputs)
    with pytest.raises(TypeError):   # outputs have no setter
        slave.set_real(outputs, [1.0] * len(outputs))
    assert slave.get_real(outputs) == before


def test_non_finite_output_is_named():
    slave = ThrustersSlave(instance_name="thr")
    with pytest.raises(Exception, match="non-finite value for output 'tau_C'"):
        slave._write_outputs({"F_C": np.zeros(3), "tau_C": [0.0, np.nan, 0.0]}, "step")
    slave._write_outputs({"F_C": np.ones(3), "tau_C": np.zeros(3)}, "step")   # recovers
    assert slave._values["F_C"].tolist() == [1.0, 1.0, 1.0]


def test_any_order_duplicates_and_repeats_match_the_per_scalar_path():
    slave = ThrustersSlave(instance_name="thr")
    reals = _refs(slave, "parameter", "Real")
    rng = np.random.default_rng(4)
    requests = [reals, reals[::-1], reals[3:9], reals[::2], [reals[5]], [], [reals[2]] * 3,
                list(rng.permutation(reals))]
    for round_ in range(3):   # the kept plans answer from the current values
        for vrs in requests:
            values = rng.normal(size=len(vrs)).tolist()
            slave.set_real(vrs, values)
            expected = [float(v) for v in np.asarray(slave._flat["Real"])[[
                slave._set_index["Real"][vr] for vr in vrs]]] if vrs else []
            assert slave.get_real(vrs) == Fmi2Slave.get_real(slave, vrs) == expected
            if vrs and len(set(vrs)) == len(vrs):
                assert slave.get_real(vrs) == values
        # a repeated reference keeps the last value, as the per-scalar loop does
        slave.set_real([reals[0], reals[1], reals[0]], [1.0, 2.0, 3.0])
        assert slave.get_real([reals[0], reals[1]]) == [3.0, 2.0]
    integers, booleans = _refs(slave, "parameter", "Integer"), _refs(slave, "parameter", "Boolean")
    slave.set_integer(integers[::-1], list(range(len(integers))))
    assert slave.get_integer(integers) == list(range(len(integers)))[::-1]
    assert all(type(v) is int for v in slave.get_integer(integers))
    slave.set_boolean(booleans, [True] * len(booleans))
    assert slave.get_boolean(booleans) == [True] * len(booleans)
    with pytest.raises(TypeError):
        slave.get_integer([integers[0], reals[0]])
    with pytest.raises(KeyError):   # no such variable: pythonfmu's own error
        slave.get_real([reals[0], 10 ** 6])


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_a_non_finite_value_anywhere_in_the_outputs_is_caught(bad):
    slave = ThrustersSlave(instance_name="thr")
    good = {"F_C": np.zeros(3), "tau_C": np.full(3, 1e300), "m_prop_used": 1e308,
            "thrust_level": np.full(24, -1e308)}
    slave._write_outputs(good, "step")   # huge but finite: no complaint
    for name, value in good.items():
        for i in range(np.size(value)):
            out = {k: np.array(v, dtype=float, copy=True) for k, v in good.items()}
            out[name] = np.array(value, dtype=float, copy=True)
            if out[name].ndim:
                out[name][i] = bad
            else:
                out[name] = np.float64(bad)
            with pytest.raises(Exception, match=f"non-finite value for output {name!r}"):
                slave._write_outputs(out, "step")

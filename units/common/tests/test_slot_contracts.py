"""Slot contracts: loading, lookup, and the error messages of malformed files."""
import math
import textwrap

import pytest

from proxops.units.common.contract import (
    ContractError, Port, base_units, contract_paths, find_contract, load_contract,
    load_unit_manifest, scalar_names)

SLOTS = ["thrusters", "reaction_wheels", "joint_motors", "imu", "star_tracker", "gnss", "encoders"]
GOOD = """
slot = "demo"
summary = "a demo slot"
default_step_s = 0.01

[[port]]
name = "F_cmd_C"
causality = "input"
type = "Real"
size = 3
unit = "N"
frame = "C"
start = [0.0, 0.0, 1.5]

[[port]]
name = "ok"
causality = "output"
type = "Boolean"
"""


def write(tmp_path, text, name="contract.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_good_contract_loads_with_typed_ports(tmp_path):
    c = load_contract(write(tmp_path, GOOD))
    assert c.slot == "demo" and c.default_step_s == 0.01
    f = c.port("F_cmd_C")
    assert (f.causality, f.type, f.size, f.unit, f.frame) == ("input", "Real", 3, "N", "C")
    assert f.start == (0.0, 0.0, 1.5)
    assert f.scalar_names == ["F_cmd_C[1]", "F_cmd_C[2]", "F_cmd_C[3]"]
    assert c.port("ok").scalar_names == ["ok"] and c.port("ok").start_values == (False,)
    assert [p.name for p in c.inputs] == ["F_cmd_C"] and [p.name for p in c.outputs] == ["ok"]
    assert set(c.scalar_variables()) == {"F_cmd_C[1]", "F_cmd_C[2]", "F_cmd_C[3]", "ok"}


@pytest.mark.parametrize("edit, words", [
    (lambda s: s.replace('slot = "demo"\n', ""), ["missing key 'slot'"]),
    (lambda s: s.replace("default_step_s = 0.01", "default_step_s = -1"), ["default_step_s", "> 0"]),
    (lambda s: s.replace('causality = "input"', 'causality = "inp"'), ["port[0]", "F_cmd_C", "causality"]),
    (lambda s: s.replace("size = 3", "size = 2"), ["F_cmd_C", "start", "size 2"]),
    (lambda s: s.replace('unit = "N"', ""), ["F_cmd_C", "needs a unit"]),
    (lambda s: s.replace('type = "Boolean"', 'type = "Boolean"\nunit = "m"'), ["'ok'", "no unit"]),
    (lambda s: s.replace('frame = "C"', 'frame = "C"\nfrme = "C"'), ["unknown key", "'frme'"]),
    (lambda s: s.replace('name = "ok"', 'name = "F_cmd_C"'), ["declared twice"]),
    (lambda s: s.replace("[0.0, 0.0, 1.5]", '[0.0, "x", 1.5]'), ["start", "not a number"]),
    (lambda s: s + "\n[[port\n", ["not valid TOML"]),
])
def test_malformed_contract_names_file_and_key(tmp_path, edit, words):
    path = write(tmp_path, edit(textwrap.dedent(GOOD)))
    with pytest.raises(ContractError) as info:
        load_contract(path)
    message = str(info.value)
    assert str(path) in message
    for w in words:
        assert w in message


def test_guidance_and_control_contracts_mark_what_a_law_may_ignore():
    control = find_contract("control")
    optional = {p.name for p in control.ports if p.optional}
    # a law that switches nothing at capture need not read the phase
    assert {"r_E_O_ref", "q_O_E_ref", "r_T_O_est", "M_cmd_C", "phase"} <= optional
    assert not optional & {"r_C_O_est", "q_O_C_est", "q_est", "qd_est", "r_C_O_ref", "q_O_C_ref",
                           "q_ref", "qd_ref", "F_cmd_C", "tau_q_cmd"}
    guidance = find_contract("guidance")
    outputs = {p.name for p in guidance.outputs}
    # everything a law may read from the guidance, the guidance gives (the fix flag
    # comes from the navigation, the wheel momentum from the wheels)
    from_guidance = {p.name for p in control.inputs if not p.name.endswith("_est")} - {"tc_valid", "h_rw_C"}
    assert from_guidance <= outputs
    assert {"grip", "phase"} <= outputs and all(p.required for p in guidance.outputs)


def test_missing_contract_file(tmp_path):
    with pytest.raises(ContractError, match="file not found"):
        load_contract(tmp_path / "nope.toml")


@pytest.mark.parametrize("slot", SLOTS)
def test_project_slot_contracts_load(slot):
    c = find_contract(slot)
    assert c.slot == slot and c.path.parent.name == slot
    assert c.inputs and c.outputs
    for p in c.ports:
        if p.type == "Real":
            base_units(p.unit)     # every unit symbol is known


def test_default_rates_follow_design():
    rates = {s: find_contract(s).default_step_s for s in SLOTS}
    assert rates == {"thrusters": 0.01, "reaction_wheels": 0.01, "joint_motors": 0.01,
                     "imu": 0.01, "encoders": 0.01, "star_tracker": 0.1, "gnss": 1.0}


def test_lookup_of_unknown_slot_lists_known_ones():
    with pytest.raises(ContractError) as info:
        find_contract("warp_drive")
    assert "warp_drive" in str(info.value) and "thrusters" in str(info.value)


def test_contract_lookup_in_other_folder_and_slot_clash(tmp_path):
    (tmp_path / "a").mkdir()
    write(tmp_path / "a", GOOD)
    assert find_contract("demo", tmp_path).path == (tmp_path / "a" / "contract.toml").resolve()
    (tmp_path / "b").mkdir()
    write(tmp_path / "b", GOOD)
    with pytest.raises(ContractError, match="already has a contract"):
        contract_paths(tmp_path)


def test_unit_manifest_errors_name_the_file(tmp_path):
    path = write(tmp_path, 'name = "x"\nslot = "imu"\nkind = "python"\n', "unit.toml")
    with pytest.raises(ContractError) as info:
        load_unit_manifest(path)
    assert str(path) in str(info.value) and "'kind'" in str(info.value)
    path = write(tmp_path, 'name = "x"\nslot = "imu"\nkind = "pythonfmu"\n', "unit.toml")
    with pytest.raises(ContractError, match="missing key 'slave'"):
        load_unit_manifest(path)


def test_scalar_names_and_port_validation():
    assert scalar_names("q", 1) == ["q"]
    assert scalar_names("q", 2) == ["q[1]", "q[2]"]
    with pytest.raises(ContractError, match="size"):
        Port("x", size=0, unit="m")
    with pytest.raises(ContractError, match="identifier"):
        Port("x[1]", unit="m")


@pytest.mark.parametrize("unit, exps, factor", [
    ("N.m.s", {"kg": 1, "m": 2, "s": -1}, 1.0),
    ("m/s2", {"m": 1, "s": -2}, 1.0),
    ("kg.m2", {"kg": 1, "m": 2}, 1.0),
    ("1", {}, 1.0),
    ("deg/s", {"rad": 1, "s": -1}, math.pi / 180),
    ("N.m/rad", {"kg": 1, "m": 2, "s": -2, "rad": -1}, 1.0),
])
def test_base_units(unit, exps, factor):
    got, f = base_units(unit)
    assert got == exps and f == pytest.approx(factor)


def test_unknown_unit_symbol():
    with pytest.raises(ContractError, match="furlong"):
        base_units("furlong/s")


def test_behaviour_table_is_kept_and_must_be_a_table(tmp_path):
    text = textwrap.dedent(GOOD) + '\n[behaviour]\nchecks = ["sensor_unbiased"]\n[behaviour.truth]\nF_cmd_C = [1.0, 2.0, 3.0]\n'
    c = load_contract(write(tmp_path, text))
    assert c.behaviour == {"checks": ["sensor_unbiased"], "truth": {"F_cmd_C": [1.0, 2.0, 3.0]}}
    bad = write(tmp_path, 'behaviour = 3\n' + textwrap.dedent(GOOD), "bad.toml")
    with pytest.raises(ContractError, match="'behaviour' must be a table"):
        load_contract(bad)


@pytest.mark.parametrize("slot", ["imu", "star_tracker", "gnss", "encoders"])
def test_sensor_behaviour_settings_name_real_ports(slot):
    c = find_contract(slot)
    b = c.behaviour
    for measured, truth in b["pairs"].items():
        assert c.port(measured).causality == "output" and c.port(truth).causality == "input"
        assert len(b["truth"][truth]) == c.port(truth).size
        assert b["tolerance"][measured] > 0
    for measured, flag in b.get("valid", {}).items():
        assert c.port(flag).type == "Boolean"

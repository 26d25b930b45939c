"""Slot contract checks: structure (names, causality, type, unit, size, mapping) and
the behavioural harness, on the compiled lag FMU (input u [m], output y [m])."""
from __future__ import annotations

import textwrap

import pytest

import fmu_factory
from proxops.master.conformance import check_fmu
from proxops.master.conformance.contract import ContractError, load_contract

LAG_CONTRACT = """
slot = "lagsensor"
summary = "a sensor that follows its truth input"
default_step_s = 0.01

[[port]]
name = "u"
causality = "input"
type = "Real"
unit = "m"
start = [0.25]

[[port]]
name = "y"
causality = "output"
type = "Real"
unit = "m"

[[port]]
name = "n_steps"
causality = "output"
type = "Integer"

[[port]]
name = "tau"
causality = "parameter"
type = "Real"
unit = "s"

[behaviour]
checks = ["sensor_unbiased"]
pairs = { y = "u" }
parameters = { tau = 0.001 }
tolerance = { y = 1e-6 }
samples = 50
"""


def write_contract(tmp_path, text=LAG_CONTRACT, slot="lagsensor"):
    folder = tmp_path / "units" / slot
    folder.mkdir(parents=True)
    (folder / "contract.toml").write_text(textwrap.dedent(text))
    return folder / "contract.toml"


def replace_port(text, old_block_start, new_block):
    """The contract text with the [[port]] starting at ``old_block_start`` replaced."""
    head, _, rest = text.partition(old_block_start)
    _, sep, tail = rest.partition("\n\n")
    return head + new_block + sep + tail


def test_matching_fmu_passes_structure_and_behaviour(good_fmu, tmp_path):
    contract = write_contract(tmp_path)
    report = check_fmu(good_fmu, slot_contract=contract)
    assert report.slot == "lagsensor"
    assert {"slot", "behaviour"} <= set(report.checks_run)
    assert report.passed, report.format_table()
    (note,) = [f for f in report.findings if f.rule == "SLOT-BEHAVIOUR"]
    assert note.severity == "info" and "mean error" in note.message


def test_slot_name_is_resolved_in_a_units_directory(good_fmu, tmp_path):
    write_contract(tmp_path)
    report = check_fmu(good_fmu, slot_contract="lagsensor", units_dir=tmp_path / "units",
                       dynamic=False)
    assert report.slot == "lagsensor" and report.passed


def test_unknown_slot_lists_known_slots(good_fmu, tmp_path):
    write_contract(tmp_path)
    report = check_fmu(good_fmu, slot_contract="nosuchslot", units_dir=tmp_path / "units",
                       dynamic=False)
    (f,) = [f for f in report.findings if f.rule == "SLOT-CONTRACT"]
    assert "nosuchslot" in f.message and "lagsensor" in f.message
    assert not report.passed


def test_biased_sensor_fails_the_behavioural_check(good_fmu, tmp_path):
    contract = write_contract(tmp_path, LAG_CONTRACT.replace("tau = 0.001", "tau = 0.001, bias = 0.01"))
    report = check_fmu(good_fmu, slot_contract=contract)
    (f,) = [f for f in report.findings if f.rule == "SLOT-BEHAVIOUR"]
    assert f.severity == "error" and "mean error 0.01" in f.message
    assert not report.passed


def test_slow_sensor_fails_a_tight_tolerance(good_fmu, tmp_path):
    # tau = 0.5 s: after 0.6 s the lag has not reached its truth -> measured bias
    contract = write_contract(tmp_path, LAG_CONTRACT.replace("tau = 0.001", "tau = 0.5"))
    report = check_fmu(good_fmu, slot_contract=contract)
    assert "SLOT-BEHAVIOUR" in report.rule_ids("error")


@pytest.mark.parametrize("edit, rule", [
    (lambda t: replace_port(t, '[[port]]\nname = "y"', '[[port]]\nname = "z"\ncausality = "output"\n'
                                                       'type = "Real"\nunit = "m"'), "SLOT-MISSING-VAR"),
    (lambda t: t.replace('name = "u"\ncausality = "input"', 'name = "u"\ncausality = "output"'),
     "SLOT-CAUSALITY"),
    (lambda t: t.replace('name = "n_steps"\ncausality = "output"\ntype = "Integer"',
                         'name = "n_steps"\ncausality = "output"\ntype = "Boolean"'), "SLOT-TYPE"),
    (lambda t: t.replace('name = "y"\ncausality = "output"\ntype = "Real"\nunit = "m"',
                         'name = "y"\ncausality = "output"\ntype = "Real"\nunit = "m/s"'), "SLOT-UNIT"),
    (lambda t: t.replace('name = "y"\ncausality = "output"\ntype = "Real"\nunit = "m"',
                         'name = "y"\ncausality = "output"\ntype = "Real"\nunit = "mm"'), "SLOT-UNIT-SCALE"),
    # (a scalar start is broadcast: the one parser refuses a 1-value list for size 3)
    (lambda t: t.replace('name = "u"\ncausality = "input"\ntype = "Real"',
                         'name = "u"\ncausality = "input"\ntype = "Real"\nsize = 3')
     .replace("start = [0.25]", "start = 0.25"), "SLOT-SIZE"),
])
def test_structural_mismatch_is_flagged(good_fmu, tmp_path, edit, rule):
    text = edit(LAG_CONTRACT)
    assert text != LAG_CONTRACT
    report = check_fmu(good_fmu, slot_contract=write_contract(tmp_path, text), dynamic=False)
    assert rule in report.rule_ids(), report.format_table()


@pytest.mark.parametrize("causality, severity", [("output", "warning"), ("input", "info")])
def test_optional_port_missing_does_not_fail(good_fmu, tmp_path, causality, severity):
    text = LAG_CONTRACT.replace('checks = ["sensor_unbiased"]', "checks = []") + (
        f'\n[[port]]\nname = "extra"\ncausality = "{causality}"\ntype = "Real"\nunit = "m"\n'
        'optional = true\n')
    report = check_fmu(good_fmu, slot_contract=write_contract(tmp_path, text), dynamic=False)
    assert report.rule_ids() == {"SLOT-OPTIONAL-VAR"} and report.passed
    assert report.findings[0].severity == severity


def test_mapping_file_renames_contract_ports(good_fmu, tmp_path):
    # a third-party FMU would call the truth 'u' what the contract calls 'truth'
    text = LAG_CONTRACT.replace('name = "u"', 'name = "truth"').replace('pairs = { y = "u" }',
                                                                        'pairs = { y = "truth" }')
    contract = write_contract(tmp_path, text)
    unmapped = check_fmu(good_fmu, slot_contract=contract, dynamic=False)
    assert "SLOT-MISSING-VAR" in unmapped.rule_ids()
    for table in ("map", "ports"):
        mapping = tmp_path / f"{table}.toml"
        mapping.write_text(f'[{table}]\ntruth = "u"\n')
        mapped = check_fmu(good_fmu, slot_contract=contract, mapping=mapping)
        assert mapped.passed, mapped.format_table()
        assert any(f.rule == "SLOT-BEHAVIOUR" for f in mapped.findings)


def test_mapping_of_unknown_port_is_reported(good_fmu, tmp_path):
    contract = write_contract(tmp_path)
    report = check_fmu(good_fmu, slot_contract=contract, mapping={"ports": {"nonsense": "u"}},
                       dynamic=False)
    assert "SLOT-CONTRACT" in report.rule_ids("error")


def test_vector_port_against_structured_elements(tmp_path, fmu_build_dir):
    # rename u -> r[1] and add r[2], r[3] as parameters: size matches, causality does not
    def edit(root):
        fmu_factory.variable(root, "u").set("name", "r[1]")
        for k, name in ((2, "x0"), (3, "bias")):
            fmu_factory.variable(root, name).set("name", f"r[{k}]")
    fmu = fmu_factory.edit_model_description(fmu_build_dir / "lag_good.fmu", tmp_path / "vec.fmu", edit)
    text = 'slot = "vec"\n[[port]]\nname = "r"\ncausality = "input"\ntype = "Real"\nsize = 3\nunit = "m"\n'
    report = check_fmu(fmu, slot_contract=write_contract(tmp_path, text, "vec"), dynamic=False)
    (f,) = [f for f in report.findings if f.rule.startswith("SLOT")]
    assert f.rule == "SLOT-CAUSALITY" and "r[2]" in f.message
    text4 = text.replace("size = 3", "size = 4")
    report4 = check_fmu(fmu, slot_contract=write_contract(tmp_path / "b", text4, "vec"), dynamic=False)
    assert "SLOT-SIZE" in report4.rule_ids() and "r[4]" in report4.findings[0].message


def test_contract_with_bad_causality_is_refused(tmp_path):
    path = write_contract(tmp_path, 'slot = "x"\n[[port]]\nname = "a"\ncausality = "sideways"\ntype = "Real"\n', "x")
    with pytest.raises(ContractError, match="sideways"):
        load_contract(path)


MOMENTUM_CONTRACT = """
slot = "conserving"
default_step_s = 0.01

[[port]]
name = "u"
causality = "input"
type = "Real"
unit = "m"
start = [0.0]

[[port]]
name = "y"
causality = "output"
type = "Real"
unit = "m"

[behaviour]
checks = ["proxops.units.plant.behaviour:momentum_conserved"]
momentum_ports = ["y"]
steps = 20
"""


@pytest.mark.parametrize("u, passes", [(0.0, True), (1.0, False)])
def test_momentum_conserved_check_measures_drift(good_fmu, tmp_path, u, passes):
    # the lag starts at x0 = 0: with u = 0 its output stays put, with u = 1 it drifts
    text = MOMENTUM_CONTRACT + f"truth = {{ u = {u} }}\n"
    report = check_fmu(good_fmu, slot_contract=write_contract(tmp_path, text, "conserving"))
    (f,) = [f for f in report.findings if f.rule == "SLOT-BEHAVIOUR"]
    assert (f.severity == "info") is passes and report.passed is passes, f.message
    assert "largest drift" in f.message and "20 steps" in f.message


def test_fmi3_arrays_bind_to_vector_ports(good_fmu, fmu_build_dir, tmp_path):
    fmu = fmu_factory.pack_fmi3_static(tmp_path / "lag3.fmu", fmu_build_dir / "lag_good.so")
    text = ('slot = "arr"\n[[port]]\nname = "r"\ntype = "Real"\nsize = 3\nunit = "m"\n\n'
            '[[port]]\nname = "s"\ntype = "Real"\nsize = 3\nunit = "m"\n')
    report = check_fmu(fmu, slot_contract=write_contract(tmp_path, text, "arr"), dynamic=False)
    # r is a 3-array; s has the length of structural parameter n = 2
    (f,) = [f for f in report.findings if f.rule.startswith("SLOT")]
    assert f.rule == "SLOT-SIZE" and "array of 2 elements" in f.message and f.where == "s"


def test_slot_without_behavioural_check_says_so(good_fmu, tmp_path):
    text = LAG_CONTRACT.replace('slot = "lagsensor"', 'slot = "unchecked"').split(
        "[behaviour]")[0]   # no [behaviour] table: no check
    report = check_fmu(good_fmu, slot_contract=write_contract(tmp_path, text, "unchecked"))
    (f,) = [f for f in report.findings if f.rule == "SLOT-BEHAVIOUR-NONE"]
    assert f.severity == "info" and "unchecked" in f.message and report.passed


@pytest.mark.parametrize("expected, passes", [(0.25, True), (0.3, False)])
def test_reference_response_compares_settled_outputs(good_fmu, tmp_path, expected, passes):
    text = LAG_CONTRACT.split("[behaviour]")[0] + (
        '[behaviour]\nchecks = ["reference_response"]\nsettle_steps = 20\n'
        "parameters = { tau = 0.001 }\ntruth = { u = 0.25 }\n"
        f"expected = {{ y = {expected} }}\ntolerance = {{ y = 1e-6 }}\n")
    report = check_fmu(good_fmu, slot_contract=write_contract(tmp_path, text))
    (f,) = [f for f in report.findings if f.rule == "SLOT-BEHAVIOUR"]
    assert (f.severity == "info") is passes, f.message
    assert "y: largest error" in f.message

"""Checks the unit tests share: the built FMU validates and fits its slot; a test
slave, built into an FMU, run through the slot's conformance checker."""
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from proxops.units.common.contract import find_contract


def check_fmu_fits_slot(fmu_path, slot, omitted=()):
    assert validate_fmu(str(fmu_path)) == []
    md = read_model_description(str(fmu_path))
    variables = {v.name: v for v in md.modelVariables}
    for port in find_contract(slot).ports:
        absent = not any(name in variables for name in port.scalar_names)
        if port.name in omitted or (absent and not port.required):
            # a twin may leave out optional ports (e.g. the real navigation's NIS
            # statistics), never a required one
            assert not port.required, f"{port.name} is required by slot {slot!r}"
            continue
        for name in port.scalar_names:
            v = variables[name]
            assert v.causality == port.causality and v.type == port.type
            if port.unit:
                assert v.unit == port.unit


def failures(report) -> list[str]:
    """A conformance report's failures, one "rule: message" line each."""
    return [f"{f.rule}: {f.message}" for f in report.failures]


def check_test_slave(tmp_path, name: str, slot: str, slave: str):
    """The conformance report against ``slot`` of the test slave ``slave``
    ("module:Class") built as unit ``name`` in ``tmp_path``."""
    from proxops.master.conformance import check_fmu
    from proxops.units import build
    from proxops.units.common.contract import UnitManifest
    manifest = UnitManifest(name=name, slot=slot, kind="pythonfmu", directory=tmp_path, slave=slave)
    return check_fmu(build.build_manifest(manifest, tmp_path)[0][0], slot_contract=slot)


def assert_conforms(fmu_path, slot: str):
    """The FMU passes the conformance checker against ``slot``, a behavioural
    check of the slot among the checks that really ran."""
    from proxops.master.conformance import check_fmu
    report = check_fmu(fmu_path, slot_contract=slot)
    assert report.passed, failures(report)
    assert "behaviour" in report.checks_run and "SLOT-BEHAVIOUR" in report.rule_ids()

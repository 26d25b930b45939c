"""Both navigation FMUs pass the project's conformance checker against the
navigation slot (static, dynamic, behaviour), and the behavioural check fails a
unit that misplaces the target."""
import pytest

from proxops.master.conformance import check_fmu
from proxops.units import build
from proxops.units.common.contract import find_contract


@pytest.mark.parametrize("unit", ["navigation", "navigation_ideal"])
def test_navigation_conforms_to_the_navigation_slot(unit):
    report = check_fmu(build.build_unit(unit), slot_contract="navigation")
    assert report.passed, [f"{f.rule}: {f.message}" for f in report.failures]
    assert "behaviour" in report.checks_run and "SLOT-BEHAVIOUR" in report.rule_ids()


def test_behaviour_check_catches_a_misplaced_target(tmp_path):
    """The same FMU with its body camera believed 5 cm off: the scene no longer
    adds up and the check must say so."""
    text = find_contract("navigation").path.read_text()
    text += '\n[behaviour.parameters]\n"cs_r_S_B[2]" = 0.05\n'
    path = tmp_path / "contract.toml"
    path.write_text(text)
    report = check_fmu(build.build_unit("navigation"), slot_contract=str(path))
    assert not report.passed
    assert any("target relative to the chaser" in f.message for f in report.failures)

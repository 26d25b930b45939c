"""The plant's behavioural check lives with the plant and is named by its contract."""
from proxops.master.conformance import check_fmu
from proxops.units.catalog import CATALOG


def test_plant_contract_names_its_momentum_check_and_the_plant_passes_it():
    contract = CATALOG.contract_path("plant")
    report = check_fmu(CATALOG.fmu_path("plant", build=True), slot_contract=contract)
    found = [f for f in report.findings if f.rule == "SLOT-BEHAVIOUR"]
    assert {f.message.split(":")[0] for f in found} == {"momentum_conserved"}, found
    # one finding per momentum port, each a measured drift within its bound
    assert sorted(f.message.split(": ")[1] for f in found) == ["L_tot_O", "p_tot_O"]
    assert all(f.severity == "info" and "largest drift" in f.message for f in found), found

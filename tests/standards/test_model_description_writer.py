"""The one modelDescription writer of every FMU (proxops.contract.cfmu.model_description):
its FMI 2.0 and 3.0 output passes FMPy's schema validation and reads back as written."""
import pytest
from fmpy.model_description import read_model_description

from proxops.contract.cfmu import model_description as md


def _variables(fmi3: bool):
    out = [md.Variable("time", 0, causality="independent", unit="s")] if fmi3 else []
    return out + [
        md.Variable("k", 1, causality="parameter", variability="fixed", unit="1/s", start=(2.0,),
                    description="rate & <gain>"),
        md.Variable("u", 2, causality="input", unit="deg", start=(0.0,)),
        md.Variable("x", 3, initial="exact", unit="m", start=(1.0,)),
        md.Variable("der(x)", 4, initial="calculated", derivative="x"),
        md.Variable("y", 5, causality="output"),
        md.Variable("n", 6, "Integer", "output", "discrete"),
        md.Variable("on", 7, "Boolean", "parameter", "fixed", start=(True,)),
    ]


@pytest.mark.parametrize("fmi3", [False, True])
def test_written_description_validates_and_reads_back(tmp_path, fmi3):
    outputs = [md.Unknown("y", ("u",)), md.Unknown("n", ())]
    text = md.write(3 if fmi3 else 2, model_name="m", token="{00000000-0000-0000-0000-000000000001}",
                    variables=_variables(fmi3), interfaces={
                        "ModelExchange": {"modelIdentifier": "m"},
                        "CoSimulation": {"modelIdentifier": "m", "canHandleVariableCommunicationStepSize": "true"}},
                    default_experiment={"stopTime": "1"}, log_categories=[("logInfo", "info")],
                    outputs=outputs, derivatives=[md.Unknown("der(x)")],
                    initial_unknowns=outputs + [md.Unknown("der(x)")], event_indicators=0)
    path = tmp_path / "modelDescription.xml"
    path.write_text(text)
    d = read_model_description(str(path), validate=True)
    by_name = {v.name: v for v in d.modelVariables}
    assert by_name["der(x)"].derivative is by_name["x"]
    assert by_name["k"].description == "rate & <gain>" and by_name["k"].start == "2.0"
    assert by_name["on"].start == "true"
    assert [o.variable.name for o in d.outputs] == ["y", "n"]
    assert [v.name for v in d.outputs[0].dependencies] == ["u"] and d.outputs[1].dependencies == []
    assert {u.name: (u.baseUnit.rad, u.baseUnit.factor) for u in d.unitDefinitions}["deg"][0] == 1
    assert d.coSimulation is not None and d.modelExchange is not None


def test_fmi3_array_has_its_dimension_and_fmi2_refuses_one(tmp_path):
    arr = md.Variable("v", 1, causality="parameter", variability="fixed", unit="m", start=(1.0, 2.0, 3.0), size=3)
    text = md.write(3, model_name="a", token="{t}", variables=[md.Variable("time", 0, causality="independent"), arr],
                    interfaces={"CoSimulation": {"modelIdentifier": "a"}})
    path = tmp_path / "modelDescription.xml"
    path.write_text(text)
    v = {x.name: x for x in read_model_description(str(path), validate=True).modelVariables}["v"]
    assert [int(dim.start) for dim in v.dimensions] == [3] and v.start == "1.0 2.0 3.0"
    with pytest.raises(ValueError, match="'v'.*no arrays"):
        md.write(2, model_name="a", token="{t}", variables=[arr], interfaces={"CoSimulation": {"modelIdentifier": "a"}})


@pytest.mark.parametrize("fmi3", [False, True])
def test_strings_root_attributes_and_a_tools_annotations(tmp_path, fmi3):
    # what the Python units need from the writer (UnitSlave.model_description)
    variables = [md.Variable("time", 0, causality="independent")] if fmi3 else []
    variables += [md.Variable("folder", 1, "String", "parameter", "fixed", initial="exact", start=("a b",)),
                  md.Variable("x", 2, causality="parameter", variability="fixed", start=(0.1 + 0.2,))]
    text = md.write(3 if fmi3 else 2, model_name="s", token="{t}", variables=variables,
                    interfaces={"CoSimulation": {"modelIdentifier": "s"}},
                    attributes={"author": "proxops", "license": "BSD-3-Clause"},
                    annotations={"proxops": [("Unit", {"unit": "s", "slot": "imu"})]})
    path = tmp_path / "modelDescription.xml"
    path.write_text(text)
    d = read_model_description(str(path), validate=True)
    by_name = {v.name: v for v in d.modelVariables}
    assert by_name["folder"].type == "String" and by_name["folder"].start == "a b"
    assert float(by_name["x"].start) == 0.1 + 0.2      # every digit a float needs
    assert d.author == "proxops" and d.license == "BSD-3-Clause"
    assert ('<Tool name="proxops">' if not fmi3 else '<Annotation type="proxops">') in text
    assert '<Unit unit="s" slot="imu"/>' in text
    assert md.relaid(text.encode()) == text

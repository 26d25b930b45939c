"""UnitSlave + build, exercised through real FMUs loaded by FMPy."""
import multiprocessing
import os
import shutil
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from proxops.units import build
from proxops.units.catalog import CATALOG
from proxops.units.common.contract import UnitManifest

from proxops.units.common.tests.fmu_helpers import Driven

HERE = Path(__file__).resolve().parent
ERROR, DISCARD = 3, 2


def faulty_manifest(directory=HERE):
    return UnitManifest(name="faulty_test", slot="imu", kind="pythonfmu", directory=directory,
                        slave="proxops.units.common.tests.faulty_slave:FaultySlave",
                        summary="test-only unit")


@pytest.fixture(scope="module")
def out_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("fmus")


@pytest.fixture(scope="module")
def faulty_fmu(out_dir):
    return build.build_manifest(faulty_manifest(), out_dir)[0][0]


@pytest.fixture(scope="module")
def imu_fmu(out_dir):
    return build.build_unit("imu_ideal", out_dir)


@pytest.fixture
def faulty(faulty_fmu):
    d = Driven(faulty_fmu, "faulty1")
    yield d
    d.close()


def md_root(fmu):
    with zipfile.ZipFile(fmu) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


def test_built_fmus_pass_fmpy_validate(faulty_fmu, imu_fmu):
    assert validate_fmu(str(faulty_fmu)) == []
    assert validate_fmu(str(imu_fmu)) == []


def test_model_description_has_units_structure_and_unique_identifier(faulty_fmu):
    root = md_root(faulty_fmu)
    assert root.get("variableNamingConvention") == "structured"
    assert root.get("modelName") == "faulty_test"
    assert root.find("CoSimulation").get("modelIdentifier") == "proxops_faulty_test"
    units = {u.get("name"): u.find("BaseUnit").attrib for u in root.find("UnitDefinitions")}
    assert units["rad/s"] == {"rad": "1", "s": "-1"} and units["m/s2"] == {"m": "1", "s": "-2"}
    svs = root.find("ModelVariables").findall("ScalarVariable")
    by_name = {sv.get("name"): (i, sv) for i, sv in enumerate(svs, start=1)}
    assert by_name["w_meas_C[2]"][1].find("Real").get("unit") == "rad/s"
    assert by_name["offset_C[3]"][1].get("causality") == "parameter"
    assert by_name["mode"][1].find("Integer").get("start") == "0"
    assert by_name["enabled"][1].find("Boolean").get("start") == "true"
    outputs = {i for i, sv in by_name.values() if sv.get("causality") == "output"}
    structure = root.find("ModelStructure")
    assert {int(u.get("index")) for u in structure.find("Outputs")} == outputs
    initial = structure.find("InitialUnknowns")
    assert {int(u.get("index")) for u in initial} == outputs
    inputs = {i for i, sv in by_name.values() if sv.get("causality") == "input"}
    deps = set(map(int, initial[0].get("dependencies").split()))
    assert inputs <= deps
    assert root.find("DefaultExperiment").get("stepSize") == "0.01"
    tag = root.find("VendorAnnotations/Tool[@name='proxops']/Unit")
    assert tag.get("slot") == "imu" and tag.get("unit") == "faulty_test" and tag.get("interface")


def test_model_description_is_the_one_writers_text(faulty_fmu):
    # pythonfmu's builder serialises the tree its own way; the build puts the
    # writer's text (proxops.contract.cfmu.model_description) into the FMU
    from proxops.contract.cfmu.model_description import relaid
    with zipfile.ZipFile(faulty_fmu) as z:
        raw = z.read("modelDescription.xml")
    assert raw.decode() == relaid(raw)
    assert raw.startswith(b'<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription ')


def test_time_zero_outputs_and_step(faulty):
    faulty.set("gain", 2.0)
    faulty.set("offset_C", [0.0, 0.0, 0.5])
    faulty.initialise(w_CI_C=[0.1, -0.2, 0.3])
    assert faulty.get("w_meas_C", 3) == pytest.approx([0.2, -0.4, 1.1])
    assert faulty.get("n_steps") == [0]
    faulty.step(0.0, 0.01)
    faulty.set("w_CI_C", [1.0, 0.0, 0.0])
    faulty.step(0.01, 0.01)
    assert faulty.get("n_steps") == [2]
    assert faulty.get("w_meas_C", 3) == pytest.approx([2.0, 0.0, 0.5])
    # f_meas_C integrates the rate input held over each step
    assert faulty.get("f_meas_C", 3) == pytest.approx([0.001 + 0.01, -0.002, 0.003])


def test_exception_in_step_is_logged_error_not_fatal(faulty):
    faulty.set("fail_at_s", 0.02)
    faulty.initialise()
    faulty.step(0.0, 0.01)
    faulty.step(0.01, 0.01)
    with pytest.raises(Exception, match="status 2"):
        faulty.step(0.02, 0.01)
    errors = [m for s, m in faulty.messages if s == ERROR]
    assert errors and "faulty1" in errors[0] and "ZeroDivisionError" in errors[0]
    assert "t=0.02" in errors[0] and "faulty_slave.py" in errors[0]
    # the instance stays in its error state (no crash, no silent recovery) ...
    with pytest.raises(Exception, match="status 2"):
        faulty.step(0.03, 0.01)
    assert "needs fmi2Reset" in faulty.messages[-1][1]
    # ... until it is reset
    faulty.slave.reset()
    faulty.initialise()
    faulty.step(0.0, 0.01)
    assert faulty.get("n_steps") == [1]


@pytest.mark.parametrize("name, value, words", [
    ("gain", float("nan"), ["gain", "not finite"]),
    ("gain", -1.0, ["gain", "below its minimum"]),
    ("offset_C[2]", float("inf"), ["offset_C[2]", "not finite"]),
])
def test_bad_parameter_is_reported_by_name(faulty, name, value, words):
    faulty.slave.setReal([faulty.vr[name]], [value])
    faulty.initialise()
    errors = [m for s, m in faulty.messages if s == ERROR]
    assert errors, "setup with a bad parameter must log an error"
    for w in words:
        assert w in errors[0]
    with pytest.raises(Exception, match="status 2"):
        faulty.step(0.0, 0.01)


def test_wrong_output_shape_names_the_output(faulty):
    faulty.set("mode", 1)
    faulty.initialise()
    with pytest.raises(Exception, match="status 2"):
        faulty.step(0.0, 0.01)
    assert "w_meas_C" in faulty.messages[-1][1] and "shape" in faulty.messages[-1][1]


def test_nonpositive_step_is_refused(faulty):
    faulty.initialise()
    with pytest.raises(Exception, match="status 2"):
        faulty.step(0.0, 0.0)
    assert "step size must be > 0" in faulty.messages[-1][1]


def test_fmu_state_round_trip_and_serialisation(faulty):
    faulty.initialise(w_CI_C=[1.0, 2.0, 3.0])
    for k in range(3):
        faulty.step(k * 0.01, 0.01)
    state = faulty.slave.getFMUstate()
    blob = faulty.slave.serializeFMUstate(state)
    saved = faulty.get("f_meas_C", 3) + faulty.get("n_steps")
    for k in range(3, 6):
        faulty.step(k * 0.01, 0.01)
    assert faulty.get("n_steps") == [6]
    faulty.slave.setFMUstate(state)
    assert faulty.get("f_meas_C", 3) + faulty.get("n_steps") == saved
    faulty.step(0.03, 0.01)
    after_restore = faulty.get("f_meas_C", 3)
    faulty.slave.setFMUstate(faulty.slave.deSerializeFMUstate(blob))
    faulty.step(0.03, 0.01)
    assert faulty.get("f_meas_C", 3) == after_restore
    faulty.slave.freeFMUstate(state)


def test_two_different_unit_fmus_in_one_process(faulty_fmu, imu_fmu):
    a, b = Driven(faulty_fmu, "a"), Driven(imu_fmu, "b")
    b2 = Driven(imu_fmu, "b2")
    try:
        a.initialise(w_CI_C=[1.0, 0.0, 0.0])
        b.initialise(w_CI_C=[0.0, 5.0, 0.0])
        b2.initialise(w_CI_C=[0.0, 0.0, 7.0])
        for d in (a, b, b2):
            d.step(0.0, 0.01)
        assert a.get("w_meas_C", 3) == [1.0, 0.0, 0.0]
        assert b.get("w_meas_C", 3) == [0.0, 5.0, 0.0]
        assert b2.get("w_meas_C", 3) == [0.0, 0.0, 7.0]
    finally:
        for d in (a, b, b2):
            d.close()


def test_second_build_is_skipped_and_a_source_change_rebuilds(tmp_path):
    unit_dir = tmp_path / "unit"
    unit_dir.mkdir()
    (unit_dir / "model.py").write_text("VERSION = 1\n")
    manifest = faulty_manifest(unit_dir)
    out = tmp_path / "out"
    (fmu,), rebuilt = build.build_manifest(manifest, out)
    assert rebuilt and fmu.is_file()
    mtime = fmu.stat().st_mtime_ns
    (fmu2,), rebuilt = build.build_manifest(manifest, out)
    assert not rebuilt and fmu2 == fmu and fmu.stat().st_mtime_ns == mtime
    (unit_dir / "model.py").write_text("VERSION = 2\n")
    assert build.build_manifest(manifest, out)[1]
    assert build.build_manifest(manifest, out, force=True)[1]
    assert not list(out.glob(".*.fmu")), "no staging files may be left behind"


def _build_in_process(out):
    return str(build.build_manifest(faulty_manifest(), Path(out), force=True)[0][0])


def test_concurrent_builds_do_not_corrupt(tmp_path):
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(2) as pool:
        paths = pool.map(_build_in_process, [str(tmp_path)] * 2)
    assert len(set(paths)) == 1
    assert validate_fmu(paths[0]) == []
    assert not list(tmp_path.glob(".*.fmu"))


def test_bad_slave_reference_is_a_clear_build_error(tmp_path):
    bad = UnitManifest(name="bad", slot="imu", kind="pythonfmu", directory=tmp_path,
                       slave="proxops.units.common.tests.faulty_slave:NoSuchSlave")
    with pytest.raises(build.BuildError, match="'bad'.*no class 'NoSuchSlave'"):
        build.build_manifest(bad, tmp_path)


def test_catalog_lists_units_and_builds_on_demand(out_dir, monkeypatch):
    monkeypatch.setenv("PROXOPS_FMU_DIR", str(out_dir))
    units = {u["name"]: u for u in CATALOG.units()}
    for slot in ("thrusters", "reaction_wheels", "joint_motors", "imu", "star_tracker",
                 "gnss", "encoders"):
        assert f"{slot}_ideal" in units and units[f"{slot}_ideal"]["slot"] == slot
        assert slot in CATALOG.slots()
        assert CATALOG.contract_path(slot).name == "contract.toml"
    assert units["gnss_ideal"]["fmus"] == [out_dir / "gnss_ideal.fmu"]
    path = CATALOG.fmu_path("gnss_ideal")
    assert path == out_dir / "gnss_ideal.fmu" and path.is_file()
    with pytest.raises(KeyError, match="no_such_unit"):
        CATALOG.fmu_path("no_such_unit")


def test_outputs_follow_inputs_during_initialisation(faulty):
    faulty.slave.setupExperiment(startTime=0.0)
    faulty.slave.enterInitializationMode()
    faulty.set("w_CI_C", [1.0, 2.0, 3.0])
    assert faulty.get("w_meas_C", 3) == [1.0, 2.0, 3.0]
    faulty.set("gain", 3.0)
    faulty.set("w_CI_C", [1.0, 0.0, -1.0])
    assert faulty.get("w_meas_C", 3) == [3.0, 0.0, -3.0]
    faulty.slave.exitInitializationMode()
    assert faulty.get("w_meas_C", 3) == [3.0, 0.0, -3.0]
    # after initialisation, setting an input changes outputs only through doStep
    faulty.set("w_CI_C", [5.0, 5.0, 5.0])
    assert faulty.get("w_meas_C", 3) == [3.0, 0.0, -3.0]
    faulty.step(0.0, 0.01)
    assert faulty.get("w_meas_C", 3) == [15.0, 15.0, 15.0]


def test_unknown_slot_is_a_lookup_error():
    with pytest.raises(LookupError, match="no contract for slot 'nope'"):
        CATALOG.contract_path("nope")


def test_catalog_fmu_paths(out_dir, monkeypatch):
    monkeypatch.setenv("PROXOPS_FMU_DIR", str(out_dir))
    assert CATALOG.fmu_paths("encoders_ideal", build=False) == [out_dir / "encoders_ideal.fmu"]
    (path,) = CATALOG.fmu_paths("encoders_ideal")
    assert path.is_file() and validate_fmu(str(path)) == []


def test_build_all_reports_every_failure_and_builds_the_rest(tmp_path, monkeypatch):
    good = faulty_manifest()
    bad = UnitManifest(name="bad", slot="imu", kind="pythonfmu", directory=tmp_path,
                       slave="no_such_package.slave:X")
    monkeypatch.setattr(build, "discover_units", lambda: {"bad": bad, "faulty_test": good})
    with pytest.raises(build.BuildError) as info:
        build.build_all(tmp_path)
    assert "1 unit(s) failed" in str(info.value) and "no_such_package" in str(info.value)
    assert (tmp_path / "faulty_test.fmu").is_file()


def test_state_snapshot_shares_listed_constants_and_names_uncopyable_ones():
    import threading
    from proxops.units.common.tests.faulty_slave import FaultySlave

    class WithLock(FaultySlave):
        state_shared = ("lock",)

    s = WithLock(instance_name="in-process")
    s.exit_initialization_mode()
    s.lock = threading.Lock()            # neither copyable nor picklable
    state = s._get_fmu_state()
    s.do_step(0.0, 0.01)
    assert s.n == 1
    lock = s.lock
    s._set_fmu_state(WithLock._fmu_state_from_bytes(WithLock._fmu_state_to_bytes(state)))
    assert s.n == 0 and s.lock is lock

    plain = FaultySlave(instance_name="plain")
    plain.exit_initialization_mode()
    plain.lock = threading.Lock()
    with pytest.raises(TypeError):
        plain._get_fmu_state()
    message = plain.log_queue[-1].msg
    assert "lock" in message and "state_shared" in message


def test_step_before_initialisation_is_refused(faulty):
    with pytest.raises(Exception, match="status 2"):
        faulty.step(0.0, 0.01)
    assert "before initialisation" in faulty.messages[-1][1]
    faulty.initialise()
    faulty.step(0.0, 0.01)
    assert faulty.get("n_steps") == [1]


def test_param_defaults_accept_numpy_scalars_and_infer_types():
    from proxops.units.common.fmu_slave import Param
    assert Param("n", np.int64(3)).to_port().type == "Integer"
    assert Param("n", np.int64(3)).to_port().start == (3,)
    assert Param("x", np.float64(0.5), unit="m").to_port().start == (0.5,)
    assert Param("b", np.bool_(True)).to_port().type == "Boolean"
    v = Param("v", np.array([1, 2, 3]), unit="m").to_port()
    assert (v.type, v.size, v.start) == ("Real", 3, (1.0, 2.0, 3.0))
    assert Param("k", [np.int64(1), 2], type="Integer").to_port().start == (1, 2)
    assert Param("g", 2.0).to_port().unit == "1"      # dimensionless unless told


def test_class_declaration_errors_name_the_class_and_port():
    from proxops.units.common.contract import ContractError
    from proxops.units.common.fmu_slave import Param, Port, UnitSlave

    def spec_error(**attrs):
        cls = type("BadSlave", (UnitSlave,), {"slot": "imu", **attrs})
        with pytest.raises(ContractError) as info:
            cls(instance_name="x")
        return str(info.value)

    assert "extra_outputs port 'x'" in spec_error(extra_outputs=[Port("x", causality="input", unit="m")])
    assert "cannot omit port 'w_meas_C'" in spec_error(omit_ports=("w_meas_C",))
    assert "does not have" in spec_error(omit_ports=("nope",))
    msg = spec_error(parameters=[Param("seed", 1.5, unit="1")])
    assert "BadSlave" in msg and "'seed'" in msg and "type" in msg
    assert "used twice" in spec_error(parameters=[Param("g", 1.0), Param("g", 2.0)])
    assert "port 'd': unit 'furlong': unknown symbol" in spec_error(parameters=[Param("d", 1.0, unit="furlong")])
    assert "BadSlave" in spec_error(parameters=[Param("r", 1.0, type="Reel")])


def test_fmu_carries_its_documentation_and_contract(imu_fmu):
    with zipfile.ZipFile(imu_fmu) as z:
        names = set(z.namelist())
        assert {"documentation/index.html", "documentation/README.md",
                "documentation/contract.toml"} <= names
        assert b"# imu_ideal" in z.read("documentation/README.md")
        assert b'slot = "imu"' in z.read("documentation/contract.toml")
        scripts = [n for n in names if n.startswith("resources/") and n.endswith(".py")
                   and "/pythonfmu/" not in n and not n.startswith("resources/proxops/")]
        assert scripts == ["resources/proxops_imu_ideal.py"]     # the one entry point
        # and the unit's own code, so the FMU runs where proxops is not installed
        assert {"resources/proxops/units/common/fmu_slave.py", "resources/proxops/units/imu/contract.toml",
                "resources/proxops/units/imu_ideal/unit.toml"} <= names
        assert "resources/requirements.txt" in names


def test_fmu_built_from_an_older_interface_refuses_to_instantiate(tmp_path, monkeypatch):
    from proxops.units.common.fmu_slave import Port
    from proxops.units.common.tests.faulty_slave import FaultySlave

    manifest = UnitManifest(name="faulty_stale", slot="imu", kind="pythonfmu", directory=tmp_path,
                            slave="proxops.units.common.tests.faulty_slave:FaultySlave")
    fmu = build.build_manifest(manifest, tmp_path)[0][0]
    # the unit's code gains an output after the FMU was built
    monkeypatch.setattr(FaultySlave, "extra_outputs",
                        FaultySlave.extra_outputs + [Port("new_output", unit="m")])
    with pytest.raises(RuntimeError) as info:
        Driven(fmu, "stale")
    assert "rebuild it with `proxops build`" in str(info.value)
    assert "faulty_stale" in str(info.value)


def test_integer_output_refuses_a_fraction_and_real_output_a_nan():
    from proxops.units.common.tests.faulty_slave import FaultySlave
    from proxops.units.common.fmu_slave import UnitError
    s = FaultySlave(instance_name="in-process")
    s.exit_initialization_mode()
    with pytest.raises(UnitError, match="non-integer value for Integer output 'n_steps'"):
        s._write_outputs({"n_steps": 2.5}, "step")
    s._write_outputs({"n_steps": np.int32(3)}, "step")
    assert s._values["n_steps"][0] == 3
    with pytest.raises(UnitError, match="non-finite value for output 'w_meas_C'"):
        s._write_outputs({"w_meas_C": [0.0, np.nan, 0.0]}, "step")


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_a_non_finite_input_is_refused_before_the_model_sees_it(faulty, bad):
    """The missing-data rule (docs/signals.md): no port carries NaN as data; the
    base refuses it for every unit, naming the input, before step() runs."""
    faulty.initialise()
    faulty.set("w_CI_C", [0.0, bad, 0.0])
    with pytest.raises(Exception, match="status 2"):
        faulty.step(0.0, 0.01)
    message = [m for s, m in faulty.messages if s == ERROR][0]
    assert "input 'w_CI_C' is not finite" in message and "Missing data" in message
    assert "output" not in message.split("failed:", 1)[1]   # stopped at the input

"""The one C FMU pipeline (proxops.contract.cfmu): binaries folder from the build
machine, one BuildError naming the FMU, atomic archives, stamps."""
import sys
import sysconfig
import zipfile

import fmpy
import pytest

from proxops.contract import cfmu

# the machine's FMI 3.0 platform tuple, derived here without FMPy (independent oracle)
_ARCH = {"x86_64": "x86_64", "amd64": "x86_64", "aarch64": "aarch64", "arm64": "aarch64"}
_OS = {"linux": "linux", "darwin": "darwin", "win32": "windows"}


def test_binaries_folder_is_the_build_machines():
    import platform
    tuple3 = f"{_ARCH[platform.machine().lower()]}-{_OS[sys.platform]}"
    assert cfmu.binaries_folder(3) == tuple3 == cfmu.binaries_folder("3.0")
    assert cfmu.binaries_folder(2) == fmpy.platform
    assert cfmu.library_name("m").endswith(sysconfig.get_config_var("SHLIB_SUFFIX") or ".so")


def test_a_compile_error_is_one_build_error_naming_the_fmu(tmp_path):
    bad = tmp_path / "bad.c"
    bad.write_text("int f(void) { return undeclared; }\n")
    with pytest.raises(cfmu.BuildError) as info:
        cfmu.build_fmu(tmp_path / "broken.fmu", "<x/>", identifier="broken", fmi_version=2, sources=[bad])
    head = str(info.value).splitlines()[0]
    assert head.startswith("broken.fmu: compiling broken") and "undeclared" in str(info.value)
    assert not list(tmp_path.glob("*.fmu")) and not list(tmp_path.glob(".*tmp"))


def test_no_compiler_is_one_line(monkeypatch, tmp_path):
    monkeypatch.setenv("CC", "no-such-cc-proxops")
    with pytest.raises(cfmu.BuildError, match="no C compiler found"):
        cfmu.compiler()


def test_the_unit_framework_and_the_c_builds_share_one_error_class():
    from proxops.units import build
    from proxops.units.plant import build as plant
    assert build.BuildError is plant.BuildError is cfmu.BuildError


def test_pack_and_stamp(tmp_path):
    src = tmp_path / "m.c"
    src.write_text("int proxops_answer(void) { return 42; }\n")
    fmu = cfmu.build_fmu(tmp_path / "m.fmu", "<fmiModelDescription/>", identifier="m", fmi_version=3,
                         sources=[src], files={"sources/m.c": src, "documentation/x.txt": "text"})
    names = zipfile.ZipFile(fmu).namelist()
    assert names == ["modelDescription.xml", f"binaries/{fmpy.platform_tuple}/m{fmpy.sharedLibraryExtension}",
                     "sources/m.c", "documentation/x.txt"]
    stamp = tmp_path / ".stamps" / "m"
    value = cfmu.digest(src, "flags")
    assert not cfmu.up_to_date(stamp, value, [fmu])
    cfmu.write_stamp(stamp, value)
    assert cfmu.up_to_date(stamp, value, [fmu])
    src.write_text("int proxops_answer(void) { return 43; }\n")
    assert not cfmu.up_to_date(stamp, cfmu.digest(src, "flags"), [fmu])

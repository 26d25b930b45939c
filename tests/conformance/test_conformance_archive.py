"""Safety of loading: hostile or malformed archives are refused before any of their
code runs, extraction is private and cleaned up."""
from __future__ import annotations

import os
import stat
import zipfile

import fmpy
import pytest

import fmu_factory
from proxops.master.conformance import check_fmu
from proxops.master.conformance.safe_archive import (Limits, UnsafeArchiveError, check_archive,
                                                     inspect_archive, open_fmu)
from proxops.master.errors import FmuLoadError

BINARY = f"binaries/{fmpy.platform}/lag{fmpy.sharedLibraryExtension}"


def _copy_with(src, dst, extra_infos=(), drop=()):
    """Copy an archive, dropping members and appending (ZipInfo, bytes) pairs."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            if info.filename not in drop:
                zout.writestr(info, zin.read(info))
        for info, data in extra_infos:
            zout.writestr(info, data)
    return dst


def refused_rule(path, **kwargs) -> str:
    with pytest.raises(UnsafeArchiveError) as err:
        open_fmu(path, **kwargs)
    assert str(path) in str(err.value) and "fix:" in str(err.value)
    return err.value.rule


def test_good_fmu_extracts_privately_and_is_cleaned_up(good_fmu):
    with open_fmu(good_fmu) as fmu:
        root = fmu.path
        assert (root / "modelDescription.xml").is_file()
        assert (root / BINARY).is_file()
        assert stat.S_IMODE(root.stat().st_mode) == 0o700
        assert fmu.info.fmi_version == "2.0"
        assert fmu.info.model_identifiers == {"CoSimulation": "lag"}
    assert not root.exists() and fmu.closed


def test_refusal_is_an_fmu_load_error_for_the_cli(tmp_path):
    bad = tmp_path / "not_an.fmu"
    bad.write_bytes(b"PK\x03\x04 this is not really a zip")
    with pytest.raises(FmuLoadError, match="ARCH-ZIP"):
        check_archive(bad)


@pytest.mark.parametrize("name", ["../evil.so", "/etc/evil", "binaries/../../evil", "C:/evil",
                                  "..\\evil.dll"])
def test_zip_slip_paths_are_refused(good_fmu, tmp_path, name):
    hostile = _copy_with(good_fmu, tmp_path / "slip.fmu", [(zipfile.ZipInfo(name), b"x")])
    assert refused_rule(hostile) == "ARCH-PATH"
    assert not (tmp_path / "evil.so").exists()


def test_symlink_member_is_refused(good_fmu, tmp_path):
    link = zipfile.ZipInfo("resources/passwd")
    link.create_system = 3
    link.external_attr = (stat.S_IFLNK | 0o777) << 16
    hostile = _copy_with(good_fmu, tmp_path / "link.fmu", [(link, b"/etc/passwd")])
    assert refused_rule(hostile) == "ARCH-SYMLINK"


def test_huge_declared_size_is_refused_without_decompressing(good_fmu, tmp_path):
    hostile = tmp_path / "bomb.fmu"
    _copy_with(good_fmu, hostile)
    with zipfile.ZipFile(hostile, "a") as zf:
        zf.writestr("resources/big.bin", b"\0" * 1024)
        zf.filelist[-1].file_size = 50 * 2**30     # central directory claims 50 GiB
    assert refused_rule(hostile) == "ARCH-SIZE"


def test_compression_bomb_ratio_is_refused(good_fmu, tmp_path):
    zeros = zipfile.ZipInfo("resources/zeros.bin")
    zeros.compress_type = zipfile.ZIP_DEFLATED        # 8 MiB of zeros deflate to ~8 KiB
    hostile = _copy_with(good_fmu, tmp_path / "ratio.fmu", [(zeros, b"\0" * (8 * 2**20))])
    limits = Limits(max_ratio=100.0, ratio_floor_bytes=2**20)
    assert refused_rule(hostile, limits=limits) == "ARCH-SIZE"
    open_fmu(hostile).close()      # the default limits accept a plain 8 MiB resource


def test_member_larger_than_declared_is_refused_during_extraction(good_fmu, tmp_path):
    hostile = tmp_path / "liar.fmu"
    _copy_with(good_fmu, hostile)
    with zipfile.ZipFile(hostile, "a") as zf:
        zf.writestr("resources/data.bin", os.urandom(4096))
        zf.filelist[-1].file_size = 100        # declares less than it holds
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    assert refused_rule(hostile, tmp_parent=scratch) in ("ARCH-SIZE", "ARCH-ZIP")
    assert list(scratch.iterdir()) == []          # the half-extracted directory was removed


BILLION_LAUGHS = b"""<?xml version="1.0"?>
<!DOCTYPE fmiModelDescription [
 <!ENTITY lol "lol">
 <!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
 <!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
]>
<fmiModelDescription fmiVersion="2.0" modelName="&lol3;" guid="x"/>"""

XXE = b"""<?xml version="1.0"?>
<!DOCTYPE fmiModelDescription SYSTEM "http://example.invalid/evil.dtd">
<fmiModelDescription fmiVersion="2.0" modelName="x" guid="x"/>"""


@pytest.mark.parametrize("xml", [BILLION_LAUGHS, XXE], ids=["entity-expansion", "external-dtd"])
def test_entity_tricks_are_refused(good_fmu, tmp_path, xml):
    hostile = fmu_factory.rewrite_archive(good_fmu, tmp_path / "xml.fmu", {"modelDescription.xml": xml})
    assert refused_rule(hostile) == "MD-XML-ENTITY"


def test_missing_binary_is_refused(good_fmu, tmp_path):
    hostile = fmu_factory.rewrite_archive(good_fmu, tmp_path / "nobin.fmu", {BINARY: None})
    assert refused_rule(hostile) == "ARCH-BINARY-MISSING"


def test_wrong_platform_is_refused(good_fmu, tmp_path):
    with zipfile.ZipFile(good_fmu) as zf:
        data = zf.read(BINARY)
    hostile = fmu_factory.rewrite_archive(good_fmu, tmp_path / "win.fmu",
                                          {BINARY: None, "binaries/win64/lag.dll": data})
    assert refused_rule(hostile) == "ARCH-PLATFORM"


def test_model_description_not_at_root_is_refused(good_fmu, tmp_path):
    with zipfile.ZipFile(good_fmu) as zf:
        md = zf.read("modelDescription.xml")
    hostile = fmu_factory.rewrite_archive(good_fmu, tmp_path / "nested.fmu",
                                          {"modelDescription.xml": None, "lag/modelDescription.xml": md})
    assert refused_rule(hostile) == "ARCH-MD-MISSING"


@pytest.mark.filterwarnings("ignore:Duplicate name")
def test_duplicate_model_description_is_refused(good_fmu, tmp_path):
    hostile = _copy_with(good_fmu, tmp_path / "dup.fmu",
                         [(zipfile.ZipInfo("modelDescription.xml"), b"<fmiModelDescription/>")])
    assert refused_rule(hostile) == "ARCH-DUPLICATE"


def test_unsupported_compression_is_refused(good_fmu, tmp_path):
    info = zipfile.ZipInfo("resources/data.txt")
    info.compress_type = zipfile.ZIP_BZIP2
    hostile = _copy_with(good_fmu, tmp_path / "bz2.fmu", [(info, b"hello" * 100)])
    assert refused_rule(hostile) == "ARCH-COMPRESSION"


def test_model_identifier_cannot_steer_the_binary_path(good_fmu, tmp_path):
    hostile = fmu_factory.edit_model_description(
        good_fmu, tmp_path / "ident.fmu",
        lambda root: root.find("CoSimulation").set("modelIdentifier", "../../lag"))
    assert refused_rule(hostile) == "MD-MODEL-IDENTIFIER"


def test_no_code_of_a_refused_fmu_runs(tmp_path):
    """A binary with a load-time constructor leaves a marker when loaded; refused, it must not."""
    marker = tmp_path / "constructor_ran"
    source = tmp_path / "ctor.c"
    source.write_text(f'#include <stdio.h>\n__attribute__((constructor)) static void ran(void) '
                      f'{{ FILE *f = fopen("{marker}", "w"); if (f) fclose(f); }}\n'
                      + fmu_factory.C_SOURCE.read_text())
    binary = fmu_factory.compile_binary(tmp_path / "ctor.so", source=source)
    benign = fmu_factory.pack_fmu(tmp_path / "benign.fmu", binary)
    hostile = fmu_factory.pack_fmu(tmp_path / "hostile.fmu", binary,
                                   extra={"../outside.txt": b"zip-slip"})
    report = check_fmu(hostile)
    assert "ARCH-PATH" in report.rule_ids("error") and "dynamic" not in report.checks_run
    assert not marker.exists()
    assert check_fmu(benign).passed and marker.exists()     # the marker does work


def test_inspect_collects_every_problem(good_fmu, tmp_path):
    link = zipfile.ZipInfo("resources/l")
    link.create_system = 3
    link.external_attr = (stat.S_IFLNK | 0o777) << 16
    hostile = _copy_with(good_fmu, tmp_path / "many.fmu",
                         [(zipfile.ZipInfo("../a"), b"x"), (link, b"/x")], drop=(BINARY,))
    rules = {f.rule for f in inspect_archive(hostile).findings}
    assert {"ARCH-PATH", "ARCH-SYMLINK", "ARCH-BINARY-MISSING"} <= rules


def test_extracted_directory_is_accepted_and_never_deleted(good_fmu):
    with open_fmu(good_fmu) as first:
        second = open_fmu(first.path)
        assert not second.owned
        second.close()
        assert first.path.exists()


def test_missing_file_is_reported(tmp_path):
    report = check_fmu(tmp_path / "nowhere.fmu")
    assert report.rule_ids() == {"ARCH-NOT-FOUND"} and not report.passed


def test_encrypted_member_is_refused(good_fmu, tmp_path):
    hostile = tmp_path / "encrypted.fmu"
    _copy_with(good_fmu, hostile)
    with zipfile.ZipFile(hostile, "a") as zf:
        zf.writestr("resources/secret.bin", b"x" * 64)
        zf.filelist[-1].flag_bits |= 0x1          # the central directory says: encrypted
    assert refused_rule(hostile) == "ARCH-ENCRYPTED"


def test_damaged_binary_is_found_without_running_it(good_fmu, tmp_path):
    data = bytearray(good_fmu.read_bytes())
    with zipfile.ZipFile(good_fmu) as zf:
        member = zf.getinfo(BINARY)
    # flip one byte inside the binary's compressed data (after its local header)
    offset = member.header_offset + 30 + len(member.filename) + len(member.extra) + member.compress_size // 2
    data[offset] ^= 0xFF
    damaged = tmp_path / "damaged.fmu"
    damaged.write_bytes(bytes(data))
    report = check_fmu(damaged, dynamic=False)
    (f,) = [f for f in report.findings if f.rule == "ARCH-ZIP"]
    assert BINARY in f.message
    assert refused_rule(damaged) == "ARCH-ZIP"        # the loader refuses it at extraction

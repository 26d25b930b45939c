"""Safe opening of FMU archives: inspect before any code of the FMU can run.

``open_fmu(path)`` is what the master's loader calls before FMPy touches a file:
it refuses zip-slip paths, links, zip bombs, entity-expanding XML, archives
without a binary for this platform, and extracts into a private temporary
directory that is removed when the returned object is closed (or collected).

``inspect_archive(path)`` does the same checks without extracting and returns
the findings, so the conformance checker can report every problem at once.

The standard library's ``zipfile.extractall`` is not used on purpose: it
silently rewrites dangerous names instead of refusing them, follows no size
limit and accepts duplicate entries (a second modelDescription.xml could hide
behind the first).
"""
from __future__ import annotations

import os
import re
import shutil
import stat
import struct
import tempfile
import weakref
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

import fmpy

from ..errors import FmuLoadError
from .report import Finding, finding
from .rules import WARNING
from .rules import ERROR
from .xmlsafe import XmlRefused, parse_xml

_CHUNK = 2**20
_C_IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_DRIVE = re.compile(r"^[A-Za-z]:")
_STANDARD_TOP = {"modelDescription.xml", "model.png", "binaries", "sources", "resources",
                 "documentation", "terminalsAndIcons", "extra", "licenses", "buildDescription.xml"}
_INTERFACES = ("CoSimulation", "ModelExchange", "ScheduledExecution")


@dataclass(frozen=True)
class Limits:
    """What an archive may declare before it is refused as a zip bomb."""
    max_members: int = 50_000
    max_member_bytes: int = 2 * 2**30
    max_total_bytes: int = 4 * 2**30
    max_ratio: float = 1000.0          # uncompressed/compressed, for members above ratio_floor
    ratio_floor_bytes: int = 16 * 2**20


DEFAULT_LIMITS = Limits()


class UnsafeArchiveError(FmuLoadError):
    """The FMU was refused before any of its code ran. ``findings`` lists why."""

    def __init__(self, path, findings: list[Finding]):
        self.path = str(path)
        self.findings = findings
        self.rule = findings[0].rule
        first = findings[0]
        more = f" (and {len(findings) - 1} more problem(s))" if len(findings) > 1 else ""
        super().__init__(f"refused [{first.rule}]: {first.message}{more}", file=self.path,
                         hint=f"fix: {first.hint}")


@dataclass
class ArchiveInfo:
    """What the inspection learned; ``tree`` is the parsed modelDescription (or None)."""
    path: str
    members: list[str] = field(default_factory=list)
    tree: object = None
    fmi_version: str = ""
    model_identifiers: dict[str, str] = field(default_factory=dict)   # interface -> identifier
    findings: list[Finding] = field(default_factory=list)

    @property
    def errors(self) -> list[Finding]:
        return [f for f in self.findings if f.severity == ERROR]


# --------------------------------------------------------------------------- paths
def _member_path_problem(name: str) -> str | None:
    if "\x00" in name:
        return "contains a NUL character"
    if name.startswith(("/", "\\")) or _DRIVE.match(name):
        return "is absolute"
    parts = re.split(r"[\\/]", name)
    if ".." in parts:
        return "contains '..'"
    return None


def _unix_mode(info: zipfile.ZipInfo) -> int:
    return (info.external_attr >> 16) & 0xFFFF if info.create_system == 3 else 0


def _check_members(infos: list[zipfile.ZipInfo], limits: Limits) -> list[Finding]:
    out: list[Finding] = []
    if len(infos) > limits.max_members:
        out.append(finding("ARCH-SIZE", f"archive has {len(infos)} members, more than "
                                        f"the {limits.max_members} allowed"))
    seen: dict[str, zipfile.ZipInfo] = {}
    total = 0
    for info in infos:
        name = info.orig_filename
        problem = _member_path_problem(name)
        if problem:
            out.append(finding("ARCH-PATH", f"member path {name!r} {problem}", where=name))
        if "\\" in name:
            out.append(finding("ARCH-BACKSLASH", f"member path {name!r} contains a backslash",
                               where=name))
        key = name.replace("\\", "/").rstrip("/")
        if key in seen:
            first = seen[key]
            if (first.CRC, first.file_size) == (info.CRC, info.file_size):
                # the same bytes twice (some exporters do this): harmless, the copy is skipped
                out.append(finding("ARCH-DUPLICATE", f"member {name!r} occurs more than once, with "
                                                     "identical contents (same size and CRC-32)",
                                   where=name, severity=WARNING))
            else:
                out.append(finding("ARCH-DUPLICATE", f"member {name!r} occurs more than once, with "
                                                     "different contents", where=name))
        else:
            seen[key] = info
        mode = _unix_mode(info)
        if mode and stat.S_IFMT(mode) not in (0, stat.S_IFREG, stat.S_IFDIR):
            kind = "a symbolic link" if stat.S_ISLNK(mode) else "a special file"
            out.append(finding("ARCH-SYMLINK", f"member {name!r} is {kind}", where=name))
        if info.flag_bits & 0x1:
            out.append(finding("ARCH-ENCRYPTED", f"member {name!r} is encrypted", where=name))
        if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
            out.append(finding("ARCH-COMPRESSION", f"member {name!r} uses compression method "
                                                   f"{info.compress_type}", where=name))
        total += info.file_size
        if info.file_size > limits.max_member_bytes:
            out.append(finding("ARCH-SIZE", f"member {name!r} declares {info.file_size} bytes, more "
                                            f"than the {limits.max_member_bytes} allowed", where=name))
        elif (info.file_size > limits.ratio_floor_bytes
              and info.file_size > limits.max_ratio * max(info.compress_size, 1)):
            out.append(finding("ARCH-SIZE", f"member {name!r} would expand {info.file_size} bytes from "
                                            f"{info.compress_size} (ratio above {limits.max_ratio:g})",
                               where=name))
    if total > limits.max_total_bytes:
        out.append(finding("ARCH-SIZE", f"members declare {total} bytes in total, more than the "
                                        f"{limits.max_total_bytes} allowed"))
    return out


def _check_layout(names: list[str]) -> list[Finding]:
    tops = sorted({n.replace("\\", "/").split("/")[0] for n in names} - _STANDARD_TOP - {""})
    if not tops:
        return []
    return [finding("ARCH-LAYOUT", f"non-standard top-level entries: {', '.join(tops)}")]


# --------------------------------------------------------------- model description
def _read_identity(info: ArchiveInfo) -> None:
    root = info.tree.getroot()
    if root.tag != "fmiModelDescription":
        info.findings.append(finding("MD-XSD", f"root element is <{root.tag}>, "
                                               "not <fmiModelDescription>"))
        return
    info.fmi_version = root.get("fmiVersion", "")
    for interface in _INTERFACES:
        element = root.find(interface)
        if element is not None:
            identifier = element.get("modelIdentifier", "")
            info.model_identifiers[interface] = identifier
            if not _C_IDENTIFIER.match(identifier):
                info.findings.append(finding(
                    "MD-MODEL-IDENTIFIER",
                    f"{interface} modelIdentifier {identifier!r} is not a C identifier", where=interface))


def platform_folder(fmi_version: str) -> str:
    """binaries/<folder> for this machine: 'linux64' (FMI 1/2) or 'x86_64-linux' (FMI 3)."""
    return fmpy.platform_tuple if fmi_version.startswith("3") else fmpy.platform


def _check_binaries(info: ArchiveInfo, names: set[str]) -> None:
    folder = platform_folder(info.fmi_version)
    has_sources = any(n.startswith("sources/") for n in names)
    present_platforms = sorted({n.split("/")[1] for n in names
                                if n.startswith("binaries/") and n.count("/") >= 2 and n.split("/")[1]})
    for interface, identifier in info.model_identifiers.items():
        if not _C_IDENTIFIER.match(identifier):
            continue     # already reported; never build a path from it
        expected = f"binaries/{folder}/{identifier}{fmpy.sharedLibraryExtension}"
        if expected in names:
            continue
        if present_platforms and folder not in present_platforms:
            info.findings.append(finding(
                "ARCH-PLATFORM", f"binaries only for {', '.join(present_platforms)}; "
                                 f"this machine needs {expected}", where=interface))
        else:
            extra = " (the archive has sources/)" if has_sources else ""
            info.findings.append(finding(
                "ARCH-BINARY-MISSING", f"{interface}: no {expected}{extra}", where=interface))


def _load_model_description(info: ArchiveInfo, data: bytes | None, names: set[str]) -> None:
    if data is None:
        info.findings.append(finding("ARCH-MD-MISSING", "modelDescription.xml is not at the archive root"))
        return
    try:
        info.tree = parse_xml(data)
    except XmlRefused as err:
        info.findings.append(finding(err.rule, str(err)))
        return
    _read_identity(info)
    _check_binaries(info, names)


# ------------------------------------------------------------------- inspection
def _read_limited(zf: zipfile.ZipFile, member: zipfile.ZipInfo, limit: int) -> bytes:
    with zf.open(member) as stream:
        data = stream.read(limit + 1)
    if len(data) > limit:
        raise _TooBig(member.orig_filename)
    return data


class _TooBig(Exception):
    pass


class _Refused(Exception):
    def __init__(self, f: Finding):
        self.finding = f
        super().__init__(f.message)


def _verify_crcs(zf: zipfile.ZipFile, infos: list[zipfile.ZipInfo]) -> list[Finding]:
    """Decompress every member (streamed, bounded by its declared size) and check its CRC."""
    out = []
    for member in infos:
        if member.is_dir():
            continue
        try:
            with zf.open(member) as stream:
                while stream.read(_CHUNK):
                    pass
        except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as err:
            out.append(finding("ARCH-ZIP", f"member {member.orig_filename!r} is damaged: {err}",
                               where=member.orig_filename))
    return out


def inspect_archive(path, limits: Limits = DEFAULT_LIMITS, verify_crc: bool = False) -> ArchiveInfo:
    """Check an FMU archive (or an extracted FMU directory) without running or extracting it.

    ``verify_crc`` also decompresses every member to check its CRC (the checker does;
    the loader need not, since extraction checks CRCs anyway)."""
    info = ArchiveInfo(path=str(path))
    path = Path(path)
    if path.is_dir():
        return _inspect_directory(info, path)
    if not path.is_file():
        info.findings.append(finding("ARCH-NOT-FOUND", f"{path} does not exist"))
        return info
    try:
        with zipfile.ZipFile(path) as zf:
            infos = zf.infolist()
            info.members = [i.orig_filename for i in infos]
            info.findings += _check_members(infos, limits)
            info.findings += _check_layout(info.members)
            md = [i for i in infos if i.orig_filename == "modelDescription.xml"]
            data = None
            if md and not any(f.rule == "ARCH-SIZE" and f.where == "modelDescription.xml"
                              for f in info.findings):
                data = _read_limited(zf, md[0], min(md[0].file_size, limits.max_member_bytes))
            _load_model_description(info, data, set(info.members))
            if verify_crc and not info.errors:      # never decompress a refused archive
                info.findings += _verify_crcs(zf, infos)
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, OSError, ValueError, zlib.error,
            struct.error, UnicodeDecodeError) as err:
        info.findings.append(finding("ARCH-ZIP", f"not a readable ZIP archive: {err}"))
    except _TooBig as err:
        info.findings.append(finding("ARCH-SIZE", f"member {err} decompresses to more than it declares",
                                     where=str(err)))
    except NotImplementedError as err:
        info.findings.append(finding("ARCH-COMPRESSION", f"cannot read archive: {err}"))
    return info


def _inspect_directory(info: ArchiveInfo, root: Path) -> ArchiveInfo:
    names = []
    for p in root.rglob("*"):
        rel = p.relative_to(root).as_posix()
        names.append(rel + ("/" if p.is_dir() and not p.is_symlink() else ""))
        if p.is_symlink():
            dest = p.resolve()
            if not dest.is_relative_to(root.resolve()):
                info.findings.append(finding("ARCH-SYMLINK", f"{rel} links outside the FMU directory",
                                             where=rel))
    info.members = sorted(names)
    md = root / "modelDescription.xml"
    data = md.read_bytes() if md.is_file() else None
    _load_model_description(info, data, set(info.members))
    return info


def check_archive(path, limits: Limits = DEFAULT_LIMITS) -> ArchiveInfo:
    """inspect_archive, raising UnsafeArchiveError on any error finding (nothing extracted)."""
    info = inspect_archive(path, limits)
    if info.errors:
        raise UnsafeArchiveError(path, info.errors)
    return info


# -------------------------------------------------------------------- extraction
class ExtractedFMU:
    """An FMU unpacked into a private directory; removed by close() / the with-block / GC.

    ``path`` is the directory (pass it to FMPy as unzipdir / unzipDirectory);
    ``info`` is the inspection result (fmi_version, model_identifiers, parsed tree).
    """

    def __init__(self, path: Path, info: ArchiveInfo, owned: bool):
        self.path = path
        self.info = info
        self.owned = owned
        self._finalizer = (weakref.finalize(self, shutil.rmtree, str(path), ignore_errors=True)
                           if owned else None)

    @property
    def model_description(self) -> Path:
        return self.path / "modelDescription.xml"

    def close(self) -> None:
        if self._finalizer is not None:
            self._finalizer()

    cleanup = close

    @property
    def closed(self) -> bool:
        return self._finalizer is not None and not self._finalizer.alive

    def __enter__(self) -> "ExtractedFMU":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __fspath__(self) -> str:
        return str(self.path)

    def __repr__(self) -> str:
        return f"ExtractedFMU({str(self.path)!r}, fmi={self.info.fmi_version!r})"


def _extract_member(zf: zipfile.ZipFile, member: zipfile.ZipInfo, root: Path) -> None:
    parts = [p for p in PurePosixPath(member.orig_filename).parts if p not in ("", ".")]
    if not parts:
        return
    dest = root.joinpath(*parts)
    if not dest.resolve().is_relative_to(root):   # belt and braces after _member_path_problem
        raise _Refused(finding("ARCH-PATH", f"member {member.orig_filename!r} would be written "
                                            "outside the extraction directory", where=member.orig_filename))
    if member.is_dir():
        dest.mkdir(parents=True, exist_ok=True)
        return
    dest.parent.mkdir(parents=True, exist_ok=True)
    executable = _unix_mode(member) & 0o111
    written = 0
    with zf.open(member) as src, open(dest, "xb") as dst:
        while chunk := src.read(_CHUNK):
            written += len(chunk)
            if written > member.file_size:
                raise _TooBig(member.orig_filename)
            dst.write(chunk)
    os.chmod(dest, 0o700 if executable else 0o600)


def open_fmu(path, limits: Limits = DEFAULT_LIMITS, tmp_parent=None) -> ExtractedFMU:
    """Inspect, then extract an FMU into a private temporary directory.

    Raises UnsafeArchiveError (naming the file, the rule id and the fix) if the
    archive is unsafe or cannot run on this machine. A directory (an FMU already
    extracted) is inspected and returned as is, not copied and never deleted.
    """
    info = check_archive(path, limits)
    if Path(path).is_dir():
        return ExtractedFMU(Path(path).resolve(), info, owned=False)
    root = Path(tempfile.mkdtemp(prefix="proxops-fmu-", dir=tmp_parent)).resolve()
    extracted = ExtractedFMU(root, info, owned=True)
    try:
        with zipfile.ZipFile(path) as zf:
            done = set()
            for member in zf.infolist():
                key = member.orig_filename.replace("\\", "/").rstrip("/")
                if key in done:  # an identical duplicate (a different one was refused above)
                    continue
                done.add(key)
                _extract_member(zf, member, root)
    except _TooBig as err:
        extracted.close()
        raise UnsafeArchiveError(path, [finding("ARCH-SIZE", f"member {err} decompresses to more "
                                                             "than it declares", where=str(err))]) from None
    except _Refused as err:
        extracted.close()
        raise UnsafeArchiveError(path, [err.finding]) from None
    except (zipfile.BadZipFile, OSError, EOFError, zlib.error, struct.error) as err:
        extracted.close()
        raise UnsafeArchiveError(path, [finding("ARCH-ZIP", f"extraction failed: {err}")]) from None
    return extracted

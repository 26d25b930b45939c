"""Scenario composition: ``extends``, ``remove``, the ``[system]`` data table and
``${...}`` references, turned into one plain scenario dict before it is validated.

A scenario file may build on others::

    extends = ["base/capture.toml", "base/nominal.toml"]   # or one string
    remove = ["instance.probe", "connections[filter.*]", "metrics[settled]"]

    [system.tank]
    volume = 2.5

    [instance.valve]
    parameters = { V_tank = "${system.tank.volume}" }

How (the rules are also in docs/scenario-format.md):

* ``extends`` files are read relative to the file naming them, each composed
  itself first (chains are allowed, a cycle is refused naming the files), and
  merged in order; the file's own ``remove`` list is applied to the result, then
  its own tables are merged on top.
* Merging: tables merge key by key, recursively; a scalar or a plain array
  replaces the earlier value; an array of tables (``[[metrics]]``, ...) merges
  entry by entry: an entry whose ``name`` matches an earlier entry's is merged
  into it (same rules), any other entry is appended. ``connections`` merge by
  destination: a connection to an input that already has one replaces it in
  place (an input has one source), any other is appended.
* ``remove`` paths are dotted keys (``instance.valve.parameters.k``), where
  ``[pattern]`` selects entries of an array: array-of-tables entries by ``name``,
  connections by destination ``inst.var``; the pattern may hold shell wildcards
  (``connections[filter.*]``). Removing ``instance.X`` also removes every connection
  from or to X and X from ``[scenario] order``.
* ``[system]`` is data only: the master never reads it except through
  references. A string value that is exactly ``"${dotted.path}"`` is replaced by
  the value at that path of the composed scenario (any section, ``[system]``
  included), keeping its type -- a number, a boolean, an array, a table;
  ``"${dotted.path[i]}"`` is element i (from 0) of the array there. A path
  may pass through a value that is itself a reference to a table
  (``a.b = "${c}"`` makes ``${a.b.x}`` the value at ``c.x``).
  References are expanded after all merging, so a file that extends another and
  changes one ``[system]`` value changes every instance parameter referring to
  it. A ``${`` anywhere else in a string is refused (references are whole
  values), as is an unknown path or a reference cycle, each in one line naming
  the file and the key.

The master knows nothing of what the data mean: composition is plain dict work.
"""
from __future__ import annotations

import copy
import fnmatch
import re
import tomllib
from pathlib import Path

from .errors import ScenarioError

DATA_SECTION = "system"
# ${a.b.c} or ${a.b.c[i]}: the whole value at a dotted path, or element i (from 0) of an array there
_REF = re.compile(r"^\$\{([A-Za-z0-9_\-]+(?:\.[A-Za-z0-9_\-]+)*)(?:\[(\d+)\])?\}$")
_SELECT = re.compile(r"^([^\[\]]+)\[([^\[\]]+)\]$")


def compose_file(path) -> dict:
    """The fully composed and expanded scenario dict of ``path`` ([system] removed)."""
    path = Path(path)
    data, origin = _compose(path, ())
    data = _expand(data, origin, path)
    data.pop(DATA_SECTION, None)
    return data


def composed_with_data(path) -> dict:
    """As compose_file, but keeping the expanded [system] table (for tools and tests)."""
    path = Path(path)
    data, origin = _compose(path, ())
    return _expand(data, origin, path)


# ------------------------------------------------------------------ reading and merging

def _read(path: Path) -> dict:
    if not path.is_file():
        raise ScenarioError("scenario file not found", file=path)
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"not valid TOML: {exc}", file=path) from None
    except UnicodeDecodeError:
        raise ScenarioError("not a text file", file=path) from None


def _compose(path: Path, stack: tuple) -> tuple[dict, dict]:
    """(merged data, origin) of one file and everything it extends.

    ``origin`` maps a key path (tuple; array-of-tables entries by name, else by
    position) to the file that last set it, for error messages."""
    resolved = path.resolve()
    if resolved in stack:
        chain = " -> ".join(p.name for p in (*stack[stack.index(resolved):], resolved))
        raise ScenarioError(f"extends cycle: {chain}", file=stack[-1])
    raw = _read(path)
    parents = raw.pop("extends", [])
    if isinstance(parents, str):
        parents = [parents]
    if not isinstance(parents, list) or not all(isinstance(p, str) for p in parents):
        raise ScenarioError("extends must be a file name or a list of file names", file=path)
    removals = raw.pop("remove", [])
    if not isinstance(removals, list) or not all(isinstance(r, str) for r in removals):
        raise ScenarioError("remove must be a list of key paths", file=path)
    merged: dict = {}
    origin: dict = {}
    for parent in parents:
        ppath = Path(parent).expanduser()
        ppath = ppath if ppath.is_absolute() else path.parent / ppath
        if not ppath.is_file():
            raise ScenarioError(f"extends {parent!r}: file not found ({ppath})", file=path)
        pdata, porigin = _compose(ppath, (*stack, resolved))
        merged = _merge(merged, pdata, (), origin, ppath)
        origin.update(porigin)
    for item in removals:
        _remove(merged, item, path)
    merged = _merge(merged, raw, (), origin, path)
    return merged, origin


def _entry_key(entry, index):
    return entry.get("name", index) if isinstance(entry, dict) else index


def _is_table_array(value) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def _destination(text) -> str | None:
    if isinstance(text, str) and "->" in text:
        return text.split("->", 1)[1].strip()
    return None


def _mark(origin: dict, where: tuple, value, file: Path):
    origin[where] = file
    if isinstance(value, dict):
        for k, v in value.items():
            _mark(origin, (*where, k), v, file)
    elif _is_table_array(value):
        for i, v in enumerate(value):
            _mark(origin, (*where, _entry_key(v, i)), v, file)


def _merge(base, over, where: tuple, origin: dict, file: Path):
    if isinstance(base, dict) and isinstance(over, dict):
        out = dict(base)
        for key, value in over.items():
            if key in out:
                out[key] = _merge(out[key], value, (*where, key), origin, file)
            else:
                out[key] = copy.deepcopy(value)
                _mark(origin, (*where, key), value, file)
        return out
    if where == ("connections",) and isinstance(base, list) and isinstance(over, list):
        out = list(base)
        position = {_destination(c): i for i, c in enumerate(out) if _destination(c)}
        for conn in over:
            dst = _destination(conn)
            if dst is not None and dst in position:
                out[position[dst]] = conn
            else:
                out.append(conn)
                if dst is not None:
                    position[dst] = len(out) - 1
        origin[where] = file
        return out
    if _is_table_array(base) and _is_table_array(over):
        out = [copy.deepcopy(e) for e in base]
        by_name = {e["name"]: i for i, e in enumerate(out) if "name" in e}
        for entry in over:
            name = entry.get("name")
            if name is not None and name in by_name:
                k = by_name[name]
                out[k] = _merge(out[k], entry, (*where, name), origin, file)
            else:
                out.append(copy.deepcopy(entry))
                if name is not None:
                    by_name[name] = len(out) - 1
                _mark(origin, (*where, _entry_key(entry, len(out) - 1)), entry, file)
        return out
    _mark(origin, where, over, file)
    return copy.deepcopy(over)


# ------------------------------------------------------------------ remove

def _remove(data: dict, item: str, file: Path):
    parts = _split_path(item, file)
    node = data
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        m = _SELECT.match(part)
        key, pattern = (m.group(1), m.group(2)) if m else (part, None)
        if not isinstance(node, dict) or key not in node:
            raise ScenarioError(f"remove {item!r}: nothing at '{'.'.join(parts[:depth + 1])}' "
                                f"in what this file extends", file=file)
        if pattern is None:
            if last:
                del node[key]
                if depth == 1 and parts[0] == "instance":
                    _drop_instance(data, key)
                return
            node = node[key]
            continue
        array = node[key]
        if not isinstance(array, list):
            raise ScenarioError(f"remove {item!r}: '{key}' is not an array", file=file)
        conn = key == "connections" and depth == 0

        def ident(entry, i):
            return _destination(entry) if conn else (entry.get("name") if isinstance(entry, dict) else None)

        hits = [i for i, e in enumerate(array)
                if ident(e, i) is not None and fnmatch.fnmatchcase(ident(e, i), pattern)]
        if not hits:
            what = "connection to" if conn else "entry named"
            raise ScenarioError(f"remove {item!r}: no {what} {pattern!r} in '{key}'", file=file)
        if last:
            node[key] = [e for i, e in enumerate(array) if i not in hits]
            return
        if len(hits) != 1:
            raise ScenarioError(f"remove {item!r}: {pattern!r} selects {len(hits)} entries of "
                                f"'{key}'; name one to remove a key inside it", file=file)
        node = array[hits[0]]


def _split_path(item: str, file: Path) -> list[str]:
    # dots inside [...] belong to the pattern (connections[filter.u])
    parts, buf, depth = [], "", 0
    for ch in item:
        if ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        if ch == "." and depth == 0:
            parts.append(buf)
            buf = ""
        else:
            buf += ch
    parts.append(buf)
    if depth != 0 or any(not p for p in parts):
        raise ScenarioError(f"remove {item!r}: not a key path (a.b.c, a[pattern])", file=file)
    return parts


def _drop_instance(data: dict, name: str):
    """An instance removed takes its connections and its place in the step order."""
    conns = data.get("connections")
    if isinstance(conns, list):
        def touches(text):
            if not isinstance(text, str) or "->" not in text:
                return False
            return any(end.strip().split(".", 1)[0] == name for end in text.split("->", 1))
        data["connections"] = [c for c in conns if not touches(c)]
    order = data.get("scenario", {}).get("order")
    if isinstance(order, list):
        data["scenario"]["order"] = [o for o in order if o != name]


# ------------------------------------------------------------------ references

def _file_of(origin: dict, where: tuple, default: Path) -> Path:
    for k in range(len(where), 0, -1):
        if where[:k] in origin:
            return origin[where[:k]]
    return default


def _dotted(where: tuple) -> str:
    return ".".join(str(p) for p in where)


def _expand(data: dict, origin: dict, top: Path) -> dict:
    def lookup(ref: str, where: tuple, active: tuple, element: str | None = None):
        node = data
        walked = []
        for part in ref.split("."):
            walked.append(part)
            m = _REF.match(node) if isinstance(node, str) else None
            if m:  # the path goes through a reference to a table: follow it
                node = lookup(m.group(1), tuple(walked[:-1]), active, m.group(2))
            if not isinstance(node, dict) or part not in node:
                raise ScenarioError(f"key '{_dotted(where)}': unknown reference ${{{ref}}} "
                                    f"(nothing at '{'.'.join(walked)}')",
                                    file=_file_of(origin, where, top))
            node = node[part]
        dest = tuple(ref.split("."))
        if dest in active:
            chain = " -> ".join(f"${{{_dotted(a)}}}" for a in (*active, dest))
            raise ScenarioError(f"key '{_dotted(where)}': reference cycle {chain}",
                                file=_file_of(origin, where, top))
        value = walk(copy.deepcopy(node), dest, (*active, dest))
        if element is None:
            return value
        if not isinstance(value, list) or int(element) >= len(value):
            raise ScenarioError(f"key '{_dotted(where)}': ${{{ref}[{element}]}}: "
                                + (f"'{ref}' is not an array" if not isinstance(value, list)
                                   else f"'{ref}' has {len(value)} elements (from 0)"),
                                file=_file_of(origin, where, top))
        return value[int(element)]

    def walk(value, where: tuple, active: tuple):
        if isinstance(value, str):
            m = _REF.match(value)
            if m:
                return lookup(m.group(1), where, active, m.group(2))
            if "${" in value:
                raise ScenarioError(f"key '{_dotted(where)}': {value!r}: a reference must be the "
                                    f"whole value (\"${{a.b.c}}\")",
                                    file=_file_of(origin, where, top))
            return value
        if isinstance(value, dict):
            return {k: walk(v, (*where, k), active) for k, v in value.items()}
        if isinstance(value, list):
            return [walk(v, (*where, _entry_key(v, i)), active) for i, v in enumerate(value)]
        return value

    return walk(data, (), ())

"""Compare two runs message for message: ``proxops diff A B``.

A and B are run folders (``run.mcap`` and ``summary.json``) or ``.mcap`` files.
Two runs are the same when every topic has the same messages in the same order,
each with the same log time and the same payload bytes, and when their summaries
give the same verdicts and metrics. What may differ between two runs of one
scenario without their numbers differing -- the run id, the wall time, the
process id -- is left out.

Messages are compared by a SHA-256 digest each, so a full run is held in memory
as 40 bytes a message; the payloads of the first difference are read again to
say which field differs.
"""
from __future__ import annotations

import hashlib
import json
import math
import struct
from collections import defaultdict
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import make_reader

from .errors import ProxopsError
from .ticks import to_seconds

# summary keys whose values are the run's numbers (the rest: ids, wall times, paths)
SUMMARY_KEYS = ("completed", "reason", "sim_time_s", "captured", "metrics", "requirements",
                "metrics_not_evaluated")


@dataclass
class RunFiles:
    mcap: Path | None
    summary: Path | None


@dataclass
class Difference:
    """What differs between two runs, one line per difference."""
    lines: list[str] = field(default_factory=list)
    topics: int = 0
    messages: int = 0

    @property
    def same(self) -> bool:
        return not self.lines


def locate(ref) -> RunFiles:
    """A run folder or an .mcap file -> its files (a folder's summary may be missing)."""
    p = Path(ref)
    if p.is_dir():
        mcap, summary = p / "run.mcap", p / "summary.json"
        if not mcap.is_file() and not summary.is_file():
            raise ProxopsError(f"{p}: neither run.mcap nor summary.json in this folder",
                               hint="give a run folder (proxops run --out DIR) or an .mcap file")
        return RunFiles(mcap if mcap.is_file() else None, summary if summary.is_file() else None)
    if p.is_file():
        return RunFiles(p, None)
    raise ProxopsError(f"{p}: no such run folder or file")


def _digests(path: Path) -> dict[str, list[tuple[int, bytes]]]:
    """topic -> [(log time ns, sha256 of the payload)] in the file's order."""
    per_topic = defaultdict(list)
    with open(path, "rb") as f, _readable(path):
        for _, channel, msg in make_reader(f).iter_messages(log_time_order=False):
            per_topic[channel.topic].append((msg.log_time, hashlib.sha256(msg.data).digest()))
    return per_topic


@contextmanager
def _readable(path: Path):
    """An MCAP the reader cannot finish (a run cut off before its summary) is one line."""
    try:
        yield
    # OSError: a file shorter than the footer cannot be seeked from its end
    except (McapError, EOFError, OSError, struct.error) as exc:
        raise ProxopsError(f"{path}: not a complete MCAP file ({type(exc).__name__}: {exc}); "
                           f"if its run was interrupted, 'proxops recover {path}' completes it "
                           f"first") from None


def _payload(path: Path, topic: str, index: int) -> bytes | None:
    with open(path, "rb") as f, _readable(path):
        for k, (_, _, msg) in enumerate(make_reader(f).iter_messages(topics=[topic],
                                                                      log_time_order=False)):
            if k == index:
                return msg.data
    return None


def _json_fields(a: bytes, b: bytes) -> str:
    """The fields two JSON payloads differ in, with both values ('' if not JSON)."""
    try:
        da, db = json.loads(a), json.loads(b)
    except (ValueError, UnicodeDecodeError):
        return ""
    if not (isinstance(da, dict) and isinstance(db, dict)):
        return ""
    names = [k for k in dict.fromkeys([*da, *db]) if da.get(k) != db.get(k)]
    shown = ", ".join(f"{k}: {da.get(k)!r} vs {db.get(k)!r}" for k in names[:3])
    more = f" (and {len(names) - 3} more fields)" if len(names) > 3 else ""
    return f"; fields {shown}{more}" if names else ""


def _first_difference(topic, ma, mb, path_a, path_b) -> str:
    n = min(len(ma), len(mb))
    k = next((i for i in range(n) if ma[i] != mb[i]), n)
    head = f"{topic}: {len(ma)} vs {len(mb)} messages"
    if k == n:  # one is a prefix of the other
        longer, which = (ma, "A") if len(ma) > n else (mb, "B")
        return (f"{head}; identical for the first {n}, then t = {to_seconds(longer[n][0]):.9g} s "
                f"only in {which}")
    (ta, ha), (tb, hb) = ma[k], mb[k]
    if ta != tb:
        return (f"{head}; first difference at message {k}: log time "
                f"{to_seconds(ta):.9g} s vs {to_seconds(tb):.9g} s")
    detail = _json_fields(_payload(path_a, topic, k) or b"", _payload(path_b, topic, k) or b"")
    return f"{head}; first difference at message {k}, t = {to_seconds(ta):.9g} s: payload{detail}"


def diff_mcap(path_a: Path, path_b: Path, out: Difference) -> None:
    a, b = _digests(path_a), _digests(path_b)
    topics = sorted(set(a) | set(b))
    out.topics = len(topics)
    out.messages = sum(len(v) for v in a.values())
    for topic in topics:
        ma, mb = a.get(topic, []), b.get(topic, [])
        if ma != mb:
            out.lines.append(_first_difference(topic, ma, mb, path_a, path_b))


def _same_value(x, y) -> bool:
    """Equal, with NaN equal to NaN (a metric can be NaN in both runs)."""
    if isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y):
        return True
    return x == y


def _walk(prefix: str, x, y, lines: list[str]) -> None:
    if isinstance(x, dict) and isinstance(y, dict):
        for k in dict.fromkeys([*x, *y]):
            _walk(f"{prefix}.{k}", x.get(k), y.get(k), lines)
    elif isinstance(x, list) and isinstance(y, list) and len(x) == len(y):
        for i, (u, v) in enumerate(zip(x, y)):
            key = u.get("name", i) if isinstance(u, dict) else i
            _walk(f"{prefix}[{key}]", u, v, lines)
    elif not _same_value(x, y):
        lines.append(f"summary {prefix}: {_short(x)} vs {_short(y)}")


def _short(value, limit=80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def diff_summary(path_a: Path, path_b: Path, out: Difference) -> None:
    sa, sb = (json.loads(p.read_text()) for p in (path_a, path_b))
    for key in SUMMARY_KEYS:
        if (key in sa) != (key in sb):  # e.g. one run made without its report (--no-report)
            out.lines.append(f"summary {key}: only in {'A' if key in sa else 'B'}")
        elif key in sa:
            _walk(key, sa[key], sb[key], out.lines)


def diff_runs(ref_a, ref_b) -> Difference:
    """Compare two runs (folders or .mcap files)."""
    a, b = locate(ref_a), locate(ref_b)
    out = Difference()
    if (a.mcap is None) != (b.mcap is None):
        out.lines.append(f"run.mcap only in {'A' if a.mcap else 'B'}")
    elif a.mcap is not None:
        diff_mcap(a.mcap, b.mcap, out)
    if a.summary is not None and b.summary is not None:
        diff_summary(a.summary, b.summary, out)
    return out


def main(ref_a, ref_b) -> int:
    """`proxops diff A B`: print each difference and the verdict; 1 if they differ."""
    result = diff_runs(ref_a, ref_b)
    for line in result.lines:
        print(line)
    verdict = "identical" if result.same else f"{len(result.lines)} difference(s)"
    print(f"{result.topics} topics, {result.messages} messages in A: {verdict}")
    return 0 if result.same else 1

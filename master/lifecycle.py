"""The life of one run's output folder, temporary files and signals.

* :class:`OutputFolder` -- ``--out`` made absolute at once (FMPy can change the
  working directory when a library fails to load), refused in one line if it is
  a file or cannot be written, locked for the run (a second run into the same
  folder refuses instead of corrupting the MCAP), and cleared of the previous
  run's files before anything new is written, so old and new are never mixed.
  ``summary.json`` is written when the run starts (``completed: false``,
  ``reason: "running"``) and again when it ends in any way, so a folder always
  says what happened to its last run -- even after ``kill -9``.
* :class:`RunTemp` -- every FMU this run extracts goes under one private
  temporary folder, removed on every exit path; folders of runs that were killed
  are found by their free lock and removed when the next run starts.
* :class:`Interrupts` -- SIGINT and SIGTERM only set a flag while FMUs run (a
  KeyboardInterrupt raised inside a Python FMU's code came back as that FMU's
  "Fatal"); the master stops at the next communication point with
  :class:`RunInterrupted`, closes the MCAP and writes the summary.
"""
from __future__ import annotations

import errno
import fcntl
import json
import math
import mmap
import os
import shutil
import signal
import struct
import tempfile
import uuid
from pathlib import Path

from .errors import ProxopsError

LOCK_NAME = ".proxops.lock"
# what a run writes into its folder (besides <instance>.csv, listed in summary.json)
PRODUCTS = ("run.mcap", "summary.json", "report.html", "plots", "frames")
TEMP_PREFIX = "proxops-run-"
TEMP_NEW_PREFIX = "proxops-new-"  # a run's temporary folder before it is locked


class OutputError(ProxopsError):
    """The output folder cannot be used (a file, read-only, locked by another run)."""


class RunInterrupted(ProxopsError):
    """SIGINT / SIGTERM arrived; the run stops at the next communication point."""

    def __init__(self, signame: str, time_s=None):
        self.signame = signame
        super().__init__(f"interrupted by {signame}", time_s=time_s)

    @property
    def exit_code(self) -> int:
        return 128 + (signal.SIGTERM if self.signame == "SIGTERM" else signal.SIGINT)


def os_error_message(exc: OSError, path) -> str:
    if exc.errno == errno.ENOSPC:
        return f"{path}: no space left on the device"
    if exc.errno in (errno.EROFS, errno.EACCES, errno.EPERM):
        return f"{path}: cannot write here ({exc.strerror.lower()})"
    return f"{path}: {exc.strerror or exc}"


def write_json_atomic(path: Path, data):
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=str))
    os.replace(tmp, path)


class _Lock:
    """An flock on a file: held while the process lives, released by the kernel
    when it dies (so a killed run never leaves a stale lock). A released lock
    removes its file, so a finished run leaves none; a killed run's file stays,
    with its lock free."""

    def __init__(self, path: Path):
        self.path = path
        self.fd = None

    def acquire(self) -> bool:
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                return False
            if self._is_current(fd):
                break
            # the holder removed the file between our open and our flock: the lock
            # we got is on a file nobody else will open; take the current one
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        self.fd = fd
        return True

    def _is_current(self, fd) -> bool:
        try:
            on_disk = os.stat(self.path)
        except FileNotFoundError:
            return False
        mine = os.fstat(fd)
        return (mine.st_dev, mine.st_ino) == (on_disk.st_dev, on_disk.st_ino)

    def holder(self) -> str:
        try:
            return self.path.read_text().strip() or "?"
        except OSError:
            return "?"

    def release(self):
        if self.fd is not None:
            # unlink while still holding it: whoever opened the file meanwhile finds
            # it is no longer the current one (acquire) and retries
            try:
                os.unlink(self.path)
            except OSError:
                pass
            fcntl.flock(self.fd, fcntl.LOCK_UN)
            os.close(self.fd)
            self.fd = None


class OutputFolder:
    def __init__(self, out):
        self.path = Path(os.path.abspath(os.path.expanduser(str(out))))
        self.run_id = uuid.uuid4().hex[:12]
        self._lock = None

    def open(self) -> "OutputFolder":
        p = self.path
        if p.exists() and not p.is_dir():
            raise OutputError(f"{p}: --out must be a folder, this is a file")
        try:
            p.mkdir(parents=True, exist_ok=True)
            ours = (p / LOCK_NAME).exists() or (p / "summary.json").exists()
            lock = _Lock(p / LOCK_NAME)
            got = lock.acquire()
        except OSError as exc:
            raise OutputError(os_error_message(exc, p)) from None
        if not got:
            raise OutputError(f"{p}: another proxops run (pid {lock.holder()}) is writing into "
                              "this folder", hint="wait for it, or choose another --out")
        self._lock = lock
        clash = [n for n in PRODUCTS if (p / n).exists()]
        if clash and not ours:
            # a folder that was never a run's: its plots/ or report.html are someone's own
            self.close()
            (p / LOCK_NAME).unlink(missing_ok=True)
            raise OutputError(f"{p}: not a proxops run folder, and it holds {', '.join(clash)}, "
                              "which a run would replace", hint="choose a new or empty --out")
        try:
            self._clear_previous()
        except OSError as exc:
            self.close()
            raise OutputError(os_error_message(exc, p)) from None
        return self

    def _clear_previous(self):
        p = self.path
        old = {}
        try:
            old = json.loads((p / "summary.json").read_text())
        except (OSError, ValueError):
            pass
        names = list(PRODUCTS) + [str(f) for f in old.get("files", []) if "/" not in str(f)]
        for name in names:
            product = p / name
            if product.is_dir() and not product.is_symlink():
                shutil.rmtree(product)
            elif product.exists() or product.is_symlink():
                product.unlink()
        for tmp in p.glob("*.tmp"):
            tmp.unlink()

    def write_summary(self, data: dict):
        write_json_atomic(self.path / "summary.json", {"run_id": self.run_id, **data})

    def close(self):
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    def __enter__(self):
        return self.open()

    def __exit__(self, *exc):
        self.close()


class RunTemp:
    """A private temporary parent for this run's extracted FMUs.

    FMU extraction uses ``tempfile.mkdtemp``; pointing ``tempfile.tempdir`` at a
    folder of our own for the run's duration collects every extraction there,
    so one ``rmtree`` removes them however the run ends, and a folder whose lock
    is free belongs to a killed run and is removed by the next one.
    """

    def __init__(self):
        self.base = Path(tempfile.gettempdir())
        self.path = None
        self._lock = None
        self._saved = None

    @staticmethod
    def sweep_stale(base: Path) -> int:
        removed = 0
        for d in base.glob(TEMP_PREFIX + "*"):
            if not d.is_dir():
                continue
            lock = _Lock(d / LOCK_NAME)
            try:
                if not lock.acquire():
                    continue  # a live run
            except OSError:
                continue
            try:
                shutil.rmtree(d, ignore_errors=True)
                removed += 1
            finally:
                lock.release()
        # a run killed between creating its folder and locking it (microseconds)
        for d in base.glob(TEMP_NEW_PREFIX + "*"):
            try:
                if d.is_dir() and _time() - d.stat().st_mtime > 600:
                    shutil.rmtree(d, ignore_errors=True)
                    removed += 1
            except OSError:
                continue
        return removed

    def __enter__(self):
        self.sweep_stale(self.base)
        # made under another name, locked, then renamed: a folder the sweep can see is
        # always locked while its run lives (a run starting in parallel sweeps too, and
        # took a fresh, not yet locked folder for a killed run's: FileNotFoundError here)
        fresh = Path(tempfile.mkdtemp(prefix=f"{TEMP_NEW_PREFIX}{os.getpid()}-", dir=self.base))
        self._lock = _Lock(fresh / LOCK_NAME)
        self._lock.acquire()
        self.path = fresh.with_name(TEMP_PREFIX + fresh.name[len(TEMP_NEW_PREFIX):])
        os.rename(fresh, self.path)  # the lock's descriptor follows the folder
        self._lock.path = self.path / LOCK_NAME
        self._saved = tempfile.tempdir
        tempfile.tempdir = str(self.path)
        return self

    def __exit__(self, *exc):
        tempfile.tempdir = self._saved
        if self._lock is not None:
            self._lock.release()
        shutil.rmtree(self.path, ignore_errors=True)


class Interrupts:
    """SIGINT/SIGTERM handling for one run.

    While ``deferred`` (FMUs are running) a signal only sets ``pending``; the
    :meth:`observer` raises RunInterrupted at the next communication point, from
    the master's own code. Otherwise (loading, report) it raises at once. A
    second signal while one is pending raises at once too, so a user is never
    stuck."""

    def __init__(self):
        self.pending = None
        self.deferred = False
        self.t_ticks = None
        self._saved = {}

    def _handler(self, signum, _frame):
        name = signal.Signals(signum).name
        if self.deferred and self.pending is None:
            self.pending = name
            return
        self.pending = name
        raise RunInterrupted(name)

    timeout_s = None

    last_progress = None  # time.monotonic() of the last communication point

    def observer(self, t_ticks, master):
        self.t_ticks = t_ticks
        self.last_progress = _monotonic()
        if self.pending is not None:
            if self.pending == "timeout":
                raise RunTimedOut(self.timeout_s, time_s=t_ticks / 1e9)
            raise RunInterrupted(self.pending, time_s=t_ticks / 1e9)

    def check(self):
        if self.pending is not None:
            raise RunInterrupted(self.pending)

    def __enter__(self):
        try:
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._saved[sig] = signal.signal(sig, self._handler)
        except ValueError:
            self._saved = {}  # not the main thread (a test harness, a Dask worker): no handlers
        return self

    def __exit__(self, *exc):
        for sig, old in self._saved.items():
            signal.signal(sig, old)
        self._saved = {}


from time import monotonic as _monotonic  # noqa: E402 (used per tick: bound once)
from time import time as _time  # noqa: E402


class RunTimedOut(RunInterrupted):
    """``--timeout`` passed: the run stops like on SIGTERM, as a run failure."""

    def __init__(self, limit_s: float, time_s=None):
        self.limit_s = limit_s
        ProxopsError.__init__(self, f"timed out after {limit_s:g} s of wall time (--timeout)",
                              time_s=time_s)
        self.signame = "timeout"

    @property
    def exit_code(self) -> int:
        return 1


def where_main_thread_is() -> tuple[str | None, str | None]:
    """(instance, call) the main thread is inside, read from its Python frames: the
    innermost frame of an FMU Instance method names both."""
    import sys
    import threading
    frame = sys._current_frames().get(threading.main_thread().ident)
    while frame is not None:
        obj = frame.f_locals.get("self")
        name = getattr(obj, "name", None)
        if name is not None and hasattr(obj, "fmu") and hasattr(obj, "step_ticks"):
            call = frame.f_code.co_name
            call = {"do_step": "doStep", "_step3": "doStep"}.get(call, getattr(obj, "last_call", call))
            return name, call
        node = frame.f_locals.get("node")
        if node is not None and hasattr(node, "instance") and frame.f_code.co_name == "step_until":
            return node.name, "doStep"
        frame = frame.f_back
    return None, None


class CallNote:
    """The FMU call a run is in (instance, call, simulated time), kept in a shared
    page of a file, so that the parent of a ``run --isolate`` can name them after
    the run process died inside an FMU's code: a page written through ``mmap``
    outlives the process that wrote it."""

    SIZE = 512
    _TIME = struct.Struct("<dH")

    def __init__(self, path, create=True):
        self.path = Path(path)
        fd = os.open(self.path, (os.O_RDWR | os.O_CREAT) if create else os.O_RDONLY, 0o600)
        try:
            if create:
                os.ftruncate(fd, self.SIZE)
            self._mm = mmap.mmap(fd, self.SIZE, access=mmap.ACCESS_WRITE if create
                                 else mmap.ACCESS_READ)
        finally:
            os.close(fd)
        self._texts = {}  # (instance, call) -> encoded, so a mark costs one copy

    def mark(self, instance: str, call: str, time_s):
        text = self._texts.get((instance, call))
        if text is None:
            text = f"{instance}\0{call}".encode()[:self.SIZE - self._TIME.size]
            self._texts[(instance, call)] = text
        t = math.nan if time_s is None else time_s
        self._TIME.pack_into(self._mm, 0, t, len(text))
        self._mm[self._TIME.size:self._TIME.size + len(text)] = text

    def read(self):
        """(instance, call, time_s), or None if nothing was marked."""
        t, n = self._TIME.unpack_from(self._mm, 0)
        if not n:
            return None
        instance, _, call = bytes(self._mm[self._TIME.size:self._TIME.size + n]).decode(
            errors="replace").partition("\0")
        return instance, call, None if math.isnan(t) else t


class Watchdog:
    """A thread that keeps a run answerable while an FMU's own code does not return.

    SIGINT/SIGTERM reach it through ``signal.set_wakeup_fd`` even while the main
    thread is stuck inside an FMU (Python handlers run only between bytecodes).
    After a signal or the ``--timeout``, the master gets ``grace_s`` to stop at its
    next communication point; if it does not, ``emergency(reason, code)`` writes
    what can be written (the MCAP finished, summary.json naming the instance and
    the call) and the process exits.
    """

    def __init__(self, interrupts: Interrupts, emergency, timeout_s=None, grace_s=5.0,
                 call_timeout_s=None):
        import threading
        self.call_timeout_s = call_timeout_s
        self.interrupts = interrupts
        self.emergency = emergency
        self.timeout_s = timeout_s
        self.grace_s = grace_s
        self.done = threading.Event()
        self._thread = None
        self._rfd = self._wfd = None
        self._old_wakeup = None

    def __enter__(self):
        import threading
        if self.interrupts._saved:  # handlers installed: we are the main thread
            self._rfd, self._wfd = os.pipe()
            os.set_blocking(self._wfd, False)
            try:
                self._old_wakeup = signal.set_wakeup_fd(self._wfd, warn_on_full_buffer=False)
            except ValueError:
                self._old_wakeup = None
                os.close(self._rfd)
                os.close(self._wfd)
                self._rfd = self._wfd = None
        if self._rfd is not None or self.timeout_s or self.call_timeout_s:
            self._thread = threading.Thread(target=self._watch, name="proxops-watchdog", daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc):
        self.done.set()
        if self._wfd is not None:
            try:
                os.write(self._wfd, b"\0")  # wake the thread
            except OSError:
                pass
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        if self._rfd is not None:
            signal.set_wakeup_fd(self._old_wakeup if self._old_wakeup is not None else -1)
            os.close(self._rfd)
            os.close(self._wfd)

    def _watch(self):
        import select
        import time
        start = time.monotonic()
        deadline = None if not self.timeout_s else start + self.timeout_s
        trigger = None
        while not self.done.is_set():
            wait = None if deadline is None else max(0.0, deadline - time.monotonic())
            if self.call_timeout_s:  # look at the master's progress a few times per limit
                wait = min(wait if wait is not None else math.inf, self.call_timeout_s / 4)
            ready = select.select([self._rfd], [], [], wait)[0] if self._rfd is not None else \
                (self.done.wait(wait) and [])
            if self.done.is_set():
                return
            if ready:
                data = os.read(self._rfd, 64)
                sigs = [b for b in data if b in (signal.SIGINT, signal.SIGTERM)]
                if not sigs:
                    continue
                trigger = signal.Signals(sigs[0]).name
            elif deadline is not None and time.monotonic() >= deadline:
                trigger = "timeout"
                if self.interrupts.pending is None:
                    self.interrupts.pending = "timeout"
            elif self.call_timeout_s and time.monotonic() - (
                    self.interrupts.last_progress or start) > self.call_timeout_s:
                trigger = "call"
                break
            else:
                continue
            break
        from .isolation import waiting
        # after a signal, or while an isolated FMU's host is late (the master ends that
        # wait itself, naming the call), the master gets grace_s to stop on its own
        if (trigger != "call" or waiting()) and self.done.wait(self.grace_s):
            return  # the master stopped by itself
        if self.done.is_set():
            return
        instance, call = where_main_thread_is()
        t = self.interrupts.t_ticks
        where = f"instance '{instance}', in {call}, " if instance else ""
        at = "" if t is None else f"after t = {t / 1e9:.9g} s, "
        if trigger == "call":
            reason = (f"{where}{at}no communication point reached within {self.call_timeout_s:g} s "
                      "(--call-timeout): the FMU's code did not return, so the run was ended there")
        else:
            what = ("timed out after %g s of wall time (--timeout)" % self.timeout_s
                    if trigger == "timeout" else f"interrupted by {trigger}")
            reason = (f"{where}{at}{what}; the FMU's code did not return within {self.grace_s:g} s, "
                      "so the run was ended there")
        code = 1 if trigger in ("timeout", "call") else 128 + getattr(signal, trigger)
        self.emergency(reason, code)

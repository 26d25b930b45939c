"""One FMU instance in a process of its own (``isolate = true`` on an instance).

The master keeps an :class:`IsolatedInstance` where it would keep an
:class:`~proxops.master.fmu.Instance`; the instance itself -- the same
``Instance`` or ``MEInstance`` code, on the same FMU binary -- lives in a small
host process (``python -m proxops.master.isolation``) that answers over a Unix
socket. What an FMU does to its process (a segfault, an abort, a hang) then ends
only the host: the master names the instance, the call and the simulated time,
finishes the MCAP and writes the summary like for any failed call.

Why the numbers do not change: the host runs the very code the master would run
in-process, and values cross the socket as the bytes of their C buffers, so an
isolated run is bit-identical to an in-process one (tests/lifecycle/test_isolate.py).

The cost is one round trip per step and instance: commands that need no answer
(set inputs, doStep) wait in a queue and travel with the next one that does (get
outputs), and the host gets all of an instance's output blocks in one go. The
measured overhead is in docs/master.md ("Isolation").

Protocol: every message is one batch, a list of ``(op, *args)``; the host runs
them in order, stops at the first that fails, and answers once. Before each op
it writes the op's index into a shared 4-byte page, so that after a crash the
master knows which call it was.
"""
from __future__ import annotations

import mmap
import os
import pickle
import select
import signal
import socket
import struct
import subprocess
import sys
import time
from collections import deque
import numpy as np

from . import errors
from .errors import FmuCallError, FmuLoadError, ProxopsError

HOST_MODULE = "proxops.master.isolation"
KILL_GRACE_S = 1.0  # after SIGINT/SIGTERM/--timeout, how long a busy host may still answer
_POLL_MS = 100  # the master looks at signals and limits this often while it waits
_WAITING = [0]  # > 0 while the main thread waits for a host (read by the watchdog)

# the FMI call behind each host op, for messages ("in doStep", like the in-process watchdog)
_CALL_NAMES = {"setup": "fmi2SetupExperiment", "set_start_values": "set start value",
               "enter_initialization": "EnterInitializationMode",
               "exit_initialization": "ExitInitializationMode", "terminate": "terminate",
               "free": "freeInstance", "raise_on_logged_error": "initialisation"}


_HEADER = struct.Struct("<I")
_CHUNK = 1 << 16


def _send(sock: socket.socket, obj):
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    sock.sendall(_HEADER.pack(len(data)) + data)


def _recv(sock: socket.socket):
    """One message: a 4-byte length, then the pickle; read in one call when it fits
    (it nearly always does: a system call less per message). EOFError when the peer
    is gone."""
    data = sock.recv(_CHUNK)
    if len(data) < _HEADER.size:
        data += _recv_exactly(sock, _HEADER.size - len(data))
    end = _HEADER.size + _HEADER.unpack_from(data)[0]
    if len(data) < end:
        data += _recv_exactly(sock, end - len(data))
    return pickle.loads(memoryview(data)[_HEADER.size:end])


def _recv_exactly(sock, n: int) -> bytes:
    chunks, got = [], 0
    while got < n:
        chunk = sock.recv(min(n - got, _CHUNK))
        if not chunk:
            raise EOFError("the other process closed the connection")
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def waiting() -> bool:
    """Whether the master is waiting for an isolated instance's answer (it then ends
    that wait itself on a signal or a limit, so the watchdog need not)."""
    return _WAITING[0] > 0


class RemoteBlock:
    """The master's side of a batched get/set of an isolated instance: the same
    layout and ``raw`` values as a :class:`~proxops.master.fmu.ValueBlock`, carried
    to and from the host's own ValueBlock."""

    def __init__(self, instance: "IsolatedInstance", bid: int, elements, kind: str):
        from .fmu import BlockLayout
        layout = BlockLayout(instance.fmu, elements, kind)
        self.instance, self.bid, self.elements, self.kind = instance, bid, elements, kind
        self.n_values, self.index = layout.n_values, layout.index
        self.raw = np.zeros(layout.n_values, dtype=layout.dtype)
        self.zeros = layout.zeros()
        self.get_name, self.set_name = layout.get_name, layout.set_name
        self.along = None  # this block and those the master reads after it (see _get)

    def set(self):
        self.instance._queue.append(("set", self.bid, self.raw.tobytes()))

    def get(self):
        self.instance._get(self)


class IsolatedInstance:
    """An instance whose FMU runs in a host process; the interface the engine and
    the system use is that of :class:`~proxops.master.fmu.Instance`."""

    isolated = True

    def __init__(self, name, fmu, step_ticks, interface="cs", integrator=None, watch=None):
        self.name, self.fmu, self.step_ticks = name, fmu, step_ticks
        self.interface, self.integrator = interface, integrator
        # the run's Interrupts (pending signal, last communication point, limits), or None
        self.watch = watch
        self.log = deque(maxlen=200)
        self.n_logged = 0
        self.state = "loaded"
        self.last_call = None
        self.time_s = 0.0
        self._queue = []  # ops that need no answer, sent with the next one that does
        self._blocks = []
        self._get_order = []  # blocks in the order the master reads them
        self._fresh = set()  # block ids read along with the last get, not yet handed out
        self._steps_confirmed_by_get = False
        self._in_flight = None  # (batch, blocks) sent by begin_step, not yet answered
        self._proc = self._conn = self._where = None

    # -- the host process -----------------------------------------------------
    def _start(self):
        from .campaign import _die_with_parent
        ours, theirs = socket.socketpair()
        where_fd = os.memfd_create("proxops-host-where")
        try:
            os.ftruncate(where_fd, mmap.PAGESIZE)
            self._where = mmap.mmap(where_fd, mmap.PAGESIZE)
            self._proc = subprocess.Popen(
                [sys.executable, "-m", HOST_MODULE, str(theirs.fileno()), str(where_fd)],
                pass_fds=(theirs.fileno(), where_fd), stdin=subprocess.DEVNULL,
                preexec_fn=_die_with_parent)
        finally:
            theirs.close()
            os.close(where_fd)
        self._conn = ours
        self._poll = select.poll()
        self._poll.register(ours.fileno(), select.POLLIN)

    def _alive(self) -> bool:
        return self._proc is not None and self._proc.poll() is None and self._conn is not None

    def _request(self, op, *args):
        """Send the queued ops and this one; wait for the host's answer."""
        batch = self._queue + [(op, *args)]
        self._queue = []
        self._fresh = set()
        if not self._alive():
            raise FmuCallError("the FMU's process is no longer running", instance=self.name,
                               call=self._call_of(batch[-1])[0], time_s=self.time_s)
        try:
            _send(self._conn, batch)
            self._wait(batch)
            reply = _recv(self._conn)
        except (EOFError, OSError):
            self._died(batch)
        return self._answer(reply)

    def _wait(self, batch):
        watch = self.watch
        _WAITING[0] += 1
        try:
            t0 = time.monotonic()
            noticed = None  # when a pending signal or --timeout was first seen
            while not self._poll.poll(_POLL_MS):
                if watch is None:
                    continue
                now = time.monotonic()
                limit = getattr(watch, "call_timeout_s", None)
                if limit and now - (watch.last_progress or t0) > limit:
                    call, t = self._call_of(self._current_op(batch))
                    self._kill()
                    raise FmuCallError(f"no communication point reached within {limit:g} s "
                                       "(--call-timeout): the FMU's code did not return, so its "
                                       "process was ended", instance=self.name, call=call,
                                       time_s=t)
                if watch.pending is not None:
                    noticed = noticed or now
                    if now - noticed >= KILL_GRACE_S:
                        op = self._current_op(batch)
                        self._kill()
                        raise self._interrupted(watch, op)
        finally:
            _WAITING[0] -= 1

    def _interrupted(self, watch, op):
        from .lifecycle import RunInterrupted, RunTimedOut
        call, t = self._call_of(op)
        exc = (RunTimedOut(watch.timeout_s, time_s=t) if watch.pending == "timeout"
               else RunInterrupted(watch.pending, time_s=t))
        exc.instance, exc.call = self.name, call
        exc.message += "; the FMU's code did not return, so its process was ended"
        exc.args = (exc._format(),)
        return exc

    def _died(self, batch):
        try:
            code = self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._kill()
            code = self._proc.returncode
        call, t = self._call_of(self._current_op(batch))
        self.state = "failed"
        self._close()
        how = (f"died with {signal.Signals(-code).name}" if code is not None and code < 0
               else f"ended with exit code {code}")
        raise FmuCallError(f"the FMU's process {how} (a crash inside the FMU's code; the "
                           "instance ran isolated, so the run ends here with what was recorded)",
                           instance=self.name, call=call, time_s=t)

    def _current_op(self, batch):
        """The op of the batch the host is in (or died in): it wrote its index."""
        k = struct.unpack_from("<i", self._where, 0)[0] if self._where is not None else -1
        return batch[k] if 0 <= k < len(batch) else batch[-1]

    def _call_of(self, op):
        """(FMI call, simulated time) an op stands for, for messages."""
        name = op[0]
        if name == "step":
            return "doStep", op[1]
        if name == "set":
            return self._blocks[op[1]].set_name, self.time_s
        if name == "get":
            return self._blocks[op[1][0]].get_name, self.time_s
        if name == "call":
            return _CALL_NAMES.get(op[1], op[1]), self.time_s
        return "instantiate", self.time_s

    def _answer(self, reply):
        kind, result, meta = reply
        self.state, self.time_s, self.last_call, new_log, self.n_logged = meta
        self.log.extend(new_log)
        if kind == "ok":
            return result
        if kind == "internal":
            self.state = "failed"
            raise ProxopsError(f"internal error in the FMU's host process: {result}",
                               instance=self.name)
        cls_name, fields = result
        cls = getattr(errors, cls_name, None)
        if not (isinstance(cls, type) and issubclass(cls, ProxopsError)):
            cls = ProxopsError
        raise cls(fields.pop("message"), **fields)

    def _kill(self):
        if self._proc is not None and self._proc.poll() is None:
            self._proc.kill()
            self._proc.wait()
        self.state = "failed"

    def _close(self):
        if self._conn is not None:
            self._conn.close()
            self._conn = None
        if self._where is not None:
            self._where.close()
            self._where = None

    # -- the Instance interface ----------------------------------------------
    def _call(self, what, fn, *args, time_s=None):
        self.last_call = what
        return fn(*args)

    def block(self, elements, kind) -> RemoteBlock:
        blk = RemoteBlock(self, len(self._blocks), elements, kind)
        self._blocks.append(blk)
        refs = [(el.variable.name, el.index, el.name) for el in elements]
        self._queue.append(("block", blk.bid, refs, kind))
        return blk

    def _get(self, blk: RemoteBlock):
        if blk.bid in self._fresh and not self._queue:
            self._fresh.discard(blk.bid)
            return
        if blk.along is None:  # learn the order in which the master reads the blocks
            if blk not in self._get_order:
                self._get_order.append(blk)
                for b in self._get_order:
                    b.along = None
            blk.along = self._get_order[self._get_order.index(blk):]
            self._steps_confirmed_by_get = True
        along = blk.along
        values = self._request("get", [b.bid for b in along])
        for b, data in zip(along, values):
            b.raw[:] = np.frombuffer(data, dtype=b.raw.dtype)
        if len(along) > 1:
            self._fresh = {b.bid for b in along[1:]}

    def instantiate(self):
        self._start()
        fmu = self.fmu
        try:
            unzip_dir = fmu.unzip_dir
        except FmuLoadError:
            self.state = "failed"
            raise
        self._request("open", str(fmu.path), fmu.structural, unzip_dir, self.name,
                      self.step_ticks, self.interface, self.integrator)

    def setup(self, start_s, stop_s):
        self._request("call", "setup", (start_s, stop_s))

    def set_start_values(self, values: dict):
        self._request("call", "set_start_values", (values,))

    def enter_initialization(self):
        self._request("call", "enter_initialization", ())

    def exit_initialization(self):
        self._request("call", "exit_initialization", ())

    def raise_on_logged_error(self, call, since, time_s):
        self._request("call", "raise_on_logged_error", (call, since, time_s))

    def do_step(self, t_s: float, h_s: float):
        self._queue.append(("step", t_s, h_s))
        if not self._steps_confirmed_by_get:  # an instance without outputs: no get follows
            self._request("call", "noop", ())
        self.time_s = t_s + h_s

    def begin_step(self, t_s: float, h_s: float, blocks):
        """Send the queued inputs, the doStep and the get of ``blocks`` and return at
        once: the host steps while the master goes on (engine.Master.settle calls
        :meth:`finish_step`). The batch is the one do_step and the next get would
        send, so the host does exactly the same."""
        self._queue.append(("step", t_s, h_s))
        batch = self._queue + [("get", [b.bid for b in blocks])]
        self._queue = []
        self._fresh = set()
        if not self._alive():
            raise FmuCallError("the FMU's process is no longer running", instance=self.name,
                               call="doStep", time_s=t_s)
        try:
            _send(self._conn, batch)
        except OSError:
            self._died(batch)
        self._in_flight = (batch, list(blocks))
        self.time_s = t_s + h_s

    def finish_step(self):
        """Wait for the answer to :meth:`begin_step`; the blocks' values are then
        those a get right after the doStep would have read."""
        batch, blocks = self._in_flight
        self._in_flight = None
        try:
            self._wait(batch)
            reply = _recv(self._conn)
        except (EOFError, OSError):
            self._died(batch)
        for b, data in zip(blocks, self._answer(reply)):
            b.raw[:] = np.frombuffer(data, dtype=b.raw.dtype)
        self._fresh = {b.bid for b in blocks}  # the engine's gets that follow take these

    def terminate(self):
        if self._alive() and self.state in ("stepping", "initializing"):
            self._request("call", "terminate", ())

    def free(self):
        if self._alive():
            try:
                if self.state not in ("failed", "loaded"):
                    self._request("call", "free", ())
                _send(self._conn, [("exit",)])
                self._proc.wait(timeout=10)
            except (ProxopsError, OSError, subprocess.TimeoutExpired):
                pass
        self._kill()
        self._close()


# -- the host process -----------------------------------------------------------
class Host:
    """Runs the ops of the master's batches on one Instance, in order."""

    def __init__(self, conn: socket.socket, where: mmap.mmap):
        self.conn, self.where = conn, where
        self.inst = None
        self.blocks = {}
        self.sent_logged = 0
        self.done = False

    def serve(self):
        while not self.done:
            try:
                batch = _recv(self.conn)
            except (EOFError, OSError):
                return  # the master is gone
            reply = self.run(batch)
            if reply is not None:
                _send(self.conn, reply)

    def run(self, batch):
        k = 0
        try:
            for k, op in enumerate(batch):
                struct.pack_into("<i", self.where, 0, k)
                result = getattr(self, "op_" + op[0])(*op[1:])
        except ProxopsError as exc:
            fields = {"message": exc.message, "file": exc.file, "instance": exc.instance,
                      "variable": exc.variable, "time_s": exc.time_s, "call": exc.call,
                      "hint": exc.hint}
            return ("error", (type(exc).__name__, fields), self.meta())
        except Exception as exc:  # a bug of the host, reported in one line by the master
            return ("internal", f"{type(exc).__name__}: {exc}", self.meta())
        if self.done:
            return None
        return ("ok", result, self.meta())

    def meta(self):
        inst = self.inst
        if inst is None:
            return ("loaded", 0.0, None, [], 0)
        fresh = inst.n_logged - self.sent_logged
        new = list(inst.log)[-fresh:] if fresh > 0 else []
        self.sent_logged = inst.n_logged
        return (inst.state, inst.time_s, inst.last_call, new, inst.n_logged)

    def op_open(self, path, structural, unzip_dir, name, step_ticks, interface, integrator):
        from .fmu import FmuFile, Instance
        fmu = FmuFile(path, structural=structural)  # checked by the master already
        fmu._dir = unzip_dir  # extracted by the master, removed by it after this process ends
        if interface == "me":
            from .me import MEInstance
            self.inst = MEInstance(name, fmu, step_ticks, integrator)
        else:
            self.inst = Instance(name, fmu, step_ticks)
        self.inst.instantiate()

    def op_block(self, bid, refs, kind):
        from .fmu import Element
        fmu = self.inst.fmu
        self.blocks[bid] = self.inst.block(
            [Element(label, fmu.variables[var], index) for var, index, label in refs], kind)

    def op_set(self, bid, data):
        blk = self.blocks[bid]
        # only the elements the master feeds: an FMI 3.0 array's others keep the FMU's values
        blk.raw[blk.index] = np.frombuffer(data, dtype=blk.raw.dtype)[blk.index]
        self.inst._call("set inputs", blk.set, time_s=self.inst.time_s)

    def op_get(self, bids):
        out = []
        for bid in bids:
            blk = self.blocks[bid]
            self.inst._call("get outputs", blk.get, time_s=self.inst.time_s)
            out.append(blk.raw.tobytes())
        return out

    def op_step(self, t_s, h_s):
        self.inst.do_step(t_s, h_s)

    def op_call(self, method, args):
        if method == "noop":
            return None
        return getattr(self.inst, method)(*args)

    def op_exit(self):
        self.done = True


def main(argv) -> int:
    # Ctrl-C reaches the whole process group: the master decides what happens to the run
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    conn = socket.socket(fileno=int(argv[0]))
    where = mmap.mmap(int(argv[1]), mmap.PAGESIZE)
    Host(conn, where).serve()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

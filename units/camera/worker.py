"""One call in a thread of its own, for the camera's work off the stepping
thread (README, "Worker threads and determinism").

The caller decides when the result must exist and waits for it there
(``result``), so nothing a run computes depends on how the threads were
scheduled. The work must be a pure function of its arguments. A plain thread
per call rather than a pool: at a camera's few frames per second its start
costs nothing, and no thread outlives the call it made (nothing to shut down
at the end of a run or in a forked campaign worker). Not daemon threads: the
interpreter waits for one still running when the process exits (a few
milliseconds) instead of stopping it inside OpenCV, which aborts the process.
"""
from __future__ import annotations

import threading


class Worker:
    def __init__(self, fn, *args):
        self._value = None
        self._error: BaseException | None = None

        def run():
            try:
                self._value = fn(*args)
            except BaseException as exc:  # re-raised in the caller by result()
                self._error = exc

        self._thread = threading.Thread(target=run, name=f"camera-{getattr(fn, '__name__', 'work')}")
        self._thread.start()

    def result(self):
        """Wait for the call; its return value, or its exception raised here."""
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self._value

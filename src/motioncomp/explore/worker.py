"""A worker thread that runs only the latest request: a slider dragged quickly never queues stale work.

``submit`` overwrites the one pending slot, so requests that arrive while a computation runs
replace each other and only the newest is computed next. A result is published as soon as it
is ready (while dragging, the screen follows the newest finished request).
"""

from __future__ import annotations

import threading
from typing import Callable, Generic, TypeVar

Req = TypeVar("Req")
Res = TypeVar("Res")


class LatestWorker(Generic[Req, Res]):
    """Runs ``compute(request)`` on a daemon thread for the newest submitted request only.

    ``on_result(seq, request, result)`` or ``on_error(seq, request, exception)`` is called on the
    worker thread; ``seq`` numbers submissions from 1. ``wait_idle`` blocks until nothing is
    pending or running (for tests and scripts).
    """

    def __init__(self, compute: Callable[[Req], Res], on_result: Callable[[int, Req, Res], None],
                 on_error: Callable[[int, Req, BaseException], None] | None = None):
        self._compute = compute
        self._on_result = on_result
        self._on_error = on_error
        self._cond = threading.Condition()
        self._pending: tuple[int, Req] | None = None
        self._running = False
        self._stopped = False
        self._seq = 0
        self.computed: list[int] = []  # sequence numbers actually computed, in order
        self._thread = threading.Thread(target=self._loop, name="explore-worker", daemon=True)
        self._thread.start()

    def submit(self, request: Req) -> int:
        """Make ``request`` the next to run, dropping any pending one; returns its sequence number."""
        with self._cond:
            self._seq += 1
            self._pending = (self._seq, request)
            self._cond.notify_all()
            return self._seq

    def _take(self) -> tuple[int, Req] | None:
        with self._cond:
            while self._pending is None and not self._stopped:
                self._cond.wait()
            if self._stopped:
                return None
            job, self._pending = self._pending, None
            self._running = True
            return job

    def _loop(self) -> None:
        while (job := self._take()) is not None:
            seq, request = job
            self.computed.append(seq)
            try:
                self._on_result(seq, request, self._compute(request))
            except Exception as e:  # reported to the GUI; the worker keeps serving
                if self._on_error is not None:
                    self._on_error(seq, request, e)
            finally:
                with self._cond:
                    self._running = False
                    self._cond.notify_all()

    def wait_idle(self, timeout: float | None = None) -> bool:
        """Block until no request is pending or running; False if ``timeout`` seconds passed first."""
        with self._cond:
            return self._cond.wait_for(lambda: self._pending is None and not self._running, timeout)

    def stop(self) -> None:
        """Stop the thread after the running request (pending ones are dropped)."""
        with self._cond:
            self._stopped = True
            self._pending = None
            self._cond.notify_all()
        self._thread.join(timeout=5.0)

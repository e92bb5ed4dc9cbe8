"""SIGTERM as an exception, and signals deferred to a safe point (between training steps).

The CLI turns SIGTERM into :class:`Terminated` (like Ctrl-C's ``KeyboardInterrupt``), so cleanup
code runs on a cluster's preemption too. Inside :func:`deferred`, SIGINT and SIGTERM only set a
flag that the loop checks at a point where its state is consistent; a second signal interrupts
at once.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Iterator


class Terminated(BaseException):
    """The process received SIGTERM (a ``BaseException``, like ``KeyboardInterrupt``)."""


def raise_terminated(signum, frame) -> None:
    """A SIGTERM handler that raises :class:`Terminated`."""
    raise Terminated("terminated")


class Pending:
    """The signal received inside :func:`deferred`, if any."""

    def __init__(self) -> None:
        self.signum: int | None = None

    def raise_now(self, message: str) -> None:
        """Raise the exception the pending signal stands for (``KeyboardInterrupt`` or :class:`Terminated`)."""
        if self.signum == signal.SIGINT:
            raise KeyboardInterrupt(message)
        raise Terminated(message)


@contextlib.contextmanager
def deferred() -> Iterator[Pending]:
    """Hold SIGINT and SIGTERM until the caller checks ``pending.signum``; restore the handlers after."""
    pending = Pending()
    if threading.current_thread() is not threading.main_thread():
        yield pending
        return

    def hold(signum, frame):
        if pending.signum is not None:  # a second signal: stop now
            Pending.raise_now(pending, "interrupted twice")
        pending.signum = signum

    old = {s: signal.signal(s, hold) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield pending
    finally:
        for s, h in old.items():
            signal.signal(s, h)

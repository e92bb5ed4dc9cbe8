"""Worker processes that die with their parent and stop at once on Ctrl-C.

:func:`guard_worker` runs first in every pool worker: on Linux it asks the kernel to SIGKILL the
worker when its parent dies (``prctl(PR_SET_PDEATHSIG)``), elsewhere (and as a back-up) a daemon
thread polls the parent's pid; the worker ignores SIGINT, which the terminal sends to the whole
process group, so only the parent handles Ctrl-C; and its native thread pools run at one thread.
:func:`stop_pool` ends a pool's workers now instead of waiting for their queued work, for the parent's
error and interrupt paths.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time
import weakref
from concurrent.futures import InvalidStateError

PR_SET_PDEATHSIG = 1
POLL_S = 0.5


def _watch_parent(parent: int) -> None:
    while True:
        if os.getppid() != parent:
            os._exit(1)
        time.sleep(POLL_S)


def one_thread() -> None:
    """Limit this process's native thread pools (OpenBLAS, OpenMP; torch's too, when imported) to one thread.

    A worker is one of several processes sharing the cores: two processes whose OpenBLAS each spins two threads
    on 2 cores ran small matrix products 8 times slower than one alone (docs/presets.md, "Stages side by side")."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(1)


def guard_worker(parent: int) -> None:
    """Make this worker process exit when process ``parent`` dies, leave SIGINT to the parent, and run its native
    thread pools at one thread (:func:`one_thread`)."""
    one_thread()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


_STOPPED: "weakref.WeakSet[threading.Thread]" = weakref.WeakSet()  # manager threads of the pools stop_pool ended
_previous_hook = threading.excepthook


def _quiet_stopped_managers(args) -> None:
    """``threading.excepthook`` that drops the ``InvalidStateError`` a stopped pool's manager thread can raise.

    CPython's manager thread, finding the killed workers, sets an exception on every pending future, and one that
    ``shutdown(cancel_futures=True)`` cancelled a moment earlier refuses it (a race in concurrent.futures.process,
    seen as a traceback after Ctrl-C). Those futures are gone with the pool; any other error still prints."""
    if args.thread in _STOPPED and issubclass(args.exc_type, InvalidStateError):
        return
    _previous_hook(args)


def stop_pool(pool) -> None:
    """Kill a ``ProcessPoolExecutor``'s workers and drop its queued work, without waiting for it.

    The pool's manager thread is joined (it ends as soon as it sees the killed workers): at interpreter exit
    CPython wakes every manager through a pipe that a still-running one may close between the check and the
    write (``OSError: [Errno 9] Bad file descriptor`` after Ctrl-C in one CI run)."""
    global _previous_hook
    manager = getattr(pool, "_executor_manager_thread", None)
    if manager is not None:
        _STOPPED.add(manager)
        if threading.excepthook is not _quiet_stopped_managers:
            _previous_hook, threading.excepthook = threading.excepthook, _quiet_stopped_managers
    processes = list(getattr(pool, "_processes", {}).values())
    for p in processes:
        if p.is_alive():
            p.kill()
    pool.shutdown(wait=False, cancel_futures=True)
    for p in processes:
        p.join(timeout=1.0)
    if manager is not None and manager is not threading.current_thread():
        manager.join(timeout=1.0)

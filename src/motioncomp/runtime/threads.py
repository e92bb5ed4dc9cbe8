"""Torch's CPU thread count chosen from the cores that are actually free.

Intra-op threads that find their core taken by another process spin and wait on each other, so
two jobs that each take every core of a small machine run many times slower than one would
alone. :func:`use_threads` therefore counts the cores this process may run on
(``os.sched_getaffinity``), subtracts what other processes keep busy (the runnable count in
``/proc/loadavg``, sampled a few times, and the one-minute load average, whichever is higher), and
gives torch the rest, at least one. An explicit count (``--threads``, else a positive
``OMP_NUM_THREADS`` in the environment) always wins; either way a warning goes to
stderr when the machine is oversubscribed (load above the cores). Commands show it beside their
progress bars, on a terminal, so scripted output (and its one-line errors) stays as it was.
"""

from __future__ import annotations

import contextlib
import os
import statistics
import sys
import time
from dataclasses import dataclass
from typing import Iterator

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.values import warn

LOADAVG = "/proc/loadavg"
SAMPLES, SAMPLE_GAP_S = 5, 0.01  # the runnable count is instantaneous: a median of a few readings


@dataclass(frozen=True)
class ThreadChoice:
    """The torch thread count used, the cores and the other processes' load it was chosen from."""

    threads: int
    cores: int
    load: float
    explicit: bool

    @property
    def oversubscribed(self) -> bool:
        """True when the other processes' load plus these threads exceeds the cores by more than half a core."""
        return self.load + self.threads > self.cores + 0.5  # the load is noisy: a few % over is not contention

    def describe(self) -> str:
        """One line: threads, cores and load, e.g. ``1 torch thread (2 cores, load 1.3 from other processes)``."""
        how = "as asked" if self.explicit else "chosen"
        return (f"{self.threads} torch thread{'s' if self.threads != 1 else ''} {how} "
                f"({self.cores} cores, load {self.load:.1f} from other processes)")


def choose_threads(cores: int, load: float) -> int:
    """Threads for ``cores`` usable cores of which other processes keep ``load`` busy: the free ones, rounded, >= 1."""
    if cores < 1:
        raise MotioncompError(f"cores must be >= 1, got {cores}")
    free = cores - max(float(load), 0.0)
    return int(min(cores, max(1, round(free))))


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity; all of them where affinity is unknown)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def other_load(cores: int) -> float:
    """Cores' worth of work of other processes, scaled from the whole machine to this process's ``cores``.

    The higher of the runnable threads now (median of a few ``/proc/loadavg`` readings, less this
    one) and the one-minute load average: the first sees a job that has just started, the second
    one that is momentarily waiting. 0 where neither can be read.
    """
    readings = []
    for i in range(SAMPLES):
        try:
            with open(LOADAVG) as f:
                readings.append(int(f.read().split()[3].split("/")[0]) - 1)  # "R/T": R includes this reader
        except (OSError, IndexError, ValueError):
            break
        if i + 1 < SAMPLES:
            time.sleep(SAMPLE_GAP_S)
    now = statistics.median(readings) if readings else 0.0
    try:
        minute = os.getloadavg()[0]
    except (AttributeError, OSError):
        minute = 0.0
    machine = os.cpu_count() or cores
    return max(now, minute) * min(1.0, cores / machine)


def thread_choice(threads: int | None = None) -> ThreadChoice:
    """The thread count to use: ``threads`` when given (> 0), else a positive ``OMP_NUM_THREADS``, else
    :func:`choose_threads` of the probes."""
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads <= 0):
        raise MotioncompError(f"--threads must be a positive integer, got {threads!r}")
    env = os.environ.get("OMP_NUM_THREADS", "").strip()
    if threads is None and env.isdigit() and int(env) > 0:
        threads = int(env)
    cores = usable_cores()
    load = other_load(cores)
    chosen = choose_threads(cores, load) if threads is None else threads
    return ThreadChoice(chosen, cores, round(load, 2), threads is not None)


def use_threads(threads: int | None = None, progress: bool | None = None) -> ThreadChoice:
    """Set torch's intra-op threads to :func:`thread_choice` of ``threads``; warn on stderr when the machine is
    oversubscribed: always with ``progress=None``, beside the progress bars (stderr a terminal) with True, never
    with False."""
    import torch

    choice = thread_choice(threads)
    torch.set_num_threads(choice.threads)
    shown = progress is None or (progress and sys.stderr.isatty())
    if choice.oversubscribed and shown:
        warn(f"the machine is oversubscribed: {choice.describe()}; expect a slower run")
    return choice


@contextlib.contextmanager
def threads_for(threads: int | None = None, progress: bool | None = None) -> Iterator[ThreadChoice]:
    """:func:`use_threads` for the ``with`` block; torch's thread count before it is restored afterwards."""
    import torch

    before = torch.get_num_threads()
    try:
        yield use_threads(threads, progress)
    finally:
        torch.set_num_threads(before)

"""Fault injection for tests: stop the process at a named point, deterministically.

Set ``MOTIONCOMP_FAULT=<point>`` (several: comma-separated) and the process kills itself with
SIGKILL when it reaches :func:`fault_point` with that name, as a power cut or an OOM kill would,
so no ``finally`` block or exit handler runs. ``<point>@<n>`` fires on the n-th time the point
is reached (1-based), and ``<point>!TERM`` (or ``!INT``) sends that signal instead of SIGKILL, to
test the handlers; ``!STOP`` pauses the process there (SIGSTOP) until it gets SIGCONT. Points in the code:

- ``atomic:<file name>``: a temp file is written and synced, not yet renamed over ``<file name>``;
- ``dataset:between-writes``: a dataset dir's ``episodes.npz`` is in place, ``meta.json`` not yet;
- ``train:step``: a training step has finished (``train:step@7`` after step 7);
- ``generate:demo``: the parent has received one demonstration;
- ``claim:<name>``: the output ``<name>`` has just been claimed (:mod:`motioncomp.runtime.claims`);
- ``atomic-dir:<name>``: a directory output is built beside ``<name>``, not yet renamed into place.
"""

from __future__ import annotations

import os
import signal

ENV = "MOTIONCOMP_FAULT"
_SIGNALS = {"KILL": signal.SIGKILL, "TERM": signal.SIGTERM, "INT": signal.SIGINT, "STOP": signal.SIGSTOP}
_hits: dict[str, int] = {}


def _armed() -> dict[str, tuple[int, int]]:
    """point -> (hit number, signal) from the environment."""
    armed = {}
    for item in filter(None, (s.strip() for s in os.environ.get(ENV, "").split(","))):
        item, _, sig = item.partition("!")
        name, _, nth = item.partition("@")
        armed[name] = (int(nth) if nth.isdigit() else 1, _SIGNALS.get(sig or "KILL", signal.SIGKILL))
    return armed


def fault_point(name: str) -> None:
    """Kill (or signal) this process here if ``MOTIONCOMP_FAULT`` names this point; otherwise nothing."""
    if ENV not in os.environ:
        return
    armed = _armed().get(name)
    if armed is None:
        return
    _hits[name] = _hits.get(name, 0) + 1
    if _hits[name] == armed[0]:
        os.kill(os.getpid(), armed[1])

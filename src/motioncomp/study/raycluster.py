"""Connecting to Ray: a local Ray on this machine's cores, or a cluster at an address, checked before use.

Ray is an optional extra (``pip install -e '.[ray]'``). A local Ray starts with its dashboard
and usage reporting off and a small object store (stages pass file paths, not arrays). An
address is first probed with a plain TCP connection, so an unreachable one fails in seconds
instead of hanging in Ray's own retries. On a cluster of several nodes the run directory must
be on storage every node sees; :func:`check_shared` verifies that with a token file.
"""

from __future__ import annotations

import os
import socket
import uuid
from pathlib import Path
from typing import Any, Callable

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_write_text

INSTALL_HINT = "install the ray extra: pip install -e '.[ray]'"
OBJECT_STORE_BYTES = 100 * 2**20  # the local Ray's shared memory: stages exchange paths and small summaries
PROBE_TIMEOUT_S = 5.0
SHARED_TOKEN = ".ray-shared-check"


def import_ray() -> Any:
    """The ``ray`` module, or a one-line error naming the extra to install."""
    try:
        import ray
    except ImportError:
        raise MotioncompError(f"--executor ray needs ray; {INSTALL_HINT}") from None
    return ray


def probe_address(address: str, timeout: float = PROBE_TIMEOUT_S) -> None:
    """Raise a one-line error unless ``host:port`` (optionally ``ray://host:port``) accepts a TCP connection."""
    if address == "auto":
        return
    hostport = address.split("://", 1)[-1]
    host, sep, port = hostport.rpartition(":")
    if not sep or not port.isdigit():
        raise MotioncompError(f"--address must be host:port (or auto), got '{address}'")
    if not 0 < int(port) <= 65535:
        raise MotioncompError(f"--address {address}: port {int(port)} is not a TCP port (1 to 65535)")
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as e:
        raise MotioncompError(f"cannot reach a Ray cluster at {address}: {e.strerror or e}") from None


def start_ray(address: str | None = None, cpus: int | None = None) -> bool:
    """Connect to the cluster at ``address``, or start a local Ray with ``cpus`` CPUs (default: all cores).

    Returns whether this call started or connected Ray (the caller then shuts it down); False when
    Ray was already initialised in this process.
    """
    ray = import_ray()
    if ray.is_initialized():
        return False
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if address is not None:
        probe_address(address)
        try:
            ray.init(address=address, include_dashboard=False, log_to_driver=True, configure_logging=False)
        except ConnectionError as e:  # something listens there, but not a Ray cluster's GCS
            raise MotioncompError(f"cannot connect to a Ray cluster at {address}: {e}") from None
    else:
        ray.init(num_cpus=cpus or os.cpu_count(), object_store_memory=OBJECT_STORE_BYTES,
                 include_dashboard=False, log_to_driver=True, configure_logging=False)
    return True


def alive_nodes() -> list[str]:
    """The ids of the cluster's live nodes."""
    ray = import_ray()
    return [n["NodeID"] for n in ray.nodes() if n.get("Alive")]


def _read_token(path: str) -> str | None:
    try:
        return Path(path).read_text()
    except OSError:
        return None


def check_shared(root: Path, nodes: list[str], read_on: Callable[[str, str], str | None]) -> None:
    """Raise a one-line error unless every node of ``nodes`` reads the token this process writes under ``root``.

    ``read_on(node, path)`` returns the text of ``path`` as node ``node`` sees it (None: missing).
    """
    root.mkdir(parents=True, exist_ok=True)
    token, path = uuid.uuid4().hex, root / SHARED_TOKEN
    atomic_write_text(path, token)
    try:
        blind = [n for n in nodes if read_on(n, str(path)) != token]
    finally:
        path.unlink(missing_ok=True)
    if blind:
        raise MotioncompError(f"the run directory {root} is not shared: {len(blind)} of {len(nodes)} Ray nodes "
                              f"(e.g. {blind[0][:12]}) do not see it; put --out on storage every node mounts")


def read_on_node(node: str, path: str) -> str | None:
    """The text of ``path`` read by a Ray task pinned to node ``node`` (None: missing there)."""
    ray = import_ray()
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

    task = ray.remote(num_cpus=0, max_retries=0)(_read_token)
    strategy = NodeAffinitySchedulingStrategy(node_id=node, soft=False)
    return ray.get(task.options(scheduling_strategy=strategy).remote(path), timeout=60)


def check_cluster_storage(root: Path) -> None:
    """On a cluster of several nodes, :func:`check_shared` for ``root``; nothing on one node."""
    nodes = alive_nodes()
    if len(nodes) > 1:
        check_shared(Path(root), nodes, read_on_node)

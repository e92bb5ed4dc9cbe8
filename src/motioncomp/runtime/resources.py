"""Memory estimates before large allocations: refuse a request that cannot fit, with a one-line error."""

from __future__ import annotations

import os
from pathlib import Path

from motioncomp.runtime.errors import MotioncompError

GIB = 1024**3


def _cgroup_free() -> int | None:
    try:
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        if limit == "max":
            return None
        return int(limit) - int(Path("/sys/fs/cgroup/memory.current").read_text())
    except (OSError, ValueError):
        return None


def available_memory() -> int:
    """Bytes this process can still allocate: MemAvailable, capped by the cgroup's limit when there is one."""
    free = None
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                free = int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    if free is None:
        try:
            free = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            return 1 << 62  # unknown: do not refuse
    cg = _cgroup_free()
    return min(free, cg) if cg is not None else free


def _fmt(n: float) -> str:
    return f"{n / GIB:.1f} GiB" if n >= 0.1 * GIB else f"{n / 1024**2:.0f} MiB"


def check_memory(needed: float, what: str, hint: str = "") -> None:
    """One-line error if ``needed`` bytes (an estimate) exceed the memory available; ``what`` names the request."""
    free = available_memory()
    if needed > free:
        more = f"; {hint}" if hint else ""
        raise MotioncompError(f"{what} needs about {_fmt(needed)} of memory, only {_fmt(free)} is available{more}")


def trajectory_bytes(n: int, states: int, dof: int = 7, extra: int = 3) -> float:
    """Bytes of n float64 trajectories of ``states`` states with ``dof`` joints and ``extra`` more columns (ee)."""
    return float(n) * states * (dof + extra) * 8


def demonstrations_bytes(n: int, horizon: int, workers: int = 1) -> float:
    """Memory to generate n demonstrations of horizon+1 states: seeds, results twice, the IK's arrays per worker."""
    return n * 2e3 + trajectory_bytes(n, horizon + 1) * 2 + 1e3 * (horizon + 1) * workers


def sampling_bytes(n: int, model: dict, policies: int = 1, particles: int = 1) -> float:
    """Memory to sample n trajectories in one batch from ``policies`` DiTs of config ``model`` (dict of DiTConfig),
    each trajectory carried by ``particles`` particles (SMC; the batch is n x particles).

    The peak is one block's activations for the whole batch: tokens x hidden x (mlp_ratio + 8)
    float32 values per trajectory and policy, plus the float64 result with its FK points.
    """
    n = float(n) * max(1, particles)
    tokens = max(1, int(model.get("horizon", 64)) // max(1, int(model.get("patch", 1))))
    per = tokens * int(model.get("hidden", 128)) * (float(model.get("mlp_ratio", 4.0)) + 8) * 4 * policies
    return float(n) * (per + trajectory_bytes(1, int(model.get("horizon", 64)) + 1, extra=3 * 12))


def bootstrap_bytes(n_boot: int, m: int, n: int) -> float:
    """Memory of a bootstrap over sets of m and n trajectories: index, count and product arrays, float64."""
    return 6.0 * 8 * n_boot * (m + n)

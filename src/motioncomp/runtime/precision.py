"""The network precision that fits the machine: bf16 only where the hardware computes it natively and it is faster.

``auto`` resolves to ``bf16`` when the device has native bfloat16 arithmetic (a CPU with the
``avx512_bf16`` or ``amx_bf16`` flags, or ``bf16`` on ARM; a CUDA GPU that
``torch.cuda.is_bf16_supported()``) AND a micro-benchmark (a linear layer of the DiT's width, in
fp32 and under bf16 autocast, timed once per process and device) finds bf16 at least
:data:`MIN_SPEEDUP` times faster; to ``fp32`` otherwise. Without native support torch emulates
bf16 with conversions around fp32 kernels, several times slower, so an explicit ``bf16`` there
is honoured but warned about with the measured ratio.

Importing this module imports neither torch nor the probe: both wait for the first call that needs them.
"""

from __future__ import annotations

import functools
import time
from typing import TYPE_CHECKING

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.precision_names import PRECISION_CHOICES
from motioncomp.runtime.values import warn

if TYPE_CHECKING:
    import torch

NATIVE_CPU_FLAGS = ("avx512_bf16", "amx_bf16", "bf16")  # x86 flags; "bf16" is ARM's (Features)
MIN_SPEEDUP = 1.2  # bf16 must beat fp32 clearly: a near-tie could flip between runs and change samples
BENCH_SHAPE = (256, 128, 512)  # tokens x hidden -> 4·hidden: an MLP layer of the cpu DiT (a few ms in fp32)
BENCH_REPEATS = 3


def cpu_capability() -> str:
    """The vector instruction set torch's CPU kernels use here (``torch.backends.cpu.get_cpu_capability()``)."""
    import torch

    try:
        return str(torch.backends.cpu.get_cpu_capability())
    except (AttributeError, RuntimeError):
        return "unknown"


def cpu_flags(path: str = "/proc/cpuinfo") -> set[str]:
    """The CPU's feature flags from ``/proc/cpuinfo`` (``flags`` on x86, ``Features`` on ARM); empty if unreadable."""
    try:
        with open(path) as f:
            for line in f:
                key, _, value = line.partition(":")
                if key.strip() in ("flags", "Features"):
                    return set(value.split())
    except OSError:
        pass
    return set()


def native_bf16(device: torch.device) -> bool:
    """True when ``device`` computes bfloat16 natively (CPU flags, or ``torch.cuda.is_bf16_supported``)."""
    if device.type == "cuda":
        import torch

        return bool(torch.cuda.is_available() and torch.cuda.is_bf16_supported())
    if device.type == "cpu":
        return any(flag in cpu_flags() for flag in NATIVE_CPU_FLAGS)
    return False


@functools.lru_cache(maxsize=None)
def bf16_slowdown(device: str) -> float:
    """Seconds of a DiT-sized linear layer under bf16 autocast over the same in fp32 on ``device`` (< 1: bf16 faster).

    Best of :data:`BENCH_REPEATS` interleaved timings each; measured once per process and device.
    """
    import torch

    dev = torch.device(device)
    n, d_in, d_out = BENCH_SHAPE
    generator = torch.Generator().manual_seed(0)
    x = torch.randn(n, d_in, generator=generator).to(dev)
    layer = torch.nn.Linear(d_in, d_out).to(dev)
    sync = torch.cuda.synchronize if dev.type == "cuda" else (lambda: None)

    def run(bf16: bool) -> float:
        sync()
        t0 = time.perf_counter()
        with torch.no_grad(), torch.autocast(dev.type, dtype=torch.bfloat16, enabled=bf16):
            layer(x)
        sync()
        return time.perf_counter() - t0

    run(False), run(True)  # warm-up: kernel selection, first-call allocations
    best = {False: float("inf"), True: float("inf")}
    for _ in range(BENCH_REPEATS):
        for bf16 in (False, True):
            best[bf16] = min(best[bf16], run(bf16))
    return best[True] / best[False]


def resolve_precision(precision: str, device: str | torch.device = "cpu") -> str:
    """``fp32`` or ``bf16``: ``auto`` resolved for ``device`` (see the module docstring); a concrete one as given.

    An explicit ``bf16`` on a device without native bf16 prints a one-line warning with the measured slowdown.
    """
    if precision not in PRECISION_CHOICES:
        raise MotioncompError(f"unknown precision '{precision}' (valid: {', '.join(PRECISION_CHOICES)})")
    if precision == "fp32":
        return "fp32"
    from motioncomp.runtime.device import resolve_device

    dev = resolve_device(str(device))
    key = str(dev) if dev.type != "cuda" or dev.index is not None else "cuda:0"
    native = native_bf16(dev)
    if precision == "auto":
        return "bf16" if native and bf16_slowdown(key) * MIN_SPEEDUP <= 1.0 else "fp32"
    if not native:
        what = f"CPU (torch reports {cpu_capability()})" if dev.type == "cpu" else str(dev)
        warn(f"--precision bf16 on a {what} without native bf16: a bf16 layer took "
             f"{bf16_slowdown(key):.1f}x the fp32 time here; --precision auto (fp32 here) is faster")
    return "bf16"

"""``explore``: the interactive composition explorer in the browser."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Optional

import tyro


def explore(
    runs: Annotated[list[Path], tyro.conf.arg(metavar="RUN_DIR"), tyro.conf.Positional],
    port: int = 8080,
    host: str = "127.0.0.1",
    device: str = "cpu",
    out: Path = Path("composed.npz"),
    threads: Optional[int] = 1,
    precision: Literal["auto", "fp32", "bf16"] = "auto",
) -> None:
    """Compose policies by hand in a local web app: weight sliders, sampler, start states, the FR3 in 3-D.

    Open the printed address in a browser. Save writes the shown samples and prints the exact
    `motioncomp compose` command that reproduces them.

    Args:
        runs: One or more run directories written by `motioncomp train`.
        port: Port to serve on (an error if it is in use).
        host: Address to bind; the default serves this machine only.
        device: Torch device for sampling (cpu, cuda, mps).
        out: Default file name in the Save box.
        threads: Torch CPU threads for sampling (one request is small; more threads only help on an idle many-core machine).
        precision: Network precision: auto (bf16 only where it is native and faster, else fp32), fp32 or bf16.
    """
    from motioncomp.explore.server import serve

    serve(runs, host=host, port=port, device=device, out=out, threads=threads, precision=precision)


COMMANDS = {"explore": explore}

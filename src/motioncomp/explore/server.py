"""Start the explorer: check the address, load the policies, serve the viser page until interrupted."""

from __future__ import annotations

import contextlib
import io
import socket
import sys
import time
from pathlib import Path

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.values import check_threads

DEFAULT_HOST = "127.0.0.1"  # local only unless asked otherwise
DEFAULT_PORT = 8080


def check_port(host: str, port: int) -> None:
    """One-line error unless ``host:port`` can be bound now (viser would silently move to the next port)."""
    if not 0 < port < 65536:
        raise MotioncompError(f"--port must be in 1..65535, got {port}")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as e:
        raise MotioncompError(f"cannot resolve --host '{host}': {e.strerror}") from None
    family, _, _, _, addr = infos[0]
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as asyncio's server does
        try:
            s.bind(addr)
        except OSError as e:
            raise MotioncompError(f"cannot serve on {host}:{port}: {e.strerror or e} (is the port in use?)") from None


def start_explorer(runs: list[Path], host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, device: str = "cpu",
                   out: Path = Path("composed.npz")):
    """Load the policies, start the viser server and the app, and wait for the first samples; returns (server, app)."""
    import viser

    from motioncomp.explore.app import ExplorerApp
    from motioncomp.explore.engine import Engine

    check_port(host, port)
    engine = Engine(runs, device)
    with contextlib.redirect_stdout(io.StringIO()):  # viser prints its own address box; we print one line
        server = viser.ViserServer(host=host, port=port, label="motioncomp explore", verbose=False)
    if server.get_port() != port:  # lost a race for the port: viser took another one
        server.stop()
        raise MotioncompError(f"cannot serve on {host}:{port}: the port was taken while starting")
    app = ExplorerApp(server, engine, out)
    app.submit()
    app.worker.wait_idle()
    return server, app


def serve(runs: list[Path], host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, device: str = "cpu",
          out: Path = Path("composed.npz"), threads: int | None = 1) -> None:
    """``motioncomp explore``: serve the explorer at http://host:port until Ctrl-C (``threads``: torch CPU threads, None: torch's)."""
    if threads is not None:
        import torch

        check_threads(threads)
        torch.set_num_threads(threads)
    server, app = start_explorer(runs, host, port, device, out)
    if app.error:
        print(f"motioncomp explore: warning: the first composition failed: {app.error}", file=sys.stderr)
    print(f"motioncomp explore: serving http://{host}:{port} ({', '.join(app.engine.names)}); Ctrl-C stops",
          flush=True)
    try:
        while True:
            time.sleep(3600)
    finally:
        app.close()
        server.stop()

"""Start the explorer: check the address, load the policies, serve the viser page until interrupted."""

from __future__ import annotations

import contextlib
import io
import socket
import sys
import time
from pathlib import Path
from typing import Sequence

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


def check_weights(runs: Sequence[Path], weights: Sequence[float] | None) -> None:
    """One-line errors unless ``weights`` (when given) has one value per run inside the sliders' range."""
    if weights is None:
        return
    from motioncomp.explore.app import WEIGHT_RANGE

    if len(weights) != len(runs):
        raise MotioncompError(f"--weights has {len(weights)} values for {len(runs)} runs; give one per run")
    lo, hi = WEIGHT_RANGE
    bad = [w for w in weights if not lo <= w <= hi]
    if bad:
        raise MotioncompError(f"--weights must lie in [{lo:g}, {hi:g}] (the sliders' range), got {bad[0]:g}")


def check_save_dir(save_dir: Path, out: Path | None = None) -> Path:
    """``--save-dir`` must be an existing directory (Save writes only under it), and ``--out``, the Save box's
    default name, one that Save accepts (a *.npz name relative to it, not leaving it)."""
    from motioncomp.explore.saving import save_target

    if not Path(save_dir).is_dir():
        raise MotioncompError(f"--save-dir {save_dir} is not an existing directory")
    if out is not None:
        try:
            save_target(save_dir, str(out))
        except MotioncompError as e:
            raise MotioncompError(f"--out {out}: {str(e).removeprefix('save: ')} (--save-dir {save_dir})") from None
    return Path(save_dir)


def start_explorer(runs: list[Path], host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, device: str = "cpu",
                   out: Path = Path("composed.npz"), weights: Sequence[float] | None = None,
                   save_dir: Path = Path("."), precision: str = "auto", constraints=None):
    """Load the policies, start the viser server (refusing cross-origin websockets) and the app (its weight
    sliders at ``weights``, default 1 each), and wait for the first samples; returns (server, app). Save writes
    only under ``save_dir``; ``precision`` is the networks' (:func:`motioncomp.runtime.precision.resolve_precision`);
    ``constraints`` (a :class:`~motioncomp.commands.scenes.ConstraintRequest`): the scene and goal to compose with,
    its obstacles draggable."""
    import viser

    from motioncomp.explore.app import ExplorerApp
    from motioncomp.explore.engine import Engine
    from motioncomp.explore.origins import checking_origins, is_loopback

    check_port(host, port)
    check_save_dir(save_dir)
    engine = Engine(runs, device, precision)
    # viser prints its own address box; we print one line
    with contextlib.redirect_stdout(io.StringIO()), checking_origins(is_loopback(host)):
        server = viser.ViserServer(host=host, port=port, label="motioncomp explore", verbose=False)
    if server.get_port() != port:  # lost a race for the port: viser took another one
        server.stop()
        raise MotioncompError(f"cannot serve on {host}:{port}: the port was taken while starting")
    app = ExplorerApp(server, engine, out, save_dir, constraints)
    for slider, w in zip(app.weights, weights or ()):
        slider.value = float(w)
    app.submit()
    app.worker.wait_idle()
    return server, app


def set_threads(threads: int | None) -> None:
    """Torch's CPU threads for sampling (None leaves torch's default); one-line error unless > 0."""
    if threads is not None:
        import torch

        check_threads(threads)
        torch.set_num_threads(threads)


def serve(runs: list[Path], host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, device: str = "cpu",
          out: Path = Path("composed.npz"), threads: int | None = 1, weights: Sequence[float] | None = None,
          save_dir: Path = Path("."), precision: str = "auto", constraints=None) -> None:
    """``motioncomp explore``: serve the explorer at http://host:port until Ctrl-C (``threads``: torch CPU threads,
    None: torch's; ``weights``: the sliders' start, checked by :func:`check_weights`; ``precision``: the
    networks'; ``constraints``: as :func:`start_explorer`'s); warns when ``host`` is reachable from other machines."""
    from motioncomp.explore.origins import warning_for_host

    check_weights(runs, weights)
    check_save_dir(save_dir, out)
    if (warning := warning_for_host(host)) is not None:
        print(f"motioncomp explore: warning: {warning}", file=sys.stderr)
    set_threads(threads)
    server, app = start_explorer(runs, host, port, device, out, weights, save_dir, precision, constraints)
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

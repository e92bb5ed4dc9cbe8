"""Refuse cross-origin websocket handshakes to the explorer, and say what a non-loopback address exposes.

A browser lets any web page open a websocket to ``ws://127.0.0.1:PORT``; only the handshake's
``Origin`` header tells the explorer's own page (served by viser from the same address) apart
from another site's. viser's ``ViserServer`` has no option for this (it calls
``websockets.asyncio.server.serve`` without ``origins`` and exposes no handshake hook), so
:func:`checking_origins` wraps that call while the server starts and puts a check in front of
viser's own ``process_request``.
"""

from __future__ import annotations

import contextlib
import ipaddress
from http import HTTPStatus
from typing import Iterator
from urllib.parse import urlsplit

LOOPBACK_NAMES = ("localhost",)


def is_loopback(host: str) -> bool:
    """Whether ``host`` (a name or address to bind) serves this machine only."""
    if host.lower() in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def origin_allowed(origin: str | None, host_header: str | None, loopback: bool) -> bool:
    """Whether a websocket handshake with these headers comes from the explorer's own page (or no browser).

    No ``Origin``: not a web page (a script on a machine that may connect anyway), allowed. Else the
    origin must be the address the request was sent to (same origin), and on a loopback server that
    address must be a loopback one, so a page that rebinds its own domain name to 127.0.0.1 is refused.
    """
    if origin is None:
        return True
    if not host_header:
        return False
    netloc = urlsplit(origin).netloc
    if netloc.lower() != host_header.lower():
        return False
    return not loopback or is_loopback(urlsplit(f"//{host_header}").hostname or "")


def warning_for_host(host: str) -> str | None:
    """The warning ``explore --host`` prints for an address other machines can reach; None for loopback."""
    if is_loopback(host):
        return None
    return (f"--host {host} serves the explorer to other machines: anyone who can reach it can run "
            "compositions on this machine and, with Save, write and replace .npz files in --save-dir as this "
            "user; there is no password. Use it only on a network you trust")


@contextlib.contextmanager
def checking_origins(loopback: bool) -> Iterator[None]:
    """While the block starts a ``viser.ViserServer``, its websocket handshakes are checked by :func:`origin_allowed`
    (a refused one gets HTTP 403)."""
    import websockets.asyncio.server as ws

    real = ws.serve

    def serve(*args, process_request=None, **kwargs):
        def check(connection, request):
            headers = request.headers
            if headers.get("Upgrade", "").lower() == "websocket" and not origin_allowed(
                    headers.get("Origin"), headers.get("Host"), loopback):
                return connection.respond(HTTPStatus.FORBIDDEN, "cross-origin websocket refused\n")
            return process_request(connection, request) if process_request is not None else None

        return real(*args, process_request=check, **kwargs)

    ws.serve = serve
    try:
        yield
    finally:
        ws.serve = real

"""A PNG of the explorer's page in headless Chromium (the README's docs/explore.png), and the browser's latency.

Playwright's Python package drives the system Chromium through ``executable_path`` (no browser is
downloaded); software WebGL (SwiftShader) draws the scene, so no GPU is needed.
"""

from __future__ import annotations

import os
import re
import shutil
import socket
import time
from pathlib import Path
from typing import Sequence

from motioncomp.commands.outputs import check_out
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_write_bytes

CHROMIUM_ARGS = ("--headless", "--no-sandbox", "--enable-unsafe-swiftshader")
DIGEST = re.compile(r"paths digest: ([0-9a-f]{12})")
VIEWPORT = {"width": 1280, "height": 800}


def find_chromium() -> str | None:
    """The Chromium to drive: ``$MOTIONCOMP_CHROMIUM``, else ``chromium`` or ``chromium-browser`` on PATH, else None."""
    return os.environ.get("MOTIONCOMP_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def check_screenshot(runs: Sequence[Path], out: Path, weights: Sequence[float] | None, overwrite: bool = False,
                     sample: int = 0) -> None:
    """One-line errors for a screenshot request: ``out`` a new .png (or an existing one with ``overwrite``), the
    ``weights`` as :func:`~motioncomp.explore.server.check_weights` wants them, ``sample`` >= 0."""
    from motioncomp.explore.server import check_weights

    if Path(out).suffix.lower() != ".png":
        raise MotioncompError(f"--screenshot {out}: the screenshot is a PNG, name the file *.png")
    check_out(out, "PNG figure", overwrite, flag="--screenshot")
    if sample < 0:
        raise MotioncompError(f"the played sample must be >= 0, got {sample}")
    check_weights(runs, weights)


def paths_digest(page) -> str:
    """The digest of the drawn paths that the page's status line shows."""
    return DIGEST.search(page.get_by_text("paths digest:").inner_text()).group(1)


def browser_latency(page, moves: int) -> list[float]:
    """Seconds from an arrow-key nudge of the first weight slider to a new paths digest on the page, per move."""
    thumb = page.get_by_role("slider").first
    times = []
    for i in range(moves):
        before = paths_digest(page)
        thumb.focus()
        t0 = time.perf_counter()
        page.keyboard.press("ArrowLeft" if i % 2 else "ArrowRight")
        page.wait_for_function("d => !document.body.innerText.includes('paths digest: ' + d)", arg=before,
                               timeout=60_000, polling=20)
        times.append(time.perf_counter() - t0)
    return times


def _browser(playwright):
    chromium = find_chromium()
    if chromium is None:
        raise MotioncompError("no Chromium found (Debian: apt-get install chromium; or set MOTIONCOMP_CHROMIUM)")
    return playwright.chromium.launch(executable_path=chromium, args=list(CHROMIUM_ARGS))


def page_png(url: str, settle_s: float = 8.0, latency_moves: int = 0) -> tuple[bytes, list[float]]:
    """A PNG of the explorer page at ``url`` once its paths are drawn (after ``settle_s`` for the software renderer),
    and the :func:`browser_latency` of ``latency_moves`` slider nudges made first."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        raise MotioncompError("the screenshot needs Playwright's Python package (pip install playwright)") from None
    with sync_playwright() as p:
        browser = _browser(p)
        try:
            page = browser.new_page(viewport=VIEWPORT)
            page.goto(url)
            page.get_by_text("paths digest:").wait_for(timeout=60_000)
            times = browser_latency(page, latency_moves) if latency_moves else []
            close = page.locator(".mantine-Notification-closeButton")  # viser's "software WebGL" notice
            if close.count():
                close.first.click()
            page.wait_for_timeout(settle_s * 1000)
            return page.screenshot(), times
        finally:
            browser.close()


def explore_screenshot(runs: Sequence[Path], out: Path, weights: Sequence[float] | None = None, sample: int = 0,
                       play: bool = True, settle_s: float = 8.0, latency_moves: int = 0, device: str = "cpu",
                       threads: int | None = 1, overwrite: bool = False, constraints=None) -> dict:
    """Start the explorer on ``runs`` on a free local port, set its ``weights``, and write a PNG of the page to ``out``.

    ``constraints`` (a :class:`~motioncomp.commands.scenes.ConstraintRequest`): the scene and goal the page
    composes with and draws, as ``explore --scene`` serves them.
    ``sample`` is the composed sample the arm plays (``play=False`` keeps it still). With
    ``latency_moves`` the first weight slider is nudged that many times first (:func:`browser_latency`).
    ``threads``: torch's CPU threads for sampling. An existing ``out`` is replaced only with ``overwrite``. Returns ``out``, the per-move latencies
    and the server's sampling time of the last request.
    """
    from motioncomp.explore.server import set_threads, start_explorer

    check_screenshot(runs, out, weights, overwrite, sample)
    set_threads(threads)
    port = free_port()
    server, app = start_explorer(list(runs), port=port, device=device, weights=weights, constraints=constraints)
    try:
        app.selected.value = sample
        app.playing.value = play
        app.worker.wait_idle()
        png, times = page_png(f"http://127.0.0.1:{port}", settle_s, latency_moves)
    finally:
        app.close()
        server.stop()
    atomic_write_bytes(out, png)
    return {"out": str(out), "latency_s": times, "server_s": app.result.seconds if app.result else None}

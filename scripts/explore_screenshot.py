"""Screenshot of ``motioncomp explore`` in headless Chromium (the README's docs/explore.png).

    python scripts/explore_screenshot.py RUN_DIR [RUN_DIR ...] --out docs/explore.png [--weights 0.5,0.5]
        [--latency-moves 7]

Starts the explorer in this process on a free port, sets the weights, opens the page in the
system Chromium through Playwright, closes viser's software-WebGL notice, waits for the meshes
and writes the PNG. With ``--latency-moves K`` it first nudges the first weight slider K times
with the arrow key and prints the median time until the page shows the new paths' digest.
"""

from __future__ import annotations

import argparse
import re
import shutil
import socket
import statistics
import time
from pathlib import Path

from playwright.sync_api import sync_playwright

from motioncomp.explore.server import start_explorer


def browser_latency(page, moves: int) -> list[float]:
    """Seconds from an arrow-key nudge of the first weight slider to a new paths digest on the page, per move."""
    status = page.get_by_text("paths digest:")
    digest = lambda: re.search(r"paths digest: ([0-9a-f]{12})", status.inner_text()).group(1)  # noqa: E731
    thumb = page.get_by_role("slider").first
    times = []
    for i in range(moves):
        before = digest()
        thumb.focus()
        t0 = time.perf_counter()
        page.keyboard.press("ArrowLeft" if i % 2 else "ArrowRight")
        page.wait_for_function("d => !document.body.innerText.includes('paths digest: ' + d)", arg=before,
                               timeout=60_000, polling=20)
        times.append(time.perf_counter() - t0)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--out", type=Path, default=Path("docs/explore.png"))
    parser.add_argument("--weights", default=None, help="comma-separated initial weights")
    parser.add_argument("--sample", type=int, default=0, help="the composed sample the arm plays")
    parser.add_argument("--latency-moves", type=int, default=0, help="measure this many slider nudges first")
    parser.add_argument("--no-play", action="store_true", help="keep the arm still (less rendering work)")
    parser.add_argument("--settle", type=float, default=8.0, help="seconds to let the software renderer draw")
    args = parser.parse_args()
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    server, app = start_explorer(args.runs, port=port)
    try:
        if args.weights:
            for slider, w in zip(app.weights, args.weights.split(",")):
                slider.value = float(w)
        app.selected.value = args.sample
        app.playing.value = not args.no_play
        app.worker.wait_idle()
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=shutil.which("chromium"),
                                        args=["--headless", "--no-sandbox", "--enable-unsafe-swiftshader"])
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.goto(f"http://127.0.0.1:{port}")
            page.get_by_text("paths digest:").wait_for(timeout=60_000)
            if args.latency_moves:
                times = browser_latency(page, args.latency_moves)
                print(f"browser latency: median {statistics.median(times):.2f} s over {len(times)} moves "
                      f"(min {min(times):.2f}, max {max(times):.2f}); server-side sampling of the last: "
                      f"{app.result.seconds:.2f} s")
            close = page.locator(".mantine-Notification-closeButton")
            if close.count():
                close.first.click()
            page.wait_for_timeout(args.settle * 1000)
            args.out.parent.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(args.out))
            browser.close()
    finally:
        app.close()
        server.stop()
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

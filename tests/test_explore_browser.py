"""``motioncomp explore`` in a real headless Chromium: load the page, drag a weight slider, see the paths change,
add a goal (its green marker drawn, "on task n/n" in the status).

Skipped when Chromium or Playwright's Python package is missing (``.ci/run`` installs both).
Playwright drives the system Chromium through ``executable_path``; no browser is downloaded.
The README's ``docs/explore.png`` comes from ``motioncomp explore RUN... --screenshot docs/explore.png``
(:func:`motioncomp.explore.screenshot.explore_screenshot`), tested here too.
"""

import os
import re
import queue
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from explore_runs import tiny_runs  # noqa: F401 (fixture)
from motioncomp.explore.screenshot import CHROMIUM_ARGS, find_chromium, free_port, paths_digest

CHROMIUM = find_chromium()

try:
    from playwright import sync_api
except ImportError:
    sync_api = None
needs_browser = pytest.mark.skipif(CHROMIUM is None or sync_api is None,
                                   reason="no Chromium installed (Debian: apt-get install chromium) or no Playwright")


@pytest.fixture(scope="module")
def explorer(tiny_runs):  # noqa: F811
    """``motioncomp explore`` on the two tiny runs in a subprocess; yields its URL once it serves."""
    import motioncomp

    port = free_port()
    env = dict(os.environ, PYTHONPATH=str(Path(motioncomp.__file__).resolve().parents[1]))
    proc = subprocess.Popen([sys.executable, "-m", "motioncomp.cli.main", "explore", *map(str, tiny_runs),
                             "--port", str(port)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    lines: queue.Queue = queue.Queue()
    threading.Thread(target=lambda: [lines.put(line) for line in proc.stdout], daemon=True).start()
    deadline, seen = time.monotonic() + 120, []
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            seen.append(lines.get(timeout=1))
        except queue.Empty:
            continue
        if "serving http://" in seen[-1]:
            break
    else:
        proc.kill()
        pytest.fail(f"explore did not start: {''.join(seen)}")
    yield f"http://127.0.0.1:{port}"
    proc.terminate()
    proc.wait(timeout=10)


def _drag_first_weight(page, fraction: float) -> None:
    """Drag the first weight slider's thumb with the mouse, quickly, to ``fraction`` of its track."""
    thumb = page.get_by_role("slider").first
    assert thumb.get_attribute("aria-valuemin") == "-1" and thumb.get_attribute("aria-valuemax") == "2"
    box = thumb.bounding_box()
    track = page.locator(".mantine-Slider-root").first.bounding_box()
    y = box["y"] + box["height"] / 2
    page.mouse.move(box["x"] + box["width"] / 2, y)
    page.mouse.down()
    for f in np.linspace(0.62, fraction, 6):  # several superseded values on the way
        page.mouse.move(track["x"] + f * track["width"], y)
    page.mouse.up()


def _drag_until_it_moves(page, fraction: float, value: str | None, tries: int = 3) -> None:
    """Drag the first weight slider until its value leaves ``value``: a drag made while the page is still attaching
    its handlers is lost (seen once in a CI run), and the redraw is what the test is about, not that first input."""
    slider = page.get_by_role("slider").first
    for _ in range(tries):
        _drag_first_weight(page, fraction)
        deadline = time.monotonic() + 3.0
        while time.monotonic() < deadline:
            if slider.get_attribute("aria-valuenow") != value:
                return
            page.wait_for_timeout(100)
    raise AssertionError(f"the slider stayed at {value} after {tries} drags")


def _green(png: bytes) -> int:
    """Pixels of the goal marker's green (its ball and its gizmo's y arrow), far greener than the faded parents."""
    import imageio.v3 as iio

    img = iio.imread(png)[:, :, :3].astype(int)
    img = img[:, : int(img.shape[1] * 0.7)]  # left of the control panel
    return int(((img[..., 1] - img[..., 0] > 80) & (img[..., 1] - img[..., 2] > 60)).sum())


def _non_white(png: bytes) -> float:
    import imageio.v3 as iio

    img = iio.imread(png)[:, :, :3]
    scene = img[:, : int(img.shape[1] * 0.7)]  # left of the control panel
    return float((scene.min(axis=2) < 200).mean())


def test_the_page_the_browser_loads_carries_the_whole_client(tiny_runs, tmp_path):  # noqa: F811
    """No browser needed: ``/`` serves viser's web client with its code inline and nothing fetched from elsewhere,
    so the browser test (and a user offline) gets a working page."""
    import urllib.request

    from motioncomp.explore.server import start_explorer

    port = free_port()
    server, app = start_explorer(tiny_runs, port=port, out=tmp_path / "c.npz")
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=30) as r:
            status, kind, page = r.status, r.headers.get("Content-Type", ""), r.read().decode()
    finally:
        app.close()
        server.stop()
    assert status == 200 and kind.startswith("text/html") and page.lstrip().lower().startswith("<!doctype html>")
    assert "<script" in page and len(page) > 100_000  # the client's bundle itself, not a loader
    assert not re.search(r"""(?:src|href)=["']?(?:https?:)?//""", page)  # no CDN, no remote asset


@pytest.mark.browser
@pytest.mark.slow
@needs_browser
def test_dragging_a_weight_slider_redraws_the_paths_without_console_errors(explorer, tmp_path):
    errors: list[str] = []
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=list(CHROMIUM_ARGS))
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(explorer)
            page.get_by_text("paths digest:").wait_for(timeout=30_000)
            page.locator("canvas").first.wait_for(timeout=30_000)
            before = paths_digest(page)
            value = page.get_by_role("slider").first.get_attribute("aria-valuenow")
            _drag_until_it_moves(page, 0.3, value)
            t0 = time.perf_counter()
            sync_api.expect(page.get_by_text("paths digest:")).not_to_contain_text(before, timeout=30_000)
            seconds = time.perf_counter() - t0
            assert page.get_by_role("slider").first.get_attribute("aria-valuenow") != value
            after = paths_digest(page)
            assert after != before
            close = page.locator(".mantine-Notification-closeButton")  # viser's "software WebGL" notice
            if close.count():
                close.first.click()
            page.wait_for_timeout(2500)  # let the software renderer draw the meshes
            png = page.screenshot(path=str(tmp_path / "explore.png"))
            assert _non_white(png) > 0.01, "the 3-D view looks empty"
            page.get_by_role("button", name="add goal").click()  # at the samples' median end: all end on it
            sync_api.expect(page.get_by_text("on task")).to_contain_text("on task 16/16", timeout=60_000)
            page.wait_for_timeout(1500)
            goal = page.screenshot(path=str(tmp_path / "goal.png"))
            assert _green(goal) > _green(png) + 100, ("no goal marker drawn", _green(goal), _green(png))
        finally:
            browser.close()
    assert not errors, errors
    print(f"browser: new paths on screen {seconds:.2f} s after the drag ended; screenshot {tmp_path / 'explore.png'}")


@pytest.mark.slow
@pytest.mark.browser
@needs_browser
def test_explore_screenshot_writes_the_page_with_the_weights_given_and_times_slider_moves(tiny_runs, tmp_path):  # noqa: F811
    from motioncomp.explore.screenshot import explore_screenshot

    out = tmp_path / "explore.png"
    r = explore_screenshot(tiny_runs, out, weights=(0.5, 0.5), settle_s=2.0, latency_moves=2)
    png = out.read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and _non_white(png) > 0.01, "the 3-D view looks empty"
    assert r["out"] == str(out) and len(r["latency_s"]) == 2 and all(t > 0 for t in r["latency_s"])


@pytest.mark.browser
@pytest.mark.slow
@needs_browser
def test_an_obstacle_dropped_into_the_paths_is_avoided_and_the_scene_saved(tiny_runs, tmp_path):  # noqa: F811
    """The gizmo's drag is driven server-side (a mouse drag of a gizmo's arrow in headless Chromium's software
    WebGL is not reliable): its pose is set and its release event handled as viser hands it over. The browser shows
    the resampled paths and the clearance line; the "Save scene" button is clicked in the page."""
    from types import SimpleNamespace

    from test_explore_scene import FAR, WEIGHTS, in_the_way

    from motioncomp.commands.scenes import ConstraintRequest
    from motioncomp.explore.engine import clearance_of
    from motioncomp.explore.server import start_explorer
    from motioncomp.scene import Scene, Sphere, load_scene

    port, errors = free_port(), []
    server, app = start_explorer(tiny_runs, port=port, weights=WEIGHTS, save_dir=tmp_path,
                                 constraints=ConstraintRequest(Scene((Sphere(FAR, 0.02),)), None, 1.0))
    try:
        target = in_the_way(app.engine)
        with sync_api.sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=list(CHROMIUM_ARGS))
            try:
                page = browser.new_page(viewport={"width": 1280, "height": 800})
                page.on("pageerror", lambda e: errors.append(str(e)))
                page.goto(f"http://127.0.0.1:{port}")
                page.get_by_text("clear of the obstacles:").wait_for(timeout=30_000)
                before = paths_digest(page)
                app.scene_view.controls[0].position = target
                app.scene_view.on_gizmo(0, SimpleNamespace(phase="end"))
                sync_api.expect(page.get_by_text("paths digest:")).not_to_contain_text(before, timeout=60_000)
                assert app.worker.wait_idle(60)
                req = app.result.request
                sync_api.expect(page.get_by_text("clear of the obstacles:")).to_contain_text(f"{req.n}/{req.n}")
                assert paths_digest(page) == app.result.digest
                page.get_by_role("button", name="Save scene").click()
                page.get_by_text("Saved the scene to").wait_for(timeout=30_000)
            finally:
                browser.close()
        free = app.engine.compose(replace(req, constraints=None)).composed.q
        assert (clearance_of(req.constraints, free) < 0).all() and (app.result.clearance > 0).all()
        saved = load_scene(tmp_path / "scene.json")
        assert saved.obstacles[0].center == pytest.approx(target) and saved == req.constraints.scene
    finally:
        app.close()
        server.stop()
    assert not errors, errors

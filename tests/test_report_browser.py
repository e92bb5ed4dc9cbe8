"""The report as a person sees it: headless Chromium opens report.html; the scoreboard fills the first screen.

Skipped when no Chromium is installed (Debian package ``chromium``; ``.ci/run`` installs it).
"""

import shutil
import subprocess

import numpy as np
import pytest

from motioncomp.study.report import write_report
from test_report import make_results

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
needs_chromium = pytest.mark.skipif(CHROMIUM is None,
                                    reason="no Chromium on PATH (apt-get install chromium; .ci/run does)")
# The verdict badges' colours (report_html.STYLE): green, red, amber.
BADGES = {"reproduced": (0x1A, 0x7F, 0x37), "did not reproduce": (0xCF, 0x22, 0x2E), "inconclusive": (0xBF, 0x87, 0x00)}


def _chromium(*args: str) -> subprocess.CompletedProcess:
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=180)


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    results = make_results()
    results["experiments"]["table1"]["claims"] *= 8  # a scoreboard taller than one screen
    write_report(results, out)
    return out / "report.html"


def test_the_badge_colours_looked_for_are_the_stylesheets(page):
    """The screenshot test counts pixels of these colours: each verdict's badge class in the page has that colour."""
    import re

    from motioncomp.study.report import VERDICTS

    html = page.read_text()
    for verdict, css, _ in VERDICTS.values():
        hex_colour = re.search(rf"\.{css}\{{background:#([0-9a-f]{{6}})\}}", html).group(1)
        assert tuple(bytes.fromhex(hex_colour)) == BADGES[verdict], verdict
        assert f"class='badge {css}'" in html  # the page draws that badge


@pytest.mark.browser
@pytest.mark.slow
@needs_chromium
def test_dom_puts_the_scoreboard_first(page):
    dom = _chromium("--dump-dom", page.as_uri()).stdout
    assert "<body>" in dom
    body = dom[dom.index("<body>"):]
    first_section = body.index("<section")
    assert body.index('id="scoreboard"') == first_section + len("<section ")
    assert body.index('id="scoreboard"') < body.index('id="exp-table1"')


@pytest.mark.browser
@pytest.mark.slow
@needs_chromium
def test_first_screen_shows_the_scoreboard(page, tmp_path):
    from PIL import Image

    shot = tmp_path / "report.png"
    _chromium(f"--screenshot={shot}", "--window-size=1280,900", page.as_uri())
    assert shot.is_file() and shot.stat().st_size > 0
    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    assert img.shape == (900, 1280, 3)
    assert img.std() > 20  # not a blank page
    for verdict, rgb in BADGES.items():
        hits = (np.abs(img - np.array(rgb)).max(-1) <= 12).sum()
        assert hits > 200, f"no '{verdict}' badge in the first screen ({hits} pixels of its colour)"

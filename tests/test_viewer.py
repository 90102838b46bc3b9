"""results/traces.rrd in a real browser: rerun's web viewer in headless Chromium (``make test-viewer``).

Not part of ``make test`` (marker ``viewer``): it needs Debian's chromium,
tesseract and the ``viewer`` extra (playwright, driving the system browser),
which ``make test-viewer`` installs. The recording is served by
pipeline.tools.view on 127.0.0.1 and every request to another address is refused,
so the page sees this machine only. The viewer draws on a canvas, so the
checks read the screenshots: the plots filled (the DF model's colour
drawn, the picture steady), the paper's panel titles there (OCR), no error
in the page. Screenshots go to paper_figs/viewer/.
"""

import os
import re
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO

from pipeline.model.params import load
from pipeline.stages.recording import COLOURS, FAMILY_COLOURS, panel_title
from pipeline.tools import view

pytestmark = pytest.mark.viewer

RRD = Path(os.environ.get("VIEWER_RRD", REPO / "results" / "traces.rrd"))
SHOTS = Path(os.environ.get("VIEWER_SHOTS", REPO / "paper_figs" / "viewer"))
PARAMS = Path(os.environ.get("VIEWER_PARAMS", REPO / "params" / "paper.toml"))
LOAD_LIMIT_S = 420  # the whole wait for the data, bounded
POLL_S = 5
VIEWPORT = {"width": 1920, "height": 1200}
LOCAL = ("http://127.0.0.1", "ws://127.0.0.1", "data:", "blob:")


def _pixels(png):
    import matplotlib.image as mpimg

    return (mpimg.imread(png)[..., :3] * 255).round().astype(int)


def colour_count(png, rgba):
    """Pixels within a small distance of colour ``rgba`` (0xRRGGBBAA)."""
    rgb = np.array([(rgba >> 24) & 255, (rgba >> 16) & 255, (rgba >> 8) & 255])
    return int(np.count_nonzero(np.abs(_pixels(png) - rgb).max(axis=-1) <= 24))


def ocr(png):
    """Tesseract's reading of a screenshot, one string, spaces collapsed."""
    out = subprocess.run(
        ["tesseract", str(png), "-", "--psm", "11"], capture_output=True, text=True, timeout=120, check=True
    ).stdout
    return re.sub(r"\s+", " ", out)


def squeeze(text):
    """Text without spaces and quotes, and with the characters OCR confuses folded, to compare titles."""
    return re.sub(r"[\s'’`]+", "", text).replace("±", "+-").replace("l", "1").replace("I", "1")


def shows(text, title, at_least=0.9):
    """Whether OCR'd ``text`` holds ``title``, allowing a misread character or two.

    The best match of the squeezed title against every window of the squeezed
    text of the same length, by difflib's ratio.
    """
    from difflib import SequenceMatcher

    seen, want = squeeze(text), squeeze(title)
    best = max(
        (
            SequenceMatcher(None, want, seen[i : i + len(want)]).ratio()
            for i in range(max(1, len(seen) - len(want) + 1))
        ),
        default=0.0,
    )
    return best >= at_least


@pytest.fixture(scope="module")
def served():
    if not RRD.is_file():
        pytest.fail(f"no recording at {RRD}: make test-viewer builds it first")
    rerun = view.rerun_executable()
    ports = [_free_port(), _free_port()]
    proc, why = view.serve_web(rerun, RRD, view.LOCALHOST, *ports)
    assert proc is not None, why
    yield view.web_url(*ports)
    view.stop(proc)


def _free_port():
    import socket

    with socket.socket() as s:
        s.bind((view.LOCALHOST, 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def page_loaded(served):
    """(screenshot of the loaded page, seconds until the plots were filled and steady, console errors)."""
    from playwright.sync_api import sync_playwright

    SHOTS.mkdir(parents=True, exist_ok=True)
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    assert chromium, "Debian's chromium is not installed (make test-viewer installs it)"
    errors = []
    with sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=chromium,
            headless=True,
            args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"],
        )
        page = browser.new_page(viewport=VIEWPORT)
        page.route("**/*", lambda route: route.continue_() if route.request.url.startswith(LOCAL) else route.abort())
        page.on(
            "console",
            lambda m: (
                errors.append(m.text)
                if m.type == "error" and "net::ERR_FAILED" not in m.text and "Failed to fetch" not in m.text
                else None
            ),
        )
        page.on("pageerror", lambda e: errors.append(str(e)))
        start = time.monotonic()
        page.goto(served)
        shot, previous, loaded_s = SHOTS / "traces.png", None, None
        while time.monotonic() - start < LOAD_LIMIT_S:
            time.sleep(POLL_S)
            page.screenshot(path=shot, timeout=LOAD_LIMIT_S * 1000)
            data = shot.read_bytes()
            if colour_count(shot, COLOURS["describing_function"]) > 2000 and data == previous:
                loaded_s = time.monotonic() - start - POLL_S  # steady since the previous screenshot
                break
            previous = data
        assert loaded_s is not None, f"the plots were not filled and steady within {LOAD_LIMIT_S} s"
        print(f"recording {RRD} ({RRD.stat().st_size / 1e6:.0f} MB) loaded in {loaded_s:.0f} s")
        (SHOTS / "load_time.txt").write_text(
            f"{loaded_s:.0f} s to load {RRD.name} ({RRD.stat().st_size / 1e6:.0f} MB) in headless Chromium, software rendering\n"
        )
        text = ocr(shot)
        # the second tab: the stepped sweeps, found by its label and clicked
        box = _word_box(shot, "stepped")
        if box is not None:
            page.mouse.click(*box)
            time.sleep(2 * POLL_S)
            page.screenshot(path=SHOTS / "stepped_sweeps.png", timeout=LOAD_LIMIT_S * 1000)
        # the third: the steady-state branches in 3D
        box = _word_box(shot, "steady")
        if box is not None:
            page.mouse.click(*box)
            time.sleep(2 * POLL_S)
            page.screenshot(path=SHOTS / "steady_states.png", timeout=LOAD_LIMIT_S * 1000)
        browser.close()
    return shot, text, loaded_s, errors


def _word_box(png, word):
    """Centre (x, y) in screenshot pixels of the first word ``word`` OCR finds in the top band, or None."""
    tsv = subprocess.run(
        ["tesseract", str(png), "-", "--psm", "11", "tsv"], capture_output=True, text=True, timeout=120, check=True
    ).stdout
    for row in tsv.splitlines()[1:]:
        cells = row.split("\t")
        if len(cells) == 12 and cells[11].strip().lower() == word and int(cells[7]) < 200:
            left, top, width, height = map(int, cells[6:10])
            return left + width / 2, top + height / 2
    return None


def test_the_page_is_not_blank(page_loaded):
    shot, _, _, _ = page_loaded
    pixels = _pixels(shot)
    assert pixels.std() > 20, "a blank page"
    assert colour_count(shot, COLOURS["physical"]) > 2000 and colour_count(shot, COLOURS["describing_function"]) > 2000


def test_the_papers_panel_titles_are_shown(page_loaded):
    _, text, _, _ = page_loaded
    exp = load(PARAMS).experiment
    for k, (a, f) in enumerate(exp.trace_cases_Nm_Hz):
        title = panel_title(k, a, f)
        assert shows(text, title), (title, text[:600])
    for tab in ("paper's traces", "stepped sweeps", "Table II"):
        assert shows(text, tab), (tab, text[:600])


def test_no_error_in_the_page(page_loaded):
    _, text, _, errors = page_loaded
    assert errors == []
    assert not re.search(r"panicked|error loading|failed to (load|open|decode)", text, re.I), text[:400]


def test_the_steady_states_tab_draws_the_branches(page_loaded):
    # the symmetric orbit's stable branches in their colour, in the 3D view of the third tab
    assert (SHOTS / "steady_states.png").exists(), "the steady states tab was not found on the screenshot"
    assert colour_count(SHOTS / "steady_states.png", FAMILY_COLOURS["symmetric"]) > 500


def test_the_stepped_sweeps_tab_opens(page_loaded):
    assert (SHOTS / "stepped_sweeps.png").exists(), "the stepped sweeps tab was not found on the screenshot"
    assert colour_count(SHOTS / "stepped_sweeps.png", COLOURS["physical"]) > 2000

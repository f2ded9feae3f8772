"""Every name the app shows is text, never Markdown or HTML (issue 28, finding 13).

Links, images and scripts are planted in a gait's name, an uploaded file's name, a robot's
name and description and the names of run folders; the served app is driven in headless
Chromium through the Gait and Robot pages, and the page must fetch nothing they point at
(a canary HTTP server on 127.0.0.1 counts every request), render no image or ``javascript:``
link from them, and show each name as the literal text it is.
"""

from __future__ import annotations

import http.server
import json
import threading
from pathlib import Path

import pytest

import hexlab
from hexlab.evolution import GAConfig
from hexlab.gait import gait_to_json
from hexlab.runs import Run

from conftest import _require_browser, serve_app
from test_app_browser import assert_offline, open_page, wait_idle

pytestmark = pytest.mark.browser
MARK = "xMARKx"  # in every planted URL: no request may carry it
ROBOT_TOML = (Path(hexlab.__file__).resolve().parent.parent / "data" / "robots" / "ch3r.toml").read_text()


class _Canary(http.server.BaseHTTPRequestHandler):
    hits: list[str] = []

    def do_GET(self):  # noqa: N802 -- http.server's name
        _Canary.hits.append(self.path)
        self.send_response(404)
        self.end_headers()

    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def canary():
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _Canary)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()
    server.server_close()


def planted(canary: str, what: str) -> str:
    """A name holding a Markdown image, a javascript: link and an HTML image, all pointing at the canary."""
    return f"![i]({canary}/{MARK}{what}.png) [j](javascript:alert({what!r})) <img src={canary}/{MARK}{what}h.png>"


#: A run folder's name (no '/'): a relative image and a javascript: link.
FOLDER = f"run ![i]({MARK}folder.png) [j](javascript:alert(1)) <b>bold"  # a name holds no /
JUNK = f"junk ![i]({MARK}junk.png)"


@pytest.fixture(scope="module")
def app_url(tmp_path_factory, canary):
    """The app served over a runs folder whose run folders have planted names (conftest's ``page`` opens it)."""
    _require_browser()
    runs = tmp_path_factory.mktemp("runs")
    Run.create(runs / FOLDER, config=GAConfig(population_size=8, generations=2), seed=1,
               command=["test"]).execute()
    (runs / JUNK).mkdir()
    (runs / JUNK / "manifest.json").write_text('{"format": "hexlab-run", "version": 2}')  # an unreadable record
    with serve_app(runs, tmp_path_factory.mktemp("server") / "streamlit.log") as url:
        yield url


def assert_inert(page, canary):
    page.wait_for_timeout(500)  # an image would be requested as soon as it is in the DOM
    assert not [u for u in page.requests_seen if MARK in u or u.startswith(canary)], page.requests_seen
    assert not _Canary.hits, _Canary.hits
    rendered = page.evaluate("""(mark) => ({
        images: Array.from(document.querySelectorAll('img')).map(i => i.getAttribute('src') || '')
                     .filter(s => s.includes(mark)),
        scripts: Array.from(document.querySelectorAll('a')).map(a => a.getAttribute('href') || '')
                      .filter(h => h.trim().toLowerCase().startsWith('javascript')),
        bold: Array.from(document.querySelectorAll('b')).filter(b => b.textContent === 'bold').length})""", MARK)
    assert rendered == {"images": [], "scripts": [], "bold": 0}, rendered
    assert_offline(page)


def test_planted_names_on_the_gait_and_robot_pages_are_text_and_fetch_nothing(page, canary, tmp_path):
    open_page(page, "gait")
    # the run list: a caption names the unreadable record, the select box lists the planted folder
    page.get_by_text("Skipped 1 unreadable run record").wait_for(timeout=15_000)
    assert "junk ![i](" in page.get_by_text("Skipped 1 unreadable run record").inner_text()
    page.get_by_role("button", name="Load from run").click()
    page.get_by_text("Loaded the best gait of run run ![i](").wait_for(timeout=15_000)
    wait_idle(page)
    assert_inert(page, canary)

    # a gait whose name plants links and images, uploaded under a planted file name
    gait = hexlab.Gait(hexlab.load_preset("wave").states, name=planted(canary, "gait"))
    doc = json.loads(gait_to_json(gait))
    uploader = page.locator('[data-testid="stFileUploaderDropzoneInput"]')
    uploader.set_input_files(files=[{"name": f"![f]({MARK}file.png) up.json", "mimeType": "application/json",
                                     "buffer": json.dumps(doc).encode()}])
    page.get_by_text(f"Loaded ![f]({MARK}file.png) up.json").wait_for(timeout=15_000)
    wait_idle(page)
    assert page.locator("h3", has_text=f"![i]({canary}/{MARK}gait.png)").count() == 1  # the literal name
    assert_inert(page, canary)

    # a robot whose name and description do the same
    open_page(page, "robot")
    toml = ROBOT_TOML.replace('name = "ch3r"', f'name = "![r]({MARK}r.png) [j](javascript:x)"').replace(
        'description = "', f'description = "<img src={canary}/{MARK}d.png> [d](javascript:y) ', 1)
    page.locator('[data-testid="stFileUploaderDropzoneInput"]').set_input_files(
        files=[{"name": "robot.toml", "mimeType": "application/toml", "buffer": toml.encode()}])
    page.get_by_text("every page now uses robot").wait_for(timeout=15_000)
    wait_idle(page)
    caption = page.get_by_text("Every page uses robot").inner_text()
    assert f"![r]({MARK}r.png) [j](javascript:x)" in caption and f"<img src={canary}/{MARK}d.png>" in caption
    assert_inert(page, canary)

"""Serve the app and drive it in Debian's headless Chromium (Playwright's sync API).

No Playwright-managed browser is used (never `playwright install`): Chromium is
launched from /usr/bin/chromium (override with HEXLAB_CHROMIUM). Without it the
browser tests are skipped with a plain message -- except under CI (CI=true),
where a missing browser is an error.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
APP = ROOT / "apps" / "hexlab_app.py"
IMAGES = ROOT / "docs" / "images"
CHROMIUM = os.environ.get("HEXLAB_CHROMIUM", "/usr/bin/chromium")
#: Flags that render plotly and meshcat's WebGL canvas headless (docs: /work/shared/ECOSYSTEM.md).
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
]
VIEWPORT = {"width": 1400, "height": 900}


def _under_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() in ("1", "true", "yes")


def _require_browser() -> None:
    missing = []
    if not (Path(CHROMIUM).is_file() and os.access(CHROMIUM, os.X_OK)):
        missing.append(f"Chromium not found at {CHROMIUM} (install Debian's `chromium` package)")
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        missing.append("the `playwright` Python package is not installed")
    if missing:
        message = "browser tests skipped: " + "; ".join(missing)
        if _under_ci():
            pytest.fail(message.replace("skipped", "cannot run under CI"), pytrace=False)
        pytest.skip(message)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def app_url(tmp_path_factory):
    """Start `streamlit run apps/hexlab_app.py` on a free localhost port; yield its URL; stop it."""
    _require_browser()
    port = _free_port()
    runs = tmp_path_factory.mktemp("runs")
    env = {**os.environ, "HEXLAB_RUNS_DIR": str(runs), "STREAMLIT_BROWSER_GATHER_USAGE_STATS": "false"}
    log = open(tmp_path_factory.mktemp("server") / "streamlit.log", "w+")
    cmd = [sys.executable, "-m", "streamlit", "run", str(APP), "--server.headless", "true",
           "--server.address", "127.0.0.1", "--server.port", str(port),
           "--browser.gatherUsageStats", "false", "--server.fileWatcherType", "none"]
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    try:
        while True:
            if proc.poll() is not None:
                log.seek(0)
                pytest.fail(f"streamlit exited with {proc.returncode}:\n{log.read()}", pytrace=False)
            try:
                with urllib.request.urlopen(f"{url}/_stcore/health", timeout=1) as response:
                    if response.status == 200:
                        break
            except OSError:
                pass
            if time.monotonic() > deadline:
                pytest.fail("streamlit did not become ready within 60 s", pytrace=False)
            time.sleep(0.2)
        yield url
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        log.close()


@pytest.fixture(scope="session")
def browser():
    _require_browser()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        yield chromium
        chromium.close()


@pytest.fixture()
def page(browser, app_url):
    """A fresh browser context (its own Streamlit session) that records every request it makes."""
    context = browser.new_context(viewport=VIEWPORT, device_scale_factor=1)
    pg = context.new_page()
    pg.requests_seen = []
    pg.on("request", lambda request: pg.requests_seen.append(request.url))
    pg.app_url = app_url
    yield pg
    context.close()


@pytest.fixture(scope="session")
def images_dir():
    IMAGES.mkdir(parents=True, exist_ok=True)
    return IMAGES



def pytest_collection_modifyitems(items):
    """Browser tests drive a real server and browser whose timing follows the machine's load:
    each gets up to two reruns, and a rerun is reported ("R" in the summary), never hidden."""
    for item in items:
        if Path(str(item.fspath)).parent == Path(__file__).parent:
            item.add_marker(pytest.mark.flaky(reruns=2, reruns_delay=2))

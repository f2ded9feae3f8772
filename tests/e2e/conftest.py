"""Serve the app and drive it in Debian's headless Chromium (Playwright's sync API).

No Playwright-managed browser is used (never `playwright install`): Chromium is
launched from /usr/bin/chromium (override with HEXLAB_CHROMIUM). Without it the
browser tests are skipped with a plain message -- except under CI (CI=true),
where a missing browser is an error.
"""

from __future__ import annotations

import contextlib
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
ARTIFACTS = ROOT / "tests" / "artifacts"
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


class AppNotReady(RuntimeError):
    """The app's server exited or did not answer its health check in time (the message has its log)."""


@contextlib.contextmanager
def serve_app(runs_dir, log_path, env=None, ready_s=60):
    """Run ``streamlit run apps/hexlab_app.py`` on a free 127.0.0.1 port; yield its URL; stop it.

    ``env``: extra environment variables (e.g. ``NUMBA_CACHE_DIR``). Raises
    :class:`AppNotReady` if the server exits or is not healthy within ``ready_s`` seconds.
    """
    port = _free_port()
    env = {**os.environ, "HEXLAB_RUNS_DIR": str(runs_dir), "STREAMLIT_BROWSER_GATHER_USAGE_STATS": "false",
           **(env or {})}
    cmd = [sys.executable, "-m", "streamlit", "run", str(APP), "--server.headless", "true",
           "--server.address", "127.0.0.1", "--server.port", str(port),
           "--browser.gatherUsageStats", "false", "--server.fileWatcherType", "none"]
    with open(log_path, "w+") as log:
        proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
        url = f"http://127.0.0.1:{port}"
        deadline = time.monotonic() + ready_s
        try:
            while True:
                if proc.poll() is not None:
                    log.seek(0)
                    raise AppNotReady(f"streamlit exited with {proc.returncode}:\n{log.read()}")
                try:
                    with urllib.request.urlopen(f"{url}/_stcore/health", timeout=1) as response:
                        if response.status == 200:
                            break
                except OSError:
                    pass
                if time.monotonic() > deadline:
                    raise AppNotReady(f"streamlit did not become ready within {ready_s} s")
                time.sleep(0.2)
            yield url
        finally:
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def launch_chromium(playwright):
    """Debian's headless Chromium with the flags above."""
    return playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)


@pytest.fixture(scope="session")
def app_url(tmp_path_factory):
    """The app served for the whole session (:func:`serve_app`), its runs in a temporary folder."""
    _require_browser()
    try:
        with serve_app(tmp_path_factory.mktemp("runs"), tmp_path_factory.mktemp("server") / "streamlit.log") as url:
            yield url
    except AppNotReady as err:
        pytest.fail(str(err), pytrace=False)


@pytest.fixture(scope="session")
def browser():
    _require_browser()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        chromium = launch_chromium(pw)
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
    """Where the tests' screenshots go: tests/artifacts/ (the README's are made by docs/images/make.py)."""
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS



def pytest_collection_modifyitems(items):
    """Browser tests drive a real server and browser whose timing follows the machine's load:
    each gets up to two reruns, and a rerun is reported ("R" in the summary), never hidden."""
    for item in items:
        if Path(str(item.fspath)).parent == Path(__file__).parent:
            item.add_marker(pytest.mark.flaky(reruns=2, reruns_delay=2))

"""Pose page load time of the served app, idle and with 4 evolutions running in other sessions.

Run: ``.venv/bin/python benchmarks/bench_app_load.py [--loads 8] [--evolutions 4] [--json out.json] [--root DIR]``

(``--root``: serve the app and library of another checkout, e.g. a ``git archive`` of an
older commit, to compare before and after in the same conditions, one run after the other.)

1. Starts ``streamlit run apps/hexlab_app.py`` on 127.0.0.1 (a free port, runs in a
   temporary folder) and Debian's headless Chromium (Playwright; no downloaded browser).
2. Idle: opens ``/pose`` ``--loads`` times, each in a fresh browser context (a new
   session, as a student opening the link), and times from ``goto`` until the page's
   script has finished and its readouts are shown.
3. Busy: opens ``--evolutions`` sessions on ``/evolve``, sets population 400 and 500
   generations and presses Start in each at once; while they run (a finished one is
   started again, so the number running holds), loads ``/pose`` ``--loads`` times again.

It reports, not asserts: the median and every load time of each phase, their ratio,
and the machine's load average (1 min) before and after each phase -- the machine is
shared, so only figures taken in the same conditions compare. Figures are in
docs/reliability.md ("Page load with evolutions running").
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "e2e"))

from conftest import CHROMIUM, CHROMIUM_ARGS, VIEWPORT, _free_port  # noqa: E402

IDLE = '[data-testid="stApp"][data-test-script-state="notRunning"]'
POSE_READY = '[data-testid="stMetric"]:has-text("Tilt")'


def serve(root: Path, runs_dir: Path, log_path: Path) -> tuple[subprocess.Popen, str]:
    port = _free_port()
    env = {**os.environ, "HEXLAB_RUNS_DIR": str(runs_dir), "STREAMLIT_BROWSER_GATHER_USAGE_STATS": "false",
           "PYTHONPATH": str(root)}  # its hexlab, not the installed one
    cmd = [sys.executable, "-m", "streamlit", "run", str(root / "apps" / "hexlab_app.py"), "--server.headless", "true",
           "--server.address", "127.0.0.1", "--server.port", str(port), "--browser.gatherUsageStats", "false",
           "--server.fileWatcherType", "none"]
    proc = subprocess.Popen(cmd, cwd=root, env=env, stdout=open(log_path, "w"), stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise SystemExit(f"streamlit exited with {proc.returncode}; see {log_path}")
        try:
            with urllib.request.urlopen(f"{url}/_stcore/health", timeout=1) as response:
                if response.status == 200:
                    return proc, url
        except OSError:
            time.sleep(0.2)
    proc.kill()
    raise SystemExit("streamlit did not become ready within 120 s")


def load_pose(browser, url: str) -> float:
    """Seconds from opening /pose in a new session until its script finished with the readouts shown."""
    context = browser.new_context(viewport=VIEWPORT)
    page = context.new_page()
    try:
        start = time.perf_counter()
        page.goto(f"{url}/pose")
        page.wait_for_selector(POSE_READY, timeout=300_000)
        page.wait_for_selector(IDLE, timeout=300_000)
        return time.perf_counter() - start
    finally:
        context.close()


def set_number(page, label: str, value: int) -> None:
    box = page.locator('[data-testid="stNumberInput"]', has_text=label).first.locator("input")
    box.fill(str(value))
    box.press("Enter")
    page.wait_for_selector(IDLE, timeout=120_000)


def start_evolutions(browser, url: str, n: int, population: int, generations: int) -> list:
    pages = []
    for _ in range(n):
        page = browser.new_context(viewport=VIEWPORT).new_page()
        page.goto(f"{url}/evolve")
        page.wait_for_selector("h1", timeout=120_000)
        page.wait_for_selector(IDLE, timeout=120_000)
        set_number(page, "Population", population)
        set_number(page, "Generations", generations)
        pages.append(page)
    for page in pages:  # at once
        page.get_by_role("button", name="Start").click()
    for page in pages:
        page.locator('[data-testid="stProgress"]').first.wait_for(timeout=120_000)
    return pages


def keep_running(pages) -> int:
    """Start again the evolutions that finished; return how many were running."""
    running = 0
    for page in pages:
        start = page.get_by_role("button", name="Start")
        if start.is_enabled():
            start.click()
        else:
            running += 1
    return running


def phase(browser, url: str, loads: int, evolutions=None) -> dict:
    before = os.getloadavg()[0]
    times, running = [], []
    for _ in range(loads):
        if evolutions is not None:
            running.append(keep_running(evolutions))
        times.append(load_pose(browser, url))
    out = {"median_s": statistics.median(times), "loads_s": [round(t, 2) for t in times],
           "load_average_1min_before": round(before, 2), "load_average_1min_after": round(os.getloadavg()[0], 2)}
    if evolutions is not None:
        out["evolutions_running_at_each_load"] = running
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--loads", type=int, default=8, help="page loads per phase (default 8)")
    parser.add_argument("--evolutions", type=int, default=4, help="evolution sessions in the busy phase (default 4)")
    parser.add_argument("--population", type=int, default=400)
    parser.add_argument("--generations", type=int, default=500)
    parser.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    parser.add_argument("--root", type=Path, default=ROOT, help="checkout whose app is served (default this one)")
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory(prefix="hexlab-bench-app-") as tmp:
        server, url = serve(args.root.resolve(), Path(tmp) / "runs", Path(tmp) / "streamlit.log")
        try:
            with sync_playwright() as pw:
                browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
                load_pose(browser, url)  # the first load warms the model (numba) once per server
                idle = phase(browser, url, args.loads)
                evolving = start_evolutions(browser, url, args.evolutions, args.population, args.generations)
                busy = phase(browser, url, args.loads, evolving)
                for page in evolving:
                    stop = page.get_by_role("button", name="Stop")
                    if stop.is_enabled():
                        stop.click()
                browser.close()
        finally:
            server.terminate()
            server.wait(timeout=30)
    result = {"root": str(args.root), "cpus": os.cpu_count(), "loads": args.loads, "evolutions": args.evolutions,
              "population": args.population, "generations": args.generations, "idle": idle, "busy": busy,
              "ratio_busy_to_idle": round(busy["median_s"] / idle["median_s"], 2)}
    print(f"Pose page load, median of {args.loads} (s): idle {idle['median_s']:.2f} "
          f"(load average {idle['load_average_1min_before']:.2f} -> {idle['load_average_1min_after']:.2f}); "
          f"with {args.evolutions} evolutions {busy['median_s']:.2f} "
          f"(load average {busy['load_average_1min_before']:.2f} -> {busy['load_average_1min_after']:.2f}); "
          f"ratio {result['ratio_busy_to_idle']:.2f}")
    print(json.dumps(result, indent=2))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()

"""What a student waits for in the app: the start, and every action over the eight pages, in headless Chromium.

Run: ``.venv/bin/python benchmarks/bench_app_actions.py [--root DIR ...] [--repeats 6] [--json out.json]``

Each ``--root`` is a checkout whose app and library are served (default: this one); give an older
checkout (``git worktree add`` or ``git archive`` of a commit) first and this one second to
measure before and after in one run, one after the other. Per root:

1. **Start**: ``python -m hexlab app --port P`` (the README's command) with an empty numba cache,
   and the time from starting it until the Pose page's 3-D view has drawn its first pose
   (``first_start``). If the root's ``.ci/setup`` compiles the kernels at set-up
   (``apps/prepare.py``), that step runs first, as ``.ci/setup app`` would, and is timed
   apart (``setup_compile_s``). Then the server is stopped (Ctrl-C: SIGINT) and started again
   at once (``later_start``: numba's cache warm; a refused port would show here).
2. **Actions**, in that server, each ``--repeats`` times in one browser session at 1280 x 800,
   timed from the input (click, key, upload) until the script run it started has ended and
   what it changed is drawn (the 3-D views' frames loaded; the Pose viewer's pose applied):
   Pose open / slider / preset; Gait open / grid edit ("Set one entry": the State slider,
   then Set entry) / Mirror / upload; Design open / slider; Evolve open / Start to the first
   generation / Stop to "stopped"; Compare, Robot, Illuminate and Adapt open.

A script run is seen through the app's ``data-test-script-state`` attribute (a
MutationObserver counts its runs), so a rerun that ends before the next poll is not missed.
It reports, not asserts: every time, the median and the 95th percentile (nearest rank) of
each action, and the 1-minute load average before and after each root. docs/benchmarks.md
("The app, action by action") quotes the committed results.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "e2e"))

from conftest import CHROMIUM, CHROMIUM_ARGS, _free_port  # noqa: E402

LAPTOP = {"width": 1280, "height": 800}
TIMEOUT_MS = 300_000
#: Installed once per page load: counts script runs (the attribute going to "running") and their ends.
OBSERVER = """() => {
  if (window.__runs) return;
  window.__runs = {started: 0, ended: 0};
  const watch = () => {
    const app = document.querySelector('[data-testid="stApp"]');
    if (!app) { setTimeout(watch, 20); return; }
    let last = app.getAttribute('data-test-script-state');
    new MutationObserver(() => {
      const now = app.getAttribute('data-test-script-state');
      if (now === last) return;
      if (now === 'running') window.__runs.started++;
      else if (last === 'running') window.__runs.ended++;
      last = now;
    }).observe(app, {attributes: true, attributeFilter: ['data-test-script-state']});
  };
  watch();
}"""
#: True when no script runs, the status widget is gone, and every 3-D view in an iframe has loaded a canvas.
SETTLED = """() => {
  const app = document.querySelector('[data-testid="stApp"]');
  if (!app || app.getAttribute('data-test-script-state') === 'running') return false;
  if (document.querySelector('[data-testid="stStatusWidget"]') &&
      document.querySelector('[data-testid="stStatusWidget"]').innerText.includes('Running')) return false;
  for (const frame of document.querySelectorAll('[data-testid="stIFrame"]')) {
    const doc = frame.contentDocument;
    if (!doc || doc.readyState !== 'complete' || !doc.querySelector('canvas')) return false;
  }
  const viewer = document.querySelector('[data-testid="stCustomComponentV1"]');
  if (viewer) {
    const inner = viewer.contentDocument && viewer.contentDocument.querySelector('iframe#viewer');
    const state = viewer.contentWindow && viewer.contentWindow.hexlabViewer;
    if (!state || !(state.applied > 0)) return false;
    if (!inner || !inner.contentDocument || !inner.contentDocument.querySelector('canvas')) return false;
  }
  return true;
}"""


# ------------------------------------------------------------------ server


def start_server(root: Path, port: int, runs: Path, cache: Path, log) -> subprocess.Popen:
    env = {**os.environ, "HEXLAB_RUNS_DIR": str(runs), "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(root),
           "STREAMLIT_BROWSER_GATHER_USAGE_STATS": "false"}
    return subprocess.Popen([sys.executable, "-m", "hexlab", "app", "--port", str(port)], cwd=root, env=env,
                            stdout=log, stderr=subprocess.STDOUT, start_new_session=True)


def stop_server(proc: subprocess.Popen) -> None:
    """Ctrl-C, as a teacher stops it; then wait (kill after 30 s)."""
    os.killpg(proc.pid, signal.SIGINT)
    try:
        proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


class AppExited(RuntimeError):
    """The server process ended before it answered."""


def wait_healthy(url: str, proc: subprocess.Popen, timeout_s: float = 300) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise AppExited(f"the app exited with {proc.returncode}")
        try:
            with urllib.request.urlopen(f"{url}/_stcore/health", timeout=1) as response:
                if response.status == 200:
                    return
        except OSError:
            time.sleep(0.05)
    raise SystemExit(f"the app did not answer within {timeout_s:.0f} s")


def prepare_step(root: Path, cache: Path) -> float | None:
    """Run the root's set-up compile step (``apps/prepare.py``) if it has one; seconds taken."""
    script = root / "apps" / "prepare.py"
    if not script.is_file():
        return None
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(root)}
    start = time.perf_counter()
    subprocess.run([sys.executable, str(script)], cwd=root, env=env, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


# ------------------------------------------------------------------ browser


class Session:
    """One browser session (a student's tab) and a clock for its actions."""

    def __init__(self, browser, url: str):
        self.context = browser.new_context(viewport=LAPTOP, device_scale_factor=1)
        self.page = self.context.new_page()
        self.url = url
        self.times: dict[str, list[float]] = {}

    def runs(self) -> dict:
        return self.page.evaluate("() => window.__runs || {started: 0, ended: 0}")

    def settle(self, before: dict | None, extra: str | None = None) -> None:
        """Wait until a script run after ``before`` ended (if ``before``), ``extra`` holds, and the page settled."""
        condition = "() => (" + SETTLED + ")()"
        if before is not None:
            condition = (f"() => window.__runs && window.__runs.started > {before['started']} && "
                         f"window.__runs.ended >= window.__runs.started && ({SETTLED})()")
        if extra:
            condition = f"() => ({condition})() && ({extra})()"
        self.page.wait_for_function(condition, timeout=TIMEOUT_MS, polling=20)

    def timed(self, name: str, act, extra: str | None = None, rerun: bool = True) -> float:
        before = self.runs() if rerun else None
        start = time.perf_counter()
        act()
        try:
            self.settle(before, extra)
        except Exception as err:
            raise RuntimeError(f"{name}: not settled ({self.runs()}, before {before}): {err}") from None
        return self.record(name, time.perf_counter() - start)

    def record(self, name: str, took: float) -> float:
        self.times.setdefault(name, []).append(took)
        print(f"    {name} {took:.2f} s", file=sys.stderr, flush=True)
        return took

    def goto(self, path: str, name: str | None = None) -> float:
        def act():
            self.page.goto(f"{self.url}/{path}")
            self.page.evaluate(OBSERVER)
        start = time.perf_counter()
        act()
        self.page.wait_for_selector("h1", timeout=TIMEOUT_MS)
        self.settle(None)
        return self.record(name, time.perf_counter() - start) if name else time.perf_counter() - start

    def nav(self, title: str, name: str) -> float:
        link = self.page.locator('[data-testid="stSidebarNav"] a', has_text=title).first
        return self.timed(name, link.click, extra=f"() => Array.from(document.querySelectorAll('h1')).some("
                                                  f"h => h.innerText.trim() === {title!r})")

    # helpers
    def slider(self, label: str):
        return self.page.locator('[data-testid="stSlider"]', has_text=label).first.locator('input[type="range"]')

    def button(self, name: str):
        return self.page.get_by_role("button", name=name, exact=True).first

    def number(self, label: str, value) -> None:
        box = self.page.locator('[data-testid="stNumberInput"]', has_text=label).first.locator("input")
        before = self.runs()
        box.fill(str(value))
        box.press("Enter")
        self.settle(before)


def first_pose_drawn(browser, url: str) -> None:
    context = browser.new_context(viewport=LAPTOP, device_scale_factor=1)
    page = context.new_page()
    page.goto(url, timeout=TIMEOUT_MS)
    page.wait_for_function("""() => { const v = document.querySelector('[data-testid="stCustomComponentV1"]');
        return v && v.contentWindow && v.contentWindow.hexlabViewer && v.contentWindow.hexlabViewer.applied > 0; }""",
                           timeout=TIMEOUT_MS, polling=20)
    context.close()


def measure_start(browser, proc_factory, url: str) -> tuple[float, int, subprocess.Popen]:
    """Seconds from ``hexlab app`` to the first pose drawn, the starts refused before (port in use), the server."""
    start, refused = time.perf_counter(), 0
    while True:
        proc = proc_factory()
        try:
            wait_healthy(url, proc)
            break
        except AppExited:
            refused += 1  # e.g. "port ... already in use" right after a stop: a teacher tries again
            if time.perf_counter() - start > 300:
                raise SystemExit("the app did not start again within 300 s")
            time.sleep(1.0)
    try:
        first_pose_drawn(browser, url)
        return time.perf_counter() - start, refused, proc
    except BaseException:
        stop_server(proc)
        raise


def actions(s: Session, repeats: int, tmp: Path) -> None:
    import hexlab
    from hexlab.gait import gait_to_csv

    page = s.page
    s.goto("", "pose_open")
    for i in range(repeats):
        thumb = s.slider("MR hip")
        thumb.focus()
        s.timed("pose_slider", lambda: thumb.press("ArrowLeft" if i % 2 == 0 else "ArrowRight"))
    presets = ["tripod gait, position 2", "wave gait, position 4"]
    for i in range(repeats):
        def pick(i=i):
            page.locator('[data-testid="stSelectbox"]', has_text="Preset pose").first.locator("input").click()
            page.keyboard.type(presets[i % 2])
            page.keyboard.press("Enter")
            apply = page.get_by_role("button", name="Apply preset")
            if apply.count():  # before one-click presets: a second click
                s.settle(None)
                apply.click()
        s.timed("pose_preset", pick)

    for i in range(repeats):
        s.nav("Gait", "gait_open")
        if i + 1 < repeats:
            s.nav("Pose", "pose_reopen")
    for i in range(repeats):
        state = s.slider("State")
        state.focus()
        s.timed("gait_edit_state_slider", lambda: state.press("ArrowLeft" if i % 2 == 0 else "ArrowRight"))
        s.timed("gait_edit_set_entry", s.button("Set entry").click)
    for _ in range(repeats):
        s.timed("gait_mirror", s.button("Mirror L/R").click)
    files = []
    for i, name in enumerate(("wave", "ripple")):
        path = tmp / f"upload_{name}.csv"
        path.write_text(gait_to_csv(hexlab.load_preset(name)))
        files.append(path)
    for i in range(repeats):
        uploader = page.locator('[data-testid="stFileUploaderDropzoneInput"]').first
        s.timed("gait_upload", lambda: uploader.set_input_files(str(files[i % 2])),
                extra=f"() => document.body.innerText.includes({files[i % 2].stem!r})")

    for i in range(repeats):
        s.nav("Design", "design_open")
        if i + 1 < repeats:
            s.nav("Robot", "robot_open")
    for i in range(repeats):
        stride = s.slider("Stride")
        stride.focus()
        s.timed("design_slider", lambda: stride.press("ArrowLeft" if i % 2 == 0 else "ArrowRight"))

    for i in range(repeats):
        s.nav("Compare", "compare_open")
        s.nav("Illuminate", "illuminate_open")
        s.nav("Adapt", "adapt_open")
        s.nav("Evolve", "evolve_open")
    s.number("Generations", 500)
    first_gen = """() => Array.from(document.querySelectorAll('[data-testid="stProgress"]')).some(
        p => /generation [1-9][0-9]* \\//.test(p.innerText))"""
    stopped = "() => document.body.innerText.includes('Status: stopped')"
    for _ in range(repeats):
        start = time.perf_counter()
        s.button("Start").click()
        page.wait_for_function(first_gen, timeout=TIMEOUT_MS, polling=20)
        s.record("evolve_first_generation", time.perf_counter() - start)
        page.wait_for_timeout(1000)
        s.timed("evolve_stop", s.button("Stop").click, extra=stopped, rerun=False)


def p95(values: list[float]) -> float:
    ordered = sorted(values)
    return ordered[max(0, math.ceil(0.95 * len(ordered)) - 1)]


def measure_root(browser, root: Path, repeats: int, starts: int = 1) -> dict:
    with tempfile.TemporaryDirectory(prefix="hexlab-bench-actions-") as tmp:
        tmp = Path(tmp)
        cache = tmp / "numba_cache"  # empty: a fresh clone
        port = _free_port()
        url = f"http://127.0.0.1:{port}"
        out = {"root": str(root), "load_average_1min_before": round(os.getloadavg()[0], 2)}
        out["setup_compile_s"] = prepare_step(root, cache)
        log = open(tmp / "server.log", "w")
        factory = lambda: start_server(root, port, tmp / "runs", cache, log)  # noqa: E731
        out["first_start_s"], out["first_start_refused"], proc = measure_start(browser, factory, url)
        stop_server(proc)
        out["later_start_s"], out["later_start_refused"], proc = measure_start(browser, factory, url)
        later = [out["later_start_s"]]
        for _ in range(starts - 1):
            stop_server(proc)
            took, _, proc = measure_start(browser, factory, url)
            later.append(took)
        out["later_starts_s"] = [round(t, 2) for t in later]
        session = Session(browser, url)
        try:
            if repeats:
                actions(session, repeats, tmp)
            session.context.close()
        finally:
            stop_server(proc)
            log.close()
        out["actions"] = {name: {"median_s": round(statistics.median(v), 3), "p95_s": round(p95(v), 3),
                                 "times_s": [round(t, 3) for t in v]} for name, v in session.times.items()}
        out["load_average_1min_after"] = round(os.getloadavg()[0], 2)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", type=Path, action="append", help="checkout to serve (repeatable; default this one)")
    parser.add_argument("--repeats", type=int, default=6, help="times each action is done (default 6; 0: starts only)")
    parser.add_argument("--starts", type=int, default=1, help="later starts measured (default 1)")
    parser.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    roots = [r.resolve() for r in (args.root or [ROOT])]
    results = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        for root in roots:
            results.append(measure_root(browser, root, args.repeats, args.starts))
            r = results[-1]
            print(f"{root}: first start {r['first_start_s']:.1f} s (set-up compile {r['setup_compile_s']}), "
                  f"later start {r['later_start_s']:.1f} s ({r['later_start_refused']} refused); load {r['load_average_1min_before']} -> "
                  f"{r['load_average_1min_after']}", flush=True)
            for name, a in r["actions"].items():
                print(f"  {name:<26} median {a['median_s']:6.2f} s  p95 {a['p95_s']:6.2f} s", flush=True)
        browser.close()
    doc = {"cpus": os.cpu_count(), "repeats": args.repeats, "viewport": LAPTOP, "roots": results}
    if args.json:
        Path(args.json).write_text(json.dumps(doc, indent=2) + "\n")


if __name__ == "__main__":
    main()

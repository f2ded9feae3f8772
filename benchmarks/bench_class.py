"""A class of 30 on one server: every session at once opens pages, edits a gait and runs a 100-generation evolution.

Run: ``.venv/bin/python benchmarks/bench_class.py [--sessions 30] [--root DIR ...] [--json out.json]``

Per root (a checkout whose app is served; default this one), one server on 127.0.0.1:
``hexlab app --class N --host 127.0.0.1`` (one evolution worker per core) where the checkout has
``--class``, else plain ``hexlab app`` (one worker: the app before issue 27). ``--sessions``
sessions start at once (tests/session_client.py: Streamlit's protocol without a browser; a
student's browser draws on the student's own machine, so the server's work is what is measured),
and each does, in order:

1. opens the Pose page, then the Gait page;
2. mirrors the gait, moves "Set one entry"'s State slider and presses Set entry;
3. opens the Evolve page and presses Start (the defaults: the paper strategy, 100 gaits, 100
   generations), and waits for the run's end.

Each page open or action is timed from sending it until its script run ended (``page`` times);
each Start until the first generation is on the page (``first generation``) and until the end.
Reported, not asserted: the times' median, 95th percentile (nearest rank) and maximum, the
sessions that failed (an exception on the page, a message the client did not expect, a time-out)
and the 1-minute load average before and after. docs/benchmarks.md quotes the committed results.
"""

from __future__ import annotations

import argparse
import asyncio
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
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "tests" / "e2e"))

from conftest import _free_port  # noqa: E402
from session_client import Session, has_text  # noqa: E402

TOKEN = "bench-class-token"


def p95(values):
    ordered = sorted(values)
    return ordered[max(0, math.ceil(0.95 * len(ordered)) - 1)]


def serve(root: Path, port: int, runs: Path, sessions: int, log) -> tuple[subprocess.Popen, str, bool]:
    env = {**os.environ, "HEXLAB_RUNS_DIR": str(runs), "PYTHONPATH": str(root)}  # numba's cache: the root's own
    has_class = "--class" in (root / "hexlab" / "cli.py").read_text(encoding="utf-8")
    flags = ["--class", str(sessions), "--host", "127.0.0.1", "--token", TOKEN] if has_class else []
    proc = subprocess.Popen([sys.executable, "-m", "hexlab", "app", "--port", str(port), *flags], cwd=root, env=env,
                            stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise SystemExit(f"the app exited with {proc.returncode}")
        try:
            with urllib.request.urlopen(f"{url}/_stcore/health", timeout=2):
                return proc, url, has_class
        except OSError:
            time.sleep(0.3)
    raise SystemExit("the app did not answer within 600 s")


async def student(url: str, query: str, out: dict) -> None:
    """One session's scenario; its times go into ``out`` (``page``, ``first_generation``, ``evolution``)."""
    s = await Session.open(url, query)
    try:
        for step in (lambda: s.page(), lambda: s.page("gait"), lambda: s.click("gait_mirror"),
                     lambda: s.set("entry_state", [7.0]), lambda: s.click("entry_set"), lambda: s.page("evolve")):
            run = await step()
            if run.exception:
                raise RuntimeError(f"the page raised: {run.exception[:200]}")
            out["page"].append(run.seconds)
        start = time.perf_counter()
        await s.click("evo_start", until=has_text(r"generation [1-9]\d* / "), timeout_s=600)
        out["first_generation"].append(time.perf_counter() - start)
        done = await s._collect(start, 900, has_text("Wall time in the app"))
        if done.exception:
            raise RuntimeError(f"the Evolve page raised: {done.exception[:200]}")
        out["evolution"].append(time.perf_counter() - start)
    finally:
        await s.close()


async def the_class(url: str, query: str, sessions: int) -> dict:
    out = {"page": [], "first_generation": [], "evolution": [], "failed": []}
    results = await asyncio.gather(*(student(url, query, out) for _ in range(sessions)), return_exceptions=True)
    out["failed"] = [f"{type(r).__name__}: {r}"[:300] for r in results if isinstance(r, BaseException)]
    return out


def summary(values: list[float]) -> dict:
    if not values:
        return {"n": 0}
    return {"n": len(values), "median_s": round(statistics.median(values), 2), "p95_s": round(p95(values), 2),
            "max_s": round(max(values), 2)}


def measure(root: Path, sessions: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="hexlab-bench-class-") as tmp:
        tmp = Path(tmp)
        log = open(tmp / "server.log", "w")
        proc, url, has_class = serve(root, _free_port(), tmp / "runs", sessions, log)
        try:
            asyncio.run(the_class(url, f"join={TOKEN}", 1))  # the model prepared, numba's cache warm
            before = os.getloadavg()[0]
            start = time.perf_counter()
            out = asyncio.run(the_class(url, f"join={TOKEN}", sessions))
            wall = time.perf_counter() - start
            after = os.getloadavg()[0]
        finally:
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
            log.close()
    return {"root": str(root), "class_server": has_class, "sessions": sessions, "wall_s": round(wall, 1),
            "page": summary(out["page"]), "first_generation": summary(out["first_generation"]),
            "evolution": summary(out["evolution"]), "failed": out["failed"],
            "load_average_1min_before": round(before, 2), "load_average_1min_after": round(after, 2)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sessions", type=int, default=30)
    parser.add_argument("--root", type=Path, action="append", help="checkout to serve (repeatable; default this one)")
    parser.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    args = parser.parse_args()
    results = []
    for root in [r.resolve() for r in (args.root or [ROOT])]:
        r = measure(root, args.sessions)
        results.append(r)
        print(f"{root} ({'class server' if r['class_server'] else 'plain app'}): {args.sessions} sessions in "
              f"{r['wall_s']} s; page p95 {r['page'].get('p95_s')} s (max {r['page'].get('max_s')}), first generation "
              f"max {r['first_generation'].get('max_s')} s, {len(r['failed'])} failed; load "
              f"{r['load_average_1min_before']} -> {r['load_average_1min_after']}", flush=True)
    doc = {"cpus": os.cpu_count(), "results": results}
    print(json.dumps(doc, indent=2))
    if args.json:
        Path(args.json).write_text(json.dumps(doc, indent=2) + "\n")


if __name__ == "__main__":
    main()

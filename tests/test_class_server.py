"""`hexlab app --class N` as a teacher serves it: the join token, the session cap, evolutions shared out.

The server runs on 127.0.0.1 (as every test server here) and is driven by tests/session_client.py,
which speaks Streamlit's protocol as a browser tab does (no browser needed: a student's browser
draws on the student's machine). One server per test module; the Dask test starts a LocalCluster
on 127.0.0.1 in this process and a second server that sends its evolutions there.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import os
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

pytest.importorskip("streamlit")

from session_client import Session, has_text  # noqa: E402
from test_cli_app import free_port, stop_group  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
TOKEN = "class-token-27"


def serve_class(tmp_path, *flags, size=2):
    """``hexlab app --class SIZE --host 127.0.0.1 --token TOKEN FLAGS`` on a free port: (process, url, log path)."""
    port, log = free_port(), tmp_path / f"class-{time.monotonic_ns()}.log"
    env = {**os.environ, "HEXLAB_RUNS_DIR": str(tmp_path / "runs")}
    proc = subprocess.Popen([sys.executable, "-m", "hexlab", "app", "--class", str(size), "--host", "127.0.0.1",
                             "--token", TOKEN, "--port", str(port), *flags], cwd=ROOT, env=env,
                            stdout=open(log, "w"), stderr=subprocess.STDOUT, start_new_session=True)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(f"{url}/_stcore/health", timeout=2):
                return proc, url, log
        except OSError:
            if proc.poll() is not None:
                raise AssertionError(f"the class server exited: {log.read_text()[-2000:]}")
            time.sleep(0.3)
    stop_group(proc)
    raise AssertionError("the class server did not answer within 120 s")


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    proc, url, log = serve_class(tmp_path_factory.mktemp("class"), "--workers", "2")
    yield url, log, proc
    stop_group(proc)


def run(coroutine):
    """Run ``coroutine`` in a thread of its own (the browser tests' Playwright keeps an event loop in this one)."""
    with concurrent.futures.ThreadPoolExecutor(max_workers=1) as pool:
        return pool.submit(asyncio.run, coroutine).result()


def test_the_terminal_gives_the_join_link_and_says_where_evolutions_run(server):
    url, log, _ = server
    text = log.read_text()
    assert f"hexlab app: serving a class of 2 on {url}  (Ctrl-C stops it)" in text
    assert f"hexlab app: students join with {url}/?join={TOKEN}" in text
    assert "hexlab app: evolutions run in 2 worker processes (one per core), in turns" in text


def test_no_token_no_page_and_a_full_class_turns_the_next_one_away(server):
    url, _, _ = server

    async def scenario():
        stranger = await Session.open(url, "join=wrong")
        shown = await stranger.page()
        assert any("join link your teacher gives you" in t for t in shown.texts), shown.texts
        assert not any("Tilt" in t for t in shown.texts) and not shown.widgets  # nothing of the app
        first, second = await Session.open(url, f"join={TOKEN}"), await Session.open(url, f"join={TOKEN}")
        for s in (first, second):
            page = await s.page()
            assert any(t == "Height" for t in page.texts) and "pose_reset" in page.widgets, page.texts[:10]
        third = await Session.open(url, f"join={TOKEN}")
        turned = await third.page()
        assert any("The class is full: 2 sessions are open" in t for t in turned.texts), turned.texts
        await second.close()  # a student closes the tab: the place is free again
        await asyncio.sleep(1.0)
        fourth = await Session.open(url, f"join={TOKEN}")
        assert any(t == "Height" for t in (await fourth.page()).texts)
        for s in (stranger, first, third, fourth):
            await s.close()

    run(scenario())


def evolve(url: str, generations: int = 20):
    """One session: the Evolve page, Start, until the run's end; (first generation s, end s, texts at the end)."""

    async def scenario():
        s = await Session.open(url, f"join={TOKEN}")
        await s.page()
        await s.page("evolve")
        await s.set("evo_generations", generations)
        start = time.perf_counter()
        first = await s.click("evo_start", until=has_text(r"generation [1-9]\d* / "))
        first_s = time.perf_counter() - start
        done = await s._collect(start, 300, has_text("Wall time in the app"))  # the run's end: its metrics
        await s.close()
        return first_s, time.perf_counter() - start, first.texts + done.texts

    return run(scenario())


def test_two_students_evolve_at_once_on_two_workers(server):
    url, _, proc = server

    async def both():
        return await asyncio.gather(*(asyncio.to_thread(evolve, url) for _ in range(2)))

    results = run(both())
    for first_s, end_s, texts in results:
        assert first_s < end_s and any("Generations" == t for t in texts)
    workers = subprocess.run(["pgrep", "-P", str(proc.pid), "-f", "ga_worker.py"], capture_output=True,
                             text=True).stdout.split()
    assert len(workers) >= 2, "each of the two runs had a worker process of its own"


def test_evolutions_sent_to_a_dask_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, host="127.0.0.1",
                                  protocol="tcp", dashboard_address=None) as cluster:
        proc, url, log = serve_class(tmp_path, "--scheduler", cluster.scheduler_address)
        try:
            first_s, end_s, texts = evolve(url, generations=5)
        finally:
            stop_group(proc)
        assert f"evolutions run on the Dask cluster at {cluster.scheduler_address}" in log.read_text()
        assert any("Generations" == t for t in texts)
        records = list((tmp_path / "runs").glob("app-*/manifest.json"))
        assert len(records) == 1, "the run record was written by the cluster's worker"

"""`hexlab app` as a user runs it: serves the Streamlit app on 127.0.0.1 and stops cleanly."""

import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

pytest.importorskip("streamlit")


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def test_hexlab_app_serves_locally_and_stops():
    port = free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "hexlab", "app", "--port", str(port)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True, cwd=Path.home(),
    )
    try:
        deadline = time.monotonic() + 60
        body = b""
        while time.monotonic() < deadline:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/_stcore/health", timeout=2) as resp:
                    body = resp.read()
                    break
            except OSError:
                time.sleep(0.3)
        assert body == b"ok"
        listening = subprocess.run(["ss", "-ltnH", f"sport = :{port}"], capture_output=True, text=True).stdout
        if listening:  # `ss` is there: every socket on the port is bound to loopback only
            assert all("127.0.0.1" in line or "[::1]" in line for line in listening.splitlines()), listening
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=20)

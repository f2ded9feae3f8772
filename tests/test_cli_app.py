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
        deadline = time.monotonic() + 120
        while b"hexlab app: ready in" not in (seen := _read_so_far(proc)) and time.monotonic() < deadline:
            time.sleep(0.2)
    finally:
        stop_group(proc)
    # the terminal says what the server is preparing, step by step, before anyone opens the page
    lines = seen.decode(errors="replace").splitlines()
    assert lines[0] == f"hexlab app: http://127.0.0.1:{port}  (Ctrl-C stops it)", lines[:3]
    steps = [line for line in lines if line.startswith("hexlab app: [")]
    assert [s.split("]")[0] for s in steps] == [f"hexlab app: [{i}/6" for i in range(1, 7)], lines
    assert any(line.startswith("hexlab app: ready in ") for line in lines), lines


_OUTPUT: dict[int, bytes] = {}


def _read_so_far(proc: subprocess.Popen) -> bytes:
    """What the process has written to its (non-blocking) stdout pipe so far."""
    os.set_blocking(proc.stdout.fileno(), False)
    chunk = proc.stdout.read()
    _OUTPUT[proc.pid] = _OUTPUT.get(proc.pid, b"") + (chunk or b"")
    return _OUTPUT[proc.pid]


def stop_group(proc: subprocess.Popen) -> None:
    """Stop `hexlab app` and the Streamlit server it started (same process group)."""
    os.killpg(proc.pid, signal.SIGTERM)
    deadline = time.monotonic() + 15
    while time.monotonic() < deadline:
        proc.poll()
        try:
            os.killpg(proc.pid, 0)  # anyone left in the group?
        except ProcessLookupError:
            return
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)


def test_the_port_check_lets_a_restart_through_right_after_a_stop():
    """A server stopped with Ctrl-C leaves its connections in TIME_WAIT; `hexlab app` again must start at once."""
    from hexlab.cli import _check_port_free
    from hexlab.errors import HexlabError

    server = socket.socket()
    server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as Tornado listens
    server.bind(("127.0.0.1", 0))
    server.listen()
    port = server.getsockname()[1]
    client = socket.create_connection(("127.0.0.1", port))
    accepted, _ = server.accept()
    with pytest.raises(HexlabError, match=f"port {port} on 127.0.0.1: already in use"):
        _check_port_free(port)  # a server is listening: refused
    accepted.close()  # the server closes first: its side of the connection waits in TIME_WAIT
    server.close()
    client.close()
    states = subprocess.run(["ss", "-tanH", f"sport = :{port}"], capture_output=True, text=True).stdout
    assert "TIME-WAIT" in states or not states, states  # (without `ss` the check below still runs)
    _check_port_free(port)  # no error: the port can be listened on again

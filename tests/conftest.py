"""Suite-wide set-up."""

import signal

# A test runner started in the background by a non-interactive shell (`cmd &`) inherits
# SIGINT as ignored, and an ignored signal stays ignored across exec: the Ctrl-C tests'
# child processes would never see their SIGINT. Catching it here makes every child start
# with the default disposition (handlers reset on exec), as it would from a terminal.
signal.signal(signal.SIGINT, signal.default_int_handler)


import subprocess  # noqa: E402
import sys  # noqa: E402

import pytest  # noqa: E402


@pytest.fixture
def small_tmpfs(tmp_path):
    """A real 256 kB file system (tmpfs), if this process may mount one (a real full disk)."""
    where = tmp_path / "small"
    where.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(where)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    yield where
    subprocess.run(["umount", "-l", str(where)], capture_output=True)


@pytest.fixture(autouse=True)
def _keep_main_module():
    """Streamlit's AppTest runs a page as ``__main__``; a later spawn-started worker pool would
    then re-run that page in every worker (multiprocessing re-imports ``__main__`` by path)."""
    main = sys.modules["__main__"]
    yield
    sys.modules["__main__"] = main

"""Suite-wide set-up."""

import signal

# A test runner started in the background by a non-interactive shell (`cmd &`) inherits
# SIGINT as ignored, and an ignored signal stays ignored across exec: the Ctrl-C tests'
# child processes would never see their SIGINT. Catching it here makes every child start
# with the default disposition (handlers reset on exec), as it would from a terminal.
signal.signal(signal.SIGINT, signal.default_int_handler)


import sys  # noqa: E402

import pytest  # noqa: E402


@pytest.fixture(autouse=True)
def _keep_main_module():
    """Streamlit's AppTest runs a page as ``__main__``; a later spawn-started worker pool would
    then re-run that page in every worker (multiprocessing re-imports ``__main__`` by path)."""
    main = sys.modules["__main__"]
    yield
    sys.modules["__main__"] = main

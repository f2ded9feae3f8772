"""``hexlab app``'s server: Streamlit in this process, with the model prepared in a thread as it starts.

``hexlab.cli`` checks the arguments and the port, then hands over to :func:`serve` (the library
itself never imports Streamlit). The preparation (:mod:`prepare`) prints a line per step to
the terminal; a page opened before it ends waits for it with a progress bar.
"""

from __future__ import annotations

import sys
import threading

import prepare


def _say(line: str) -> None:
    print(f"hexlab app: {line}", file=sys.stderr, flush=True)


def serve(entry: str, *, port: int, address: str = "127.0.0.1") -> int:
    """Serve ``entry`` (apps/hexlab_app.py) on ``address:port`` until Ctrl-C; the exit code.

    A class server's settings (join token, session cap, workers or Dask scheduler) come in the
    environment (``HEXLAB_CLASS_*``, ``HEXLAB_APP_*``; set by ``hexlab app --class``), where the pages read them.
    """
    # Streamlit, pandas and plotly are imported here first, in this thread: imported from two threads at once,
    # plotly's optional-import helper can get a half-imported pandas (a server died of it in a test).
    import pandas  # noqa: F401
    import plotly.graph_objects  # noqa: F401
    from streamlit.web import cli as streamlit_cli

    threading.Thread(target=prepare.prepare, args=(_say,), name="hexlab-prepare", daemon=True).start()

    sys.argv = ["streamlit", "run", entry, "--server.address", address, "--server.port", str(port),
                "--server.headless", "true", "--browser.gatherUsageStats", "false"]
    try:
        streamlit_cli.main(prog_name="streamlit")  # until Ctrl-C (Streamlit's own signal handlers stop it)
    except SystemExit as end:
        return end.code if isinstance(end.code, int) else 0
    return 0

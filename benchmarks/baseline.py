"""Load hexlab as it was at an earlier commit, beside today's, for same-run speed ratios.

``load_baseline(rev)`` extracts the ``hexlab`` package of git revision ``rev``
into a temporary folder as a package named ``hexlab_base`` (imports rewritten)
and imports it, so a benchmark can time both versions in one process,
alternating, under the same machine load. Nothing is copied into the repository:
the baseline is exactly the committed code of ``rev``.
"""

from __future__ import annotations

import importlib
import io
import re
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: The kernels at the start of the speed work (issue 12), before the motion rule.
DEFAULT_REV = "33768eb"
_IMPORT = re.compile(r"\bhexlab(?=[.\s])")


def load_baseline(rev: str = DEFAULT_REV):
    """Import ``hexlab`` of git revision ``rev`` as the module ``hexlab_base``."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "hexlab"], check=True,
                             capture_output=True).stdout
    folder = Path(tempfile.mkdtemp(prefix="hexlab_base_"))
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        for member in tar.getmembers():
            if not member.isfile():
                continue
            text = tar.extractfile(member).read()
            path = folder / member.name.replace("hexlab", "hexlab_base", 1)
            path.parent.mkdir(parents=True, exist_ok=True)
            if path.suffix == ".py":
                text = _IMPORT.sub("hexlab_base", text.decode()).encode()
            path.write_bytes(text)
    # the robot and gait files the package loads by default live in data/, beside it
    data = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "data"], check=True,
                          capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(data)) as tar:
        tar.extractall(folder, filter="data")
    sys.path.insert(0, str(folder))
    try:
        return importlib.import_module("hexlab_base")
    finally:
        sys.path.remove(str(folder))

"""Which numbers a record holds: the model version, and the machine's floating-point code it ran on.

``MODEL_VERSION`` names the arithmetic of the model and fitness. Since version 2
hexlab computes its own sine, cosine and arctangent (:mod:`hexlab.trig`) and uses
no C-library or dispatch-dependent numpy function in the model, the fitness or
the GA, so the same seed gives the same numbers bit for bit on every x86-64 CPU
(docs/reproducibility.md measures it). Version 1 called the C library's
``sin``/``cos``/``atan2`` and numpy's loops, whose last digits depend on the CPU.
A record stores the version it was made by (``model_version``; absent in
version-1 records); a record of another version can be shown, but not
continued: its numbers would part from a straight run under this model.

:func:`numerics` still names the layers below (the C library, numpy's SIMD
level, the CPU numba compiles for) in each session of a record, as provenance.
"""

from __future__ import annotations

import hashlib
import math
import os
import platform
import shlex
import struct
from functools import lru_cache
from importlib.metadata import version
from typing import Any, Mapping

import numpy as np

_PROBE_SIZE = 8192

#: The version of the model's numbers (module docstring); bumped whenever a seed's results change.
MODEL_VERSION = 2


def model_version(manifest: Mapping[str, Any]) -> int:
    """The model version a record was made by (1 for records from before versions were recorded)."""
    value = manifest.get("model_version", 1)
    return value if isinstance(value, int) and not isinstance(value, bool) else -1


def check_model_version(manifest: Mapping[str, Any], where: str) -> None:
    """Refuse to continue a record of another model version, in one line naming both and the command that re-runs it.

    The command is the record's own ``reproduce`` line with ``--out`` moved to a new
    folder beside it (``WHERE-modelN``), so nothing of the old record is touched.

    Raises:
        RunRecordError: ``manifest`` was made by another model version.
    """
    from hexlab.errors import RunRecordError

    made_by = model_version(manifest)
    if made_by == MODEL_VERSION:
        return
    rerun = manifest.get("reproduce")
    try:
        args = shlex.split(rerun) if isinstance(rerun, str) else []
    except ValueError:
        args = []
    if "--out" in args[:-1]:
        args[args.index("--out") + 1] = f"{where}-model{MODEL_VERSION}"
        how = f"re-run it from its seed with: {shlex.join(args)}"
    else:
        how = "re-run it from its seed (its manifest's reproduce line) into a new folder"
    raise RunRecordError(f"{where} was made by hexlab model version {made_by} and this hexlab computes model version "
                         f"{MODEL_VERSION}: its numbers cannot be continued here (it can still be shown); {how}")


@lru_cache(maxsize=1)
def libm_probe() -> str:
    """SHA-256 (first 16 hex digits) of the C library's ``sin``, ``cos`` and ``atan2`` on fixed arguments.

    Python's :mod:`math` calls these C functions (the kernels do not, since model
    version 2). Of these arguments, glibc 2.36's FMA and non-FMA builds round 5 sines, 5
    cosines and 2 arctangents differently (by 1 unit in the last place), so the
    probe tells them apart (``tests/test_numerics.py``); about 3 ms.
    """
    values = probe_values()
    return hashlib.sha256(struct.pack(f"<{len(values)}d", *values)).hexdigest()[:16]


def probe_values() -> list[float]:
    """What :func:`libm_probe` digests: 8,192 sines, then cosines, of angles in [-4, 4) rad, then as many
    arctangents ``atan2(y, x)`` of pairs in [-300, 300) mm."""
    x = np.random.default_rng(0).uniform(-4.0, 4.0, _PROBE_SIZE).tolist()
    y = np.random.default_rng(1).uniform(-300.0, 300.0, _PROBE_SIZE + 1).tolist()
    return [math.sin(v) for v in x] + [math.cos(v) for v in x] + [math.atan2(a, b) for a, b in zip(y, y[1:])]


def _numpy_simd() -> list[str]:
    """numpy's dispatched SIMD targets that this process uses (beyond its compiled baseline)."""
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    except ImportError:  # pragma: no cover - numpy moved its private names
        return ["unknown"]
    return [t for t in __cpu_dispatch__ if __cpu_features__.get(t)]


def numerics() -> dict[str, object]:
    """This process's floating-point code paths, as a run record's ``numerics`` entry (JSON-ready)."""
    import llvmlite
    import llvmlite.binding as ll

    libc, libc_version = platform.libc_ver()
    return {
        "machine": platform.machine(),
        "numba": version("numba"),
        "llvmlite": llvmlite.__version__,
        "numba_cpu": os.environ.get("NUMBA_CPU_NAME") or ll.get_host_cpu_name(),  # what numba compiles for
        "numpy": np.__version__,
        "numpy_simd": _numpy_simd(),
        "libc": f"{libc} {libc_version}".strip() or platform.system(),
        "libm_probe": libm_probe(),
    }

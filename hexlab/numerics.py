"""What a run's numbers depend on besides its seed: this machine's floating-point code paths.

The same seed gives the same run byte for byte on one machine. Across machines
three layers below hexlab may round differently (measured in
``docs/reproducibility.md``):

- the C library's ``sin``, ``cos`` and ``atan2``, which numba's kernels call
  (glibc picks an FMA build on CPUs with FMA, and other systems have other libraries);
- numpy's SIMD loops, dispatched by CPU feature level;
- numba's machine code, compiled for the host CPU.

:func:`numerics` names them, so that a run record says where its bytes can be
reproduced: two machines with the same entry use the same builds of these
libraries at the same feature level, and an entry that differs names what may
make the last digits differ.
"""

from __future__ import annotations

import hashlib
import math
import os
import platform
import struct
from functools import lru_cache
from importlib.metadata import version
from typing import Any, Mapping

import numpy as np

_PROBE_SIZE = 8192


@lru_cache(maxsize=1)
def libm_probe() -> str:
    """SHA-256 (first 16 hex digits) of the C library's ``sin``, ``cos`` and ``atan2`` on fixed arguments.

    Python's :mod:`math` calls the same C functions as the compiled kernels. Of
    these arguments, glibc 2.36's FMA and non-FMA builds round 5 sines, 5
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


def differences(recorded: object) -> list[str]:
    """The entries of a recorded :func:`numerics` in which this process differs (``[]``: none, or none recorded).

    Where any differ, the numbers of a run carried on here may differ from a
    straight run on the recording machine in their last digits; how much is in
    ``docs/reproducibility.md``.
    """
    if not isinstance(recorded, dict):
        return []
    here = numerics()
    return [k for k, v in here.items() if k in recorded and recorded[k] != v]


def started_on(manifest: Mapping[str, Any]) -> Any:
    """The numerics a record's first session ran on (its ``sessions[0]["numerics"]``); ``None`` in older records."""
    sessions = manifest.get("sessions")
    return sessions[0].get("numerics") if isinstance(sessions, list) and sessions and isinstance(sessions[0], dict) \
        else None

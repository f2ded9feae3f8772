"""How hexlab's numba kernels are compiled: two decorators, written once, and where their machine code is kept.

``kernel``
    A compiled function that only reads and writes arrays it is given and
    allocates none. It is compiled without numba's reference counting (its
    ``_nrt=False`` flag): with it, the walk spent about 9 % of its time in the
    atomic reference-count updates numba puts around every array argument.
``inline``
    A small ``kernel`` that numba inlines into its caller, so the walk's
    increment is one function the compiler optimises as a whole (the helpers
    stay separate functions to read and test).

Both divide as IEEE 754 does (numba's ``error_model="numpy"``: ``x / 0`` is
inf or nan instead of a raised ``ZeroDivisionError``), so a division adds no
test and branch, and a loop of them can be vectorised (the static model's
support search, :func:`hexlab.static.choose_support_all`); no kernel divides by
zero on the inputs it is given, and the results are the same bit for bit.

Functions that allocate (``np.empty``) or run in parallel use ``numba.njit``
itself, imported from here (``from hexlab.jit import njit``) so that the cache
locator below is in place before they are decorated. All of them cache their
machine code (``NUMBA_CACHE_DIR``, else ``hexlab/__pycache__``). numba checks a
cached function against its own source file only, but a kernel is compiled with
the kernels it calls from other modules inside it (``leg_points_kernel`` of
:mod:`hexlab.kinematics` is compiled into the walk of :mod:`hexlab.motion`).
After an edit of the callee, numba would load the caller's old machine code,
silently: a changed geometry layout once gave trajectories 20 km off, which only
``tests/test_kernel_fingerprint.py`` caught. So hexlab's functions are cached by
:class:`KernelCacheLocator`: numba's own place and file names, checked against
every hexlab module that compiles code.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

from numba import njit
from numba.core import caching

kernel = njit(cache=True, _nrt=False, error_model="numpy")
inline = njit(cache=True, _nrt=False, error_model="numpy", inline="always")

_PACKAGE = Path(__file__).resolve().parent
_IMPL = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)  # numba >= 0.68, and before
_COMPILES = (b"from hexlab.jit import", b"from numba import", b"import numba")  # a module that holds kernels


@functools.lru_cache(maxsize=8)
def kernel_sources_stamp(folder: Path = _PACKAGE) -> bytes:
    """SHA-256 over the ``.py`` modules of ``folder`` that compile code (they import numba or this module).

    Worked out once per process and folder, when the first function is decorated;
    an edit made while a process runs is seen by the next process.
    """
    digest = hashlib.sha256()
    for path in sorted(folder.glob("*.py")):
        text = path.read_bytes()
        if any(marker in text for marker in _COMPILES):
            digest.update(path.name.encode() + b"\0" + hashlib.sha256(text).digest())
    return digest.digest()


class KernelCacheLocator:
    """numba's cache locator for a function of a hexlab module, whose source stamp covers every kernel module.

    It wraps the locator numba would have chosen (same folder, same file names)
    and adds :func:`kernel_sources_stamp` to that locator's stamp of the
    function's own file. An edit of any module that compiles code then makes
    numba compile hexlab's functions again instead of loading machine code built
    from the old source. Functions of other packages are left to numba.
    """

    def __init__(self, inner) -> None:
        self._inner = inner

    @classmethod
    def from_function(cls, py_func, py_file):
        if Path(py_file).resolve().parent != _PACKAGE:
            return None
        for other in _IMPL._locator_classes:
            if other is not cls:
                inner = other.from_function(py_func, py_file)
                if inner is not None:
                    return cls(inner)
        return None

    def ensure_cache_path(self) -> None:
        self._inner.ensure_cache_path()

    def get_cache_path(self) -> str:
        return self._inner.get_cache_path()

    def get_disambiguator(self) -> str:
        return self._inner.get_disambiguator()

    def get_source_stamp(self):
        return (self._inner.get_source_stamp(), kernel_sources_stamp())


def _install() -> bool:
    """Put :class:`KernelCacheLocator` first in numba's list (its ``NUMBA_CACHE_LOCATOR_CLASSES``, when set, wins)."""
    classes = getattr(_IMPL, "_locator_classes", None)
    if not isinstance(classes, list):  # another numba: its own locators, and the cache must be cleared by hand
        return False
    if KernelCacheLocator not in classes:
        classes.insert(0, KernelCacheLocator)
    return True


LOCATOR_INSTALLED = _install()

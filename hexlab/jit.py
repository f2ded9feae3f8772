"""How hexlab's numba kernels are compiled: two decorators, written once.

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
itself. Both decorators cache the machine code (``NUMBA_CACHE_DIR``). numba
checks a cached function against its own source file only, not against the
kernels it calls from other modules: after editing the flags here, or a kernel
that another module's kernels call (``leg_points_kernel`` in
:mod:`hexlab.kinematics` is compiled into the walk of :mod:`hexlab.motion`),
clear the cache folder. Otherwise the caller's cached code keeps the old callee,
silently (a changed geometry layout once gave trajectories 20 km off, which only
``tests/test_kernel_fingerprint.py`` caught).
"""

from __future__ import annotations

from numba import njit

kernel = njit(cache=True, _nrt=False, error_model="numpy")
inline = njit(cache=True, _nrt=False, error_model="numpy", inline="always")

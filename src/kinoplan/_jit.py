"""Optional Numba compilation for the planner's inner loops.

The hot loops (RRT* iterations, one-edge steering and collision) are written as plain
scalar Python over numpy arrays, in the subset that Numba compiles. With Numba
installed they are compiled once, cached on disk and run without the GIL (so the 60 Hz
control loop keeps time beside a planner thread). Without Numba, or with
``KINOPLAN_DISABLE_JIT=1`` (or Numba's own ``NUMBA_DISABLE_JIT=1``), the very same code
runs as ordinary Python: slower, identical results. The test suite runs both.
"""

from __future__ import annotations

import os

__all__ = ["JIT_ENABLED", "njit"]


def _identity(*args, **kwargs):
    if len(args) == 1 and callable(args[0]) and not kwargs:
        return args[0]
    return lambda f: f


JIT_ENABLED = False
njit = _identity
if os.environ.get("KINOPLAN_DISABLE_JIT", "0") in ("", "0") and os.environ.get("NUMBA_DISABLE_JIT", "0") in ("", "0"):
    try:
        import numba as _numba
    except ImportError:  # pragma: no cover - exercised only where numba is absent
        pass
    else:

        def njit(*args, **kwargs):
            kwargs.setdefault("cache", True)
            kwargs.setdefault("nogil", True)
            kwargs.setdefault("error_model", "numpy")
            if len(args) == 1 and callable(args[0]):
                return _numba.njit(**kwargs)(args[0])
            return _numba.njit(*args, **kwargs)

        JIT_ENABLED = True
